"""An output step or a controller sample time in range but too long for the loop (seconds typed for
milliseconds) is run, and said in one warning line naming the parameter, its value, the bound and why.

The bounds are set by the design's fastest closed-loop pole ω (rad/s): solver.output_step > 2π/ω (one sample per
period or fewer) and controller.sample_time > 1/ω (ω·T > 1).  Bundled scenarios and the study's grids stay well
inside them, and a warning changes no number of the run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.compare import COMPARE_OUTPUT_STEP
from flexarm.compare.report import warning_sentences
from flexarm.reporting.study import REPRODUCE_OUTPUT_STEP
from flexarm.results import SimulationResult
from flexarm.runner import build_controller, build_plant, run
from flexarm.scenarios import list_scenarios, load_scenario
from flexarm.run_warnings import RunWarning
from flexarm.validity.sampling import SAMPLING_KINDS, sampling_warnings


def _rigid_axis_poles(m, zeta, omega, ki):
    """Poles of one servo axis on its rigid model m ẍ = u, u = −m ω² x − 2 ζ ω m ẋ + k_I z, ż = −x (state form)."""
    A = np.array([[0.0, 1.0, 0.0], [-omega**2, -2 * zeta * omega, ki / m], [-1.0, 0.0, 0.0]])
    return np.linalg.eigvals(A)


def test_the_servo_states_its_fastest_closed_loop_pole_from_its_rigid_axis_models():
    config = load_scenario("fast")
    servo = build_controller(config, build_plant(config))
    s = config.servo
    want = max(np.max(np.abs(_rigid_axis_poles(m, z, w, k)))
               for m, z, w, k in zip(servo.nominal_inertia, (s.zeta_r, s.zeta_theta, s.zeta_phi),
                                     (s.omega_r, s.omega_theta, s.omega_phi), servo.ki))
    assert servo.loop_frequency == pytest.approx(want, rel=1e-9)
    assert servo.loop_frequency >= s.omega_phi  # the integrator adds a pole; none slower than the fastest ω
    # the sampled servo (a LinearController by zero-order hold) keeps its design's pole
    sampled = build_controller(load_scenario("fast", ["controller.sample_time=0.001"]))
    assert sampled.sample_time == 0.001 and sampled.loop_frequency == pytest.approx(want, rel=1e-12)


def test_the_bounds_are_one_sample_per_period_and_omega_t_of_one():
    w = 40.0
    period = 2 * math.pi / w
    assert sampling_warnings(period * 0.999, 0.999 / w, w) == []
    step_w, sample_w = sampling_warnings(period * 1.001, 1.001 / w, w)
    assert (step_w.kind, sample_w.kind) == SAMPLING_KINDS == ("output_step", "sample_time")
    assert step_w.quantities == {"output_step": period * 1.001, "loop_frequency": w}
    assert sample_w.quantities == {"sample_time": 1.001 / w, "loop_frequency": w}
    step, sample = step_w.text, sample_w.text
    assert step.startswith(f"solver.output_step = {period * 1.001:g} s is longer than the period 2π/ω = {period:.4g} s")
    assert "40 rad/s (6.366 Hz)" in step and "settling time" in step
    assert sample.startswith(f"controller.sample_time = {1.001 / w:g} s is longer than 1/ω = {1 / w:.4g} s")
    assert "ω·T = 1.001 > 1" in sample and "40 rad/s (6.366 Hz)" in sample and "unstable" in sample
    # a continuous controller, or one whose design states no pole: nothing to compare with
    assert [x.kind for x in sampling_warnings(10.0, None, w)] == ["output_step"]
    assert sampling_warnings(10.0, 10.0, None) == []


def test_no_bundled_scenario_nor_the_study_grids_warn():
    """Every bundled scenario on its own grid, reproduce's and compare's, continuous and sampled at 1 ms."""
    for name in list_scenarios():
        for overrides in ([], ["controller.sample_time=0.001"]):
            config = load_scenario(name, overrides)
            controller = build_controller(config, build_plant(config))
            assert controller.loop_frequency is not None, name
            for step in (config.solver.output_step, REPRODUCE_OUTPUT_STEP, COMPARE_OUTPUT_STEP):
                assert sampling_warnings(step, controller.sample_time, controller.loop_frequency) == [], (name, step)


def test_a_mistyped_sample_time_runs_with_its_warning_first_and_the_same_numbers():
    """controller.sample_time = 1 (s for ms) on the fast servo: ω·T = 53 ≫ 1; the run goes on (the warning is
    text only), and run.json keeps the line."""
    config = load_scenario("fast", ["controller.sample_time=1", "solver.t_end=0.2"])
    result = run(config)
    assert result.warnings[0].startswith("controller.sample_time = 1 s is longer than 1/ω = 0.01875 s")
    kinds = [w.kind for w in result.warning_records()]
    assert kinds[0] == "sample_time" and "output_step" not in kinds
    sensible = run(load_scenario("fast", ["controller.sample_time=0.001", "solver.t_end=0.2"]))
    assert not {w.kind for w in sensible.warning_records()} & set(SAMPLING_KINDS)
    record = result.run_record()
    assert record["warnings"][0] == result.warnings[0] and record["warning_kinds"] == kinds


def test_flexarm_run_says_a_mistyped_output_step(tmp_path, capsys):
    code = main(["run", "fast", "--set", "solver.output_step=2", "--set", "solver.t_end=4", "--out",
                 str(tmp_path / "run"), "--no-figures", "--quiet"])
    out = capsys.readouterr().out
    assert code == 0
    lines = [x for x in out.splitlines() if x.startswith("warning: solver.output_step = 2 s is longer than the period")]
    assert len(lines) == 1 and "53.33 rad/s (8.488 Hz)" in lines[0] and "within 2 s" in lines[0]
    code = main(["run", "fast", "--set", "solver.t_end=0.5", "--out", str(tmp_path / "ok"), "--no-figures",
                 "--quiet"])
    assert code == 0 and "warning: solver.output_step" not in capsys.readouterr().out


def test_compare_repeats_every_kind_of_its_runs_warnings_once_with_its_controllers():
    """Selected by kind, not by wording: the sampling warnings, an angle's, r beyond L2 and a sentence without a
    kind (a run.json of an earlier flexarm) are each repeated once, with the controllers that gave it; a kind
    whose sentences differ (each run's time of the exit) is one line, the first controller's sentence and how
    many there are.  (Before the kinds, compare picked the sampling warnings by their text's prefix: the
    angle's and the others were never repeated.)"""
    step = sampling_warnings(2.0, None, 53.3)
    angle = [RunWarning("angle_turns", "initial.theta = 30 rad is 4.77 turns; angles are in radians (30° = 0.5236 rad)")]

    def exits(*times):
        return [RunWarning("geometry_exit", f"protruding length r exceeded L2 = 2 m at t = {t} s") for t in times]

    def result(records, texts=()):
        r = SimulationResult(data={"t": np.zeros(1)}, units={"t": "s"}, warnings=list(texts))
        r.add_warnings(records)
        return r

    runs = {"servo": result(step + angle + exits(0.8)), "servo+zvd": result(step + exits(0.9)), "lqr": result([]),
            "lqg": result(angle + exits(0.1, 0.8), ["r exceeded L2"])}
    assert warning_sentences(runs) == [
        f"warning (servo, servo+zvd): {step[0].text}",
        f"warning (servo, lqg): {angle[0].text}",
        f"warning (servo, servo+zvd, lqg): {exits(0.8)[0].text} (servo's; 3 different sentences of this kind in "
        "all, each run's own in nominal/records.jsonl)",
        "warning (lqg): r exceeded L2"]


def test_run_json_keeps_the_sentences_and_gives_their_kinds_beside_them(tmp_path):
    """run.json's warnings stay the list of sentences; warning_kinds gives each one's kind, and load_run reads
    them back; a run.json written before the kinds (no warning_kinds) still loads, its sentences of kind 'other'."""
    import json

    from flexarm.results import load_run

    r = SimulationResult(data={"t": np.zeros(2), "r": np.ones(2)}, units={"t": "s", "r": "m"}, warnings=["as text"])
    r.add_warnings(sampling_warnings(2.0, None, 53.3), first=True)
    r.save(tmp_path / "run")
    record = json.loads((tmp_path / "run" / "run.json").read_text())
    assert record["warnings"] == [sampling_warnings(2.0, None, 53.3)[0].text, "as text"]
    assert record["warning_kinds"] == ["output_step", "other"] and "warning_kinds" not in load_run(tmp_path / "run").metadata
    assert [(w.kind, w.text) for w in load_run(tmp_path / "run").warning_records()] == list(
        zip(record["warning_kinds"], record["warnings"]))
    del record["warning_kinds"]  # an earlier flexarm's run.json
    (tmp_path / "run" / "run.json").write_text(json.dumps(record))
    old = load_run(tmp_path / "run")
    assert old.warnings == record["warnings"] and [w.kind for w in old.warning_records()] == ["other", "other"]


def _sampled_rigid_axis_radius(m, zeta, omega, ki, T):
    """Spectral radius of one servo axis sampled at T on its rigid model m ẍ = u: the plant under a held u
    (exact zero-order hold of ẋ = v, v̇ = u/m), the integrator z_{k+1} = z_k − T x_k, u_k = −m ω² x_k − 2ζωm v_k + k_I z_k."""
    Ad = np.array([[1.0, T], [0.0, 1.0]])
    Bd = np.array([[T * T / (2 * m)], [T / m]])
    K = np.array([[-m * omega**2, -2 * zeta * omega * m, ki]])
    A = np.zeros((3, 3))
    A[:2] = np.hstack([Ad, np.zeros((2, 1))]) + Bd @ K
    A[2] = [-T, 0.0, 1.0]
    return float(np.max(np.abs(np.linalg.eigvals(A))))


@pytest.mark.parametrize("name", ["base", "fast"])
def test_the_sample_time_bound_lies_below_where_the_fastest_sampled_axis_goes_unstable(name):
    """ω·T = 1 of the fastest pole: every axis of the servo sampled on its rigid model is still stable (the bound
    warns of a mistake, not of a merely coarse grid); at ω·T = 2 the fastest axis is unstable (the run diverges:
    fast at T = 30 ms), so a warning that says 'may be unstable' comes before it."""
    config = load_scenario(name)
    servo = build_controller(config, build_plant(config))
    w = servo.loop_frequency
    axes = list(zip(servo.nominal_inertia, servo.zeta, servo.omega, servo.ki))
    assert all(_sampled_rigid_axis_radius(*a, T=1.0 / w) < 1.0 for a in axes)
    assert max(_sampled_rigid_axis_radius(*a, T=2.0 / w) for a in axes) > 1.0


def test_a_start_or_reference_angle_beyond_a_turn_runs_with_its_warning():
    """initial.theta = 30 (degrees typed for radians) is a valid pose: the run says it is 4.77 turns and what
    30 degrees would be, and goes on with the same numbers; no bundled scenario's angles warn."""
    from flexarm.runner import angle_warnings

    for name in list_scenarios():
        assert angle_warnings(load_scenario(name)) == [], name
    config = load_scenario("fast", ["initial.theta=30", "reference.phi=-90", "solver.t_end=0.05"])
    found = angle_warnings(config)
    assert [w.text for w in found] == [
        "initial.theta = 30 rad is 4.77 turns; angles are in radians (30° = 0.5236 rad)",
        "reference.phi = -90 rad is 14.3 turns; angles are in radians (-90° = -1.571 rad)"]
    assert [w.kind for w in found] == ["angle_turns"] * 2
    assert [dict(w.quantities) for w in found] == [{"initial.theta": 30.0}, {"reference.phi": -90.0}]
    result = run(config)
    assert result.warning_records()[:2] == found
    assert result.run_record()["warnings"][:2] == [w.text for w in found]


def _joint_integrator_loop(A, B, K, T=None):
    """The design arm's loop with the LQR's integrators of the joint errors, closed by python-control: the plant
    x (continuous, or its zero-order hold at T), z' = −x_joint (z_{k+1} = z_k − T x_joint), u = −K [x; z]."""
    import control

    nx = A.shape[0]
    S = np.zeros((3, nx))
    S[:, :3] = np.eye(3)
    if T is None:
        Aa = np.block([[A, np.zeros((nx, 3))], [-S, np.zeros((3, 3))]])
        Ba = np.vstack([B, np.zeros((3, 3))])
        loop = control.ss(Aa, Ba, np.eye(nx + 3), np.zeros((nx + 3, 3)))
    else:
        d = control.sample_system(control.ss(A, B, np.eye(nx), np.zeros((nx, 3))), T, method="zoh")
        Aa = np.block([[np.asarray(d.A), np.zeros((nx, 3))], [-T * S, np.eye(3)]])
        Ba = np.vstack([np.asarray(d.B), np.zeros((3, 3))])
        loop = control.ss(Aa, Ba, np.eye(nx + 3), np.zeros((nx + 3, 3)), T)
    return control.feedback(loop, control.ss([], [], [], np.asarray(K), T if T is not None else 0))


@pytest.mark.parametrize("sample_time", [None, 0.002])
def test_the_lqr_states_its_fastest_closed_loop_pole(sample_time):
    """Before, an LQR or LQG stated no loop_frequency (None), so neither a too long output step nor sample time
    was ever said of it.  Its pole is the fastest of the loop its gains close on the design arm, computed here
    by python-control from the linearization and the gains the controller runs (run.json's K), a sampled one
    as abs(ln z)/T; beam modes the gains move (base, fast: 438 -> 600 rad/s) count."""
    from flexarm.design.model import design_linearization

    overrides = ["controller.type=lqr"] + ([f"controller.sample_time={sample_time}"] if sample_time else [])
    config = load_scenario("fast", overrides)
    lqr = build_controller(config, build_plant(config))
    arm = design_linearization(config)
    loop = _joint_integrator_loop(arm.A, arm.B, lqr.describe()["lqr"]["K"], sample_time)
    p = np.asarray(loop.poles(), dtype=complex)
    want = np.max(np.abs(p if sample_time is None else np.log(p) / sample_time))
    assert lqr.loop_frequency == pytest.approx(want, rel=1e-6)
    assert lqr.loop_frequency > 2 * config.servo.omega_phi  # a flexible mode moved by the gains, not a joint's pole


def test_the_lqg_states_the_fastest_pole_of_its_loop_with_the_estimator():
    """The LQG's loop: the design arm, the Kalman filter's estimate from the encoders and gauges, the LQR gains on
    it and the integrators, closed as one system by python-control (not by the separation principle)."""
    import control

    from flexarm.design.lqg import kalman_design
    from flexarm.design.model import design_linearization

    config = load_scenario("fast", ["controller.type=lqg"])
    lqg = build_controller(config, build_plant(config))
    arm, d = design_linearization(config), lqg.describe()
    kal = kalman_design(config, linearization=arm)
    A, B, C = arm.A, arm.B, kal.C
    nx, ny = A.shape[0], C.shape[0]
    K, L = np.asarray(d["lqr"]["K"]), np.asarray(d["kalman"]["L"])
    Kx, Kz = K[:, :nx], K[:, nx:]
    S = np.zeros((3, nx))
    S[:, :3] = np.eye(3)
    plant = control.ss(A, B, np.vstack([C, S]), np.zeros((ny + 3, 3)))
    # the controller: x̂' = (A − L C − B K_x) x̂ − B K_z z + L y, z' = −x_joint, u = −K_x x̂ − K_z z
    Ac = np.block([[A - L @ C - B @ Kx, -B @ Kz], [np.zeros((3, nx)), np.zeros((3, 3))]])
    Bc = np.block([[L, np.zeros((nx, 3))], [np.zeros((3, ny)), -np.eye(3)]])
    controller = control.ss(Ac, Bc, np.hstack([-Kx, -Kz]), np.zeros((3, ny + 3)))
    poles = control.feedback(plant, controller, sign=+1).poles()
    assert lqg.loop_frequency == pytest.approx(np.max(np.abs(poles)), rel=1e-6)
    assert lqg.loop_frequency > _lqr_frequency(config)  # the estimator is faster than the regulator here


def _lqr_frequency(config):
    from flexarm.parameters import apply_overrides

    lqr_config = apply_overrides(config, ["controller.type=lqr"])
    return build_controller(lqr_config, build_plant(lqr_config)).loop_frequency


def test_a_too_long_output_step_is_said_of_an_lqr_run():
    """The sampling warning now works for an LQR: the fast case's LQR at solver.output_step = 0.05 s (its
    closed-loop pole at 600 rad/s rings with a period of 10.5 ms) says so; at 2 ms (compare's grid) it does not."""
    lqr = build_controller(load_scenario("fast", ["controller.type=lqr"]))
    assert [w.kind for w in sampling_warnings(0.05, None, lqr.loop_frequency)] == ["output_step"]
    assert sampling_warnings(COMPARE_OUTPUT_STEP, None, lqr.loop_frequency) == []


def test_a_runs_validity_warnings_have_their_kinds():
    """What the events and the validity record warn of is typed where it is found: the fast case's r passes L2
    at t = 0.167 s (the event's kind, geometry_exit; the kernel's events and SciPy's go through one
    integration.HybridIntegration._apply), base-physical's r reference lies beyond its stroke
    (reference_beyond_stroke, first, with the numbers it names)."""
    fast = run(load_scenario("fast", ["solver.t_end=0.2"]))
    assert [w.kind for w in fast.warning_records()] == ["geometry_exit"]
    assert fast.warnings[0].startswith("protruding length r exceeded L2 = 2 m at t = 0.167")
    physical = run(load_scenario("base-physical", ["solver.t_end=0.01", "solver.output_step=0.01"]))
    first = physical.warning_records()[0]
    assert first.kind == "reference_beyond_stroke" and dict(first.quantities) == {"reference.r": 2.0, "stroke_end": 1.9}


def test_a_design_made_in_discrete_time_is_not_warned_of_its_sample_time_an_emulated_one_is():
    """ω·T > 1 says that a continuous design run sampled (the servo's, discretised by zero-order hold) no longer
    describes its loop.  An LQR or LQG designed sampled (dlqr/dlqe) has the hold in its model: at the fast
    scenario's 1 ms its fastest pole (the LQG's filter, ≈1150 rad/s) gives ω·T > 1, and no such warning is due
    (before: "the continuous design no longer describes the sampled loop, which may be unstable").  The output
    step's warning is the same for both: the samples cannot show a pole whatever designed it."""
    config = load_scenario("fast", ["controller.type=lqg", "controller.sample_time=0.001"])
    lqg = build_controller(config, build_plant(config))
    assert lqg.sampled_design and lqg.loop_frequency * 0.001 > 1
    assert [w.kind for w in sampling_warnings(0.05, 0.001, lqg.loop_frequency, lqg.sampled_design)] == ["output_step"]
    # the servo sampled at the same ω·T (an emulated design): warned
    servo_config = load_scenario("fast", ["controller.sample_time=0.001"])
    servo = build_controller(servo_config, build_plant(servo_config))
    assert not servo.sampled_design
    T = 1.5 / servo.loop_frequency
    assert [w.kind for w in sampling_warnings(1e-4, T, servo.loop_frequency, servo.sampled_design)] == ["sample_time"]


def test_the_turns_text_reads_a_number_as_degrees_only_where_it_could_be_degrees():
    from flexarm.labels import turns_text

    assert turns_text("initial.theta =", 6.28) == ""  # within one turn (2π = 6.2832 rad)
    assert turns_text("initial.theta =", 360.0) == (
        "initial.theta = 360 rad is 57.3 turns; angles are in radians (360° = 6.283 rad)")
    assert turns_text("--theta", -361.0) == "--theta -361 rad is 57.5 turns; angles are in radians"
    # a remedy (a data column's unit) is said with the degrees' reading, and only where that is said
    assert turns_text("peak theta =", -30.0, remedy="give unit = 'deg'") == (
        "peak theta = -30 rad is 4.77 turns; angles are in radians (-30° = -0.5236 rad); if it is in degrees, "
        "give unit = 'deg'")
    assert turns_text("peak theta =", 400.0, remedy="give unit = 'deg'") == (
        "peak theta = 400 rad is 63.7 turns; angles are in radians")
    assert turns_text("peak theta =", 6.0, remedy="give unit = 'deg'") == ""


def test_the_milliseconds_hint_is_given_only_where_the_number_reads_as_milliseconds():
    # ω = 40 rad/s: period 0.157 s, 1/ω = 0.025 s. 5 (s) as milliseconds would be inside both bounds: a slip;
    # 0.5 s is beyond them but is no millisecond count; 500 s as milliseconds (0.5 s) would still be beyond
    w = 40.0
    slip = sampling_warnings(5.0, 5.0, w)
    assert [x.text.endswith("(seconds for milliseconds?)") for x in slip] == [True, True]
    for value in (0.5, 500.0):
        assert not any("milliseconds" in x.text for x in sampling_warnings(value, value, w)), value
