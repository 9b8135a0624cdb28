"""Case 1 conserves energy and the angular momentum about the vertical where the model is conservative.

- Every axis free and unforced, the plain-Lagrangian options (distributed gravity, no axial stiffening, no
  eq. 37 load): energy and ∂T/∂φ̇ are constant, also while beam 2's inner end passes the pivot
  (r = L2 − L1, where the overlap stops growing into the tail and the strain force on r has its kink).
- Every axis clamped with the report's options: the beams vibrate in a static field (the axial tension is
  then constant), so kinetic + gravity + strain + axial energy is constant.
"""

import numpy as np

from flexarm import compiled
from flexarm.controllers import IntegralStateFeedback, Reference
from flexarm.parameters import config_from_dict
from flexarm.runner import build_plant, initial_state

from conftest import locked

#: The report's servo with every gain zero: u ≡ 0 (unforced), in the form the compiled loop runs (the case-1
#: arm's beam-1 modes reach ~1e4 rad/s, so an explicit integration takes ~1e4 steps per second).
SERVO_OFF = IntegralStateFeedback(omega=(0.0, 0.0, 0.0), zeta=(0.0, 0.0, 0.0), ki=(0.0, 0.0, 0.0),
                                  nominal_inertia=(1.0, 1.0, 1.0), reference=Reference((0.0, 0.0, 0.0)),
                                  linearization_point=(0.0, 0.0, 0.0))


def _drift(series):
    series = np.asarray(series)
    return np.max(np.abs(series - series[0])) / np.max(np.abs(series))


def _run(config, t_end, beam1_q=None, beam1_qd=None, rtol=1e-10, atol=1e-12):
    plant = build_plant(config)
    q0, qd0 = initial_state(config, plant)
    first = 3 + 2 * plant.n  # beam 1's coordinates follow beam 2's
    if beam1_q is not None:
        q0[first : first + len(beam1_q)] = beam1_q
    if beam1_qd is not None:
        qd0[first : first + len(beam1_qd)] = beam1_qd
    res = compiled.simulate(plant, SERVO_OFF, q0, qd0, t_end=t_end, output_step=0.01, rtol=rtol, atol=atol)
    assert res.ok, res.message
    assert np.all(res["F_c"] == 0.0) and np.all(res["T_c_phi"] == 0.0)
    return plant, res


def test_energy_and_vertical_angular_momentum_conserved_all_axes_free():
    config = config_from_dict({
        "modes": {"n": 2, "n1": 2},
        "model": {"case": 1, "gravity_on_beam": "distributed", "axial_stiffening": False, "distributed_load": False},
        "axes": {"r": "free", "theta": "free", "phi": "free"},
        "initial": {"r": 1.55, "theta": 0.3, "r_dot": 1.0, "theta_dot": 0.5, "phi_dot": 0.8,
                    "q1": [0.01, 0.0], "q2": [-0.005, 0.0], "q1_dot": [0.05, 0.0]},
    })
    plant, res = _run(config, 0.4, beam1_q=[0.0005, 0.0, 0.0, 0.0], beam1_qd=[0.0, 0.0, 0.02, 0.0])  # v11, w11
    L2_minus_L1 = plant.arm.L2 - plant.arm.L1
    assert res["r"][0] < L2_minus_L1 - 0.05 and res["r"].max() > L2_minus_L1 + 0.05  # passes the kink
    assert np.ptp(res["v11"]) > 2e-4 and np.ptp(res["w11"]) > 2e-4  # beam 1 really bends
    E = res["energy_total"]
    assert np.ptp(res["energy_kinetic"]) > 0.2 * np.max(np.abs(E))  # energy really changes form
    names = res.metadata["coordinates"]
    Q = np.column_stack([res[c] for c in names])
    QD = np.column_stack([res[c + "_dot"] for c in names])
    h = [plant.angular_momentum_vertical(q, qd) for q, qd in zip(Q, QD)]
    assert _drift(E) <= 1e-8
    assert _drift(h) <= 1e-9


def test_energy_conserved_with_axes_clamped_and_the_report_terms():
    config = config_from_dict({
        "modes": {"n": 2, "n1": 2},  # report options: lumped gravity, axial stiffening, eq. 37 load
        "axes": {"r": locked(1.2), "theta": locked(0.5), "phi": locked(0.2)},
        "model": {"case": 1},
        "initial": {"r": 1.2, "theta": 0.5, "phi": 0.2, "q1": [0.01, -0.001], "q2": [-0.005, 0.0005]},
    })
    _, res = _run(config, 0.5, beam1_q=[0.0, 0.0, 0.0004, 0.0], atol=1e-13)
    swing = np.ptp(res["energy_strain"])
    assert swing > 1e-2
    assert np.max(np.abs(res["energy_total"] - res["energy_total"][0])) <= 1e-6 * swing
