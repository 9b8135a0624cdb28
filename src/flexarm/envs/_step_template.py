# Template of the environments' compiled step; NOT imported on its own.
#
# flexarm.envs._batch_observe loads this text through flexarm.compiled.modules.cached_module: it is written into
# flexarm's artefact cache and imported from there, so that numba's machine code (cache=True) sits in flexarm's
# cache folder (listed and cleared by `flexarm cache`), not in the installed package.  What the functions do:
# flexarm.envs._batch_observe's docstring.
import math

import numba
import numpy as np

from flexarm.compiled._intrinsics import address_intrinsic
from flexarm.compiled._layout import BR_CI, BR_W, CI_W_Y
from flexarm.envs._batch_observe import _GOAL, _L1, _TIP_GOAL

_jit_numpy = numba.njit(cache=True, nogil=True, error_model="numpy")
_jit = numba.njit(cache=True, nogil=True)
_as_pf = address_intrinsic(numba.types.CPointer(numba.types.float64))
_as_pi = address_intrinsic(numba.types.CPointer(numba.types.int64))


@_jit_numpy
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


@_jit_numpy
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


@_jit
def _stops_held(i, stops, values, off, records, dof):  # pragma: no cover
    """Whether arm i holds an effort of exactly zero on a moving axis whose screw it may lock: for an axis k of
    ``stops[i]`` (Stepped.held_stop_axes), its held effort ``values[i, off + k]`` is 0 and its rate, in the state
    y of the arm's loop (the kernel's work array, at the addresses of ``records[i]``) where the step starts, is not
    (Stepped.stop_held's test, on the same floats)."""
    for k in range(stops.shape[1]):
        if stops[i, k] and values[i, off + k] == 0.0:
            W = _as_pf(records[i, BR_W])
            CI = _as_pi(records[i, BR_CI])
            if W[CI[CI_W_Y] + dof + k] != 0.0:
                return True
    return False


@_jit
def plan_step(autoreset, runnable, lane_ok, stops, values, off, records, dof, fast, try_lane,
              lists):  # pragma: no cover
    """Which arms a vector step resets (``lists[0]``), steps on their own (``lists[1]``: not resumable, not
    running, or a zero effort that may lock a moving screw axis: :func:`_stops_held`, the arm's own step stops it)
    and steps in the batch (``fast``; ``try_lane``: those the lanes may take); returns the counts (resetting, on
    their own, in the batch)."""
    n_reset = n_slow = n_fast = 0
    for i in range(autoreset.shape[0]):
        f = False
        if autoreset[i]:
            lists[0, n_reset] = i
            n_reset += 1
        elif runnable[i] and not _stops_held(i, stops, values, off, records, dof):
            f = True
            n_fast += 1
        else:
            lists[1, n_slow] = i
            n_slow += 1
        fast[i] = f
        try_lane[i] = f and lane_ok[i]
    return n_reset, n_slow, n_fast


@_jit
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


@_jit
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
