"""The command line writes the base run's data and figures atomically, with units and statistics."""

import csv
import json

import numpy as np
import pytest

from flexarm import fileio
from flexarm.cli import main
from flexarm.results import SimulationResult


@pytest.fixture(scope="module")
def base_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("base")
    code = main(["run", "base", "--out", str(out)])
    return code, out


def test_base_run_writes_data_figures_and_record(base_run):
    code, out = base_run
    assert code == 0
    with open(out / "timeseries.csv", newline="") as fh:
        header = next(csv.reader(fh))
    for name in ["t", "r", "theta", "phi", "q11", "q12", "q21", "q22", "r_dot", "theta_dot", "phi_dot",
                 "q11_dot", "q12_dot", "q21_dot", "q22_dot", "z_r", "z_theta", "z_phi", "F_c", "T_c_theta",
                 "T_c_phi"]:
        assert name in header
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "completed"
    assert record["columns"]["r"] == "m" and record["columns"]["theta"] == "rad" and record["columns"]["t"] == "s"
    assert record["columns"]["F_c"] == "N" and record["columns"]["T_c_phi"] == "N*m"
    assert record["config"]["arm"]["EI"] == 1121.9 and record["config"]["servo"]["ki_phi"] == 44.2
    assert record["config"]["model"]["gravity_on_beam"] == "lumped"
    for key in ("steps", "rhs_evaluations", "jacobian_evaluations", "wall_time_s", "method", "rtol", "atol"):
        assert key in record["solver"]
    assert record["versions"]["numpy"] and record["versions"]["flexarm"]
    assert any("exceeded L2" in w for w in record["warnings"])  # the report's own run overshoots r = L2
    # the report's sampling: every 0.05 s to 10 s
    res = SimulationResult.load(out)
    assert len(res.t) == 201 and res.t[-1] == pytest.approx(10.0)
    assert np.allclose(np.diff(res.t), 0.05)
    # figures with the report's numbering, and the overview
    for name in ("fig12_r", "fig13_theta", "fig14_phi", "fig15_q11", "fig16_q12", "fig17_q21", "fig18_q22",
                 "overview"):
        png = out / f"{name}.png"
        assert png.stat().st_size > 5000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(record["files"]["figures"]) == sorted(p.name for p in out.glob("*.png"))


def test_rigid_run_numbering(tmp_path):
    assert main(["run", "rigid", "--out", str(tmp_path)]) == 0
    assert {p.name for p in tmp_path.glob("fig*.png")} == {"fig09_r.png", "fig10_theta.png", "fig11_phi.png"}
    # a changed run no longer shows the report's run: no report numbers, and the record says what changed
    assert main(["run", "rigid", "--out", str(tmp_path), "--set", "solver.t_end=1"]) == 0
    assert {p.name for p in tmp_path.glob("*.png")} == {"r.png", "theta.png", "phi.png", "overview.png"}
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["config"]["name"] == "rigid+t_end=1"
    assert record["scenario"]["changes"] == {"solver.t_end": {"scenario": 10.0, "used": 1.0}}


def test_table_and_summary(tmp_path, capsys):
    assert main(["run", "rigid", "--out", str(tmp_path), "--table", "--no-figures", "--set", "solver.t_end=0.2"]) == 0
    text = capsys.readouterr().out
    lines = [line for line in text.splitlines() if line.strip()]
    assert "r [m]" in lines[0] and "theta [rad]" in lines[0]
    assert len([line for line in lines if line.strip()[:1].isdigit()]) == 5  # t = 0, 0.05, ..., 0.2
    assert "final values" in text and "solver DOP853" in text
    assert f"{tmp_path / 'run.json'} and no figures" in text  # --no-figures (it said 'and 0 figures')


def test_set_override_reaches_the_run(tmp_path):
    assert main(["run", "base", "--out", str(tmp_path), "--no-figures", "--set", "g=0",
                 "--set", "solver.t_end=0.5"]) == 0
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["config"]["arm"]["g"] == 0.0 and record["config"]["solver"]["t_end"] == 0.5


def test_bad_parameter_is_a_clear_error(tmp_path, capsys):
    assert main(["run", "base", "--out", str(tmp_path), "--set", "arm.EII=3"]) == 2
    err = capsys.readouterr().err
    assert "unknown parameter 'arm.EII'; did you mean 'arm.EI'?" in err and "Traceback" not in err
    assert main(["run", "base", "--out", str(tmp_path), "--set", "EI=-1"]) == 2
    err = capsys.readouterr().err
    assert "arm.EI = -1" in err and "> 0" in err
    assert not (tmp_path / "run.json").exists()


def test_failed_run_still_writes_what_it_computed(tmp_path):
    code = main(["run", "base", "--out", str(tmp_path), "--no-figures", "--set", "solver.strict_geometry=true"])
    assert code == 3
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["status"] == "failed" and "strict_geometry" in record["message"]
    res = SimulationResult.load(tmp_path)
    assert 0.5 < res.t[-1] < 1.5


def test_modes_command(capsys):
    assert main(["modes", "--n", "3", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["eigenvalues"][1] == pytest.approx(4.6940911, abs=1e-7)
    assert data["integrals"]["int_P1"] == pytest.approx(0.78299, abs=1e-5)
    # the integrals exactly as the generated equations use them, with their definitions
    item = data["equation_integrals"]["I_x1_D1D2"]
    assert item["definition"] == "∫₀¹ ξ Φ1' Φ2' dξ" and item["value"] == pytest.approx(-6.95755, abs=1e-5)
    from flexarm.generated import load_equations

    assert set(data["equation_integrals"]) == set(load_equations(3).INTEGRALS)
    assert main(["modes"]) == 0
    assert "1.875104" in capsys.readouterr().out


def test_atomic_write_leaves_no_partial_file(tmp_path, monkeypatch):
    target = tmp_path / "run.json"
    target.write_text("old complete content")

    class Boom(Exception):
        pass

    with pytest.raises(Boom):
        with fileio.atomic_open(target) as fh:
            fh.write("half a fi")
            raise Boom
    assert target.read_text() == "old complete content"
    assert list(tmp_path.iterdir()) == [target]  # no temporary left behind


def test_the_summary_peaks_are_said_to_be_the_samples_not_bounds():
    """The fast run's tip W vibrates at ~6 Hz: sampled every 0.05 s its largest |W| is below the one of a 1 ms
    grid, so the summary said '|W| <= …' of a value the run exceeds; it now names the samples and their step."""
    from flexarm.reporting.summary import summary_text
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    coarse, fine = (run(load_scenario("fast", ["solver.t_end=1.5", f"solver.output_step={dt}"]))
                    for dt in (0.05, 0.001))
    assert np.max(np.abs(coarse["tip_W"])) < np.max(np.abs(fine["tip_W"]))  # the samples miss the peak
    text = summary_text(coarse)
    assert "peak |deflection| on the output samples, every 0.05 s" in text and "<=" not in text
    peak_v, peak_w = (np.max(np.abs(coarse[c])) for c in ("tip_V", "tip_W"))
    assert f"tip: largest |V| {peak_v:.3e} m, |W| {peak_w:.3e} m" in text


def test_a_run_that_stops_between_samples_says_where_it_stopped():
    """Driven towards r = -1 m, the base arm stops where r reaches solver.r_min, between two output samples
    (every 0.05 s): the summary's final values were those of the last sample, before the stop, as if the arm had
    ended there (a failure 14 ms into a run sampled every 50 ms showed the start). It now says both, the stop's
    r being solver.r_min (the event's definition) and its time after the last sample."""
    from flexarm.reporting.summary import summary_text
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    config = load_scenario("base-g0", ["reference.r=-1", "solver.t_end=1"])
    result = run(config)
    r_min = config.reference_r_range()[0]
    assert result.status == "failed" and result.solver_stats["stop_reason"] == "r_min"
    stop = [e for e in result.events if e["kind"] == "r_min"][-1]
    assert stop["time"] > result.t[-1] and result["r"][-1] > r_min * (1 + 1e-3)  # the last sample is not the stop
    lines = summary_text(result).splitlines()
    where = lines.index(f"the run stopped between output samples, at t = {stop['time']:.6g} s, where:")
    assert lines[where - 2] == f"final values at t = {result.t[-1]:.4g} s (the last output sample):"
    assert lines[where + 1].startswith(f"  r = {r_min:.6g} m  theta = ")
    completed = summary_text(run(load_scenario("base-g0", ["solver.t_end=0.1"])))
    assert "final values at t = 0.1 s:" in completed and "stopped between" not in completed
