"""flexarm deletes, overwrites or locks only what it can prove it wrote, never through a link it did not
expect, keeps (and names) what another command wrote, and ends a write it cannot finish with one honest line.

Each test puts a file or folder flexarm does not own where a run would once have touched it, and checks it is
untouched afterwards (byte for byte, or still a link).
"""

import errno
import json
import os
import re
import resource
import signal
import subprocess
import sys
from pathlib import Path

import pytest

import flexarm
from flexarm import fileio
from flexarm.cli import main

SRC = str(Path(flexarm.__file__).parents[1])
ENV = {**os.environ, "PYTHONPATH": SRC, "MPLBACKEND": "Agg"}
#: A run of a few samples without figures: the folder logic is what is tested, not the simulation.
QUICK = ["--set", "solver.t_end=0.1", "--no-figures", "--quiet"]


def run_into(out, *extra):
    return main(["run", "rigid", "--out", str(out), *QUICK, *extra])


def snapshot(folder: Path) -> dict:
    """Every entry under ``folder`` (links as their target text, files as bytes)."""
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = str(p.relative_to(folder))
        out[rel] = ("link", os.readlink(p)) if p.is_symlink() else p.read_bytes() if p.is_file() else "dir"
    return out


# ------------------------------------------------------------------------------------------------ lock files


def test_a_ctrl_c_as_an_atomic_writes_temporary_file_is_made_leaves_no_file(tmp_path, monkeypatch):
    """A SIGINT right after the temporary sibling was created, before the writer's cleanup could see it, left
    '.findings.json.*.tmp' behind an interrupted flexarm reproduce (test_interrupts, once): the signal is held
    back until the file is known, then raised, and the file removed."""
    import tempfile

    real = tempfile.mkstemp

    def mkstemp_then_ctrl_c(*args, **kwargs):
        made = real(*args, **kwargs)
        signal.raise_signal(signal.SIGINT)  # the user's Ctrl-C, at the worst moment
        return made

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp_then_ctrl_c)
    with pytest.raises(KeyboardInterrupt):
        fileio.atomic_write_text(tmp_path / "findings.json", "{}")
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []


def test_a_lock_file_name_taken_by_a_link_is_left_alone_and_the_run_locks_under_the_next_name(tmp_path):
    target = tmp_path / "precious.txt"
    target.write_text("the user's data\n")
    (tmp_path / ".D.lock").symlink_to(target)
    assert run_into(tmp_path / "D") == 0
    assert target.read_text() == "the user's data\n"  # not truncated, no pid written into it
    assert (tmp_path / ".D.lock").is_symlink() and (tmp_path / "D" / "run.json").is_file()
    assert not (tmp_path / ".D.lock2").exists()  # the lock it held under the next name went with the run


def test_a_dangling_lock_link_creates_nothing(tmp_path):
    (tmp_path / ".D.lock").symlink_to(tmp_path / "elsewhere" / "created.txt")
    (tmp_path / "elsewhere").mkdir()
    assert run_into(tmp_path / "D") == 0
    assert list((tmp_path / "elsewhere").iterdir()) == []  # the link's target was not created
    assert (tmp_path / ".D.lock").is_symlink()


def test_a_lock_file_of_other_content_is_kept(tmp_path):
    lock = tmp_path / ".D.lock"
    lock.write_text("not flexarm's: a file someone named like this\n")
    assert run_into(tmp_path / "D") == 0
    assert lock.read_text() == "not flexarm's: a file someone named like this\n"


def test_writers_of_one_folder_meet_at_the_same_fallback_lock(tmp_path):
    (tmp_path / ".D.lock").symlink_to(tmp_path / "precious.txt")
    with fileio.folder_lock(tmp_path / "D"):
        assert (tmp_path / ".D.lock2").is_file() and fileio.lock_holder(tmp_path / "D") == os.getpid()
        other = subprocess.run([sys.executable, "-c", "import sys; from flexarm import fileio\n"
                                "with fileio.folder_lock(sys.argv[1]): pass", str(tmp_path / "D")],
                               capture_output=True, text=True, timeout=60)
        assert other.returncode != 0 and "being written by another flexarm process" in other.stderr
        assert "wait for it to finish or choose another folder" in other.stderr  # folder_lock's keyword


def test_a_locked_folder_is_refused_from_python_with_the_callers_keyword(tmp_path):
    """write_run_outputs into a folder another process writes: the remedy names its keyword out_dir (flexarm run's
    --out is pinned in test_run_folders), and nothing is written."""
    with fileio.folder_lock(tmp_path / "D"):
        other = subprocess.run([sys.executable, "-c", "import sys; from flexarm.reporting.summary import "
                                "write_run_outputs\nwrite_run_outputs(None, None, sys.argv[1])", str(tmp_path / "D")],
                               capture_output=True, text=True, timeout=60, env=ENV)
    assert other.returncode != 0
    assert other.stderr.strip().splitlines()[-1].endswith(
        f"ParameterError: output folder {str(tmp_path / 'D')!r} is being written by another flexarm process "
        f"(pid {os.getpid()}): wait for it to finish or choose another out_dir")
    assert not (tmp_path / "D").exists()


def test_a_nested_lock_interrupted_before_its_block_is_closed_late_without_error(tmp_path):
    """A Ctrl-C between a re-entrant lock's yield and its with-block leaves that generator suspended; the collector
    closes it after the outer lock is released: its exit must not raise (it printed a KeyError at the end of an
    interrupted reproduce), and the folder can be locked again, here and by another process."""
    inner = fileio.folder_lock(tmp_path / "D")
    with fileio.folder_lock(tmp_path / "D"):
        inner.__enter__()  # (the interrupt lands here: the with-statement never holds it)
    assert not (tmp_path / ".D.lock").exists()
    inner.gen.close()  # what the collector does
    with fileio.folder_lock(tmp_path / "D"):
        assert fileio.lock_holder(tmp_path / "D") == os.getpid()
    other = subprocess.run([sys.executable, "-c", "import sys; from flexarm import fileio\n"
                            "with fileio.folder_lock(sys.argv[1]): print('locked')", str(tmp_path / "D")],
                           capture_output=True, text=True, timeout=60)
    assert other.returncode == 0 and other.stdout == "locked\n"
    assert not (tmp_path / ".D.lock").exists()


def test_every_lock_name_foreign_is_refused_naming_them(tmp_path, capsys):
    names = [".D.lock"] + [f".D.lock{k}" for k in range(2, 5)]
    for name in names:
        (tmp_path / name).mkdir()
    assert run_into(tmp_path / "D") == 2
    err = capsys.readouterr().err
    assert all(repr(n) in err for n in names) and "Traceback" not in err
    assert all((tmp_path / n).is_dir() for n in names) and not (tmp_path / "D").exists()


def test_a_finished_run_leaves_no_lock_file_and_removes_stale_ones_it_can_tell_are_its_own(tmp_path):
    assert run_into(tmp_path / "D") == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["D"]
    # lock files that killed writers (or flexarm before this version: the pid alone) left beside run folders
    (tmp_path / ".D.lock").write_text("4194300")
    assert run_into(tmp_path / "E") == 0
    (tmp_path / ".E.lock").write_text("flexarm lock: pid 4194301\n")
    (tmp_path / "F").mkdir()  # a folder of the user's, and a pid file beside it flexarm cannot tell is its own
    (tmp_path / ".F.lock").write_text("4194302")
    assert run_into(tmp_path / "G") == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [".F.lock", "D", "E", "F", "G"]
    assert (tmp_path / ".F.lock").read_text() == "4194302"


def test_a_lock_held_by_another_process_is_not_removed(tmp_path):
    import fcntl

    assert run_into(tmp_path / "E") == 0
    lock = tmp_path / ".E.lock"
    lock.write_text("flexarm lock: pid 1\n")
    fd = os.open(lock, os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as a writer at work holds it
        assert run_into(tmp_path / "D") == 0
        assert lock.exists()
        assert run_into(tmp_path / "E") == 2  # and a run into that folder is refused
    finally:
        os.close(fd)


# ------------------------------------------------------------------------------- temporary folders beside it


def test_temporary_looking_folders_of_others_beside_the_folder_are_kept(tmp_path):
    out = tmp_path / "D"
    assert run_into(out) == 0
    for name in (".D.stage-abcdefgh", ".D.old-ABCDEFGH"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "work.txt").write_text(f"someone's {name}\n")
    before = snapshot(tmp_path)
    assert run_into(out) == 0
    after = snapshot(tmp_path)
    assert {k: v for k, v in after.items() if k.startswith(".")} == {k: v for k, v in before.items()
                                                                    if k.startswith(".")}


def test_the_temporary_folders_a_killed_writer_recorded_are_removed_and_no_others(tmp_path):
    out = tmp_path / "D"
    assert run_into(out) == 0
    # what a writer killed mid-write leaves: its lock file, recording the stage it made, and the stage
    (tmp_path / ".D.stage-killed00").mkdir()
    (tmp_path / ".D.stage-killed00" / "timeseries.csv").write_text("t\n0\n")
    (tmp_path / ".D.lock").write_text("flexarm lock: pid 4194303\nstage .D.stage-killed00\n")
    (tmp_path / ".D.stage-others00").mkdir()  # not recorded: not flexarm's to remove
    assert run_into(out) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [".D.stage-others00", "D"]


# ------------------------------------------------------------------------------------- the run folder itself


def test_a_user_file_that_run_json_lists_as_a_figure_is_kept(tmp_path, capsys):
    out = tmp_path / "D"
    assert run_into(out) == 0
    (out / "mine.txt").write_text("my notes\n")
    (out / "sketch.png").write_bytes(b"my drawing")
    record = json.loads((out / "run.json").read_text())
    record["files"]["figures"] = ["mine.txt", "sketch.png"]  # a record that claims the user's files
    (out / "run.json").write_text(json.dumps(record))
    capsys.readouterr()
    assert run_into(out) == 0
    assert (out / "mine.txt").read_text() == "my notes\n" and (out / "sketch.png").read_bytes() == b"my drawing"
    assert "kept from before: mine.txt (not as the earlier run wrote it)" in capsys.readouterr().out
    # a record of flexarm before the digests: its listing is trusted only for names a run writes
    record = json.loads((out / "run.json").read_text())
    del record["files"]["sha256"]
    record["files"]["figures"] = ["mine.txt"]
    (out / "run.json").write_text(json.dumps(record))
    assert run_into(out) == 0
    assert (out / "mine.txt").read_text() == "my notes\n"


def test_a_data_file_changed_since_the_run_is_refused_not_overwritten(tmp_path, capsys):
    out = tmp_path / "D"
    assert run_into(out) == 0
    with open(out / "timeseries.csv", "a") as fh:
        fh.write("# my annotation\n")
    before = snapshot(out)
    capsys.readouterr()
    assert run_into(out) == 2
    err = capsys.readouterr().err
    assert f"--out {str(out)!r}: 'timeseries.csv' there is not a file flexarm can tell it wrote" in err
    assert err.strip().endswith("move it away or choose another --out")
    assert snapshot(out) == before


def test_write_run_outputs_from_python_names_its_out_dir_keyword(tmp_path):
    """Called from Python, the run folder's refusal names the keyword out_dir, not flexarm run's --out (which the
    command passes: the test above); nothing is written."""
    from flexarm.errors import ParameterError
    from flexarm.reporting.summary import write_run_outputs

    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "notes.txt").write_text("my notes\n")
    before = snapshot(theirs)
    with pytest.raises(ParameterError, match=rf"^out_dir {re.escape(repr(str(theirs)))} holds files that are not a "
                                             r"flexarm run \('notes\.txt'\): give a new or empty folder"):
        write_run_outputs(None, None, theirs)  # (refused before the result is read)
    assert snapshot(theirs) == before


def test_the_readme_order_keeps_the_animation_and_says_so(tmp_path, capsys):
    """`flexarm animate DIR`, then `flexarm run … --view --format both` into DIR: the video stays."""
    pytest.importorskip("netCDF4")
    out = tmp_path / "D"
    assert main(["run", "rigid", "--out", str(out), "--set", "solver.t_end=0.2", "--quiet"]) == 0
    assert main(["animate", str(out), "--fps", "5", "--quiet"]) == 0
    video = next(out.glob("animation.*"))
    made = video.read_bytes()
    capsys.readouterr()
    assert main(["run", "rigid", "--out", str(out), "--set", "solver.t_end=0.2", "--quiet", "--view",
                 "--format", "both"]) == 0
    assert video.read_bytes() == made
    assert (out / "viewer.html").exists() and (out / "timeseries.nc").exists()
    said = capsys.readouterr().out
    assert f"kept from before: {video.name} (written by flexarm animate; the configuration is unchanged)" in said
    # a different run into the folder: the video is kept and said to show the earlier run
    assert main(["run", "rigid", "--out", str(out), "--set", "solver.t_end=0.3", "--quiet"]) == 0
    assert video.read_bytes() == made
    assert f"{video.name} (written by flexarm animate from the earlier run, which it shows" in capsys.readouterr().out
    assert not (out / "viewer.html").exists()  # the earlier run's own viewer goes with it


def test_a_viewer_page_of_flexarm_view_is_replaced_by_the_runs_own_and_said(tmp_path, capsys):
    out = tmp_path / "D"
    assert run_into(out) == 0
    assert main(["view", str(out)]) == 0  # writes D/viewer.html
    capsys.readouterr()
    assert run_into(out, "--view") == 0
    assert "viewer.html of flexarm view replaced by this run's" in capsys.readouterr().out
    (out / "viewer.html").write_text("<p>my page</p>")  # not flexarm's page: never overwritten
    capsys.readouterr()
    assert main(["run", "rigid", "--out", str(out), "--set", "solver.t_end=0.1", "--no-figures"]) == 0
    assert (out / "viewer.html").read_text() == "<p>my page</p>"
    # and not said to be flexarm view's (it said 'viewer.html (written by flexarm view; ...)' by its name)
    said = capsys.readouterr().out
    assert "viewer.html (not as the earlier run wrote it)" in said and "written by flexarm view" not in said
    assert run_into(out, "--view") == 2 and (out / "viewer.html").read_text() == "<p>my page</p>"


# ----------------------------------------------------------------------------------------- the --out folder


def test_out_a_loop_of_links_is_one_line_and_exit_2(tmp_path, capsys):
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    for out in (tmp_path / "a", tmp_path / "a" / "sub"):
        assert run_into(out) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "its symbolic links form a loop" in err


def test_out_a_dangling_link_creates_nothing_where_it_points(tmp_path, capsys):
    """A --out that is a link to nowhere (a folder on a disk not mounted, moved away): the run made the folder the
    link names, wherever that is; a link to an existing folder is still written where it points."""
    (tmp_path / "D").symlink_to(tmp_path / "unmounted" / "results")
    assert run_into(tmp_path / "D") == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"flexarm: error: --out '{tmp_path / 'D'}' is a symbolic link to "
                                                   f"'{tmp_path / 'unmounted' / 'results'}', which does not exist"), err
    assert not (tmp_path / "unmounted").exists() and (tmp_path / "D").is_symlink()
    assert main(["compare", "fast", "--controllers", "servo", "--out", str(tmp_path / "D")]) == 2
    assert "which does not exist" in capsys.readouterr().err and not (tmp_path / "unmounted").exists()
    # a folder under the link: "cannot be used: File exists" after the run (a plan's FileExistsError traceback)
    assert run_into(tmp_path / "D" / "sub") == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"cannot be written: '{tmp_path / 'D'}' is a symbolic link to" in err, err


def test_out_the_current_folder_is_refused_and_left_as_it_was(tmp_path, monkeypatch, capsys):
    out = tmp_path / "D"
    assert run_into(out) == 0
    before = snapshot(tmp_path)
    monkeypatch.chdir(out)
    for given in (".", "..", str(out)):
        assert run_into(given) == 2
        assert "is the current folder or holds it" in capsys.readouterr().err
    assert snapshot(tmp_path) == before  # no '..lock' or '..old-*' inside it


# ------------------------------------------------------------------------------------------- a full disk


class _FullDisk:
    """``open`` for flexarm's atomic writers whose files in a run's stage fail like a full disk (ENOSPC at the
    write that crosses ``room`` bytes): what a real full file system does to ``write(2)``."""

    def __init__(self, room: int):
        self.room = room

    def __call__(self, path, mode="r", *args, **kwargs):
        fh = open(path, mode, *args, **kwargs)
        if "w" not in mode or ".stage-" not in str(path):
            return fh
        budget = self

        class Full:
            def __init__(self, inner):
                self._inner = inner

            def write(self, data):
                size = len(data.encode() if isinstance(data, str) else data)
                if size > budget.room:
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
                budget.room -= size
                return self._inner.write(data)

            def __getattr__(self, name):
                return getattr(self._inner, name)

            def __enter__(self):
                return self

            def __exit__(self, *exc):
                return self._inner.__exit__(*exc)

        return Full(fh)


@pytest.mark.parametrize("figures", [False, True], ids=["data", "figures"])
def test_a_full_disk_while_writing_a_run_is_exit_3_with_the_summary_and_the_old_run_kept(
        tmp_path, monkeypatch, capsys, figures):
    out = tmp_path / "D"
    assert run_into(out) == 0
    before = snapshot(tmp_path)
    capsys.readouterr()
    monkeypatch.setattr(fileio, "open", _FullDisk(room=3000 if figures else 0), raising=False)
    argv = ["run", "rigid", "--out", str(out), "--set", "solver.t_end=0.2", "--quiet"]
    assert main(argv + ([] if figures else ["--no-figures"])) == 3
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.startswith("flexarm: error")]
    assert len(lines) == 1 and "No space left on device" in lines[0] and f"{out} is as it was" in lines[0]
    assert "status: completed" in captured.out and "final values at t = 0.2 s" in captured.out  # what it computed
    assert snapshot(tmp_path) == before  # the earlier run, and no stage or lock left


def _limited(limit):
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG instead
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def test_a_real_file_size_limit_ends_a_run_with_exit_3_and_the_old_run_kept(tmp_path):
    """The kernel refuses the writes (RLIMIT_FSIZE: EFBIG, as a full disk gives ENOSPC), whatever library writes."""
    out = tmp_path / "D"
    assert run_into(out) == 0
    before = snapshot(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "flexarm", "run", "rigid", "--out", str(out), "--quiet",
                           "--set", "solver.t_end=0.5"], env=ENV, capture_output=True, text=True, timeout=120,
                          preexec_fn=_limited(20_000))  # the CSV fits, a figure does not
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr
    assert "File too large" in proc.stderr.strip().splitlines()[-1]
    assert "status: completed" in proc.stdout
    assert snapshot(tmp_path) == before


def test_any_command_that_fills_the_disk_says_so_in_one_line(tmp_path):
    # (the shaper's frequency given: its files are those of the automatic one, without the closed loop's
    # linearization at the goal, ~1.7 s of this command's ~3 s of CPU; tests/test_shaping.py checks that mode)
    out = tmp_path / "shaper"
    proc = subprocess.run([sys.executable, "-m", "flexarm", "shaper", "fast", "--type", "zvd", "--set",
                           "shaper.frequencies=[6.0]", "--set", "shaper.frequency_unit=Hz", "--out", str(out)],
                          env=ENV, capture_output=True, text=True, timeout=120, preexec_fn=_limited(10_000))
    assert proc.returncode == 3 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith("flexarm: error: writing failed: File too large")
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]  # no half-written file


@pytest.mark.parametrize("name", [".lock", "records.jsonl"])
def test_a_sweep_never_writes_through_a_link_in_its_folder(tmp_path, capsys, name):
    target = tmp_path / "precious.txt"
    target.write_text("the user's data\n")
    out = tmp_path / "sweep"
    out.mkdir()
    (out / name).symlink_to(target)
    assert main(["sweep", "rigid", "--grid", "arm.EI=500,600", "--set", "solver.t_end=0.1", "--out", str(out),
                 "--quiet"]) == 2
    err = capsys.readouterr().err
    if name == ".lock":  # flexarm's own name: the record store finds the link
        assert f"{out / name} is a symbolic link (flexarm does not follow it)" in err
    else:  # a link is no sign of an earlier sweep: the folder is refused as not the sweep's
        assert f"holds files that flexarm sweep did not write ({name!r})" in err
    assert target.read_text() == "the user's data\n" and (out / name).is_symlink()


# -------------------------------------------------- shared output folders (sweep, design, compare, analyze …)

#: Commands that write their files one by one into --out, each refused before any work in a folder of other
#: files (the user's, or a run's): they once overwrote a user's metrics.csv, design.json … of the same name.
SHARED_WRITERS = [
    ("flexarm sweep", ["sweep", "rigid", "--grid", "arm.EI=500,600", *QUICK[:2]], "metrics.csv"),
    ("flexarm design", ["design", "fast"], "design.json"),
    ("flexarm shaper", ["shaper", "fast", "--type", "zvd"], "shaper.json"),
    ("flexarm analyze", ["analyze", "frequencies", "base"], "frequencies_vs_r.png"),
    ("flexarm analyze tradeoff", ["analyze", "tradeoff"], "tradeoff.json"),
    ("flexarm compare", ["compare", "fast"], "compare.csv"),
    ("flexarm plan", ["plan", "fast"], "reference.csv"),
    ("flexarm validate", ["validate", "--quick"], "validation.json"),
    ("flexarm reproduce", ["reproduce", "--only", "rigid"], "report.html"),
]


@pytest.mark.parametrize("writer, argv, name", SHARED_WRITERS, ids=[w[1][0] + "-" + w[1][1] for w in SHARED_WRITERS])
def test_a_shared_writer_refuses_a_folder_of_the_users_files(tmp_path, capsys, writer, argv, name):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("the user's notes\n")
    (out / "x.png").write_bytes(b"the user's picture")
    before = snapshot(out)
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"holds files that {writer} did not write ('notes.txt', 'x.png')" in err and "Traceback" not in err
    assert err.count("\n") == 1
    assert snapshot(out) == before


def test_a_sweep_into_a_runs_folder_is_refused_and_a_run_into_a_sweeps_too(tmp_path, capsys):
    run = tmp_path / "run"
    assert run_into(run) == 0
    before = snapshot(run)
    assert main(["sweep", "rigid", "--grid", "arm.EI=500,600", *QUICK[:2], "--quiet", "--out", str(run)]) == 2
    assert "holds files that flexarm sweep did not write ('run.json', 'timeseries.csv')" in capsys.readouterr().err
    assert snapshot(run) == before
    sweep = tmp_path / "sweep"
    assert main(["sweep", "rigid", "--grid", "arm.EI=500,600", *QUICK[:2], "--quiet", "--out", str(sweep)]) == 0
    assert main(["sweep", "rigid", "--grid", "arm.EI=500,600", *QUICK[:2], "--quiet", "--out", str(sweep)]) == 0
    capsys.readouterr()
    assert run_into(sweep) == 2 and "holds files that are not a flexarm run" in capsys.readouterr().err


def test_a_shared_folder_is_its_writers_by_one_of_its_marks(tmp_path):
    from flexarm.errors import ParameterError

    out = tmp_path / "f"
    marks = ("design.json", "fig3[789]_root_locus_*.png", "nominal/sweep.json")
    assert fileio.check_output_dir(out, marks=marks) == out  # new
    out.mkdir()
    (out / ".lock").write_text("")  # flexarm's own hidden files are no one else's output
    (out / ".f.lock").write_text("")
    (out / ".x.json.abcd.tmp").write_text("")
    fileio.check_output_dir(out, marks=marks)
    (out / "notes.txt").write_text("")
    with pytest.raises(ParameterError, match=r"flexarm design did not write \('notes.txt'\)"):
        fileio.check_output_dir(out, marks=marks, writer="flexarm design")
    (out / "design.json").symlink_to(tmp_path / "elsewhere.json")  # a link is no mark
    with pytest.raises(ParameterError):
        fileio.check_output_dir(out, marks=marks)
    (out / "design.json").unlink()
    (out / "nominal").mkdir()
    (out / "nominal" / "sweep.json").write_text("{}")  # a mark below the folder (an interrupted comparison)
    fileio.check_output_dir(out, marks=marks)
    (out / "nominal" / "sweep.json").unlink()
    (out / "fig38_root_locus_theta.png").write_bytes(b"")  # a figure written before design.json
    fileio.check_output_dir(out, marks=marks)



def test_the_output_checks_called_from_python_name_their_keywords_not_the_commands_out(tmp_path):
    """check_output_dir and check_set_files said "--out '...'" to a Python caller, who gave no option: by
    default they name their own keyword (path, folder); the commands pass --out (pinned in the shaper test)."""
    from flexarm.errors import ParameterError

    a_file = tmp_path / "notes.txt"
    a_file.write_text("the user's notes\n")
    with pytest.raises(ParameterError) as refused:
        fileio.check_output_dir(a_file)
    assert str(refused.value) == f"path {str(a_file)!r} is an existing file, not a folder: give a folder path"
    with pytest.raises(ParameterError, match=rf"^out_dir {re.escape(repr(str(a_file)))} is an existing file"):
        fileio.check_output_dir(a_file, "out_dir")
    (tmp_path / "x.png").symlink_to(a_file)
    with pytest.raises(ParameterError) as refused:
        fileio.check_set_files(tmp_path, ".flexarm-x.json", ["x.png"])
    assert str(refused.value).startswith(f"folder {str(tmp_path)!r}: 'x.png' there is a symbolic link")
    assert "--out" not in str(refused.value)
    assert a_file.read_text() == "the user's notes\n"

# -------------------------------------------------- flexarm init

def test_init_never_replaces_a_link_even_a_dangling_one(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "victim").write_text("the user's file\n")
    os.symlink("victim", "link.toml")
    os.symlink("nowhere/at/all", "dangling.toml")  # exists() is False: it was replaced by a file
    for argv in (["init", "dangling"], ["init", "dangling", "--force"], ["init", "link", "--force"]):
        assert main(argv) == 2
        assert "is a symbolic link: flexarm init neither writes through nor replaces a link" in capsys.readouterr().err
    assert os.readlink("dangling.toml") == "nowhere/at/all" and os.readlink("link.toml") == "victim"
    assert (tmp_path / "victim").read_text() == "the user's file\n"


LONG = "a" * 300


@pytest.mark.parametrize("argv", [["init", LONG + "/x"], ["run", LONG + ".toml"], ["config", LONG + ".toml"],
                                  ["view", LONG], ["export", "fmu", "base", "--out", LONG + ".fmu"]])
def test_a_path_too_long_for_the_file_system_is_bad_input(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("flexarm: error: ") and "File name too long" in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_a_byte_order_mark_before_a_toml_file_or_a_csv_table_is_no_character(tmp_path, capsys):
    toml = tmp_path / "mine.toml"
    toml.write_bytes(b"\xef\xbb\xbfname = \"mine\"\n[arm]\nEI = 900.0\n")  # as Notepad saves it
    assert main(["config", str(toml)]) == 0
    assert json.loads(capsys.readouterr().out)["config"]["arm"]["EI"] == 900.0
    table = tmp_path / "r.csv"
    table.write_bytes(b"\xef\xbb\xbft,r\n0,1\n0.5,1.5\n")  # Excel's "CSV UTF-8"
    assert run_into(tmp_path / "run", "--set", "reference.profile_r=table", "--set", f"reference.table={table}",
                    "--set", "reference.r=1.5") == 0, capsys.readouterr().err


def test_saving_a_result_never_replaces_a_file_flexarm_did_not_write(tmp_path):
    from flexarm.errors import ParameterError
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    result = run(load_scenario("rigid", ["solver.t_end=0.05"]))
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "timeseries.csv").write_text("the user's table\n")
    with pytest.raises(ParameterError, match=r"'timeseries.csv' there is not a file of an earlier flexarm run"):
        result.save(mine)
    assert sorted(p.name for p in mine.iterdir()) == ["timeseries.csv"]
    assert (mine / "timeseries.csv").read_text() == "the user's table\n"
    (tmp_path / "afile").write_text("x")
    with pytest.raises(ParameterError, match="exists and is not a folder"):  # was FileExistsError from mkdir
        result.save(tmp_path / "afile")
    again = tmp_path / "again"
    result.save(again)
    result.save(again, formats="csv")  # its own earlier save is replaced (and a format given as one string)
    assert (again / "run.json").is_file()


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="Linux /proc")
@pytest.mark.parametrize("argv", [["design", "--out", "/proc/flexarm-nowhere"],
                                  ["sweep", "rigid", "--grid", "arm.mp=0.1", "--out", "/proc/flexarm-nowhere"],
                                  ["view", "tests/data/before_cf/run", "--out", "/proc/flexarm-nowhere.html"],
                                  ["export", "fmu", "rigid", "--out", "/proc/flexarm-nowhere.fmu"]])
def test_a_place_that_refuses_files_is_refused_before_any_work(capsys, argv):
    # /proc passes os.access(W_OK) for root: these were tracebacks (mkdir's FileNotFoundError, PermissionError)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "cannot be written: '/proc' is not writable" in err and err.count("\n") == 1, err


def test_a_permission_error_while_writing_is_one_line_and_exit_2(monkeypatch, capsys):
    from flexarm.commands import design

    def refused(args):
        raise PermissionError(errno.EACCES, "Permission denied", "/somewhere/design.json")

    monkeypatch.setattr(design, "execute", refused)
    assert main(["design", "--out", "x"]) == 2
    err = capsys.readouterr().err
    assert err == ("flexarm: error: cannot write '/somewhere/design.json': Permission denied: give a place you can "
                   "write (--out); what was written before is kept (files are written whole)\n")


# ------------------------------------------------------------------ files written together (fileio.written_together)


def test_files_written_together_land_at_the_blocks_end_or_not_at_all(tmp_path):
    # a set of two files in a folder that holds an earlier set: a Ctrl-C or a failure between the two writes
    # leaves the earlier set (without the set, the first new file stood beside the earlier second one)
    out = tmp_path / "o"
    out.mkdir()
    (out / "a.png").write_text("earlier a")
    (out / "b.json").write_text("earlier b")
    before = snapshot(out)
    for stop in (KeyboardInterrupt, OSError):
        with pytest.raises(stop):
            with fileio.written_together(out):
                fileio.atomic_write_text(out / "a.png", "new a")
                assert (out / "a.png").read_text() == "earlier a"  # not yet
                assert fileio.current_path(out / "a.png").read_text() == "new a"  # where a reader finds it
                if stop is KeyboardInterrupt:
                    signal.raise_signal(signal.SIGINT)
                raise stop
        assert snapshot(out) == before  # the earlier set, and no temporary file
    with fileio.written_together(out):
        fileio.atomic_write_text(out / "a.png", "new a")
        fileio.atomic_write_text(out / "sub" / "c.csv", "new c")  # a folder under it belongs to the set
        elsewhere = tmp_path / "elsewhere.txt"
        fileio.atomic_write_text(elsewhere, "at once")  # outside the folder: lands at once (a kernel cache)
        assert elsewhere.read_text() == "at once" and not (out / "sub" / "c.csv").exists()
        with fileio.written_together(out / "sub"):  # nested: joins the outer set
            fileio.atomic_write_text(out / "b.json", "new b")
        assert (out / "b.json").read_text() == "earlier b"
    assert snapshot(out) == {"a.png": b"new a", "b.json": b"new b", "sub": "dir", "sub/c.csv": b"new c"}


def test_files_written_together_never_replace_a_link(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    target = tmp_path / "users.png"
    target.write_text("the user's picture")
    (out / "b.png").symlink_to(target)
    (out / "a.png").write_text("earlier a")
    before = snapshot(out)
    with pytest.raises(flexarm.errors.ParameterError, match="'b.png' there is a symbolic link"):
        with fileio.written_together(out):
            fileio.atomic_write_text(out / "a.png", "new a")
            fileio.atomic_write_text(out / "b.png", "new b")
    assert snapshot(out) == before and target.read_text() == "the user's picture"
    (tmp_path / "elsewhere").mkdir()
    (out / "figures").symlink_to(tmp_path / "elsewhere")  # a folder of the set that is a link: not written through
    with pytest.raises(flexarm.errors.ParameterError, match="'figures' there is a symbolic link"):
        with fileio.written_together(out):
            fileio.atomic_write_text(out / "figures" / "c.png", "new c")
    assert list((tmp_path / "elsewhere").iterdir()) == []


def test_a_set_with_a_record_replaces_only_the_files_it_recorded(tmp_path):
    # the record (name -> SHA-256, as run.json's files.sha256) proves which files are flexarm's: the next set replaces
    # them and removes those it does not write again (an earlier set's figure of another r was left beside the new
    # ones), and refuses, writing nothing, a file of the same name that is not as recorded (the user's, or edited)
    out, record = tmp_path / "o", ".flexarm-x.json"

    def write(*names, replaces=True):
        with fileio.written_together(out, record=record, replaces=replaces):
            for name in names:
                fileio.atomic_write_text(out / name, f"new {name}")

    write("a.png", "b.png", "sub/c.png")
    assert json.loads((out / record).read_text())["files"].keys() == {"a.png", "b.png", "sub/c.png"}
    (out / "mine.png").write_text("the user's")
    write("a.png", "b.png", replaces=False)  # stability's maps: the others stay
    assert (out / "sub" / "c.png").is_file()
    write("a.png", "b.png", "sub/c.png")
    write("a.png")
    assert sorted(p.name for p in out.rglob("*") if p.is_file()) == [record, "a.png", "mine.png"]
    (out / "b.png").write_text("the user's b")  # not of the set now: never recorded as this content
    (out / "a.png").write_text("edited by hand")
    before = snapshot(out)
    with pytest.raises(flexarm.errors.ParameterError, match="'a.png', 'b.png' there are not files flexarm can tell"):
        write("a.png", "b.png")
    assert snapshot(out) == before  # nothing landed, no temporary file
    (out / record).write_text("a note of the user's\n")
    with pytest.raises(flexarm.errors.ParameterError, match="is not flexarm's record"):
        write("c.png")
    assert not (out / "c.png").exists()


def test_a_record_cannot_make_flexarm_remove_a_file_outside_its_folder(tmp_path):
    # a record edited to name files elsewhere (or through a link): none of them is removed, whatever its digest
    out, record = tmp_path / "o", ".flexarm-x.json"
    outside = tmp_path / "outside.png"
    outside.write_text("the user's")
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "x.png").write_text("the user's")
    out.mkdir()
    (out / "linked").symlink_to(tmp_path / "elsewhere")
    digest = fileio.file_digest(outside)
    (out / record).write_text(json.dumps({"flexarm_files": 1, "files": {
        "../outside.png": digest, str(outside): digest, "linked/x.png": digest, "a.png": digest}}))
    with fileio.written_together(out, record=record):
        fileio.atomic_write_text(out / "b.png", "new")
    assert outside.read_text() == "the user's" and (tmp_path / "elsewhere" / "x.png").read_text() == "the user's"


def test_shaper_refuses_to_overwrite_a_figure_it_did_not_write(tmp_path, capsys, monkeypatch):
    # a folder shaped before, whose sensitivity.png the user replaced with a picture of their own: refused in one
    # line before any work, the picture and the earlier shaper.json untouched (the folder's marks alone let it be
    # overwritten)
    import flexarm.commands.shaper as shaper

    out = tmp_path / "s"
    argv = ["shaper", "fast", "--type", "zvd", "--out", str(out)]
    assert main(argv) == 0
    (out / "sensitivity.png").write_bytes(b"the user's picture")
    before = snapshot(out)
    capsys.readouterr()
    monkeypatch.setattr(shaper, "shaper_design", lambda config: pytest.fail("designed before the refusal"))
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"flexarm: error: --out {str(out)!r}: 'sensitivity.png' there is not a file flexarm can "
                          "tell it wrote") and err.count("\n") == 1, err  # the command names its option
    assert snapshot(out) == before
    monkeypatch.undo()
    (out / "sensitivity.png").unlink()
    (out / "shaper.json").unlink()  # the record alone still shows the folder is flexarm shaper's
    assert main(argv) == 0 and (out / "sensitivity.png").read_bytes().startswith(b"\x89PNG")


def test_a_set_cut_short_between_two_renames_is_still_known_as_flexarms(tmp_path, monkeypatch):
    # the renames of a set are microseconds apart, but a crash (or an I/O error) between two leaves some files new
    # and some earlier: the record, renamed in first, names both contents, so the next set replaces them all
    out, record = tmp_path / "o", ".flexarm-x.json"

    def write(version):
        with fileio.written_together(out, record=record):
            for name in ("a.png", "b.png"):
                fileio.atomic_write_text(out / name, f"{name} {version}")

    write(1)
    real, renamed = os.replace, []

    def cut_short(src, dst):
        renamed.append(Path(dst).name)
        if len(renamed) == 3:  # the record, a.png, then b.png
            raise OSError(errno.EIO, "Input/output error")
        real(src, dst)

    monkeypatch.setattr(os, "replace", cut_short)
    with pytest.raises(OSError):
        write(2)
    monkeypatch.undo()
    assert renamed == [record, "a.png", "b.png"]
    assert [(out / n).read_text() for n in ("a.png", "b.png")] == ["a.png 2", "b.png 1"]
    write(3)
    assert [(out / n).read_text() for n in ("a.png", "b.png")] == ["a.png 3", "b.png 3"]
    assert not list(out.glob(".*.tmp"))
