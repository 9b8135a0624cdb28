"""Which modal integral each coefficient printed in the report is (docs/errata.md, table A).

The printed numbers are typed from the report's text (eqs. 38, Appendix II, the listing's named constants)
and compared, to the digits printed, with integrals flexarm computes.  A coefficient that matches no
integral is listed in the errata instead (e.g. eq. 38a's 0.7035 and 2.0314).
"""

import pytest

from flexarm.modes import ClampedFreeModes

MODES = ClampedFreeModes(2, 40)
I = MODES.integral  # (power of ξ, ((derivative, mode), ...))


def omxi(factors):  # ∫(1 − ξ) f
    return I(0, factors) - I(1, factors)


def omxi2(factors):  # ∫(1 − ξ)² f
    return I(0, factors) - 2 * I(1, factors) + I(2, factors)


P1, P2, D1, D2 = (0, 1), (0, 2), (1, 1), (1, 2)

# (printed value, digits after the point it is printed to, computed value, where)
TABLE = [
    (0.68, 2, MODES.midpoint_values()[0], "eq. 38b/38d, AL1: lumped gravity, Φ1(1/2)"),
    (1.43, 2, MODES.midpoint_values()[1], "eq. 38b/38e, AL2: lumped gravity, Φ2(1/2)"),
    (2.0, 1, MODES.tip_values()[0], "payload terms 2 mp g: Φ1(1)"),
    (-2.0, 1, MODES.tip_values()[1], "payload terms −2 mp g: Φ2(1)"),
    (12.362, 3, MODES.eigenvalues[0] ** 4, "AL10: ∫Φ1''² = ε1⁴"),
    (485.519, 3, MODES.eigenvalues[1] ** 4, "AL11: ∫Φ2''² = ε2⁴"),
    (4.65, 2, I(0, (D1, D1)), "axial stiffening ∫Φ1'²"),
    (-7.38, 2, I(0, (D1, D2)), "axial stiffening ∫Φ1'Φ2'"),
    (32.42, 2, I(0, (D2, D2)), "axial stiffening ∫Φ2'²"),
    (3.08, 2, I(1, (D1, D1)), "axial stiffening ∫ξΦ1'²"),
    (-6.96, 2, I(1, (D1, D2)), "axial stiffening ∫ξΦ1'Φ2'"),
    (23.77, 2, I(1, (D2, D2)), "axial stiffening ∫ξΦ2'²"),
    (1.13, 2, I(2, (D1, D1)) / 2, "axial stiffening ½∫ξ²Φ1'²"),
    (-3.0, 1, I(2, (D1, D2)) / 2, "axial stiffening ½∫ξ²Φ1'Φ2'"),
    (9.73, 2, I(2, (D2, D2)) / 2, "axial stiffening ½∫ξ²Φ2'²"),
    (1.14, 2, 2 * I(1, (P1,)), "eq. 37 load: 2∫ξΦ1"),
    (0.182, 3, 2 * I(1, (P2,)), "eq. 37 load: 2∫ξΦ2"),
    (0.57, 2, I(1, (P1,)), "eq. 37 load and φ equation: ∫ξΦ1"),
    (0.09, 2, I(1, (P2,)), "φ equation: ∫ξΦ2 (0.091 in eq. 38e)"),
    (-0.02, 2, I(2, (P2,)) / 2, "eq. 37 load: ½∫ξ²Φ2"),
    (0.78, 2, I(0, (P1,)), "φ equation: ∫Φ1 (distributed first moment)"),
    (0.43, 2, I(0, (P2,)), "φ equation: ∫Φ2"),
    (0.5, 2, omxi((D1, P1)), "sliding terms: ∫(1−ξ)Φ1'Φ1"),
    (0.65, 2, omxi((D1, P2)), "sliding terms: ∫(1−ξ)Φ1'Φ2 (1.3 = 2 × 0.65)"),
    (-0.65, 2, omxi((D2, P1)), "sliding terms: ∫(1−ξ)Φ2'Φ1"),
    (0.76, 2, omxi2((D1, D1)), "A13: ∫(1−ξ)²Φ1'²"),
    (0.53, 2, omxi2((D1, D2)), "A14: ∫(1−ξ)²Φ1'Φ2'"),
    (4.34, 2, omxi2((D2, D2)), "A15: ∫(1−ξ)²Φ2'²"),
    (0.35, 2, I(1, (D1,)) - I(2, (D1,)), "φ equation: ∫ξ(1−ξ)Φ1'"),
    (-0.25, 2, I(1, (D2,)) - I(2, (D2,)), "φ equation: ∫ξ(1−ξ)Φ2'"),
]


@pytest.mark.parametrize("printed, digits, computed, where", TABLE, ids=[row[3] for row in TABLE])
def test_printed_coefficient_is_this_integral(printed, digits, computed, where):
    assert round(computed, digits) == pytest.approx(printed, abs=0.6 * 10**-digits), where


def test_eq_38a_coefficients_are_not_the_gravity_gradient():
    """eq. 38a prints −m2'' g cosθ (0.7035 q11 + 2.0314 q12)/r; the potential's r-gradient has Φ_i(1/2) or ∫Φ_i."""
    lumped = MODES.midpoint_values()
    distributed = [I(0, (P1,)), I(0, (P2,))]
    for printed, lump, dist in zip((0.7035, 2.0314), lumped, distributed):
        assert abs(printed - lump) > 0.02 and abs(printed - dist) > 0.07


def test_eq_38d_cubic_coefficient_is_slightly_off():
    """eq. 38d prints 0.225 r³ for ½∫ξ²Φ1 = 0.2227: the same integral, off in the third digit (errata)."""
    computed = I(2, (P1,)) / 2
    assert abs(computed - 0.225) < 0.003
    assert round(computed, 3) != 0.225
