"""The command line as a careless or hostile user drives it: a parameter given twice, an empty option, a value
that cannot work, an output folder of another command, a read-only package, a cache shared with other checkouts.

Each error is one line naming the parameter, its value and what is allowed, exit status 2, no traceback; each
case is cheap (refused before any simulation, or a library call without a run).
"""

from __future__ import annotations

import pytest

from flexarm.cli import main


def one_line_error(capsys, code, *needles) -> str:
    """The single ``flexarm: error:`` line of a command that exited with status 2, holding every needle."""
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.startswith("flexarm: error:")]
    assert len(lines) == 1, err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


# --------------------------------------------------------------------------- a parameter given twice

@pytest.mark.parametrize("command", [
    ["config", "base"], ["run", "base", "--no-figures"], ["analyze", "frequencies", "base"],
    ["sweep", "base", "--grid", "arm.EI=500,1000", "--dry-run"], ["design", "fast"], ["init", "my_arm"],
])
def test_a_parameter_set_twice_to_different_values_is_refused_naming_both(tmp_path, capsys, monkeypatch, command):
    """``--set g=0 --set arm.g=1``: the last used to win silently; now one line names the parameter and both
    values, before any work, in every command that takes --set."""
    monkeypatch.chdir(tmp_path)
    code = main(command + ["--set", "g=0", "--set", "arm.g=1"])
    one_line_error(capsys, code, "--set arm.g is given twice with different values", "g=0", "arm.g=1")
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_the_same_value_twice_and_a_drive_given_both_ways(capsys):
    """The same value twice (0 and 0.0 are one value) passes; ``axes.phi=free`` is ``axes.phi.drive=free``."""
    assert main(["config", "base", "--set", "g=0", "--set", "arm.g=0.0"]) == 0
    capsys.readouterr()
    one_line_error(capsys, main(["config", "base", "--set", "axes.phi=free", "--set", "axes.phi.drive=prescribed"]),
                   "axes.phi.drive is given twice")


def test_a_sampled_parameter_given_twice_is_refused(capsys):
    """Two ``--sample`` of one parameter: the second replaced the first silently."""
    code = main(["sweep", "base", "--sample", "arm.EI=uniform:500:600", "--sample", "arm.EI=uniform:1:2", "--dry-run"])
    one_line_error(capsys, code, "--sample arm.EI=… is invalid: arm.EI is already swept by --sample")


# --------------------------------------------------------------------------- plan: an option given empty

@pytest.mark.parametrize("option, needle", [
    (["--to", ""], "--to '' is empty"), (["--to", ","], "--to ',' is empty"),
    (["--limit", ""], "--limit '' is empty"), (["--rate-limit", " "], "--rate-limit ' ' is empty"),
    (["--velocity-limit", ""], "--velocity-limit '' is empty"), (["--bound", ","], "--bound ',' is empty"),
])
def test_an_empty_plan_option_is_refused_not_taken_as_not_given(tmp_path, capsys, option, needle):
    """``--to ""`` planned to the scenario's reference without a word (an empty text was "not given"); it is
    refused before the planner is imported (CasADi may be missing), and nothing is written."""
    out = tmp_path / "plan"
    one_line_error(capsys, main(["plan", "fast", *option, "--out", str(out)]), needle)
    assert not out.exists()
