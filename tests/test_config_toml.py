"""Config as a file users own: config --toml prints a complete TOML that run reads back into the same run."""

import json
import re
import sys

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.parameters import PARAMETER_DOCS
from flexarm.parameters.toml_file import DERIVED
from flexarm.results import SimulationResult

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

# what the figures are is checked here, not their pixels or size (tests/conftest.py: coarse_figures)
pytestmark = pytest.mark.usefixtures("coarse_figures")


@pytest.mark.parametrize(("scenario", "overrides"), [
    ("base", ["arm.g=0", "arm.EI=17.04", "solver.t_end=1"]),
    ("fast", ["servo.ki_rule=breakaway", "solver.t_end=0.5", "axes.phi.drive=prescribed",
              'axes.phi.motion={profile = "spinup", final_rate = 2.0, duration = 0.3}']),
    ("two-mass", ["solver.t_end=1"]),
])
def test_config_toml_round_trip_reproduces_the_run(tmp_path, capsys, scenario, overrides):
    args = sum((["--set", o] for o in overrides), [])
    assert main(["config", scenario, *args, "--toml"]) == 0
    text = capsys.readouterr().out
    data = tomllib.loads(text)
    # complete: every documented parameter is in the file, each line commented with its range
    flat = set()

    def walk(tree, prefix=""):
        for k, v in tree.items():
            if isinstance(v, dict) and not (prefix + k).endswith(".motion"):
                walk(v, prefix + k + ".")
            else:
                flat.add(prefix + k)
    walk(data)
    # every setting; a derived parameter (m2 = rho·A2·L2) is a comment with its value, so editing one length
    # or the density is not "inconsistent" with it
    derived = {f"{section}.{key}" for section, key in DERIVED}
    expected = {k for k in PARAMETER_DOCS if not k.endswith(".motion")} - derived
    assert expected <= flat and not derived & flat
    if scenario != "two-mass":
        assert re.search(r"^# m2 = 0\.936622 +# \[kg\] .*derived: rho·A2·L2", text, re.MULTILINE)
    assert "# [N·m²] flexural rigidity of beam 2; > 0" in text
    path = tmp_path / "mine.toml"
    path.write_text(text, encoding="utf-8")
    assert main(["run", scenario, *args, "--no-figures", "--out", str(tmp_path / "a")]) in (0, 3)
    assert main(["run", str(path), "--no-figures", "--out", str(tmp_path / "b")]) in (0, 3)
    a, b = (json.loads((tmp_path / d / "run.json").read_text()) for d in ("a", "b"))
    assert a["config"] == b["config"]
    ra, rb = SimulationResult.load(tmp_path / "a"), SimulationResult.load(tmp_path / "b")
    assert ra.columns == rb.columns
    for c in ra.columns:
        np.testing.assert_array_equal(ra[c], rb[c])


def test_config_resolves_the_breakaway_gains(capsys):
    from flexarm.controllers import breakaway_integral_gain
    from flexarm.scenarios import load_scenario

    assert main(["config", "base", "--set", "servo.ki_rule=breakaway"]) == 0
    data = json.loads(capsys.readouterr().out)
    arm = load_scenario("base").arm
    alpha = arm.pivot_inertia(1.0)
    gains = data["resolved"]["servo_gains"]
    assert gains["theta"]["ki"] == pytest.approx(breakaway_integral_gain(4.0, 1.0, alpha), rel=1e-12)
    assert gains["theta"]["ki"] == pytest.approx(4 * alpha * 4.0**3 / 27, rel=1e-12)  # ζ = 1: 4 m ω³/27
    assert gains["r"]["kp"] == pytest.approx((arm.m2 + arm.mp) * 16.0)
    assert data["resolved"]["integral_gains_from"] == "breakaway" and data["config"]["servo"]["ki_r"] == 8.8
    # each gain with its SI unit (a force on r, a torque on θ and φ), as flexarm design prints them
    units = data["resolved"]["servo_gain_units"]
    assert units["r"] == {"nominal_inertia": "kg", "kp": "N/m", "kd": "N·s/m", "ki": "N/(m·s)"}
    assert units["theta"] == units["phi"] == {"nominal_inertia": "kg·m²", "kp": "N·m/rad", "kd": "N·m·s/rad",
                                              "ki": "N·m/(rad·s)"}
    assert set(data["resolved"]["arm_units"]) == set(data["resolved"]["arm"])
    assert main(["config", "base", "--set", "servo.ki_rule=breakaway", "--toml"]) == 0
    text = capsys.readouterr().out
    assert f"NOT USED: ki_rule = 'breakaway' gives {gains['theta']['ki']:.6g}" in text


def test_init_writes_ones_own_arm_and_never_overwrites(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["init", "my_arm", "--set", "arm.mp=0.2"]) == 0
    text = (tmp_path / "my_arm.toml").read_text()
    data = tomllib.loads(text)
    assert data["name"] == "my_arm" and data["arm"]["mp"] == 0.2 and data["report"]["fig_r"] == 0
    assert data["model"]["preset"] == "physical"  # one's own arm starts from the physical model (the physical preset)
    assert "flexarm run my_arm.toml" in capsys.readouterr().err
    assert main(["init", "my_arm"]) == 2
    assert "exists already" in capsys.readouterr().err
    assert (tmp_path / "my_arm.toml").read_text() == text
    assert main(["run", "my_arm.toml", "--no-figures", "--set", "solver.t_end=0.2"]) == 0
    assert (tmp_path / "results" / "my_arm+t_end=0.2" / "run.json").exists()
    assert main(["init", ".hidden"]) == 2 and "is invalid" in capsys.readouterr().err


def _record(folder):
    return json.loads((folder / "run.json").read_text())


def test_init_starter_arm_runs_clear_of_its_end_stops(tmp_path, capsys, monkeypatch):
    """The starter arm (no --from) is a sensible arm: its r goal lies inside the stroke of its end stops, so
    its run touches no stop and ends with a clean status (base-physical's r = 2 m = L2 hits the upper stop
    five times, with the r integrator winding up)."""
    monkeypatch.chdir(tmp_path)
    assert main(["init", "my_arm"]) == 0
    assert "warning" not in capsys.readouterr().err
    data = tomllib.loads((tmp_path / "my_arm.toml").read_text())
    assert data["model"]["preset"] == "physical" and data["axes"]["r"]["end_stop"] == "elastic"
    # the step transient (base-physical's first contact is at 0.72 s) is over well within 3 s
    assert main(["run", "my_arm.toml", "--no-figures", "--set", "solver.t_end=3", "--out", "out"]) == 0
    record = _record(tmp_path / "out")
    stops = record["validity"]["end_stops"]
    assert stops["contacts"] == stops["releases"] == stops["impacts"] == []
    assert record["status"] == "completed" and record["warnings"] == []
    assert not [e for e in record["events"] if e["kind"].startswith("end_stop")]
    r = SimulationResult.load(tmp_path / "out")["r"]
    lo, hi = stops["stroke"]
    assert lo < r.min() and r.max() < hi and abs(r[-1] - data["reference"]["r"]) < 0.1  # on its way in
    # starting from base-physical itself says that its goal lies beyond the stroke
    assert main(["init", "bp", "--from", "base-physical"]) == 0
    assert "reference.r = 2 m lies outside the stroke [0.2, 1.9] m" in capsys.readouterr().err


def test_init_file_lets_one_change_one_length(tmp_path, capsys, monkeypatch):
    """Editing L2 in the written file is all it takes: the beam's mass follows (m2 = rho·A2·L2), the file
    does not also pin m2."""
    monkeypatch.chdir(tmp_path)
    assert main(["init", "my_arm"]) == 0
    text = (tmp_path / "my_arm.toml").read_text()
    edited, count = re.subn(r"^L2 = 2\.0 ", "L2 = 2.5 ", text, flags=re.MULTILINE)
    assert count == 1
    (tmp_path / "long.toml").write_text(edited)
    capsys.readouterr()
    assert main(["config", "long.toml"]) == 0
    arm = json.loads(capsys.readouterr().out)["config"]["arm"]
    assert arm["L2"] == 2.5 and arm["m2"] == pytest.approx(arm["rho"] * arm["A2"] * 2.5, rel=1e-14)
    assert main(["run", "long.toml", "--no-figures", "--set", "solver.t_end=0.2", "--out", "long"]) == 0
    assert _record(tmp_path / "long")["config"]["arm"]["L2"] == 2.5
    # and so is changing the density, or the area
    for line, new in ((r"^rho = 2707\.0 ", "rho = 7850.0 "), (r"^A2 = 0\.000173 ", "A2 = 0.0002 ")):
        (tmp_path / "other.toml").write_text(re.sub(line, new, text, flags=re.MULTILINE))
        assert main(["config", "other.toml"]) == 0, line
        capsys.readouterr()


#: A decimal number with 16 or more significant digits: a float's rounding artefact (0.9366220000000001).
_ARTEFACT = re.compile(r"(?<![\w.])\d*\.\d*[1-9]\d*(?:e-?\d+)?")


def _artefacts(text):
    out = []
    for m in _ARTEFACT.finditer(text):
        digits = m.group(0).split("e")[0].replace(".", "").lstrip("0")
        if len(digits) > 15:
            out.append(m.group(0))
    return out


@pytest.mark.parametrize("scenario", ["base", "fast", "base-physical"])
def test_init_and_config_print_no_float_artefacts(tmp_path, capsys, monkeypatch, scenario):
    monkeypatch.chdir(tmp_path)
    assert main(["config", scenario]) == 0
    out = capsys.readouterr().out
    assert "0.936622" in out and _artefacts(out) == []
    assert main(["config", scenario, "--toml"]) == 0
    assert _artefacts(capsys.readouterr().out) == []
    assert main(["init", "mine", "--from", scenario]) == 0
    assert _artefacts((tmp_path / "mine.toml").read_text()) == []


def test_list_shows_where_each_scenario_file_is(capsys):
    from flexarm.scenarios import list_scenarios

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in list_scenarios():
        assert f"scenarios/{name}.toml" in out
    assert main(["list", "--paths"]) == 0
    paths = capsys.readouterr().out.split()
    assert len(paths) == len(list_scenarios()) and all(p.endswith(".toml") for p in paths)
    from pathlib import Path

    assert all(Path(p).is_file() for p in paths)


def test_runs_with_overrides_say_what_they_are(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "base", "--no-figures", "--set", "solver.t_end=0.5"]) == 0  # results/base+t_end=0.5
    assert main(["run", "base", "--set", "arm.g=0", "--set", "arm.EI=17.04", "--set", "solver.t_end=0.5",
                 "--set", "modes.n=3"]) == 0
    captured = capsys.readouterr()
    out = tmp_path / "results" / "base+g=0+EI=17.04+t_end=0.5+n=3"
    record = json.loads((out / "run.json").read_text())
    assert record["config"]["name"] == out.name
    assert record["scenario"]["source"] == "base"
    assert record["scenario"]["overrides"] == ["arm.g=0", "arm.EI=17.04", "solver.t_end=0.5", "modes.n=3"]
    assert record["scenario"]["changes"]["arm.EI"] == {"scenario": 1121.9, "used": 17.04}
    assert record["config"]["report"]["caption"] == "base run with g = 0, EI = 17.04, t_end = 0.5, n = 3"
    assert not list(out.glob("fig*.png")) and (out / "q13.png").exists()  # no report numbers; n = 3 plotted
    assert "changed: g = 0, EI = 17.04, t_end = 0.5, n = 3" in captured.err  # the banner is not stale
    assert "changed from the scenario: arm.g = 0 (was 9.81), arm.EI = 17.04 (was 1121.9)" in captured.out
    assert not (tmp_path / "results" / "base").exists()  # the unmodified run's folder is not touched
    versions = record["versions"]
    assert versions["numba"] and versions["llvmlite"]


@pytest.mark.parametrize("typed", ["", "   "])
def test_init_names_an_empty_name_as_typed(tmp_path, monkeypatch, capsys, typed):
    """flexarm init "" said "name '.toml' is invalid": a name the user never typed."""
    monkeypatch.chdir(tmp_path)
    assert main(["init", typed]) == 2
    err = capsys.readouterr().err
    assert f"name {typed!r} is invalid" in err and "'.toml'" not in err, err
    assert list(tmp_path.iterdir()) == []
