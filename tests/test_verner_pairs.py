"""Verner's pairs (flexarm.compiled._verner) are what their orders say: every order condition of the rooted
trees up to the order (Butcher: the elementary weight b·Φ(t) = 1/γ(t)), for the solution and the embedded
estimate, and the 7(6) pair's interpolant is C1 (y_new at θ = 1, f_old and f_new as its end slopes) and its
dense-output rows, rewritten into DOP853's nested form, give back Verner's polynomials b_i(θ).  Pure NumPy."""

import numpy as np
import pytest

from flexarm.compiled import _verner


def _trees(order):
    """Rooted trees with ``order`` nodes as sorted tuples of their subtrees."""
    if order == 1:
        return [()]
    out = set()

    def forests(n, max_tree=None):  # multisets of trees with n nodes in total, as sorted tuples
        if n == 0:
            yield ()
            return
        for size in range(1, n + 1):
            for t in _trees(size):
                if max_tree is not None and (size, t) > max_tree:
                    continue
                for rest in forests(n - size, (size, t)):
                    yield tuple(sorted(((size, t),) + rest))

    for forest in forests(order - 1):
        out.add(tuple(t for _, t in forest))
    return sorted(out)


def _size(t):
    return 1 + sum(_size(c) for c in t)


def _gamma(t):
    g = _size(t)
    for c in t:
        g *= _gamma(c)
    return g


def _phi(A, t):
    """The stage vector of tree t: the product over its children of A Φ(child) (1 for a leaf)."""
    v = np.ones(A.shape[0])
    for c in t:
        v = v * (A @ _phi(A, c))
    return v


def test_the_tree_counts_are_butchers():
    assert [len(_trees(n)) for n in range(1, 8)] == [1, 1, 2, 4, 9, 20, 48]


@pytest.mark.parametrize("pair", ["VERNER65", "VERNER76"])
def test_the_pairs_satisfy_their_order_conditions(pair):
    table = getattr(_verner, pair)
    A, b, bh = (np.array(table[k]) for k in ("A", "b", "b_hat"))
    np.testing.assert_allclose(A.sum(axis=1), table["c"], atol=1e-13)
    p = table["order"]
    worst = {}
    for weights, order in ((b, p), (bh, p - 1)):
        for n in range(1, order + 1):
            for t in _trees(n):
                # (abs: the 40-digit tables rounded to double, weights up to ~200 in size)
                assert weights @ _phi(A, t) == pytest.approx(1.0 / _gamma(t), abs=1e-10), (n, t)
        # and the estimate is of the lower order only: some tree of the next order fails
        worst[order] = max(abs(weights @ _phi(A, t) - 1.0 / _gamma(t)) for t in _trees(order + 1))
    assert worst[p - 1] > 1e-6


def test_the_interpolant_is_c1_and_its_dense_rows_are_verners_polynomials():
    A, c, error, dense = _verner.verner76_rows()
    A, B = np.array(A), np.array(_verner.VERNER76_DENSE["B_THETA"])
    b = np.array(_verner.VERNER76["b"] + (0.0,) * 6)
    powers = np.arange(1, 8)
    np.testing.assert_allclose(B.sum(axis=1), b, atol=1e-12)  # b_i(1) = b_i
    np.testing.assert_allclose(B[:, 0], np.eye(16)[0], atol=0)  # b_i'(0): f_old
    np.testing.assert_allclose(B @ powers, np.eye(16)[10], atol=1e-11)  # b_i'(1): f_new = K_10
    np.testing.assert_allclose(A[10], b, atol=0)  # K_10 = F(t + h, y_new)
    # DOP853's form with F0 = delta, F1 = h K0 - delta, F2 = 2 delta - h (K_10 + K0), F3..F6 = h D K
    G = np.vstack([b, np.eye(16)[0] - b, 2 * b - np.eye(16)[10] - np.eye(16)[0], dense])
    for x in (0.0, 0.13, 0.5, 0.77, 1.0):
        basis, value = [], 1.0
        for j in range(7):
            value *= x if j % 2 == 0 else 1.0 - x
            basis.append(value)
        np.testing.assert_allclose(np.array(basis) @ G, B @ x ** powers, atol=1e-11)
    # the interpolant's stages: order 7 over the step (a smooth nonlinear problem, error ~ h^8)
    def f(t, y):
        return np.array([y[1], -np.sin(y[0]) + 0.3 * np.cos(2 * t)])

    errors = []
    for h in (0.2, 0.1):
        K = np.zeros((16, 2))
        for i in range(16):
            K[i] = f(c[i] * h, np.array([1.0, 0.2]) + h * A[i, :i] @ K[:i])
        y = np.array([1.0, 0.2]) + h * (B @ 0.37 ** powers) @ K
        fine = np.array([1.0, 0.2])  # RK4 with 4000 steps to 0.37 h: exact to ~1e-16 here
        n = 4000
        dt = 0.37 * h / n
        for k in range(n):
            t = k * dt
            k1 = f(t, fine)
            k2 = f(t + dt / 2, fine + dt / 2 * k1)
            k3 = f(t + dt / 2, fine + dt / 2 * k2)
            k4 = f(t + dt, fine + dt * k3)
            fine = fine + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        errors.append(np.abs(y - fine).max())
    assert errors[0] / errors[1] > 2 ** 7.5, errors
