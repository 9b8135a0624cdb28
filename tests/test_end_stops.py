"""End stops on r (axes.r.end_stop): the elastic stop is a force element whose potential is in the energy total
(conserved through an undamped contact), it acts on the report's leadscrew r too, and its damper dissipates."""

import numpy as np
import pytest

from flexarm.controllers import Controller, ZeroInput
from flexarm.elements import ElasticEndStops
from flexarm.plant import FlexibleArm
from flexarm.runner import initial_state
from flexarm.simulator import simulate

PLAIN = {"gravity_on_beam": "distributed", "axial_stiffening": False, "distributed_load": False}


class ConstantInput(Controller):
    """u constant (N, N·m): a servo that only pushes."""

    def __init__(self, u):
        self.u = np.asarray(u, dtype=float)

    def output(self, t, q, qd, z):
        return self.u


def _free_r(make_config, damping=0.0, stiffness=2e4, **initial):
    config = make_config(model=PLAIN, axes={"r": {"drive": "free", "end_stop": "elastic", "stroke": [0.5, 1.6],
                                                  "stop_damping": damping, "stop_stiffness": stiffness},
                                            "theta": "prescribed", "phi": "free"},
                         initial={"r": 1.5, "r_dot": 0.5, "phi_dot": 0.3, "q1": [0.002, 0.0], **initial})
    plant = FlexibleArm.from_config(config)
    return config, plant, *initial_state(config, plant)


def test_energy_is_conserved_through_an_undamped_elastic_contact(make_config):
    """Free r (plain Lagrangian, gravity on, the arm spinning): r runs into the upper stop at 0.5 m/s and
    rebounds; kinetic + gravity + strain + the stop's ½ k δ² stays constant."""
    config, plant, q0, qd0 = _free_r(make_config)
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=0.6, output_step=1e-3, method="DOP853", rtol=1e-10, atol=1e-12)
    assert res.ok
    stop = plant.force_elements[0]
    assert isinstance(stop, ElasticEndStops)
    depth = res["r"] - 1.6
    assert depth.max() > 1e-3 and res["r_dot"][-1] < -0.3  # it hit the stop and came back
    stored = np.array([plant.energies(row[: plant.dof], row[plant.dof: 2 * plant.dof])["end_stop"]
                       for row in np.column_stack([res[c] for c in res.columns[1: 2 * plant.dof + 1]])])
    assert stored.max() == pytest.approx(0.5 * 2e4 * depth.max() ** 2, rel=1e-9)  # the stop's potential is counted
    E = res["energy_total"]
    assert np.ptp(E) < 1e-8 * stored.max()
    # the contact is a pair of events of the integration: its start (impact speed), its end (duration, the
    # peak force, located where dF/dt = 0: k times the deepest penetration, at least that of the samples)
    kinds = [e["kind"] for e in res.events]
    assert kinds == ["end_stop_contact", "end_stop_release"]
    touch, release = res.events
    assert touch["state"][0] == pytest.approx(1.6, abs=1e-9) and touch["impact_speed"] == pytest.approx(
        touch["state"][plant.dof], rel=1e-12)
    assert release["duration"] == pytest.approx(release["time"] - touch["time"], rel=1e-12)
    assert release["rebound_speed"] == pytest.approx(touch["impact_speed"], rel=1e-4)  # elastic: v out = v in
    assert 2e4 * depth.max() <= release["peak_force"] < 2e4 * depth.max() * (1 + 1e-3)


def test_the_stop_damper_dissipates_and_never_pulls(make_config):
    config, plant, q0, qd0 = _free_r(make_config, damping=60.0)
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=0.6, output_step=1e-3, method="DOP853", rtol=1e-10, atol=1e-12)
    E = res["energy_total"]
    assert np.all(np.diff(E) <= 1e-10) and E[0] - E[-1] > 0.01
    stop = plant.force_elements[0]
    forces = [stop.stop_force([r, 0, 0, 0, 0, 0, 0], [rd, 0, 0, 0, 0, 0, 0]) for r, rd in zip(res["r"], res["r_dot"])]
    assert max(forces) <= 0.0  # the upper stop only pushes r back


def test_the_report_leadscrew_is_stopped_by_the_elastic_stop(make_config):
    """(m2 + mp) r̈ = F_c + F_stop: a constant push of 20 N into the upper stop settles at δ = 20 N / k."""
    k = 1e5
    config = make_config(arm={"g": 0.0}, axes={"r": {"drive": "leadscrew", "end_stop": "elastic", "stroke": [0.5, 1.6],
                                                     "stop_stiffness": k, "stop_damping": 400.0},
                                               "theta": "prescribed", "phi": "prescribed"},
                         initial={"r": 1.58})
    plant = FlexibleArm.from_config(config)
    q0, qd0 = initial_state(config, plant)
    # max_step: the first trial step would otherwise reach far into the stiff stop
    res = simulate(plant, ConstantInput([20.0, 0.0, 0.0]), q0, qd0, t_end=0.6, output_step=0.01, method="DOP853",
                   rtol=1e-9, atol=1e-12, max_step=2e-3)
    assert res.ok
    assert res["r"][-1] == pytest.approx(1.6 + 20.0 / k, abs=2e-6)
    assert np.max(res["r"]) < 1.6 + 5e-3
