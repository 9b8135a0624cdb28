"""Every run ends (stop criteria and failure classes; an overflowing start too): the reproducers that used to run for
minutes stop promptly with a named reason, the time, the state and the samples so far, with one diagnosis per failure.

The in-process runs carry ``solver.max_wall_time = 60``: if a stop criterion regressed, the run would end by
the wall-clock limit and the test would fail on the reason instead of hanging.
"""

import json
from functools import cache

import numpy as np
import pytest
from cli_checks import run_in_process

from flexarm.errors import ParameterError
from flexarm.runner import run
from flexarm.scenarios import load_scenario
from flexarm.validity import default_r_min

# what the figures are is checked here, not their pixels or size (tests/conftest.py: coarse_figures)
pytestmark = pytest.mark.usefixtures("coarse_figures")

GUARD = ["solver.max_wall_time=60"]
RAMP = ["axes.r.drive=prescribed", 'axes.r.motion={profile="ramp", start=1.0, rate=-2.0}', "solver.t_end=1"]

#: name -> (scenario, overrides of the reproducer, the reason it must stop with, extra overrides that make the
#: reference path's run cheap while exercising the same check: n = 0 for the r checks, a lower condition
#: limit, a coarser collapse threshold).  The compiled path runs the reproducers as they are.
REPRODUCERS = {
    "negative-r-reference": ("base", ["reference.r=-1", "solver.t_end=3"], "r_min", ["modes.n=0"]),
    "ramp-to-r-zero": ("base", RAMP, "r_min", ["modes.n=0"]),
    "vertical-free-azimuth": ("base-g0", ["servo.ki_theta=3365", "solver.t_end=0.5"], "singular_mass_matrix",
                              ["solver.max_condition=1e4"]),
    "soft-vertical": ("soft", ["initial.theta=4.8119", "solver.t_end=0.5"], "singular_mass_matrix",
                      ["solver.max_condition=1e4"]),
    "rigid-vertical-free-azimuth": ("base-g0", ["servo.ki_theta=3365", "solver.t_end=0.5", "modes.n=0"],
                                    "step_collapse", ["solver.min_step_ratio=1e-7"]),
    # loops whose fastest eigenvalue (~1e100 rad/s) no explicit step can follow: stopped before the first step
    # (they used to run into a step collapse and an overflow)
    "huge-integral-gain": ("fast", ["servo.ki_r=1e300", "solver.t_end=0.2"], "stiff", []),
    "overflowing-rate": ("base", ["initial.theta_dot=1e300"], "non_finite_state", []),
    # (the reproducer arm.A2 = arm.rho = 1e300, an infinite m2, and its payload of 1e307 kg, which overflows the
    # servo's gains, are refused as bad input before any run: tests/test_cli_misuse.py)
    "huge-azimuth-gain": ("base", ["servo.omega_phi=1e100"], "stiff", []),
}


@cache
def _run(name, backend):
    """The reproducer ``name``'s run on ``backend`` and the reason it must stop with; made once in this process
    (the reference path's singular-azimuth run, ~1 s of CPU, is read by three tests)."""
    scenario, overrides, reason, cheap = REPRODUCERS[name]
    extra = cheap if backend == "reference" else []
    return run(load_scenario(scenario, overrides + extra + GUARD + [f"solver.backend={backend}"])), reason


@pytest.mark.parametrize("name", sorted(REPRODUCERS))
def test_reproducer_stops_with_its_named_reason_on_the_reference_path(name):
    res, reason = _run(name, "reference")
    assert res.status == "failed"
    assert res.solver_stats["stop_reason"] == reason, res.message
    last = res.events[-1]
    assert last["kind"] == reason
    assert len(last["state"]) == 2 * len(res.metadata["coordinates"]) + 3  # q, q̇ and the servo's integrators
    assert "t = " in res.message or "t ~ " in res.message
    assert len(res.t) >= 1 and res.t[-1] <= last["time"] + 1e-9
    assert res.solver_stats["final_time"] < load_scenario(REPRODUCERS[name][0], REPRODUCERS[name][1]).solver.t_end
    for column in res.metadata["coordinates"]:
        assert np.all(np.isfinite(res[column]))  # the kept samples are the valid ones


def test_r_min_is_located_where_r_reaches_it():
    res, _ = _run("ramp-to-r-zero", "reference")
    r_min = default_r_min(load_scenario("base").arm)
    event = res.events[-1]
    assert event["state"][0] == pytest.approx(r_min, abs=1e-9)
    assert event["time"] == pytest.approx((1.0 - r_min) / 2.0, abs=1e-9)
    assert f"solver.r_min = {r_min:.6g} m" in res.message
    assert np.all(res["r"] >= r_min)


def test_singular_flag_says_the_condition_number_and_the_limit():
    res, _ = _run("vertical-free-azimuth", "reference")
    event = res.events[-1]
    assert event["condition"] == pytest.approx(1e4, rel=1e-6) and event["max_condition"] == 1e4
    assert "1e+04 > solver.max_condition = 1e+04" in res.message
    assert event["state"][1] == pytest.approx(np.pi / 2, abs=0.1)  # the arm near the vertical


def test_wall_time_limit_stops_a_run_and_keeps_its_samples():
    res = run(load_scenario("base", ["solver.max_wall_time=0.3", "solver.backend=reference"]))
    assert res.status == "failed" and res.solver_stats["stop_reason"] == "wall_time"
    assert "solver.max_wall_time = 0.3 s" in res.message
    assert 0.3 <= res.events[-1]["wall_time_s"] < 5
    assert 1 <= len(res.t) < 201 and res.t[-1] < 10


@pytest.mark.parametrize("setting", ["solver.r_min=0", "solver.r_min=-1", "solver.max_condition=1",
                                     "solver.min_step_ratio=1", "solver.max_wall_time=0",
                                     "solver.max_wall_time=-inf"])
def test_stop_criteria_are_validated(setting):
    with pytest.raises(ParameterError, match=setting.split("=")[0].replace(".", r"\.")):
        load_scenario("base", [setting])


def test_stop_criteria_defaults_and_inf():
    s = load_scenario("base", ["solver.max_wall_time=inf", "solver.max_condition=inf"]).solver
    assert s.max_wall_time == np.inf and s.max_condition == np.inf
    d = load_scenario("base").solver
    assert d.r_min is None and d.max_condition == 1e7 and d.min_step_ratio == 1e-9 and d.max_wall_time is None


def test_overflow_in_the_generated_code_is_the_runs_failure_event(tmp_path):
    """A review of bad input: ``flexarm run base --set initial.theta_dot=1e300 --set solver.backend=reference``: exit 3,
    outputs kept (the energy columns NaN where the model overflows), never an OverflowError traceback.  (In this
    process, by flexarm.cli.main, the console script's entry: a run that ends at t = 0 needs no bound of its own.)"""
    out = tmp_path / "out"
    proc = run_in_process(["run", "base", "--set", "initial.theta_dot=1e300", "--set", "solver.backend=reference",
                           "--out", str(out)])
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr and "OverflowError" not in proc.stderr
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "failed" and record["solver"]["stop_reason"] == "non_finite_state"
    assert record["events"][-1]["time"] == 0.0 and record["samples"] == 1
    lines = (out / "timeseries.csv").read_text().splitlines()
    header, row = lines[0].split(","), lines[1].split(",")
    assert len(lines) == 2 and row[header.index("theta_dot")] == "1e+300"
    assert row[header.index("energy_kinetic")] == "nan"
    assert (out / "overview.png").is_file()


def test_a_run_that_never_ended_ends_from_the_command_line(tmp_path):
    """(In this process, by flexarm.cli.main: the run is stopped before its first step, and a run that does not
    end would meet its own wall-clock limit; a fresh interpreter cost ~0.8 s of CPU.)"""
    proc = run_in_process(["run", "fast", "--set", "servo.ki_r=1e300", "--set", "solver.t_end=0.2", "--set",
                           "solver.backend=reference", "--out", str(tmp_path / "out"), "--no-figures"])
    assert proc.returncode == 3, proc.stderr
    # it never ended, then ended by a step collapse; now it is stopped before its first step, saying why
    assert "stiff at t = 0 s" in proc.stdout and "Radau" in proc.stdout and "Traceback" not in proc.stderr
    assert json.loads((tmp_path / "out" / "run.json").read_text())["solver"]["stop_reason"] == "stiff"


#: Strain-rate feedback of the wrong sign pumps the in-plane mode: the tip runs away within 10 ms.
PUMPED = ["controller.type=servo+strain", "strain_feedback.gain_theta=-5000", "strain_feedback.gain_phi=0",
          "solver.t_end=1", "solver.output_step=0.002"] + GUARD


def test_a_tip_deflection_that_grows_until_the_model_breaks_down_is_diverged_on_both_paths():
    """A user's case: LQG on the heavier payload ended `failed` (singular mass matrix, |tip|/r 0.78 on the samples)
    on the compiled path, `diverged` on the reference path. Both paths now locate |tip|/r = 1 within the step (the
    compiled kernel has the tip's witness) and stop there. Without the divergence limit the run goes on until the
    model breaks down (the singular mass matrix, inside a step): a run whose tip deflection grew beyond the
    small-deflection model until then is a divergence too, and its message says both."""
    pytest.importorskip("numba")
    compiled = run(load_scenario("fast", PUMPED + ["solver.backend=compiled"]))
    reference = run(load_scenario("fast", PUMPED + ["solver.backend=reference"]))
    unlimited = run(load_scenario("fast", PUMPED + ["solver.backend=reference",
                                                    "solver.diverged_relative_deflection=inf"]))
    assert compiled.solver_stats["backend"] == "compiled"
    assert compiled.status == reference.status == unlimited.status == "diverged"
    for res in (compiled, reference):
        assert res.solver_stats["stop_reason"] == "diverged"
        assert res.events[-1]["relative_deflection"] == pytest.approx(1.0, rel=1e-9)
    # the breakdown ends the divergence; the message tells the whole story
    assert unlimited.solver_stats["stop_reason"] == "singular_mass_matrix"
    assert unlimited.message.startswith("diverged: the tip deflection grew beyond the small-deflection model")
    assert "until the model broke down: singular mass matrix" in unlimited.message
    assert unlimited.events[-1]["relative_deflection"] > 1.0
    # one story in time too: the same crossing on both paths (their step rules differ: to the run's tolerance),
    # and the model breaks down just after |tip|/r reaches 1
    stop = reference.events[-1]["time"]
    assert compiled.events[-1]["time"] == pytest.approx(stop, abs=1e-6)
    assert 0.0 < stop <= unlimited.events[-1]["time"] < stop + 1e-3


def test_a_breakdown_with_the_tip_within_the_small_deflection_model_stays_failed():
    # the free azimuth of an arm near the vertical makes the mass matrix singular with the beam barely bent
    res, _ = _run("vertical-free-azimuth", "reference")
    assert res.status == "failed" and not res.message.startswith("diverged")
