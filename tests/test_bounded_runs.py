"""Every input of the command-line fuzz (tests/test_fuzz_cli.py) that ran for a minute or more on a 0.2 s horizon ends
within 30 s with an honest status and default settings (each command line run by the console script's entry,
flexarm.cli.main, in this process, its wall time measured against the bound: a stall fails the test when the run's
own wall-clock limit, ``solver.max_wall_time = 'auto'``, at least 20 s, ends it; a fresh interpreter cost ~0.25 s of
CPU a command).

The ordinary values (a leadscrew's lock threshold) were a chattering lock: tests/test_screw_lock.py. Some cannot
be meant, and are refused before any work with the range that follows from the physics or the numerics (exit 2,
the parameter, its value and the allowed range named): more forced steps or sample instants than a bounded run, a
case-1 beam 1 a thousand times stiffer than beam 2. A huge servo damping ratio is a valid design of a stiff loop:
the run stops at t = 0 as ``stiff`` (exit 3) when the explicit method's stability alone would need more than a
million steps, naming the eigenvalue and the implicit method that integrates it.
"""

import json
import os
import time

import pytest
from cli_checks import run_in_process

from flexarm.errors import ParameterError
from flexarm.parameters.arm import MAX_EI1_RATIO
from flexarm.parameters.controller import MIN_SAMPLE_TIME
from flexarm.parameters.solver import MAX_FORCED_STEPS
from flexarm.scenarios import load_scenario

BOUND_S = 30.0
SHORT = ["--set", "solver.t_end=0.2"]

#: (scenario, override, the message's words): the stall classes the fuzz found that cannot be meant.
REFUSED = {
    "sample-time-1e-300": ("base", "controller.sample_time=1e-300", ["controller.sample_time = 1e-300", ">= 1e-05"]),
    "sample-time-1e-7": ("base", "controller.sample_time=1e-7", ["controller.sample_time = 1e-07", ">= 1e-05"]),
    "max-step": ("base", "solver.max_step=1e-8", ["solver.max_step = 1e-08", "2e+07 steps", ">= 2e-07 s"]),
    "stiff-beam-1": ("base-case1", "arm.EI1=1e12", ["arm.EI1 = 1000000000000.0", "<= 1000 x arm.EI"]),
}


def _cli(argv, tmp_path, bound=BOUND_S):
    """``flexarm ARGV`` run in the folder ``tmp_path`` (:func:`cli_checks.run_in_process`), within ``bound`` s."""
    start, here = time.perf_counter(), os.getcwd()
    os.chdir(tmp_path)  # (contextlib.chdir is Python 3.11's)
    try:
        proc = run_in_process(argv)
    finally:
        os.chdir(here)
    took = time.perf_counter() - start
    assert took < bound, f"flexarm {' '.join(argv)} took {took:.1f} s, beyond the bound of {bound:g} s"
    return proc


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_a_stall_that_cannot_be_meant_is_refused_at_once(name, tmp_path):
    scenario, override, words = REFUSED[name]
    proc = _cli(["run", scenario, *SHORT, "--set", override, "--no-figures", "--quiet", "--out", "out"], tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and "running" not in proc.stderr
    for word in words:
        assert word in proc.stderr, (word, proc.stderr)
    assert not (tmp_path / "out").exists()


STIFF = {  # (scenario, override, path): the stall class the fuzz found that a valid design makes (fast: ω = 20 rad/s)
    "zeta-r": ("fast", "servo.zeta_r=1e6", []),
    "zeta-theta-reference": ("fast", "servo.zeta_theta=1e6", ["--set", "solver.backend=reference"]),
    "zeta-phi-1e300": ("base", "servo.zeta_phi=1e300", []),
}


@pytest.mark.parametrize("name", sorted(STIFF))
def test_a_stiff_servo_stops_at_once_with_the_reason(name, tmp_path):
    scenario, override, extra = STIFF[name]
    proc = _cli(["run", scenario, *SHORT, "--set", override, *extra, "--no-figures", "--quiet", "--out", "out"],
                tmp_path)
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr
    run = json.loads((tmp_path / "out" / "run.json").read_text())
    assert run["status"] == "failed" and run["solver"]["stop_reason"] == "stiff"
    assert run["solver"]["steps"] == 0
    message = run["message"]
    assert message.startswith("stiff at t = 0 s") and "solver.method = 'Radau'" in message
    # the eigenvalue it names is the servo's fast pole 2ζω (ζ = 1e6: 2e6·20 = 4e7 rad/s on r and θ of fast)
    if "1e6" in override:
        rho = run["events"][-1]["fastest_rad_s"]
        assert rho == pytest.approx(2e6 * 20.0, rel=0.05)


def test_a_stiff_loop_below_the_bound_runs():
    """ζ = 1e4 on fast (a pole near 4e5 rad/s, ~1.3e4 stability-bound steps in 0.2 s) is not stopped."""
    from flexarm.runner import run

    res = run(load_scenario("fast", ["servo.zeta_r=1e4", "solver.t_end=0.2", "solver.output_step=0.01"]))
    assert res.ok and res.solver_stats["steps"] > 5000


@pytest.mark.parametrize("overrides", [
    [f"controller.sample_time={MIN_SAMPLE_TIME}", "solver.t_end=10"],
    ["solver.t_end=10", f"solver.max_step={10 / MAX_FORCED_STEPS}"],
    ["model.case=1", f"arm.EI1={MAX_EI1_RATIO * 1121.9}"],
])
def test_the_limits_themselves_are_accepted(overrides):
    load_scenario("base", overrides)


@pytest.mark.parametrize("overrides, name", [
    (["solver.t_end=20", f"controller.sample_time={MIN_SAMPLE_TIME}"], "controller.sample_time"),
    (["solver.t_end=20", f"solver.max_step={10 / MAX_FORCED_STEPS}"], "solver.max_step"),
    (["model.case=1", "arm.EI=10", "arm.EI1=10001"], "arm.EI1"),
])
def test_the_limits_follow_the_horizon_and_the_arm(overrides, name):
    """The counts scale with solver.t_end and EI1's limit with beam 2's EI; an EI1 of case 2 is unused."""
    with pytest.raises(ParameterError, match=name.replace(".", r"\.")):
        load_scenario("base", overrides)
    load_scenario("base", ["arm.EI=10", "arm.EI1=1e12"])


def test_a_large_damping_ratio_within_the_range_runs_in_seconds(tmp_path):
    """ζ = 100 on every axis: the fast pole at 200 ω is ten times the base run's fastest eigenvalue, no stall."""
    from flexarm.runner import run

    run(load_scenario("base", ["solver.t_end=0.001", "solver.output_step=0.001"]))  # compiled outside the bound
    proc = _cli(["run", "base", *SHORT, "--set", "servo.zeta_r=100", "--set", "servo.zeta_theta=100",
                 "--set", "servo.zeta_phi=100", "--no-figures", "--quiet", "--out", "out"], tmp_path)
    assert proc.returncode == 0, proc.stderr
