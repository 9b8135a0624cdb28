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
import math

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")


@_jit
def _point(rows, v, L1):  # pragma: no cover
    """The payload's position at v (TipKinematics.point of rows @ v): three floats."""
    VW = np.dot(rows, v)
    V, W = VW[0], VW[1]
    r, th, ph = v[0], v[1], v[2]
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
    x = L1 + r
    return (x * (ct * cp) + V * (-st * cp) + W * sp, x * st + V * ct, x * (-ct * sp) + V * (st * sp) + W * cp)


@_jit
def readout(q, qd, qdd, has_qdd, corrupt, rows, gain, P, I, std, noise, res, cos2, sin2):  # pragma: no cover
    """[channels (nch), tip x y z (m), V W (m)] at (q, q̇, q̈) (``has_qdd`` False: the accelerometer reads NaN;
    ``corrupt``: with the noise and the resolution).

    ``P``: L1 (m), g (m/s²), the accelerometer's relative steps eps^(1/3) and eps^(1/4).  ``I``: the channels'
    count, modes n, the first indices o1, o2 of q1_i and q2_i, gauges (0/1), accelerometer (0/1), noisy (0/1),
    quantised (0/1).  ``gain``: the gauges' (h/2) Φ_i''(0).  ``std``, ``noise``, ``res``: the
    channels' noise standard deviations, this observation's standard-normal row and resolutions (0: none).
    ``cos2``, ``sin2``: NumPy's cos and sin of (θ, φ) (the accelerometer's body axes j, k)."""
    nch, n, o1, o2 = I[0], I[1], I[2], I[3]
    gauges, accel = I[4] != 0, I[5] != 0
    noisy, quantized = corrupt and I[6] != 0, corrupt and I[7] != 0
    L1, g, cbrt_eps, qrt_eps = P[0], P[1], P[2], P[3]
    out = np.empty(nch + 5)
    # the tip (TipKinematics.point) and its deflections
    VW = np.dot(rows, q)
    V, W = VW[0], VW[1]
    r, th, ph = q[0], q[1], q[2]
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
    x = L1 + r
    p0 = (x * (ct * cp) + V * (-st * cp) + W * sp, x * st + V * ct, x * (-ct * sp) + V * (st * sp) + W * cp)
    out[nch], out[nch + 1], out[nch + 2], out[nch + 3], out[nch + 4] = p0[0], p0[1], p0[2], V, W
    # SensorSuite.ideal: encoders, rates, gauges (ε = Σ gain q / r²) and their rates
    rd = qd[0]
    out[0], out[1], out[2], out[3], out[4], out[5] = r, th, ph, rd, qd[1], qd[2]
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
            ctn, cpn, stn, spn = cos2[0], cos2[1], sin2[0], sin2[1]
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
    return out
