"""Energy and angular momentum are conserved where the model is conservative.

- All axes clamped, an initial beam deflection: the beam vibrates in the arm's (static) gravity field;
  every term left is conservative, including the report's axial stiffening (its tension is then
  constant), so kinetic + gravity + strain + axial energy is constant.
- All axes free and unforced, the report's extra terms off, distributed gravity: a plain Lagrangian
  system, so its energy is constant and so is the angular momentum about the vertical axis (φ is cyclic).
"""

import numpy as np
import pytest

from flexarm.controllers import ZeroInput
from flexarm.plant import FlexibleArm
from flexarm.runner import initial_state
from flexarm.simulator import simulate

from conftest import locked


def _drift(series):
    series = np.asarray(series)
    return np.max(np.abs(series - series[0])) / np.max(np.abs(series))


@pytest.mark.parametrize("gravity_on_beam", ["lumped", "distributed"])
def test_energy_conserved_with_axes_locked(make_config, gravity_on_beam):
    config = make_config(
        modes={"n": 2},
        model={"gravity_on_beam": gravity_on_beam},  # axial stiffening and eq. 37 load stay on (report)
        axes={"r": locked(2.0), "theta": locked(0.5), "phi": locked(0.2)},
        initial={"r": 2.0, "theta": 0.5, "phi": 0.2, "q1": [0.02, -0.002], "q2": [-0.01, 0.001]},
    )
    plant = FlexibleArm.from_config(config)
    q0, qd0 = initial_state(config, plant)
    # 1.5 s: about 9 periods of the first mode (37.7 rad/s = 6.0 Hz at r = 2 m), enough for a drift to show.
    # rtol 1e-9 keeps the integration's own drift 300 times below the bound asserted (3.1e-9 and 3.2e-9 of the
    # swing, lumped and distributed; 4.0e-10 and 3.8e-10 at 1e-10, which took 40 % more CPU)
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=1.5, output_step=0.01, method="DOP853",
                   rtol=1e-9, atol=1e-13)
    assert res.ok, res.message
    E = res["energy_total"]
    # Measure the drift against the energy of the vibration (what moves between kinetic and strain), not
    # against the total, which the arm's gravity potential would make large and the test lax.
    swing = np.ptp(res["energy_strain"])
    assert swing > 1e-3  # the beam really vibrates
    assert np.max(np.abs(E - E[0])) <= 1e-6 * swing
    assert np.all(res["r"] == 2.0) and np.all(res["theta"] == 0.5)


def test_energy_and_vertical_angular_momentum_conserved_all_axes_free(make_config):
    config = make_config(
        modes={"n": 2},
        model={"gravity_on_beam": "distributed", "axial_stiffening": False, "distributed_load": False},
        axes={"r": "free", "theta": "free", "phi": "free"},
        initial={"r": 1.5, "theta": 0.3, "phi": 0.0, "r_dot": 0.0, "theta_dot": 0.5, "phi_dot": 0.8,
                 "q1": [0.01, 0.001], "q2": [-0.005, 0.0005], "q1_dot": [0.05, 0.0], "q2_dot": [0.0, -0.01]},
    )
    plant = FlexibleArm.from_config(config)
    q0, qd0 = initial_state(config, plant)
    # 0.6 s: the arm swings down through θ = 0 while r stays inside (0, L2]
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=0.6, output_step=0.01, method="DOP853",
                   rtol=1e-10, atol=1e-12)
    assert res.ok and not res.warnings, res.message
    assert np.ptp(res["r"]) > 0.05 and np.ptp(res["theta"]) > 0.05  # the rigid motion is substantial
    E = res["energy_total"]
    h = [plant.angular_momentum_vertical(q, qd) for q, qd in zip(_coords(res, plant), _rates(res, plant))]
    assert np.ptp(res["energy_kinetic"]) > 0.1 * np.max(np.abs(E))  # energy really changes form
    assert _drift(E) <= 1e-6
    assert _drift(h) <= 1e-6


def test_report_terms_do_work_on_the_free_system(make_config):
    """The eq. 37 load is not derived from the energies: with it on, the free system's energy drifts."""
    kw = dict(
        modes={"n": 2},
        axes={"r": "free", "theta": "free", "phi": "free"},
        initial={"r": 1.2, "theta": 0.3, "r_dot": 0.1, "theta_dot": 0.5, "phi_dot": 1.5},
    )
    plain = make_config(model={"gravity_on_beam": "distributed", "axial_stiffening": False,
                               "distributed_load": False}, **kw)
    report = make_config(model={"gravity_on_beam": "distributed", "axial_stiffening": False,
                                "distributed_load": True}, **kw)
    drifts = []
    for config in (plain, report):
        plant = FlexibleArm.from_config(config)
        q0, qd0 = initial_state(config, plant)
        # 0.25 s: the load does work as soon as the arm moves (the report run's drift, 2.6e-5 here, is ten orders
        # above the plain run's rounding-level one); energy over a longer free swing is the test above's.
        # rtol 1e-9 decides it as 1e-11 did, at 60 % of the CPU: the drifts were 2.8e-15 and 2.5723451e-5 at
        # 1e-11 (atol 1e-13), 4.6e-15 and 2.5723451e-5 at 1e-9 (atol 1e-12)
        res = simulate(plant, ZeroInput(), q0, qd0, t_end=0.25, output_step=0.01, method="DOP853",
                       rtol=1e-9, atol=1e-12)
        drifts.append(_drift(res["energy_total"]))
    assert drifts[0] < 1e-7
    assert drifts[1] > 1e3 * drifts[0]


def _coords(res, plant):
    names = res.metadata["coordinates"]
    return np.column_stack([res[c] for c in names])


def _rates(res, plant):
    names = res.metadata["coordinates"]
    return np.column_stack([res[c + "_dot"] for c in names])
