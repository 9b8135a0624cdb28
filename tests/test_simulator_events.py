"""Runs that fail midway say when and why and keep everything computed up to then."""

import numpy as np
import pytest
from conftest import locked

from flexarm.controllers import ZeroInput
from flexarm.failures import SingularMassMatrixError
from flexarm.plant import FlexibleArm
from flexarm.runner import initial_state, run
from flexarm.scenarios import load_scenario
from flexarm.simulator import output_grid, simulate


class _FailingPlant:
    """Wraps a plant and makes its mass matrix singular after ``t_fail`` (the report's S flag)."""

    def __init__(self, plant, t_fail, kind="singular"):
        self._plant, self.t_fail, self.kind = plant, t_fail, kind

    def __getattr__(self, name):
        return getattr(self._plant, name)

    def state_derivative(self, t, q, qd, u):
        if t > self.t_fail:
            if self.kind == "singular":
                raise SingularMassMatrixError(f"mass matrix singular at t = {t:.6g} s")
            rate, qdd = self._plant.state_derivative(t, q, qd, u)
            return rate, qdd * np.nan
        return self._plant.state_derivative(t, q, qd, u)


def _locked_config(make_config):
    return make_config(axes={"r": locked(1.5), "theta": locked(0.2), "phi": locked(0.0)},
                       initial={"r": 1.5, "theta": 0.2, "q1": [0.01, 0.0]})


@pytest.mark.parametrize("kind, event", [("singular", "singular_mass_matrix"), ("nan", "non_finite_state")])
def test_failure_keeps_samples_and_says_when(make_config, kind, event):
    config = _locked_config(make_config)
    plant = _FailingPlant(FlexibleArm.from_config(config), 0.5, kind)
    q0, qd0 = initial_state(config, plant)
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=2.0, output_step=0.05, method="RK45")
    assert res.status == "failed"
    assert res.events[-1]["kind"] == event
    assert 0.45 <= res.events[-1]["time"] <= 0.55
    assert len(res.events[-1]["state"]) == 2 * plant.dof
    assert "t = 0.5" in res.message or "t = 0.4" in res.message
    # what was computed before the failure is kept, and nothing after it
    assert 0.4 <= res.t[-1] <= 0.5
    assert np.all(np.isfinite(res["q11"]))
    assert np.allclose(res.t, output_grid(2.0, 0.05)[: len(res.t)])


def test_real_singular_mass_matrix_is_detected(make_config):
    """A free azimuth with the arm vertical and undeflected: no inertia about the vertical axis."""
    config = make_config(axes={"r": locked(1.0), "theta": locked(np.pi / 2), "phi": "free"},
                         initial={"r": 1.0, "theta": np.pi / 2})
    plant = FlexibleArm.from_config(config)
    q0, qd0 = initial_state(config, plant)
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=1.0, output_step=0.1)
    assert res.status == "failed" and res.events[-1]["kind"] == "singular_mass_matrix"
    assert "singular" in res.message and "t = 0" in res.message
    assert len(res.t) == 1  # the initial state is kept


def test_geometry_exit_warns_and_records_by_default():
    res = run(load_scenario("base", ["solver.t_end=2.0"]))
    assert res.ok
    exits = [e for e in res.events if e["kind"] == "geometry_exit"]
    assert exits and 0.5 < exits[0]["time"] < 1.5
    assert exits[0]["state"][0] == pytest.approx(2.0, abs=1e-6)  # r = L2 at the recorded crossing
    assert any("exceeded L2" in w for w in res.warnings)
    assert res.t[-1] == pytest.approx(2.0)


def test_the_summary_says_by_how_much_r_passed_l2_when_the_peak_rounds_to_l2():
    """A plan that ends at r = L2 leaves the servo crossing L2 by nanometres: the summary said 'r beyond L2 = 2 m
    ... peak 2 m', a contradiction to the reader; it now says 'peak 2 m + 1.6e-09 m'."""
    from types import SimpleNamespace

    from flexarm.validity.record import validity_lines

    def summary(peak_r):
        geometry = {"left": True, "first_exit": 0.47, "peak_r": peak_r, "peak_time": 0.55, "peak_exact": False,
                    "time_outside": 3.5, "came_back": True, "outside_at_end": False}
        return "\n".join(validity_lines(SimpleNamespace(metadata={"validity": {"L2": 2.0, "geometry": geometry}})))

    assert "peak 2 m + 1.6e-09 m at t = 0.55 s" in summary(2.0 + 1.6e-9)
    assert "peak 2.18546 m at t = 0.55 s" in summary(2.185462)
    assert "peak 2 m at t" in summary(2.0)  # a crossing located at L2 itself: nothing to add


def test_strict_geometry_stops_at_the_crossing():
    res = run(load_scenario("base", ["solver.t_end=2.0", "solver.strict_geometry=true"]))
    assert res.status == "failed" and "strict_geometry" in res.message
    assert res.message.endswith("stopped (solver.strict_geometry or solver.validity = 'strict')")  # either stops
    crossing = res.events[-1]["time"]
    assert res.t[-1] <= crossing < res.t[-1] + 0.05
    assert np.all(res["r"] <= 2.0 + 1e-12)
    # the validity record: r left L2 at the crossing and was outside for no time (the samples end before the
    # crossing: it said 'peak 1.99784 m at t = 0.85 s, -0.00333 s outside in total')
    g = res.metadata["validity"]["geometry"]
    assert g["left"] and g["first_exit"] == crossing and g["time_outside"] == 0.0 and not g["came_back"]
    assert g["peak_r"] == pytest.approx(2.0, abs=1e-6) and g["peak_time"] == crossing and g["peak_exact"]


def test_a_run_stopped_beyond_l2_after_its_last_sample_records_the_excursion_to_the_stop():
    """The fast servo sampled at 1 s (ms typed as s) drives r past L2 = 2 m at 0.0707 s and stops at 0.087 s with a
    singular mass matrix at r = 2.51 m, after the last sample (0.05 s): the record said 'peak 2 m at t = 0.07071 s,
    0 s outside in total, run stopped' and outside_at_end false; the stop's located state is the end."""
    res = run(load_scenario("fast", ["controller.sample_time=1"]))
    stop = res.events[-1]
    assert res.status == "failed" and stop["kind"] == "singular_mass_matrix" and stop["time"] > res.t[-1]
    exit_ = next(e for e in res.events if e["kind"] == "geometry_exit")
    assert stop["state"][0] > 2.0 and exit_["time"] < stop["time"]
    g = res.metadata["validity"]["geometry"]
    assert g["peak_r"] == stop["state"][0] and g["peak_time"] == stop["time"] and g["peak_exact"]
    assert g["time_outside"] == pytest.approx(stop["time"] - exit_["time"], rel=1e-12) and g["outside_at_end"]
    assert not g["came_back"]


def test_r_reaching_r_min_always_stops_at_the_located_crossing(make_config):
    # rigid model (n = 0): the beam slides in under gravity towards r = 0, outside the beam model
    config = make_config(modes={"n": 0}, axes={"r": "free", "theta": locked(1.2), "phi": locked(0.0)},
                         initial={"r": 0.3, "theta": 1.2, "r_dot": -1.0})
    plant = FlexibleArm.from_config(config)
    q0, qd0 = initial_state(config, plant)
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=2.0, output_step=0.01, method="RK45")
    r_min = 10 * np.sqrt(config.arm.A2)  # solver.r_min = "auto"
    assert res.status == "failed" and "solver.r_min" in res.message
    assert res.events[-1]["kind"] == res.solver_stats["stop_reason"] == "r_min"
    assert res.events[-1]["state"][0] == pytest.approx(r_min, abs=1e-9)
    # r(t) = r0 + ṙ0 t − g sinθ t²/2 reaches r_min at the root of the quadratic
    a, b, c = -0.5 * 9.81 * np.sin(1.2), -1.0, 0.3 - r_min
    t_cross = (-b - np.sqrt(b * b - 4 * a * c)) / (2 * a)
    assert res.events[-1]["time"] == pytest.approx(t_cross, abs=1e-6)
    assert res.t[-1] <= t_cross < res.t[-1] + 0.01
    assert np.all(res["r"] >= r_min)


def test_an_initial_r_below_r_min_stops_at_once(make_config):
    # (the configuration refuses initial.r <= solver.r_min: the simulator's own test, given such a start)
    config = make_config(modes={"n": 0})
    plant = FlexibleArm.from_config(config)
    q0, qd0 = initial_state(config, plant)
    q0[0] = 0.1  # below solver.r_min = 10·sqrt(A2) = 0.1315 m
    res = simulate(plant, ZeroInput(), q0, qd0, t_end=1.0, output_step=0.1)
    assert res.status == "failed" and res.solver_stats["stop_reason"] == "r_min"
    assert "initial protruding length r = 0.1 m" in res.message and len(res.t) == 1


def test_solver_statistics_recorded():
    res = run(load_scenario("rigid", ["solver.t_end=1.0"]))
    s = res.solver_stats
    assert s["method"] == "DOP853" and s["steps"] > 0 and s["rhs_evaluations"] >= s["steps"]
    assert s["wall_time_s"] > 0 and "jacobian_evaluations" in s


@pytest.mark.parametrize("method", ["LSODA", "BDF", "Radau", "RK45", "DOP853"])
def test_solvers_are_interchangeable(method):
    """Every solver reproduces the same rigid-body run (within tolerances).  Radau on SciPy's integrator (the
    reference path): on the default path the rigid arm's Radau is the compiled Radau IIA, whose part for n = 0
    would be built for this test alone (~15 s CPU cold, against 0.9 s for the run); the compiled Radau is
    test_compiled_radau.py's subject, on the n = 2 kernel, step for step against SciPy's."""
    ref = run(load_scenario("rigid", ["solver.t_end=3.0", "solver.rtol=1e-10", "solver.atol=1e-12"]))
    path = ["solver.backend=reference"] if method == "Radau" else []
    res = run(load_scenario("rigid", ["solver.t_end=3.0", f"solver.method={method}", "solver.rtol=1e-8",
                                      "solver.atol=1e-10", *path]))
    assert res.ok
    for name in ("r", "theta", "phi"):
        assert np.max(np.abs(res[name] - ref[name])) < 1e-5
