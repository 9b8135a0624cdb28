"""Structural damping (arm.damping_ratio): per-mode modal damping of the flexible coordinates. With the axes clamped
each mode of the arm decays with the logarithmic decrement of its ζ, at the current r; the energy decays
monotonically; the report's default (ζ = 0) adds nothing."""

import math

import numpy as np
import pytest

from flexarm.controllers import ZeroInput
from flexarm.elements import ModalDamping
from flexarm.errors import ParameterError
from flexarm.plant import FlexibleArm
from flexarm.runner import initial_state
from flexarm.simulator import simulate

from conftest import locked

ZETA = (0.03, 0.08)


def _clamped(make_config, r=1.5, g=0.0, zeta=ZETA, theta=0.0):
    config = make_config(arm={"g": g, "damping_ratio": list(zeta) if isinstance(zeta, tuple) else zeta},
                         axes={"r": locked(r), "theta": locked(theta), "phi": locked(0.0)},
                         initial={"r": r, "theta": theta})
    plant = FlexibleArm.from_config(config)
    return config, plant, *initial_state(config, plant)


@pytest.mark.parametrize("direction", [0, 1])
@pytest.mark.parametrize("mode", [0, 1])
def test_each_clamped_mode_decays_with_the_logarithmic_decrement_of_its_zeta(make_config, mode, direction):
    """Started in mode i (V or W), its modal coordinate η = φ_iᵀ M q is A e^(−ζωt) cos(ω_d t): over k damped
    periods it falls by e^(−k δ), δ = 2π ζ/√(1 − ζ²)."""
    r = 1.5
    config, plant, q0, qd0 = _clamped(make_config, r=r)
    damping = next(e for e in plant.force_elements if isinstance(e, ModalDamping))
    omega, phi, g = damping.modes(q0)[direction]
    q0[g] = 1e-4 * phi[:, mode]  # a small amplitude: the linear modes of the (geometrically nonlinear) model
    zeta, w = ZETA[mode], omega[mode]
    period = 2 * math.pi / (w * math.sqrt(1 - zeta**2))
    periods = 3
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=periods * period * (1 + 1e-9), output_step=period / 8,
                   method="DOP853", rtol=1e-11, atol=1e-16)
    assert res.ok, res.message
    M = plant.mass_matrix(q0)[np.ix_(g, g)]
    labels = [plant.coordinate_labels[i] for i in g]
    eta = phi[:, mode] @ M @ np.array([res[c] for c in labels])
    decrement = np.log(eta[0] / eta[8 * periods]) / periods
    assert decrement == pytest.approx(2 * math.pi * zeta / math.sqrt(1 - zeta**2), rel=1e-4)
    # the other mode stays unexcited: the damping does not couple the modes
    other = phi[:, 1 - mode] @ M @ np.array([res[c] for c in labels])
    assert np.max(np.abs(other)) < 1e-6 * abs(eta[0])


def test_the_modes_are_those_of_the_clamped_arm_at_the_current_r(make_config):
    """The damping's modes at r are the arm's clamped frequencies (flexarm.analysis.frequencies), and
    Φᵀ C Φ = diag(2 ζ_i ω_i) at every r."""
    from flexarm.analysis.frequencies import natural_frequencies

    for r in (0.8, 1.3, 2.0):
        config, plant, q0, _ = _clamped(make_config, r=r)
        damping = plant.force_elements[0]
        (omega, phi, g), _ = damping.modes(q0)
        assert np.allclose(omega, sorted(set(np.round(natural_frequencies(plant, (r, 0.0, 0.0)), 6)))[:2], rtol=1e-6)
        C = damping.damping_matrix(q0)[np.ix_(g, g)]
        assert np.allclose(phi.T @ C @ phi, np.diag(2 * np.array(ZETA) * omega), rtol=1e-10, atol=1e-10)


def test_energy_decays_monotonically(make_config):
    """Axes clamped with gravity and the axial stiffening (conservative when clamped): with ζ > 0 the total
    energy only falls; with the report's ζ = 0 it is constant."""
    config, plant, q0, qd0 = _clamped(make_config, r=1.8, g=9.81, zeta=0.05, theta=0.4)
    q0[3:] = [0.01, -0.001, 0.004, 0.0005]
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=0.4, output_step=0.002, method="DOP853", rtol=1e-10,
                   atol=1e-13)
    assert res.ok
    E = res["energy_total"]
    swing = np.ptp(res["energy_strain"])
    assert np.all(np.diff(E) <= 1e-9 * swing)
    assert E[0] - E[-1] > 0.5 * (E[0] - E.min()) > 0 and E[0] - E[-1] > 0.3 * swing
    undamped = FlexibleArm.from_config(make_config(arm={"g": 9.81}, axes={"r": locked(1.8), "theta": locked(0.4),
                                                                         "phi": locked(0.0)}))
    assert undamped.force_elements == []  # ζ = 0: nothing added, the report's model


def test_bad_damping_values_are_clear_errors(make_config):
    with pytest.raises(ParameterError, match=r"arm\.damping_ratio = 1(\.0)? is out of range: must be >= 0 and < 1"):
        make_config(arm={"damping_ratio": 1.0})
    with pytest.raises(ParameterError, match=r"arm\.damping_ratio\[1\] = -0\.1 is out of range"):
        make_config(arm={"damping_ratio": [0.1, -0.1]})
    with pytest.raises(ParameterError, match=r"must be one value or have modes\.n = 2 entries \(the modes per direction, lowest first\), not 3"):
        make_config(arm={"damping_ratio": [0.1, 0.1, 0.1]})
