"""Where a stepped episode ends (a near-singular mass matrix, r at r_min) or meets an event (r beyond L2), the
stepped compiled run takes the step through its full driver: the same bits as before its two shortcuts.

- The condition limit's witness (the singular-mass-matrix check) from the kernel's evaluation
  (flexarm.stepping.integration.KernelConditionWitness): the same float as the event's own Python witness at every
  state the run asks for it, through an episode that ends at a near-singular mass matrix, where Brent's method
  locates the crossing, and the stop's condition number (its message and record) likewise.
- The full driver's first kernel call replayed from the fast path's identical call (KernelReplay): episodes of
  full-scale random efforts, with replays and without (the full driver's own call), bit for bit: states, step
  statistics, records, observations, rewards; and SimulatedArm's resumed steps against the full driver's alone.

About 1.5 s of CPU."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexarm.envs.arm_env import ReachEnv
from flexarm.scenarios import load_scenario
from flexarm.stepping import SimulatedArm
from flexarm.stepping.integration import KernelConditionWitness, KernelReplay

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")


def _recorded(monkeypatch, name: str) -> list:
    """KernelConditionWitness's method ``name`` (t, x) -> float, recording (self, t, x, value) of each call."""
    calls: list = []
    own = getattr(KernelConditionWitness, name)

    def recorded(self, t, x):
        value = own(self, t, x)
        calls.append((self, float(t), np.array(x, dtype=float), value))
        return value

    monkeypatch.setattr(KernelConditionWitness, name, recorded)
    return calls


def test_the_kernel_evaluated_condition_witness_is_the_events_own(monkeypatch):
    asked, conditions = _recorded(monkeypatch, "witness"), _recorded(monkeypatch, "condition")
    env = ReachEnv()
    env.reset(seed=0)
    assert any(isinstance(ev, KernelConditionWitness) for ev in env.arm.run.event_list)
    actions = np.random.default_rng(0).uniform(-1, 1, (1500, 3)).astype(np.float32)
    for action in actions:
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert terminated and env.arm.run.stop_reason == "singular_mass_matrix", info
    near = [g for *_, g in asked if abs(g) < 0.2]  # the location: states around the crossing of the limit
    assert len(asked) >= 4 and near and min(near) < 0 < max(near)
    for adapter, t, x, value in asked:
        expected = adapter.event.witness(t, x)
        assert value == expected or (math.isnan(value) and math.isnan(expected)), (t, value, expected)
    # the stop's condition number (its message and record) from the kernel too: the event's own, at the crossing
    (adapter, t, x, kappa), = conditions
    record = env.arm.run.events[-1]
    assert record["kind"] == "singular_mass_matrix" and record["time"] == t and record["state"] == x.tolist()
    assert kappa == adapter.event.condition(t, x) == record["condition"] > adapter.event.limit
    assert f"reached {kappa:.3g} > solver.max_condition" in env.arm.run.message


def _count_replays(monkeypatch) -> list:
    used = []
    own = KernelReplay.replay

    def counted(self, loop, t_stop, budget):
        code = own(self, loop, t_stop, budget)
        used.append(code is not None)
        return code

    monkeypatch.setattr(KernelReplay, "replay", counted)
    return used


def test_the_replayed_kernel_call_is_the_full_drivers_own(monkeypatch):
    used = _count_replays(monkeypatch)
    envs = [ReachEnv(), ReachEnv()]
    envs[1].arm.loop.replays = False  # its full driver runs its own first call
    actions = np.random.default_rng(0).uniform(-1, 1, (1200, 3)).astype(np.float32)
    first = [env.reset(seed=0)[0] for env in envs]
    np.testing.assert_array_equal(*first)
    ends = []
    for action in actions:
        one, two = (env.step(action) for env in envs)
        np.testing.assert_array_equal(one[0], two[0])
        assert one[1:4] == two[1:4] and one[4] == two[4]
        if one[2] or one[3]:
            ends.append(one[4].get("status", "truncated"))
            a, b = (env.arm for env in envs)
            np.testing.assert_array_equal(a.x, b.x)
            assert a.run.statistics() == b.run.statistics() and a.records == b.records
            np.testing.assert_array_equal(*(env.reset()[0] for env in envs))
    assert "failed" in ends and sum(used) >= 3 and all(used), (ends, used)
    # SimulatedArm: resumed steps (the fast path, replays where a step meets an event) against the full driver's
    config = load_scenario("fast", ["solver.t_end=0.5"])
    u = np.array([400.0, 15.0, 50.0]) * np.random.default_rng(6).uniform(-1, 1, (500, 3))
    runs = []
    for fast in (True, False):
        arm = SimulatedArm(config, inputs="efforts")
        arm.run.fast = fast
        before = len(used)
        for uk in u:
            arm.step(uk, 1e-3)
        assert (len(used) > before and all(used)) if fast else len(used) == before
        stats = {k: v for k, v in arm.run.statistics().items() if k != "kernel_returns"}  # (one per full step)
        runs.append((arm.x, stats, arm.records, arm.status))
    assert runs[0][3] != "running"  # the efforts drove the arm out of its model: the last step met the stop
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1:] == runs[1][1:]


def test_a_start_seen_before_keeps_its_condition_witness(monkeypatch):
    """The condition limit's check at a reset (KernelConditionWitness.initialize): evaluated at the first start from
    a (q, q̇), kept for the next starts from it (the loop's parameters unchanged; the held inputs the last episode
    left differ: the free block of M does not depend on them), evaluated again elsewhere."""
    asked = _recorded(monkeypatch, "_kappa")  # (the kernel's evaluations of the witness)
    env = ReachEnv()
    env.reset(seed=0)
    assert len(asked) == 1
    adapter, t, x, _ = asked[0]
    value = adapter.event.witness(t, x)
    for action in np.full((20, 3), 0.5, dtype=np.float32):
        env.step(action)  # (the first step's signs: the full driver's, one evaluation more)
    before = len(asked)
    env.reset(seed=1)
    assert len(asked) == before and list(adapter._starts.values()) == [value] == [adapter.event.witness(t, x)]
    held = x.copy()
    held[2 * env.arm.dof :] = 123.0  # (other held inputs at the same (q, q̇): the same witness, the key's premise)
    assert adapter.event.witness(0.0, held) == value
    env.reset(seed=2, options={"initial": {"theta": 0.1}})
    assert len(asked) == before + 1 and asked[-1][2][1] == 0.1 and len(adapter._starts) == 2
