"""Natural frequencies against closed forms: the cantilever with tip mass, and the spinning beam's
Southwell coefficient (centrifugal stiffening and spin softening)."""

import numpy as np
import pytest
from scipy.optimize import brentq

from flexarm.analysis.frequencies import natural_frequencies
from flexarm.plant import FlexibleArm

from conftest import locked


def _plant(make_config, n, **arm):
    return FlexibleArm.from_config(make_config(
        modes={"n": n}, arm={"g": 0.0, **arm},
        model={"gravity_on_beam": "distributed", "axial_stiffening": True, "distributed_load": False},
        axes={"r": locked(2.0), "theta": locked(0.0), "phi": locked(0.0)}, initial={"r": 2.0}))


def _tip_mass_cantilever(beta_guess_interval, ratio):
    """Root β of 1 + cos β cosh β + ratio·β (cos β sinh β − sin β cosh β) = 0, ratio = m_tip/(μ L)."""
    f = lambda b: 1 + np.cos(b) * np.cosh(b) + ratio * b * (np.cos(b) * np.sinh(b) - np.sin(b) * np.cosh(b))
    return brentq(f, *beta_guess_interval)


@pytest.mark.parametrize("mp", [0.0, 0.07, 0.5])
def test_cantilever_with_tip_mass(make_config, mp):
    L = 2.0
    freqs = {}
    for n in (2, 4):
        plant = _plant(make_config, n, mp=mp)
        freqs[n] = natural_frequencies(plant, [L, 0.0, 0.0])
    a = plant.arm
    scale = np.sqrt(a.EI / (a.mass_per_length * L**4))
    ratio = mp / (a.mass_per_length * L)
    exact = [_tip_mass_cantilever(iv, ratio) ** 2 * scale for iv in ((0.5, 3.0), (3.2, 6.2))]
    for k in range(2):  # both bending directions give the same pair (V and W)
        w_v, w_w = freqs[4][2 * k], freqs[4][2 * k + 1]
        assert w_v == pytest.approx(w_w, rel=1e-9)
    # Rayleigh–Ritz: upper bounds converging to the exact values
    for k, w in enumerate(exact):
        assert freqs[4][2 * k] >= w * (1 - 1e-9)
        assert freqs[2][2 * k] >= freqs[4][2 * k] * (1 - 1e-9)
    assert freqs[4][0] == pytest.approx(exact[0], rel=2e-4)
    assert freqs[4][2] == pytest.approx(exact[1], rel=5e-3)
    if mp == 0.0:  # the assumed modes are then the exact eigenfunctions
        assert freqs[2][0] == pytest.approx(exact[0], rel=1e-9)
        assert freqs[2][2] == pytest.approx(exact[1], rel=1e-9)


def test_spinning_beam_southwell_coefficient(make_config):
    """A beam spinning at Ω about the vertical (no hub, no tip mass): flapwise ω² = ω0² + K Ω² with the
    Southwell coefficient K = 1.193 of the first mode; in the plane of rotation ω² = ω0² + (K − 1) Ω²
    (the axial-force stiffening minus the spin softening, which the kinetic energy supplies)."""
    plant = _plant(make_config, 2, mp=0.0, L1=0.0, m1=0.0)
    omega0 = natural_frequencies(plant, [2.0, 0.0, 0.0])
    spin = 3.0
    spun = natural_frequencies(plant, [2.0, 0.0, 0.0], rigid_rates=(0.0, 0.0, spin))
    gains = (spun[:2] ** 2 - omega0[:2] ** 2) / spin**2
    in_plane, flapwise = np.sort(gains)
    assert flapwise == pytest.approx(1.193, abs=2e-3)
    assert in_plane == pytest.approx(0.193, abs=2e-3)


def test_without_axial_stiffening_the_spin_only_softens(make_config):
    plant = FlexibleArm.from_config(make_config(
        modes={"n": 2}, arm={"g": 0.0, "mp": 0.0, "L1": 0.0, "m1": 0.0},
        model={"axial_stiffening": False, "distributed_load": False},
        axes={"r": locked(2.0), "theta": locked(0.0), "phi": locked(0.0)}, initial={"r": 2.0}))
    omega0 = natural_frequencies(plant, [2.0, 0.0, 0.0])
    spun = natural_frequencies(plant, [2.0, 0.0, 0.0], rigid_rates=(0.0, 0.0, 3.0))
    gains = np.sort((spun[:2] ** 2 - omega0[:2] ** 2) / 9.0)
    assert gains == pytest.approx([-1.0, 0.0], abs=1e-6)  # the classic linear-model spin softening
