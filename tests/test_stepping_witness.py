"""The stepped compiled run evaluates the condition limit's witness (the singular-mass-matrix check) from the
kernel's evaluation (flexarm.stepping.integration.KernelConditionWitness): the same float as the event's own
Python witness at every state the run asks for it, through an episode of uniform random efforts that ends at a
near-singular mass matrix, where Brent's method locates the crossing (about 0.5 s of CPU)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexarm.envs.arm_env import ReachEnv
from flexarm.stepping.integration import KernelConditionWitness

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")


def test_the_kernel_evaluated_condition_witness_is_the_events_own(monkeypatch):
    asked = []
    own = KernelConditionWitness.witness

    def recorded(self, t, x):
        value = own(self, t, x)
        asked.append((self, float(t), np.array(x, dtype=float), value))
        return value

    monkeypatch.setattr(KernelConditionWitness, "witness", recorded)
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
