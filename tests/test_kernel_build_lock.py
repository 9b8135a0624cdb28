"""Processes that need the same kernel on a cold cache build it once: the others wait for the builder's lock and
load its artefacts (flexarm.compiled.build._build_lock).  The build and the loading are stand-ins here (a real
build is ~10 s of CPU); the lock, the cache records and the re-read after waiting are the real ones."""

import threading
import time

from flexarm.compiled import build


def test_concurrent_first_uses_build_once_and_the_others_load_it(tmp_path, monkeypatch):
    builds = []

    def slow_build(path, text, message, names=("rhs", "kernel"), stream=None):
        builds.append(threading.get_ident())
        time.sleep(0.3)  # long enough for every other thread to arrive and wait
        return {name: (b"\x7fELF-stand-in", f"sym_{name}") for name in names}, []

    monkeypatch.setattr(build, "_build", slow_build)
    monkeypatch.setattr(build, "_load_objects", lambda objects, undefined: {n: 1 for n in objects})
    artefacts = tmp_path / "closed_loop_eom_test_0123456789abcdef.py"
    results, errors = [], []
    before = build.kernel_stats()

    def first_use():
        try:
            results.append(build._load_or_build(artefacts, "text", "compiling {where}", ("rhs", "kernel")))
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=first_use) for _ in range(3)]  # flock excludes per open file: threads too
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    assert not errors and len(results) == 3
    assert len(builds) == 1  # one build; the two waiters found its record after the lock and loaded it
    after = build.kernel_stats()
    assert (after["built"] - before["built"], after["loaded"] - before["loaded"]) == (1, 2)
    assert (tmp_path / "closed_loop_eom_test_0123456789abcdef.json").is_file()
    assert not list(tmp_path.glob(".*.lock"))  # the holder removes its lock file


def test_a_lock_held_too_long_does_not_stop_the_build(tmp_path, monkeypatch, capsys):
    """A holder that never finishes (stopped, or a lock that is never released) costs a waiter the bounded wait,
    then it builds the kernel itself (and leaves the holder's lock file alone)."""
    import fcntl
    import os

    builds = []

    def build_now(path, text, message, names=("rhs", "kernel"), stream=None):
        builds.append(path)
        return {name: (b"\x7fELF-stand-in", f"sym_{name}") for name in names}, []

    monkeypatch.setattr(build, "_build", build_now)
    monkeypatch.setattr(build, "_load_objects", lambda objects, undefined: {n: 1 for n in objects})
    monkeypatch.setattr(build, "BUILD_LOCK_WAIT_S", 0.3)
    artefacts = tmp_path / "closed_loop_eom_test_fedcba9876543210.py"
    lock = tmp_path / ".closed_loop_eom_test_fedcba9876543210.lock"
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    fcntl.flock(fd, fcntl.LOCK_EX)  # the hanging holder
    try:
        t0 = time.monotonic()
        build._load_or_build(artefacts, "text", "compiling {where}", ("rhs", "kernel"))
        waited = time.monotonic() - t0
    finally:
        os.close(fd)
    assert len(builds) == 1 and 0.3 <= waited < 10.0
    assert (tmp_path / "closed_loop_eom_test_fedcba9876543210.json").is_file()
    assert lock.exists()  # the holder's file: not the waiter's to remove
    assert "this one builds it too" in capsys.readouterr().err


def test_a_users_numba_opt_is_part_of_the_build_key_and_its_record(monkeypatch):
    """NUMBA_OPT set by the user replaces the build's optimisation levels for every function: the artefacts' key
    and record (the toolchain) say so, so that code built at O0 is neither taken for nor recorded as the default's."""
    from flexarm.compiled import build

    monkeypatch.delenv("NUMBA_OPT", raising=False)
    default = build._toolchain()
    assert f"O{sorted(build.OPTIMISATION_LEVEL.items())}" in default
    monkeypatch.setenv("NUMBA_OPT", "0")
    user = build._toolchain()
    assert "O'0' (NUMBA_OPT)" in user and user != default


def test_a_ctrl_c_while_the_lock_is_taken_releases_it(tmp_path, monkeypatch):
    """A KeyboardInterrupt right after flock took the lock (before the holder's try) left the descriptor open:
    the lock stayed held by this process, whose next build of the kernel waited BUILD_LOCK_WAIT_S for itself."""
    import fcntl
    import os

    import pytest

    real = fcntl.flock

    def flock_then_ctrl_c(fd, operation):
        real(fd, operation)
        raise KeyboardInterrupt

    artefacts = tmp_path / "closed_loop_eom_test_00112233445566778.py"
    monkeypatch.setattr(fcntl, "flock", flock_then_ctrl_c)
    with pytest.raises(KeyboardInterrupt):
        with build._build_lock(artefacts):
            pass  # pragma: no cover - not reached
    monkeypatch.setattr(fcntl, "flock", real)
    other = os.open(artefacts.with_name(f".{artefacts.stem}.lock"), os.O_RDWR)
    try:
        fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)  # BlockingIOError while this process still held it
    finally:
        os.close(other)
