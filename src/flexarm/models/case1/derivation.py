"""Symbolic model of case 1 (both beams flexible): kinematics, energies, Lagrange's equations.

The report sets case 1 up in Section 2 (eqs. 1–11) and builds only case 2. Here beam 1 is an
Euler–Bernoulli beam clamped at the pivot and beam 2 slides through it; the machinery of case 2
(:mod:`flexarm.derivation.model`: the point velocity in the rotating frame, the modal-integral registry of the
protruding part, the Lagrange step) is reused, not copied.  Every choice is recorded in ``docs/model.md``
("Case 1") and, where the report's eqs. 1–11 differ, in ``docs/errata.md`` (section F).

Body frame (i, j, k), i along the undeformed arm from the pivot O; x is the distance from O along i.

* **Beam 1**, 0 ≤ x ≤ L1 (mass m1, EI1): V1(x) = Σ_k ψ_k(x/L1) v1_k, W1 likewise with w1_k, ψ_k(z) = z^(k+1)
  (:mod:`.shapes`).  Its material does not slide: Ṙ = V̇1 j + Ẇ1 k + Ω × R (eq. 3).
* **Beam 2 inside beam 1** (mass per length μ = ρA2): its inner end is at x_e = L1 − L2 + r.
  - *Overlap*, x_ov ≤ x ≤ L1 with x_ov = max(0, x_e): bends with beam 1 (eq. 4: the same V, W).  Its
    material slides at ṙ, so its transverse rate is the material derivative ∂V1/∂t + ṙ ∂V1/∂x (eq. 5 omits
    the convective part).  Section: both tubes, stiffness EI1 + EI (concentric tubes: bonded or sliding,
    the same), mass per length m1/L1 + μ.
  - *Tail* behind the pivot, x_e ≤ x < 0 (only when r < L2 − L1): beam 2 passes the clamp at O, where beam
    1's deflection and slope vanish; it is taken as rigid (no deflection: the cantilever behind the clamp is
    short and stiff, its first frequency far above the arm's).
* **Protruding part**, x = L1 + y, 0 ≤ y ≤ r: a cantilever clamped to beam 1's *deflected* end —
  V = V1(L1) + V1'(L1) y + Σ_i Φ_i(y/r) q1_i (displacement and slope continuous; eqs. 6–7 drop both),
  with the stretching clamped–free shapes Φ_i of case 2 and the material derivative following a point
  (ẏ = ṙ: ξ̇ = ṙ (1 − ξ)/r for ξ = y/r, and the rigid-line part adds V1'(L1) ṙ).
* **Payload** mp at the tip y = r.

The overlap start x_ov = min(max(x_e, 0), L1) is piecewise in r; the derivation keeps it as the symbol
``x_ov`` with ∂x_ov/∂r = ``dx_ov`` (1 while beam 2's inner end is inside beam 1, else 0), both computed at the
top of every generated function.  At r = L2 − L1 (the inner end passes the pivot) the Lagrangian, M and its
first derivatives are continuous (beam 1's deflection and slope vanish at the pivot); only the r-component of
the overlap's strain force jumps.  For r > L2 (the report's base run overshoots to 2.185 m; no physical arm)
the overlap is empty and the negative length L2 − r is carried as in case 2 (with n1 = 0 exactly case 2's
continuation), but on beam 1's end tangent rather than at rest: it then cancels the mass of the first r − L2 of
the protruding part, as if beam 2 occupied [x_e, L1 + r].  Both simpler continuations make M indefinite at
once: the overlap integrals continued past L1 give beam 1's modes a negative mass, and a negative rod at rest
meets the arm's low-inertia motion in which beam 1 bends under a nearly still protruding part.

Coordinates, in this order (beam 2's first, so that with n1 = 0 the layout is case 2's)::

    r, theta, phi, q1_1..q1_n2, q2_1..q2_n2, v1_1..v1_n1, w1_1..w1_n1

Gravity (lumped or distributed, once, in the potential), the axial-force stiffening of eqs. 10/30–31 (now
also in beam 1 and the overlap, with the tension of everything outboard of the section) and the eq. 37 load
(on the protruding part, through all its virtual displacements) are the force terms of case 2, in the same
order, so every case-2 option applies unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ...derivation.model import (
    PHYSICAL_PARAMETERS as CASE2_PARAMETERS,
    DerivedModel,
    _IntegralRegistry,
    assemble_model,
    body_velocity_squared,
    lagrange_from_mass_matrix,
    negative_gradient,
)
from .shapes import symbolic_shapes

#: Constant parameters of the generated code's ``p`` vector, in order (the modal symbols of beam 2 follow):
#: the case-2 ones (m1, mp, L1, L2, mu, EI = EI2, g) and the flexural rigidity of beam 1, EI1 (N·m²).
PHYSICAL_PARAMETERS = CASE2_PARAMETERS + ("EI1",)
#: Start of the overlap (m from the pivot) and its derivative with respect to r: computed from q in the
#: generated code (see :data:`PREAMBLE`).
OVERLAP_START = "x_ov"
OVERLAP_START_RATE = "dx_ov"
#: 1 when r > L2 (beam 2's inner end beyond beam 1's end: no physical arm, see the module docstring), else 0.
BEYOND_BEAM1 = "beyond_L1"
#: The lines that open every generated case-1 function (after the arguments are unpacked): the overlap
#: starts at beam 2's inner end x_e = L1 − L2 + r, held to [0, L1] (the pivot; beam 1's end for r > L2).
PREAMBLE = (
    f"    {OVERLAP_START} = min(max(L1 - L2 + r, 0.0), L1)",
    f"    {OVERLAP_START_RATE} = 1.0 if 0.0 < L1 - L2 + r < L1 else 0.0",
    f"    {BEYOND_BEAM1} = 1.0 if L1 - L2 + r > L1 else 0.0",
)


@dataclass
class DerivedCase1(DerivedModel):
    """Symbolic results of the case-1 derivation (``n`` is n2, the modes of beam 2 per direction)."""

    n1: int = 0
    dependents: dict = None  # symbol -> {coordinate: derivative}, for the Jacobians

    @property
    def n2(self) -> int:
        return self.n

    @property
    def dof(self) -> int:
        return 3 + 2 * self.n + 2 * self.n1


def coordinate_names(n1: int, n2: int) -> list[str]:
    """r, theta, phi, q1_1.., q2_1.. (beam 2), v1_1.., w1_1.. (beam 1)."""
    return (["r", "theta", "phi"] + [f"q1_{i + 1}" for i in range(n2)] + [f"q2_{i + 1}" for i in range(n2)]
            + [f"v1_{k + 1}" for k in range(n1)] + [f"w1_{k + 1}" for k in range(n1)])


def _check(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"{name} = {value!r} is out of range: must be an integer >= 0")
    return value


def _integrate_z(expr: sp.Expr, z: sp.Symbol, lo, hi) -> sp.Expr:
    """∫_lo^hi expr dz of a polynomial in z, term by term (the limits may be symbols)."""
    poly = sp.Poly(sp.expand(expr), z)
    total = sp.Integer(0)
    for (m,), coeff in poly.terms():
        total += coeff * (hi ** (m + 1) - lo ** (m + 1)) / (m + 1)
    return total


def derive(n1: int, n2: int) -> DerivedCase1:
    """Derive the case-1 equations with ``n1`` modes of beam 1 and ``n2`` of beam 2 per direction.

    Returns the energies, the generalized forces of the report's extra terms (names of
    :data:`flexarm.derivation.codegen.FORCE_TERMS`) and M, h of Lagrange's equations
    M(q) q̈ = h(q, q̇) − ∂V/∂q + Q.  With ``n1 = 0`` the model is case 2 (beam 1 rigid).
    """
    _check("modes.n1", n1)
    _check("modes.n", n2)
    names = coordinate_names(n1, n2)
    q = [sp.Symbol(s) for s in names]
    qd = [sp.Symbol(s + "_dot") for s in names]
    r, th, ph = q[:3]
    rd, thd, phd = qd[:3]
    a, b = q[3 : 3 + n2], q[3 + n2 : 3 + 2 * n2]  # beam 2, protruding part
    ad, bd = qd[3 : 3 + n2], qd[3 + n2 : 3 + 2 * n2]
    va, wa = q[3 + 2 * n2 : 3 + 2 * n2 + n1], q[3 + 2 * n2 + n1 :]  # beam 1
    vad, wad = qd[3 + 2 * n2 : 3 + 2 * n2 + n1], qd[3 + 2 * n2 + n1 :]
    m1, mp, L1, L2, mu, EI, g, EI1 = params = sp.symbols(PHYSICAL_PARAMETERS, positive=True)
    x_ov, dx_ov, beyond = sp.Symbol(OVERLAP_START), sp.Symbol(OVERLAP_START_RATE), sp.Symbol(BEYOND_BEAM1)
    dependents = {x_ov: {r: dx_ov}}
    reg = _IntegralRegistry(n2)
    xi, P, D, E = reg.xi, reg.P, reg.D, reg.E
    Pt = [sp.Symbol(f"Pt{i + 1}") for i in range(n2)]  # Φ_i(1)
    Pm = [sp.Symbol(f"Pm{i + 1}") for i in range(n2)]  # Φ_i(1/2)
    s, c = sp.sin(th), sp.cos(th)
    Omega2 = thd**2 + phd**2 * c**2  # squared rate of the arm axis (centripetal factor)

    def vel2(axial_rate, x, V, W, V_dot, W_dot):
        return body_velocity_squared(axial_rate, thd, phd, s, c, x, V, W, V_dot, W_dot)

    # --- Beam 1: z = x/L1, shapes ψ_k(z); derivatives with respect to z -----------------------------------
    z = sp.Symbol("z")
    psi = symbolic_shapes(n1, z)
    dpsi = [sp.diff(f, z) for f in psi]
    ddpsi = [sp.diff(f, z, 2) for f in psi]
    V1 = sum((psi[k] * va[k] for k in range(n1)), sp.Integer(0))
    W1 = sum((psi[k] * wa[k] for k in range(n1)), sp.Integer(0))
    V1z = sum((dpsi[k] * va[k] for k in range(n1)), sp.Integer(0))
    W1z = sum((dpsi[k] * wa[k] for k in range(n1)), sp.Integer(0))
    V1zz = sum((ddpsi[k] * va[k] for k in range(n1)), sp.Integer(0))
    W1zz = sum((ddpsi[k] * wa[k] for k in range(n1)), sp.Integer(0))
    V1_t = sum((psi[k] * vad[k] for k in range(n1)), sp.Integer(0))  # ∂V1/∂t
    W1_t = sum((psi[k] * wad[k] for k in range(n1)), sp.Integer(0))
    s_ov = x_ov / L1  # overlap start in z

    # Beam 1's end: displacement and physical slope (∂/∂x = (1/L1) ∂/∂z), and their rates.
    V1e, W1e = V1.subs(z, 1), W1.subs(z, 1)
    V1e_x, W1e_x = V1z.subs(z, 1) / L1, W1z.subs(z, 1) / L1
    V1e_t, W1e_t = V1_t.subs(z, 1), W1_t.subs(z, 1)
    V1e_xt = sum((dpsi[k].subs(z, 1) * vad[k] for k in range(n1)), sp.Integer(0)) / L1
    W1e_xt = sum((dpsi[k].subs(z, 1) * wad[k] for k in range(n1)), sp.Integer(0)) / L1

    # --- Kinetic energy ----------------------------------------------------------------------------------
    x1 = L1 * z
    T_beam1 = m1 / 2 * _integrate_z(vel2(0, x1, V1, W1, V1_t, W1_t), z, 0, 1)
    # Overlap: beam 2's material slides at ṙ through beam 1's deflection field (material derivative).
    T_overlap = mu * L1 / 2 * _integrate_z(
        vel2(rd, x1, V1, W1, V1_t + rd * V1z / L1, W1_t + rd * W1z / L1), z, s_ov, 1)
    # Rest of the inside part, x from x_e = L1 − L2 + r to x_ov, with no bending of its own: the tail behind
    # the pivot (r < L2 − L1; no deflection), or, for r > L2, the negative length L2 − r that case 2 also
    # carries, here on beam 1's end tangent (the straight root line of the protruding part), so that it removes
    # the first r − L2 of the protruding part's mass (a rod at rest would make M indefinite, see above).
    x_e = L1 - L2 + r
    xr = sp.Symbol("x_rest")
    V_rest = beyond * (V1e + V1e_x * (xr - L1))
    W_rest = beyond * (W1e + W1e_x * (xr - L1))
    V_rest_dot = beyond * (V1e_t + V1e_xt * (xr - L1) + V1e_x * rd)
    W_rest_dot = beyond * (W1e_t + W1e_xt * (xr - L1) + W1e_x * rd)
    T_tail = mu / 2 * _integrate_z(vel2(rd, xr, V_rest, W_rest, V_rest_dot, W_rest_dot), xr, x_e, x_ov)
    # Protruding part: clamped to beam 1's deflected end; the point at y = r ξ slides out at ṙ.
    xp = L1 + r * xi
    Vp = V1e + V1e_x * r * xi + sum((P[i] * a[i] for i in range(n2)), sp.Integer(0))
    Wp = W1e + W1e_x * r * xi + sum((P[i] * b[i] for i in range(n2)), sp.Integer(0))
    Vp_dot = (V1e_t + V1e_xt * r * xi + V1e_x * rd
              + sum((P[i] * ad[i] + D[i] * (1 - xi) * rd / r * a[i] for i in range(n2)), sp.Integer(0)))
    Wp_dot = (W1e_t + W1e_xt * r * xi + W1e_x * rd
              + sum((P[i] * bd[i] + D[i] * (1 - xi) * rd / r * b[i] for i in range(n2)), sp.Integer(0)))
    T_prot = mu * r / 2 * reg.integrate(vel2(rd, xp, Vp, Wp, Vp_dot, Wp_dot))
    # Payload at the tip ξ = 1 (the sliding term of the Φ part vanishes there).
    V_tip = Vp.subs(xi, 1).subs(dict(zip(P, Pt)))
    W_tip = Wp.subs(xi, 1).subs(dict(zip(P, Pt)))
    V_tip_dot = (V1e_t + V1e_xt * r + V1e_x * rd + sum((Pt[i] * ad[i] for i in range(n2)), sp.Integer(0)))
    W_tip_dot = (W1e_t + W1e_xt * r + W1e_x * rd + sum((Pt[i] * bd[i] for i in range(n2)), sp.Integer(0)))
    T_payload = mp / 2 * vel2(rd, L1 + r, V_tip, W_tip, V_tip_dot, W_tip_dot)
    T = sp.expand(T_beam1 + T_overlap + T_tail + T_prot + T_payload)

    # --- Potential energy: gravity once, here (height = x sinθ + V cosθ) ----------------------------------
    inside = L2 - r
    height_rigid = (m1 * L1 / 2 + mu * inside * (L1 - inside / 2) + mu * r * (L1 + r / 2) + mp * (L1 + r)) * s
    grav_tip = mp * V_tip
    grav_dist = (m1 * _integrate_z(V1, z, 0, 1) + mu * L1 * _integrate_z(V1, z, s_ov, 1)
                 + mu * _integrate_z(V_rest, xr, x_e, x_ov) + mu * r * reg.integrate(Vp) + grav_tip)
    # Lumped (eq. 10): each flexible part's mass at its midpoint — beam 1 at L1/2, the overlap at its own
    # midpoint, the protruding part at r/2 (the tail does not deflect).
    Vp_mid = V1e + V1e_x * r / 2 + sum((Pm[i] * a[i] for i in range(n2)), sp.Integer(0))
    grav_lumped = (m1 * V1.subs(z, sp.Rational(1, 2)) + mu * (L1 - x_ov) * V1.subs(z, (1 + s_ov) / 2)
                   + mu * (x_ov - x_e) * V_rest.subs(xr, (x_e + x_ov) / 2) + mu * r * Vp_mid + grav_tip)
    V_grav_dist = sp.expand(g * (height_rigid + c * grav_dist))
    V_grav_lumped = sp.expand(g * (height_rigid + c * grav_lumped))
    curvature2_1 = V1zz**2 + W1zz**2
    Vpp = sum((E[i] * a[i] for i in range(n2)), sp.Integer(0))
    Wpp = sum((E[i] * b[i] for i in range(n2)), sp.Integer(0))
    V_strain = sp.expand(
        EI1 / (2 * L1**3) * _integrate_z(curvature2_1, z, 0, 1)
        + EI / (2 * L1**3) * _integrate_z(curvature2_1, z, s_ov, 1)  # beam 2 bends with beam 1 in the overlap
        + EI / (2 * r**3) * reg.integrate(Vpp**2 + Wpp**2)  # the rigid line V1e + V1e' y has no curvature
    )

    # --- Axial-force stiffening (eqs. 10, 30–31): ½ ∫ T (V_x² + W_x²) dx over every bending part ----------
    # T at a section = the axial force of everything outboard of it (both tubes, the protruding part, the
    # payload; the load path inside does not matter, all share the slope there): centripetal part
    # Ω² ∫ x dm and gravity part g sinθ ∫ dm (the report's sign: tension when raised).
    slope2_p = ((V1e_x * r + sum((D[i] * a[i] for i in range(n2)), sp.Integer(0))) ** 2
                + (W1e_x * r + sum((D[i] * b[i] for i in range(n2)), sp.Integer(0))) ** 2)
    tension_c_p = mu * Omega2 * (L1 * r * (1 - xi) + r**2 * (1 - xi**2) / 2) + mp * (L1 + r) * Omega2
    tension_g_p = (mp + mu * r * (1 - xi)) * g * s
    slope2_1 = V1z**2 + W1z**2
    outboard_c = mu * (L1 * r + r**2 / 2) + mp * (L1 + r)  # first moment of the protruding part + payload
    outboard_g = mu * r + mp

    def beam1_tension(x_beam2):
        """(centripetal, gravity) tension in beam 1's section at z with beam 2 outboard of x_beam2."""
        tc = Omega2 * (m1 / L1 * L1**2 * (1 - z**2) / 2 + mu * (L1**2 - x_beam2**2) / 2 + outboard_c)
        tg = g * s * (m1 * (1 - z) + mu * (L1 - x_beam2) + outboard_g)
        return tc, tg

    tc_in, tg_in = beam1_tension(L1 * z)  # z in the overlap: beam 2 from x = L1 z outward
    tc_out, tg_out = beam1_tension(x_ov)  # z before the overlap: all of beam 2's inside part is outboard
    U_ax_c = sp.expand(
        reg.integrate(tension_c_p * slope2_p) / (2 * r)
        + (_integrate_z(tc_in * slope2_1, z, s_ov, 1) + _integrate_z(tc_out * slope2_1, z, 0, s_ov)) / (2 * L1))
    U_ax_g = sp.expand(
        reg.integrate(tension_g_p * slope2_p) / (2 * r)
        + (_integrate_z(tg_in * slope2_1, z, s_ov, 1) + _integrate_z(tg_out * slope2_1, z, 0, s_ov)) / (2 * L1))

    # --- Lagrange's equations ----------------------------------------------------------------------------
    Mmat, h = lagrange_from_mass_matrix(T, q, qd, dependents)

    def neg_grad(U, only_flexible=False):
        return negative_gradient(U, q, only_flexible=only_flexible, dependents=dependents)

    # Eq. 37 load p(y) on the protruding part (the report's cumulative form), virtual work ∫ p δV dy with the
    # part's whole virtual deflection δV = δV1(L1) + δV1'(L1) y + Σ Φ_i δq1_i (V direction only, eq. 38f).
    p_load = 2 * mu * thd * rd * (r * xi) + mu * phd**2 * c * s * (L1 * r * xi + (r * xi) ** 2 / 2)
    load_q = [r * reg.integrate(p_load * P[i]) for i in range(n2)]
    load_v = [r * reg.integrate(p_load * (psi[k].subs(z, 1) + dpsi[k].subs(z, 1) / L1 * r * xi)) for k in range(n1)]
    load = [0, 0, 0] + load_q + [0] * n2 + load_v + [0] * n1

    return assemble_model(
        DerivedCase1, n=n2, q=q, qd=qd, params=params, registry=reg, tip_values=Pt, midpoint_values=Pm, kinetic=T,
        gravity_distributed=V_grav_dist, gravity_lumped=V_grav_lumped, strain=V_strain,
        axial_centripetal=U_ax_c, axial_gravity=U_ax_g, mass_matrix=Mmat, inertial_forces=h, load=load,
        neg_grad=neg_grad, n1=n1, dependents=dependents)
