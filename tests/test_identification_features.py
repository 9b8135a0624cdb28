"""Features of the spec, each fitted for real on a short record: a channel's weight, references read from the
data and fed to the scenario's controller, the screw friction ``axes.r.friction`` as a fitted parameter (and why its efforts are not replayed open loop:
the replay of a friction screw's own run converges only with the log rate, and identify warns), and a plant
without the arm's sensors refused before any run.

Every record is short (0.5-1 s at 500 Hz) and every fit has one or two parameters: each test costs well under
a second of CPU beside the runs that make its data.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from identification_ringdown import HELD, record_ringdown, ringdown_spec

from flexarm.cli import main
from flexarm.identification import identify
from flexarm.identification.synthetic import synthetic_record, write_csv
from flexarm.runner import run
from flexarm.scenarios import load_scenario

HOLD = HELD + ["initial.q1=[0.001, 0.0]", "arm.damping_ratio=0.01", "arm.EI=1050.0"]


# --------------------------------------------------------------------------------------------- channel weights


@pytest.fixture(scope="module")
def tap(tmp_path_factory):
    folder = tmp_path_factory.mktemp("weights")
    record_ringdown(folder, HOLD, {"strain_V": {"noise": 1e-6}, "accel_V": {"noise": 0.02}}, seed=8, t_end=0.5)
    return folder


def _weighted_fit(folder, name: str, strain: str, accel: str):
    path = folder / f"{name}.toml"
    path.write_text(ringdown_spec('"arm.EI" = { bounds = [700.0, 1500.0], start = 1040.0 }',
                                  f"strain_V = {{ column = \"strain_V\", unit = \"1\", {strain} }}\n"
                                  f"accel_V = {{ column = \"accel_V\", unit = \"m/s^2\", {accel} }}", HOLD,
                                  fit='model_error = "none"\njacobian = "serial"'), encoding="utf-8")
    return identify(path, initial="scenario")


def test_a_channels_weight_counts_as_its_noise_divided_by_the_square_root_of_the_weight(tap):
    # the residual √w (sim − meas)/σ: a weight of 4 on the gauge is the gauge's noise stated 2 × smaller, in the
    # estimate, its standard error and the cost; the weight is in fit.json
    weighted = _weighted_fit(tap, "weighted", "noise = 1e-6, weight = 4.0", "noise = 0.02")
    quieter = _weighted_fit(tap, "quieter", "noise = 5e-7", "noise = 0.02")
    assert weighted.values["arm.EI"] == pytest.approx(quieter.values["arm.EI"], rel=1e-9)
    assert weighted.standard_errors["arm.EI"] == pytest.approx(quieter.standard_errors["arm.EI"], rel=1e-6)
    assert weighted.record["cost"]["final"] == pytest.approx(quieter.record["cost"]["final"], rel=1e-6)
    gauge = next(c for c in weighted.channels if c["channel"] == "strain_V")
    assert gauge["weight"] == 4.0 and gauge["noise_used"] == 1e-6
    # the experiment's set gives arm.EI = 1050 (the record's truth), which the fit estimates from its start: said,
    # not silently replaced (the fit ran from 1040 and found the truth, not the set's value kept)
    said = [w for w in weighted.record["warnings"] if "arm.EI=1050.0" in w]
    assert len(said) == 1 and "start = 1040: this value is not used" in said[0] and "'tap'" in said[0]
    assert weighted.record["parameters"]["arm.EI"]["start"] == 1040.0
    # the cost is ½ Σ w (residual / noise)² over the channels' samples: the gauge's part counted 4 times
    parts = {c["channel"]: c["samples"] * (c["rms"] / c["noise_used"]) ** 2 for c in weighted.channels}
    assert weighted.record["cost"]["final"] == pytest.approx(0.5 * (4.0 * parts["strain_V"] + parts["accel_V"]),
                                                             rel=1e-9)
    # weighting a channel up (or understating its noise) does not narrow the interval below what the residual
    # allows: the gauge's residual is at twice the noise it is weighted by, and χ²/(N − p) scales the covariance
    assert gauge["rms_over_noise"] == pytest.approx(1.0, rel=0.15)
    assert weighted.record["cost"]["covariance_scale"] == pytest.approx(
        (4.0 * parts["strain_V"] + parts["accel_V"]) / weighted.record["cost"]["dof"], rel=1e-9)
    assert weighted.record["cost"]["covariance_scale"] > 1.5


def test_a_channel_weight_that_is_not_positive_is_refused_with_exit_2(tmp_path, capsys):
    (tmp_path / "spec.toml").write_text(ringdown_spec('"arm.EI" = { bounds = [700.0, 1500.0] }',
                                                      'strain_V = { column = "strain_V", unit = "1", noise = 1e-6, '
                                                      'weight = -1.0 }', HOLD), encoding="utf-8")
    assert main(["identify", str(tmp_path / "spec.toml"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "channels.strain_V.weight = -1.0 is invalid: must be a finite number > 0" in err


# --------------------------------------------------------------------------------------------- references


def test_references_read_from_the_data_are_fed_to_the_scenarios_controller(tmp_path):
    # the arm was run by its servo (designed for the nominal arm) on a θ reference of the operator's: a ramp to
    # 0.3 rad in 0.4 s, logged beside the encoders; r and φ held by step references at the scenario's values
    t = np.arange(0.0, 1.0 + 1e-9, 0.002)
    ramp = np.clip(t / 0.4, 0.0, 1.0) * 0.3
    table = tmp_path / "reference.csv"
    table.write_text("t,theta\n" + "\n".join(f"{float(a)!r},{float(b)!r}" for a, b in zip(t, ramp)) + "\n", encoding="utf-8")
    nominal = load_scenario("base").arm
    designed = [f"design.arm_{k}={float(getattr(nominal, k))!r}" for k in ("m1", "mp", "rho", "EI", "g")]
    common = ["solver.t_end=1.0", "solver.output_step=0.002", "reference.theta=0.3"]  # the goal: the ramp's end
    truth = load_scenario("base", common + designed + ["arm.EI=1050.0", "reference.profile=table",
                                                       f"reference.table={table}", "reference.profile_r=step",
                                                       "reference.profile_phi=step"])
    columns = synthetic_record(run(truth), truth, {"theta": {"noise": 1e-5}, "strain_V": {"noise": 1e-6}}, seed=3,
                               efforts=False)
    columns["ref_theta_mrad"] = np.interp(columns["t"], t, ramp) * 1e3  # the logger's unit
    write_csv(tmp_path / "servo.csv", columns)
    spec = f"""
name = "servo"
[fit]
model_error = "none"
jacobian = "serial"
[parameters]
"arm.EI" = {{ bounds = [700.0, 1500.0], start = 1100.0 }}
[[experiment]]
name = "servo"
data = "servo.csv"
scenario = "base"
set = {json.dumps(common)}
input = "controller"
references = {{ theta = {{ column = "ref_theta_mrad", unit = "mrad" }} }}
[experiment.channels]
theta = {{ column = "theta", unit = "rad", noise = 1e-5 }}
strain_V = {{ column = "strain_V", unit = "1", noise = 1e-6 }}
"""
    (tmp_path / "spec.toml").write_text(spec, encoding="utf-8")
    fit = identify(tmp_path / "spec.toml", initial="scenario")  # the arm at rest where the scenario starts it
    assert abs(fit.values["arm.EI"] - 1050.0) < 4 * fit.standard_errors["arm.EI"]
    assert fit.values["arm.EI"] == pytest.approx(1050.0, rel=0.01)
    config = fit.configs["servo"]
    assert config.reference.profile == "table" and config.reference.profile_r == "step"
    assert config.design.arm_EI == nominal.EI  # the controller that was there, not one redesigned for the fit
    for ch in fit.channels:
        assert ch["rms_over_noise"] < 1.1, ch
    # the data's references, not the scenario's step: the same servo on a step to 0.3 rad is far from the data
    step = run(load_scenario("base", common + designed + ["arm.EI=1050.0"]))
    assert np.sqrt(np.mean((step["theta"] - columns["theta"]) ** 2)) > 100 * 1e-5


def test_references_need_a_controller_to_feed(tmp_path, capsys):
    spec = ringdown_spec('"arm.EI" = { bounds = [700.0, 1500.0] }',
                         'strain_V = { column = "strain_V", unit = "1", noise = 1e-6 }', HOLD,
                         extra='references = { theta = { column = "ref", unit = "rad" } }')
    (tmp_path / "spec.toml").write_text(spec, encoding="utf-8")
    assert main(["identify", str(tmp_path / "spec.toml"), "--quiet"]) == 2
    assert "references feed a controller: give input = 'controller'" in capsys.readouterr().err


# --------------------------------------------------------------------------------------------- screw friction


def test_the_screw_friction_of_the_r_axis_is_identified_from_a_move_of_r(tmp_path):
    # the r axis driven by a power screw with thread friction μ = 0.15 (drive leadscrew_friction) under the
    # scenario's servo (designed for the nominal arm); the fit runs that servo (input = "controller") and finds μ
    # from the encoder r, whose move the friction slows
    common = ["solver.t_end=1.0", "solver.output_step=0.002", "axes.r.drive=leadscrew_friction",
              "reference.theta=0", "reference.phi=0"]
    truth = load_scenario("base", common + ["axes.r.friction=0.15"])
    columns = synthetic_record(run(truth), truth, {"r": {"noise": 1e-6}}, seed=5, efforts=False)
    write_csv(tmp_path / "move.csv", columns)
    spec = f"""
name = "friction"
[fit]
model_error = "none"
jacobian = "serial"
[parameters]
"axes.r.friction" = {{ bounds = [0.0, 0.5], start = 0.1 }}
[[experiment]]
name = "move"
data = "move.csv"
scenario = "base"
set = {json.dumps(common)}
input = "controller"
[experiment.channels]
r = {{ column = "r", unit = "m", noise = 1e-6 }}
"""
    (tmp_path / "spec.toml").write_text(spec, encoding="utf-8")
    fit = identify(tmp_path / "spec.toml", initial="scenario")
    assert fit.values["axes.r.friction"] == pytest.approx(0.15, rel=0.02), fit.record["parameters"]
    lo, hi = fit.intervals["axes.r.friction"]
    assert lo < 0.15 < hi, (fit.record["parameters"], fit.channels)
    assert fit.configs["move"].axes.r.friction == fit.values["axes.r.friction"]
    assert fit.record["parameters"]["axes.r.friction"]["identifiable"]
    (encoder,) = fit.channels
    assert encoder["rms_over_noise"] < 1.1


def _replayed(mu, drive, step, t_end, folder, tolerance=()):
    """A servo's move of r (θ, φ held) on ``drive`` and its open-loop replay from its own efforts logged every
    ``step``: the largest |r replayed − r| and the friction events of both (benchmarks/friction_replay.py)."""
    from flexarm.parameters import apply_overrides
    from flexarm.references.efforts import write_effort_table

    truth = load_scenario("base", [f"solver.t_end={t_end!r}", f"solver.output_step={step!r}", f"axes.r.drive={drive}",
                                   f"axes.r.friction={mu!r}", "reference.r=1.2", "reference.theta=0",
                                   "reference.phi=0"])
    result = run(truth)
    t = np.asarray(result.t)
    write_effort_table(folder / "efforts.csv", t, {u: np.asarray(result[u]) for u in ("F_c", "T_c_theta", "T_c_phi")},
                       ("F_c", "T_c_theta", "T_c_phi"))
    replay = run(apply_overrides(truth, ["controller.type=open-loop", f"feedforward.table={str(folder / 'efforts.csv')!r}",
                                         "feedforward.interpolation=cubic", f"solver.t_end={t_end + 0.5 * step!r}",
                                         *tolerance]))
    return float(np.max(np.abs(np.asarray(replay["r"])[: t.size] - np.asarray(result["r"])))), \
        len(result.events or []), len(replay.events or [])


def test_an_open_loop_replay_of_a_friction_screw_converges_to_its_own_run_with_the_log_rate(tmp_path):
    # a self-locking screw (μ = 0.3 > tan λ = 0.05) under the servo switches its power flow 44 times in 2 s; its
    # own efforts replayed open loop from a 2 ms log miss one short branch near a grazing switch and end 9 mm
    # away (no feedback brings the axis back); the same replay at a tighter tolerance makes every switch, and its
    # error falls with the log's interval to a small fraction of a µm: the replay is right, stick-slip open loop is
    # that sensitive to the effort between samples and to the integration's error (docs/identification.md,
    # "Friction and open-loop replay").  Not asserted: the replay from a 0.2 ms log at the run's tolerance.  Its
    # grazing switch (a 0.5 ms branch at 1.54 s) lies within that tolerance's error, so the last bits decide it:
    # it made the switch with NumPy's AVX2 functions and misses it (9 mm) with its AVX-512 ones, at rtol 1e-10
    # both make it and agree within 0.4 % (9.86e-9 and 9.82e-9 m).
    coarse, events, events_coarse = _replayed(0.3, "leadscrew_friction", 0.002, 2.0, tmp_path)
    assert coarse > 1e-3 and events == 44, (coarse, events, events_coarse)
    tight = ("solver.rtol=1e-10", "solver.atol=1e-12")
    coarse_tight, _, events_tight = _replayed(0.3, "leadscrew_friction", 0.002, 2.0, tmp_path, tight)
    assert coarse_tight < 2e-5 and events_tight == events, (coarse_tight, events_tight)
    # ten times the log rate: the cubic's error at the servo's kinks, O(h · the jump) between samples, falls
    # (3.1 µm -> 0.0099 µm measured)
    fine_tight, events_fine, events_replay = _replayed(0.3, "leadscrew_friction", 0.0002, 2.0, tmp_path, tight)
    assert fine_tight < 1e-7 and fine_tight < coarse_tight / 30 and events_fine == events_replay == events, \
        (fine_tight, coarse_tight, events_fine, events_replay)


def test_identify_warns_of_an_open_loop_replay_on_a_friction_axis(tmp_path):
    # no run: the warning is the spec's, said before the fit (and in fit.json, the summary and the HTML)
    from flexarm.identification.experiment import Experiment
    from flexarm.identification.spec import load_spec

    t = np.arange(0.0, 0.1, 0.002)
    (tmp_path / "move.csv").write_text("t,r,F_c,T_c_theta,T_c_phi\n" + "\n".join(
        f"{float(v)!r},1.0,0.0,0.0,0.0" for v in t) + "\n", encoding="utf-8")

    def experiment(drive, input_):
        efforts = ('efforts = { F_c = { column = "F_c", unit = "N" }, T_c_theta = { column = "T_c_theta", unit = '
                   '"N*m" }, T_c_phi = { column = "T_c_phi", unit = "N*m" } }' if input_ == "efforts" else "")
        (tmp_path / "spec.toml").write_text(f"""
[parameters]
"axes.r.friction" = {{ bounds = [0.0, 0.5] }}
[[experiment]]
name = "move"
data = "move.csv"
scenario = "base"
set = ["axes.r.drive={drive}"]
input = "{input_}"
{efforts}
[experiment.channels]
r = {{ column = "r", unit = "m", noise = 1e-6 }}
""", encoding="utf-8")
        spec = load_spec(tmp_path / "spec.toml")
        return Experiment(spec.experiments[0], spec.parameters, tmp_path / "work")

    (warning,) = experiment("leadscrew_friction", "efforts").warnings
    assert "the r axis' drive sticks and slips" in warning and "samples 2 ms apart" in warning
    assert "input = 'controller'" in warning and "Friction and open-loop replay" in warning
    assert experiment("leadscrew_friction", "controller").warnings == []  # the servo corrects what it does
    assert experiment("leadscrew", "efforts").warnings == []  # the report's screw has no stick-slip


# --------------------------------------------------------------------------------------------- another plant


def test_the_two_mass_plant_open_loop_is_refused_before_any_run(tmp_path, capsys):
    # identification fits the arm's parameters through the arm's sensors: a plant without them (the two-mass
    # model of Figure 19) replayed open loop is bad input, said in one line, exit 2, nothing written
    t = np.arange(0.0, 0.1, 0.002)
    (tmp_path / "data.csv").write_text("t,theta,F_c,T_c_theta,T_c_phi\n" + "\n".join(
        f"{float(v)!r},0.0,0.0,0.0,0.0" for v in t) + "\n", encoding="utf-8")
    spec = """
[parameters]
"arm.EI" = { bounds = [700.0, 1500.0] }
[[experiment]]
name = "motor"
data = "data.csv"
scenario = "two-mass"
efforts = { F_c = { column = "F_c", unit = "N" }, T_c_theta = { column = "T_c_theta", unit = "N*m" }, T_c_phi = { column = "T_c_phi", unit = "N*m" } }
[experiment.channels]
theta = { column = "theta", unit = "rad", noise = 1e-5 }
"""
    (tmp_path / "spec.toml").write_text(spec, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["identify", str(tmp_path / "spec.toml"), "--out", str(out), "--quiet"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    # plants.require_arm's message (every study of the arm says it so), naming the experiment and its scenario
    assert len(lines) == 1 and lines[0] == (
        "flexarm: error: experiment 'motor': scenario 'two-mass': plant = 'two-mass' is not the arm: flexarm "
        "identify (the arm's sensors read what it fits) needs the telescoping arm's coordinates (r, θ, φ and the "
        "beam's modes); use plant = 'arm' (e.g. scenario base)"), lines
    assert not out.exists()


def test_an_indexed_parameter_rewrites_its_whole_list_and_keeps_the_other_entries():
    """parameter_overrides: ``arm.damping_ratio[1]`` sets one entry of the per-mode list (the others as the
    configuration has them, one value for all modes spread over the list), ``initial.q1[0]`` one of an empty list
    (zeros); a plain parameter is its value; an index past the list is refused, naming it."""
    from flexarm.errors import ParameterError
    from flexarm.identification.experiment import parameter_overrides
    from flexarm.identification.spec import ParameterSpec
    from flexarm.parameters import apply_overrides

    config = load_scenario("base", ["arm.damping_ratio=0.02", "modes.n=2"])
    params = [ParameterSpec("arm.EI", 500.0, 2000.0), ParameterSpec("arm.damping_ratio[1]", 0.0, 0.2),
              ParameterSpec("initial.q1[0]", -0.01, 0.01)]
    out = parameter_overrides(config, params, [1100.0, 0.05, 0.001])
    assert out == ["arm.EI=1100.0", "arm.damping_ratio=[0.02, 0.05]", "initial.q1=[0.001, 0.0]"]
    changed = apply_overrides(config, out)
    assert changed.arm.EI == 1100.0 and list(changed.arm.damping_ratio) == [0.02, 0.05]
    assert parameter_overrides(changed, params[1:2], [0.07]) == ["arm.damping_ratio=[0.02, 0.07]"]
    with pytest.raises(ParameterError, match=r"arm.damping_ratio\[2\]: arm.damping_ratio has 2 entries"):
        parameter_overrides(config, [ParameterSpec("arm.damping_ratio[2]", 0.0, 0.2)], [0.05])
