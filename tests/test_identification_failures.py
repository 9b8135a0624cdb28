"""A fit that cannot go on ends with exit 3 and one line saying why; Ctrl-C with exit 130 and one line; neither
leaves a file behind (the output folder is written whole at the end or not at all), nor a worker or a
temporary folder."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

import flexarm
from flexarm.cli import main
from identification_ringdown import HELD, record_ringdown, ringdown_spec

HOLD = HELD + ["initial.q1=[0.001, 0.0]", "arm.damping_ratio=0.01"]


def _spec(extra_set=(), seconds: float = 1.0) -> str:
    return ringdown_spec('"arm.EI" = { bounds = [500.0, 2000.0], start = 1100.0 }\n'
                         '"arm.damping_ratio" = { bounds = [0.0, 0.1], start = 0.012 }',
                         'strain_V = { column = "strain_V", unit = "1", noise = 1e-6 }', HOLD + list(extra_set),
                         extra=f"window = [0.0, {seconds}]")


@pytest.fixture(scope="module")
def tap(tmp_path_factory):
    folder = tmp_path_factory.mktemp("failures")
    record_ringdown(folder, HOLD, {"strain_V": {"noise": 1e-6}}, seed=5, t_end=20.0)
    return folder


def _work_folders(root=None) -> set:
    """identify's temporary folders under ``root`` (default: the temporary folder).  The tests give identify a
    temporary folder of its own: other tests' fits (other workers of the suite) come and go in the shared one."""
    return set(Path(root or tempfile.gettempdir()).glob("flexarm-identify-*"))


def test_a_run_that_fails_stops_the_fit_with_exit_3_and_writes_nothing(tap, capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    # a run that leaves the model's validity at once: every deflection counts as diverged
    (tap / "diverges.toml").write_text(_spec(["solver.max_relative_deflection=1e-9",
                                              "solver.diverged_relative_deflection=1e-9"]), encoding="utf-8")
    before = _work_folders()
    out = tap / "out_diverges"
    assert main(["identify", str(tap / "diverges.toml"), "--out", str(out), "--quiet", "--jacobian", "serial"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("flexarm: error: the fit stopped:") and "diverged" in err[0], err
    assert "nothing was written" in err[0]
    assert not out.exists() and _work_folders() == before


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="POSIX signals")
def test_ctrl_c_ends_the_fit_with_exit_130_one_line_and_nothing_half_written(tap):
    # a 20 s record fitted on two local workers: long enough to be interrupted in the middle
    (tap / "long.toml").write_text(_spec(seconds=20.0), encoding="utf-8")
    out = tap / "out_interrupted"
    src = str(Path(flexarm.__file__).resolve().parents[1])
    private = tap / "tmp_interrupted"
    private.mkdir()
    env = {**os.environ, "PYTHONPATH": src + os.pathsep + os.environ.get("PYTHONPATH", ""), "TMPDIR": str(private)}
    before = _work_folders(private)
    proc = subprocess.Popen([sys.executable, "-m", "flexarm", "identify", str(tap / "long.toml"), "--out", str(out),
                             "--jacobian", "parallel", "--jobs", "2"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env, text=True)
    try:
        deadline = time.monotonic() + 120
        seen = ""
        while "iteration 1:" not in seen and time.monotonic() < deadline:  # a Jacobian done: the workers run
            line = proc.stderr.readline()
            if not line:
                break
            seen += line
        assert "iteration 1:" in seen, seen
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    # 130, or -SIGINT: CPython re-raises SIGINT at exit after a KeyboardInterrupt passed through it, once flexarm
    # had printed its line and returned 130 (tests/test_interrupts.py)
    assert proc.returncode in (130, -signal.SIGINT), err
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert lines[-1].startswith("flexarm: interrupted; nothing was written"), err
    assert "Traceback" not in err
    assert not out.exists()
    time.sleep(0.5)
    assert _work_folders(private) == before == set()


def test_a_ctrl_c_right_after_the_work_folder_is_made_removes_it(tap, monkeypatch, tmp_path, capsys):
    # SIGINT landed between tempfile.mkdtemp and the try that removes the folder: it stayed in /tmp
    (tap / "short.toml").write_text(_spec(), encoding="utf-8")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    real = tempfile.mkdtemp

    def mkdtemp_then_ctrl_c(*args, **kwargs):
        made = real(*args, **kwargs)
        if Path(made).name.startswith("flexarm-identify-"):
            signal.raise_signal(signal.SIGINT)
        return made

    monkeypatch.setattr(tempfile, "mkdtemp", mkdtemp_then_ctrl_c)
    out = tap / "out_short"
    assert main(["identify", str(tap / "short.toml"), "--out", str(out), "--quiet", "--jacobian", "serial"]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("flexarm: interrupted")
    assert not out.exists() and _work_folders(tmp_path) == set()
