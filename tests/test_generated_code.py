"""The shipped generated equations are exactly what a fresh derivation produces."""

import pytest

from flexarm.derivation.codegen import SHIPPED_MODE_COUNTS, generate_source, module_path


@pytest.mark.slow
@pytest.mark.parametrize("n", SHIPPED_MODE_COUNTS)
def test_shipped_module_equals_fresh_derivation(n):
    shipped = module_path(n).read_text(encoding="utf-8")
    fresh = generate_source(n)
    assert shipped == fresh, (
        f"src/flexarm/generated/eom_n{n}.py is stale: run `python -m flexarm.derivation` and commit the result"
    )


def test_generated_module_interface_matches_derivation_for_n2():
    from flexarm.derivation.model import coordinate_names
    from flexarm.generated import load_equations

    eom = load_equations(2)
    assert eom.COORDINATES == tuple(coordinate_names(2))
    assert eom.DOF == 7  # the report's seven degrees of freedom
    # every modal symbol the code needs is either a named integral or a tip/midpoint value
    modal = eom.PARAMETERS[7:]
    assert all(name in eom.INTEGRALS or name[:2] in ("Pt", "Pm") for name in modal)
