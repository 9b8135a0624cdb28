"""The plant's plug-in seams: a drive is a module giving its axis' equation, a force element adds a generalized
force (and its potential energy), and the structural model supplies the equations — none needs a simulator edit."""

import numpy as np
import pytest

from flexarm.controllers import ZeroInput
from flexarm.drives import DRIVES, AxisEquation, Drive
from flexarm.models import Case2Model
from flexarm.plant import FlexibleArm
from flexarm.runner import initial_state
from flexarm.simulator import simulate

from third_party import RadialSpring

PLAIN = {"gravity_on_beam": "distributed", "axial_stiffening": False, "distributed_load": False}


def test_a_conservative_force_element_keeps_the_free_arm_conservative(make_config):
    config = make_config(model=PLAIN, axes={"r": "free", "theta": "free", "phi": "free"},
                         initial={"r": 1.0, "theta": 0.3, "phi_dot": 0.5, "q1": [1e-3, 0.0]},
                         solver={"t_end": 0.4, "rtol": 1e-10, "atol": 1e-12, "output_step": 0.02})
    plant = FlexibleArm.from_config(config)
    plant.force_elements.append(RadialSpring(plant.dof))
    q0, qd0 = initial_state(config, plant)
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=0.4, output_step=0.02, method="DOP853", rtol=1e-10,
                   atol=1e-12)
    assert res.ok
    # the spring really acted: r moved towards r0 against gravity and the centrifugal pull
    assert np.max(res["r"]) > 1.0 + 1e-4
    E = np.array([plant.energies(row[:plant.dof], row[plant.dof:2 * plant.dof])["total"]
                  for row in np.column_stack([res[c] for c in res.columns[1:2 * plant.dof + 1]])])
    assert np.ptp(E) < 1e-7 * np.max(np.abs(E))
    e0 = plant.energies(q0, qd0)
    assert e0["spring"] == pytest.approx(0.5 * 40.0 * 0.2**2)


class ElasticCoupling(Drive):
    """A test drive: the axis is free, its input is a force plus a spring of the drive (k = 30 N·m/rad)."""

    kind = "test-spring-drive"

    def equation(self, t, q, qd, u):
        return AxisEquation(driven=False, force=u - 30.0 * q[self.index], added_inertia=0.2)


def test_a_new_drive_is_a_registered_module(make_config, monkeypatch):
    monkeypatch.setitem(DRIVES, "free", ElasticCoupling)  # every "free" axis now uses the test drive
    config = make_config(axes={"phi": "free"}, arm={"g": 0.0}, initial={"phi": 0.1},
                         solver={"t_end": 0.3, "output_step": 0.1})
    plant = FlexibleArm.from_config(config)
    q0, qd0 = initial_state(config, plant)
    qr, qdd = plant.state_derivative(0.0, q0, qd0, np.zeros(3))
    # the φ row is solved with the drive's added inertia and force: (M_φφ + 0.2) φ̈ + (coupling) = −30 φ
    M = plant.mass_matrix(q0)
    F = plant.free_coordinates
    M[2, 2] += 0.2
    f = plant.forces(q0, qd0, np.zeros(3))
    f[2] += -30.0 * 0.1
    expected = np.linalg.solve(M[np.ix_(F, F)], f[F])  # r, θ leadscrews locked at u = 0: q̈_C = 0
    assert np.allclose(qdd[F], expected, rtol=1e-12)
    assert qdd[2] < 0  # the spring pulls φ back


def test_the_case2_model_supplies_equations_constants_and_tip():
    model = Case2Model(2)
    assert model.eom.DOF == 7 and model.coordinate_labels[3:] == ["q11", "q12", "q21", "q22"]
    q = np.array([1.5, 0.2, 0.1, 1e-3, -2e-4, 5e-4, 1e-4])
    V, W = model.tip_deflection(q)
    assert np.allclose(model.tip_deflection_matrix() @ q, [V, W])
    # clamped–free modes normalised to ∫Φ² = 1 end at Φ_1(1) = 2, Φ_2(1) = −2 (the closed form: 2 (−1)^(i+1))
    assert V == pytest.approx(2 * 1e-3 + 2 * 2e-4, rel=1e-12) and W == pytest.approx(2 * 5e-4 - 2 * 1e-4, rel=1e-12)
