"""Brent's root bracketing for the run path, without importing :mod:`scipy.optimize`.

Importing :mod:`scipy.optimize` takes about 0.4 s of CPU, longer than a whole compiled base run, while the
run path needs only a scalar root in a bracket: the clamped-free eigenvalues (:mod:`flexarm.modes`) and
the time of a geometry event inside a step (:mod:`flexarm.simulator`).  :func:`brentq` is a line-by-line
port of SciPy's own C implementation (``scipy/optimize/Zeros/brentq.c``, Brent 1973 as refined by Chandrupatla
and in netlib ``zeroin``), with the same arguments and defaults, so it takes the same steps and returns the
same bits (``tests/test_roots.py`` compares them).  Everything else uses SciPy.
"""

from __future__ import annotations

import math

_EPS = 2.220446049250313e-16


def brentq(f, a: float, b: float, xtol: float = 2e-12, rtol: float = 4 * _EPS, maxiter: int = 100) -> float:
    """A root of ``f`` in ``[a, b]``, where ``f(a)`` and ``f(b)`` differ in sign: :func:`scipy.optimize.brentq`.

    Raises
    ------
    ValueError
        If ``f(a)`` and ``f(b)`` have the same sign (as SciPy), or a tolerance is invalid.
    RuntimeError
        If ``maxiter`` iterations do not converge (as SciPy with ``disp=True``).
    """
    if xtol <= 0:
        raise ValueError(f"xtol too small ({xtol:g} <= 0)")
    if rtol < 4 * _EPS:
        raise ValueError(f"rtol too small ({rtol:g} < {4 * _EPS:g})")
    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = float(f(xpre)), float(f(xcur))
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError("f(a) and f(b) must have different signs")
    for _ in range(maxiter):
        if fpre != 0 and fcur != 0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):  # a good short step
                spre, scur = scur, stry
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = float(f(xcur))
    raise RuntimeError(f"brentq: no convergence after {maxiter} iterations")
