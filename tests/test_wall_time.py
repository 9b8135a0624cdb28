"""The default wall-clock limit follows from the horizon: ``solver.max_wall_time = "auto"`` is
WALL_TIME_MULTIPLE times what the run's steps should cost (the closed loop's fastest eigenvalue over t_end, at
the cost per evaluation the run has shown), at least WALL_TIME_FLOOR s — no longer one hour on any horizon.

The floor and the multiple are shrunk here (module attributes, read when the limit is worked out) so that a
run that would take hours stops in about a second, and a run at its expected cost is seen to go on.
"""

import numpy as np
import pytest

from flexarm import integration
from flexarm.controllers.base import Controller
from flexarm.runner import build_plant, initial_state, run
from flexarm.scenarios import load_scenario
from flexarm.simulator import simulate


class SteepSlidingMode(Controller):
    """A user's controller on r: F_c = −F tanh(s/ε) on the surface s = ṙ + c (r − r_ref). Far from the surface it
    is a bang-bang push; on it the loop's eigenvalue is ~F/(ε m) ≈ 5e7 rad/s, which the explicit integrator
    follows with ~1e-7 s steps (not a collapse: above 1e-9 t_end) — a run of hours, which nothing at the
    initial state predicts."""

    def __init__(self, ref, force=50.0, c=20.0, width=1e-6):
        self.ref, self.force, self.c, self.width = ref, force, c, width

    @property
    def n_states(self):
        return 0

    def output(self, t, q, qd, z):
        s = qd[0] + self.c * (q[0] - self.ref)
        return np.array([-self.force * np.tanh(s / self.width), 0.0, 0.0])


def test_the_default_limit_is_auto():
    solver = load_scenario("base").solver
    assert solver.max_wall_time is None and load_scenario("base").to_dict()["solver"]["max_wall_time"] == "auto"


def test_a_run_far_slower_than_its_horizon_should_be_stops_with_what_it_computed(monkeypatch):
    monkeypatch.setattr(integration, "WALL_TIME_FLOOR", 0.5)
    monkeypatch.setattr(integration, "WALL_TIME_MULTIPLE", 0.2)
    config = load_scenario("base", ["solver.t_end=0.2", "solver.output_step=0.001"])
    plant = build_plant(config)
    q0, qd0 = initial_state(config, plant)
    res = simulate(plant, SteepSlidingMode(1.01), q0, qd0, t_end=0.2, output_step=0.001, method="DOP853",
                   rtol=1e-8, atol=3e-11, max_wall_time=None)  # None: "auto", the default
    assert res.status == "failed" and res.solver_stats["stop_reason"] == "wall_time"
    assert "its horizon allows" in res.message and "fastest eigenvalue" in res.message
    event = res.events[-1]
    limit = event["wall_time_limit_s"]
    assert event["wall_time_s"] > limit >= 0.5 and limit == res.solver_stats["wall_time_limit_s"]
    # the expected cost came from the arm's own fastest eigenvalue at the start (~1.1e3 rad/s), not the surface's
    assert 1e3 < float(res.message.split("fastest eigenvalue ")[1].split(" rad/s")[0]) < 2e3
    assert len(res.t) > 1 and np.all(np.isfinite(res["r"]))  # what it computed is kept


#: s: a few scheduler time slices of a loaded 2-core machine, far below the default floor (20 s).
JITTER_FLOOR_S = 0.5

SHIPPED = ["rigid", "base", "two-mass", "base-g0", "soft", "fast", "soft-gear", "base-case1", "base-physical"]


@pytest.mark.parametrize("scenario, backend", [(name, "auto") for name in SHIPPED] + [("base", "reference")])
def test_a_run_at_its_expected_cost_goes_on(scenario, backend, monkeypatch):
    """With a floor of JITTER_FLOOR_S the limit is worked out at the first check past it and again whenever
    reached: every shipped run, which costs what its physics says, completes within it (the compiled case-1 arm is
    the stiffest). The floor is not 0: the cost per evaluation is measured in wall time over the run so far, and a
    run of a few milliseconds (two-mass on the kernel: ~3 ms) preempted once on a loaded machine took 0.127 s
    against its 0.077 s limit — scheduling, not the cost model, which is what this test is about."""
    run(load_scenario(scenario, ["solver.t_end=0.001", "solver.output_step=0.001"]))  # compiled or loaded first
    monkeypatch.setattr(integration, "WALL_TIME_FLOOR", JITTER_FLOOR_S)
    res = run(load_scenario(scenario, ["solver.t_end=0.5", f"solver.backend={backend}"]))
    assert res.status == "completed", res.message
    limit = res.solver_stats["wall_time_limit_s"]
    if limit is not None:  # (None: the compiled loop finished before its first return to Python)
        assert limit > 2 * res.solver_stats["wall_time_s"]


def test_the_compiled_path_stops_at_its_auto_limit(monkeypatch):
    """The compiled integration counts the kernel's evaluations and reads max_step from the kernel."""
    pytest.importorskip("numba")
    run(load_scenario("base-case1", ["solver.t_end=0.001", "solver.output_step=0.001"]))
    monkeypatch.setattr(integration, "WALL_TIME_FLOOR", 0.05)
    monkeypatch.setattr(integration, "WALL_TIME_MULTIPLE", 1e-6)
    res = run(load_scenario("base-case1", ["solver.t_end=1"]))
    assert res.solver_stats["backend"] == "compiled"
    assert res.status == "failed" and res.solver_stats["stop_reason"] == "wall_time", res.message
    assert "us per evaluation" in res.message and 0.0 < res.events[-1]["time"] < 1.0


def test_a_given_limit_is_kept():
    res = run(load_scenario("base", ["solver.max_wall_time=0.3", "solver.t_end=2000", "solver.output_step=1"]))
    assert res.solver_stats["stop_reason"] == "wall_time"
    assert "solver.max_wall_time = 0.3 s" in res.message and res.solver_stats["wall_time_limit_s"] == 0.3
