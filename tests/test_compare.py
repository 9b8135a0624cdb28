"""flexarm compare: labels, perturbed arms designed on the nominal one, a resumable run through the sweep
engine, and a self-contained compare.html that names winners."""

import json
import re

import pytest
from cli_checks import run_in_process

from flexarm.compare import arm_variants, parse_controllers
from flexarm.errors import ParameterError
from flexarm.scenarios import load_scenario


# what the figures are is checked here, not their pixels or size (tests/conftest.py: coarse_figures)
pytestmark = pytest.mark.usefixtures("coarse_figures")


def test_controller_labels_become_controller_and_shaper():
    got = parse_controllers("servo, servo+zvd,servo+strain, lqr+ei,lqg")
    assert [(c.label, c.controller, c.shaper) for c in got] == [
        ("servo", "servo", "none"), ("servo+zvd", "servo", "zvd"), ("servo+strain", "servo+strain", "none"),
        ("lqr+ei", "lqr", "ei"), ("lqg", "lqg", "none")]
    with pytest.raises(ParameterError, match="names no controller"):
        parse_controllers("pid")
    with pytest.raises(ParameterError, match="only one shaper"):
        parse_controllers("servo+zv+zvd")


def test_perturbed_arms_keep_the_nominal_design():
    config = load_scenario("fast")
    arms = arm_variants(config, [("arm.mp", [0.0, 0.07, 0.2]), ("servo.omega_phi", [30.0])])
    assert [a.name for a in arms] == ["nominal", "arm.mp=0", "arm.mp=0.2", "servo.omega_phi=30"]
    assert arms[1].values == {"arm.mp": 0.0, "design.arm_mp": 0.07}
    assert not arms[3].design_pinned and arms[3].values == {"servo.omega_phi": 30.0}


def test_a_perturbed_value_out_of_range_is_named_as_given():
    """A value the arm cannot take is refused by arm_variants with the perturbation as given: it was refused
    later, by the sweep, once per controller ("the sweep has 5 problems: point 0 (controller.type='servo', ...,
    design.arm_mp=0.07): arm.mp = -1.0 is out of range ...", five lines naming the sweep's points)."""
    config = load_scenario("fast")
    with pytest.raises(ParameterError, match=r"^perturb\['arm.mp'\] = -1: arm.mp = -1.0 is out of range: "
                                             r"must be >= 0 \(payload .*, kg\)$"):
        arm_variants(config, [("arm.mp", [0.2, -1.0])])
    with pytest.raises(ParameterError, match=r"^--perturb arm.EI=0: arm.EI = 0.0 is out of range"):
        arm_variants(config, [("arm.EI", [900.0, 0.0])], "--perturb")


@pytest.mark.parametrize("command, needle", [
    (["nosuch"], "unknown scenario 'nosuch'"),
    (["fast", "--set", "arm.EI=-3"], "arm.EI = -3 is out of range"),
    (["two-mass"], "plant = 'two-mass' is not the arm"),
    (["fast", "--controllers", "servo,lqr", "--perturb", "arm.mp=-1"], "--perturb arm.mp=-1: arm.mp = -1 is out"),
    # (the planner's "give limits={'F_c': VALUE}", the API's words, after the "comparing" line)
    (["fast", "--controllers", "plan+servo,servo"], "--controllers: plan+servo plans the move within the efforts' "
                                                    "limits, and limits.F_c = inf"),
])
def test_compare_refuses_its_scenario_and_arms_in_one_line_before_it_says_it_is_comparing(tmp_path, capsys,
                                                                                           command, needle):
    """These were said after the "flexarm: comparing ..." line (the perturbed value as five lines, one per
    controller, naming the sweep's points)."""
    from flexarm.cli import main

    out = tmp_path / "cmp"
    code = main(["compare", *command, "--quiet", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith(f"flexarm: error: {needle}"), err
    assert not out.exists()


def test_a_planned_choice_without_limits_is_told_how_to_set_them_as_the_caller_gives_overrides(tmp_path, capsys):
    """The remedy of a plan+<controller> on a scenario without effort limits names the override as each caller
    gives it: an entry of run_compare's overrides from Python, flexarm compare's --set from the command line."""
    from flexarm.cli import main
    from flexarm.compare import check_comparison

    with pytest.raises(ParameterError, match=r"give limits\.F_c a value \('limits\.F_c=VALUE' in overrides or the "
                                             r"scenario's \[limits\], N or N·m\)$"):
        check_comparison("fast", "plan+servo,servo")
    assert main(["compare", "fast", "--controllers", "plan+servo,servo", "--quiet", "--out", str(tmp_path / "c")]) == 2
    assert capsys.readouterr().err.strip().endswith(
        "give limits.F_c a value (--set limits.F_c=VALUE or the scenario's [limits], N or N·m)")


@pytest.fixture(scope="module")
def small_compare(tmp_path_factory):
    """The command twice into one folder, in this process (flexarm.cli.main, the console script's entry; its exit
    status, standard output and error as a subprocess's): the second resumes from the first's records.  (Two
    subprocesses imported flexarm, python-control and the kernels again: the fixture's test 7.2 -> 1.9 s CPU.)"""
    out = tmp_path_factory.mktemp("compare")
    cmd = ["compare", "fast", "--controllers", "servo,lqr", "--perturb", "arm.mp=0.2", "--set", "solver.t_end=0.3",
           "--output-step", "0.005", "--jobs", "1", "--quiet", "--json", "--out", str(out)]
    first = run_in_process(cmd)
    second = run_in_process(cmd)
    return out, first, second


def test_compare_writes_the_table_figures_and_a_self_contained_html(small_compare):
    out, first, _ = small_compare
    assert first.returncode == 0, first.stderr
    summary = json.loads(first.stdout)
    assert summary["controllers"] == ["servo", "lqr"]
    assert {(r["controller"], r["arm"]) for r in summary["rows"]} == {
        ("servo", "nominal"), ("lqr", "nominal"), ("servo", "arm.mp=0.2"), ("lqr", "arm.mp=0.2")}
    assert all(r["status"] == "completed" for r in summary["rows"])
    assert any(s.startswith("tip settling to 1 mm") for s in summary["summary"])
    html = (out / "compare.html").read_text()
    assert "Who wins what" in html and "Perturbed arms" in html
    assert len(re.findall(r'<img src="data:image/png;base64,', html)) >= 4
    assert not re.search(r'src="(?!data:)', html)  # nothing outside the file
    lines = (out / "compare.csv").read_text().splitlines()
    assert lines[0].startswith("controller,arm,run_id,status,error,tip_settling_time_band") and len(lines) == 5
    # the perturbed arm's runs were designed on the nominal payload
    from flexarm.sweep import read_config, read_records

    config = read_config(out / "perturbed", next(iter(read_records(out / "perturbed"))))  # what that run ran
    assert config.arm.mp == 0.2 and config.design.arm_mp == 0.07
    # the nominal runs keep their time series for the tip paths
    assert len(list((out / "nominal" / "runs").glob("*/timeseries.csv"))) == 2


def test_compare_resumes_from_its_records(small_compare):
    out, first, second = small_compare
    assert second.returncode == 0, second.stderr
    s = json.loads(second.stdout)["sweeps"]
    assert s["nominal"]["reused"] == 2 and s["nominal"]["computed"] == 0
    assert s["perturbed"]["reused"] == 2


def test_robustness_figure_axes_state_their_units(tmp_path, monkeypatch):
    """Each panel's x axis is the perturbed parameter with its unit, the y axes the measures with theirs."""
    from types import SimpleNamespace

    from flexarm.compare import report
    from flexarm.presentation import figures

    arms = [SimpleNamespace(name="nominal", parameter="", value=None),
            SimpleNamespace(name="arm.mp=0.2", parameter="arm.mp", value=0.2),
            SimpleNamespace(name="arm.EI=800", parameter="arm.EI", value=800.0),
            SimpleNamespace(name="lqr.tip_scale=0.01", parameter="lqr.tip_scale", value=0.01),
            SimpleNamespace(name="shaper.min_share=0.1", parameter="shaper.min_share", value=0.1)]
    rows = [{"controller": "servo", "arm": a.name, "status": "completed", "tip_settling_time_band": 1.0 + k,
             "residual_peak_tip": 1e-3 * k} for k, a in enumerate(arms)]
    result = SimpleNamespace(arms=arms, rows=rows, controllers=[SimpleNamespace(label="servo")],
                             sweeps={"nominal_values": {"arm.mp": 0.07, "arm.EI": 1121.9, "lqr.tip_scale": 0.002,
                                                        "shaper.min_share": 0.05}})
    drawn = []
    monkeypatch.setattr(figures, "save_figure", lambda fig, path: drawn.append(fig) or path)
    assert report.robustness_figure(result, tmp_path) == tmp_path / "robustness.png"
    axes = drawn[0].axes
    assert sorted({ax.get_xlabel() for ax in axes}) == ["arm.EI [N·m²]", "arm.mp [kg]", "lqr.tip_scale [m]",
                                                         "shaper.min_share [–]"]
    assert {ax.get_ylabel() for ax in axes} == {"tip settling to 1 mm [s]", "residual tip vibration, peak [mm]"}


def test_runs_that_did_not_complete_are_told_by_their_status():
    # a divergence is called one (not "failed ... singular mass matrix"); another failure keeps its reason
    from flexarm.compare.report import failure_sentences

    rows = [{"controller": "lqg", "arm": "arm.mp=0.2", "status": "diverged", "error": "diverged: the tip ..."},
            {"controller": "lqg", "arm": "arm.EI=900", "status": "diverged", "error": "diverged: |tip ..."},
            {"controller": "lqg", "arm": "nominal", "status": "completed", "error": ""},
            {"controller": "lqr", "arm": "arm.EI=900", "status": "failed", "error": "timeout: 60 s"},
            {"controller": "servo", "arm": "nominal", "status": "failed",
             "error": "ParameterError: servo.linearization_r = 1e+300 m gives no finite nominal inertia "
                      "(at integral_state_feedback.py:140)"}]
    assert failure_sentences(rows) == [
        "lqg diverged on 2 arm(s): arm.mp=0.2, arm.EI=900 (its tip deflection grew until the model broke down; "
        "the run keeps its samples up to then).",
        "lqr failed on 1 arm(s): arm.EI=900 (timeout).",
        # bad input the run's own build refused: its message, which names the parameter (was "(ParameterError)")
        "servo failed on 1 arm(s): nominal (servo.linearization_r = 1e+300 m gives no finite nominal inertia)."]


def test_an_integer_parameter_is_perturbed_by_its_integer_values():
    """--perturb modes.n=1,3 read every value as a float and refused 1.0 as "must be an integer" (compare and tune)."""
    from flexarm.compare import parse_perturbation
    from flexarm.scenarios import load_scenario

    key, values = parse_perturbation("modes.n=1,3", "--perturb")
    assert key == "modes.n" and values == [1, 3] and all(type(v) is int for v in values)
    assert parse_perturbation("arm.mp=0.1,2,-.5", "--perturb")[1] == [0.1, 2, -0.5]
    variants = arm_variants(load_scenario("base"), [(key, values)], "--perturb")
    assert [v.values for v in variants[1:]] == [{"modes.n": 1}, {"modes.n": 3}]
    with pytest.raises(ParameterError, match=r"--perturb modes.n=9: modes.n = 9 is out of range"):
        arm_variants(load_scenario("base"), [parse_perturbation("modes.n=9", "--perturb")], "--perturb")
    huge = "1" * 31  # named as typed, not "--perturb modes.n=1.11111e+30"
    with pytest.raises(ParameterError, match=rf"^--perturb modes.n={huge}: modes.n = {huge} is out of range"):
        arm_variants(load_scenario("base"), [parse_perturbation(f"modes.n={huge}", "--perturb")], "--perturb")


def test_an_unknown_bare_name_is_refused_naming_its_option():
    """--perturb nosuch=1 (tune --check nosuch=1) said "unknown parameter 'nosuch'" without naming the option (a
    dotted unknown name, nosuch.x, was named)."""
    from flexarm.scenarios import load_scenario

    for option in ("--perturb", "--check"):
        with pytest.raises(ParameterError, match=rf"^{option} nosuch: unknown parameter 'nosuch'"):
            arm_variants(load_scenario("base"), [("nosuch", [1.0])], option)


def test_a_parameter_of_an_axis_or_an_unset_one_is_perturbed(tmp_path, capsys):
    """--perturb axes.r.friction=0.2 (any axes.<axis>.<key>) was an AttributeError from arm_variants (the nominal
    read as config.axes.'r.friction'), and from the report; --perturb controller.sample_time=0.001 (unset: None,
    continuous) a TypeError from the report's float(None)."""
    from flexarm.cli import main
    from flexarm.compare import nominal_value
    from flexarm.scenarios import load_scenario

    config = load_scenario("base")
    assert nominal_value(config, "axes.r.friction") == config.axes.r.friction
    variants = arm_variants(config, [("axes.r.friction", [0.2])], "--perturb")
    assert variants[1].values == {"axes.r.friction": 0.2}
    code = main(["compare", "base", "--controllers", "servo", "--perturb", "controller.sample_time=0.001", "--set",
                 "solver.t_end=0.05", "-j", "1", "--quiet", "--out", str(tmp_path / "c")])
    assert code == 0 and "Traceback" not in capsys.readouterr().err
    assert (tmp_path / "c" / "compare.html").is_file()
