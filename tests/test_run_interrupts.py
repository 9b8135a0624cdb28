"""A run gives control back often enough in wall time that a sweep's per-run time limit (raised
from the progress callback) and Ctrl-C stop it within about a second, even when simulated time stalls.

The bounds asserted are looser than a second: the machine running the suite is shared and noisy; what they
rule out is a run that ignores the interrupt for tens of seconds (as the compiled path once did).
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import flexarm
from flexarm.runner import run
from flexarm.scenarios import load_scenario

SRC = str(Path(flexarm.__file__).parents[1])
#: A run whose simulated time crawls (the arm approaching the vertical with a free azimuth) with every stop
#: criterion switched off, so that only the interrupt can end it.
STALLING = ("base-g0", ["servo.ki_theta=3365", "solver.t_end=0.5", "solver.max_condition=inf",
                        "solver.min_step_ratio=0", "solver.max_wall_time=inf"])
BACKENDS = ["reference"]


class _Deadline(Exception):
    pass


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_progress_callback_stops_a_stalled_run_within_a_second(backend):
    """What ``flexarm sweep --timeout`` does: raise from the progress callback once the deadline passed."""
    name, overrides = STALLING
    config = load_scenario(name, [*overrides, f"solver.backend={backend}"])
    run(load_scenario("base-g0", ["solver.t_end=0.01", "solver.output_step=0.01", f"solver.backend={backend}"]))
    limit = 1.0
    start = time.perf_counter()
    calls = []

    def watchdog(t, t_end):
        calls.append(t)
        if time.perf_counter() - start > limit:
            raise _Deadline(f"time limit at t = {t:.6g} s")

    with pytest.raises(_Deadline):
        run(config, progress=watchdog)
    elapsed = time.perf_counter() - start
    assert elapsed < limit + 3.0, elapsed  # about a second on an idle machine; the bound allows for load
    assert calls[-1] < 0.19  # simulated time was stalling


@pytest.mark.parametrize("backend", BACKENDS)
def test_ctrl_c_stops_a_stalled_run_within_a_second(backend, tmp_path):
    name, overrides = STALLING
    sets = [a for o in [*overrides, f"solver.backend={backend}"] for a in ("--set", o)]
    env = dict(os.environ, PYTHONPATH=SRC, MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-m", "flexarm", "run", name, *sets, "--out", str(tmp_path / "out"),
                             "--no-figures"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=tmp_path)
    try:
        line = proc.stderr.readline()  # "flexarm: running ..." is printed before the simulation starts
        assert "running" in line, line
        time.sleep(3.0)  # well inside the stalled integration (imports, set-up, compilation done)
        assert proc.poll() is None, proc.stderr.read()
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
        elapsed = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode != 0
    assert elapsed < 5.0, elapsed  # ~0.3 s on an idle machine (interpreter exit included); the bound allows for load
