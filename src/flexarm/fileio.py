"""Atomic writing: a crash never leaves a half-written file, or a folder of two runs, that looks complete.

Files: data go to a temporary file in the destination folder, are flushed to disk, and only then renamed
over the destination (``os.replace`` is atomic on POSIX and Windows).  Folders (a run's outputs):
:func:`staged_folder` writes a fresh temporary sibling folder and swaps it in as a whole, under
:func:`folder_lock`, so a second writer is refused rather than interleaved; :func:`check_output_dir`
tells before any work whether an output folder can be used at all.
"""

from __future__ import annotations

import os
import re
import tempfile
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_open(path, mode: str = "w", encoding: str | None = "utf-8", newline: str | None = None):
    """Open a temporary sibling of ``path`` for writing; rename it to ``path`` only on success."""
    binary = "b" in mode
    with atomic_path(path) as tmp:
        with open(tmp, mode, encoding=None if binary else encoding, newline=None if binary else newline) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())


@contextmanager
def atomic_path(path, suffix: str = ""):
    """A temporary sibling path of ``path`` for a writer that takes a file name (NetCDF, ffmpeg), renamed to
    ``path`` only if the block completes; removed otherwise.  ``suffix`` ends the temporary name (e.g. ``.mp4``,
    for writers that choose the format from it)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp" + suffix, dir=path.parent)
    os.close(fd)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:  # what the writer closed is on disk before the rename
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_open(path, "w") as fh:
        fh.write(text)


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)


# --------------------------------------------------------------------------- output folders


def check_output_dir(path, what: str = "--out") -> Path:
    """Make sure ``path`` can be an output folder before any work is done; return it.

    The folder may exist (as a folder) or not; its nearest existing ancestor must be a writable folder.
    Nothing is created.

    Raises
    ------
    flexarm.errors.ParameterError
        One line naming the folder and why it cannot be used: an existing file, a path under a file, a
        location that is not writable.
    """
    from .errors import ParameterError

    path = Path(path)
    text = str(path)
    if path.exists() and not path.is_dir():
        raise ParameterError(f"{what} {text!r} is an existing file, not a folder: give a folder path")
    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
        if probe.exists() and not probe.is_dir():
            raise ParameterError(f"{what} {text!r} is invalid: {str(probe)!r} is a file, not a folder")
    if probe.exists() and not os.access(probe, os.W_OK | os.X_OK):
        raise ParameterError(f"{what} {text!r} cannot be written: {str(probe)!r} is not writable")
    return path


def _lock_path(folder: Path) -> Path:
    return folder.parent / f".{folder.name}.lock"


_HELD_LOCKS: dict = {}


@contextmanager
def folder_lock(folder):
    """Hold an exclusive lock on output folder ``folder`` while writing it (``.<name>.lock`` beside it).

    The lock is an advisory ``flock`` on a small file next to the folder (not inside it, because the
    folder itself is replaced when a run is written, :func:`staged_folder`); the operating system releases
    it when the process ends, however it ends, so a killed writer never leaves a folder locked.  The lock
    file records the holder's process id for the message.  Re-entrant within one process.

    Raises
    ------
    flexarm.errors.ParameterError
        If another process holds the lock (the message names its process id), or the lock file cannot be
        created.
    """
    from .errors import ParameterError

    folder = Path(folder)
    if folder.is_symlink():
        folder = folder.resolve()
    key = str(folder.absolute())
    if key in _HELD_LOCKS:
        _HELD_LOCKS[key] += 1
        try:
            yield folder
        finally:
            _HELD_LOCKS[key] -= 1
        return
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(_lock_path(folder), os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise ParameterError(f"output folder {str(folder)!r} cannot be used: {exc.strerror or exc}") from None
    try:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows: no advisory locks; the staged move still holds
            fcntl = None
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "unknown"
                raise ParameterError(
                    f"output folder {str(folder)!r} is being written by another flexarm process "
                    f"(pid {holder}): wait for it to finish or choose another --out") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode("ascii"), 0)
        _HELD_LOCKS[key] = 1
        try:
            yield folder
        finally:
            del _HELD_LOCKS[key]
    finally:
        os.close(fd)  # releases the lock


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2 RENAME_EXCHANGE); False where not available."""
    if not hasattr(os, "sched_getaffinity"):  # not Linux
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    AT_FDCWD, RENAME_EXCHANGE = -100, 2
    rc = renameat2(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE)
    return rc == 0


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - some file systems refuse fsync on folders
        pass
    finally:
        os.close(fd)


_STAGE_NAME = re.compile(r"^\.(?P<name>.+)\.(?:stage|old)-[A-Za-z0-9_]{8}$")


def remove_stale_stages(folder) -> None:
    """Remove the temporary folders that a killed writer left beside ``folder`` (``.<name>.stage-*``,
    ``.<name>.old-*``).  Call it only while holding :func:`folder_lock` on ``folder``."""
    import shutil

    folder = Path(folder)
    if not folder.parent.is_dir():
        return
    for entry in folder.parent.iterdir():
        m = _STAGE_NAME.match(entry.name)
        if m and m.group("name") == folder.name and entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)


def _link_into(src: Path, dst: Path) -> None:
    """Hard-link (or, across devices, copy) file or folder ``src`` to ``dst``."""
    import shutil

    def link(a, b):
        try:
            os.link(a, b)
        except OSError:
            shutil.copy2(a, b)

    if src.is_dir() and not src.is_symlink():
        shutil.copytree(src, dst, symlinks=True, copy_function=link)
    elif src.is_symlink():
        os.symlink(os.readlink(src), dst)
    else:
        link(src, dst)


@contextmanager
def staged_folder(folder, keep=()):
    """Write a folder as a whole: yield a fresh temporary sibling, then put it in place of ``folder``.

    On success the temporary folder replaces ``folder`` in one step: on Linux an atomic exchange, so at
    every instant ``folder`` is either the complete old content or the complete new one (elsewhere two
    renames, with the old content kept as ``.<name>.old-*`` for the instant between them); the old content
    is then deleted.  Entries of the old folder named in ``keep`` (files the writer does not own, e.g. a
    user's notes) are carried over as hard links before the exchange.  On failure or Ctrl-C the temporary
    folder is removed and ``folder`` is untouched.  Hold :func:`folder_lock` around it so that two writers
    never interleave.
    """
    import shutil

    folder = Path(folder)
    if folder.is_symlink():  # write where the link points; the link stays
        folder = folder.resolve()
    folder.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_stages(folder)
    stage = Path(tempfile.mkdtemp(prefix=f".{folder.name}.stage-", dir=folder.parent))
    try:
        yield stage
        for name in keep:
            src = folder / name
            if (src.exists() or src.is_symlink()) and not (stage / name).exists():
                _link_into(src, stage / name)
        os.chmod(stage, 0o755)
        _fsync_dir(stage)
        if not folder.exists():
            os.rename(stage, folder)
        elif _exchange(stage, folder):
            shutil.rmtree(stage, ignore_errors=True)  # it now holds the old content
        else:
            old = Path(tempfile.mkdtemp(prefix=f".{folder.name}.old-", dir=folder.parent))
            os.rename(folder, old / folder.name)
            os.rename(stage, folder)
            shutil.rmtree(old, ignore_errors=True)
        _fsync_dir(folder.parent)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
