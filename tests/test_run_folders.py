"""A run folder never mixes two runs: it is written whole, swapped in, and locked.

- the deterministic reproducer: a second run into a folder that fails while writing leaves the first
  run intact, and one that succeeds leaves nothing of the first (not even its differently named figures);
- kill -9 at random moments of a run writing into a reused folder: the folder is always one complete run;
- two runs started into one folder: the second is refused while the first writes.
"""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import flexarm
from flexarm import fileio
from flexarm.cli import main

SRC = str(Path(flexarm.__file__).parents[1])
ENV = {**os.environ, "PYTHONPATH": SRC}


def assert_one_complete_run(folder: Path) -> dict:
    """The folder holds exactly one run: run.json's sample count is the CSV's, every listed file exists and
    nothing else is there; no temporary folders are left beside it after the next writer cleaned up."""
    record = json.loads((folder / "run.json").read_text())
    with open(folder / record["files"]["timeseries"], newline="") as fh:
        rows = sum(1 for _ in csv.reader(fh)) - 1
    assert rows == record["samples"]
    listed = {"run.json", record["files"]["timeseries"], *record["files"]["figures"]}
    assert {p.name for p in folder.iterdir()} == listed
    return record


def test_a_write_that_fails_leaves_the_previous_run(tmp_path, monkeypatch):
    out = tmp_path / "D"
    assert main(["run", "rigid", "--out", str(out), "--set", "solver.t_end=2"]) == 0
    first = assert_one_complete_run(out)
    assert first["samples"] == 41

    from flexarm.presentation import figures

    def broken(*args, **kwargs):
        raise RuntimeError("disk full while drawing")

    monkeypatch.setattr(figures, "overview_figure", broken)
    with pytest.raises(RuntimeError):
        main(["run", "rigid", "--out", str(out)])
    again = assert_one_complete_run(out)
    assert again == first  # the 41-sample run, untouched: no 201-row CSV under a 41-sample run.json
    assert (out / "overview.png").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".D.stage")] == []


def test_a_new_run_replaces_the_whole_folder(tmp_path):
    out = tmp_path / "D"
    assert main(["run", "base", "--out", str(out), "--set", "solver.t_end=2"]) == 0
    assert (out / "fig12_r.png").exists() is False  # a changed run has no report numbers
    assert main(["run", "base", "--out", str(out), "--set", "solver.t_end=1", "--no-figures"]) == 0
    record = assert_one_complete_run(out)
    assert record["samples"] == 21 and record["files"]["figures"] == [] and not list(out.glob("*.png"))


def test_the_fallback_without_an_atomic_exchange_also_replaces_whole(tmp_path, monkeypatch):
    monkeypatch.setattr(fileio, "_exchange", lambda a, b: False)
    out = tmp_path / "D"
    assert main(["run", "rigid", "--out", str(out), "--set", "solver.t_end=0.5", "--no-figures"]) == 0
    assert main(["run", "rigid", "--out", str(out), "--set", "solver.t_end=0.3", "--no-figures"]) == 0
    assert assert_one_complete_run(out)["samples"] == 7
    assert sorted(p.name for p in tmp_path.iterdir()) == ["D"]


def test_kill_9_while_writing_into_a_reused_folder_never_mixes_two_runs(tmp_path):
    out = tmp_path / "D"
    # the old run: 2 s at 0.01 s; the new one: 10 s at 0.001 s (10001 samples, 8 figures: a second of writing)
    assert main(["run", "base", "--out", str(out), "--no-figures", "--set", "solver.t_end=2",
                 "--set", "solver.output_step=0.01"]) == 0
    old = assert_one_complete_run(out)
    cmd = [sys.executable, "-m", "flexarm", "run", "base", "--out", str(out), "--quiet",
           "--set", "solver.output_step=0.001"]
    start = time.perf_counter()
    full = subprocess.run(cmd, env=ENV, capture_output=True, timeout=300)
    duration = time.perf_counter() - start
    assert full.returncode == 0
    new = assert_one_complete_run(out)
    outcomes = set()
    # (None: the moment the new run holds the folder's lock, which is before its swap whatever the machine's speed;
    # the fractions of the full run's duration land in its run or its writing, or after the swap on a fast moment)
    for frac in (None, 0.45, 0.85, 0.97):
        # back to the old run, then kill the new one at a moment of its run or its writing
        assert main(["run", "base", "--out", str(out), "--no-figures", "--set", "solver.t_end=2",
                     "--set", "solver.output_step=0.01"]) == 0
        proc = subprocess.Popen(cmd, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if frac is None:
            deadline = time.time() + 120
            while fileio.lock_holder(out) != proc.pid:
                assert time.time() < deadline and proc.poll() is None
                time.sleep(0.01)
        else:
            time.sleep(frac * duration)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
        record = assert_one_complete_run(out)  # whatever the moment: one complete run
        assert record["samples"] in (old["samples"], new["samples"])
        outcomes.add(record["samples"])
    assert old["samples"] in outcomes  # the kill under the lock came before the swap
    # the next writer removes what a killed one left beside the folder
    assert main(["run", "rigid", "--out", str(out), "--no-figures", "--set", "solver.t_end=0.1"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["D"]


def test_a_second_run_into_a_folder_being_written_is_refused(tmp_path):
    out = tmp_path / "D"
    # The first run is held (SIGSTOP) from the moment it holds the folder's lock until the second has been refused,
    # then let go (SIGCONT): the second meets the lock however long it takes to start on a loaded machine, and the
    # first run needs to last only until the poll below sees its lock (the reference path over 0.5 s: ~1 s of CPU
    # after it takes the lock, which it does before simulating; it ran over 2 s, ~4 s of CPU, to outlast the
    # second's start).
    first = subprocess.Popen([sys.executable, "-m", "flexarm", "run", "base", "--out", str(out), "--quiet",
                              "--no-figures", "--set", "solver.backend=reference", "--set", "solver.t_end=0.5"],
                             env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while fileio.lock_holder(out) != first.pid:
        assert time.time() < deadline and first.poll() is None
        time.sleep(0.01)
    first.send_signal(signal.SIGSTOP)
    try:
        assert first.poll() is None  # held while it holds the lock
        second = subprocess.run([sys.executable, "-m", "flexarm", "run", "rigid", "--out", str(out), "--no-figures"],
                                env=ENV, capture_output=True, text=True, timeout=120)
    finally:
        first.send_signal(signal.SIGCONT)
    assert second.returncode == 2
    assert f"being written by another flexarm process (pid {first.pid})" in second.stderr
    assert "wait for it to finish or choose another --out" in second.stderr  # the option the user gave
    assert "Traceback" not in second.stderr
    assert first.wait(timeout=300) == 0
    record = assert_one_complete_run(out)
    assert record["config"]["solver"]["backend"] == "reference"  # the first run's, alone
