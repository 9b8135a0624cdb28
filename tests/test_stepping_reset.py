"""A reset forgets the episode: after a run that changed the drives' and stops' discrete state (a friction screw's
branch, a stick-slip screw's lock and direction, an impact stop the arm rests on, an elastic stop's contact, a
sampled servo's held output and integrator), :meth:`SimulatedArm.reset` gives the arm a fresh one would be: the
same discrete state (every attribute of the drives, force elements, event sources and events) and the same
trajectory, bit for bit.

Each case steps the fast servo move until the state it is about differs from the start's, resets there, and
compares with a fresh arm over the next steps (about 0.3 s of CPU per case).
"""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.scenarios import load_scenario
from flexarm.stepping import SimulatedArm

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

DT = 1e-3


def _same(a, b, structure: set, path: str = "") -> list:
    """Where ``a`` and ``b`` differ (attribute paths), following plain values, containers, arrays and the objects
    they hold (not ``structure``: the loop, plant, controller and run, which belong to each arm)."""
    if id(a) in structure or id(b) in structure:
        return [] if type(a) is type(b) else [path]
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        ok = isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape and (
            a.dtype.kind not in "fc" and np.array_equal(a, b) or a.dtype.kind in "fc" and np.array_equal(a, b, equal_nan=True))
        return [] if ok else [path]
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return [path]
        return [p for k in a for p in _same(a[k], b[k], structure, f"{path}[{k!r}]")]
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if type(a) is not type(b) or len(a) != len(b):
            return [path]
        return [p for i, (u, v) in enumerate(zip(a, b)) for p in _same(u, v, structure, f"{path}[{i}]")]
    if hasattr(a, "__dict__") and type(a).__module__.startswith("flexarm"):
        if type(a) is not type(b):
            return [path]
        return _same(vars(a), vars(b), structure, path + ".")
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return []
    return [] if type(a) is type(b) and a == b else [path]


def _structure(arm) -> set:
    objs = [arm.plant, arm.controller, arm.loop, arm.run, arm.sensors]
    objs += [getattr(arm.plant, n, None) for n in ("model", "modes", "arm", "eom", "options", "axes")]
    return {id(o) for o in objs if o is not None}


def _discrete(arm) -> list:
    return [vars(h) for h in arm._holders()]


CASES = {
    # name: (overrides, inputs, what has changed when the episode is reset)
    "friction screw's branch": (["axes.r.drive=leadscrew_friction"], "none",
                                lambda arm: arm.plant.axis_drives[0].mode == "backward"),
    "stick-slip screw's lock and direction": (["axes.r.lock_threshold=10"], "none",
                                              lambda arm: arm.plant.axis_drives[0].direction == -1.0),
    "resting on an impact stop": (["axes.r.end_stop=impact", "axes.r.stroke=[0.1, 1.2]"], "none",
                                  lambda arm: any(getattr(e, "resting", None) for e in arm.plant.force_elements
                                                  + list(arm.plant.event_sources))),
    "in an elastic stop's contact": (["axes.r.end_stop=elastic", "axes.r.stroke=[0.1, 1.2]"], "none",
                                     lambda arm: any(c.active for h in arm._holders()
                                                     for c in getattr(h, "contacts", {}).values())),
    "a sampled servo's held output and integrator": (["controller.sample_time=0.002"], "none",
                                                     lambda arm: arm.t >= 0.05 and bool(np.any(
                                                         arm.x[2 * arm.dof :] != arm._x_config[2 * arm.dof :]))),
}


@pytest.mark.parametrize("case", list(CASES))
def test_reset_after_an_episode_is_a_fresh_arm(case):
    overrides, inputs, changed = CASES[case]
    config = load_scenario("fast", overrides + ["solver.t_end=0.6"])
    rng = np.random.default_rng(1)
    u = (lambda k: None) if inputs == "none" else (lambda k: rng.uniform(-20.0, 20.0, 3) * (k % 50 < 25))
    fresh = SimulatedArm(config, inputs=inputs)
    used = SimulatedArm(config, inputs=inputs)
    for k in range(600):
        used.step(u(k), DT)
        if changed(used):
            break
    assert changed(used), f"the episode did not reach the state of the case ({case})"
    used.reset()
    differ = _same(_discrete(used), _discrete(fresh), _structure(used) | _structure(fresh))
    assert not differ, f"after reset the discrete state differs from a fresh arm's at {differ}"
    inputs_k = [u(k) for k in range(200)]
    for k in range(200):
        fresh.step(inputs_k[k], DT)
        used.step(inputs_k[k], DT)
        np.testing.assert_array_equal(used.x, fresh.x)
    assert [(e["kind"], e["time"]) for e in used.records] == [(e["kind"], e["time"]) for e in fresh.records]
    assert used.status == fresh.status
