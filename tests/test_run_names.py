"""The default folder of a run, results/<name>, follows one rule a user can predict: the scenario's
name, then every --set override as written (the parameter in its short spelling), in the order given; a
digest of the overrides only when that name would be too long or hold characters a folder may not, and then
the run says so.  The default folder of another scenario's run is never replaced."""

import json
import shutil

import pytest

from flexarm.cli import main
from flexarm.scenarios import load_variant


@pytest.mark.parametrize("overrides, name", [
    ([], "base"),
    (["solver.output_step=0.005"], "base+output_step=0.005"),  # a sampling change still names the run
    (["model.preset=physical"], "base+preset=physical"),  # a preset is one override, named like any other
    (["arm.g=0", "EI=17.04"], "base+g=0+EI=17.04"),
    (["g=0", "arm.EI=17.04"], "base+g=0+EI=17.04"),  # a parameter is spelled the same however it was given
    (["EI=17.04", "g=0"], "base+EI=17.04+g=0"),  # in the order given
    (["arm.g=9.81"], "base+g=9.81"),  # the scenario's own value: still a different command, a different folder
    (["description=a note"], "base+description=a note"),
    (["name=mine", "g=0"], "mine"),  # a name given is the name
])
def test_every_override_names_the_run(overrides, name):
    variant = load_variant("base", overrides)
    assert variant.config.name == name
    assert variant.name_note == ""  # no digest, nothing to explain


def test_a_digest_only_past_the_length_or_for_characters_a_folder_may_not_hold_and_then_said():
    long = load_variant("base", ["servo.omega_r=10", "servo.omega_theta=10", "servo.omega_phi=10",
                                 "servo.zeta_r=0.9", "servo.zeta_theta=0.9"])
    assert long.config.name.startswith("base+") and len(long.config.name) == len("base+") + 8
    assert "would be 69 characters, more than 64" in long.name_note
    assert "'base+omega_r=10+omega_theta=10+omega_phi=10+zeta_r=0.9+zeta_theta=0.9'" in long.name_note
    listed = load_variant("base", ["initial.q1=[0.001, 0]"])
    assert "would hold characters a folder name may not" in listed.name_note
    assert load_variant("base", ["initial.q1=[0.001, 0]"]).config.name == listed.config.name  # reproducible


def test_the_run_writes_where_the_rule_says_and_says_a_digest(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    quick = ["--set", "solver.t_end=0.1", "--no-figures", "--quiet"]
    assert main(["run", "rigid", *quick]) == 0
    assert main(["run", "rigid", *quick, "--set", "solver.output_step=0.05"]) == 0
    assert sorted(p.name for p in (tmp_path / "results").iterdir()) == ["rigid+t_end=0.1",
                                                                       "rigid+t_end=0.1+output_step=0.05"]
    capsys.readouterr()
    assert main(["run", "rigid", *quick, "--set", "initial.q1=[]"]) == 0
    err = capsys.readouterr().err
    assert "(the digest of its overrides: 'rigid+t_end=0.1+q1=[]' would hold characters" in err


def test_a_toml_of_the_same_name_does_not_replace_the_scenarios_run(tmp_path, monkeypatch, capsys):
    """`flexarm config base --toml > b.toml && flexarm run b.toml`, or a copy of a TOML file with the same name."""
    monkeypatch.chdir(tmp_path)
    quick = ["--no-figures", "--quiet"]
    assert main(["run", "rigid", "--set", "solver.t_end=0.1", *quick]) == 0
    folder = tmp_path / "results" / "rigid+t_end=0.1"
    before = (folder / "run.json").read_bytes()
    capsys.readouterr()
    assert main(["config", "rigid", "--set", "solver.t_end=0.1", "--toml"]) == 0
    (tmp_path / "b.toml").write_text(capsys.readouterr().out)
    assert main(["run", "b.toml", *quick]) == 2
    err = capsys.readouterr().err
    assert f"results/rigid+t_end=0.1 holds the run of scenario 'rigid', not of 'b.toml'" in err
    assert "give --out" in err
    assert (folder / "run.json").read_bytes() == before
    assert main(["run", "b.toml", *quick, "--out", str(tmp_path / "mine")]) == 0  # --out chooses
    # the same file again replaces its own run; a copy of it is another file
    text = (tmp_path / "b.toml").read_text().replace('name = "rigid+t_end=0.1"', 'name = "bee"')
    (tmp_path / "b.toml").write_text(text)
    assert main(["run", "b.toml", *quick]) == 0 and main(["run", "b.toml", *quick]) == 0
    record = json.loads((tmp_path / "results" / "bee" / "run.json").read_text())
    assert record["scenario"]["file"] == str(tmp_path / "b.toml")
    shutil.copy(tmp_path / "b.toml", tmp_path / "c.toml")
    assert main(["run", "c.toml", *quick]) == 2
    assert "holds the run of scenario file" in capsys.readouterr().err
