"""The rigid-body model (Appendix III) is the same derivation with n = 0.

Appendix III's equations (3-24)–(3-26) are Lagrange's equations of the rigid arm without gravity (the
leadscrews' static reactions carry the weight, Appendix I); (3-17) is its potential energy.  They are
typed here from the report's text, which is legible for these equations, and compared symbolically.
"""

import sympy as sp

from flexarm.derivation.model import derive


def _rigid_equations():
    m = derive(0)
    r, th, ph = m.q
    rd, thd, phd = m.qd
    rdd, thdd, phdd = sp.symbols("r_ddot theta_ddot phi_ddot")
    m1, mp, L1, L2, mu, EI, g = m.params
    m2 = sp.Symbol("m2", positive=True)
    acc = sp.Matrix([rdd, thdd, phdd])
    lhs = (m.mass_matrix * acc - m.inertial_forces).subs(mu, m2 / L2)
    return m, lhs, (r, th, ph, rd, thd, phd, rdd, thdd, phdd, m1, mp, L1, L2, m2, g)


def test_rigid_model_reproduces_equations_3_24_to_3_26():
    m, lhs, (r, th, ph, rd, thd, phd, rdd, thdd, phdd, m1, mp, L1, L2, m2, g) = _rigid_equations()
    c, s = sp.cos(th), sp.sin(th)
    D = m1 * L1**2 / 3 + m2 * (L1 + r - L2 / 2) ** 2 + m2 * L2**2 / 12 + mp * (L1 + r) ** 2
    S = m2 * (L1 + r - L2 / 2) + mp * (L1 + r)  # first moment, = D'/2
    eq_3_24 = (m2 + mp) * rdd - S * (phd**2 * c**2 + thd**2)
    eq_3_25 = D * thdd + S * 2 * rd * thd + phd**2 * c * s * D
    eq_3_26 = D * (phdd * c**2 - 2 * phd * thd * c * s) + S * 2 * rd * phd * c**2
    for derived, printed in zip(lhs, (eq_3_24, eq_3_25, eq_3_26)):
        assert sp.simplify(sp.expand(derived - printed)) == 0


def test_rigid_model_gravity_is_the_gradient_of_3_17():
    m, _, (r, th, ph, rd, thd, phd, rdd, thdd, phdd, m1, mp, L1, L2, m2, g) = _rigid_equations()
    mu = m.params[4]
    V_3_17 = m1 * g * L1 / 2 * sp.sin(th) + m2 * g * (L1 + r - L2 / 2) * sp.sin(th) + mp * g * (L1 + r) * sp.sin(th)
    for term in ("gravity_distributed", "gravity_lumped"):
        Q = m.forces[term].subs(mu, m2 / L2)
        expected = [-sp.diff(V_3_17, v) for v in (r, th, ph)]
        for a, b in zip(Q, expected):
            assert sp.simplify(a - b) == 0


def test_rigid_model_has_no_flexible_terms():
    m = derive(0)
    assert m.dof == 3
    assert m.modal == []
    for term in ("elastic", "axial_centripetal", "axial_gravity", "distributed_load"):
        assert all(sp.simplify(e) == 0 for e in m.forces[term])
