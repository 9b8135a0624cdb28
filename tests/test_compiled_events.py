"""The physical elements' and drives' events and a sampled controller's updates run on the compiled
loop (flexarm.compiled) with the reference path's answers.

Each case is a run the reference path (flexarm.simulator.simulate, SciPy's DOP853) and the kernel
(flexarm.compiled.simulate with SciPy's step rule, so both take the same steps up to rounding) integrate at
rtol = 1e-10 from separately built plants (a plant keeps its drives' and stops' modes): the elastic stops'
contacts and releases, rigid stops' impacts with restitution down to rest, a friction screw's branch, slip and
stick, a sampled controller over impacts and a friction screw, and base-physical (two modes, the tip). The events
come in the same order at the same times (1e-9 s), the states and the tip agree to what the tolerance allows, and
the kernel returns to Python only for what Python handles (the events), never per sample instant or per step.
The runs are short (n = 0 except base-physical, <= 2.2 s simulated): the reference path is the expensive half.
"""

import functools

import numpy as np
import pytest

from flexarm.runner import run
from flexarm.scenarios import load_scenario

pytest.importorskip("numba")
from compiled_runs import reference_and_compiled  # noqa: E402

TOL = {"rtol": 1e-10, "atol": 1e-12}
#: The peak of r is found from the samples on the compiled path (flexarm.compiled.hybrid.AFTER_THE_RUN).
AFTER_THE_RUN = {"geometry_peak"}

#: name -> (scenario, overrides, t_end s, the event kinds the run must show (each at least once)).
CASES = {
    # r into the upper elastic stop (k, c): two contacts and releases, the rebound losing energy to the damper
    # (the tiny steps into a contact's kink are decided by rounding, so over more bounces the two runs separate by
    # what the tolerance allows: 2e-8 s at the fifth contact here, where each is within 2e-8 s of an rtol = 1e-12 run)
    "elastic-stops": ("rigid", ["model.preset=physical"], 0.95, {"end_stop_contact", "end_stop_release"}),
    # r into a rigid stop (e = 0.5): bounces whose speeds fall by e, then r rests on the stop
    "impact-stops": ("rigid", ["axes.r.end_stop=impact"], 1.0, {"end_stop_impact"}),
    # two friction screws (r, θ): θ's sliding branch reverses, then r's screw slips
    "friction-branch-slip": ("rigid", ["axes.r.drive=leadscrew_friction", "axes.theta.drive=leadscrew_friction"],
                             2.2, {"friction_branch", "friction_slip"}),
    # r's screw comes to rest and sticks (the sticking constraint holds it)
    "friction-stick": ("rigid", ["axes.r.drive=leadscrew_friction"], 2.1, {"friction_stick"}),
    # the servo sampled at 4 ms over r's impacts, θ on a friction screw: updates in the kernel between events
    "sampled-impacts-friction": ("rigid", ["controller.sample_time=0.004", "axes.r.end_stop=impact",
                                           "axes.theta.drive=leadscrew_friction"], 1.0, {"end_stop_impact"}),
    # the physical model with two modes: the tip through a contact and release
    "base-physical": ("base-physical", [], 0.74, {"end_stop_contact", "end_stop_release"}),
}


@functools.lru_cache(maxsize=None)  # each case's two runs once (the tip and impact tests reuse them)
def _runs(name):
    scenario, overrides, t_end, _ = CASES[name]
    config = load_scenario(scenario, overrides + [f"solver.t_end={t_end}"])
    return config, reference_and_compiled(config, t_end=t_end, output_step=0.005, **TOL)


@pytest.mark.parametrize("name", sorted(CASES))
def test_physical_events_and_samples_run_in_the_kernel_with_the_reference_answers(name):
    config, (ref, res) = _runs(name)
    assert res.solver_stats["backend"] == "compiled" and ref.solver_stats.get("backend", "reference") == "reference"
    assert res.status == ref.status and res.ok, res.message
    events = [[e for e in r.events if e["kind"] not in AFTER_THE_RUN] for r in (ref, res)]
    kinds = [e["kind"] for e in events[0]]
    assert CASES[name][3] <= set(kinds), kinds
    assert [e["kind"] for e in events[1]] == kinds
    for a, b in zip(*events):
        assert b["time"] == pytest.approx(a["time"], abs=1e-9), a["kind"]
    # the same states: the steps are the same up to rounding, which each restart at an event propagates
    for column in list(ref.metadata["coordinates"]) + ["T_c_theta", "F_c"]:
        scale = max(np.max(np.abs(ref[column])), 1e-12)
        assert np.max(np.abs(res[column] - ref[column])) <= 1e-7 * scale, column
    for key in ("restarts", "controller_updates", "suppressed_events"):
        assert res.solver_stats[key] == ref.solver_stats[key], key
    # Python sees the kernel only for the events it handles (and a few budget returns): not per sample or step
    stats = res.solver_stats
    assert stats["kernel_returns"] <= 2 * len(events[1]) + 10, stats["kernel_returns"]
    if config.controller.sample_time:
        assert stats["controller_updates"] == round(config.solver.t_end / config.controller.sample_time)
        assert stats["kernel_returns"] < stats["controller_updates"] / 5


def test_the_tip_of_base_physical_is_the_reference_tip_through_a_contact():
    _, (ref, res) = _runs("base-physical")
    tips = [c for c in ref.data if c.startswith("tip_")]
    assert tips
    for column in tips:
        scale = np.max(np.abs(ref[column]))
        assert scale > 1e-5  # the beam bends
        assert np.max(np.abs(res[column] - ref[column])) <= 1e-7 * scale, column


def test_an_impact_in_the_kernel_rebounds_by_the_restitution_and_comes_to_rest():
    """The kernel's impacts are the reference's physics: ṙ⁺ = −e ṙ⁻ at each impact, the last one leaves r
    resting on the stop, held exactly there by the rigid stop (its hold in the kernel's axis record)."""
    _, (_, res) = _runs("impact-stops")
    impacts = [e for e in res.events if e["kind"] == "end_stop_impact"]
    assert len(impacts) >= 5
    for e in impacts:
        assert e["rebound_speed"] == pytest.approx(e["restitution"] * e["impact_speed"], rel=1e-12)
    assert impacts[-1].get("rest")
    resting = res.t > impacts[-1]["time"]
    assert resting.sum() > 5 and np.all(res["r"][resting] == impacts[-1]["state"][0])
    assert np.all(res["r_dot"][resting] == 0.0)


@pytest.mark.parametrize("overrides", [["model.preset=physical"], ["axes.r.end_stop=impact"],
                                       ["axes.r.drive=leadscrew_friction"], ["controller.sample_time=0.001"]])
def test_the_runner_takes_the_compiled_loop_for_the_physical_elements_and_sampled_controllers(overrides):
    res = run(load_scenario("rigid", overrides + ["solver.t_end=0.05"]))
    assert res.ok and res.solver_stats["backend"] == "compiled", res.solver_stats.get("fallback_reason")
    assert "fallback_reason" not in res.solver_stats
