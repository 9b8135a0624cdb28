"""The listing's leadscrew (``lock_threshold`` F_b = 0: locked exactly when u = 0) under a held input.

A held input that jumps to u = 0 (a stepped arm's efforts, an RL agent's zero action) locks the screw over an
interval: the moving axis stops there (the screw takes its momentum, a ``screw_locks`` record) and, when a
torque T turns it again, starts from rest, θ(t) = ½ (T/D) t² with D(r) of eq. 42 (docs/model.md, "Axis
drives"). The rate used to stay in the state while the axis was held and came back with the next torque.
"""

import warnings

import numpy as np
import pytest

from flexarm.parameters import apply_overrides
from flexarm.scenarios import load_scenario
from flexarm.stepping import SimulatedArm

STEP = 1e-3  # s
TORQUE = 1e-6  # N·m, far below anything that moves the axis noticeably in 10 ms but for the stale rate


def _arm(*overrides):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return SimulatedArm(apply_overrides(load_scenario("fast"), list(overrides)), inputs="efforts")


def _pivot_inertia(a, r):
    """D(r) of eq. 42 from the arm's masses and lengths ``a`` at extension r (m; docs/model.md), kg·m²."""
    return a.m1 * a.L1**2 / 3 + a.m2 * a.L2**2 / 12 + a.m2 * (a.L1 + r - a.L2 / 2) ** 2 + a.mp * (a.L1 + r) ** 2


def _spin(arm, rate=1.0):
    """Reset the arm with θ̇ = ``rate`` (rad/s), everything else as the configuration starts."""
    d = arm.dof
    x = np.array(arm.x[: 2 * d])
    x[d + 1] = rate
    arm.reset(state=x)
    return d


@pytest.mark.parametrize("backend", ["compiled", "reference"])
def test_a_held_zero_input_stops_the_axis_and_a_torque_turns_it_from_rest(backend):
    arm = _arm(f"solver.backend={backend}")
    assert arm.backend == backend
    d = _spin(arm)
    theta0 = float(arm.x[1])
    for _ in range(10):
        arm.step(np.zeros(3), STEP)
    assert arm.x[d + 1] == 0.0 and arm.x[1] == theta0  # locked at once, where it was
    locks = [e for e in arm.records if e["kind"] == "screw_locks"]
    assert len(locks) == 1 and locks[0]["time"] == 0.0 and locks[0]["rate_before"] == 1.0
    D = _pivot_inertia(arm.config.arm, float(arm.x[0]))
    for _ in range(10):
        arm.step(np.array([0.0, TORQUE, 0.0]), STEP)
    t = 10 * STEP
    assert arm.x[1] - theta0 == pytest.approx(0.5 * TORQUE / D * t**2, rel=1e-6)
    assert arm.x[d + 1] == pytest.approx(TORQUE / D * t, rel=1e-6)
    # a zero action again stops it again
    arm.step(np.zeros(3), STEP)
    assert arm.x[d + 1] == 0.0


def test_the_reset_inputs_lock_nothing_the_first_step_replaces():
    arm = _arm()
    d = _spin(arm)
    for _ in range(5):
        arm.step(np.array([0.0, TORQUE, 0.0]), STEP)
    assert arm.x[d + 1] == pytest.approx(1.0, abs=1e-6) and arm.x[1] == pytest.approx(5 * STEP, rel=1e-6)
    assert not [e for e in arm.records if e["kind"] == "screw_locks"]


def test_a_screw_with_a_breakaway_force_turns_on_until_rest():
    """F_b > 0 (Karnopp): a held |u| < F_b does not stop a moving axis; it locks only where the rate reaches 0."""
    arm = _arm("axes.theta.lock_threshold=1.0")
    d = _spin(arm)
    for _ in range(5):
        arm.step(np.zeros(3), STEP)
    assert arm.x[d + 1] == 1.0 and arm.x[1] == pytest.approx(5 * STEP, rel=1e-9)


@pytest.mark.parametrize("backend", ["compiled", "reference"])
def test_a_sampled_controller_holding_zero_stops_the_axis_it_starts_moving(backend, tmp_path):
    """``flexarm run``: an open-loop table sampled at 1 kHz holds u = 0 for 20 ms from θ̇(0) = 1 rad/s, then T."""
    from flexarm.runner import run

    table = tmp_path / "efforts.csv"
    table.write_text(f"t,F_c,T_c_theta,T_c_phi\n0,0,0,0\n0.02,0,{TORQUE},0\n1,0,{TORQUE},0\n")
    config = apply_overrides(load_scenario("fast"), [
        "controller.type=open-loop", f"feedforward.table={table}", "feedforward.interpolation=previous",
        "controller.sample_time=0.001", "initial.theta_dot=1.0", "solver.t_end=0.04", "solver.output_step=0.001",
        f"solver.backend={backend}"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run(config)
    assert res.status == "completed"
    df = res.to_dataframe()
    held = df.loc[df.index < 0.02 - 1e-9]
    assert (held["theta"] == 0.0).all() and (held["theta_dot"] == 0.0).all()
    locks = [e for e in res.events if e["kind"] == "screw_locks"]
    assert len(locks) == 1 and locks[0]["time"] == 0.0 and locks[0]["rate_before"] == 1.0
    D = _pivot_inertia(config.arm, float(df["r"].iloc[0]))
    assert df["theta"].iloc[-1] == pytest.approx(0.5 * TORQUE / D * 0.02**2, rel=1e-6)


def test_the_environments_zero_action_stops_a_moving_screw_axis():
    """Gymnasium: after steps that keep θ turning (the kernel's fast resume), a zero action stops it."""
    gym = pytest.importorskip("gymnasium")  # noqa: F841 - the environments need it
    from flexarm.envs.arm_env import ReachEnv
    from flexarm.envs.vector import ReachVectorEnv

    spin, stop = np.array([0.0, 1e-9, 0.0]), np.zeros(3)
    env = ReachEnv(overrides=["initial.theta_dot=1.0"], action="efforts", horizon=0.05)
    venv = ReachVectorEnv(2, overrides=["initial.theta_dot=1.0"], action="efforts", horizon=0.05)
    env.reset(seed=0)
    venv.reset(seed=0)
    for action in (spin, spin, spin, stop, stop):
        env.step(action)
        venv.step(np.array([action, spin]))
    env._sync()
    for i in range(2):  # (arm 1's zero F_c, r at rest, stepped in the batch: its bookkeeping lags its kernel)
        venv._sync(i)
    for e, stopped in ((env, True), (venv.envs[0], True), (venv.envs[1], False)):
        d = e.arm.dof
        assert (e.arm.x[d + 1] == 0.0) == stopped
        assert e.arm.x[1] == pytest.approx(3 * STEP if stopped else 5 * STEP, rel=1e-6)


def _table_run(tmp_path, backend, *extra):
    """``flexarm run`` of an open-loop table from θ̇(0) = 1 rad/s: T until ROW, 0 until 0.02 s, T again."""
    from flexarm.runner import run

    table = tmp_path / "efforts.csv"
    T = TABLE_TORQUE
    table.write_text(f"t,F_c,T_c_theta,T_c_phi\n0,0,{T},0\n{ROW},0,0,0\n0.02,0,{T},0\n1,0,{T},0\n")
    config = apply_overrides(load_scenario("fast"), [
        "controller.type=open-loop", f"feedforward.table={table}", "feedforward.interpolation=previous",
        "initial.theta_dot=1.0", "solver.t_end=0.03", "solver.output_step=0.001", f"solver.backend={backend}",
        *extra])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run(config)
    assert res.status == "completed"
    return config, res


ROW = 0.0105  # s: the table's row of zeros, between two output samples (and two sample instants of 1 ms)
TABLE_TORQUE = 0.01  # N·m: θ̈ = T/D ≈ 0.017 rad/s², a motion from rest of ~1 µrad in 10 ms
#: θ's error allowed (rad): the solver's tolerances (fast: rtol 1e-8 on θ ≈ 0.01 rad, the RMS over ~15 states), and
#: the step that ends at the row evaluates its last stage with the row's input (the table is right-continuous).
THETA_TOL = 1e-8


def _held_from(config, res, t_lock):
    """The run locks θ at t_lock (s) and turns it from rest at 0.02 s: the closed forms with a = T/D of eq. 42."""
    df = res.to_dataframe()
    a = TABLE_TORQUE / _pivot_inertia(config.arm, float(df["r"].iloc[0]))
    locks = [e for e in res.events if e["kind"] == "screw_locks"]
    assert len(locks) == 1 and locks[0]["axis"] == "theta" and locks[0]["time"] == pytest.approx(t_lock, abs=1e-15)
    assert locks[0]["rate_before"] == pytest.approx(1.0 + a * t_lock, rel=1e-9)
    held = df.loc[(df.index >= t_lock) & (df.index < 0.02 - 1e-9)]
    theta_lock = t_lock + 0.5 * a * t_lock**2
    assert len(held) >= 8 and (held["theta_dot"] == 0.0).all()
    assert (held["theta"] == held["theta"].iloc[0]).all()
    assert held["theta"].iloc[0] == pytest.approx(theta_lock, abs=THETA_TOL)
    # from rest at 0.02 s (the stale rate of 1 rad/s would have added 10 mrad by 0.03 s)
    assert df["theta"].iloc[-1] - held["theta"].iloc[0] == pytest.approx(0.5 * a * 0.01**2, abs=THETA_TOL / 10)
    return df


def test_a_continuous_controllers_zero_order_hold_row_of_zeros_stops_the_axis(tmp_path):
    """No sample instants: the row where the held effort becomes 0 is a restart where the lock is checked
    (Controller.held_zeros); the Python and compiled paths stop θ at the row itself."""
    frames = []
    for backend in ("compiled", "reference"):
        config, res = _table_run(tmp_path, backend)
        assert res.solver_stats["controller_updates"] == 0
        frames.append(_held_from(config, res, ROW))
    np.testing.assert_allclose(frames[0]["theta"], frames[1]["theta"], rtol=0.0, atol=THETA_TOL)


def test_an_in_kernel_sampled_update_that_holds_zero_stops_the_axis(tmp_path):
    """A sampled open-loop table whose updates run in the kernel: the first instant after the row (11 ms) holds
    u = 0 on the moving θ; the kernel returns there (CI_HELD_STOPS) and the axis stops, as on the Python path."""
    frames = []
    for backend in ("compiled", "reference"):
        config, res = _table_run(tmp_path, backend, "controller.sample_time=0.001")
        if backend == "compiled":  # the updates ran in the kernel: it returned far less often than it updated
            assert res.solver_stats["kernel_returns"] < res.solver_stats["controller_updates"] / 3
        frames.append(_held_from(config, res, 0.011))
    np.testing.assert_allclose(frames[0]["theta"], frames[1]["theta"], rtol=0.0, atol=THETA_TOL)


def test_held_zeros_are_the_zero_rows_of_inputs_without_feedback(tmp_path):
    """Controller.held_zeros: an open-loop input's zero stretches (a zero-order hold's rows, a linear table's
    zero pieces, a missing column); an input with feedback (the servo's) holds no zero over an interval."""
    from flexarm.design.configured import build_controller
    from flexarm.plant import FlexibleArm

    table = tmp_path / "efforts.csv"
    table.write_text("t,F_c,T_c_theta\n0,0,1\n0.5,0,0\n1,0,2\n2,0,0\n3,0,0\n")
    base = load_scenario("fast")
    plant = FlexibleArm.from_config(base)

    def zeros(*overrides):
        config = apply_overrides(base, [f"feedforward.table={table}", *overrides])
        return build_controller(config, plant).held_zeros([0, 1, 2])

    # F_c and T_c_phi: zero throughout (from t = 0); T_c_theta: held at 0 from 0.5 s and from 2 s
    assert zeros("controller.type=open-loop") == [0.0, 0.5, 2.0]
    # linear: T_c_theta ramps through 0 at 0.5 s (an instant) and rests at 0 from 2 s
    assert zeros("controller.type=open-loop", "feedforward.interpolation=linear") == [0.0, 2.0]
    assert zeros("controller.type=open-loop", "controller.sample_time=0.001") == []  # its updates are the jumps
    assert zeros() == []  # the servo feeds back every axis


@pytest.mark.parametrize("backend", ["compiled", "reference"])
def test_a_stepped_configured_run_stops_at_the_row_of_zeros_as_the_whole_run(backend, tmp_path):
    """``inputs="none"``: the configured open-loop table advanced in 1 ms steps; the step that contains the row ends
    a segment there (Stepped.segment_bound) and the axis stops at the row, as in ``flexarm run``."""
    config, whole = _table_run(tmp_path, backend)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = SimulatedArm(config, inputs="none")
    assert arm.backend == backend
    d = arm.dof
    for _ in range(30):
        arm.step(None, STEP)
        if 0.011 - 1e-9 < arm.t < 0.02 - 1e-9:
            assert arm.x[d + 1] == 0.0
    locks = [e for e in arm.records if e["kind"] == "screw_locks"]
    assert len(locks) == 1 and locks[0]["time"] == ROW
    assert arm.x[1] == pytest.approx(whole.to_dataframe()["theta"].iloc[-1], abs=THETA_TOL)
    if backend == "compiled":  # past the last held zero, a step resumes the kernel (one call) as without any
        assert arm.run.fast and arm.run.resumable


def test_only_the_listings_leadscrew_can_stop_held():
    """Drive.can_stop_held, what the integrations ask before they look for held jumps: the listing's screw
    (F_b = 0) and nothing else (a breakaway screw sticks at rest by its events; free and friction drives)."""
    from flexarm.plant import FlexibleArm

    def stoppable(*overrides):
        plant = FlexibleArm.from_config(apply_overrides(load_scenario("fast"), list(overrides)))
        return [d.can_stop_held for d in plant.axis_drives]

    assert stoppable() == [True, True, False]  # r, θ leadscrews; φ free
    assert stoppable("axes.theta.lock_threshold=1.0", "axes.r.drive=free") == [False, False, False]
    assert stoppable("axes.r.drive=leadscrew_friction") == [False, True, False]


def _zero_start_config(tmp_path, backend, interpolation="previous"):
    """The fast arm started moving (θ̇ = 1 rad/s, ṙ = 0.1 m/s) under an open-loop table whose θ torque is 0 until
    5 ms and TABLE_TORQUE from there (``previous``), or ramps from 0 at t = 0 to it at 10 ms (``linear``)."""
    table = tmp_path / "efforts.csv"
    T = TABLE_TORQUE
    rows = f"0,0,0,0\n0.005,0,0,0\n0.0050001,0,{T},0\n1,0,{T},0\n" if interpolation == "previous" else \
        f"0,0,0,0\n0.01,0,{T},0\n1,0,{T},0\n"
    table.write_text("t,F_c,T_c_theta,T_c_phi\n" + rows)
    return apply_overrides(load_scenario("fast"), [
        "controller.type=open-loop", f"feedforward.table={table}", f"feedforward.interpolation={interpolation}",
        "initial.theta_dot=1.0", "initial.r_dot=0.1", "solver.t_end=0.01", "solver.output_step=0.001",
        f"solver.backend={backend}"])


def _locked_at_start(res_events, df, axes=("r", "theta")):
    locks = sorted((e["axis"], e["time"], e["rate_before"]) for e in res_events if e["kind"] == "screw_locks")
    assert locks == sorted((a, 0.0, {"r": 0.1, "theta": 1.0}[a]) for a in axes)
    assert (df["r_dot"] == 0.0).all() and (df["r"] == df["r"].iloc[0]).all()  # F_c = 0 throughout: r held


@pytest.mark.parametrize("backend", ["compiled", "reference"])
def test_an_axis_started_moving_under_a_held_zero_stops_at_t0(backend, tmp_path):
    """The lock's first instant: a held input that is zero from t = 0 on a moving screw axis stops it there (the
    t = 0 sample shows it at rest), and the torque from 5 ms turns θ from rest: θ − θ(0) = ½ (T/D)(t − 5 ms)²
    with D(r) of eq. 42 — the stale 1 rad/s would have moved it 10 mrad.  Whole run and stepped arm alike."""
    from flexarm.runner import run

    config = _zero_start_config(tmp_path, backend)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run(config)
        arm = SimulatedArm(config, inputs="none")
    df = res.to_dataframe()
    _locked_at_start(res.events, df)
    # at rest from the t = 0 sample on (to the solver's error where a step straddles the torque's jump at 5 ms)
    held = df.loc[df.index <= 0.005 + 1e-9]
    assert held["theta_dot"].iloc[0] == 0.0 and (held["theta_dot"].abs() <= 1e-9).all()
    assert (held["theta"].abs() <= THETA_TOL).all()
    a = TABLE_TORQUE / _pivot_inertia(config.arm, float(df["r"].iloc[0]))
    t_on = 0.0050001
    assert df["theta"].iloc[-1] == pytest.approx(0.5 * a * (0.01 - t_on) ** 2, rel=1e-6)
    d = arm.dof
    for _ in range(10):
        arm.step(None, STEP)
        if arm.t <= 0.005 + 1e-9:  # (each step ends a segment: the jump falls in the next one)
            assert arm.x[d + 1] == 0.0 and arm.x[d] == 0.0
    assert sorted((e["axis"], e["time"]) for e in arm.records if e["kind"] == "screw_locks") == [
        ("r", 0.0), ("theta", 0.0)]
    assert arm.x[1] == pytest.approx(df["theta"].iloc[-1], abs=THETA_TOL)


def test_no_control_stops_a_screw_axis_started_moving_at_t0():
    """ZeroInput (u = 0 throughout, the free-response controller) holds zero from t = 0 (its held_zeros [0]):
    the leadscrew axes stop at once, the free φ keeps turning (its rate only changes by the arm's dynamics)."""
    from flexarm.controllers import ZeroInput
    from flexarm.runner import run

    config = apply_overrides(load_scenario("fast"), ["initial.theta_dot=1.0", "initial.r_dot=0.1",
                                                     "initial.phi_dot=0.5", "solver.t_end=0.01",
                                                     "solver.output_step=0.001"])
    assert ZeroInput().held_zeros([0, 1]) == [0.0] and ZeroInput(1).held_zeros([1, 2]) == []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run(config, controller=ZeroInput())
    df = res.to_dataframe()
    _locked_at_start(res.events, df)
    assert (df["theta_dot"] == 0.0).all() and (df["theta"] == 0.0).all()
    assert df["phi_dot"].iloc[0] == 0.5 and df["phi"].iloc[-1] == pytest.approx(0.5 * 0.01, rel=1e-2)


def test_an_input_zero_at_t0_only_locks_nothing(tmp_path):
    """A torque ramping up from 0 at t = 0 (``linear``) is zero at an instant only: no lock, θ keeps its 1 rad/s
    (and gains ∫T/D dt); r, whose F_c is 0 throughout, stops at t = 0."""
    from flexarm.runner import run

    config = _zero_start_config(tmp_path, "compiled", interpolation="linear")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run(config)
    df = res.to_dataframe()
    _locked_at_start(res.events, df, axes=("r",))
    a = TABLE_TORQUE / _pivot_inertia(config.arm, float(df["r"].iloc[0]))
    assert df["theta_dot"].iloc[-1] == pytest.approx(1.0 + 0.5 * a * 0.01, rel=1e-9)


def _zero_streams():
    """Per arm, 60 actions: zero actions on an arm at rest, random ones with components zeroed at random (on
    a moving arm: the r and θ screws lock, φ's free axis does not), and three steps of a small θ torque, then zeros
    (θ̇ = 1 rad/s at the start)."""
    rng = np.random.default_rng(7)
    mixed = rng.uniform(-1, 1, (60, 3)) * 0.05
    mixed[rng.random((60, 3)) < 0.4] = 0.0
    spin = np.zeros((60, 3))
    spin[:3, 1] = 1e-9
    return {"at rest": (np.zeros((60, 3)), []), "mixed": (mixed, ["initial.theta_dot=1.0"]),
            "spin, then zeros": (spin, ["initial.theta_dot=1.0"])}


@pytest.mark.parametrize("stream", ["at rest", "mixed", "spin, then zeros"])
def test_the_environments_fast_steps_leave_a_zero_action_only_where_a_screw_may_lock(stream):
    """The fast steps (the single environment's and the vector environment's batch) take a zero effort unless it
    is on a moving axis whose screw it may lock (its rate in the kernel's state): at rest every step is fast, and
    on a moving arm the steps through the arm stop the axes; the trajectory, observations, rewards, ends, infos
    and records are those of every step through the arm, bit for bit."""
    pytest.importorskip("gymnasium")
    from flexarm.envs.arm_env import ReachEnv
    from flexarm.envs.vector import ReachVectorEnv

    actions, overrides = _zero_streams()[stream]
    kw = dict(overrides=overrides, action="efforts", horizon=0.1)
    fast, slow = ReachEnv(**kw), ReachEnv(**kw)
    slow._fast_step = lambda: None
    venv = ReachVectorEnv(2, **kw)
    taken = []
    step_fast = fast._step_fast
    fast._step_fast = lambda *a: taken.append(step_fast(*a)) or taken[-1]
    np.testing.assert_array_equal(fast.reset(seed=3)[0], slow.reset(seed=3)[0])
    np.testing.assert_array_equal(venv.reset(seed=3)[0][0], fast.reset(seed=3)[0])
    slow.reset(seed=3)
    batched = 0
    for a in actions.astype(np.float32):
        one, two = fast.step(a), slow.step(a)
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(np.array([a, -a]))  # (arm 1: the mirrored actions)
        batched += int(venv._stale[0])  # (arm 0 stepped in the batch: its bookkeeping lags its kernel)
        for out in (one, (vobs[0], vrew[0], vterm[0], vtrunc[0], {k: vinfo[k][0] for k in one[4]})):
            np.testing.assert_array_equal(out[0], two[0])
            assert out[1:4] == two[1:4] and out[4] == two[4]
    venv._sync(0)
    for e in (fast, venv.envs[0]):
        np.testing.assert_array_equal(e.arm.x, slow.arm.x)
        assert e.arm.records == slow.arm.records and e.arm.run.statistics() == slow.arm.run.statistics()
    locks = [r for r in slow.arm.records if r["kind"] == "screw_locks"]
    n_fast = sum(out is not None for out in taken)
    if stream == "at rest":  # nothing moves, nothing locks: every step but the first (not resumable yet) is fast
        assert not locks and n_fast == len(actions) - 1 and batched == len(actions) - 1
    else:  # the locks happen (on r and θ), each in a step through the arm; the steps that lock nothing are fast
        assert {r["axis"] for r in locks} == ({"r", "theta"} if stream == "mixed" else {"theta"})
        slow_steps = 1 + len({r["time"] for r in locks})  # (the first step and those that lock)
        assert 0 < n_fast <= len(actions) - slow_steps and 0 < batched <= len(actions) - slow_steps


# ---------------------------------------------------------------- the events see the held-zero lock's jump
F_B = 1.0  # N·m: θ's breakaway torque (a stick–slip screw, lock_threshold > 0)
T_FF = 1.5  # N·m: θ's feed-forward torque, above F_b
K_RATE = 10.0  # N·m/(m/s): r's rate fed back into θ's torque, T_c_theta = T_FF − K ṙ (0.5 N·m at ṙ = 0.1 m/s)
R_DOT0, F_PUSH, T_ZERO = 0.1, 0.01, 0.01  # m/s, N, s: r starts moving, pushed by F_PUSH until its row of zeros


def _cross_fed_run(tmp_path, backend, sample_time=None):
    """The fast arm, r (the listing's screw) moving at 0.1 m/s under the table's F_c until T_ZERO and 0 from there,
    θ (a stick–slip screw) at rest with T_c_theta = T_FF − K ṙ: below F_b while r moves, above it once r
    stops."""
    from flexarm.design.configured import build_controller
    from flexarm.design.implementation import rebuild
    from flexarm.plant import FlexibleArm
    from flexarm.runner import run
    from flexarm.sensors import JointEncoders

    table = tmp_path / "efforts.csv"
    table.write_text(f"t,F_c,T_c_theta,T_c_phi\n0,{F_PUSH},{T_FF},0\n{T_ZERO},0,{T_FF},0\n1,0,{T_FF},0\n")
    config = apply_overrides(load_scenario("fast"), [
        "controller.type=open-loop", f"feedforward.table={table}", "feedforward.interpolation=previous",
        f"axes.theta.lock_threshold={F_B}", f"initial.r_dot={R_DOT0}", "solver.t_end=0.03",
        "solver.output_step=0.001", f"solver.backend={backend}"])
    open_loop = build_controller(config, FlexibleArm.from_config(config))
    inputs = [*open_loop.inputs, ("r_dot", 0.0)]
    D = np.hstack([open_loop.D, [[0.0], [-K_RATE], [0.0]]])
    controller = rebuild(open_loop, sensors=[*open_loop.sensors, JointEncoders(("r",), rates=True)], inputs=inputs,
                         B=np.zeros((0, len(inputs))), D=D, sample_time=sample_time)
    assert controller.held_zeros([0]) == ([T_ZERO] if sample_time is None else [])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run(config, controller=controller)
    assert res.status == "completed" and res.solver_stats["backend"] == backend
    return config, res


@pytest.mark.parametrize("backend", ["compiled", "reference"])
def test_the_events_see_the_jump_of_a_held_zero_lock(backend, tmp_path):
    """A continuous controller's held zero (F_c's row of zeros) stops r; θ's torque, which feeds back ṙ, jumps from
    0.5 to 1.5 N·m there, past θ's breakaway torque 1 N·m: the θ screw breaks away at that instant and θ turns
    from rest, θ = ½ (T/D)(t − t_b)² with D(r) of eq. 42 at the r the screw holds.  Before the lock went through
    the events' after_jump, as a sampled controller's update does, θ stayed locked for good under 1.5 N·m.  The
    same controller sampled at 1 kHz stops r at its update at the row but read ṙ before the stop: it holds
    0.5 N·m one sample more and θ breaks away at the next update."""
    T = 1e-3
    for sample_time, t_b in ((None, T_ZERO), (T, T_ZERO + T)):
        config, res = _cross_fed_run(tmp_path, backend, sample_time)
        locks = [(e["kind"], e["axis"], e["time"]) for e in res.events if e["kind"] in ("screw_locks",
                                                                                        "screw_breakaway")]
        assert locks == [("screw_locks", "r", T_ZERO), ("screw_breakaway", "theta", pytest.approx(t_b, abs=1e-15))]
        breakaway = next(e for e in res.events if e["kind"] == "screw_breakaway")
        assert breakaway["input_force"] == T_FF and breakaway["direction"] == 1.0
        df = res.to_dataframe()
        before, after = df.loc[df.index < t_b - 1e-9], df.loc[df.index >= t_b - 1e-9]
        assert (before["theta"] == 0.0).all() and (before["theta_dot"] == 0.0).all()
        assert (before["T_c_theta"].abs() < F_B).all() and (after["T_c_theta"] == T_FF).all()
        stopped = df.loc[df.index >= T_ZERO - 1e-9]
        assert (stopped["r_dot"] == 0.0).all() and (stopped["r"] == stopped["r"].iloc[0]).all()
        a = T_FF / _pivot_inertia(config.arm, float(stopped["r"].iloc[0]))
        s = after.index.to_numpy() - t_b
        np.testing.assert_allclose(after["theta_dot"], a * s, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(after["theta"], 0.5 * a * s**2, rtol=1e-9, atol=1e-14)
        assert res.metadata["modes"][-1]["plant"]["theta_drive"] == "turning"
