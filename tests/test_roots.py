"""flexarm.roots.brentq is SciPy's brentq (the run path uses it to avoid importing scipy.optimize)."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq as scipy_brentq

from flexarm.modes import _characteristic
from flexarm.roots import brentq


def test_same_bits_as_scipy_on_smooth_and_steep_functions():
    rng = np.random.default_rng(7)
    functions = [lambda x: math.cos(x) - x, lambda x: x**3 - 2 * x - 5, lambda x: math.exp(x) - 3,
                 lambda x: math.atan(x - 0.3), lambda x: math.tanh(8 * (x - 0.3)) + 0.01]
    compared = 0
    for f in functions:
        for _ in range(100):
            a, b = rng.uniform(-5, 0.29), rng.uniform(0.31, 5)
            try:
                expected = scipy_brentq(f, a, b, xtol=1e-12)
            except ValueError:
                continue
            assert brentq(f, a, b, xtol=1e-12) == expected
            compared += 1
    assert compared > 200
    for i in range(1, 30):  # the clamped-free eigenvalues exactly as modes.py solves them
        args = (_characteristic, (i - 1) * math.pi, i * math.pi)
        kw = dict(xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
        assert brentq(*args, **kw) == scipy_brentq(*args, **kw)


def test_errors_as_scipy():
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1, -1, 1)
    with pytest.raises(ValueError):
        brentq(lambda x: x, -1, 1, rtol=1e-20)
