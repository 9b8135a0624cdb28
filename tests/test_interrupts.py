"""Ctrl-C: one line, exit 130, no half-written file, for every command; reproduce says that it resumes."""

import argparse
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import flexarm
from flexarm.cli import main
from flexarm.commands import command_modules

from ctrl_c import ctrl_c_after, named

# what the figures are is checked here (which files a Ctrl-C leaves), not their pixels or size
# (tests/conftest.py: coarse_figures)
pytestmark = pytest.mark.usefixtures("coarse_figures")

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
    """Start ``cmd``, send SIGINT once ``ready(stderr so far)`` is true, return (exit status, stderr).

    Readiness is a sign from the command itself (a file it wrote, a progress line it printed), never a
    wall-clock delay: how long a command takes depends on the machine and its load.
    """
    proc = subprocess.Popen(cmd, env=ENV, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines = []

    def read():
        for line in proc.stderr:
            lines.append(line)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    deadline = time.time() + timeout
    while not ready("".join(lines)):
        assert proc.poll() is None, "".join(lines)
        assert time.time() < deadline
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=120)
    reader.join(timeout=10)
    err = "".join(lines)
    # Exit status as a shell reports it: 130 is the command's own status after Ctrl-C, and also what a shell
    # shows (128 + SIGINT) for a process whose interpreter re-raises SIGINT at exit.  CPython does that when a
    # KeyboardInterrupt passed through interpreter-level evaluation (seen here in ~1 of 3 runs under pytest,
    # after flexarm had printed its line and returned 130); the one-line message is asserted separately.
    code = 130 if proc.returncode == -signal.SIGINT else proc.returncode
    return code, err


def test_ctrl_c_during_a_run_keeps_the_previous_run(tmp_path):
    out = tmp_path / "D"
    assert main(["run", "rigid", "--out", str(out), "--set", "solver.t_end=0.5", "--no-figures"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    lock = tmp_path / ".D.lock"
    assert not lock.exists()  # a finished run takes its lock file away
    code, err = interrupt_after([sys.executable, "-m", "flexarm", "run", "base", "--out", str(out),
                                 "--set", "solver.backend=reference"], lambda err: lock.exists(), tmp_path)
    assert code == 130 and "Traceback" not in err
    assert err.strip().splitlines()[-1] == f"flexarm: interrupted; no run was written; {out} is as it was"
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["D"]  # no half-written stage left


def test_ctrl_c_during_reproduce_says_it_resumes_and_it_does(tmp_path):
    study = tmp_path / "study"
    code, err = interrupt_after(
        [sys.executable, "-m", "flexarm", "reproduce", "--out", str(study), "--only", "rigid", "base",
         "--t-end", "0.5", "--quiet"],
        lambda err: (study / "base" / "run.json").exists(), tmp_path)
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


# Each command prints a first progress line as its work starts and then computes for several seconds more.
@pytest.mark.parametrize("command, started", [
    (["validate", "--quick"], "flexarm: FEM convergence"),
    (["analyze", "stability", "--points", "3"], "flexarm: stability over"),
])
def test_ctrl_c_during_an_analysis(tmp_path, command, started):
    out = tmp_path / "o"
    code, err = interrupt_after([sys.executable, "-m", "flexarm", *command, "--out", str(out)],
                                lambda err: started in err, tmp_path)
    assert code == 130 and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("flexarm: interrupted")
    assert not list(tmp_path.rglob("*.tmp"))


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_ctrl_c_swallowed_by_a_finaliser_still_ends_the_command_with_130(monkeypatch, capsys):
    """Python raises KeyboardInterrupt wherever the code is; inside a finaliser it is printed and dropped, and
    the command would go on to the end as if Ctrl-C had not been pressed (flexarm.interrupts)."""
    mod = next(m for m in command_modules() if m.NAME == "list" and not getattr(m, "GROUP", None))
    after = []

    class Finalised:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(10_000):  # the handler runs in here: its KeyboardInterrupt is swallowed
                pass

    def execute(args):
        Finalised()  # collected at once
        after.append("the command went on")
        return 0

    monkeypatch.setattr(mod, "execute", execute)
    assert main(["list"]) == 130
    assert after == ["the command went on"]  # the interrupt was indeed swallowed on the way
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("flexarm: interrupted")
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handler is put back


# A Ctrl-C at the edges of writing a run: right after the new folder is swapped in, and while the
# interpreter exits after the command has finished.  The signal is sent by the process itself at that point
# (a wrapper around the swap, or a finaliser run as the interpreter tears its modules down), so the moment is
# exact on any machine.
EDGE = """
import os, signal, sys, time
import flexarm.cli as cli
import flexarm.fileio as fileio

if sys.argv[1] == "swap":
    exchange = fileio._exchange

    def exchange_then_ctrl_c(a, b):
        done = exchange(a, b)
        os.kill(os.getpid(), signal.SIGINT)  # the new folder is in place
        return done

    fileio._exchange = exchange_then_ctrl_c
else:
    class CtrlCAtExit:
        # runs while the interpreter exits, after SIGINT's handler was reset (what it calls is bound here: the
        # module's globals may be cleared by then)
        def __del__(self, kill=os.kill, pid=os.getpid(), sigint=signal.SIGINT, sleep=time.sleep):
            kill(pid, sigint)
            sleep(0.05)

    late = CtrlCAtExit()
sys.argv = ["flexarm", *sys.argv[2:]]
sys.exit(getattr(cli, "console_main", cli.main)())  # what `flexarm` and `python -m flexarm` run
"""


@pytest.mark.parametrize("moment", ["swap", "exit"])
def test_ctrl_c_at_the_edge_of_writing_a_run_tells_the_truth(tmp_path, moment):
    out = tmp_path / "D"
    assert main(["run", "rigid", "--out", str(out), "--set", "solver.t_end=0.5", "--no-figures", "--quiet"]) == 0
    old = (out / "run.json").read_bytes()
    proc = subprocess.run([sys.executable, "-c", EDGE, moment, "run", "rigid", "--out", str(out), "--quiet",
                           "--set", "solver.t_end=0.3"], env=ENV, capture_output=True, text=True, timeout=120)
    assert (out / "run.json").read_bytes() != old  # the new run is in the folder in both cases
    assert '"samples": 7' in (out / "run.json").read_text()
    assert "Traceback" not in proc.stderr
    if moment == "swap":  # it says the run was written, not "no run was written; D is as it was"
        assert proc.returncode == 130
        assert proc.stderr.strip().splitlines()[-1] == (f"flexarm: interrupted; the run was written to {out} before "
                                                        "the interrupt; its summary was not printed")
    else:  # the command had finished and said so: the late Ctrl-C does not kill the process without a word
        assert proc.returncode == 0, proc.returncode
        assert "status: completed" in proc.stdout and f"wrote {out}" in proc.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["D"]  # nothing left beside it


# Windows between two statements that must not be separated: a Ctrl-C is landed there deterministically, by the
# process itself (signal.raise_signal right after the real effect of a patched function; Python runs the handler,
# which raises KeyboardInterrupt, at the next bytecode).


def test_a_ctrl_c_right_after_the_lock_file_is_taken_leaves_no_lock(tmp_path, monkeypatch):
    # the lock file was created and flocked, its holder not yet recorded: the file stayed beside the folder and
    # its descriptor open, so the folder stayed locked by this very process ("being written by another flexarm
    # process" to a notebook's next run)
    from flexarm import fileio

    ctrl_c_after(monkeypatch, fileio, "_take_lock_file")
    with pytest.raises(KeyboardInterrupt):
        with fileio.folder_lock(tmp_path / "D"):
            pass
    assert sorted(p.name for p in tmp_path.iterdir()) == []
    monkeypatch.undo()
    with fileio.folder_lock(tmp_path / "D"):  # free again
        pass
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_ctrl_c_between_tunes_outputs_leaves_them_of_one_tune(tmp_path, monkeypatch, capsys):
    # a folder tuned before, tuned again with a limit; SIGINT right after the new tuned.toml: tune.json and
    # front.csv were the earlier tune's (no limit), beside the new tuned.toml; now the three land as one set
    # (flexarm.fileio.written_together), and the folder keeps the earlier tune's, every one
    import flexarm.fileio as fileio

    out = tmp_path / "t"
    args = ["tune", "rigid", "--tune", "servo.omega_phi=10:50", "--budget", "5", "--jobs", "1",
            "--set", "solver.t_end=0.2", "--out", str(out)]
    assert main(args) == 3  # (the 0.2 s runs never settle: exit 3, the files are written)
    names = ("tuned.toml", "front.csv", "tune.json")
    before = {name: (out / name).read_bytes() for name in names}
    ctrl_c_after(monkeypatch, fileio, "atomic_write_text", named("tuned.toml"))
    assert main([*args, "--limit", "peak_F_c=1e9"]) == 130  # (the runs are the earlier tune's, reused)
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("flexarm: interrupted")
    import json

    assert json.loads((out / "tune.json").read_text())["constraints"] == {}
    assert {name: (out / name).read_bytes() for name in names} == before
    assert not list(out.glob(".*.tmp"))


def test_a_ctrl_c_between_compares_outputs_leaves_them_of_one_compare(tmp_path, monkeypatch, capsys):
    # a folder compared before, compared again on a longer horizon; SIGINT right after the new compare.csv, then
    # right after the new tip_error.png: compare.json and compare.html were the earlier compare's (the figures
    # too, drawn one by one, beside the earlier table and page); now the folder holds the earlier compare's
    # files, every one.  The first figure is drawn (tip_error.png, SIGINT after it), the others stand in
    import flexarm.compare.report as report
    import flexarm.presentation.figures as figures

    monkeypatch.setattr(report, "measure_figure", lambda result, fig_dir: _stand_in(fig_dir / "measures.png", result))
    out = tmp_path / "c"
    args = ["compare", "rigid", "--controllers", "servo", "--jobs", "1", "--quiet", "--out", str(out)]
    assert main([*args, "--set", "solver.t_end=0.2"]) == 0
    names = ("compare.csv", "compare.json", "compare.html", "figures/tip_error.png", "figures/tip_paths.png",
             "figures/measures.png")
    before = {name: (out / name).read_bytes() for name in names}
    for owner, writer, name in ((figures, "atomic_write_bytes", "tip_error.png"),
                                (report, "atomic_write_text", "compare.csv")):
        with monkeypatch.context() as patch:
            ctrl_c_after(patch, owner, writer, named(name))
            assert main([*args, "--set", "solver.t_end=0.3"]) == 130
        assert capsys.readouterr().err.strip().splitlines()[-1].startswith("flexarm: interrupted")
        assert {name: (out / name).read_bytes() for name in names} == before  # the earlier compare's, all of them
        assert not list(out.rglob(".*.tmp"))


def _stand_in(path, result):
    """A figure's stand-in that says which result it is of (its rows), written as the figure is."""
    from flexarm.fileio import atomic_write_bytes

    atomic_write_bytes(path, repr(result.rows).encode())
    return path


def test_a_ctrl_c_between_two_figures_of_an_analysis_leaves_the_earlier_set(tmp_path, monkeypatch, capsys):
    # analyze frequencies, then stability, into one folder analysed before with other settings; SIGINT right after
    # the first new figure: it stood beside the earlier analysis's other figures (the map beside the earlier map's
    # dataset), a mix of two analyses; now the folder holds the earlier files, every one
    import flexarm.presentation.figures as figures

    out = tmp_path / "a"
    frequencies = ["analyze", "frequencies", "base", "--out", str(out)]
    stability = ["analyze", "stability", "base-g0", "--y", "arm.EI", "--points", "1", "--quiet", "--out", str(out)]
    assert main([*frequencies, "--count", "2"]) == 0
    assert main([*stability, "--x-grid", "log:0.5:2:2", "--y-grid", "lin:0.5:1:2"]) == 0
    capsys.readouterr()
    before = snapshot(out)
    assert sorted(before) == [".flexarm-frequencies.json", ".flexarm-stability.json",  # (their records)
                              "frequencies_vs_r.png", "mode_shapes_r1.png", "mode_shapes_r2.png",
                              "stability_servo_scale_EI.nc", "stability_servo_scale_EI.png"]
    for argv, first in (([*frequencies, "--count", "3"], "frequencies_vs_r.png"),
                        ([*stability, "--x-grid", "log:0.5:3:2", "--y-grid", "lin:0.5:1:2"],
                         "stability_servo_scale_EI.png")):
        with monkeypatch.context() as patch:
            ctrl_c_after(patch, figures, "atomic_write_bytes", named(first))
            assert main(argv) == 130
        assert capsys.readouterr().err.strip().splitlines()[-1].startswith("flexarm: interrupted")
        assert snapshot(out) == before  # the earlier analyses' files, and no temporary file


@pytest.mark.parametrize("argv, first", [(["design", "fast"], "fig37_root_locus_r_fast.png"),
                                         (["shaper", "fast", "--type", "zvd"], "sensitivity.png")],
                         ids=["design", "shaper"])
def test_a_ctrl_c_after_a_commands_first_figure_leaves_none_of_its_files(tmp_path, monkeypatch, capsys, argv, first):
    # SIGINT right after the first figure: it stood in a new folder without the design's (shaper's) other files,
    # in a folder designed before beside the earlier design.json; now the folder holds none of the new files
    import flexarm.presentation.figures as figures

    out = tmp_path / "o"
    ctrl_c_after(monkeypatch, figures, "atomic_write_bytes", named(first))
    assert main([*argv, "--out", str(out)]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("flexarm: interrupted")
    assert not out.exists() or snapshot(out) == {}


def snapshot(folder) -> dict:
    """Every file under ``folder`` (hidden ones too: a temporary file left behind shows), by its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(Path(folder).rglob("*")) if p.is_file()}


def test_a_ctrl_c_between_a_plans_files_leaves_them_of_one_plan(tmp_path, monkeypatch):
    # a folder planned before, planned again; SIGINT right after the new reference.csv: plan.json and plan.toml
    # were the earlier plan's, and `flexarm run plan.toml` replayed the new reference with the earlier T; now
    # the files land as one set (flexarm.fileio.written_together): the folder keeps the earlier plan, every file
    import json

    import flexarm.references.efforts as efforts
    from flexarm.scenarios import load_scenario
    from flexarm.trajectory import PlanRequest, plan_motion

    config = load_scenario("two-mass", ["two_mass.x2=0"])
    first, second = (plan_motion(config, PlanRequest(goal={"x1": x1}, limits={"F1": 1.0}, intervals=8))
                     for x1 in (0.04, 0.05))
    assert first.success and second.success and first.T != second.T
    first.write(tmp_path)
    names = ("reference.csv", "efforts.csv", "states.csv", "plan.json", "plan.toml")
    before = {name: (tmp_path / name).read_bytes() for name in names}
    ctrl_c_after(monkeypatch, efforts, "write_effort_table", named("reference.csv"))
    with pytest.raises(KeyboardInterrupt):
        second.write(tmp_path)
    assert json.loads((tmp_path / "plan.json").read_text())["duration_s"] == first.T
    assert f"T = {first.T:.4f} s" in (tmp_path / "plan.toml").read_text()
    assert {name: (tmp_path / name).read_bytes() for name in names} == before
    assert not list(tmp_path.glob(".*.tmp"))


class _SetNameInterrupted:
    """A descriptor whose ``__set_name__`` receives a Ctrl-C (what an import that creates a class may meet)."""

    def __set_name__(self, owner, name):
        signal.raise_signal(signal.SIGINT)


def _import_interrupted():
    """Create a class as an import does, with a Ctrl-C landing in it: Python 3.11 raises "RuntimeError: Error
    calling __set_name__ ...", the KeyboardInterrupt its cause."""
    type("Imported", (), {"attribute": _SetNameInterrupted()})


def test_a_ctrl_c_inside_a_class_creation_is_still_one_line_and_130(monkeypatch, capsys):
    # SIGINT while an import created a class (Dask's HLGExpr, imported by `flexarm run`): Python 3.11 wraps what
    # __set_name__ raises in "RuntimeError: Error calling __set_name__ ...", which ended the command with a
    # traceback and exit 1 (seen under real SIGINTs at random moments)
    mod = next(m for m in command_modules() if m.NAME == "list" and not getattr(m, "GROUP", None))

    def execute(args):
        _import_interrupted()
        return 0

    monkeypatch.setattr(mod, "execute", execute)
    assert main(["list"]) == 130
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("flexarm: interrupted"), lines


def test_a_ctrl_c_wrapped_by_python_in_a_run_of_a_sweep_is_no_failed_record(tmp_path, monkeypatch):
    # the in-process engine's second run meets the wrapped Ctrl-C: it was journalled as a failed run
    # ("RuntimeError: Error calling __set_name__"), reused as such on resume, and the sweep went on
    import flexarm.runner
    from flexarm.sweep import read_records

    real, calls = flexarm.runner.run, []

    def run(config, **kwargs):
        calls.append(config)
        if len(calls) == 2:
            _import_interrupted()
        return real(config, **kwargs)

    monkeypatch.setattr(flexarm.runner, "run", run)
    assert main(["sweep", "rigid", "--range", "arm.mp=0.1:0.5:4", "--set", "solver.t_end=0.2", "--out",
                 str(tmp_path), "--jobs", "1", "--quiet"]) == 130
    records = read_records(tmp_path)
    assert len(calls) == 2 and [r["status"] for r in records.values()] == ["completed"]


def test_a_ctrl_c_wrapped_by_python_in_a_report_section_stops_the_report(tmp_path):
    # a section meeting the wrapped Ctrl-C was "section ... failed" and the report went on to the next sections
    import io

    from flexarm.reporting.reproduce import write_report
    from flexarm.reporting.study import Study

    after = []

    def interrupted(study, out_dir):
        _import_interrupted()

    def next_section(study, out_dir):
        after.append(out_dir)

    log = io.StringIO()
    with pytest.raises(KeyboardInterrupt):
        write_report(Study({}, tmp_path, None, 0.002), [interrupted, next_section], stream=log, show_progress=False)
    assert after == [] and "failed" not in log.getvalue()
    assert not (tmp_path / "report.html").exists()


def test_a_ctrl_c_wrapped_by_python_while_a_sweep_warms_up_stops_it(monkeypatch):
    # the warm-up before the workers start (the coordinator loads the kernels) took any exception as one "the
    # real run will report": the wrapped Ctrl-C was dropped and the sweep ran to its end
    import flexarm.runner
    from flexarm.scenarios import load_scenario
    from flexarm.sweep.worker import warm_up

    monkeypatch.setattr(flexarm.runner, "run", lambda config, **kwargs: _import_interrupted())
    with pytest.raises(KeyboardInterrupt):
        warm_up([load_scenario("rigid")])


IMPORT_INTERRUPTED = """
import importlib.abc, importlib.machinery, runpy, signal, sys

class SetNameInterrupted:
    def __set_name__(self, owner, name):
        signal.raise_signal(signal.SIGINT)

class Loader(importlib.abc.Loader):
    def create_module(self, spec):
        return None

    def exec_module(self, module):  # the command's module, imported: a class of it meets the Ctrl-C
        type("Imported", (), {"attribute": SetNameInterrupted()})

class Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        return importlib.machinery.ModuleSpec(name, Loader()) if name == "flexarm.cli" else None

sys.meta_path.insert(0, Finder())
sys.argv = ["flexarm", "list"]
runpy.run_module("flexarm", run_name="__main__", alter_sys=True)
"""


def test_a_ctrl_c_wrapped_by_python_while_the_command_is_imported_is_one_line_and_130(tmp_path):
    # `python -m flexarm` caught a KeyboardInterrupt while importing the command, not the RuntimeError Python
    # 3.11 makes of one raised in a class's __set_name__: a traceback and exit 1
    proc = subprocess.run([sys.executable, "-c", IMPORT_INTERRUPTED], env=ENV, capture_output=True, text=True,
                          timeout=60, cwd=tmp_path)
    assert proc.returncode == 130 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.strip().splitlines() == ["flexarm: interrupted"]


def test_a_ctrl_c_that_c_code_dropped_for_an_error_of_its_own_is_one_line_and_130(monkeypatch, capsys):
    # Matplotlib's Agg renderer, drawing a run's figures, met the Ctrl-C, dropped it and raised "ValueError:
    # Invalid bounding box": a traceback and exit 1 (seen under real SIGINTs at random moments of flexarm run)
    mod = next(m for m in command_modules() if m.NAME == "list" and not getattr(m, "GROUP", None))

    def execute(args):
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:  # what the C code did with it
            pass
        raise ValueError("Invalid bounding box")

    monkeypatch.setattr(mod, "execute", execute)
    assert main(["list"]) == 130
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("flexarm: interrupted"), lines


def test_a_ctrl_c_while_a_result_is_saved_leaves_a_folder_the_next_save_replaces(tmp_path, monkeypatch):
    # result.save(folder): SIGINT after timeseries.csv, before run.json; the next save into that folder refused it
    # ("'timeseries.csv' there is not a file of an earlier flexarm run")
    import flexarm.results as results
    from flexarm.scenarios import load_scenario

    result = flexarm.run(load_scenario("rigid", ["solver.t_end=0.2"]))
    ctrl_c_after(monkeypatch, results, "atomic_write_text", named("timeseries.csv"))
    with pytest.raises(KeyboardInterrupt):
        result.save(tmp_path / "D")
    monkeypatch.undo()
    result.save(tmp_path / "D")
    assert flexarm.load_run(tmp_path / "D").t.size == result.t.size


FINALISER_INTERRUPTED = """
import os, signal, sys
from flexarm.cli import main
from flexarm.commands import command_modules

mod = next(m for m in command_modules() if m.NAME == "list" and not getattr(m, "GROUP", None))

class Finalised:
    def __del__(self):
        signal.raise_signal(signal.SIGINT)  # the handler runs in here: CPython reports what it raises, and drops it

def execute(args):
    Finalised()
    return 0

mod.execute = execute
sys.exit(main(["list"]))
"""


def test_a_ctrl_c_swallowed_by_a_finaliser_prints_no_traceback(tmp_path):
    # seen under real SIGINTs at random moments of flexarm compare and reproduce: "Exception ignored in: <function
    # WeakKeyDictionary.__init__.<locals>.remove ...>" and a traceback before the one line (the exit was 130)
    proc = subprocess.run([sys.executable, "-c", FINALISER_INTERRUPTED], env=ENV, capture_output=True, text=True,
                          timeout=60, cwd=tmp_path)
    assert proc.returncode == 130, proc.stderr
    assert [line for line in proc.stderr.splitlines() if line.strip()] == ["flexarm: interrupted; nothing "
                                                                         "half-written was left"], proc.stderr


def test_a_ctrl_c_while_the_report_is_built_keeps_its_set_and_says_what_it_does_not_show(tmp_path, monkeypatch,
                                                                                           capsys):
    """reproduce keeps the runs and analyses that finished (it resumes from them) and the earlier report.html:
    a Ctrl-C while the sections were built left the new findings.json beside the earlier page, and nothing said
    that the page's run (its figures, "Data: rigid/timeseries.csv") was no longer the folder's.  The page, its
    findings and the record of what it shows land as one set; the interruption's line names what changed; a
    report.html edited since is refused before any run."""
    import flexarm.reporting.providers as P

    out = tmp_path / "s"
    args = ["reproduce", "--out", str(out), "--only", "rigid", "--quiet"]
    monkeypatch.setattr(P, "REPORT_SECTIONS", [P.study_overview_section, P.findings_provider])
    assert main([*args, "--t-end", "0.2"]) in (0, 3)
    names = ("report.html", "findings.json")
    before = {name: (out / name).read_bytes() for name in names}

    def stop(study, out_dir):  # a Ctrl-C in the last section, after the findings were measured
        raise KeyboardInterrupt

    monkeypatch.setattr(P, "REPORT_SECTIONS", [P.study_overview_section, P.findings_provider, stop])
    assert main([*args, "--t-end", "0.3"]) == 130  # (the run is redone on the longer horizon)
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith("flexarm: interrupted; the finished runs and analyses are kept in")
    assert "report.html there is still the earlier study's" in last and "(rigid/run.json)" in last, last
    assert {name: (out / name).read_bytes() for name in names} == before
    from flexarm.reporting.reproduce import report_changes

    assert report_changes(out) == ["rigid/run.json"] and not list(out.rglob("*.tmp"))
    run = (out / "rigid" / "run.json").read_bytes()
    (out / "report.html").write_bytes(before["report.html"] + b"<!-- my notes -->")
    assert main([*args, "--t-end", "0.3", "--force"]) == 2
    err = capsys.readouterr().err
    assert "'report.html' there is not a file flexarm can tell it wrote" in err and "Traceback" not in err
    assert (out / "rigid" / "run.json").read_bytes() == run  # refused before the run
