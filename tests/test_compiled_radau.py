"""The compiled Radau IIA (flexarm.compiled._radau): a closed form, SciPy's Radau over the same compiled equations
step for step, events at the same times, and the rule that chooses it (docs/performance.md "The compiled Radau").

The kernel is the n = 2 one (the report's, shared with the other compiled tests); the Radau
part is compiled once per model (a few seconds, then cached).  The runs are short: ~1 s CPU for the module
once the part is cached.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexarm import compiled
from flexarm.compiled import CompiledLoop
from flexarm.compiled.support import run_path
from flexarm.events import LinearEvent
from flexarm.plants import build_plant
from flexarm.runner import build_controller, initial_state, run
from flexarm.scenarios import load_variant
from flexarm.simulator import simulate

pytestmark = pytest.mark.skipif(not compiled.numba_available(), reason="numba is not installed")

SPINUP = "examples/spinup_krb.toml"
FREE = """
name = "free_vibration"
description = "beam clamped on the axis, every axis held, the first mode released"
[model]
preset = "report"
distributed_load = false
[arm]
L1 = 0.0
m1 = 0.0
mp = 0.0
L2 = 10.0
A2 = 4e-4
rho = 3000.0
EI = 1.4e4
g = 0.0
min_overlap = 0.0
[axes.r]
drive = "prescribed"
[axes.theta]
drive = "prescribed"
[axes.phi]
drive = "prescribed"
[initial]
r = 10.0
theta = 0.0
q1 = [0.01, 0.0]
[modes]
n = 2
[solver]
t_end = 5.0
output_step = 0.01
method = "Radau"
rtol = 1e-9
atol = 1e-12
"""


def _spinup(n=2, t_end=4.0, rtol=1e-6, atol=1e-9, extra=()):
    return load_variant(SPINUP, [f"modes.n={n}", f"solver.t_end={t_end}", "solver.method='Radau'",
                                 f"solver.rtol={rtol}", f"solver.atol={atol}", *extra]).config


def _both(config, events=()):
    """The compiled Radau and SciPy's Radau over the same compiled right-hand side, with ``events``."""
    plant = build_plant(config)
    controller = build_controller(config, plant)
    q0, qd0 = initial_state(config, plant)
    s = config.solver
    kw = dict(t_end=s.t_end, output_step=s.output_step, method="Radau", rtol=s.rtol, atol=s.atol, events=events)
    ours = compiled.simulate(plant, controller, q0, qd0, **kw)
    loop = CompiledLoop(plant, controller, purpose="rhs")
    scipy = simulate(plant, controller, q0, qd0, closed_loop=loop, **kw)
    return ours, scipy


@pytest.fixture(scope="module")
def spinup_pair():
    return _both(_spinup())


def test_free_vibration_is_the_clamped_free_cosine(tmp_path):
    """Every axis held, no gravity, no rotation: the modes are linear oscillators, uncoupled (the clamped-free
    eigenfunctions are orthogonal in mass and stiffness), so with the first one released q11 = q0 cos(ω1 t),
    ω1 = (β1 L)² sqrt(EI / (ρA L⁴)), β1 L = 1.8751 (the clamped-free beam's first eigenvalue), and q12 stays 0."""
    path = tmp_path / "free.toml"
    path.write_text(FREE)
    result = run(load_variant(str(path), []).config)
    assert result.solver_stats["backend"] == "compiled" and result.solver_stats["method"] == "Radau"
    omega = 1.8751040687119611 ** 2 / 10.0 ** 2 * np.sqrt(1.4e4 / 1.2)
    error = np.max(np.abs(np.asarray(result["q11"]) - 0.01 * np.cos(omega * result.t)))
    assert error < 1e-9 * 0.01 * 100  # rtol 1e-9 over 3 periods
    assert np.max(np.abs(np.asarray(result["q12"]))) < 1e-9 * 0.01 * 100


def test_same_steps_and_solution_as_scipy_radau(spinup_pair):
    """SciPy's algorithm step for step: the same accepted steps and Jacobians (the forward-difference increments
    differ from num_jac's, which moves Newton's iterates within its tolerance), the same samples to the
    tolerance."""
    ours, scipy = spinup_pair
    a, b = ours.solver_stats, scipy.solver_stats
    assert a["backend"] == "compiled" and a["method"] == "Radau"
    assert abs(a["steps"] - b["steps"]) <= 0.02 * b["steps"]
    assert abs(a["jacobian_evaluations"] - b["jacobian_evaluations"]) <= 2
    for name in ("phi", "q11", "q21", "phi_dot", "q11_dot"):
        x, y = np.asarray(ours[name]), np.asarray(scipy[name])
        assert np.max(np.abs(x - y)) <= 10 * (1e-9 + 1e-6 * np.max(np.abs(y))), name


def test_same_peak_as_dop853_at_tight_tolerance():
    """Radau at rtol 1e-6 against the kernel's DOP853 at rtol 1e-10 (the converged solution): the tip's peak."""
    radau = run(_spinup(t_end=8.0))
    dop = run(_spinup(t_end=8.0, rtol=1e-10, atol=1e-13, extra=["solver.method='DOP853'"]))
    assert radau.solver_stats["method"] == "Radau" and dop.solver_stats["method"] == "DOP853"
    w_r, w_d = np.asarray(radau["tip_W"]), np.asarray(dop["tip_W"])
    assert np.max(np.abs(w_r - w_d)) <= 1e-5 * np.max(np.abs(w_d))
    assert radau.solver_stats["rhs_evaluations"] < dop.solver_stats["rhs_evaluations"]


def test_events_at_the_same_times_as_scipy_radau():
    """A recorded linear event (φ crossing 1 rad, then 2 rad) found in machine code and located on the part's
    dense output at SciPy's Radau's times."""
    config = _spinup(t_end=6.0)
    n_states = 2 * build_plant(config).dof + build_controller(config, build_plant(config)).n_states
    w = np.zeros(n_states)
    w[2] = 1.0
    events = [LinearEvent("phi_1", w, 1.0), LinearEvent("phi_2", w, 2.0)]
    ours, scipy = _both(config, events)
    def times(result, kind):
        return [e["time"] for e in result.events if e.get("kind") == kind]
    for kind in ("phi_1", "phi_2"):
        t_ours, t_scipy = times(ours, kind), times(scipy, kind)
        assert len(t_ours) == len(t_scipy) == 1, (kind, ours.events)
        assert abs(t_ours[0] - t_scipy[0]) < 1e-9
    # φ(t) = (Ωs/Ts)(t²/2 + (Ts/2π)²(cos(2πt/Ts) − 1)) is prescribed: the crossing of 1 rad in closed form
    from scipy.optimize import brentq

    c = 15.0 / (2 * np.pi)
    t1 = brentq(lambda t: 6.0 / 15.0 * (t * t / 2 + c * c * (np.cos(t / c) - 1)) - 1.0, 0.1, 6.0)
    assert abs(times(ours, "phi_1")[0] - t1) < 1e-6


def test_the_rule():
    """Radau runs compiled when asked for with a continuous controller; the report's runs keep DOP853; a sampled
    controller's Radau run and the soft-gear scenario's BDF (its result is BDF's numerical growth, errata C15)
    stay on SciPy over the compiled right-hand side."""
    def path(name, overrides):
        config = load_variant(name, overrides).config
        plant = build_plant(config)
        return run_path(config.solver.backend, config.solver.method, plant, build_controller(config, plant))[0]

    assert path("base", []) == "compiled"
    assert path("base", ["solver.method='Radau'"]) == "compiled"
    assert path("base", ["solver.method='Radau'", "controller.sample_time=0.001"]) == "compiled-rhs"
    assert path("soft-gear", []) == "compiled-rhs"
