"""Ctrl-C: one line, exit 130, no half-written file, for every command; reproduce says that it resumes."""

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import flexarm
from flexarm.cli import main
from flexarm.commands import command_modules

SRC = str(Path(flexarm.__file__).parents[1])
ENV = {**os.environ, "PYTHONPATH": SRC}


@pytest.mark.parametrize("mod", command_modules(), ids=lambda m: getattr(m, "GROUP", "") + m.NAME)
def test_every_command_turns_ctrl_c_into_one_line_and_130(mod, monkeypatch, capsys, tmp_path):
    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(mod, "execute", interrupted)
    argv = ([mod.GROUP] if getattr(mod, "GROUP", None) else []) + [mod.NAME]
    parser = argparse.ArgumentParser()
    mod.add_arguments(parser)
    for action in parser._actions:  # a value for each required positional argument
        if not action.option_strings and action.nargs not in ("?", "*"):
            argv.append(str(tmp_path / "x") if action.dest in ("name",) else
                        str(tmp_path) if action.dest in ("run", "runs", "run_dirs") else "base")
    assert main(argv) == 130
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("flexarm: interrupted"), err


def interrupt_after(cmd, ready, cwd, timeout=240):
    """Start ``cmd``, send SIGINT once ``ready()`` is true, return (exit status, stderr)."""
    proc = subprocess.Popen(cmd, env=ENV, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + timeout
    while not ready():
        assert proc.poll() is None, proc.communicate()
        assert time.time() < deadline
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, err


def test_ctrl_c_during_a_run_keeps_the_previous_run(tmp_path):
    out = tmp_path / "D"
    assert main(["run", "rigid", "--out", str(out), "--set", "solver.t_end=0.5", "--no-figures"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    lock = tmp_path / ".D.lock"
    lock.unlink()
    code, err = interrupt_after([sys.executable, "-m", "flexarm", "run", "base", "--out", str(out),
                                 "--set", "solver.backend=reference"], lambda: lock.exists(), tmp_path)
    assert code == 130 and "Traceback" not in err
    assert err.strip().splitlines()[-1] == f"flexarm: interrupted; no run was written; {out} is as it was"
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == [".D.lock", "D"]  # no half-written stage left


def test_ctrl_c_during_reproduce_says_it_resumes_and_it_does(tmp_path):
    study = tmp_path / "study"
    code, err = interrupt_after(
        [sys.executable, "-m", "flexarm", "reproduce", "--out", str(study), "--only", "rigid", "base",
         "--t-end", "0.5", "--quiet"],
        lambda: (study / "base" / "run.json").exists(), tmp_path)
    assert code == 130 and "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"flexarm: interrupted; the finished runs and analyses are kept in {study}")
    assert "run the same command again to resume" in last
    assert not list(study.rglob("*.tmp")) and not list(study.glob(".*.stage-*"))
    from flexarm.reporting.reproduce import reproduce

    import io

    log = io.StringIO()
    summary = reproduce(study, only=["rigid", "base"], t_end=0.5, stream=log, show_progress=False,
                        providers=[])
    assert all(run.reused for run in summary.study.runs.values()), log.getvalue()


@pytest.mark.parametrize("command", [["validate", "--quick"], ["analyze", "stability", "--points", "3"]])
def test_ctrl_c_during_an_analysis(tmp_path, command):
    out = tmp_path / "o"
    start = time.time()
    code, err = interrupt_after([sys.executable, "-m", "flexarm", *command, "--out", str(out)],
                                lambda: time.time() - start > 4, tmp_path)
    assert code == 130 and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("flexarm: interrupted")
    assert not list(tmp_path.rglob("*.tmp"))
