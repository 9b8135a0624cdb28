"""The speed–accuracy trade-off: a faster servo settles sooner and leaves more residual tip vibration."""

import contextlib
import io
import json
import math

import pytest

from flexarm.cli import main

SCALES = (3.0, 4.0, 5.0)  # moves that end well within a 2.5 s horizon


@pytest.fixture(scope="module")
def tradeoff(tmp_path_factory):
    """The command's folder, its arguments, and what its first call printed (``--json``): the sweep computed and
    the figure drawn once for the tests that read the curve (each drew it again, ~0.5 s of CPU a call)."""
    out = tmp_path_factory.mktemp("tradeoff")
    args = ["analyze", "tradeoff", "--scales", ",".join(map(str, SCALES)), "--t-end", "2.5",
            "--set", "solver.rtol=1e-6", "--out", str(out), "--json", "--quiet", "--jobs", "2"]
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(args) == 0
    return out, args, json.loads(printed.getvalue())


def run_cli(args, capsys):
    assert main(args) == 0
    return json.loads(capsys.readouterr().out)


def test_faster_servo_settles_sooner_and_vibrates_more(tradeoff):
    out, _, data = tradeoff
    rows = data["points"]
    assert [r["scale"] for r in rows] == list(SCALES) and all(r["status"] == "completed" for r in rows)
    for a in ("r", "theta"):
        times = [r["settling_time"][a] for r in rows]
        assert all(math.isfinite(t) for t in times) and times[0] > times[1] > times[2], (a, times)
    move = [r["move_end_time"] for r in rows]
    assert move[0] > move[1] > move[2]
    # φ gains little from s = 4 to 5: ω_φ = 40 rad/s reaches the first bending frequency of the extended beam,
    # and the vibration it excites feeds back into φ (s·T_φ would be constant for a rigid arm)
    phi = [r["settling_time"]["phi"] for r in rows]
    assert phi[0] > phi[1] and SCALES[2] * phi[2] > 1.1 * SCALES[0] * phi[0]
    for key in ("residual_peak_tip", "residual_rms_tip"):
        vib = [r[key] for r in rows]
        assert vib[0] < vib[1] < vib[2], (key, vib)
    assert data["finding"]["faster_servo_settles_sooner"] and data["finding"]["faster_servo_leaves_more_rms_vibration"]
    assert (out / "tradeoff.png").stat().st_size > 10_000


def test_scaling_the_decoupled_r_loop_only_rescales_its_time(tradeoff):
    # r is a leadscrew axis, (m2 + mp) r̈ = F_c exactly as the servo design assumes; ω × s with K^I × s³ maps
    # its response x(t) to x(s t): settling time × s and the overshoot are invariant.
    rows = tradeoff[2]["points"]
    products = [r["scale"] * r["settling_time"]["r"] for r in rows]
    assert max(products) == pytest.approx(min(products), rel=2e-3)
    overshoots = [r["overshoot"]["r"] for r in rows]
    assert max(overshoots) == pytest.approx(min(overshoots), rel=2e-3) and overshoots[0] > 1.0
    assert rows[-1]["omega"] == {"r": 20.0, "theta": 20.0, "phi": 40.0}  # s = 5: the report's fast frequencies


def test_report_fast_run_is_close_to_scale_five_and_rerun_reuses_everything(tradeoff, capsys):
    _, args, _ = tradeoff
    data = run_cli(args, capsys)  # a second call of the command
    fast, s5 = data["report_fast"], data["points"][-1]
    assert fast["ki"] == {"r": 1192.0, "theta": 692.0, "phi": 5537.0}
    # its K^I differ from 5³ × the base gains by at most 8 %: the motion is nearly the same
    assert fast["move_end_time"] == pytest.approx(s5["move_end_time"], rel=0.1)
    assert fast["residual_rms_tip"] == pytest.approx(s5["residual_rms_tip"], rel=0.2)
    assert data["sweep"]["computed"] == 0 and data["sweep"]["reused"] == len(SCALES) + 1


def test_the_printed_table_states_every_unit(tradeoff, capsys):
    _, args, _ = tradeoff
    assert main([a for a in args if a != "--json"]) == 0
    lines = capsys.readouterr().out.splitlines()
    head = lines[0].split()
    assert lines[0].split("status")[0].count("[") == 6, lines[0]  # scale, three settling times, peak, RMS
    for axis in ("r", "θ", "φ"):
        assert f"settle {axis} [s]" in lines[0]
    assert "peak tip [m]" in lines[0] and "RMS tip [m]" in lines[0] and head[-1] == "status"
    assert lines[-2].startswith("settle: 2 % of each axis's move; peak, RMS tip: the residual tip vibration")
    rows = [x.split() for x in lines[1:-2]]
    assert len(rows) == len(SCALES) + 1 and all(len(r) == 7 for r in rows)


def test_tradeoff_section_for_the_report(tradeoff):
    from flexarm.analysis.tradeoff import tradeoff_section

    out, _, _ = tradeoff
    section = tradeoff_section(out, scales=SCALES, t_end=2.5, overrides=["solver.rtol=1e-6"], jobs=1)
    assert "faster servo settles sooner" in section.paragraphs[1]
    assert len(section.tables[0].rows) == len(SCALES) + 1
    table = section.tables[0]
    w_col, f_col = table.header.index("ω_r, ω_θ, ω_φ [rad/s]"), table.header.index("f_r, f_θ, f_φ = ω/2π [Hz]")
    for row in table.rows:  # Hz beside rad/s, f = ω/2π to the printed 4 digits
        omega, hz = (list(map(float, row[k].split(", "))) for k in (w_col, f_col))
        assert len(hz) == 3 and hz == [float(f"{w / (2 * math.pi):.4g}") for w in omega]
    assert section.figures[0].path.is_file()


def test_bad_scales_are_rejected(tmp_path, capsys):
    assert main(["analyze", "tradeoff", "--scales", "1,x", "--out", str(tmp_path)]) == 2
    capsys.readouterr()
    # named as typed, in one line (was "sweep: point 0 (servo.frequency_scale=0.0): servo.frequency_scale = 0.0 is
    # out of range ...", the sweep's point and a parameter the user did not type)
    for scales, shown in (("0,1", "0"), ("1,-2", "-2"), ("nan", "nan"), ("1,inf", "inf")):
        assert main(["analyze", "tradeoff", "--scales", scales, "--out", str(tmp_path / "t")]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"flexarm: error: --scales {shown} is ") and err.count("\n") == 1, err
        assert "must be a finite number > 0 (servo.frequency_scale: factor on servo.omega_r" in err or \
            "must be > 0 (servo.frequency_scale: factor on servo.omega_r" in err, err
    assert not (tmp_path / "t").exists()


@pytest.mark.parametrize("extra, words", [
    (["--t-end", "0.5", "--set", "solver.t_end=3"], ["--set solver.t_end=3", "--t-end 0.5", "give one"]),
    (["--set", "servo.frequency_scale=2"], ["--set servo.frequency_scale=2", "--scales"])])
def test_a_set_the_command_overrides_is_refused(tmp_path, capsys, extra, words):
    """--t-end 0.5 --set solver.t_end=3: the runs took 0.5 s, --set silently lost; --set servo.frequency_scale=2
    was 'unknown parameter servo.frequency_scale' in a line about the sweep's fixed overrides, though it is the
    variable --scales sweeps."""
    out = tmp_path / "t"
    assert main(["analyze", "tradeoff", "--scales", "1", "--no-fast", *extra, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("flexarm: error: ") and err.count("\n") == 1, err
    assert all(w in err for w in words), err
    assert not out.exists()


def test_a_tradeoff_without_any_completed_run_says_why(tmp_path, monkeypatch):
    """No curve is drawn from nothing: when no run completes (here: every worker lost) the error says why."""
    import flexarm.sweep as sweep_module
    from flexarm.analysis import tradeoff as T

    def lost_everything(sweep, directory, **kwargs):
        return sweep_module.SweepOutcome(directory=directory, points=2, runs=2, lost=2)

    monkeypatch.setattr(sweep_module, "run_sweep", lost_everything)
    with pytest.raises(RuntimeError, match="2 run\\(s\\) lost"):
        T.run_tradeoff(tmp_path, scales=(1.0, 2.0), t_end=0.5, progress=False)


def test_a_tradeoff_whose_every_run_fails_exits_3_saying_why(tmp_path, capsys):
    """--scales 1e30: the servo's poles at ~1e32 rad/s make every run stiff; the command said it as a RuntimeError
    traceback (exit 1). It is a study that failed midway: one line, exit 3, the sweep's records kept."""
    from flexarm.cli import main

    out = tmp_path / "t"
    code = main(["analyze", "tradeoff", "--scales", "1e30", "--no-fast", "--t-end", "0.05", "-j", "1", "--quiet",
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 3 and err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith("flexarm: error: no run of the trade-off sweep completed (first error: stiff"), err
    assert (out / "sweep" / "metrics.csv").is_file()


def test_the_curve_is_written_as_a_dataset_like_a_sweep(tradeoff):
    xr = pytest.importorskip("xarray")
    data = tradeoff[2]
    ds = xr.load_dataset(data["dataset"])
    assert ds.servo_frequency_scale.values.tolist() == list(SCALES)  # CF: the name without dots
    assert ds.servo_frequency_scale.attrs["parameter"] == "servo.frequency_scale"
    assert ds.settling_time_phi.attrs["units"] == "s" and ds.residual_rms_tip.attrs["units"] == "m"
    for row in data["points"]:
        cell = ds.sel(servo_frequency_scale=row["scale"])
        assert float(cell.settling_time_phi) == row["settling_time"]["phi"]
        assert float(cell.residual_rms_tip) == row["residual_rms_tip"] and str(cell.status.values) == "completed"
    # the sweep under it is a dataset too, with the scales along its case dimension
    sweep = __import__("flexarm").load_sweep(data["sweep_dir"])
    assert sweep.sizes["case"] == len(SCALES) + 1 and (sweep.status == "completed").all()


def test_a_ctrl_c_between_the_figure_and_the_data_leaves_no_figure_alone(tradeoff, tmp_path, monkeypatch, capsys):
    # the sweep's runs done (a copy of the module's), the trade-off's files not yet written; SIGINT right after the
    # figure: tradeoff.png stood alone, without the tradeoff.json it draws; now none of the three is written
    import shutil

    import flexarm.presentation.figures as figures
    from ctrl_c import ctrl_c_after, named

    out, args, _ = tradeoff
    fresh = tmp_path / "t"
    shutil.copytree(out / "sweep", fresh / "sweep")
    ctrl_c_after(monkeypatch, figures, "atomic_write_bytes", named("tradeoff.png"))
    assert main([*args[:args.index("--out")], "--out", str(fresh), "--quiet", "--jobs", "1"]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("flexarm: interrupted")
    assert sorted(p.name for p in fresh.iterdir()) == ["sweep"] and not list(fresh.rglob(".*.tmp"))
