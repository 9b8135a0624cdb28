"""The compiled kernel locates the tip-deflection validity crossings as the reference path does.

|tip deflection|/r passing ``solver.max_relative_deflection`` (``small_deflection``: a warning, or the stop of a strict
run) and reaching ``solver.diverged_relative_deflection`` (``diverged``: the run stops, status "diverged") are events
of the compiled run (the kernel's EVENT_TIP_RATIO witness; Python locates the crossing on the step's dense output
with the event's own witness), not findings on the output samples up to an output step late.  The run is the soft
beam under gravity with the LQR design, whose tip runs away within 0.06 s (it used to integrate on past the
divergence until the solver failed at r = 13 m).  With SciPy's step rule both paths take the same steps up to
rounding, so the first crossing (before any event restarts the integration) is located to Brent's tolerance
CROSSING_XTOL on the same interpolant up to rounding: the two times agree to twice that.  The later ones agree to
what the rounding differences, propagated through the restart at r = L2 and grown by the unstable loop, leave
(1e-9 s, as tests/test_compiled_events.py), each located on its own path's interpolant (|tip|/r there is the limit).
"""

import functools

import numpy as np
import pytest

from flexarm.events import CROSSING_XTOL
from flexarm.runner import build_plant, run
from flexarm.scenarios import load_scenario

pytest.importorskip("numba")
from compiled_runs import reference_and_compiled, run_parts  # noqa: E402

from flexarm import compiled  # noqa: E402

#: The soft beam under gravity with the LQR design: its tip passes |tip|/r = 0.1 at ~0.01 s and 1 at ~0.055 s.
DIVERGING = ("soft", ["arm.g=9.81", "controller.type=lqr", "solver.t_end=0.06"])
#: Two crossings located on the same interpolant up to rounding, each to within CROSSING_XTOL of its root (s).
SAME_CROSSING = 2 * CROSSING_XTOL + 1e-15
#: The kinds of the deflection checks.
DEFLECTION = {"small_deflection", "diverged"}


@functools.lru_cache(maxsize=None)
def _engine_runs(strict: bool):
    config = load_scenario(*DIVERGING)
    return reference_and_compiled(config, t_end=0.06, output_step=0.005, strict_deflection=strict)


@pytest.mark.parametrize("strict", [False, True])
def test_the_kernel_locates_the_deflection_crossings_at_the_reference_instants(strict):
    ref, res = _engine_runs(strict)
    assert res.solver_stats["backend"] == "compiled"
    kinds = [e["kind"] for e in ref.events]
    # the soft check warns (or, strict, stops) first; a non-strict run goes on to the divergence
    assert kinds[0] == "small_deflection" and (kinds[-1] == ("small_deflection" if strict else "diverged"))
    assert [e["kind"] for e in res.events if e["kind"] != "geometry_peak"] == [
        k for k in kinds if k != "geometry_peak"]
    pairs = list(zip((e for e in ref.events if e["kind"] in DEFLECTION),
                     (e for e in res.events if e["kind"] in DEFLECTION)))
    assert len(pairs) == (1 if strict else 2)
    for j, (a, b) in enumerate(pairs):
        assert b["time"] == pytest.approx(a["time"], abs=SAME_CROSSING if j == 0 else 1e-9), a["kind"]
        # located on the step's interpolant: |tip|/r there is the limit (~20 /s times CROSSING_XTOL, and rounding)
        limit = 0.1 if a["kind"] == "small_deflection" else 1.0
        assert b["relative_deflection"] == pytest.approx(limit, abs=1e-9), a["kind"]
        assert np.allclose(b["state"], a["state"], rtol=1e-6, atol=1e-9), a["kind"]
    assert res.status == ref.status and res.message.split(" at t = ")[0] == ref.message.split(" at t = ")[0]
    # the run ends at the crossing, not at a later solver failure: the same output samples up to there
    assert len(res.t) == len(ref.t) and res.t[-1] == ref.t[-1] <= res.events[-1]["time"] < res.t[-1] + 0.005


def test_the_default_run_of_a_diverging_arm_stops_where_the_reference_run_does():
    """What a user sees (flexarm run, backend auto = the kernel with its own step rule): the warning and the
    divergence at the reference path's instants to within the integration tolerance, status "diverged", the
    finding an event of the run (not "seen on the output samples")."""
    res = run(load_scenario(*DIVERGING))
    ref = run(load_scenario(DIVERGING[0], DIVERGING[1] + ["solver.backend=reference"]))
    assert res.solver_stats["backend"] == "compiled" and ref.solver_stats["backend"] == "reference"
    assert res.status == ref.status == "diverged"
    for kind in sorted(DEFLECTION):
        a, b = ([e for e in r.events if e["kind"] == kind] for r in (ref, res))
        assert len(a) == len(b) == 1, kind
        # different step rules: the same solution to rtol = 1e-7 (the soft beam's fast mode: 1e-6 s)
        assert b[0]["time"] == pytest.approx(a[0]["time"], abs=1e-6), kind
        assert "output samples" not in b[0]["message"]
    assert res.t[-1] == pytest.approx(ref.t[-1], abs=1e-6) and res.t[-1] < 0.06
    # (by kind: the goal_outside_model warning this arm also gets names max_relative_deflection too)
    warned = [w.text for w in res.warning_records() if w.kind == "small_deflection"]
    assert len(warned) == 1 and "output samples" not in warned[0]
    assert warned == [w.text for w in ref.warning_records() if w.kind == "small_deflection"]


def test_the_deflection_witness_changes_nothing_in_a_run_that_never_crosses():
    """A run within the limits takes the same steps and samples, bit for bit, with the tip witnesses in the kernel
    (the default limits) and without them (infinite limits): the witness only makes the kernel return at a crossing."""
    config = load_scenario("base", ["solver.t_end=0.5"])
    runs = [compiled.simulate(*run_parts(config), t_end=0.5, output_step=0.05, **limits)
            for limits in ({}, {"max_relative_deflection": np.inf, "diverged_relative_deflection": np.inf})]
    assert not any(e["kind"] in DEFLECTION for r in runs for e in r.events)
    for key in ("steps", "rhs_evaluations", "kernel_returns"):
        assert runs[0].solver_stats[key] == runs[1].solver_stats[key], key
    for column in runs[0].data:
        assert np.array_equal(runs[0][column], runs[1][column]), column


def test_only_a_tip_that_is_not_linear_leaves_the_checks_to_the_samples():
    assert compiled.evaluated_checks(build_plant(load_scenario("base"))) == DEFLECTION
    assert compiled.evaluated_checks(build_plant(load_scenario("base-case1"))) == frozenset()
    assert compiled.evaluated_checks(build_plant(load_scenario("two-mass"))) == frozenset()


def test_the_compiled_radau_locates_the_deflection_crossings_too():
    """solver.method = Radau on the compiled path watches the tip witness as well (no fall-back to DOP853): the
    crossings at the reference path's DOP853 instants to within the integration tolerance."""
    ref, _ = _engine_runs(False)
    res = compiled.simulate(*run_parts(load_scenario(*DIVERGING)), t_end=0.06, output_step=0.005, method="Radau")
    assert res.solver_stats["method"] == "Radau" and "requested_method" not in res.solver_stats
    assert res.status == ref.status == "diverged"
    times = [[(e["kind"], e["time"]) for e in r.events if e["kind"] in DEFLECTION] for r in (ref, res)]
    assert [k for k, _ in times[1]] == [k for k, _ in times[0]]
    for (kind, a), (_, b) in zip(*times):
        assert b == pytest.approx(a, abs=1e-6), kind
