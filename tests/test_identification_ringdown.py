"""The matrix pencil finds a ring-down's frequencies and damping ratios; ``flexarm identify --modal`` puts them
beside flexarm's predicted frequencies at that r.

Checked against a closed form (damped sinusoids in noise) and against an independent model: a nonlinear run of
the arm ringing at r = 1.5 m has the frequencies of the linearized arm's eigenproblem there
(:func:`flexarm.analysis.modal.modal_analysis`) and the damping ratio it was given.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.identification.modal import matrix_pencil, predicted_modes, ringdown
from flexarm.references.efforts import write_effort_table
from flexarm.runner import run
from flexarm.scenarios import load_scenario


def test_matrix_pencil_recovers_two_damped_modes_in_noise():
    dt = 1e-3
    t = np.arange(0.0, 3.0, dt)
    modes = [(2 * np.pi * 5.7, 0.02, 1.0), (2 * np.pi * 37.0, 0.005, 0.3)]
    y = sum(a * np.exp(-z * w * t) * np.cos(w * np.sqrt(1 - z * z) * t + 0.4) for w, z, a in modes)
    rng = np.random.default_rng(0)
    found = ringdown(t, {"y": y + 0.01 * rng.standard_normal(t.size)})
    assert len(found.modes) >= 2
    got = sorted(found.modes, key=lambda m: -m.amplitude)[:2]
    for (w, z, a), m in zip(modes, sorted(got, key=lambda m: m.omega_n)):
        # with 1 % noise on a unit signal over ~17 periods: frequency to 1e-3, damping to 5 %, amplitude to 2 %
        assert m.omega_n == pytest.approx(w, rel=1e-3)
        assert m.zeta == pytest.approx(z, rel=0.05)
        assert m.amplitude == pytest.approx(a, rel=0.02)


def test_matrix_pencil_of_pure_noise_finds_no_strong_mode():
    rng = np.random.default_rng(1)
    y = rng.standard_normal(2000)
    assert all(m.amplitude < 0.5 for m in matrix_pencil(y, 1e-3))  # nothing near the signal a mode would be


@pytest.fixture(scope="module")
def ringing(tmp_path_factory):
    """The base arm held at r = 1.5 m, no gravity, released from a deflection in both planes (ζ = 0.01), saved as
    flexarm run writes it (CSV and NetCDF)."""
    folder = tmp_path_factory.mktemp("ringing")
    zero = write_effort_table(folder / "zero.csv", [0.0, 10.0], {}, ("F_c", "T_c_theta", "T_c_phi"))
    overrides = ["initial.r=1.5", "reference.r=1.5", "reference.theta=0", "reference.phi=0", "arm.g=0",
                 "initial.q1=[0.0005, 0.00005]", "initial.q2=[0.0003, 0.0]", "arm.damping_ratio=0.01",
                 "controller.type=open-loop", f"feedforward.table={zero}", "solver.t_end=2.0",
                 "solver.output_step=0.001", "name=ringing"]
    config = load_scenario("base", overrides)
    result = run(config)
    result.save(folder / "run", formats=("csv", "netcdf"))
    return folder, config, result


def test_a_flexarm_ring_down_has_the_linearized_arms_frequencies_and_its_damping(ringing):
    _, config, result = ringing
    found = ringdown(result.t, {"tip_V": result["tip_V"]})
    predicted = [p for p in predicted_modes(config, 1.5) if p["direction"] == "V"]
    strongest = max(found.modes, key=lambda m: m.amplitude)
    # the in-plane first mode: nonlinear run against the linear eigenproblem, to the small amplitude's effect
    assert strongest.omega_n == pytest.approx(predicted[0]["frequency_rad_s"], rel=1e-3)
    assert strongest.zeta == pytest.approx(0.01, rel=0.05)


def test_flexarm_identify_modal_prints_measured_beside_predicted(ringing, capsys):
    folder, config, _ = ringing
    assert main(["identify", "--modal", str(folder / "run"), "--set", "arm.g=0"]) == 0
    out = capsys.readouterr().out
    assert "ring-down of tip_V, tip_W in run" in out
    assert "flexarm V1" in out and "flexarm (base, EI = 1121.9 N·m²) at r = 1.5 m" in out
    lines = [ln for ln in out.splitlines() if "measured" in ln and "flexarm V1" in ln]
    assert lines and "(+0.0" in lines[0] or "(-0.0" in lines[0]  # within 0.1 % of the prediction


def test_flexarm_identify_modal_reads_timeseries_nc_and_gives_json(ringing, capsys):
    folder, _, _ = ringing
    assert main(["identify", "--modal", str(folder / "run" / "timeseries.nc"), "--column", "q11", "--column", "q21",
                 "--set", "arm.g=0", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["channels"] == ["q11", "q21"] and data["pose"]["r"] == pytest.approx(1.5)
    first = min(data["measured"], key=lambda m: m["frequency_rad_s"])
    row = next(c for c in data["comparison"] if c["measured"] == first)
    assert abs(row["relative_difference"]) < 1e-3
    assert row["EI_matching"] == pytest.approx(1121.9, rel=2e-3)


def test_a_pose_column_in_mm_is_converted_by_its_stated_unit_and_refused_when_unstated(ringing, capsys, tmp_path):
    """r logged in mm: a NetCDF variable that says so is converted (the arm predicted at 1.5 m); a CSV, whose header
    cannot say so, gives r = 1500 read as metres, beyond L2: refused with exit status 2, naming r, its value, the
    range and where it came from, instead of a prediction for an arm 1.5 km long."""
    import xarray as xr

    _, _, result = ringing
    t, tip_v, r_mm = np.asarray(result.t), np.asarray(result["tip_V"]), 1000.0 * np.asarray(result["r"])
    nc = tmp_path / "mm.nc"
    xr.Dataset({"tip_V": ("t", tip_v, {"units": "m"}), "r": ("t", r_mm, {"units": "mm"})},
               coords={"t": ("t", t, {"units": "s"})}).to_netcdf(nc)
    assert main(["identify", "--modal", str(nc), "--set", "arm.g=0", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["pose"]["r"] == pytest.approx(1.5) and "r from the data (in its unit mm)" in data["pose"]["from"]

    csv = tmp_path / "mm.csv"
    np.savetxt(csv, np.column_stack([t, tip_v, r_mm]), delimiter=",", header="t,tip_V,r", comments="")
    assert main(["identify", "--modal", str(csv), "--set", "arm.g=0"]) == 2
    err = capsys.readouterr().err
    assert "r = 1500 m for the prediction is out of range: must lie in (0, arm.L2 = " in err
    assert "mm.csv's r column" in err and "give --r in m" in err and "Traceback" not in err
    assert main(["identify", "--modal", str(csv), "--set", "arm.g=0", "--r", "1.5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["pose"]["from"][0] == "r given"


def test_frequencies_far_from_flexarms_warn_of_the_time_unit(ringing, tmp_path):
    """A ring-down logged in s read as ms (--time-unit ms) gives every frequency 1000 times flexarm's, read as min
    1/60 of it, with no hint: a warning names both frequencies (rad/s with Hz) and the unit to check; the right unit
    (the nearest predicted mode within 0.1 %) gives none."""
    from cli_checks import run_in_process

    _, _, result = ringing
    csv = tmp_path / "tip.csv"
    np.savetxt(csv, np.column_stack([np.asarray(result.t), np.asarray(result["tip_V"])]), delimiter=",",
               header="t,tip_V", comments="")
    base = ["identify", "--modal", csv, "--set", "arm.g=0", "--r", "1.5"]
    right = run_in_process(base)
    assert right.returncode == 0 and "warning" not in right.stderr, right.stderr
    for unit, side in (("ms", "above"), ("min", "below")):
        wrong = run_in_process([*base, "--time-unit", unit])
        assert wrong.returncode == 0, wrong.stderr  # only a warning: the data may be right
        lines = [line for line in wrong.stderr.splitlines() if line.startswith("flexarm: warning: ")]
        assert len(lines) == 1, wrong.stderr
        assert f"more than 10 times {side} flexarm's (base: " in lines[0], lines[0]
        assert " rad/s (" in lines[0] and " Hz)" in lines[0], lines[0]
        assert f"check the unit of the time column 't' (--time-unit '{unit}')" in lines[0], lines[0]


@pytest.mark.parametrize("extra, named", [(["--out", "OUT"], "--out"), (["--jobs", "1"], "--jobs"),
                                          (["--no-figures"], "--no-figures")])
def test_a_fit_option_given_with_modal_is_refused_not_ignored(tmp_path, capsys, extra, named):
    """--modal prints its result and writes no file: --out OUT was ignored without a word (no OUT, nothing in
    it), as were the fit's other options; the user looked for files that were never written."""
    t = np.arange(0.0, 1.0, 1e-3)
    csv = tmp_path / "ring.csv"
    np.savetxt(csv, np.column_stack([t, np.exp(-t) * np.sin(2 * np.pi * 8 * t)]), delimiter=",",
               header="t,strain_V", comments="")
    out = tmp_path / "out"
    args = [str(out) if a == "OUT" else a for a in extra]
    assert main(["identify", "--modal", str(csv), *args]) == 2
    err = capsys.readouterr().err
    assert f"{named} " in err and "--modal" in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("extra, named", [(["--window", "0,1"], "--window"), (["--modes", "2"], "--modes"),
                                          (["--set", "arm.g=0"], "--set"), (["--r", "1"], "--r")])
def test_a_modal_option_given_with_a_spec_is_refused_not_ignored(tmp_path, capsys, extra, named):
    """The ring-down's options with a spec's fit (no --modal) were ignored without a word: --set arm.g=0 did not
    change the fit's arm (the spec's experiments say which)."""
    spec = tmp_path / "spec.toml"
    spec.write_text('name = "x"\n')
    out = tmp_path / "out"
    assert main(["identify", str(spec), "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert f"{named} " in err and "--modal" in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("window", ["0,nan", "0,1,2"])
def test_a_window_that_is_not_two_finite_numbers_is_told_it_needs_two(tmp_path, capsys, window):
    """--window 0,nan said 'must be 1 to 2 comma-separated finite numbers', though one number is refused too
    ('give T0,T1')."""
    t = np.arange(0.0, 1.0, 1e-3)
    csv = tmp_path / "ring.csv"
    np.savetxt(csv, np.column_stack([t, np.exp(-t) * np.sin(2 * np.pi * 8 * t)]), delimiter=",",
               header="t,strain_V", comments="")
    assert main(["identify", "--modal", str(csv), "--window", window]) == 2
    err = capsys.readouterr().err
    assert f"--window {window!r} is invalid: must be 2 comma-separated finite numbers" in err, err
    assert "1 to 2" not in err


def test_the_quick_starts_ring_down_line_gives_the_arms_EI_on_make_datas_ringdown_csv(tmp_path, capsys):
    """docs/identification.md's quick start reads ``ringdown.csv`` of examples/identify/make_data.py
    (:func:`flexarm.identification.synthetic.base_arm_ringdown`: the base-arm experiment's arm, n = 4 modes, held at
    r within L2 and ringing, recorded with move.csv's gauge): its line, run as shown, prints one mode, the first
    in-plane one, and an EI that would match within 0.2 % of the arm's, and the damping ratio it was given.

    The line takes its masses from the fit's identified.toml; here the arm's own payload stands for it (the fit
    finds it to 1e-7, tests/test_identification_base_arm.py; the scenario's EI does not matter: ω² ∝ EI, and the
    matching EI is the scenario's times (f_measured / f_predicted)²).  Without it the nominal payload (0.07 kg
    against 0.085) puts the matching EI 5 % low, and the base move's record (r beyond L2) put it 28 % low: the
    effects guarded against.  The tolerance: the prediction's 2 assumed modes against the data's 4 put its first
    frequency above the 4-mode one (Rayleigh–Ritz), the matching EI 0.03 % low on a noise-free record (measured;
    with modes.n = 4 in the prediction it is exact to 1e-6: the 12 mm (peak to peak) tip vibration is linear about
    the static sag); the gauge's noise moves it by 0.01-0.02 % (ten seeds); 0.2 % holds both several times over.
    """
    from doc_blocks import command_lines

    from flexarm.identification.synthetic import BASE_ARM_RINGDOWN, BASE_ARM_TRUTH, base_arm_ringdown

    doc = (Path(__file__).resolve().parent.parent / "docs" / "identification.md").read_text(encoding="utf-8")
    [line] = [w for w in command_lines(doc) if "--modal" in w and any(x.endswith("/ringdown.csv") for x in w)]
    assert line[line.index("--scenario") + 1] == "results/identify/identified.toml"  # the fit's masses
    assert float(line[line.index("--r") + 1]) == BASE_ARM_RINGDOWN["r"]  # where make_data.py holds the arm
    csv = base_arm_ringdown(tmp_path)
    args = [str(csv) if x.endswith("/ringdown.csv") else x for x in line]
    k = args.index("--scenario")
    args[k:k + 2] = ["--set", f"arm.mp={BASE_ARM_TRUTH['arm.mp']!r}"]
    assert main(args + ["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    [row] = out["comparison"]  # one mode: the window holds the first mode's free vibration alone
    assert (row["predicted"]["direction"], row["predicted"]["index"]) == ("V", 1)
    assert row["EI_matching"] == pytest.approx(BASE_ARM_TRUTH["arm.EI"], rel=2e-3)
    assert row["measured"]["damping_ratio"] == pytest.approx(BASE_ARM_TRUTH["arm.damping_ratio"], rel=0.05)
