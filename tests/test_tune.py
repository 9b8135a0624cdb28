"""``flexarm tune``: response optimisation of the servo over a set of arms, through the sweep engine.

The fast servo's φ loop (bandwidth and damping) is tuned for the tip's settling to 1 mm with the φ torque
limited, robustly (worst case) over the nominal payload and none: the tuned servo meets the
requirement on every arm of the set, does better than the scenario's own gains on its worst arm, and the
report says how it does on an arm outside the set.  n = 1, 3 s runs, 16 candidates: ~5 s CPU.  (With a
heavier payload, 0.12 kg, in the set no candidate's tip settles within 3 s: the best's 2.94 s was the bare
last entry into the band 0.06 s before the run's end, not a settled tip.  With no payload instead, the
tuned worst case, 2.55 s, is the same on 3 and 4 s runs.)
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import pytest

from flexarm.cli import main
from flexarm.scenarios import load_scenario

ARGS = ["tune", "fast", "--tune", "servo.omega_phi=10:50,servo.zeta_phi=0.5:1.5", "--limit", "peak_T_c_phi=60",
        "--perturb", "arm.mp=0", "--check", "arm.mp=0.2", "--budget", "16", "--jobs", "1",
        "--set", "modes.n=1", "--set", "solver.t_end=3"]


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    out = tmp_path_factory.mktemp("tune") / "t"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        code = main([*ARGS, "--out", str(out)])
    return code, out, json.loads((out / "tune.json").read_text()), printed.getvalue()


def test_tuned_servo_meets_the_requirement_on_every_arm_of_the_set(tuned):
    code, out, report, _ = tuned
    assert code == 0 and report["feasible"]
    assert len(report["per_arm"]) == 2
    for row in report["per_arm"]:
        assert row["status"] == "completed" and row["meets"]
        assert row["tip_settling_time_band"] < 3.0 and row["peak_T_c_phi"] <= 60.0
    # the tuned run is a configuration flexarm runs, with the tuned values
    config = load_scenario(str(out / "tuned.toml"))
    assert config.name == "fast-tuned"  # its own default folder: results/fast is the scenario's run
    # and its own description, with the tuned values, not fast's 'omega = 20, 20, 40 rad/s'
    assert "flexarm tune chose" in config.description and "servo.omega_phi = " in config.description
    assert "omega = 20, 20, 40" not in config.description
    for key, value in report["best"].items():
        section, leaf = key.split(".")
        assert getattr(getattr(config, section), leaf) == pytest.approx(value)
    assert (out / "front.csv").read_text().startswith("tip_settling_time_band,peak_T_c_phi,servo.omega_phi")


def test_the_summary_gives_the_best_value_with_its_unit(tuned):
    # the objective is a settling time: 'worst 1.93487 over 2 arms' said neither s nor what the number was in
    _, _, report, printed = tuned
    best = next(line for line in printed.splitlines() if line.startswith("best: "))
    assert f"tip_settling_time_band worst {report['best_value']:.6g} s over 2 arms" in best, best
    (check,) = report["check_arms"]
    outside = next(line for line in printed.splitlines() if "outside the set" in line)
    if check["tip_settling_time_band"] != "inf":
        assert f"tip_settling_time_band {check['tip_settling_time_band']:.6g} s, " in outside, outside
    else:  # ('inf s' read as a settling time)
        assert "tip_settling_time_band inf (never reached), " in outside, outside


def test_the_tuned_values_carry_their_units(tuned):
    # 'best: servo.omega_phi = 49.7, servo.zeta_phi = 0.93' said neither rad/s nor Hz; tune.json neither
    _, out, report, printed = tuned
    best = next(line for line in printed.splitlines() if line.startswith("best: "))
    omega, zeta = report["best"]["servo.omega_phi"], report["best"]["servo.zeta_phi"]
    assert f"servo.omega_phi = {omega:.6g} rad/s ({omega / (2 * math.pi):.6g} Hz), " in best, best
    assert f"servo.zeta_phi = {zeta:.6g}: " in best, best  # a damping ratio: no unit
    assert report["units"]["servo.omega_phi"] == "rad/s" and report["units"]["servo.zeta_phi"] == ""
    assert f"servo.omega_phi = {omega:.6g} rad/s" in load_scenario(str(out / "tuned.toml")).description
    outside = next(line for line in printed.splitlines() if "outside the set" in line)
    assert "outside the set (arm.mp = 0.2 kg, " in outside, outside  # the --check arm's payload (and its design's)


def test_tuned_servo_beats_the_scenarios_gains_on_the_worst_arm(tuned, tmp_path):
    _, _, report, _ = tuned
    from flexarm.optimize.tune import TuneProblem, _Evaluator
    from flexarm.sweep.engine import SerialEngine

    problem = TuneProblem("fast", parameters={"servo.omega_phi": (10, 50), "servo.zeta_phi": (0.5, 1.5)},
                          constraints={"peak_T_c_phi": 60.0}, arms=[{}, {"arm.mp": 0.0, "design.arm_mp": 0.07}],
                          overrides=["modes.n=1", "solver.t_end=3"])
    evaluator = _Evaluator(problem, tmp_path, SerialEngine(), 0.002)
    config = load_scenario("fast")
    default = evaluator([[config.servo.omega_phi], [config.servo.zeta_phi]])[0]
    assert report["best_value"] <= default


def test_the_report_says_how_it_does_outside_the_set(tuned):
    _, _, report, _ = tuned
    (row,) = report["check_arms"]
    assert row["arm"]["arm.mp"] == 0.2
    assert isinstance(row["meets"], bool)
    assert row["tip_settling_time_band"] == "inf" or math.isfinite(row["tip_settling_time_band"])


def test_a_file_of_the_users_of_an_outputs_name_is_refused_before_any_run(tuned, tmp_path, capsys, monkeypatch):
    """The tune's three files land as one set with a record of their SHA-256 (.flexarm-tune.json): a tuned.toml
    edited since (the user's own gains) was overwritten by the next tune into the folder, silently, after all
    its runs; it is refused, exit 2, before any run, and stays as it was."""
    import shutil

    import flexarm.optimize
    from flexarm.errors import ParameterError

    _, out, _, _ = tuned
    folder = tmp_path / "t"
    folder.mkdir()
    for path in out.iterdir():  # the tune's files and its record (not the runs, evaluations/)
        if path.is_file():
            shutil.copy(path, folder / path.name)
    mine = (folder / "tuned.toml").read_text(encoding="utf-8") + "# my gains\n"
    (folder / "tuned.toml").write_text(mine, encoding="utf-8")
    runs = []

    def stop(*args, **kwargs):  # (the work a refusal saves: not to be reached)
        runs.append(args)
        raise ParameterError("not run in this test")

    monkeypatch.setattr(flexarm.optimize, "tune", stop)
    code = main([*ARGS, "--out", str(folder)])
    err = capsys.readouterr().err
    assert code == 2 and runs == [] and "Traceback" not in err, err
    assert "'tuned.toml' there is not a file flexarm can tell it wrote" in err and "tuning" not in err
    assert (folder / "tuned.toml").read_text(encoding="utf-8") == mine
    from flexarm.optimize.tune import TUNE_FILES, TUNE_RECORD

    assert sorted(json.loads((out / TUNE_RECORD).read_text(encoding="utf-8"))["files"]) == sorted(TUNE_FILES)


def test_bad_range_exits_2(tmp_path, capsys):
    code = main(["tune", "fast", "--tune", "servo.omega_phi=50:10", "--out", str(tmp_path / "x")])
    assert code == 2
    assert "--tune servo.omega_phi=50:10 is out of range" in capsys.readouterr().err


@pytest.mark.parametrize("seed", ["-1", str(2**32)])
def test_a_seed_numpy_refuses_is_one_line_naming_the_option(tmp_path, capsys, seed):
    """SciPy's optimisers seed NumPy's legacy generator, which takes 0 ... 2**32 - 1: --seed -1 was its
    ValueError, a traceback, before any run."""
    out = tmp_path / "x"
    code = main(["tune", "fast", "--tune", "servo.omega_phi=10:50", "--seed", seed, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert f"--seed {seed} is out of range" in err and "4294967295" in err
    assert not out.exists()


def test_a_tune_range_without_its_colon_is_explained_in_tune_words(tmp_path, capsys):
    """--tune servo.omega_phi=10 was told to give 'AXIS=LOW:HIGH (m or rad), e.g. theta=-0.1:0.6', the plan's
    words for an axis' bounds."""
    code = main(["tune", "fast", "--tune", "servo.omega_phi=10", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2
    assert "--tune 'servo.omega_phi=10' is invalid" in err and "KEY=LOW:HIGH" in err
    assert "theta=-0.1:0.6" not in err and "m or rad" not in err


def test_an_objective_no_run_reaches_within_its_horizon_says_so(tmp_path, capsys):
    """0.3 s runs of the fast arm: its tip does not settle to 1 mm on any candidate.  The outcome was 'worst 1000'
    (the penalty, printed as a settling time) and 'no candidate met every limit ... relax the limits', with no
    limit given: the horizon is what to change."""
    out = tmp_path / "x"
    code = main(["tune", "fast", "--tune", "servo.omega_phi=10:50", "--budget", "5", "--jobs", "1",
                 "--set", "modes.n=1", "--set", "solver.t_end=0.3", "--out", str(out)])
    printed = capsys.readouterr().out
    assert code == 3
    assert "1000" not in printed and "relax the limits" not in printed
    assert "solver.t_end = 0.3 s" in printed and "never" in printed
    report = json.loads((out / "tune.json").read_text())
    assert not report["feasible"] and "solver.t_end = 0.3 s" in report["message"]
    header = (out / "tuned.toml").read_text(encoding="utf-8").splitlines()[0]  # (was "... = 1000 (limits NOT met)")
    assert "1000" not in header and "never reached" in header, header
    assert "lengthen it (--set solver.t_end=...) or widen the ranges" in report["message"]  # the option typed


def test_an_objective_never_reached_from_python_names_the_override_as_the_caller_gives_it(tmp_path):
    """tune() from Python: the remedy names the override in the caller's overrides, not flexarm tune's --set."""
    from flexarm.optimize import TuneProblem, tune

    problem = TuneProblem("fast", {"servo.omega_phi": (10.0, 50.0)}, overrides=["modes.n=1", "solver.t_end=0.3"])
    result = tune(problem, tmp_path / "x", budget=5, jobs=1)
    assert not result.feasible
    assert result.message.endswith("on any candidate or arm: lengthen it ('solver.t_end=...' in overrides) or "
                                   "widen the ranges"), result.message


def test_a_limit_that_is_no_number_is_called_invalid_not_out_of_range(tmp_path, capsys):
    """--limit peak_T_c_phi=nan was 'is out of range: must be > 0', as if NaN were a number below 0."""
    assert main(["tune", "fast", "--tune", "servo.omega_phi=10:50", "--limit", "peak_T_c_phi=nan",
                 "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "--limit peak_T_c_phi=nan is invalid: must be a number > 0" in err, err


@pytest.mark.parametrize("option", ["--perturb", "--check"])
def test_a_misspelt_arm_parameter_is_told_the_one_meant(tmp_path, capsys, option):
    """--perturb arm.mpp=0.1 was 'unknown parameter' and no more, where --tune and --set offer the closest name."""
    assert main(["tune", "fast", "--tune", "servo.omega_phi=10:50", option, "arm.mpp=0.1",
                 "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert f"{option} arm.mpp: unknown parameter 'arm.mpp'; did you mean 'arm.mp'?" in err, err


def test_tune_given_twice_is_refused_not_silently_the_last(tmp_path, capsys):
    """Two --tune options: the first was dropped without a word (argparse keeps the last)."""
    out = tmp_path / "x"
    code = main(["tune", "fast", "--tune", "servo.omega_phi=10:50", "--tune", "servo.zeta_phi=0.5:1.5",
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "--tune" in err and "once" in err
    assert not out.exists()


def test_tuning_on_a_dask_local_cluster_gives_the_process_pools_results(tmp_path):
    """--scheduler local:2: a real LocalCluster (two worker processes on 127.0.0.1, torn down by the engine when
    the sweep ends; each sweep bounded by the engine's timeouts) evaluates the same candidates to the same
    numbers as the local process pool: the optimiser's path, the best and the front are equal."""
    pytest.importorskip("distributed")
    from flexarm.optimize.tune import TuneProblem, tune

    problem = TuneProblem("fast", parameters={"servo.omega_phi": (10, 50)}, objective="tip_peak_total",
                          constraints={"peak_T_c_phi": 60.0}, overrides=["modes.n=1", "solver.t_end=1"])
    # two generations of 5 (SciPy's smallest population): the second is drawn from the first's costs
    pool = tune(problem, tmp_path / "pool", budget=10, jobs=2)
    dask = tune(problem, tmp_path / "dask", budget=10, scheduler="local:2")
    assert dask.evaluations == pool.evaluations == 10 and dask.runs == pool.runs
    assert dask.best == pool.best and dask.best_value == pool.best_value
    assert dask.front == pool.front
    assert json.loads((tmp_path / "dask" / "tune.json").read_text())["per_arm"] == \
        json.loads((tmp_path / "pool" / "tune.json").read_text())["per_arm"]
