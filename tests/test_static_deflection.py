"""Static tip deflection under gravity, axes clamped, against the Euler–Bernoulli cantilever with tip mass.

    δ_tip = g cosθ (μ L⁴ / (8 EI) + m_p L³ / (3 EI))

The assumed-modes solution converges to it as the number of modes grows (with distributed gravity).
The report's lumped gravity (the protruding mass at its midpoint) does not: it is a model error of ~14 %.
"""

import numpy as np
import pytest

from flexarm.analysis.static import static_deflection
from flexarm.plant import FlexibleArm

from conftest import locked


def _cantilever_tip(arm, L, theta):
    return arm.g * np.cos(theta) * (arm.mass_per_length * L**4 / (8 * arm.EI) + arm.mp * L**3 / (3 * arm.EI))


def _tip(make_config, n, gravity, theta=0.0, L=2.0):
    config = make_config(
        modes={"n": n},
        model={"gravity_on_beam": gravity, "axial_stiffening": False, "distributed_load": False},
        axes={"r": locked(L), "theta": locked(theta), "phi": locked(0.0)},
        initial={"r": L, "theta": theta},
    )
    plant = FlexibleArm.from_config(config)
    q = static_deflection(plant, [L, theta, 0.0])
    return plant.tip_deflection(q), _cantilever_tip(plant.arm, L, theta)


@pytest.mark.parametrize("n, tolerance", [(1, 1e-2), (2, 2.5e-3), (3, 3e-4), (4, 3e-4)])
def test_tip_deflection_matches_cantilever_formula(make_config, n, tolerance):
    (V, W), exact = _tip(make_config, n, "distributed")
    assert V < 0  # downwards: the arm sags under its weight (report: oscillation about a negative value)
    assert W == pytest.approx(0.0, abs=1e-15)  # gravity has no component out of the vertical plane
    assert abs(V + exact) / exact < tolerance


def test_error_tightens_with_more_modes(make_config):
    errors = [abs(_tip(make_config, n, "distributed")[0][0] + _tip(make_config, n, "distributed")[1]) for n in (1, 2, 3)]
    assert errors[0] > errors[1] > errors[2]


@pytest.mark.parametrize("theta", [0.3, -0.7])
def test_deflection_scales_with_cos_theta(make_config, theta):
    (V, _), exact = _tip(make_config, 3, "distributed", theta=theta, L=1.5)
    assert abs(V + exact) / exact < 5e-4


def test_lumped_gravity_underestimates_the_deflection(make_config):
    """The report's lumping (Φ_i(1/2) instead of ∫Φ_i) misses ~14 % of the static tip deflection."""
    (V, _), exact = _tip(make_config, 4, "lumped")
    error = (abs(V) - exact) / exact
    assert -0.16 < error < -0.12
