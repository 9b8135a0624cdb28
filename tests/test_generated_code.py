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
