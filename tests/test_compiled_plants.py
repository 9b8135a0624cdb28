"""Every scenario of ``flexarm list`` runs on the compiled kernel, the two-mass model included (a plant
like the arm, through the plant interface), and a sampled controller's step into its update is not paid twice.

The two-mass model (the report's Figure 19) and the arm's sampled servo are integrated on the reference path
(SciPy's DOP853 over the Python plant) and on the kernel (with SciPy's step rule, so both take the same steps
up to rounding); the answers agree to what the tolerance allows, and the two-mass run is the same physics as
the closed form of its linear closed loop (the plant's ``state_matrix``, an independent model).
"""

import functools

import numpy as np
import pytest
from scipy.linalg import expm

from flexarm.compiled.support import run_path
from flexarm.runner import build_controller, build_plant, run
from flexarm.scenarios import list_scenarios, load_scenario

pytest.importorskip("numba")
from flexarm import compiled  # noqa: E402
from compiled_runs import reference_and_compiled, run_parts  # noqa: E402

#: Scenarios that run SciPy's solver over the compiled right-hand side, and why (none may take the reference
#: path): the kernel integrates with its own DOP853 only.
COMPILED_RHS = {"soft-gear": "solver.method = BDF: the report's integrator, kept for its errata C15 finding"}
TOL = {"rtol": 1e-10, "atol": 1e-12}


@pytest.mark.parametrize("name", list_scenarios())
def test_no_scenario_of_flexarm_list_takes_the_reference_path(name):
    config = load_scenario(name)
    plant = build_plant(config)
    controller = build_controller(config, plant)
    path, reason = run_path(config.solver.backend, config.solver.method, plant, controller)
    assert path == ("compiled-rhs" if name in COMPILED_RHS else "compiled"), (name, path, reason)
    assert reason is None, reason
    if name in COMPILED_RHS:
        assert config.solver.method != "DOP853"


@functools.lru_cache(maxsize=None)
def _runs(scenario, overrides, t_end):
    config = load_scenario(scenario, list(overrides) + [f"solver.t_end={t_end}"])
    return config, reference_and_compiled(config, t_end=t_end, output_step=0.01,
                                          max_condition=config.solver.max_condition, **TOL)


def _agree(ref, res, columns, rel):
    for column in columns:
        scale = max(np.max(np.abs(ref[column])), 1e-12)
        assert np.max(np.abs(res[column] - ref[column])) <= rel * scale, column


def test_the_two_mass_model_runs_on_the_kernel_with_the_reference_answers():
    config, (ref, res) = _runs("two-mass", (), 4.0)
    assert res.solver_stats["backend"] == "compiled" and ref.solver_stats.get("backend", "reference") == "reference"
    assert res.ok and res.status == ref.status
    assert abs(res.solver_stats["steps"] - ref.solver_stats["steps"]) <= 2  # SciPy's steps, up to rounding
    assert sorted(res.data) == sorted(ref.data) and "tip_V" not in res.data  # the same columns, no tip
    _agree(ref, res, [c for c in ref.data if c != "t" and np.any(ref[c] != 0.0)], 1e-8)
    assert np.all(res["F2"] == 0.0)  # the servo acts on x1 alone
    # the physics: x(t) = exp(A t) x(0) of the linear closed loop (reference 0, no saturation)
    plant = build_plant(config)
    controller = build_controller(config, plant)
    A = plant.state_matrix(controller)
    x0 = np.array([res["x1"][0], res["x2"][0], res["x1_dot"][0], res["x2_dot"][0], res["z_x1"][0]])
    assert config.two_mass.reference_x1 == 0.0
    for k in (50, 150, 400):
        want = expm(A * res.t[k]) @ x0
        got = np.array([res[c][k] for c in ("x1", "x2", "x1_dot", "x2_dot", "z_x1")])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * np.max(np.abs(x0)))
    # the energy columns are the plant's: ½ m v² and ½ k (x2 − x1)²
    kinetic = 0.5 * (plant.m1 * res["x1_dot"] ** 2 + plant.m2 * res["x2_dot"] ** 2)
    np.testing.assert_allclose(res["energy_kinetic"], kinetic, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(res["energy_strain"], 0.5 * plant.k * (res["x2"] - res["x1"]) ** 2, rtol=1e-12,
                               atol=1e-18)


def test_the_runner_takes_the_kernel_for_the_two_mass_model():
    res = run(load_scenario("two-mass", ["solver.t_end=1.0"]))
    assert res.ok and res.solver_stats["backend"] == "compiled" and "fallback_reason" not in res.solver_stats


def test_a_sampled_servo_does_not_evaluate_the_last_stage_its_update_replaces():
    """The servo sampled at 1 ms: a step into an update does not evaluate F(t_k) under the old inputs (DOP853's
    last stage) when nothing asks for it, only F(t_k) under the new inputs after the update; the condition
    limit's witness (M does not depend on the inputs) is read from that evaluation.  About one evaluation fewer
    per update than the reference path's DOP853 on the same steps, the same bits with and without the condition
    limit, and the reference's answers.  (Before: 12 evaluations per step and one more per update, F(t_k)
    under the new inputs; now 12 per step, the update's included.)"""
    config, (ref, res) = _runs("base", ("controller.sample_time=0.001",), 0.12)
    stats = res.solver_stats
    assert stats["backend"] == "compiled" and res.ok and res.status == ref.status
    assert stats["controller_updates"] == ref.solver_stats["controller_updates"] == 120
    assert abs(stats["steps"] - ref.solver_stats["steps"]) <= 2
    # 12 per attempted step, the first derivative, the initial step's Euler evaluation and the last step's
    # interpolant (every other grid sample is at a sample instant): none per update (it was one per update)
    assert stats["rhs_evaluations"] <= 12 * (stats["steps"] + stats["rejected_steps"]) + 10, stats["rhs_evaluations"]
    _agree(ref, res, list(ref.metadata["coordinates"]) + ["T_c_theta", "F_c", "tip_V"], 1e-7)
    _, (_, without) = _runs("base", ("controller.sample_time=0.001", "solver.max_condition=inf"), 0.12)
    assert without.solver_stats["rhs_evaluations"] == stats["rhs_evaluations"]
    for column in res.data:
        assert np.array_equal(res[column], without[column]), column


def test_a_sampled_run_stops_at_the_condition_limit_where_the_reference_does():
    """The condition limit passed inside a step into an update (its witness deferred to F(t_k) after the
    update): the update is undone and the run stops at the crossing, at the reference path's time."""
    config, (ref, res) = _runs("base", ("controller.sample_time=0.001", "solver.max_condition=60"), 0.25)
    assert res.solver_stats["backend"] == "compiled"
    _stops_at_the_condition_limit_as(ref, res)
    assert 0.05 < res.events[-1]["time"] < 0.24


def _stops_at_the_condition_limit_as(ref, res):
    """``res`` stopped at the singular-mass-matrix limit after the same events as ``ref``, each at its time to 1e-9 s,
    with as many controller updates."""
    assert res.status == ref.status == "failed"
    kinds = [e["kind"] for e in ref.events]
    assert kinds[-1] == "singular_mass_matrix" and [e["kind"] for e in res.events] == kinds
    for a, b in zip(ref.events, res.events):
        assert b["time"] == pytest.approx(a["time"], abs=1e-9), a["kind"]
    assert res.solver_stats["controller_updates"] == ref.solver_stats["controller_updates"]
    assert res.t.size == ref.t.size
    _agree(ref, res, list(ref.metadata["coordinates"]) + ["T_c_theta", "F_c"], 1e-7)


@functools.lru_cache(maxsize=None)
def _verner_run(scenario, overrides, t_end, output_step=0.01, pair="Verner76", tolerances="TOL"):
    """The kernel's run of a sampled controller with ``pair`` (Verner's 7(6); "auto": simulate's default),
    at TOL or the scenario's tolerances (``tolerances="scenario"``)."""
    config = load_scenario(scenario, list(overrides) + [f"solver.t_end={t_end}"])
    tol = TOL if tolerances == "TOL" else {"rtol": config.solver.rtol, "atol": config.solver.atol}
    return compiled.simulate(*run_parts(config), t_end=t_end, output_step=output_step,
                             max_condition=config.solver.max_condition, pair=pair, **tol)


def test_a_sampled_run_integrates_with_verners_7_6_pair_to_the_reference_answers():
    """The servo sampled at 1 ms on the kernel's default pair for sampled controllers, Verner's efficient 7(6)
    (10 evaluations per sample interval: its 9 stages after the first and the first one after the update),
    against the reference path's DOP853 (another method, the same tolerances): the answers agree to what the
    tolerance allows, on the sample instants and, with an output grid off the instants (1.3 ms), on the pair's
    interpolant inside the steps (Verner's order-7 extension in DOP853's dense-output form)."""
    config, (ref, _) = _runs("base", ("controller.sample_time=0.001",), 0.12)
    res = _verner_run("base", ("controller.sample_time=0.001",), 0.12)
    stats = res.solver_stats
    assert stats["backend"] == "compiled" and stats["method"] == "Verner76" and res.ok
    assert stats["requested_method"] == "DOP853" and "Verner" in stats["integrator"]
    assert stats["controller_updates"] == ref.solver_stats["controller_updates"] == 120
    # 10 per attempted step, the first derivative, the initial step's Euler evaluation, the last interpolant
    assert stats["rhs_evaluations"] <= 10 * (stats["steps"] + stats["rejected_steps"]) + 8, stats
    columns = list(ref.metadata["coordinates"]) + ["T_c_theta", "F_c", "tip_V"]
    _agree(ref, res, columns, 1e-7)
    # the dense output: a grid between the instants (every sample but t = 0 inside a step), against DOP853's
    # dense output on the same grid (the kernel's with SciPy's steps: the reference path's run, see above)
    off = _verner_run("base", ("controller.sample_time=0.001",), 0.12, 0.0013)
    ref_off = _verner_run("base", ("controller.sample_time=0.001",), 0.12, 0.0013, pair="DOP853")
    assert ref_off.solver_stats["method"] == "DOP853"
    assert np.array_equal(off.t, ref_off.t) and off.t.size == 93
    _agree(ref_off, off, columns, 1e-7)
    # the same pair's run without the condition limit: the same bits (its witness only reads M)
    without = _verner_run("base", ("controller.sample_time=0.001", "solver.max_condition=inf"), 0.12)
    for column in res.data:
        assert np.array_equal(res[column], without[column]), column


def test_a_sampled_run_on_verners_pair_stops_at_the_condition_limit_where_the_reference_does():
    """The condition-limit stop inside a step into an update, on Verner's pair: at the reference path's time
    to 1e-9 s (located on the pair's interpolant)."""
    config, (ref, _) = _runs("base", ("controller.sample_time=0.001", "solver.max_condition=60"), 0.25)
    res = _verner_run("base", ("controller.sample_time=0.001", "solver.max_condition=60"), 0.25)
    assert res.solver_stats["method"] == "Verner76"
    _stops_at_the_condition_limit_as(ref, res)
    assert res.t.size == ref.t.size
    _agree(ref, res, list(ref.metadata["coordinates"]) + ["T_c_theta", "F_c"], 1e-7)


def test_a_continuous_controller_keeps_dop853():
    res = _verner_run("base", (), 0.05, pair="auto")
    assert res.solver_stats["method"] == "DOP853" and "requested_method" not in res.solver_stats


def test_auto_takes_verners_pair_where_the_interval_caps_the_step_and_keeps_dop853_where_it_does_not():
    """At the scenario's tolerances (rtol 1e-8) and T = 1 ms the interval caps DOP853's step after the servo's
    first transient: ``auto`` (DOP853 first) hands over to Verner's 7(6) after the first window of PAIR_WINDOW
    instants in which every interval was one DOP853 step, keeps it (~10 evaluations per interval against
    DOP853's >= 12), and agrees with DOP853's own run to the tolerance.  At T = 5 ms DOP853 takes several steps
    per interval: ``auto`` never tries Verner's pair and is DOP853's run, bit for bit."""
    fast = ("controller.sample_time=0.001",)
    auto = _verner_run("base", fast, 2.0, 0.05, pair="auto", tolerances="scenario")
    alone = _verner_run("base", fast, 2.0, 0.05, pair="DOP853", tolerances="scenario")
    stats = auto.solver_stats
    assert stats["pair_switches"] == 1, stats
    assert sum(stats["pair_evaluations"].values()) == stats["rhs_evaluations"]
    # DOP853 over the transient's windows (>= 12 per interval), then Verner's pair to the end (~10 per interval)
    dop, verner = stats["pair_evaluations"]["DOP853"], stats["pair_evaluations"]["Verner76"]
    assert any(dop >= 12 * 500 * w and verner <= 10.2 * (2000 - 500 * w) for w in (1, 2, 3)), stats
    assert stats["rhs_evaluations"] < 0.95 * alone.solver_stats["rhs_evaluations"], (stats, alone.solver_stats)
    assert auto.ok and np.array_equal(auto.t, alone.t)
    _agree(alone, auto, list(alone.metadata["coordinates"]) + ["T_c_theta", "F_c", "tip_V"], 1e-6)
    slow = ("controller.sample_time=0.005",)
    auto = _verner_run("base", slow, 3.0, 0.05, pair="auto", tolerances="scenario")
    alone = _verner_run("base", slow, 3.0, 0.05, pair="DOP853", tolerances="scenario")
    assert auto.solver_stats["pair_switches"] == 0 and auto.solver_stats["method"] == "DOP853"
    for column in alone.data:
        assert np.array_equal(auto[column], alone[column]), column
