"""A leadscrew with a breakaway force (``axes.<axis>.lock_threshold`` F_b > 0): stick–slip by events.

The old rule "locked whenever |u| <= F_b" froze a moving axis (its rate kept in the state) and released it when
the servo's rate feedback lifted |u| past F_b: u slid along |u| = F_b, the equation switching at every step,
and ordinary values ran for the whole wall-clock limit on a 0.2 s horizon (``fast`` with F_b = 10 N,
``base-physical`` with 17.04 N). Now the screw sticks when the axis comes to rest with |u| < F_b and breaks
away when |u| reaches F_b (Karnopp's switching, the zero-velocity band shrunk to the located instant).
"""

import time

import numpy as np
import pytest
from cli_checks import run_in_process

from flexarm.runner import run
from flexarm.scenarios import load_scenario

#: The issue's bound: every stall case ends within this, with an honest status.
BOUND_S = 30.0


def _events(res, kind):
    return [e for e in res.events if e["kind"] == kind]


def flexarm_run(tmp_path, *argv, bound=BOUND_S):
    """``flexarm run`` by the console script's entry in this process (:func:`cli_checks.run_in_process`: a fresh
    interpreter cost ~0.4 s of CPU more), held to ``bound`` s of wall time (a stall fails the test when the run's
    own wall-clock limit, at least 20 s, ends it): (exit status, stderr, wall seconds)."""
    t0 = time.perf_counter()
    proc = run_in_process(["run", *argv, "--no-figures", "--quiet", "--out", str(tmp_path / "run")])
    took = time.perf_counter() - t0
    assert took < bound, f"flexarm run {' '.join(argv)} took {took:.1f} s, beyond the bound of {bound:g} s"
    return proc.returncode, proc.stderr, took


@pytest.fixture(scope="module")
def fast_lock():
    return run(load_scenario("fast", ["axes.r.lock_threshold=10", "solver.t_end=0.5", "solver.output_step=0.001",
                                      "solver.max_wall_time=20"]))


@pytest.mark.parametrize("scenario, threshold", [("fast", "10"), ("base-physical", "17.04")])
def test_the_ordinary_thresholds_of_issue_21_end_at_once(scenario, threshold, tmp_path):
    """The two ordinary values that ran for the wall-clock limit on a 0.2 s horizon end normally (exit 0)."""
    run(load_scenario(scenario, ["solver.t_end=0.001", "solver.output_step=0.001"]))  # the kernel compiled (or loaded) outside the bound
    code, err, _ = flexarm_run(tmp_path, scenario, "--set", f"axes.r.lock_threshold={threshold}",
                               "--set", "solver.t_end=0.2")
    assert code == 0, err


def test_the_screw_sticks_only_at_rest_and_breaks_away_at_the_threshold(fast_lock):
    res = fast_lock
    assert res.status == "completed"
    locks, releases = _events(res, "screw_locks"), _events(res, "screw_breakaway")
    assert locks and releases
    d = res.metadata["config"]["modes"]["n"] * 2 + 3
    for e in locks:  # at rest exactly, the motor's force below the breakaway force
        assert e["state"][d] == pytest.approx(0.0, abs=1e-9)
        assert e["state_after"][d] == 0.0
        assert abs(e["input_force"]) < 10.0
    for e in releases:  # from rest, at |u| = F_b (located to the crossing's tolerance)
        assert e["state"][d] == 0.0
        assert abs(e["input_force"]) == pytest.approx(10.0, rel=1e-6)
    # while locked the axis does not move; it was moving at the first lock and not before: the old rule locked
    # the axis at 8 m/s, at t ~ 0.072 s, when the servo's F_c first fell to 10 N
    t, r, F = res.t, res["r"], res["F_c"]
    t_lock, t_free = locks[0]["time"], releases[0]["time"]
    held = (t > t_lock) & (t < t_free)
    assert held.any() and np.ptp(r[held]) == 0.0 and np.all(res["r_dot"][held] == 0.0)
    moving = (t > 0.0) & (t < t_lock)
    assert np.all(np.abs(res["r_dot"][moving]) > 0) and np.any(np.abs(F[moving]) < 10.0)


def test_the_lock_runs_the_same_on_both_paths(fast_lock):
    """Compiled (events evaluated in the kernel) and reference (events in Python) agree."""
    pytest.importorskip("numba")
    ref = run(load_scenario("fast", ["axes.r.lock_threshold=10", "solver.t_end=0.5", "solver.output_step=0.001",
                                     "solver.backend=reference", "solver.max_wall_time=20"]))
    assert fast_lock.solver_stats["backend"] == "compiled"
    mine, theirs = ([e for e in r.events if e["kind"].startswith("screw_")] for r in (fast_lock, ref))
    assert [e["kind"] for e in mine] == [e["kind"] for e in theirs]
    for a, b in zip(mine, theirs):
        assert a["time"] == pytest.approx(b["time"], abs=1e-9)
    for column in ("r", "theta", "phi", "q11", "q21"):
        scale = np.max(np.abs(ref[column]))
        assert np.max(np.abs(fast_lock[column] - ref[column])) <= 1e-8 * scale, column


def test_a_sampled_controller_breaks_the_screw_away_at_a_sample_instant():
    """Between the instants u is held, so |u| reaches F_b only by the update's jump: the screw breaks away at
    that instant (before StateEvent.after_jump it stayed locked for good)."""
    T = 0.005
    res = run(load_scenario("base", ["axes.r.lock_threshold=17.04", "solver.t_end=0.3",
                                     f"controller.sample_time={T}", "solver.max_wall_time=20"]))
    assert res.status == "completed"
    (release,) = _events(res, "screw_breakaway")[:1]
    k = release["time"] / T
    assert k == pytest.approx(round(k), abs=1e-6) and 0.05 < release["time"] < 0.2
    assert abs(release["input_force"]) >= 17.04
    assert res["r"][-1] > 1.01  # it moved
