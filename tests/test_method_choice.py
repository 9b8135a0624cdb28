"""``solver.method = "auto"`` (flexarm.compiled.method_choice): the rule's steps, what it picks on the kernel, and
that an "auto" run is the chosen method's run bit for bit (docs/performance.md "solver.method = 'auto'").

The runs use the n = 2 kernel and its Radau part, which tests/test_compiled_radau.py builds too (shared in the
cache); horizons are short (~1.5 s CPU for the module once both are cached).  The calibration on its
cases (base, n = 4, case 1, the spin-up at n = 2..6) is benchmarks/method_choice.py's.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexarm import compiled
from flexarm.cli import main
from flexarm.compiled.method_choice import (
    MIN_STABILITY_STEPS,
    RADAU_LU_COST,
    RADAU_STEP_COST,
    STABILITY_HELD,
    TRIAL_STABILITY_STEPS,
    choose_method,
)
from flexarm.errors import ParameterError
from flexarm.integration import STABILITY_LIMITS
from flexarm.parameters.solver import MAX_FORCED_STEPS, SolverSettings
from flexarm.reporting.summary import summary_text
from flexarm.runner import run
from flexarm.scenarios import load_variant

needs_numba = pytest.mark.skipif(not compiled.numba_available(), reason="numba is not installed")
C = STABILITY_LIMITS["DOP853"]


# ------------------------------------------------------------------------------------------- the parameter
@pytest.mark.parametrize("given", ["auto", "AUTO", "Auto", " auto "])
def test_auto_is_accepted_case_insensitively(given):
    assert SolverSettings(method=given).method == "auto"


def test_a_bad_method_names_the_parameter_and_the_choices(tmp_path, capsys):
    with pytest.raises(ParameterError, match=r"solver\.method = 'automatic' is out of range.*'DOP853', 'auto'"):
        SolverSettings(method="automatic")
    code = main(["run", "base", "--set", "solver.method=fastest", "--no-figures", "--quiet",
                 "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and "solver.method" in err and "'auto'" in err
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------------------------------- the rule alone
class Trials:
    """A fake ``trial(method, tau)``: the counts a run over [0, tau] would give, recorded calls."""

    def __init__(self, dop853_steps_per_s, radau=lambda tau: (10, 100, 5), finished=True):
        self.calls, self.dop, self.radau, self.finished = [], dop853_steps_per_s, radau, finished

    def __call__(self, method, tau, max_steps=None):
        self.calls.append((method, tau))
        if method == "DOP853":
            steps = round(self.dop * tau)
            return {"steps": steps, "rhs_evaluations": 12 * steps, "stop_reason": "t_end", "final_time": tau}
        steps, evaluations, lu = self.radau(tau)
        return {"steps": steps, "rhs_evaluations": evaluations, "lu_decompositions": lu,
                "stop_reason": "t_end" if self.finished else "wall_time"}


def test_a_loop_radau_cannot_run_takes_dop853_without_a_trial():
    trials = Trials(1e9)
    choice = choose_method(t_end=10.0, rho=1e9, radau_reason="a sampled controller", trial=trials)
    assert (choice.method, choice.rule) == ("DOP853", "radau_unsupported") and trials.calls == []


def test_beyond_the_stiffness_stop_radau_without_a_trial():
    rho = 1.01 * MAX_FORCED_STEPS * C / 10.0
    trials = Trials(1e9)
    choice = choose_method(t_end=10.0, rho=rho, radau_reason=None, trial=trials)
    assert (choice.method, choice.rule) == ("Radau", "stiff") and trials.calls == []
    assert choice.numbers["stability_steps"] == pytest.approx(1.01 * MAX_FORCED_STEPS)
    # just below the stop: the trials decide
    below = choose_method(t_end=10.0, rho=0.99 * MAX_FORCED_STEPS * C / 10.0, radau_reason=None, trial=Trials(1e9))
    assert below.rule != "stiff"


def test_few_stability_bound_steps_keep_dop853_without_a_trial():
    trials = Trials(1e9)
    choice = choose_method(t_end=1.0, rho=0.99 * MIN_STABILITY_STEPS * C, radau_reason=None, trial=trials)
    assert (choice.method, choice.rule) == ("DOP853", "stability_small") and trials.calls == []
    assert choose_method(t_end=1.0, rho=0.0, radau_reason=None, trial=trials).method == "DOP853"


def test_a_dop853_step_held_by_its_accuracy_needs_no_radau_trial():
    rho, t_end = 1000.0, 10.0
    tau = TRIAL_STABILITY_STEPS * C / rho
    # DOP853 takes 2.5x the stability-bound steps in the window: its accuracy sets its step
    trials = Trials(2.5 * TRIAL_STABILITY_STEPS / tau)
    choice = choose_method(t_end=t_end, rho=rho, radau_reason=None, trial=trials)
    assert (choice.method, choice.rule) == ("DOP853", "accuracy_bound")
    assert trials.calls == [("DOP853", pytest.approx(tau))]
    assert choice.numbers["trial_stability_steps"] == pytest.approx(TRIAL_STABILITY_STEPS)


def test_a_step_held_by_stability_goes_to_the_cheaper_estimate():
    rho, t_end = 1000.0, 10.0
    tau = TRIAL_STABILITY_STEPS * C / rho
    held = 1.1 * TRIAL_STABILITY_STEPS / tau  # DOP853 at its stability bound: 12 x 110 evaluations in the window

    # Radau: 30 steps over the window, 20 of them in its first half; evaluations 8 a step, an LU pair every 2
    def radau(window):
        steps = 20 if window < tau else 30
        return steps, 8 * steps, steps // 2

    trials = Trials(held, radau)
    choice = choose_method(t_end=t_end, rho=rho, radau_reason=None, trial=trials)
    def cost(steps):
        return 8 * steps + RADAU_STEP_COST * steps + RADAU_LU_COST * (steps // 2)

    expected = cost(30) + (cost(30) - cost(20)) * (t_end - tau) / (tau / 2)
    assert choice.numbers["radau_cost"] == pytest.approx(expected)
    assert choice.numbers["dop853_cost"] == pytest.approx(12 * 110 * t_end / tau)
    assert (choice.method, choice.rule) == ("Radau" if expected < 12 * 110 * t_end / tau else "DOP853", "cost")
    assert choice.method == "Radau"  # 30 + 10 per half window against 110 steps of 12 evaluations
    assert [m for m, _ in trials.calls] == ["DOP853", "Radau", "Radau"]
    # a Radau that needs as many steps as DOP853 per second loses: its steps cost more
    dear = choose_method(t_end=t_end, rho=rho, radau_reason=None,
                         trial=Trials(held, lambda w: (round(110 * w / tau), 8 * round(110 * w / tau), 1)))
    assert (dear.method, dear.rule) == ("DOP853", "cost")
    # a Radau trial that did not reach its window's end is no estimate
    unfinished = choose_method(t_end=t_end, rho=rho, radau_reason=None, trial=Trials(held, radau, finished=False))
    assert unfinished.method == "DOP853"


def test_the_rule_is_a_function_of_the_problem():
    """The same inputs, the same choice and numbers (no timing, no state)."""
    args = {"t_end": 10.0, "rho": 1000.0, "radau_reason": None}
    a = choose_method(**args, trial=Trials(1.1 * TRIAL_STABILITY_STEPS * 1000.0 / (TRIAL_STABILITY_STEPS * C)))
    b = choose_method(**args, trial=Trials(1.1 * TRIAL_STABILITY_STEPS * 1000.0 / (TRIAL_STABILITY_STEPS * C)))
    assert a.record() == b.record()
    assert STABILITY_HELD > 1.0


# ------------------------------------------------------------------------------------------- on the kernel
def _pair(scenario, overrides, expected):
    """(the "auto" run, the run of the method it should choose, asked for explicitly)."""
    explicit = run(load_variant(scenario, [*overrides, f"solver.method={expected}"]).config)
    auto = run(load_variant(scenario, [*overrides, "solver.method=AUTO"]).config)
    assert auto.solver_stats["method_choice"]["method"] == expected, auto.solver_stats["method_choice"]
    return auto, explicit


def _identical(auto, explicit):
    assert auto.status == explicit.status and auto.columns == explicit.columns
    for c in auto.columns:
        assert np.array_equal(np.asarray(auto[c]), np.asarray(explicit[c]), equal_nan=True), c
    # kernel_returns: each kernel call is sized to about CALL_SECONDS of wall time (compiled/hybrid.py), so how
    # many calls a run takes depends on the machine's load, not on the answer
    timing = {"wall_time_s", "compile_or_load_s", "method_choice", "kernel_returns"}
    assert ({k: v for k, v in auto.solver_stats.items() if k not in timing}
            == {k: v for k, v in explicit.solver_stats.items() if k not in timing})


@needs_numba
def test_base_takes_dop853_its_accuracy_sets_the_step():
    """The report's base run: the servo's step excites the modes, DOP853's trial takes ~5x the steps its stability
    needs (Radau would take 12x DOP853's steps: 45 416 against 3774 over 10 s)."""
    auto, explicit = _pair("base", ["solver.t_end=2", "solver.output_step=0.1"], "DOP853")
    choice = auto.solver_stats["method_choice"]
    assert auto.solver_stats["method"] == "DOP853" and choice["rule"] == "accuracy_bound"
    assert choice["dop853_trial_steps"] > STABILITY_HELD * choice["trial_stability_steps"]
    _identical(auto, explicit)
    line = summary_text(auto, None, [])
    assert "solver.method = 'auto' chose DOP853 (accuracy_bound: " in line


@needs_numba
def test_a_stiff_servo_runs_on_radau_where_dop853_is_stopped():
    """servo.zeta_theta = 1e6 on fast puts a pole at 2ζω = 4e7 rad/s: DOP853 stops at t = 0 as stiff, "auto"
    integrates it with the compiled Radau, as asking for Radau does."""
    overrides = ["servo.zeta_theta=1e6", "solver.t_end=0.2", "solver.output_step=0.01"]
    auto, explicit = _pair("fast", overrides, "Radau")
    choice = auto.solver_stats["method_choice"]
    assert auto.ok and auto.solver_stats["method"] == "Radau" and auto.solver_stats["backend"] == "compiled"
    assert choice["rule"] == "stiff" and choice["fastest_rad_s"] == pytest.approx(2e6 * 20.0, rel=0.05)
    _identical(auto, explicit)


@needs_numba
def test_a_sampled_controller_stays_on_dop853():
    """The compiled Radau cannot take a sampled controller's updates (the DOP853 loop's): "auto" is DOP853 there,
    with its stiffness stop (a held input adds no servo pole: a stiff plant would be stopped)."""
    auto, explicit = _pair("base", ["controller.sample_time=0.01", "solver.t_end=0.3", "solver.output_step=0.01"],
                           "DOP853")
    assert auto.solver_stats["method_choice"]["rule"] == "radau_unsupported"
    _identical(auto, explicit)


@needs_numba
def test_a_stiff_loop_within_the_bound_goes_to_radau_by_its_cost():
    """ζ = 1e4 (a pole at 4e5 rad/s, ~1.3e4 stability-bound DOP853 steps in 0.2 s): both trials run, Radau's
    estimate is lower (benchmarks/method_choice.py: 11x less CPU over 2 s)."""
    auto, explicit = _pair("fast", ["servo.zeta_theta=1e4", "solver.t_end=0.2", "solver.output_step=0.01"], "Radau")
    choice = auto.solver_stats["method_choice"]
    assert auto.solver_stats["method"] == "Radau" and choice["rule"] == "cost"
    assert choice["radau_cost"] < choice["dop853_cost"]
    _identical(auto, explicit)


def test_off_the_kernel_auto_is_dop853():
    auto = run(load_variant("rigid", ["solver.backend=reference", "solver.t_end=0.05", "solver.method=auto"]).config)
    assert auto.ok and auto.solver_stats["method"] == "DOP853" and auto.solver_stats["backend"] == "reference"
    assert auto.solver_stats["method_choice"]["rule"] == "not_compiled"


def test_the_stepping_api_off_the_kernel_takes_dop853_for_auto():
    """SciPy's driver (the reference and compiled-rhs paths, the stepping API's too) integrates "auto" with DOP853."""
    from flexarm.stepping.arm import SimulatedArm

    arm = SimulatedArm(load_variant("rigid", ["solver.method=auto", "solver.backend=reference"]).config, horizon=0.05)
    arm.step(np.zeros(arm.n_inputs), 0.01)
    assert arm.t == pytest.approx(0.01)


@needs_numba
def test_events_the_compiled_radau_cannot_watch_keep_dop853():
    """The physical arm's elastic end stops (contacts the Radau part has no witness for) stay on DOP853."""
    auto = run(load_variant("base-physical", ["solver.t_end=0.2", "solver.method=auto"]).config)
    assert auto.solver_stats["method"] == "DOP853"
    choice = auto.solver_stats["method_choice"]
    assert choice["rule"] in ("radau_unsupported", "not_compiled") and "Radau" in choice["why"]
