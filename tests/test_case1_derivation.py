"""Case 1 (both beams flexible): the shipped generated code is a fresh derivation's, and without beam-1 modes
the model is exactly case 2."""

import os
import types

import numpy as np
import pytest

from flexarm.generated import load_equations
from flexarm.models.case1 import codegen
from flexarm.models.case1.constants import constant_vector
from flexarm.modes import ClampedFreeModes

#: The one shipped case-1 module re-derived in the default suite (about 10 s); the others are checked by
#: ``python -m flexarm.derivation --check`` and, with FLEXARM_CHECK_ALL_DERIVATIONS=1, by the test below.
FAST_COUNTS = (1, 2)


def test_shipped_case1_equations_equal_a_fresh_derivation():
    n1, n2 = FAST_COUNTS
    shipped = codegen.module_path("eom", n1, n2).read_text(encoding="utf-8")
    assert shipped == codegen.generate_source(n1, n2), (
        f"generated/eom_c1_n{n1}_{n2}.py is stale: run `python -m flexarm.derivation --case 1` and commit it")


@pytest.mark.slow
@pytest.mark.skipif(not os.environ.get("FLEXARM_CHECK_ALL_DERIVATIONS"),
                    reason="several minutes: set FLEXARM_CHECK_ALL_DERIVATIONS=1 (or run python -m flexarm.derivation "
                           "--check)")
@pytest.mark.parametrize("counts", codegen.SHIPPED_MODE_COUNTS)
def test_every_shipped_case1_module_equals_a_fresh_derivation(counts):
    from flexarm.models.case1.derivation import derive

    m = derive(*counts)
    assert codegen.module_path("eom", *counts).read_text(encoding="utf-8") == codegen.generate_source(*counts, m)
    assert codegen.module_path("lin", *counts).read_text(encoding="utf-8") == codegen.generate_linear_source(*counts, m)


def test_shipped_modules_have_the_case2_interface():
    for n1, n2 in codegen.SHIPPED_MODE_COUNTS:
        eom = codegen.load_equations(n1, n2)
        lin = codegen.load_jacobians(n1, n2)
        case2 = load_equations(n2)
        assert eom.DOF == 3 + 2 * n2 + 2 * n1 == lin.DOF
        assert eom.FORCE_TERMS == case2.FORCE_TERMS and eom.ENERGY_TERMS == case2.ENERGY_TERMS
        assert eom.COORDINATES[: 3 + 2 * n2] == case2.COORDINATES  # beam 2's coordinates first, as in case 2
        assert eom.PARAMETERS[:7] == case2.PARAMETERS[:7] and eom.PARAMETERS[7] == "EI1"
        for name in ("mass_matrix", "inertial_forces", "generalized_forces", "energies"):
            assert callable(getattr(eom, name))


PHYSICAL = dict(m1=0.465, mp=0.07, L1=0.361, L2=2.0, mu=0.46831, EI=1121.9, g=9.81, EI1=4806.0)


def test_case1_without_beam1_modes_is_case2():
    """n1 = 0 (beam 1 rigid): every generated function equals case 2's, with beam 2's inner end behind the
    pivot (r < L2 − L1) and inside beam 1 (r > L2 − L1), and for r > L2 (the analytic continuation)."""
    mod = types.ModuleType("eom_c1_n0_1")
    exec(codegen.generate_source(0, 1), mod.__dict__)
    case2 = load_equations(1)
    modes = ClampedFreeModes(1)
    p1, p2 = (list(constant_vector(m, PHYSICAL, modes)) for m in (mod, case2))
    rng = np.random.default_rng(3)
    for r in (0.4, 1.2, 1.7, 1.95, 2.2):
        q = rng.normal(size=5) * 0.05
        q[0] = r
        qd = rng.normal(size=5)
        for name, args in (("mass_matrix", (q,)), ("inertial_forces", (q, qd)),
                           ("generalized_forces", (q, qd)), ("energies", (q, qd))):
            a = getattr(mod, name)(*[list(x) for x in args], p1)
            b = getattr(case2, name)(*[list(x) for x in args], p2)
            assert np.allclose(a, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(b))), (name, r)
