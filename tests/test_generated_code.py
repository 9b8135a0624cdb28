"""The shipped generated equations are exactly what a fresh derivation produces."""

from functools import cache

import pytest

from flexarm.derivation.codegen import SHIPPED_MODE_COUNTS, generate_source, module_path


@cache
def _derived(n: int):
    """The fresh derivation of n modes, made once in this process for the tests of this file (n = 2: ~4 s)."""
    from flexarm.derivation.model import derive

    return derive(n)


#: Mode counts whose fresh derivation is marked slow (part of the default command; ``-m "not slow"`` leaves them
#: out): n = 3 and 4 take 13.5 and 21.8 s of CPU (derivation and code generation, cold, measured in the full suite
#: on the shared 2-core machine).
SLOW_COUNTS = (3, 4)


@pytest.mark.parametrize("n", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW_COUNTS else n
                               for n in SHIPPED_MODE_COUNTS])
def test_shipped_module_equals_fresh_derivation(n):
    shipped = module_path(n).read_text(encoding="utf-8")
    fresh = generate_source(n, _derived(n))
    assert shipped == fresh, (
        f"src/flexarm/generated/eom_n{n}.py is stale: run `python -m flexarm.derivation` and commit the result"
    )


@pytest.mark.parametrize("n", [2])
def test_shipped_jacobians_equal_fresh_derivation(n):
    """Byte-for-byte for the default n = 2 (the same generator writes n = 1, 3, 4, which take 7 s to a minute
    more: `flexarm derive --check` compares them, and tests/test_linearize.py's
    test_shipped_jacobians_are_the_derivatives_of_the_shipped_equations catches a stale file numerically).  From
    the same fresh derivation as the equations' test above (here, not in test_linearize.py, to derive it once)."""
    from flexarm.derivation.linear_codegen import generate_linear_source, linear_module_path

    assert linear_module_path(n).read_text(encoding="utf-8") == generate_linear_source(n, _derived(n)), (
        f"src/flexarm/generated/lin_n{n}.py is stale: run `python -m flexarm.derivation` and commit the result")


def test_generated_module_interface_matches_derivation_for_n2():
    from flexarm.derivation.model import coordinate_names
    from flexarm.generated import load_equations

    eom = load_equations(2)
    assert eom.COORDINATES == tuple(coordinate_names(2))
    assert eom.DOF == 7  # the report's seven degrees of freedom
    # every modal symbol the code needs is either a named integral or a tip/midpoint value
    modal = eom.PARAMETERS[7:]
    assert all(name in eom.INTEGRALS or name[:2] in ("Pt", "Pm") for name in modal)


def test_generated_code_evaluates_the_derived_expressions():
    """The code generator regroups the expressions (by monomials, then common subexpressions) for speed; the
    numbers must be those of the derivation's own expressions, evaluated directly by SymPy."""
    import numpy as np
    import sympy as sp

    from flexarm.derivation.codegen import FORCE_TERMS
    from flexarm.generated import load_equations

    m = _derived(2)
    eom = load_equations(2)
    args = list(m.q) + list(m.qd) + list(m.params) + list(m.modal)
    direct = {
        "mass_matrix": sp.lambdify(args, sp.Matrix(m.mass_matrix), "numpy"),
        "inertial_forces": sp.lambdify(args, sp.Matrix(list(m.inertial_forces)), "numpy"),
        "generalized_forces": sp.lambdify(
            args, sp.Matrix([list(m.forces[t]) for t in FORCE_TERMS]), "numpy"),
    }
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = rng.normal(size=m.dof) * 0.3
        q[0] = rng.uniform(0.2, 2.0)
        qd = rng.normal(size=m.dof)
        p = rng.uniform(0.1, 2.0, size=len(eom.PARAMETERS))
        values = [*q, *qd, *p]
        got = {"mass_matrix": eom.mass_matrix(q, p), "inertial_forces": eom.inertial_forces(q, qd, p),
               "generalized_forces": eom.generalized_forces(q, qd, p)}
        for name, f in direct.items():
            want = np.asarray(f(*values), dtype=float).reshape(np.shape(got[name]))
            assert np.allclose(got[name], want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want))), name


def test_grouping_by_monomials_is_sympys_poly_form():
    """grouped_by_monomials skips sp.Poly's domain round trip where it is the identity; on every kind of
    coefficient (polynomial, sin and cos of one angle, a denominator, another function, terms that cancel) it
    gives exactly the expression of the Poly-based form the shipped modules were generated with."""
    import sympy as sp

    from flexarm.derivation.codegen import _grouped_by_poly, grouped_by_monomials

    r, th, a, b, mu = sp.symbols("r theta a b mu")
    ad, bd = sp.symbols("a_dot b_dot")
    L = sp.Symbol("L", positive=True)
    s, c = sp.sin(th), sp.cos(th)
    exprs = [
        3 * mu * r**2 * ad**2 + mu * L * ad * bd - sp.Rational(1, 2) * r * ad * bd + 7,  # ZZ[..], QQ[..]
        (s * ad + c * bd) ** 2 * mu * r + s * c * ad,  # sin and cos of theta: EX
        mu * ad * bd / r + L * r * ad * bd - 2 * a * bd**2 / r**3 + ad / (2 * r),  # 1/r: a fraction field
        sp.sqrt(r) * ad**2 + sp.exp(th) * ad * bd + ad**2,  # other functions
        (a + b) * ad - a * ad - b * ad + r * bd,  # a coefficient that cancels
        mu * (r * ad + a * bd) ** 3 / (L * r),
    ]
    for e in exprs:
        grouped = grouped_by_monomials(e, [ad, bd])
        assert grouped == _grouped_by_poly(e, [ad, bd]) and sp.srepr(grouped) == sp.srepr(_grouped_by_poly(e, [ad, bd]))
        assert sp.expand(grouped - e) == 0


def test_derivative_is_sympys_diff():
    """The derivation's own ∂/∂x (Leibniz rule without the products of factors free of x, differentiators shared
    between calls) is exactly sp.diff's expression, the nan of an infinite factor times 0 included."""
    import sympy as sp

    from flexarm.derivation.model import derivative

    x, y, z = sp.symbols("x y z")
    exprs = [x**2 * y * sp.sin(x) * z + y / x, sp.cos(y) * x * y**3 - 3 * x, sp.oo * x * y + z, (x + y) ** 3 * z]
    shared: dict = {}
    for e in exprs:
        for v in (x, y):
            assert derivative(e, v) == sp.diff(e, v) == derivative(e, v, shared)
            assert sp.srepr(derivative(e, v, shared)) == sp.srepr(sp.diff(e, v))


def test_expanded_inertial_forces_are_the_expansion_of_h():
    """The code generator groups h from the derivation's expanded rows instead of expanding h itself."""
    import sympy as sp

    m = _derived(2)
    assert m.inertial_forces_expanded == [sp.expand(e) for e in m.inertial_forces]


def test_factor_terms_is_sympys():
    """flexarm's factor_terms (SymPy's steps, the gcd of the terms on plain dictionaries) gives exactly
    sp.factor_terms's expression on sums of monomials with common factors, signs, denominators and powers, and
    on anything else (which it leaves to SymPy)."""
    import random

    import sympy as sp

    from flexarm.derivation.terms import factor_terms

    r, th, a, b = sp.symbols("r theta a b")
    L, mu = sp.symbols("L mu", positive=True)
    atoms = [r, a, b, L, mu, sp.sin(th), sp.cos(th)]
    rng = random.Random(3)
    sums = []
    for _ in range(60):
        common = sp.Mul(*[rng.choice(atoms) ** rng.choice([-1, 1, 2]) for _ in range(rng.randint(0, 2))])
        terms = [sp.Rational(rng.choice([-6, -2, -1, 1, 3, 4]), rng.choice([1, 2, 3])) * common
                 * sp.Mul(*[rng.choice(atoms) ** rng.choice([-2, -1, 1, 2, 3]) for _ in range(rng.randint(0, 3))])
                 for _ in range(rng.randint(1, 5))]
        sums.append(sp.Add(*terms))
    sums += [-2 * r * a - 4 * r**2 * b, r / 2 + 1, r / 2 + L / 4, (a + b) * r + r, sp.exp(a) * r + 2 * r, a, 3]
    for e in sums:
        assert sp.srepr(factor_terms(e)) == sp.srepr(sp.factor_terms(e)), e
