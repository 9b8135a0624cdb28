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
    for e, stopped in ((env, True), (venv.envs[0], True), (venv.envs[1], False)):
        e._sync()
        d = e.arm.dof
        assert (e.arm.x[d + 1] == 0.0) == stopped
        assert e.arm.x[1] == pytest.approx(3 * STEP if stopped else 5 * STEP, rel=1e-6)
