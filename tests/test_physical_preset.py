"""The physical preset (model.preset = "physical") and the stroke of r: which preset a run gets, explicit values
winning, the report scenarios pinned, `flexarm run base --set model.preset=physical` keeping r inside its stroke, and
clear errors for a stroke that does not fit the arm."""

import json

import numpy as np
import pytest
from cli_checks import run_in_process

from flexarm.errors import ParameterError
from flexarm.parameters import config_from_dict, default_config
from flexarm.parameters.presets import PRESETS
from flexarm.reporting.study import report_scenarios
from flexarm.scenarios import list_scenarios, load_scenario, scenario_path



def _preset_values(config) -> dict:
    flat = {}
    for dotted in PRESETS["report"]:
        node = config
        for part in dotted.split("."):
            node = getattr(node, part)
        flat[dotted] = node
    return flat


def test_every_bundled_scenario_names_its_preset_and_the_report_runs_pin_report():
    for name in list_scenarios():
        text = scenario_path(name).read_text(encoding="utf-8")
        assert "preset = " in text, f"scenario {name} must name model.preset (a file without one gets 'physical')"
    for name in report_scenarios() + ["soft-gear"]:
        config = load_scenario(name)
        assert config.model.preset == "report" and _preset_values(config) == PRESETS["report"], name
    assert _preset_values(load_scenario("base-physical")) == PRESETS["physical"]


def test_python_defaults_are_the_report_and_a_toml_file_without_a_preset_is_physical(tmp_path):
    assert default_config().model.preset == "report" and _preset_values(default_config()) == PRESETS["report"]
    assert config_from_dict({"arm": {"EI": 2000.0}}).model.preset == "report"
    mine = tmp_path / "my_arm.toml"
    mine.write_text('name = "mine"\n[arm]\nEI = 2000.0\n[model]\ngravity_on_beam = "lumped"\n', encoding="utf-8")
    config = load_scenario(str(mine))
    assert config.model.preset == "physical"
    expected = {**PRESETS["physical"], "model.gravity_on_beam": "lumped"}  # the file's own value wins
    assert _preset_values(config) == expected
    # the report's model on request, the file's explicit value still winning over that preset
    back = load_scenario(str(mine), ["model.preset=report"])
    assert _preset_values(back) == {**PRESETS["report"], "model.gravity_on_beam": "lumped"}
    # and --set values win over a preset named in the same overrides
    over = load_scenario("base", ["model.preset=physical", "axes.r.end_stop=impact"])
    assert over.axes.r.end_stop == "impact" and over.model.gravity_on_beam == "distributed"


def test_base_with_the_physical_preset_is_the_base_physical_scenario():
    a = load_scenario("base", ["model.preset=physical"]).to_dict()
    b = load_scenario("base-physical").to_dict()
    for d in (a, b):
        for key in ("name", "description", "report"):
            d.pop(key)
    assert a == b


def test_the_auto_stroke_and_its_checks():
    config = load_scenario("base-physical")
    assert config.stroke() == pytest.approx((0.2, 1.9))
    assert config.end_stops_active
    assert not load_scenario("base-physical", ["axes.r=prescribed"]).end_stops_active  # kinematic: no stop acts
    cases = [
        (["axes.r.stroke=[0.5, 1.95]"], r"axes\.r\.stroke = \[0\.5, 1\.95\] is out of range: r_max must be <= arm\.L2 "
                                        r"− arm\.min_overlap = 1\.9"),
        (["axes.r.stroke=[0, 1.5]"], r"axes\.r\.stroke\[0\] = 0 is out of range: must be > 0"),
        (["axes.r.stroke=[1.5, 1.2]"], r"axes\.r\.stroke = \[1\.5, 1\.2\] is out of range: must be \[low, high\] "
                                       r"with low < high"),
        (["axes.r.stroke=[1.2, 1.8]"], r"initial\.r = 1(\.0)? is out of range: must lie within axes\.r\.stroke"),
        (["arm.min_overlap=2.5"], r"arm\.min_overlap = 2\.5 is out of range: must be >= 0 and < arm\.L2 = 2"),
        (["arm.min_overlap=-0.1"], r"arm\.min_overlap = -0\.1 is out of range: must be >= 0"),
        (["axes.r.stop_stiffness=0"], r"axes\.r\.stop_stiffness = 0 is out of range: must be > 0"),
        (["axes.r.restitution=1.2"], r"axes\.r\.restitution = 1\.2 is out of range: must be >= 0 and <= 1"),
        (["axes.r.end_stop=soft"], r"axes\.r\.end_stop = 'soft' is out of range: must be one of 'none', 'elastic', "
                                   r"'impact'"),
        (["model.preset=realistic"], r"model\.preset = 'realistic' is out of range: must be one of 'report', "
                                     r"'physical'"),
        (["axes.theta.end_stop=elastic"], r"unknown parameter 'axes\.theta\.end_stop'"),
    ]
    for overrides, message in cases:
        with pytest.raises(ParameterError, match=message):
            load_scenario("base-physical", overrides)
    # the report's arm may use its whole length when the overlap is zero
    assert load_scenario("base-physical", ["arm.min_overlap=0", "axes.r.stroke=[0.5, 2.0]"]).stroke() == (0.5, 2.0)


def test_cli_run_base_with_the_physical_preset_keeps_r_inside_the_stroke(tmp_path, capsys):
    """``flexarm run`` in this process (``flexarm.cli.main``, the console script's own entry): the same command,
    folder and summary as a subprocess, without a second interpreter importing flexarm and loading the compiled
    kernel again (~10 s of CPU); the exit statuses of a real subprocess are tested in test_bounded_runs.py (2, 3)
    and test_run_folders.py / test_interrupts.py (0, 130)."""
    from flexarm.cli import main

    out = tmp_path / "phys"
    status = main(["run", "base", "--set", "model.preset=physical", "--set", "solver.t_end=1.2", "--out", str(out),
                   "--no-figures"])
    done = capsys.readouterr()
    assert status == 0, done.err
    record = json.loads((out / "run.json").read_text())
    assert record["config"]["model"]["preset"] == "physical" and record["status"] == "completed"
    header, *rows = (out / "timeseries.csv").read_text().splitlines()
    column = header.split(",").index("r")
    r = [float(row.split(",")[column]) for row in rows]
    # the report's run passes L2 = 2 m at 0.85 s; here r reaches the stop (1.9 m) and stays within its
    # elastic give (a few mm at the impact)
    assert max(r) > 1.899 and max(r) < 1.905 and r[-1] == pytest.approx(1.9, abs=1e-3)
    assert not any("exceeded L2" in w for w in record["warnings"])
    # every contact is an event in run.json (time, impact speed; its release: duration, peak stop force) and in
    # the summary, whose validity block comes before the final values
    contacts = [e for e in record["events"] if e["kind"] == "end_stop_contact"]
    releases = [e for e in record["events"] if e["kind"] == "end_stop_release"]
    assert contacts and len(releases) == len(contacts)  # the last one closed at the end if still on
    assert contacts[0]["time"] == pytest.approx(0.72, abs=0.02) and contacts[0]["impact_speed"] > 0.1
    assert all(e["peak_force"] > 0 and e["duration"] > 0 for e in releases)
    v = record["validity"]["end_stops"]
    assert v["kind"] == "elastic" and v["stroke"] == pytest.approx([0.2, 1.9])
    lines = done.out.splitlines()
    final = next(i for i, line in enumerate(lines) if line.startswith("final values"))
    assert any(line.startswith("  end stops (elastic) at [0.2, 1.9] m") for line in lines[:final])
    assert any("peak force" in line for line in lines[:final])
    # the stops' force and their contact events run in the compiled loop (the kernel's force elements and events)
    assert record["solver"]["backend"] == "compiled" and not record["solver"].get("fallback_reason")


def test_cli_bad_stroke_is_exit_2_with_the_parameter_named(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # in this process (flexarm.cli.main, the console script's entry)
    done = run_in_process(["run", "base", "--set", "axes.r.end_stop=elastic", "--set", "axes.r.stroke=[0.1, 2.5]"])
    assert done.returncode == 2
    assert "axes.r.stroke = [0.1, 2.5] is out of range" in done.stderr and "Traceback" not in done.stderr


def test_the_peak_end_stop_force_is_one_number_the_true_peak():
    """The base-physical comparison table (Table S3 of the reproduce report) and the run summary quote one peak
    end-stop force, the contacts' largest, located by the force-peak events: at least the largest force on the
    output samples (which straddle a 10 ms contact and miss the peak), within the few per cent they miss."""
    from flexarm.analysis.physical import compare_base_runs
    from flexarm.validity.record import validity_lines
    from flexarm.runner import run

    from flexarm.reporting.study import REPRODUCE_OUTPUT_STEP

    configs = [load_scenario(name, ["solver.t_end=1.2", f"solver.output_step={REPRODUCE_OUTPUT_STEP!r}"])
               for name in ("base", "base-physical")]
    base, physical = (run(c) for c in configs)
    rows = {row["quantity"]: row for row in compare_base_runs(base, physical, *configs)}
    table = next(v for k, v in rows.items() if k.startswith("peak end-stop force"))["physical"]
    stops = physical.metadata["validity"]["end_stops"]
    releases = [e for e in physical.events if e["kind"] == "end_stop_release"]
    assert table == stops["peak_force"] == max(e["peak_force"] for e in releases)
    summary = "\n".join(validity_lines(physical))
    assert f"largest force {table:.4g} N" in summary and f"peak force {table:.4g} N" in summary
    # the elastic stop's force k·δ + c·δ̇ (compressed, never pulling) on the reproduce report's samples (what
    # the table showed before: 225.6 N against the summary's 233.3 N): below the located peak
    k, c = configs[1].axes.r.stop_stiffness, configs[1].axes.r.stop_damping
    depth = physical["r"] - configs[1].stroke()[1]
    sampled = np.where(depth > 0, np.maximum(k * depth + c * physical["r_dot"], 0.0), 0.0).max()
    assert 0 < sampled <= table * (1 + 1e-9) and table < 1.1 * sampled
