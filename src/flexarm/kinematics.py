"""Where the arm's points are: the body frame from θ and φ, beam 1, beam 2 (inside part and the deflected
protruding part) and the tip, in the inertial frame, vectorised over time.

Frames (docs/model.md): the inertial frame (I, J, K) has J vertical up, I horizontal (the arm's direction at
θ = φ = 0) and K = I × J.  The body frame (i, j, k) is that frame turned by φ about J, then by θ about the new
k; i lies along the arm, j in the vertical plane of the arm, k horizontal.  A point of the protruding part of
beam 2 at ξ = y/r ∈ [0, 1] (0 where it leaves beam 1, 1 at the payload) is at (report eq. 6, 16)

    R(ξ) = (L1 + r ξ) i + V(ξ) j + W(ξ) k,     V = Σ_i Φ_i(ξ) q1_i,   W = Σ_i Φ_i(ξ) q2_i,

with the clamped–free mode shapes Φ_i of :class:`flexarm.modes.ClampedFreeModes`.  Beam 1 runs from the
pivot O to L1 i; the part of beam 2 inside it (rigid, length L2 − r) from (L1 − (L2 − r)) i to L1 i, which
lies behind the pivot when L2 − r > L1.

Every function takes the generalized coordinates ``q = (r, θ, φ, q1_1..q1_n, q2_1..q2_n)`` (m, rad, rad, m…)
as one vector ``(dof,)`` or as samples over time ``(T, dof)``; lengths are in m.  The plant
(:meth:`flexarm.plant.FlexibleArm.tip_position`) and the viewers use these functions, so the drawn arm
and the computed one are the same by construction.
"""

from __future__ import annotations

import numpy as np

__all__ = ["split_coordinates", "body_frame", "body_point", "deflection", "beam1_ends", "inside_part_ends", "beam2_points",
           "tip_position"]


def split_coordinates(q, n: int):
    """(r, θ, φ, q1, q2) of ``q``: shapes ``(...)`` for the rigid ones and ``(..., n)`` for the modal ones.

    Parameters
    ----------
    q : array_like, shape (dof,) or (T, dof)
        Generalized coordinates (m, rad, rad, m …), dof = 3 + 2n.
    n : int
        Modes per transverse direction.

    Raises
    ------
    ValueError
        If the last axis of ``q`` is not 3 + 2n long.
    """
    q = np.asarray(q, dtype=float)
    if q.shape[-1] != 3 + 2 * n:
        raise ValueError(f"q has {q.shape[-1]} coordinates, expected 3 + 2n = {3 + 2 * n} for n = {n}")
    return q[..., 0], q[..., 1], q[..., 2], q[..., 3 : 3 + n], q[..., 3 + n :]


def body_frame(theta, phi) -> np.ndarray:
    """Unit vectors i, j, k of the body frame in inertial components (I, J, K).

    Parameters
    ----------
    theta, phi : float or array_like, shape (...)
        Elevation and azimuth, rad.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        ``frame[..., 0, :]`` is i (along the arm), ``[..., 1, :]`` j (in its vertical plane),
        ``[..., 2, :]`` k (horizontal); dimensionless.
    """
    th, ph = np.broadcast_arrays(np.asarray(theta, dtype=float), np.asarray(phi, dtype=float))
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
    zero = np.zeros_like(th)
    i = np.stack([ct * cp, st, -ct * sp], axis=-1)
    j = np.stack([-st * cp, ct, st * sp], axis=-1)
    k = np.stack([sp, zero, cp], axis=-1)
    return np.stack([i, j, k], axis=-2)


def body_point(q, x, V=0.0, W=0.0) -> np.ndarray:
    """The point x i + V j + W k of the body frame at the angles of ``q``, in inertial components, m.

    Parameters
    ----------
    q : array_like, shape (dof,) or (T, dof)
        Generalized coordinates (only θ = q[..., 1] and φ = q[..., 2] are used).
    x, V, W : float or array_like, shape (...)
        Components along i (from the pivot), j and k, m.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
    """
    q = np.asarray(q, dtype=float)
    frame = body_frame(q[..., 1], q[..., 2])
    x, V, W = (np.asarray(v, dtype=float)[..., None] for v in (x, V, W))
    return x * frame[..., 0, :] + V * frame[..., 1, :] + W * frame[..., 2, :]


def deflection(q, shapes) -> tuple[np.ndarray, np.ndarray]:
    """Deflections V (along j) and W (along k) at the positions whose mode-shape values are ``shapes``.

    Parameters
    ----------
    q : array_like, shape (dof,) or (T, dof)
        Generalized coordinates.
    shapes : array_like, shape (n, K)
        Φ_i(ξ_k), e.g. ``ClampedFreeModes(n).shape(xi)``; dimensionless.

    Returns
    -------
    V, W : numpy.ndarray, shape (..., K)
        m.
    """
    shapes = np.asarray(shapes, dtype=float)
    shapes = shapes[:, None] if shapes.ndim == 1 else shapes
    n = shapes.shape[0]
    _, _, _, q1, q2 = split_coordinates(q, n)
    return q1 @ shapes, q2 @ shapes


def beam1_ends(q, L1: float) -> np.ndarray:
    """Ends of beam 1, the pivot O and L1 i, shape ``(..., 2, 3)``, m."""
    q = np.asarray(q, dtype=float)
    i = body_frame(q[..., 1], q[..., 2])[..., 0, :]
    return np.stack([np.zeros_like(i), L1 * i], axis=-2)


def inside_part_ends(q, L1: float, L2: float) -> np.ndarray:
    """Ends of the rigid part of beam 2 inside beam 1, (L1 − (L2 − r)) i and L1 i, shape ``(..., 2, 3)``, m.

    Its inner end is behind the pivot when L2 − r > L1.  For r > L2 (the inside length L2 − r would be
    negative, docs/model.md "Known limitations") both ends are at L1 i: nothing of beam 2 is inside beam 1.
    """
    q = np.asarray(q, dtype=float)
    i = body_frame(q[..., 1], q[..., 2])[..., 0, :]
    inside = np.maximum(L2 - q[..., 0], 0.0)
    return np.stack([(L1 - inside)[..., None] * i, L1 * i], axis=-2)


def beam2_points(q, L1: float, xi, shapes, scale: float = 1.0) -> np.ndarray:
    """Points of the protruding part of beam 2 at ``xi``, deflected, shape ``(..., K, 3)``, m.

    Parameters
    ----------
    q : array_like, shape (dof,) or (T, dof)
        Generalized coordinates.
    L1 : float
        Length of beam 1, m.
    xi : array_like, shape (K,)
        Positions ξ = y/r along the protruding part (0 at the exit of beam 1, 1 at the payload).
    shapes : array_like, shape (n, K)
        Φ_i(ξ_k) at those positions.
    scale : float
        Factor on the deflections V, W (1: as computed; larger to make the bending visible in a drawing).

    Returns
    -------
    numpy.ndarray
        (L1 + r ξ) i + scale (V(ξ) j + W(ξ) k) for every sample and position.
    """
    q = np.asarray(q, dtype=float)
    V, W = deflection(q, shapes)
    along = L1 + q[..., 0, None] * np.asarray(xi, dtype=float)  # (..., K)
    return body_point(q[..., None, :], along, scale * V, scale * W)


def tip_position(q, L1: float, tip_values, scale: float = 1.0) -> np.ndarray:
    """Payload position (L1 + r) i + scale (V(1) j + W(1) k), shape ``(..., 3)``, m.

    Parameters
    ----------
    q : array_like, shape (dof,) or (T, dof)
        Generalized coordinates.
    L1 : float
        Length of beam 1, m.
    tip_values : array_like, shape (n,)
        Φ_i(1) (``ClampedFreeModes.tip_values()``).
    scale : float
        Factor on the deflection (1: as computed).
    """
    tip = np.asarray(tip_values, dtype=float).reshape(-1, 1)
    return beam2_points(q, L1, np.ones(1), tip, scale)[..., 0, :]
