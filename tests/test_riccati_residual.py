"""A Riccati design is kept only when it solves its equation: the residual of the algebraic Riccati equation
(flexarm.design.riccati.riccati_residual) against closed forms, and a returned "solution" that does not solve it
refused with the residual named (SciPy returned one for a Kalman filter whose intensities span 1e20: residual 1,
gains of nothing).
"""

import math

import numpy as np
import pytest

from flexarm.design import riccati
from flexarm.design.riccati import RESIDUAL_TOL, riccati_residual, solve_estimator, solve_regulator
from flexarm.errors import DesignError


def test_the_residual_is_zero_at_the_scalar_closed_forms_and_not_elsewhere():
    # continuous LQR of x' = a x + b u, cost q x² + r u²: X = r (a + √(a² + b² q / r)) / b²
    a, b, q, r = 1.0, 2.0, 3.0, 0.5
    X = r * (a + math.sqrt(a * a + b * b * q / r)) / b**2
    m = {"A": [[a]], "B": [[b]], "Q": [[q]], "R": [[r]]}
    assert riccati_residual("lqr", m, [[X]]) < 1e-15
    # the residual is X's error in the equation's own scale: 1 % off X gives a residual of that order
    assert 1e-3 < riccati_residual("lqr", m, [[1.01 * X]]) < 1e-1
    # sampled: X = a² X − a² b² X² / (r + b² X) + q, the positive root of b² X² + (r (1 − a²) − q b²) X − q r = 0
    a, b = 0.9, 0.5
    B2, c = b * b, r * (1 - a * a) - q * b * b
    Xd = (-c + math.sqrt(c * c + 4 * B2 * q * r)) / (2 * B2)
    md = {"A": [[a]], "B": [[b]], "Q": [[q]], "R": [[r]]}
    assert riccati_residual("dlqr", md, [[Xd]]) < 1e-15 < riccati_residual("dlqr", md, [[1.01 * Xd]])
    # the estimators are the duals: a scalar filter (A, C, W, RN) solves the regulator's equation of (A, C, W, RN)
    assert riccati_residual("lqe", {"A": [[1.0]], "C": [[2.0]], "W": [[3.0]], "RN": [[0.5]]}, [[X]]) < 1e-15
    assert riccati_residual("dlqe", {"A": [[0.9]], "C": [[0.5]], "W": [[3.0]], "RN": [[0.5]]}, [[Xd]]) < 1e-15


def test_python_controls_solutions_of_a_random_plant_pass_and_a_solution_of_nothing_is_refused(monkeypatch):
    rng = np.random.default_rng(3)
    A, B = rng.normal(size=(4, 4)), rng.normal(size=(4, 2))
    names = [f"x{k}" for k in range(4)]
    K, X, poles = solve_regulator("the test LQR", A, B, np.eye(4), np.eye(2), names, cache_kind="lqr-residual-test")
    assert riccati_residual("lqr", {"A": A, "B": B, "Q": np.eye(4), "R": np.eye(2)}, X) < 1e-12
    L, P, _ = solve_estimator("the test filter", A, B.T, np.eye(4), np.eye(2), names,
                              cache_kind="lqe-residual-test")
    assert riccati_residual("lqe", {"A": A, "C": B.T, "W": np.eye(4), "RN": np.eye(2)}, P) < 1e-12

    # a solver that returns stabilising gains with an X that solves nothing (as SciPy did at a 1e20 spread)
    def nothing(kind, matrices, compute):
        gain, X, poles = compute()
        return gain, 1.5 * X, poles

    monkeypatch.setattr(riccati, "cached_solution", nothing)
    with pytest.raises(DesignError, match=r"the test LQR: the Riccati equation could not be solved to working "
                                          r"precision \(its solution leaves a relative residual of [0-9.]+e-0[12] "
                                          rf"\(at most {RESIDUAL_TOL:g} for a solution\)\)"):
        solve_regulator("the test LQR", A, B, np.eye(4), np.eye(2), names)
