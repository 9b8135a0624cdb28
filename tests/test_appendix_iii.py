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


def test_rigid_leadscrew_model_is_equation_3_31_and_4_2(make_config, rng):
    """n = 0 with the report's drives: r̈ = u1/(m2+mp), θ̈ = u2/D, φ̈ from (3-26) as in (4-2); locked without input."""
    import numpy as np

    from flexarm.plant import FlexibleArm

    plant = FlexibleArm.from_config(make_config(modes={"n": 0}))
    a = plant.arm
    for _ in range(20):
        r, th = rng.uniform(0.2, 2.0), rng.uniform(-1.2, 1.2)
        q = np.array([r, th, rng.uniform(-3, 3)])
        qd = rng.normal(0, 1, 3)
        u = rng.normal(0, 3, 3)
        rate, qdd = plant.state_derivative(0.0, q, qd, u)
        D = a.m1 * a.L1**2 / 3 + a.m2 * a.L2**2 / 12 + a.m2 * (a.L1 + r - a.L2 / 2) ** 2 + a.mp * (a.L1 + r) ** 2
        S = a.m2 * (a.L1 + r - a.L2 / 2) + a.mp * (a.L1 + r)
        c, s = np.cos(th), np.sin(th)
        y4, y5, y6 = qd
        y6_dot = (2 * D * y6 * y5 * c * s - 2 * y4 * y6 * c**2 * S + u[2]) / (D * c**2)  # eq. 4-2
        assert np.allclose(qdd, [u[0] / (a.m2 + a.mp), u[1] / D, y6_dot], rtol=1e-11, atol=1e-12)
        assert np.array_equal(rate, qd)
        rate, qdd = plant.state_derivative(0.0, q, qd, np.array([0.0, 0.0, u[2]]))
        assert rate[0] == rate[1] == 0.0 and qdd[0] == qdd[1] == 0.0  # sgn|u| = 0: the screws hold
