"""The end of an environment's step in one compiled call: observations, tip error, deflection checks, rewards
and truncation of a set of arms from their states (issue 25).

:class:`BatchObserver` holds the per-arm inputs (goals, the outputs' matrix, the step counts, the actions, the
sensors' noise) and the outputs, and :func:`observe` fills the outputs of the arms it is given in one loop.  The
vector environment (:class:`flexarm.envs.vector.ArmVectorEnv`) calls it for every arm its batch stepped, the
single environment (:class:`flexarm.envs.arm_env.ArmEnv`) for its one arm, at every step whose state is
linear-output (its fast step and its step through the arm): one compiled arithmetic for both, so that arm i of
the vector environment observes and is rewarded bit for bit as a single environment given its actions
(tests/test_envs.py).

The formulas are those of :meth:`flexarm.stepping.observation.SensorSuite.ideal` (the channels from the outputs
L @ [q, q̇] of :meth:`~flexarm.stepping.observation.SensorSuite.linear_outputs`), of ``SensorSuite.corrupt`` (the
observation k's noise row, then the resolution) and of :mod:`flexarm.envs.tasks` (the reward), in float64, the
observation rounded to float32 last.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .tasks import TIP_SCALE, VIBRATION_SCALE

__all__ = ["BatchObserver", "observe", "prepare", "plan_step", "after_lanes", "settle"]

#: Columns of :attr:`BatchObserver.out`: reward, tip error (m), deflection speed (m/s), time (s), |tip|/r,
#: beyond the small-deflection limit (1.0/0.0), horizon reached (1.0/0.0).
OUT_REWARD, OUT_TIP_ERROR, OUT_VIBRATION, OUT_T, OUT_RATIO, OUT_BEYOND, OUT_HORIZON = range(7)
#: Columns of :attr:`BatchObserver.arm`: the joint goal (r m, θ rad, φ rad), the tip goal (m), L1 (m).
_GOAL, _TIP_GOAL, _L1 = 0, 3, 6


@numba.njit(cache=True, nogil=True, error_model="numpy")
def observe(arms, yout, lin, arm, k, actions, noise, largest, obs, out, select, chan, P, rewards, info,
            truncated):  # pragma: no cover
    """Fill ``obs[i]`` and ``out[i]`` of each arm i of ``arms`` from its time and state ``yout[i]`` ((t, q, q̇, ...)),
    and ``rewards[i]``, ``info[:, i]`` (t, tip error, deflection speed) and ``truncated[i]`` (the horizon reached);
    returns how many of them are beyond the small-deflection limit.

    ``lin[i]`` is arm i's 8 × 2·dof outputs matrix; ``arm[i]`` its goals and L1 (:data:`_GOAL`...); ``k[i]`` its
    steps taken (the observation's index); ``actions[i]`` its clipped action; ``noise[i, k % rows]`` its noise row
    (standard normal, every channel); ``largest[i]`` its (largest |tip|/r, when), raised here; ``select`` the
    observed channels; ``chan`` rows: their scales, noise standard deviations and resolutions; ``P``: dof, dt,
    the three reward weights, TIP_SCALE, VIBRATION_SCALE, max_relative_deflection, max_steps, observe_goal,
    noisy, quantized."""
    d = int(P[0])
    dt, w0, w1, w2, tip_scale, vib_scale, max_rel, max_steps = P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8]
    observe_goal, noisy, quantized = P[9] != 0.0, P[10] != 0.0, P[11] != 0.0
    m = select.shape[0]
    rows = noise.shape[1]
    y = np.empty(10)
    beyond = 0
    for j in range(arms.shape[0]):
        i = arms[j]
        # L @ [q, q̇], each row's products added in order from 0.0 (the rows' sums side by side: eight
        # independent chains of additions instead of one after another)
        V = W = Vd = Wd = e1 = e2 = f1 = f2 = 0.0
        for c in range(2 * d):
            x = yout[i, 1 + c]
            V += lin[i, 0, c] * x
            W += lin[i, 1, c] * x
            Vd += lin[i, 2, c] * x
            Wd += lin[i, 3, c] * x
            e1 += lin[i, 4, c] * x
            e2 += lin[i, 5, c] * x
            f1 += lin[i, 6, c] * x
            f2 += lin[i, 7, c] * x
        t = yout[i, 0]
        r, th, ph, rd = yout[i, 1], yout[i, 2], yout[i, 3], yout[i, 1 + d]
        r2, r3 = r * r, math.pow(r, 3.0)
        y[0], y[1], y[2], y[3], y[4], y[5] = r, th, ph, rd, yout[i, 2 + d], yout[i, 3 + d]
        y[6], y[7] = e1 / r2, e2 / r2
        y[8], y[9] = f1 / r2 - 2.0 * e1 * rd / r3, f2 / r2 - 2.0 * e2 * rd / r3
        ratio = math.hypot(V, W) / r
        if ratio > largest[i, 0]:
            largest[i, 0], largest[i, 1] = ratio, t
        row = k[i] % rows
        for c in range(m):
            ch = select[c]
            x = y[ch]
            if noisy:
                x = x + chan[1, c] * noise[i, row, ch]
            if quantized and chan[2, c] > 0.0:
                x = np.rint(x / chan[2, c]) * chan[2, c]
            x = x / chan[0, c]
            if not math.isfinite(x):  # (numpy.nan_to_num's: a stopped run's state may not evaluate)
                x = 0.0 if math.isnan(x) else (1e6 if x > 0 else -1e6)
            obs[i, c] = x
        if observe_goal:
            for g in range(3):
                obs[i, m + g] = arm[i, _GOAL + g]
        ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
        xr = arm[i, _L1] + r
        dx = xr * (ct * cp) + V * (-st * cp) + W * sp - arm[i, _TIP_GOAL]
        dy = xr * st + V * ct - arm[i, _TIP_GOAL + 1]
        dz = xr * (-ct * sp) + V * (st * sp) + W * cp - arm[i, _TIP_GOAL + 2]
        e = math.sqrt(dx * dx + dy * dy + dz * dz)
        if not math.isfinite(e):
            e = 1e3
        vib = math.hypot(Vd, Wd)
        a0, a1, a2 = actions[i, 0], actions[i, 1], actions[i, 2]
        reward = -dt * (w0 * e / tip_scale + w1 * vib / vib_scale + w2 * ((a0 * a0 + a1 * a1 + a2 * a2) / 3.0))
        if not math.isfinite(reward):
            reward = -dt * 1e3
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4] = reward, e, vib, t, ratio
        if ratio <= max_rel:
            out[i, 5] = 0.0
        else:
            out[i, 5] = 1.0
            beyond += 1
        out[i, 6] = 1.0 if k[i] >= max_steps else 0.0
        rewards[i] = reward
        info[0, i], info[1, i], info[2, i] = t, e, vib
        truncated[i] = k[i] >= max_steps
    return beyond


@numba.njit(cache=True, nogil=True, error_model="numpy")
def prepare(actions, a, scale, values, off, k, dt, t_ends):  # pragma: no cover
    """The start of a vector step: ``a`` = ``actions`` (n, 3) clipped to [-1, 1] in float64, the held inputs
    ``values[:, off:off + 3]`` = a · scale, ``t_ends`` = (k + 1) · dt (s); False (nothing written) when an action
    is not finite (the caller's check names it)."""
    n = actions.shape[0]
    for i in range(n):
        for c in range(3):
            if not math.isfinite(actions[i, c]):
                return False
    for i in range(n):
        for c in range(3):
            x = np.float64(actions[i, c])
            x = -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)  # (np.minimum(np.maximum(x, -1), 1) of a finite x)
            a[i, c] = x
            values[i, off + c] = x * scale[c]
        t_ends[i] = (k[i] + 1) * dt
    return True


@numba.njit(cache=True, nogil=True)
def plan_step(autoreset, runnable, lane_ok, fast, try_lane, lists):  # pragma: no cover
    """Which arms a vector step resets (``lists[0]``), steps on their own (``lists[1]``: not resumable or not
    running) and steps in the batch (``fast``; ``try_lane``: those the lanes may take); returns the counts
    (resetting, on their own, in the batch)."""
    n_reset = n_slow = n_fast = 0
    for i in range(autoreset.shape[0]):
        f = False
        if autoreset[i]:
            lists[0, n_reset] = i
            n_reset += 1
        elif runnable[i]:
            f = True
            n_fast += 1
        else:
            lists[1, n_slow] = i
            n_slow += 1
        fast[i] = f
        try_lane[i] = f and lane_ok[i]
    return n_reset, n_slow, n_fast


@numba.njit(cache=True, nogil=True)
def after_lanes(fast, codes, finished, rest, done):  # pragma: no cover
    """The batch's arms the lanes finished (``codes[i] == finished``: ``done``) and the rest (``rest``: for the
    kernel); returns how many are left to the kernel."""
    n_rest = 0
    for i in range(fast.shape[0]):
        d = fast[i] and codes[i] == finished
        r = fast[i] and not d
        done[i], rest[i] = d, r
        n_rest += r
    return n_rest


@numba.njit(cache=True, nogil=True)
def settle(rest, codes, use_codes, finished, done, stale, k, lists):  # pragma: no cover
    """After the kernel's call (``use_codes``) on the ``rest``: the arms it finished join ``done``, the others are
    listed in ``lists[1]`` (put back: their own step); every done arm is stale, its step counted, and listed in
    ``lists[0]``; returns (done, put back)."""
    n_done = n_back = 0
    for i in range(rest.shape[0]):
        if rest[i]:
            if use_codes and codes[i] == finished:
                done[i] = True
            else:
                lists[1, n_back] = i
                n_back += 1
        if done[i]:
            stale[i] = True
            k[i] += 1
            lists[0, n_done] = i
            n_done += 1
    return n_done, n_back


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
