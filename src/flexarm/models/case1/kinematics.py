"""Where the points of the case-1 arm are: tip deflection, deflection along both beams, inertial positions.

Coordinates as :func:`flexarm.models.case1.derivation.coordinate_names`. In the body frame (i along the
undeformed arm, j in the vertical plane of the arm, k horizontal), a point at distance x from the pivot is
deflected by (V, W):

* beam 1 and the overlap (0 ≤ x ≤ L1): V = Σ_k ψ_k(x/L1) v1_k;
* behind the pivot (x < 0, the tail of beam 2): 0;
* the protruding part (x = L1 + y): V = V1(L1) + V1'(L1) y + Σ_i Φ_i(y/r) q1_i;

and W likewise with w1_k and q2_i.  All lengths in m.  Inertial positions of such body-frame points:
:func:`flexarm.kinematics.body_point`.
"""

from __future__ import annotations

import numpy as np

from .shapes import end_values, shape_values


def split(q, n1: int, n2: int):
    """(r, θ, φ, q1, q2, v1, w1) from a coordinate vector (arrays for the modal parts)."""
    q = np.asarray(q, dtype=float)
    o = 3
    q1, q2 = q[o : o + n2], q[o + n2 : o + 2 * n2]
    v1, w1 = q[o + 2 * n2 : o + 2 * n2 + n1], q[o + 2 * n2 + n1 : o + 2 * n2 + 2 * n1]
    return q[0], q[1], q[2], q1, q2, v1, w1


def beam1_end(q, n1: int, n2: int, L1: float):
    """Beam 1's end: displacements (V, W) in m and slopes (dV/dx, dW/dx)."""
    _, _, _, _, _, v1, w1 = split(q, n1, n2)
    val, slope = end_values(n1)
    return float(val @ v1), float(val @ w1), float(slope @ v1) / L1, float(slope @ w1) / L1


def tip_deflection(q, n1: int, n2: int, L1: float, tip_values) -> tuple[float, float]:
    """Tip deflections (V, W), m, of the payload at x = L1 + r relative to the undeformed arm axis."""
    r, _, _, q1, q2, _, _ = split(q, n1, n2)
    V1, W1, S1, T1 = beam1_end(q, n1, n2, L1)
    tip = np.asarray(tip_values, dtype=float)
    return V1 + S1 * r + float(tip @ q1), W1 + T1 * r + float(tip @ q2)


def tip_deflections(X, n1: int, n2: int, L1: float, tip_values) -> np.ndarray:
    """:func:`tip_deflection` for every row of ``X`` (samples × at least DOF coordinates); shape (m, 2)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    val, slope = end_values(n1)
    tip = np.asarray(tip_values, dtype=float)
    o = 3
    r = X[:, 0]
    q1, q2 = X[:, o : o + n2], X[:, o + n2 : o + 2 * n2]
    v1, w1 = X[:, o + 2 * n2 : o + 2 * n2 + n1], X[:, o + 2 * n2 + n1 : o + 2 * n2 + 2 * n1]
    V = v1 @ val + r * (v1 @ slope) / L1 + q1 @ tip
    W = w1 @ val + r * (w1 @ slope) / L1 + q2 @ tip
    return np.column_stack([V, W])


def deflection_along(q, x, n1: int, n2: int, L1: float, modes) -> np.ndarray:
    """Deflections (V, W), m, at distances ``x`` (m, 1-D) from the pivot; shape (2, len(x)).

    ``modes`` is beam 2's :class:`flexarm.modes.ClampedFreeModes`.  Beyond the tip (x > L1 + r) the result is
    the analytic continuation; behind the pivot it is 0 (the rigid tail).
    """
    r, _, _, q1, q2, v1, w1 = split(q, n1, n2)
    x = np.atleast_1d(np.asarray(x, dtype=float))
    out = np.zeros((2, x.size))
    on1 = (x >= 0) & (x <= L1)
    if n1 and on1.any():
        psi = shape_values("polynomial", n1, x[on1] / L1)
        out[0, on1] = v1 @ psi
        out[1, on1] = w1 @ psi
    prot = x > L1
    if prot.any():
        V1, W1, S1, T1 = beam1_end(q, n1, n2, L1)
        y = x[prot] - L1
        out[0, prot] = V1 + S1 * y
        out[1, prot] = W1 + T1 * y
        if n2:
            Phi = modes.shape(y / r)
            out[0, prot] += q1 @ Phi
            out[1, prot] += q2 @ Phi
    return out
