"""The end of an environment's step in one compiled call: observations, tip error, deflection checks, rewards
and truncation of a set of arms from their states (the vector environment's speed, docs/stepping.md "Speed").

:class:`BatchObserver` holds the per-arm inputs (goals, the outputs' matrix, the step counts, the actions, the
sensors' noise) and the outputs, and the compiled ``observe`` (:func:`step_functions`) fills the outputs of the arms
it is given in one loop.  The vector environment (:class:`flexarm.envs.vector.ArmVectorEnv`) calls it for every
arm its batch stepped, the single environment (:class:`flexarm.envs.arm_env.ArmEnv`) for its one arm, at every
step whose state is linear-output (its fast step and its step through the arm): one compiled arithmetic for both,
so that arm i of the vector environment observes and is rewarded bit for bit as a single environment given its
actions (tests/test_envs.py).

The formulas are those of :meth:`flexarm.stepping.observation.SensorSuite.ideal` (the channels from the outputs
L @ [q, q̇] of :meth:`~flexarm.stepping.observation.SensorSuite.linear_outputs`), of ``SensorSuite.corrupt`` (the
observation k's noise row, then the resolution) and of :mod:`flexarm.envs.tasks` (the reward), in float64, the
observation rounded to float32 last.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

from ..compiled.modules import cached_module
from .tasks import TIP_SCALE, VIBRATION_SCALE

__all__ = ["BatchObserver", "step_functions"]

#: Columns of :attr:`BatchObserver.out`: reward, tip error (m), deflection speed (m/s), time (s), |tip|/r,
#: beyond the small-deflection limit (1.0/0.0), horizon reached (1.0/0.0).
OUT_REWARD, OUT_TIP_ERROR, OUT_VIBRATION, OUT_T, OUT_RATIO, OUT_BEYOND, OUT_HORIZON = range(7)
#: Columns of :attr:`BatchObserver.arm`: the joint goal (r m, θ rad, φ rad), the tip goal (m), L1 (m).
_GOAL, _TIP_GOAL, _L1 = 0, 3, 6
_TEMPLATE = Path(__file__).with_name("_step_template.py")


@cache
def step_functions():
    """The compiled functions (``observe``, ``prepare``, ``plan_step``, ``after_lanes``, ``settle``): the module of
    ``_step_template.py``, loaded from flexarm's artefact cache (:func:`flexarm.compiled.modules.cached_module`: numba
    compiles each on its first call, ~3 s of CPU for all on a fresh cache, and keeps the code there)."""
    return cached_module(_TEMPLATE.read_text(encoding="utf-8"), "envstep")


class BatchObserver:
    """The inputs and outputs of :func:`observe` for ``n`` arms of one environment configuration.

    Parameters
    ----------
    n : int
        Arms.
    env : flexarm.envs.arm_env.ArmEnv
        The environment whose channels, scales, reward weights and horizon every arm shares.
    noise_block : int
        Rows of a block of the sensors' noise (:data:`flexarm.stepping.observation.NOISE_BLOCK`).

    Attributes
    ----------
    obs : ndarray (n, m) of float32
        Each arm's last observation.
    out : ndarray (n, 7)
        Each arm's reward, tip error (m), deflection speed (m/s), t (s), |tip|/r, beyond-limit and horizon flags.
    k : ndarray (n,) of int64
        Each arm's steps taken (set by the caller before a call).
    actions : ndarray (n, 3)
        Each arm's clipped action (set by the caller before a call).
    largest : ndarray (n, 2)
        Each arm's largest |tip|/r and its time (s), raised by a call.
    """

    def __init__(self, n: int, env, noise_block: int):
        arm = env._arm_now
        sensors = arm.sensors
        d = arm.dof
        self.n, self.dof = int(n), int(d)
        m = len(env._select)
        self.select = np.ascontiguousarray(env._select, dtype=np.int64)
        self.chan = np.vstack([np.asarray(env._obs_scale, dtype=float), sensors.noise_std[self.select],
                               sensors.resolution[self.select]])
        self.noisy, self.quantized = bool(sensors.noisy), bool(sensors.quantized)
        w = env.weights
        self.P = np.array([d, env.dt, w["tip"], w["vibration"], w["effort"], TIP_SCALE, VIBRATION_SCALE,
                           arm.config.solver.max_relative_deflection, env.max_steps, env.observe_goal, self.noisy,
                           self.quantized], dtype=float)
        self.lin = np.zeros((self.n, 8, 2 * d))
        self.arm = np.zeros((self.n, 7))
        self.k = np.zeros(self.n, dtype=np.int64)
        self.actions = np.zeros((self.n, 3))
        self.largest = np.zeros((self.n, 2))
        self.obs = np.zeros((self.n, m + (3 if env.observe_goal else 0)), dtype=np.float32)
        self.out = np.zeros((self.n, 7))
        self.rewards, self.info, self.truncated = np.zeros(self.n), np.zeros((3, self.n)), np.zeros(self.n, dtype=bool)
        nch = len(sensors.channels)
        # each arm's current block of noise rows and its index (-1: none yet); only a noisy arm's are read
        self.noise = np.zeros((self.n, int(noise_block) if self.noisy else 1, nch))
        self.noise_at = np.full(self.n, -1, dtype=np.int64)
        self._noise_block = int(noise_block)

    def set_arm(self, i: int, L, L1: float, goal, tip_goal) -> None:
        """Arm i has the outputs matrix ``L`` (:meth:`SensorSuite.linear_outputs`), the first link's length ``L1``
        (m), the goals ``goal`` (r m, θ rad, φ rad) and ``tip_goal`` (m); a new episode (its noise, from the
        seed)."""
        self.lin[i] = L
        row = self.arm[i]
        row[_GOAL : _GOAL + 3] = goal
        row[_TIP_GOAL : _TIP_GOAL + 3] = tip_goal
        row[_L1] = L1
        self.noise_at[i] = -1

    def refresh_noise(self, i: int, sensors, seed: int) -> None:
        """Arm i's noise block for its step count ``k[i]`` (from its sensors' seeded generator)."""
        block = int(self.k[i]) // self._noise_block
        if self.noise_at[i] != block:
            self.noise[i] = sensors.noise_block(seed, block)
            self.noise_at[i] = block
