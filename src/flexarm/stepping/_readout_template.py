# Template of a stepped arm's compiled sensor readout; NOT imported on its own.
#
# flexarm.stepping.observation loads this text through flexarm.compiled.modules.cached_module: it is written into
# flexarm's artefact cache and imported from there, so that numba's machine code (cache=True) sits in flexarm's
# cache folder (listed and cleared by `flexarm cache`), not in the installed package.
#
# What it computes: flexarm.stepping.observation.SensorSuite's channels (encoders, their rates, the root strain
# gauges and their rates, the tip accelerometer), with the seeded noise and the resolution, and the tip's position
# and deflections, for a tip linear in the modal coordinates (V, W = rows @ q).  Every operation is the NumPy/Python
# reference's on the same floats in the same order, so the values are the same bits (tests/test_stepping_readout.py):
# the dot products are BLAS's (np.dot, as NumPy's @ and .dot: ddot and dgemv), cos and sin of the point formula the
# C library's (as Python's math), the body axes' cos and sin NumPy's (passed in: trig), r**3 the C library's pow,
# no fast-math (no contraction into fused multiply-adds, no reassociation).  error_model="numpy": a division by
# zero gives inf or NaN (a stopped run's state), never an exception.
#
# Given a compiled loop's call table (flexarm.compiled.CompiledLoop.call_table) it evaluates the closed loop's
# right-hand side first, through the kernel's address: q̈ and sat(u) as the kernel computes them for
# CompiledLoop.evaluate, without a ctypes call.  One function for both uses: numba compiles it once (~6 s of CPU
# on a fresh cache, most of it numba's BLAS support).
import math

import numba
import numpy as np

from flexarm.compiled._intrinsics import address_intrinsic, call_intrinsic
from flexarm.compiled._layout import MODE_RHS

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")
_i64, _f64 = numba.types.int64, numba.types.float64
_pf, _pi = numba.types.CPointer(_f64), numba.types.CPointer(_i64)
#: kernel(mode, W, IW, CF, CI, S, grid, ngrid, out, t_arg, n_arg, rhs_address) -> code: the kernel's C signature
#: (flexarm.compiled._kernel_template.KERNEL_SIGNATURE; tests/test_stepping_readout.py checks that they agree)
KERNEL_SIGNATURE = _i64(_i64, _pf, _pi, _pf, _pi, _pf, _pf, _i64, _pf, _f64, _i64, _i64)
_call_kernel = call_intrinsic(KERNEL_SIGNATURE)
_as_pf, _as_pi = address_intrinsic(_pf), address_intrinsic(_pi)
#: Entries of a CompiledLoop's call table (CompiledLoop.call_table).
T_KERNEL, T_W, T_IW, T_CF, T_CI, T_SPARE, T_RHS, T_USAT, T_NU = range(9)


@_jit
def _point_at(v, V, W, L1):  # pragma: no cover
    """The payload's position at v with its deflections (V, W) (TipKinematics.point): three floats."""
    r, th, ph = v[0], v[1], v[2]
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
    x = L1 + r
    return (x * (ct * cp) + V * (-st * cp) + W * sp, x * st + V * ct, x * (-ct * sp) + V * (st * sp) + W * cp)


@_jit
def _point(rows, v, L1):  # pragma: no cover
    """The payload's position at v (TipKinematics.point of rows @ v): three floats."""
    VW = np.dot(rows, v)
    return _point_at(v, VW[0], VW[1], L1)


@_jit
def _fill(out, q, qd, qdd, has_qdd, C, I):  # pragma: no cover
    """out[:nch + 5] = [channels (nch), tip x y z (m), V W (m)] at (q, q̇, q̈) (``has_qdd`` False: the
    accelerometer reads NaN); ``C``, ``I``: see :func:`readout`."""
    nch, d, n, o1, o2 = I[0], I[1], I[2], I[3], I[4]
    gauges, accel, noisy, quantized = I[5] != 0, I[6] != 0, I[7] != 0, I[8] != 0
    L1, g, cbrt_eps, qrt_eps = C[0], C[1], C[2], C[3]
    rows = C[I[9] : I[9] + 2 * d].copy().reshape((2, d))
    gain = C[I[10] : I[10] + n]
    std, res, trig, noise = C[I[11] : I[11] + nch], C[I[12] : I[12] + nch], C[I[13] : I[13] + 4], C[I[14] : I[14] + nch]
    # the tip (TipKinematics.point) and its deflections
    VW = np.dot(rows, q)
    V, W = VW[0], VW[1]
    p0 = _point_at(q, V, W, L1)
    out[nch], out[nch + 1], out[nch + 2], out[nch + 3], out[nch + 4] = p0[0], p0[1], p0[2], V, W
    # SensorSuite.ideal: encoders, rates, gauges (ε = Σ gain q / r²) and their rates
    r, rd = q[0], qd[0]
    out[0], out[1], out[2], out[3], out[4], out[5] = r, q[1], q[2], rd, qd[1], qd[2]
    c = 6
    if gauges:
        s1, s2 = np.dot(gain, q[o1 : o1 + n]), np.dot(gain, q[o2 : o2 + n])
        d1, d2 = np.dot(gain, qd[o1 : o1 + n]), np.dot(gain, qd[o2 : o2 + n])
        r2, r3 = r * r, r**3.0
        out[6], out[7] = s1 / r2, s2 / r2
        out[8], out[9] = d1 / r2 - 2 * s1 * rd / r3, d2 / r2 - 2 * s2 * rd / r3
        c = 10
    if accel:
        if not has_qdd:
            out[c], out[c + 1] = math.nan, math.nan
        else:  # TipAccelerometer.measure: central differences of the tip along q̈ and q̇ (TipKinematics's steps)
            a0 = a1 = a2 = 0.0
            nq = math.sqrt(np.dot(q, q))
            scale = nq if nq > 1.0 else 1.0  # (Python's max(1.0, nq): 1.0 for a NaN norm)
            na = math.sqrt(np.dot(qdd, qdd))
            if na > 0:
                h = cbrt_eps * scale / na
                hq = h * qdd
                pp, pm = _point(rows, q + hq, L1), _point(rows, q - hq, L1)
                h2 = 2 * h
                a0, a1, a2 = a0 + (pp[0] - pm[0]) / h2, a1 + (pp[1] - pm[1]) / h2, a2 + (pp[2] - pm[2]) / h2
            nv = math.sqrt(np.dot(qd, qd))
            if nv > 0:
                h = qrt_eps * scale / nv
                hq = h * qd
                pp, pm = _point(rows, q + hq, L1), _point(rows, q - hq, L1)
                hh = h * h
                a0, a1, a2 = (a0 + (pp[0] - 2 * p0[0] + pm[0]) / hh, a1 + (pp[1] - 2 * p0[1] + pm[1]) / hh,
                              a2 + (pp[2] - 2 * p0[2] + pm[2]) / hh)
            f = np.empty(3)
            f[0], f[1], f[2] = a0 - 0.0, a1 - -g, a2 - 0.0  # (the sensor's a - (0, -g, 0): J is vertical, up)
            ctn, cpn, stn, spn = trig[0], trig[1], trig[2], trig[3]
            j, k = np.empty(3), np.empty(3)
            j[0], j[1], j[2] = -stn * cpn, ctn, stn * spn
            k[0], k[1], k[2] = spn, 0.0, cpn
            out[c], out[c + 1] = np.dot(f, j), np.dot(f, k)
    # SensorSuite.corrupt: the noise row, then the resolution
    if noisy:
        for i in range(nch):
            out[i] = out[i] + std[i] * noise[i]
    if quantized:
        for i in range(nch):
            if res[i] > 0:
                out[i] = np.rint(out[i] / res[i]) * res[i]


@_jit
def readout(state, qdd, t, table, C, I):  # pragma: no cover
    """[channels (nch), tip x y z (m), V W (m), the state (nx), sat(u) (nu), code] at the state [q, q̇, z] and its
    accelerations: with a call table (``table[T_KERNEL]`` not 0: a CompiledLoop's call_table, its modes prepared)
    q̈ and sat(u) from the closed loop's right-hand side at (t, state) through the kernel's address (code: the
    kernel's, 0: evaluated; the channels are those of a successful evaluation only), else ``qdd`` (empty: the
    accelerometer reads NaN; nu = 0, code 0).

    ``C``: L1 (m), g (m/s²), the accelerometer's relative steps eps^(1/3) and eps^(1/4), then from the offsets in
    ``I``: the tip's rows (2 × dof, m per coordinate), the gauges' (h/2) Φ_i''(0) (n), the channels' noise
    standard deviations and resolutions (nch each; resolution 0: none), NumPy's cos and sin of (θ, φ) (the
    accelerometer's body axes j, k: 4) and this observation's standard-normal noise row (nch), the last two written
    by the caller.  ``I``: the channels' count, dof, modes n, the first indices o1, o2 of q1_i and q2_i, gauges
    (0/1), accelerometer (0/1), noisy (0/1), quantised (0/1), the offsets in C of the rows, the gains, the
    deviations, the resolutions, the cos and sin and the noise row."""
    nch, d, nx = I[0], I[1], state.shape[0]
    kernel = table[T_KERNEL] != 0
    nu = table[T_NU] if kernel else 0
    m = nch + 5
    out = np.empty(m + nx + nu + 1)
    out[m : m + nx] = state
    if not kernel:
        out[m + nx] = 0
        _fill(out, state[:d].copy(), state[d : 2 * d].copy(), qdd, qdd.shape[0] > 0, C, I)
        return out
    buf = np.empty(2 * nx)
    buf[:nx] = state
    spare = _as_pf(table[T_SPARE])
    code = _call_kernel(table[T_KERNEL], MODE_RHS, _as_pf(table[T_W]), _as_pi(table[T_IW]), _as_pf(table[T_CF]),
                        _as_pi(table[T_CI]), spare, spare, 0, _as_pf(buf.ctypes.data), t, 1, table[T_RHS])
    w, o = _as_pf(table[T_W]), table[T_USAT]
    for i in range(nu):
        out[m + nx + i] = w[o + i]
    out[m + nx + nu] = code
    if code == 0:
        _fill(out, buf[:d].copy(), buf[d : 2 * d].copy(), buf[nx + d : nx + 2 * d].copy(), True, C, I)
    return out
