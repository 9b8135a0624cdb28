"""Feed-forward efforts (``[feedforward]``): on top of any controller, or replayed open loop with no feedback.

The proof of the replay is a run reproduced: the efforts a closed-loop run recorded, applied open loop to the
same arm, give the same motion to the solver's tolerance, on the compiled path and on the reference path.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.references.efforts import write_effort_table
from flexarm.runner import run
from flexarm.scenarios import load_scenario

INPUTS = ("F_c", "T_c_theta", "T_c_phi")
COORDINATES = ("r", "theta", "phi", "q11", "q12", "q21", "q22")


def _recorded(tmp_path, overrides, name="efforts.csv"):
    result = run(load_scenario("fast", overrides))
    path = write_effort_table(tmp_path / name, result.t, {u: result[u] for u in INPUTS}, INPUTS)
    return result, path


def _largest_difference(a, b):
    """Per coordinate: max |a − b| over the run, against the solver's own error scale atol + rtol·max|q|."""
    return {k: (float(np.abs(a[k] - b[k]).max()), float(np.abs(a[k]).max())) for k in COORDINATES}


@pytest.mark.parametrize("backend", ["auto", "reference"])
def test_open_loop_replay_of_recorded_efforts_reproduces_the_closed_loop_run(tmp_path, backend):
    # the servo's efforts are smooth after t = 0: recorded every 0.5 ms, a not-a-knot cubic spline through them
    # is within ~1e-9 of the continuous efforts, so the replay differs from the run by the solver's error only
    common = ["solver.t_end=0.5", "solver.output_step=0.0005", f"solver.backend={backend}"]
    closed, path = _recorded(tmp_path, common)
    replay = run(load_scenario("fast", common + ["controller.type=open-loop", f"feedforward.table={path}",
                                                 "feedforward.interpolation=cubic"]))
    assert replay.status == "completed"
    assert replay.solver_stats["backend"] == ("compiled" if backend == "auto" else "reference")
    rtol, atol = closed.solver_stats["rtol"], load_scenario("fast").solver.atol
    for name, (diff, size) in _largest_difference(closed, replay).items():
        # the motion's own scale: 1 m of r, 0.5 rad, 25 mm of q21; DOP853's global error at rtol 1e-8 stays
        # within a hundred times its local error scale atol + rtol·size over this run (q22, 5e-5 in size, is
        # set by atol: 1.4e-9 here)
        assert diff <= 100 * (atol + rtol * max(size, 1e-3)), (name, diff, size)
    for u in INPUTS:
        assert np.allclose(replay[u], closed[u], rtol=1e-6, atol=1e-6 * np.abs(closed[u]).max())


def test_zero_order_hold_replay_of_a_sampled_controller_reproduces_it(tmp_path):
    # a digital servo holds its efforts between samples: 'previous' replays exactly those steps
    common = ["solver.t_end=0.4", "controller.sample_time=0.002", "solver.output_step=0.002"]
    closed, path = _recorded(tmp_path, common)
    replay = run(load_scenario("fast", ["solver.t_end=0.4", "solver.output_step=0.002", "controller.type=open-loop",
                                        f"feedforward.table={path}", "feedforward.interpolation=previous"]))
    for name, (diff, size) in _largest_difference(closed, replay).items():
        assert diff <= 500 * closed.solver_stats["rtol"] * max(size, 1e-3), (name, diff, size)


def test_feedforward_adds_to_the_feedback_and_the_servo_integral_rejects_a_constant_one(tmp_path):
    # a constant 2 N·m on θ from t = 0: the servo's integrator takes it over (at rest the leadscrew needs no
    # input), so late in the run u_fb = −u_ff and θ sits at its goal
    path = tmp_path / "constant.csv"
    path.write_text("t,T_c_theta\n0,2.0\n1,2.0\n", encoding="utf-8")
    base = ["solver.t_end=6", "solver.output_step=0.01"]
    plain = run(load_scenario("fast", base))
    pushed = run(load_scenario("fast", base + [f"feedforward.table={path}"]))
    late = pushed.t > 5.0
    assert abs(pushed["theta"][-1] - 0.5) < 1e-3
    assert np.abs(pushed["T_c_theta"][late]).max() < 0.05  # the sum: the integrator cancels the 2 N·m
    # at t = 0 both start from the same state: the effort is the servo's plus exactly the table's
    assert pushed["T_c_theta"][0] - plain["T_c_theta"][0] == pytest.approx(2.0, abs=1e-12)
    assert pushed["F_c"][0] == plain["F_c"][0] and pushed["T_c_phi"][0] == plain["T_c_phi"][0]


def test_open_loop_replay_is_clipped_by_the_actuator_limits(tmp_path):
    path = tmp_path / "big.csv"
    path.write_text("t,F_c,T_c_theta,T_c_phi\n0,50,-30,0\n0.2,0,0,0\n", encoding="utf-8")
    result = run(load_scenario("fast", ["solver.t_end=0.3", "solver.output_step=0.001", "controller.type=open-loop",
                                        f"feedforward.table={path}", "limits.F_c=10", "limits.T_c_theta=5"]))
    assert np.abs(result["F_c"]).max() == pytest.approx(10.0)
    assert np.abs(result["T_c_theta"]).max() == pytest.approx(5.0)
    # the leadscrew integrates the clipped force exactly: r = r0 + ½ (F/m) t² over the 0.2 s push
    m = load_scenario("fast").arm
    k = np.searchsorted(result.t, 0.1)
    assert result["r"][k] == pytest.approx(1.0 + 0.5 * 10.0 / (m.m2 + m.mp) * result.t[k] ** 2, rel=1e-9)


@pytest.mark.parametrize("table, message", [
    (None, "feedforward.table = '' names none"),
    ("missing.csv", "does not exist"),
    ("t,F_x\n0,1\n1,1\n", "name no input of this plant"),
    ("t\n0\n1\n", "has no effort column"),
    ("t,F_c\n0,1\n0,2\n", "t must strictly increase"),
    ("t,F_c\n0,1\n1,nan\n", "must be finite"),
])
def test_bad_feedforward_tables_exit_2_naming_the_parameter(tmp_path, capsys, table, message):
    args = ["run", "fast", "--set", "controller.type=open-loop", "--set", "solver.t_end=0.1", "--out",
            str(tmp_path / "out")]
    if table is not None:
        path = tmp_path / ("missing.csv" if table == "missing.csv" else "table.csv")
        if table != "missing.csv":
            path.write_text(table, encoding="utf-8")
        args += ["--set", f"feedforward.table={path}"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "feedforward.table" in err and message in err and "Traceback" not in err


def test_feedforward_interpolation_is_validated(capsys):
    assert main(["config", "fast", "--set", "feedforward.interpolation=quadratic"]) == 2
    assert "feedforward.interpolation = 'quadratic' is out of range" in capsys.readouterr().err


def test_an_efforts_table_is_interpolated_once_and_read_again_when_rewritten(tmp_path):
    # the runs of a fit or a sweep replay one table: its signal is built once (cached by the file and the
    # settings), and a table rewritten with other values, even of the same size and modification time (a
    # coarse-clock file system, a copy that keeps times), is read again, never served stale
    import os

    from flexarm.references.efforts import effort_signal_from_config

    path = write_effort_table(tmp_path / "ff.csv", [0.0, 1.0], {"F_c": [1.0, 2.0]}, INPUTS)
    config = load_scenario("base", ["controller.type=open-loop", f"feedforward.table={str(path)!r}",
                                    "feedforward.interpolation=linear"])
    first = effort_signal_from_config(config, INPUTS)
    assert effort_signal_from_config(config, INPUTS) is first  # the same file: the same signal, not rebuilt
    assert first.position(0.5)[0] == 1.5

    before = os.stat(path)
    write_effort_table(path, [0.0, 1.0], {"F_c": [3.0, 4.0]}, INPUTS)  # other values, the same size
    assert os.stat(path).st_size == before.st_size
    assert effort_signal_from_config(config, INPUTS).position(0.5)[0] == 3.5

    with open(path, "r+", encoding="utf-8") as f:  # rewritten in place, its modification time put back
        before = os.fstat(f.fileno())
        text = f.read()
        f.seek(0)
        f.write(text.replace("3.0", "5.0"))
    os.utime(path, ns=(before.st_atime_ns, before.st_mtime_ns))
    assert (os.stat(path).st_size, os.stat(path).st_mtime_ns) == (before.st_size, before.st_mtime_ns)
    assert effort_signal_from_config(config, INPUTS).position(0.5)[0] == 4.5
