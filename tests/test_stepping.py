"""The arm stepped from outside (flexarm.SimulatedArm): the same trajectories as whole runs, exact resets and
saved states, seeded observations, stops with a reason and clear errors for bad inputs.

Tolerances: two DOP853 integrations of the same trajectory with different step sequences (a whole run, and one
restarted at every control step) differ by the integrator's local errors, ~rtol = 1e-8 relative per unit time
of the arm's motion; 1e-6 of each coordinate's range (with a floor at the absolute tolerance) bounds that with
room, and is far below what a wrong held input or a lost event gives (1e-3 or more).
"""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.analysis.metrics import run_metrics
from flexarm.errors import ParameterError
from flexarm.runner import build_controller, run
from flexarm.scenarios import load_scenario
from flexarm.stepping import ArmState, SimulatedArm

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

DT = 1e-3


def _states(result):
    names = list(result.metadata["coordinates"])
    return np.column_stack([result[n] for n in names] + [result[n + "_dot"] for n in names])


def _close(stepped, whole, rel=1e-6, floor=1e-9):
    """Every coordinate and rate within rel x its range over the run (or the floor)."""
    scale = np.maximum(np.abs(whole).max(axis=0), 1.0e-3)
    err = np.abs(stepped - whole).max(axis=0)
    assert np.all(err <= rel * scale + floor), (err, scale)


def _stepped_states(arm, times, inputs=None):
    out = []
    for t in times[1:]:
        arm.advance_to(t, inputs)
        out.append(arm.x[: 2 * arm.dof])
    return np.array(out)


@pytest.fixture(scope="module")
def base():
    return load_scenario("base", ["solver.t_end=0.4", "solver.output_step=0.01"])


@pytest.fixture(scope="module")
def whole(base):
    return run(base)


def test_internal_controller_stepped_equals_the_whole_run(base, whole):
    """inputs = 'none': the configured servo inside, advanced in 10 ms steps (each a restart of the kernel)."""
    arm = SimulatedArm(base, inputs="none")
    assert arm.backend == "compiled" and arm.input_names == ()
    _close(_stepped_states(arm, whole.t), _states(whole)[1:])


def test_held_reference_equals_the_whole_run(base, whole):
    """inputs = 'reference': the servo follows the caller's held reference (here the configured step)."""
    arm = SimulatedArm(base, inputs="reference")
    assert arm.input_names == ("ref_r", "ref_theta", "ref_phi")
    _close(_stepped_states(arm, whole.t, arm.config_reference()), _states(whole)[1:])


def test_zero_residual_equals_the_whole_run(base, whole):
    arm = SimulatedArm(base, inputs="residual")
    _close(_stepped_states(arm, whole.t, np.zeros(3)), _states(whole)[1:])


def test_a_recorded_stepped_run_is_judged_as_flexarm_run(base, whole):
    """reset(record=True) + result(): flexarm run's columns, and the figures of merit of flexarm compare
    (run_metrics) equal to the whole run's to solver tolerance."""
    arm = SimulatedArm(base, inputs="none")
    arm.reset(record=True)
    for t in whole.t[1:]:
        arm.advance_to(t)
    stepped = arm.result()
    assert list(stepped.columns) == list(whole.columns) and stepped.status == "completed"
    np.testing.assert_allclose(stepped.t, whole.t, rtol=0, atol=1e-12)
    for name in ("tip_x", "tip_y", "tip_z", "F_c", "T_c_theta", "T_c_phi", "energy_total"):
        scale = max(np.abs(whole[name]).max(), 1e-3)
        assert np.abs(stepped[name] - whole[name]).max() <= 1e-6 * scale, name
    mine, theirs = run_metrics(stepped, base), run_metrics(whole, base)
    for key in ("tip_peak_total", "tip_late_rms", "tip_final_error", "peak_F_c", "peak_T_c_phi", "overshoot_r"):
        assert mine[key] == pytest.approx(theirs[key], rel=1e-6, abs=1e-9), key
    with pytest.raises(ParameterError, match="record=True"):
        SimulatedArm(base, inputs="none").result()


def test_servo_outside_equals_flexarm_run_of_the_sampled_servo():
    """The caller runs flexarm's sampled servo (update at t_k, output held for T) and holds its efforts; the
    whole run samples the same servo with the same T."""
    T = 2e-3
    config = load_scenario("base", ["solver.t_end=0.2", f"controller.sample_time={T}", f"solver.output_step={T}"])
    whole = run(config)
    with pytest.warns(UserWarning, match="does not read controller.sample_time"):  # (this caller reads it)
        arm = SimulatedArm(config, inputs="efforts")
    servo = build_controller(config, arm.plant)
    assert servo.sample_time == T
    z = servo.initial_state()
    d = arm.dof
    out = []
    for k in range(len(whole.t) - 1):
        x = arm.x
        z = servo.update(k * T, x[:d], x[d : 2 * d], z, arm.acceleration())
        arm.step(servo.output(k * T, x[:d], x[d : 2 * d], z), T)
        out.append(arm.x[: 2 * d])
    _close(np.array(out), _states(whole)[1:])


def test_sampled_internal_controller_equals_the_whole_run():
    """A sampled servo inside, stepped at half its sample time: its updates happen at its instants."""
    config = load_scenario("base", ["solver.t_end=0.2", "controller.sample_time=0.002", "solver.output_step=0.002"])
    whole = run(config)
    arm = SimulatedArm(config, inputs="reference")
    times = np.arange(1, 201) * DT
    out = {}
    for t in times:
        arm.advance_to(t, arm.config_reference())
        out[round(t, 9)] = arm.x[: 2 * arm.dof]
    stepped = np.array([out[round(t, 9)] for t in whole.t[1:]])
    _close(stepped, _states(whole)[1:])


def test_fast_path_takes_the_steps_of_the_full_driver(base):
    """The resumed kernel (one call per step) and the full driver (_segment) give the same bits."""
    runs = []
    for fast in (True, False):
        arm = SimulatedArm(base, inputs="efforts")
        arm.run.fast = fast
        for k in range(150):
            arm.step(np.array([3.0 * np.sin(0.05 * k), 0.2, -0.1]), DT)
        runs.append((arm.x, arm.run.steps_seen, arm.run.h_next))
    assert np.array_equal(runs[0][0], runs[1][0]) and runs[0][1:] == runs[1][1:]


def test_a_reset_primes_the_first_step_with_the_full_drivers_steps(base):
    """A reset from a start seen before resumes the kernel at the first step (SteppedCompiled.prime: the witness
    signs of the earlier start, no Python evaluation): the same bits as the first start's full driver, and as the
    full driver from the primed start."""
    u = [np.array([4.0 * np.cos(0.2 * k), -0.3, 0.2]) for k in range(12)]
    arm = SimulatedArm(base, inputs="efforts")
    assert not arm.run.resumable  # the first start: the full driver reads the signs
    runs = []
    for case in ("first start", "primed", "primed, full driver"):
        if case != "first start":
            arm.reset()
            assert arm.run.resumable and arm.run.end_state is not None
            if case == "primed, full driver":
                arm.run.resumable = False
        for k, uk in enumerate(u):
            arm.step(uk, DT)
            if k == 0:
                first = (arm.x, arm.run.statistics()["steps"], arm.run.h_next)
        runs.append((first, arm.x, arm.run.steps_seen, arm.run.h_next, list(arm.run.signs)))
    for other in runs[1:]:
        assert np.array_equal(other[0][0], runs[0][0][0]) and other[0][1:] == runs[0][0][1:]
        assert np.array_equal(other[1], runs[0][1]) and other[2:] == runs[0][2:]
    # randomised starts: each read by the full driver once, the kept ones bounded
    from flexarm.stepping.integration import START_SIGNS_KEPT

    start = arm._x_config[: 2 * arm.dof]
    for j in range(START_SIGNS_KEPT + 4):
        arm.reset(state=start + 1e-4 * (j + 1) * (np.arange(start.size) == 0))
        assert not arm.run.resumable
        arm.step(u[0], DT)
    assert len(arm._start_signs) == START_SIGNS_KEPT


def test_fixed_steps_are_an_explicit_option_with_a_small_error(base):
    """fixed_step = h: exactly dt/h DOP853 steps per control step (no error control), the tip within 1e-8 m of
    the adaptive steps' on a gentle input over 0.3 s (the tip moves ~3 cm; seen: 1.3e-10 m at h = 1 ms, 4e-12 m
    at 0.5 ms); the default stays
    adaptive; bad values and other paths are refused."""
    u = np.array([[3.0 * np.sin(0.05 * k), 0.2, -0.1] for k in range(300)])
    adaptive = SimulatedArm(base, inputs="efforts")
    assert adaptive.fixed_step is None
    ends = {}
    for h in (None, DT, DT / 2):
        arm = SimulatedArm(base, inputs="efforts", fixed_step=h)
        steps = []
        for uk in u:
            before = arm.run.statistics()["steps"]
            arm.step(uk, DT)
            steps.append(arm.run.statistics()["steps"] - before)
        if h is not None:
            assert set(steps) == {round(DT / h)}, (h, set(steps))
        ends[h] = arm.tip.position(arm.x[: arm.dof])
    travel = np.linalg.norm(ends[None] - SimulatedArm(base, inputs="efforts").observe().tip)
    assert travel > 0.02
    for h in (DT, DT / 2):
        assert 0 < np.linalg.norm(ends[h] - ends[None]) < 1e-8
    for bad in (0.0, -1e-3, float("nan"), True):
        with pytest.raises(ParameterError, match="fixed_step"):
            SimulatedArm(base, inputs="efforts", fixed_step=bad)
    with pytest.raises(ParameterError, match="compiled kernel"):
        SimulatedArm(load_scenario("base", ["solver.backend=reference"]), inputs="efforts", fixed_step=DT)


def test_reset_and_saved_states_restore_exactly(base):
    arm = SimulatedArm(base, inputs="efforts")
    u = [np.array([5.0 * np.cos(0.1 * k), 0.1, 0.2]) for k in range(120)]
    first = arm.reset(seed=3)
    for k in range(60):
        arm.step(u[k], DT)
    saved = arm.get_state()
    assert isinstance(saved, ArmState) and saved.t == pytest.approx(0.06)
    for k in range(60, 120):
        arm.step(u[k], DT)
    end = arm.x
    again = arm.reset(seed=3)
    np.testing.assert_array_equal(again.sensors, first.sensors)
    for k in range(120):
        arm.step(u[k], DT)
    np.testing.assert_array_equal(arm.x, end)
    for _ in range(2):  # a saved state restores as often as asked
        arm.set_state(saved)
        assert arm.t == saved.t
        for k in range(60, 120):
            arm.step(u[k], DT)
        np.testing.assert_array_equal(arm.x, end)
    arm.reset(state=saved)
    assert arm.t == saved.t


def test_observations_are_seeded_and_read_the_sensors():
    # the observed sensors' noise needs no controller.sample_time (no servo runs with held efforts; the caller's
    # loop samples the sensors), though flexarm run's configuration refuses it with a continuous controller
    noisy = {"encoder_noise_r": 1e-4, "strain_resolution": 1e-6, "accelerometer_noise": 0.01}
    config = load_scenario("base", ["solver.t_end=0.2"])
    with pytest.raises(ParameterError, match="controller.sample_time"):
        load_scenario("base", ["sensors.encoder_noise_r=1e-4"])
    with pytest.raises(ParameterError, match="unknown"):
        SimulatedArm(config, inputs="efforts", sensors={"encoder_noise_x": 1e-4})
    with pytest.raises(ParameterError, match="encoder_noise_r"):
        SimulatedArm(config, inputs="efforts", sensors={"encoder_noise_r": -1.0})
    arm = SimulatedArm(config, inputs="efforts", seed=7, sensors=noisy)
    assert arm.sensor_settings.encoder_noise_r == 1e-4 and config.sensors.encoder_noise_r == 0.0

    def rollout(seed):
        arm.reset(seed=seed)
        out = []
        for k in range(20):
            arm.step(np.array([2.0, 0.1, 0.1]), DT)
            out.append(arm.observe().sensors)
        assert np.array_equal(arm.observe().sensors, out[-1])  # the same step observed twice
        return np.array(out)

    a, b, c = rollout(7), rollout(7), rollout(8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    obs = arm.observe()
    r = obs.sensor("r")
    assert abs(r - obs.q[0]) < 6e-4 and r != obs.q[0]  # noise of 1e-4 m
    eps = obs.sensor("strain_V")
    assert eps == pytest.approx(round(eps / 1e-6) * 1e-6, abs=1e-15)  # quantized to 1e-6
    np.testing.assert_allclose(obs.tip, arm.plant.tip_position(obs.q), rtol=1e-14, atol=1e-15)
    # the ideal channels are the sensors' own measure
    from flexarm.sensors import RootStrainGauges, TipAccelerometer

    qdd = arm.acceleration()
    ideal = arm.sensors.ideal(obs.t, obs.q, obs.qd, qdd)
    gauges = RootStrainGauges(arm.plant.modes, arm.sensor_settings.strain_half_depth)
    np.testing.assert_allclose(ideal[6:8], gauges.measure(obs.t, obs.q, obs.qd), rtol=1e-13)
    np.testing.assert_allclose(ideal[-2:], TipAccelerometer(arm.plant).measure(obs.t, obs.q, obs.qd, qdd),
                               rtol=1e-9, atol=1e-9)


def test_a_diverging_input_stops_with_a_reason():
    arm = SimulatedArm(load_scenario("fast", ["solver.t_end=1.0"]), inputs="efforts")
    for _ in range(1000):
        arm.step(np.array([400.0, 15.0, 50.0]), DT)  # full effort, held: the arm runs out of its model
        if not arm.running:
            break
    assert arm.status in ("failed", "diverged") and arm.message
    obs = arm.observe()
    assert obs.status == arm.status and obs.validity["stop"]["message"] == arm.message
    t = arm.t
    arm.step(np.zeros(3), DT)  # after the stop the arm stays where it stopped
    assert arm.t == t
    # after the stop a bad time is still refused, as step's bad dt is (advance_to returned silently on
    # t = nan, t before the time reached or t past MAX_TIME once the arm had stopped)
    for bad in (np.nan, 0.0, 2e6, "1"):
        with pytest.raises(ParameterError, match=r"t = .* is out of range: must be finite, >= the time reached"):
            arm.advance_to(bad, np.zeros(3))
    arm.advance_to(t + DT, np.zeros(3))
    assert arm.t == t


@pytest.mark.parametrize("bad, words", [
    (np.zeros(2), "shape"), ([1.0, 2.0, np.nan], "not finite"), (["a", "b", "c"], "real numbers"),
    (np.array([1j, 0, 0]), "real numbers"), (None, "holds 3 inputs"), ([[1.0, 2.0, 3.0]], "shape"),
])
def test_bad_inputs_get_a_clear_error(base, bad, words):
    arm = SimulatedArm(base, inputs="efforts")
    with pytest.raises(ParameterError, match=words):
        arm.step(bad, DT)
    with pytest.raises(ParameterError, match="dt"):
        arm.step(np.zeros(3), 0.0)
    with pytest.raises(ParameterError, match="inputs = 'torque'"):
        SimulatedArm(base, inputs="torque")
    arm.reset()
    with pytest.raises(ParameterError, match=r"^record = 'no' is invalid: must be true or false"):
        arm.reset(record="no")  # (was taken as true: the steps were recorded)


def test_a_step_is_bounded_by_the_time_a_float_resolves(base):
    """dt = 1e300 at rest jumped to t = 1e300 ("running"), where no later step moves t: a step ends by MAX_TIME and
    is resolved by the time it reaches (1e-4 of dt); the message names dt, its value and the range."""
    from flexarm.stepping.arm import MAX_TIME, STEP_RESOLUTION

    arm = SimulatedArm(base, inputs="efforts")
    for dt in (1e300, MAX_TIME * 1.5, -1.0, np.inf, np.nan):
        with pytest.raises(ParameterError, match=r"dt = .* is out of range: must be > 0 s and finite and "
                                                 r"<= 1000000 s"):
            arm.step(np.zeros(3), dt)
    for dt in ("1e-3", None, True, np.array([1e-3])):  # (no numbers: "invalid", not "out of range")
        with pytest.raises(ParameterError, match=r"^dt = .* is invalid: must be > 0 s and finite and <= 1000000 s"):
            arm.step(np.zeros(3), dt)
    assert arm.t == 0.0 and arm.steps == 0
    with pytest.raises(ParameterError, match=r"horizon = 1e\+300 is out of range: must be > 0 s and <= 1e\+06 s"):
        SimulatedArm(base, inputs="efforts", horizon=1e300)
    with pytest.raises(ParameterError, match=r"t = 2000000.0 is out of range: .* <= 1e\+06 s"):
        arm.advance_to(2 * MAX_TIME, np.zeros(3))
    arm.advance_to(0.01, np.zeros(3))
    # 0.01 + 1e-17 == 0.01: the step would not move t; nor would 1e-13 (2.2e-14 s was allowed below t = 1 s: the
    # integration takes a time within GRID_TOL = 1e-12 s of its target as reached, the step counted, t unchanged)
    for dt in (1e-17, 1e-13):
        with pytest.raises(ParameterError, match=rf"dt = {dt:g} is out of range from t = 0.01 s: .* >= 2.2e-12 s "
                                                 r"\(a step within 1e-12 s of its end does not move t\)"):
            arm.step(np.zeros(3), dt)
    assert STEP_RESOLUTION * 3600 < 1e-8  # after an hour a 100 MHz loop's step still passes
    arm.step(np.zeros(3), 1e-8)
    assert arm.t == pytest.approx(0.01 + 1e-8, abs=1e-16)


def test_end_stops_act_as_in_flexarm_run():
    """Elastic end stops (their contact events are Python's: the compiled-rhs path): the fast servo drives r
    into the upper stop, bounces and comes to rest on it; the stepped run meets it when the whole run does."""
    config = load_scenario("fast", ["solver.t_end=0.3", "axes.r.end_stop=elastic", "axes.r.stroke=[0.1, 1.2]",
                                    "solver.output_step=0.01"])
    whole = run(config)
    arm = SimulatedArm(config, inputs="none")
    assert arm.backend == whole.solver_stats["backend"]
    _close(_stepped_states(arm, whole.t), _states(whole)[1:], rel=1e-5)
    contacts = [e["time"] for e in whole.events if e["kind"] == "end_stop_contact"]
    stepped = [e["time"] for e in arm.records if e["kind"] == "end_stop_contact"]
    assert contacts and stepped == pytest.approx(contacts, abs=1e-6)


def test_a_stick_slip_screw_locks_and_breaks_away_as_in_flexarm_run():
    """A leadscrew with a breakaway force (axes.r.lock_threshold: events that switch the drive's mode,
    on the compiled kernel): stepped in 10 ms steps, the screw locks and breaks away at the whole run's instants
    and the trajectory is the whole run's."""
    config = load_scenario("fast", ["axes.r.lock_threshold=10", "solver.t_end=0.5", "solver.output_step=0.01"])
    whole = run(config)
    arm = SimulatedArm(config, inputs="none")
    _close(_stepped_states(arm, whole.t), _states(whole)[1:])
    mine, theirs = ([(e["kind"], e["time"]) for e in events if e["kind"].startswith("screw_")]
                    for events in (arm.records, whole.events))
    assert [k for k, _ in theirs] == ["screw_locks", "screw_breakaway"]
    assert [k for k, _ in mine] == [k for k, _ in theirs]
    assert [t for _, t in mine] == pytest.approx([t for _, t in theirs], abs=1e-9)


def test_structural_damping_acts_as_in_flexarm_run():
    """Modal structural damping (arm.damping_ratio, a force element the kernel evaluates): the stepped run is the
    whole run's, and the damping shows (the tip's late vibration is smaller than undamped)."""
    damped = load_scenario("base", ["solver.t_end=0.4", "solver.output_step=0.01", "arm.damping_ratio=0.05"])
    whole = run(damped)
    arm = SimulatedArm(damped, inputs="none")
    assert arm.backend == whole.solver_stats["backend"] == "compiled"
    _close(_stepped_states(arm, whole.t), _states(whole)[1:])
    undamped = run(load_scenario("base", ["solver.t_end=0.4", "solver.output_step=0.01"]))
    late = whole.t > 0.2
    assert np.abs(whole["q11_dot"][late]).max() < 0.5 * np.abs(undamped["q11_dot"][late]).max()  # the first mode


def test_a_stepped_arm_says_its_configurations_warnings_once_at_construction():
    """initial.theta = 30 (degrees typed for radians) and a sample time of 1 s (for 1 ms) with the servo inside:
    flexarm run warns of both, and so does the stepped arm, as a UserWarning each when it is built and in
    ``arm.warnings`` (typed) and its result's warnings; the output step, which a stepped arm does not sample at,
    is not said.  Before, a stepped arm said nothing of them."""
    import warnings

    config = load_scenario("fast", ["initial.theta=30", "controller.sample_time=1", "solver.output_step=2"])
    with pytest.warns(UserWarning) as caught:
        arm = SimulatedArm(config, inputs="none")
    said = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    assert [w.kind for w in arm.warnings] == ["sample_time", "angle_turns"]
    assert said == [w.text for w in arm.warnings] and said[1].startswith("initial.theta = 30 rad is 4.77 turns")
    arm.reset(record=True)
    arm.step(None, 1e-3)
    assert arm.result().warning_records()[:2] == list(arm.warnings)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a configuration that warns of nothing: no warning
        assert SimulatedArm(load_scenario("fast"), inputs="efforts").warnings == ()


def test_an_arm_driven_by_efforts_says_once_which_given_settings_only_a_controller_reads():
    """With inputs="efforts" no controller runs inside, so a sample time, a shaper, a motion profile or another
    controller's weights given in the configuration change nothing: one warning (kind ``unread_settings``) names
    each with its value; before, such an arm said only its angle warnings.  With the controller inside the profile
    is read, and nothing is said; the [servo] gains (every scenario's, the fast scenario's the environments'
    default configuration) are not named."""
    import warnings

    given = ["controller.sample_time=0.001", "shaper.type=zv", "reference.profile=minimum_jerk",
             "reference.duration=0.5", "lqr.tip_scale=0.01", "initial.theta=30"]
    config = load_scenario("fast", given)
    with pytest.warns(UserWarning) as caught:
        arm = SimulatedArm(config, inputs="efforts")
    assert [w.kind for w in arm.warnings] == ["angle_turns", "unread_settings"]
    assert [str(w.message) for w in caught if issubclass(w.category, UserWarning)] == [w.text for w in arm.warnings]
    unread = arm.warnings[1]
    assert unread.text.startswith("an arm driven by the caller's efforts (inputs = 'efforts': no controller inside) "
                                  "does not read ")
    for said in ("controller.sample_time = 0.001", "shaper.type = 'zv'", "reference.profile = 'minimum_jerk'",
                 "reference.duration = 0.5", "lqr.tip_scale = 0.01"):
        assert said in unread.text
    assert "servo." not in unread.text and "initial." not in unread.text and "reference.theta" not in unread.text
    assert unread.quantities == {"controller.sample_time": 0.001, "reference.duration": 0.5, "lqr.tip_scale": 0.01}
    profile = load_scenario("fast", given[2:4])  # (a sampled or shaped servo costs seconds to build the first time)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert SimulatedArm(profile, inputs="none").warnings == ()  # the servo inside follows the profile
        assert SimulatedArm(load_scenario("fast", ["servo.omega_r=30"]), inputs="efforts").warnings == ()
    with pytest.warns(UserWarning, match="does not read reference.profile = 'minimum_jerk', reference.duration"):
        SimulatedArm(profile, inputs="efforts")
