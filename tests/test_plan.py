"""``flexarm plan``: rest-to-rest moves planned by direct collocation (CasADi/IPOPT) on the simulator's equations.

What is proved:

- closed forms: a rigid axis with force limit F and mass m moves d in T = 2√(m d/F) (bang-bang); the two-mass
  model's time-optimal move is bang-bang with switching times that solve their own equations (solved here by
  SciPy, independently of the planner);
- the planned move of the fast case (n = 1 to keep the test cheap; the n = 2 fast case is the benchmark and
  docs/planning.md), replayed by flexarm's own integrator from the written tables (``plan.toml``: reference table
  + feed-forward), open loop and with the servo on top, leaves less residual tip vibration than the bound, with
  efforts within the limits, and is far shorter than the ZVD-shaped S-curve at the same limits;
- bad requests exit 2 with the parameter named, a solver that finds no plan exits 3 and names the constraint,
  a missing CasADi names the extra.

One plan per kind per module (module fixtures); ~15 s CPU in all with the kernels cached.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

pytest.importorskip("casadi")

from flexarm.cli import main  # noqa: E402
from flexarm.optimize import verify_plan  # noqa: E402
from flexarm.scenarios import load_scenario  # noqa: E402
from flexarm.trajectory import PlanRequest, plan_motion  # noqa: E402

LIMITS = ["limits.F_c=20", "limits.T_c_theta=15", "limits.T_c_phi=15"]
BOUND = 1e-4  # m: 0.1 mm residual tip vibration


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """The plans docs/planning.md quotes (flexarm.reporting.planning_numbers), computed once: the fast case
    (n = 1, 24 intervals) planned, written and simulated open loop, with the servo and with the LQR on top, and the
    rigid closed-form move; the tests below prove their properties and check the document's numbers with them."""
    from flexarm.reporting.planning_numbers import PlanningStudy

    return PlanningStudy(tmp_path_factory.mktemp("planning"))


@pytest.fixture(scope="module")
def fast_plan(study):
    plan, checks, history = study.fast
    return plan, study.fast_folder


def test_rigid_axis_moves_in_the_bang_bang_time(study):
    plan, _, distance = study.rigid
    force = plan.limits["F_c"]
    config = plan.config
    mass = config.arm.m2 + config.arm.mp  # the nut moves the telescoping link and the payload
    closed_form = 2.0 * math.sqrt(mass * distance / force)
    assert plan.success
    assert plan.T == pytest.approx(closed_form, rel=5e-3)
    # bang-bang: the force is at its limit over the move, one sign change
    F = plan.effort_table()["F_c"][:-1]
    assert np.mean(np.abs(F) > 0.99 * force) > 0.9
    assert np.count_nonzero(np.diff(np.sign(F[np.abs(F) > 0.5 * force]))) == 1


def _two_mass_switching(m1, m2, k, F, d):
    """The time-optimal rest-to-rest move of the undamped two-mass model under |F1| ≤ F, solved from its own
    equations: u = +F, −F, +F, −F with switches t1, T/2, T − t1 (antisymmetric about T/2, so the momentum ends
    at zero); the rigid motion covers d, and the spring's stretch e (ë + ω² e = −u/m1, ω² = k (1/m1 + 1/m2))
    ends at rest: 1 − 2 cos(ω a) + cos(ω T/2) = 0 with a = T/2 − t1."""
    from scipy.optimize import fsolve

    M = m1 + m2
    w = math.sqrt(k * (1 / m1 + 1 / m2))

    def displacement(t1, T):
        # ∫_0^T (T − t) u dt / M for the four pieces
        edges = [0.0, t1, T / 2, T - t1, T]
        signs = [1, -1, 1, -1]
        total = sum(s * F * ((T - a) ** 2 - (T - b) ** 2) / 2 for s, a, b in zip(signs, edges[:-1], edges[1:]))
        return total / M

    def equations(x):
        t1, T = x
        return [displacement(t1, T) - d, 1 - 2 * math.cos(w * (T / 2 - t1)) + math.cos(w * T / 2)]

    T_rigid = 2 * math.sqrt(M * d / F)
    t1, T = fsolve(equations, [0.4 * T_rigid, 1.05 * T_rigid], xtol=1e-12)
    return t1, T


def test_two_mass_time_optimal_move_matches_the_switching_equations(tmp_path):
    config = load_scenario("two-mass", ["two_mass.x2=0"])
    tm = config.two_mass
    plan = plan_motion(config, PlanRequest(goal={"x1": 0.05}, limits={"F1": 1.0}, intervals=40))
    t1, T = _two_mass_switching(tm.m_rigid, tm.m_flexible, tm.stiffness, 1.0, 0.05)
    assert plan.success
    assert "move to x1 = 0.05 m in T = " in "\n".join(plan.summary_lines())
    assert plan.T == pytest.approx(T, rel=1e-2)
    # the first switch: where the planned force first leaves +F (within one interval of the grid)
    table = plan.effort_table()
    t, F = table["t"], table["F1"]
    first = t[np.argmax(F < 0.99)]
    assert abs(first - t1) <= 1.01 * plan.T / 40
    assert T > 2 * math.sqrt((tm.m_rigid + tm.m_flexible) * 0.05 / 1.0)  # slower than the rigid bang-bang
    # replayed open loop by flexarm (bang-bang switches inside grid intervals, held per interval): the spring is
    # left at rest to well under a micrometre, x1 at the goal
    plan.write(tmp_path)
    check = verify_plan(plan, tmp_path, "open-loop")
    assert check.passed and check.residual < 1e-6 and abs(check.final_errors["x1"]) < 1e-6
    # with the model's servo on top (plan+servo): it tracks the planned x1(t) (feedforward.states), not the step,
    # so its feedback only corrects what the efforts miss: the spring still at rest, x1 at the goal; the
    # two-mass runs have no actuator limits (no limits.F1 to clip at), so F1 exceeds 1 N by that correction
    servo = verify_plan(plan, tmp_path, "servo")
    assert servo.status == "completed" and servo.residual < 1e-6 and abs(servo.final_errors["x1"]) < 1e-6
    assert servo.peak_efforts["F1"] <= 1.02


def test_fast_plan_is_shorter_than_the_shaped_s_curve(fast_plan):
    plan, _ = fast_plan
    assert plan.success, plan.failure_message()
    assert plan.lower_bound_s <= plan.T < 0.7 * plan.warm_start_s  # the ZVD-shaped S-curve at the same limits
    for name, peak in plan.peak_efforts.items():
        assert peak <= plan.limits[name] * (1 + 1e-6)
    assert plan.predicted_residual <= BOUND
    # the summary states the goal in its units (it printed 'move to r = 2, theta = 0.5, phi = 0.5')
    assert "move to r = 2 m, theta = 0.5 rad, phi = 0.5 rad in T = " in "\n".join(plan.summary_lines())


# lqr: its flexible coordinates regulated about the plan's bending (feedforward.states); about the goal's
# equilibrium it fought the bent beam during the move and left 11.7 mm. servo+strain: its automatic gains are
# zero on this move (so it is the servo here)
@pytest.mark.parametrize("controller", ["open-loop", "servo", "lqr", "servo+strain"])
def test_fast_plan_replayed_by_the_simulator_meets_the_residual_bound(study, controller):
    plan, checks, history = study.fast
    check = checks[controller]  # verify_plan on the written plan (plan.toml), with that controller on top
    assert check.status == "completed"
    assert check.residual <= BOUND, check.line()
    for name, peak in check.peak_efforts.items():
        assert peak <= plan.limits[name] * (1 + 1e-9)
    # the joints end at the goal (the free φ too: it ends at rest, its holding torque balancing it)
    assert max(abs(e) for e in check.final_errors.values()) < 1e-4


def test_lqg_on_a_plan_estimates_the_error_about_it(study):
    """plan+lqg: the Kalman filter estimates x − x_plan(t) from the measurements' error about their planned
    reading; estimating the state about the goal (no feedforward.states) it regulated the bent beam to the goal's
    shape and predicted the move with the goal's linear model (9.8 mm). With the scenario's slow filter
    (lqg.modal_disturbance = 0.1 N) the error form leaves 1.3 mm, above the bound; a filter that trusts the goal's
    model less (3 N: the move's differences from it are unmodelled loads) meets the bound within the limits."""
    plan, checks, _ = study.fast
    about_plan, about_goal = checks["lqg"], study.lqg_about_goal
    assert about_plan.status == "completed" and about_goal.status == "completed"
    assert about_plan.residual < 0.25 * about_goal.residual, (about_plan.line(), about_goal.line())
    faster = study.lqg_faster_filter
    assert faster.status == "completed" and faster.residual <= BOUND, faster.line()
    for check in (about_plan, faster):
        for name, peak in check.peak_efforts.items():
            assert peak <= plan.limits[name] * (1 + 1e-9)
    assert max(abs(e) for e in faster.final_errors.values()) < 1e-4


def test_strain_rate_feedback_on_a_plan_acts_on_the_error_about_the_planned_strain_rate(study):
    """plan+servo+strain with a given gain: about the planned strain rate it meets the bound; about zero (no
    feedforward.states) it damps the bending the plan makes by design and leaves millimetres."""
    plan, _, _ = study.fast
    about_plan, about_zero = study.strain_given_gain
    assert about_plan.status == "completed" and about_plan.residual <= BOUND, about_plan.line()
    assert about_zero.residual > 10 * BOUND, about_zero.line()
    for name, peak in about_plan.peak_efforts.items():
        assert peak <= plan.limits[name] * (1 + 1e-9)


def test_written_plan_toml_is_a_run_that_replays_the_plan(fast_plan):
    plan, folder = fast_plan
    replay = load_scenario(str(folder / "plan.toml"))
    assert replay.name == f"{plan.config.name}-plan"  # its own default folder, not the scenario's results/<name>
    assert replay.controller.type == "open-loop"
    # its header says how to put a controller on top to either reader of the file (Plan.write's caller or flexarm
    # plan's): the parameter in the file's table, or the command's --set (it said only --set controller.type=servo)
    head = (folder / "plan.toml").read_text(encoding="utf-8").split("\n[", 1)[0].replace("\n# ", " ")
    assert 'setting controller.type = "servo" (or "lqr", ...) in the [controller] table below, or with --set ' \
           "controller.type=servo on flexarm run" in head, head
    assert "\n[controller]" in (folder / "plan.toml").read_text(encoding="utf-8")
    # its own description: the scenario's ('Fast servo (omega = 20, 20, 40 rad/s ...') does not describe a replay
    assert replay.description.startswith("the move flexarm plan planned for 'fast'") and "Fast servo" not in \
        replay.description
    assert replay.reference.profile == "table"
    report = json.loads((folder / "plan.json").read_text())
    assert report["status"] in ("optimal", "acceptable") and report["duration_s"] == pytest.approx(plan.T)
    assert report["units"]["duration_s"] == "s"


def test_a_feedback_check_of_a_plan_without_a_replayed_reference_names_what_the_caller_typed(fast_plan, tmp_path,
                                                                                                capsys, monkeypatch):
    """A plan whose run replays no reference (its model's feedback_replay False: a feedback controller would track
    the step to the goal) is verified open loop only: verify_plan and plan_and_verify refused a feedback controller
    as "--verify servo", an option of flexarm plan; their keywords now, flexarm plan keeps its option."""
    import dataclasses

    import flexarm.trajectory
    from flexarm.errors import ParameterError
    from flexarm.optimize import plan_and_verify

    plan, folder = fast_plan
    stepped = dataclasses.replace(plan, model=dataclasses.replace(plan.model, feedback_replay=False))
    why = (": a run of the arm model has no reference table, so a feedback controller would track the step to the goal, "
           "not the plan: verify it open-loop")
    with pytest.raises(ParameterError) as err:
        verify_plan(stepped, folder, "servo")
    assert str(err.value) == "controller = 'servo'" + why
    monkeypatch.setattr(flexarm.trajectory, "plan_motion", lambda *args, **kwargs: stepped)  # (no planning)
    with pytest.raises(ParameterError) as err:
        plan_and_verify(plan.config, PlanRequest(), tmp_path / "api", controllers=["lqr"])
    assert str(err.value) == "controllers[0] = 'lqr'" + why
    code = main(["plan", "fast", "--set", "modes.n=1", *(a for k in LIMITS for a in ("--set", k)), "--verify",
                 "servo", "--out", str(tmp_path / "cli")])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err, err
    assert err.splitlines()[-1] == "flexarm: error: --verify servo" + why, err


def test_unreachable_goal_and_infeasible_duration_exit_2(tmp_path, capsys):
    code = main(["plan", "rigid", "--to", "r=9", "--limit", "F_c=20,T_c_theta=15,T_c_phi=15",
                 "--out", str(tmp_path / "a")])
    assert code == 2
    assert "--to r=9 is unreachable" in capsys.readouterr().err
    code = main(["plan", "rigid", "--duration", "0.1", "--limit", "F_c=20,T_c_theta=15,T_c_phi=15",
                 "--out", str(tmp_path / "b")])
    assert code == 2
    err = capsys.readouterr().err
    assert "--duration 0.1 s is infeasible" in err and "Traceback" not in err
    code = main(["plan", "rigid", "--out", str(tmp_path / "c")])  # the scenario's limits are infinite
    assert code == 2
    assert "limits.F_c = inf" in capsys.readouterr().err


def test_solver_without_a_plan_exits_3_and_names_the_constraint(tmp_path, capsys):
    # the two-mass move of 5 cm needs 0.5125 s at F1 = 1 N (the switching equations); 0.505 s passes the rigid
    # check (2 √((m1 + m2) d/F) = 0.5 s) but no control makes it: IPOPT says infeasible
    code = main(["plan", "two-mass", "--set", "two_mass.x2=0", "--to", "x1=0.05", "--limit", "F1=1",
                 "--objective", "effort", "--duration", "0.505", "--intervals", "20", "--max-iterations", "200",
                 "--out", str(tmp_path / "p")])
    err = capsys.readouterr().err
    assert code == 3
    assert "no plan" in err and "violated most" in err and "Traceback" not in err
    report = json.loads((tmp_path / "p" / "plan.json").read_text())
    assert report["success"] is False and report["status"] in ("infeasible", "not converged")
    assert not (tmp_path / "p" / "plan.toml").exists()  # no replay of a plan that is not one


def test_verify_none_plans_without_simulating(tmp_path, capsys):
    """--verify none (the help's "'none': skip") was IndexError: list index out of range, a traceback after the
    plan had been written: the plan is written and said, and nothing is simulated."""
    out = tmp_path / "p"
    code = main(["plan", "two-mass", "--set", "two_mass.x2=0", "--to", "x1=0.05", "--limit", "F1=1", "--verify", "none",
                 "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0 and "Traceback" not in captured.err, captured.err
    assert "simulated by flexarm" not in captured.err and f"plan: {out / 'plan.json'}" in captured.out
    report = json.loads((out / "plan.json").read_text())
    assert report["success"] is True and (out / "plan.toml").is_file() and (out / "reference.csv").is_file()


def test_an_angle_goal_of_more_than_a_turn_is_warned_of_in_radians(tmp_path, capsys, monkeypatch):
    """--to theta=30 (degrees typed for radians) is a valid goal; IPOPT then searched for minutes, silently.  The
    command says before planning that 30 rad is 4.77 turns and what 30 degrees would be."""
    import flexarm.optimize
    from flexarm.errors import ParameterError

    def stop(*args, **kwargs):
        raise ParameterError("planner not run in this test")

    monkeypatch.setattr(flexarm.optimize, "plan_and_verify", stop)
    assert main(["plan", "fast", "--to", "theta=30", "--out", str(tmp_path / "p")]) == 2
    err = capsys.readouterr().err
    assert "flexarm: warning: --to theta=30 rad is 4.77 turns; angles are in radians (30° = 0.5236 rad)" in err
    assert main(["plan", "fast", "--to", "theta=0.5", "--out", str(tmp_path / "q")]) == 2
    assert "warning" not in capsys.readouterr().err


def test_missing_casadi_names_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "casadi", None)  # import casadi raises ImportError
    code = main(["plan", "two-mass", "--to", "x1=0.05", "--limit", "F1=1", "--out", str(tmp_path / "p")])
    assert code == 2
    assert "flexarm[plan]" in capsys.readouterr().err


def test_compare_takes_a_planned_move_with_feedback_on_top(tmp_path):
    from flexarm.compare import parse_controllers, run_compare
    from flexarm.compare.report import number
    from flexarm.errors import ParameterError

    choices = parse_controllers("plan+servo,servo,plan+open-loop")
    assert [(c.controller, c.planned) for c in choices] == [("servo", True), ("servo", False), ("open-loop", True)]
    with pytest.raises(ParameterError, match="not shaped again"):
        parse_controllers("plan+servo+zvd")
    # the plumbing is under test, not the optimum: the rigid move planned on 20 intervals (the bang-bang time to
    # 0.5 %, test_rigid_axis_moves_in_the_bang_bang_time) instead of the default 40
    result = run_compare("rigid", choices, out=tmp_path / "cmp", jobs=1, progress=False,
                         overrides=["limits.F_c=20", "limits.T_c_theta=15", "limits.T_c_phi=15", "solver.t_end=1.5"],
                         plan_request=PlanRequest(intervals=20), write=False)  # no report: the rows are under test
    assert result.failed == 0
    rows = {r["controller"]: r for r in result.rows}
    T = result.plan["duration_s"]
    assert (tmp_path / "cmp" / "plan" / "efforts.csv").exists()
    # the rigid arm's planned move ends at the goal at T: the joints settle right after it, the servo's step does not
    # settle within the run (its report loops are slow), with the servo's feedback on top or without
    for label in ("plan+servo", "plan+open-loop"):
        assert rows[label]["move_end_time"] <= T + 0.05
    assert not number(rows["servo"]["move_end_time"]) <= 1.5


def test_the_numbers_docs_planning_quotes_are_current(study):
    """docs/planning.md's generated blocks against the study the tests above ran (python3 -m
    flexarm.reporting.planning_numbers --write regenerates them)."""
    from flexarm.reporting import planning_numbers as pn
    from flexarm.reporting.doc_numbers import ROOT, blocks_in, compare

    text = (ROOT / pn.DOCUMENT).read_text(encoding="utf-8")
    names = [name for name, _, _ in blocks_in(text)]
    assert sorted(names) == sorted(pn.BLOCKS)
    problems = [f"{name}: {p}" for name, start, end in blocks_in(text)
                for p in compare(pn.generate(name, study), text[start:end].strip())]
    assert not problems, problems


def test_the_efforts_option_reaches_the_request():
    """`flexarm plan --efforts steps|ramps|auto` (docs/planning.md: it overrides the automatic choice) is the
    request's ``efforts``; left out, "auto"; any other value is the parser's error (exit 2)."""
    from flexarm.cli import _parser
    from flexarm.commands.plan import request_from_args

    for words, form in ((["plan", "fast"], "auto"), (["plan", "fast", "--efforts", "steps"], "steps"),
                        (["plan", "fast", "--efforts", "ramps"], "ramps")):
        assert request_from_args(_parser(words).parse_args(words)).efforts == form
    with pytest.raises(SystemExit) as exit_:
        _parser(["plan", "fast"]).parse_args(["plan", "fast", "--efforts", "linear"])
    assert exit_.value.code == 2


@pytest.mark.parametrize("args, message", [
    (["--to", "r=2,r=1"], "--to 'r=2,r=1' is invalid: r is given twice"),  # (the last won silently)
    (["--limit", "F_c=20,F_c=30"], "--limit 'F_c=20,F_c=30' is invalid: F_c is given twice"),
    (["--bound", "theta=0:1,theta=0:2"], "--bound 'theta=0:1,theta=0:2' is invalid: theta is given twice"),
    (["--efforts", "steps", "--rate-limit", "F_c=10"],  # (planned ramps, the steps asked for dropped silently)
     "--efforts steps is invalid with --rate-limit: --rate-limit makes the efforts continuous"),
    (["--efforts", "steps", "--objective", "jerk", "--duration", "2"], "--efforts steps is invalid with --objective jerk"),
    # (named "controller.type = 'pid' is out of range", a parameter the user never gave)
    (["--verify", "servo,pid"], "flexarm: error: --verify: 'pid' names no controller; registered: servo,"),
    (["--verify", ","], "flexarm: error: --verify ',' is empty: give controllers (comma list) or 'none'"),
    # (refused after the "flexarm: planning ..." line)
    (["--limit", "Fc=5"], "flexarm: error: --limit Fc: no such input (the planned inputs are F_c, T_c_theta, T_c_phi)"),
    (["--rate-limit", "F=5"], "flexarm: error: --rate-limit F: no such input"),
])
def test_contradictory_or_repeated_plan_options_are_refused_before_planning(tmp_path, capsys, args, message):
    out = tmp_path / "plan"
    # (a case of its own --limit replaces the usual one: --limit given twice is refused as such)
    limits = [] if "--limit" in args else ["--limit", "F_c=20,T_c_theta=15,T_c_phi=15"]
    code = main(["plan", "fast", *limits, *args, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


@pytest.mark.parametrize("args, message", [
    # (the squared bound overflowed: an OverflowError traceback)
    (["--residual", "1e300"], "flexarm: error: --residual 1e+300 is out of range: must be >= 1.29e-155 and <= "
     "1.15e+153 "),
    # (the squared bound underflowed to an energy bound of 0: IPOPT's Invalid_Number_Detected, exit 3)
    (["--residual", "1e-300"], "flexarm: error: --residual 1e-300 is out of range: must be >= 1.29e-155 and <= "
     "1.15e+153 (residual tip vibration after the move, m: its vibration energy must be a finite, normal double)"),
    # a move longer than a run replays: the warm start's jerk underflowed (ZeroDivisionError), IPOPT ran 30 s
    (["--limit", "F_c=1e-300,T_c_theta=15,T_c_phi=15"], "flexarm: error: --limit F_c=1e-300 is out of range: within "
     "it the move of r by 1 m needs at least 2.007e+150 s (at the limits), more than 49999 s"),
    # (1e300 s at the rate limit: the warm start's S-curve overflowed, an OverflowError traceback)
    (["--velocity-limit", "r=1e-300"], "flexarm: error: --velocity-limit r=1e-300 is out of range: within it the "
     "move of r by 1 m needs at least 1e+300 s (at the limits), more than 49999 s"),
    (["--duration", "1e300"], "flexarm: error: --duration 1e+300 is out of range: must be > 0 and <= 49999 s"),
    # (IPOPT ran 10 min to its iteration limit, exit 3)
    (["--rate-limit", "F_c=1e-300"], "flexarm: error: --rate-limit F_c=1e-300 is out of range: within it the move of "
     "r by 1 m needs at least 3.182e+100 s (the effort's rate at its limit), more than 49999 s"),
])
def test_a_request_beyond_a_double_or_a_replay_is_refused_before_the_solver(tmp_path, capsys, args, message):
    out = tmp_path / "plan"
    limits = [] if "--limit" in args else ["--limit", "F_c=20,T_c_theta=15,T_c_phi=15"]
    code = main(["plan", "fast", *limits, *args, "--out", str(out)])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and "Traceback" not in err and lines[-1].startswith(message), err
    assert [line for line in lines if "error" in line] == lines[-1:], err


def test_an_unreachable_goal_of_the_scenario_is_named_as_the_scenarios(tmp_path, capsys):
    """A goal the user did not give (the scenario's reference: the defaults' r = L2 = 2 m, beyond the physical
    preset's stroke, 1.9 m) was told as "--to r=2 is unreachable", an option never typed."""
    (tmp_path / "arm.toml").write_text("")
    code = main(["plan", str(tmp_path / "arm.toml"), "--limit", "F_c=20,T_c_theta=15,T_c_phi=15", "--verify", "none",
                 "--out", str(tmp_path / "plan")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and err[-1] == ("flexarm: error: the scenario's goal reference.r = 2 (no --to r given) is "
                                     "unreachable: the goal lies outside the stroke of r [0.2, 1.9] m"), err


@pytest.mark.parametrize("field, value, example", [
    ("goal", [2.0, 0.5, 0.5], "{'r': 2.0, 'theta': 0.5}"),  # (was TypeError: cannot convert dictionary update ...)
    ("goal", "r=2", "{'r': 2.0, 'theta': 0.5}"),  # (was ValueError: dictionary update sequence element #0 ...)
    ("limits", [20.0, 15.0, 15.0], "{'F_c': 20.0, 'T_c_theta': 15.0}"),
    ("rate_limits", 100.0, "{'F_c': 200.0}"),
    ("velocity_limits", (1.0, 1.0), "{'r': 0.5, 'theta': 1.0}"),
    ("bounds", [(-0.1, 0.6)], "{'theta': (-0.1, 0.6)}"),
])
def test_a_plan_request_names_a_field_that_is_not_a_dict(field, value, example):
    """A control engineer's list or text where PlanRequest takes a dict of coordinate or input -> value: one
    ParameterError naming the field, its value and the form, with an example."""
    from flexarm.errors import ParameterError

    with pytest.raises(ParameterError) as err:
        PlanRequest(**{field: value})
    assert str(err.value).startswith(f"{field} = {value!r} is invalid: must be a dict") and example in str(err.value)


def test_the_help_states_the_ranges_the_options_are_checked_against(capsys):
    """--intervals, --degree and --refinements said their defaults only; a value outside the range the help now
    states is refused, its ends are accepted."""
    from flexarm.commands.plan import MAX_REFINEMENTS
    from flexarm.trajectory.request import DEGREE_RANGE, INTERVALS_RANGE

    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for words in (f"collocation intervals, {INTERVALS_RANGE[0]} to {INTERVALS_RANGE[1]}",
                  f"collocation points per interval, {DEGREE_RANGE[0]} to {DEGREE_RANGE[1]}",
                  f"exceeds --residual, 0 to {MAX_REFINEMENTS}"):
        assert words in text, text
    for lo, hi, field in ((*INTERVALS_RANGE, "intervals"), (*DEGREE_RANGE, "degree")):
        assert getattr(PlanRequest(**{field: lo}), field) == lo and getattr(PlanRequest(**{field: hi}), field) == hi
        for bad in (lo - 1, hi + 1):
            with pytest.raises(Exception, match=f"{field} = {bad} is out of range"):
                PlanRequest(**{field: bad})


def test_a_failed_plan_takes_the_earlier_plans_replay_away(tmp_path):
    """A plan that failed wrote its tables and plan.json over a successful plan's folder but left that plan's
    plan.toml, which then replayed the failed plan's tables with the earlier goal and T; a plan.toml flexarm did
    not write stays."""
    from flexarm.trajectory import PlanningFailed

    config = load_scenario("two-mass", ["two_mass.x2=0"])
    plan_motion(config, PlanRequest(goal={"x1": 0.05}, limits={"F1": 1.0}, intervals=8)).write(tmp_path)
    assert (tmp_path / "plan.toml").is_file()
    with pytest.raises(PlanningFailed) as failed:
        plan_motion(config, PlanRequest(goal={"x1": 0.04}, limits={"F1": 1.0}, intervals=8, max_iterations=2))
    assert "toml" not in failed.value.plan.write(tmp_path)
    assert not (tmp_path / "plan.toml").exists()
    (tmp_path / "plan.toml").write_text("# my notes\n", encoding="utf-8")
    failed.value.plan.write(tmp_path)
    assert (tmp_path / "plan.toml").read_text(encoding="utf-8") == "# my notes\n"


def test_a_plan_folder_is_one_recorded_set_an_earlier_plans_file_goes(tmp_path):
    """The plan's files land as one set with a record of their SHA-256 (.flexarm-plan.json): a later plan that
    writes no states.csv (the rigid arm: its reference gives every coordinate) removes the earlier two-mass
    plan's, which described another move (it stayed beside the rigid plan's tables)."""
    config = load_scenario("two-mass", ["two_mass.x2=0"])
    plan_motion(config, PlanRequest(goal={"x1": 0.05}, limits={"F1": 1.0}, intervals=8)).write(tmp_path)
    assert (tmp_path / "states.csv").is_file()
    rigid = load_scenario("rigid", ["limits.F_c=20", "limits.T_c_theta=15", "limits.T_c_phi=15"])
    goal = {"r": rigid.initial.r + 0.1, "theta": rigid.initial.theta, "phi": rigid.initial.phi}
    paths = plan_motion(rigid, PlanRequest(goal=goal, intervals=8)).write(tmp_path)
    assert "states" not in paths and not (tmp_path / "states.csv").exists()
    from flexarm.trajectory.plan import PLAN_RECORD

    record = json.loads((tmp_path / PLAN_RECORD).read_text(encoding="utf-8"))
    assert sorted(record["files"]) == ["efforts.csv", "plan.json", "plan.toml", "reference.csv"]


def test_a_file_of_the_users_of_an_outputs_name_is_refused_before_planning(tmp_path, capsys, monkeypatch):
    """A plan.toml edited since flexarm wrote it (the user's own replay) was overwritten by the next plan
    into the folder, silently: it is refused, exit 2, before the planner runs, and it stays as it was."""
    import flexarm.optimize
    from flexarm.errors import ParameterError

    config = load_scenario("two-mass", ["two_mass.x2=0"])
    plan_motion(config, PlanRequest(goal={"x1": 0.05}, limits={"F1": 1.0}, intervals=8)).write(tmp_path)
    mine = (tmp_path / "plan.toml").read_text(encoding="utf-8") + "# my change\n"
    (tmp_path / "plan.toml").write_text(mine, encoding="utf-8")
    planned = []

    def stop(*args, **kwargs):  # (the work a refusal saves: not to be reached)
        planned.append(args)
        raise ParameterError("not run in this test")

    monkeypatch.setattr(flexarm.optimize, "plan_and_verify", stop)
    code = main(["plan", "two-mass", "--set", "two_mass.x2=0", "--to", "x1=0.04", "--limit", "F1=1",
                 "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and planned == [] and "Traceback" not in err, err
    assert "'plan.toml' there is not a file flexarm can tell it wrote" in err and "planning" not in err
    assert (tmp_path / "plan.toml").read_text(encoding="utf-8") == mine


def test_a_verified_plans_report_stays_recorded_as_flexarms(tmp_path, capsys):
    """plan_and_verify adds the verifications to plan.json after the plan's set landed: in the same record, so
    that the next plan into the folder replaces it (it was refused as changed since flexarm wrote it)."""
    args = ["plan", "two-mass", "--set", "two_mass.x2=0", "--to", "x1=0.05", "--limit", "F1=1", "--intervals", "8",
            "--out", str(tmp_path)]
    assert main(args) == 0
    assert "verification" in json.loads((tmp_path / "plan.json").read_text(encoding="utf-8"))
    assert main(args) == 0, capsys.readouterr().err
