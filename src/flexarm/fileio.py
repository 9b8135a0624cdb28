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
import time
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path

from .interrupts import deferred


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
    tmp = None
    try:
        # (a Ctrl-C between the temporary file's creation and this try's start left it behind: seen once in
        # test_interrupts' reproduce, a '.findings.json.*.tmp'; held back here, it is raised inside the try)
        with deferred():
            fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp" + suffix, dir=path.parent)
            os.close(fd)
        yield tmp
        with open(tmp, "rb+") as fh:  # what the writer closed is on disk before the rename
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        together = _TOGETHER.get()
        if together is not None and together.holds(path):
            together.add(tmp, path)  # renamed in with the rest of its set (written_together)
        else:
            os.replace(tmp, path)
    except BaseException:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        raise


#: The temporary name :func:`atomic_path` gives the file ``<name>``: ``.<name>.XXXXXXXX.tmp<suffix>`` (``tempfile``'s
#: eight random characters).
_TEMPORARY = re.compile(r"\A\.(?P<name>.+)\.[a-z0-9_]{8}\.tmp(?P<suffix>(?:\.[A-Za-z0-9]+)?)\Z")


def atomic_temporary_of(entry: str) -> str | None:
    """The file whose atomic write (:func:`atomic_path`) the folder entry ``entry`` is the temporary of, or None.

    Parameters
    ----------
    entry : str
        A folder entry's name (no folder), e.g. ``".timeseries.csv.k2f0a_9z.tmp"``.

    Returns
    -------
    str or None
        The destination's name (``"timeseries.csv"``), or None if ``entry`` is not named as such a temporary.
        A process killed while it wrote ``<name>`` leaves its temporary behind under this name; the name alone
        does not prove who made it (the caller must know it was writing ``<name>`` there).
    """
    m = _TEMPORARY.match(entry)
    return m.group("name") if m else None


#: What a :func:`written_together` set's record (its ``record`` file) begins with: the sign that flexarm wrote it.
SET_RECORD_KEY = "flexarm_files"
_SET_RECORD_MAX_BYTES = 1 << 20


class _FileSet:
    """The files of a :func:`written_together` block: each destination path and the temporary file that holds
    its new content until the block ends."""

    def __init__(self, folder: Path, record: str | None = None, replaces: bool = True):
        self.folder = Path(os.path.abspath(folder))
        self.record, self.replaces = record, replaces
        self.pending: dict[Path, str] = {}  # destination -> temporary, in the order they were written

    def holds(self, path) -> bool:
        """Whether ``path`` is in the set's folder (or a folder under it)."""
        path = Path(os.path.abspath(path))
        return path == self.folder or self.folder in path.parents

    def add(self, tmp: str, path) -> None:
        path = Path(os.path.abspath(path))
        earlier = self.pending.pop(path, None)
        self.pending[path] = tmp
        if earlier is not None and earlier != tmp:  # written twice: the last content is the file's
            _unlink_quietly(earlier)

    def _name(self, path: Path) -> str:
        return path.relative_to(self.folder).as_posix()

    def _previous(self, where: str) -> dict | None:
        """The earlier set's record: file name -> the SHA-256 digests it may have (the content it landed with,
        and for a file it replaced or removed, the one before: a crash between two renames leaves either);
        None if there is none."""
        from .errors import ParameterError

        import json
        import stat

        path = self.folder / str(self.record)
        try:
            mode = os.lstat(path).st_mode
        except FileNotFoundError:
            return None
        files = None
        if stat.S_ISREG(mode):
            try:
                with open(path, "rb") as fh:
                    data = json.loads(fh.read(_SET_RECORD_MAX_BYTES + 1)[:_SET_RECORD_MAX_BYTES].decode("utf-8"))
                files = data.get("files") if isinstance(data, dict) and SET_RECORD_KEY in data else None
                earlier = data.get("earlier", {}) if isinstance(files, dict) else None
            except (OSError, ValueError):
                files = earlier = None
        if not (isinstance(files, dict) and isinstance(earlier, dict)
                and all(isinstance(v, str) for v in [*files.values(), *earlier.values()])):
            raise ParameterError(f"{where}: {self.record} there is not flexarm's record "
                                 "of the files it wrote (flexarm does not replace it), and none of the new files was "
                                 "written; move it away or give another output folder")
        return {str(k): {v for v in (files.get(k), earlier.get(k)) if v} for k in {*files, *earlier}}

    def _link_on_the_way(self, parts, itself: bool) -> Path | None:
        """The first symbolic link on the way from the set's folder to the file of relative ``parts`` (the
        folders on the way, and with ``itself`` the file's own name), or None."""
        return next((self.folder.joinpath(*parts[:k]) for k in range(1, len(parts) + itself)
                     if self.folder.joinpath(*parts[:k]).is_symlink()), None)

    def _inside(self, name: str) -> bool:
        """Whether a recorded file name is a file of the set's folder reached through no link: relative, no
        ``..``, no hidden part (a temporary file), no folder on the way that is a symbolic link."""
        parts = name.split("/")
        if name.startswith("/") or any(not p or p.startswith(".") for p in parts):
            return False
        return self._link_on_the_way(parts, itself=False) is None

    def _digest(self, path: Path, digests) -> str | None:
        """The SHA-256 of ``path`` if it is a regular file with one of the recorded ``digests``, else None."""
        import stat

        try:
            if digests and stat.S_ISREG(os.lstat(path).st_mode):
                digest = file_digest(path)
                return digest if digest in digests else None
        except OSError:
            pass
        return None

    def check(self, paths, what: str = "") -> tuple[dict | None, dict]:
        """Refuse destinations ``paths`` the set may not write: a symbolic link, a folder, and (with a
        ``record`` in the folder) an existing file that is not as the record has it; ``what`` names the option
        of the folder in the message (default: "output folder").

        Returns the earlier record (None if there is none) and the SHA-256 of each existing destination."""
        from .errors import ParameterError

        where = f"{what or 'output folder'} {str(self.folder)!r}"
        for path in paths:
            # the file itself, or a folder on the way (a figures/ that is a link: the files would go where it points)
            linked = self._link_on_the_way(self._name(path).split("/"), itself=True)
            if linked is not None:
                raise ParameterError(f"{where}: {self._name(linked)!r} there is a symbolic link: flexarm neither "
                                     "writes through nor replaces a link it did not make, and wrote none of its files; "
                                     "remove the link or give another output folder")
            if path.is_dir():
                raise ParameterError(f"{where}: {self._name(path)!r} there is a folder, where flexarm writes a file "
                                     "(it wrote none of its files); move it away or give another output folder")
        if self.record is None:
            return None, {}
        previous = self._previous(where)
        existing = {self._name(p): p for p in paths if os.path.lexists(p)}
        if previous is None:  # a new folder, or one written before records (its marks let it be written)
            import stat

            return None, {n: file_digest(p) for n, p in existing.items() if stat.S_ISREG(os.lstat(p).st_mode)}
        earlier = {n: self._digest(p, previous.get(n)) for n, p in existing.items()}
        foreign = [n for n, digest in earlier.items() if digest is None]
        if foreign:
            one = len(foreign) == 1
            shown = ", ".join(repr(n) for n in foreign[:3]) + (", …" if len(foreign) > 3 else "")
            raise ParameterError(f"{where}: {shown} there {'is not a file' if one else 'are not files'} flexarm can "
                                 "tell it wrote (yours, or changed since flexarm wrote it), and none of the new "
                                 "files was written: flexarm overwrites only its own outputs; move "
                                 f"{'it' if one else 'them'} away or give another output folder")
        return previous, earlier

    def land(self) -> None:
        """Rename every temporary file over its destination, with Ctrl-C held back (microseconds a file).

        A destination that is a symbolic link is refused before any file lands: flexarm neither writes through
        nor replaces a link it did not make.  With a ``record``: an existing destination must be the file the
        earlier set recorded (its SHA-256), else the set is refused (a file of the user's, or one changed since);
        the earlier set's files not written again are removed if they are still as recorded (``replaces``); and
        the record of the new set (each file's SHA-256, and the one it replaced) lands with it, first."""
        stale: list[Path] = []
        kept: dict = {}
        previous, earlier = self.check(list(self.pending))
        if self.record is not None:
            names = {self._name(p) for p in self.pending}
            if previous is not None:
                others = {n: self._digest(self.folder / n, d) for n, d in previous.items()
                          if n not in names and self._inside(n)}
                others = {n: d for n, d in others.items() if d is not None}
                if self.replaces:
                    stale = [self.folder / n for n in others]
                    earlier.update(others)
                else:  # they stay, and stay recorded as flexarm's
                    kept = others
            import json

            files = {self._name(p): file_digest(t) for p, t in self.pending.items()}
            text = json.dumps({SET_RECORD_KEY: 1, "files": {**kept, **files}, "earlier": earlier}, indent=1) + "\n"
            token = _TOGETHER.set(self)
            try:
                atomic_write_text(self.folder / self.record, text)
            finally:
                _TOGETHER.reset(token)
            # renamed in first: a crash between two renames leaves files that are each the new or the earlier one,
            # both of which the record names, so the next set still knows them as flexarm's
            record = Path(os.path.abspath(self.folder / self.record))
            self.pending = {record: self.pending.pop(record), **self.pending}
        with deferred():
            parents = []
            for path, tmp in list(self.pending.items()):
                os.replace(tmp, path)
                del self.pending[path]
                if path.parent not in parents:
                    parents.append(path.parent)
            for path in stale:  # the earlier set's, as it recorded them (checked just above)
                _unlink_quietly(path)
        for parent in parents:
            _fsync_dir(parent)

    def discard(self) -> None:
        """Remove the temporary files not renamed in: the destinations keep what they held."""
        for tmp in self.pending.values():
            _unlink_quietly(tmp)
        self.pending.clear()


def _unlink_quietly(path) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


_TOGETHER: ContextVar[_FileSet | None] = ContextVar("flexarm_written_together", default=None)


@contextmanager
def written_together(folder, record: str | None = None, replaces: bool = True):
    """Make the files written atomically into ``folder`` in this block land together, as it ends.

    Every file that :func:`atomic_path` (so :func:`atomic_open`, :func:`atomic_write_text`,
    :func:`atomic_write_bytes`, the figures' PNGs, NetCDF files) writes into ``folder`` or a folder under it
    while the block runs is kept in its temporary file; when the block completes, all of them are renamed over
    their destinations at once, with Ctrl-C held back (:func:`flexarm.interrupts.deferred`).  A block that
    raises (a failure, a Ctrl-C) removes them instead, and the folder keeps every file it held before: a
    command's figures, tables and pages are either all of the new result or all of the old one, never a mix of
    two runs.  Files written elsewhere (a kernel cache) land at once, as outside the block.  A file read back
    in the block (a page that embeds its figures) is read where it is now: :func:`current_path`.  Nested
    blocks join the outermost one (its ``record``).

    ``record`` names a file in ``folder`` (e.g. ``.flexarm-validate.json``) that lists the set's files with
    their SHA-256, as a run's ``run.json`` does: the next set of that record replaces a file only if it is the
    one recorded (a file of the user's of the same name, or one edited since, is refused: ParameterError, and
    nothing lands), and removes the earlier set's files it does not write again (``replaces``; only as they were
    recorded), so that none of them is left beside the new set.  Without a record in the folder (a new folder,
    or one written before records), the files are replaced as the folder's marks allowed
    (:func:`check_output_dir`).

    Parameters
    ----------
    folder : path-like
        The output folder whose files belong together.
    record : str, optional
        File name of the set's record in ``folder``; None: no record, no check of the files replaced.
    replaces : bool
        Whether the set replaces the earlier set of its record as a whole (its other files are removed); False
        for sets whose files stand each for itself (stability maps of other parameters stay).

    Yields
    ------
    None
        The block writes its files as it would without it.

    Raises
    ------
    flexarm.errors.ParameterError
        A destination that is a symbolic link, or (with a ``record``) a file flexarm cannot prove it wrote.
    """
    if _TOGETHER.get() is not None:
        yield
        return
    files = _FileSet(Path(folder), record, replaces)
    token = _TOGETHER.set(files)
    try:
        try:
            yield
        finally:
            _TOGETHER.reset(token)
        files.land()
    except BaseException:
        files.discard()
        raise


def check_set_files(folder, record: str, names, what: str = "folder") -> None:
    """Refuse, before any work, a :func:`written_together` set of ``record`` that could not land in ``folder``.

    The check the set makes as it ends, made for the file names known in advance: none may be a symbolic link
    or a folder, and with the set's record in ``folder`` each existing one must be the file recorded (a file of
    the user's of that name, or one changed since, is refused).  A folder that does not exist passes.

    Parameters
    ----------
    folder : path-like
        The output folder.
    record : str
        File name of the set's record in ``folder`` (e.g. ``.flexarm-validate.json``).
    names : iterable of str
        The files the set will write, relative to ``folder`` (``figures/tip_error.png``).
    what : str
        How the caller gave the folder, for the message: the keyword (``"folder"`` by default) or a command's
        option (``"--out"``, which every command passes).

    Raises
    ------
    flexarm.errors.ParameterError
        One line naming the folder and the file.
    """
    folder = Path(folder)
    if folder.is_dir():
        _FileSet(folder, record).check([Path(os.path.abspath(folder / n)) for n in names], what)


def current_path(path) -> Path:
    """Where the content last written to ``path`` is now.

    Its temporary file while a :func:`written_together` block holds it back, else ``path`` itself.

    Parameters
    ----------
    path : path-like
        A file's destination.

    Returns
    -------
    pathlib.Path
        The file to read for ``path``'s newest content.
    """
    together = _TOGETHER.get()
    if together is not None:
        tmp = together.pending.get(Path(os.path.abspath(path)))
        if tmp is not None:
            return Path(tmp)
    return Path(path)


def atomic_write_text(path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_open(path, "w") as fh:
        fh.write(text)


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)


def writable_folder(folder) -> bool:
    """Whether files can be created in ``folder`` (made if missing): tried with a probe file, not guessed from
    permission bits (which a read-only file system, or root, makes wrong)."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".probe.", suffix=".tmp", dir=folder)
        os.close(fd)
        os.unlink(probe)
        return True
    except OSError:
        return False


#: Private temporary folders this process made (:func:`private_temporary_folder`): (the maker's pid, path).
_PRIVATE_FOLDERS: list[tuple[int, str]] = []


def private_temporary_folder(prefix: str) -> Path:
    """A new folder in the temporary folder (``$TMPDIR``, else ``/tmp``) that only this user can enter, removed
    with everything in it when this process ends.

    For what flexarm would cache but cannot (a read-only cache folder): the generated equations and the compiled
    kernels it builds.  They stay until the process ends, not only until they are loaded: a kernel's part is
    built later from the kernel's source beside it, and the equations' file is read again for another kernel
    variant.  The folder is removed at interpreter exit (``atexit``) by the process that made it only: a forked
    child (a sweep's or a Dask worker) inherits the list and the handler, but may still be using its parent's
    folder while the parent runs, and leaves it to the parent.  The loaded machine code does not need the files
    (it is read into memory and linked there) and neither does an imported module.  A process killed by a
    signal Python does not handle (SIGKILL, SIGTERM) leaves its folder behind, as before.

    Parameters
    ----------
    prefix : str
        The start of the folder's name (e.g. ``flexarm-compiled-``); :func:`tempfile.mkdtemp` adds a random
        part and makes it with mode 0700, refusing a name that exists.

    Returns
    -------
    pathlib.Path
        The new, empty folder.
    """
    with deferred():  # (a Ctrl-C between its creation and its registration would leave it behind)
        path = tempfile.mkdtemp(prefix=prefix)
        if not _PRIVATE_FOLDERS:
            import atexit

            atexit.register(remove_private_folders)
        _PRIVATE_FOLDERS.append((os.getpid(), path))
    return Path(path)


def is_private_temporary(folder) -> bool:
    """Whether ``folder`` is one that :func:`private_temporary_folder` made (and this process's exit removes)."""
    return any(str(folder) == path for _, path in _PRIVATE_FOLDERS)


def remove_private_folders() -> None:
    """Remove the folders :func:`private_temporary_folder` made in this process (run at its exit).

    A folder made by another process (this one's parent, before a fork) stays.  Only a real folder is removed,
    never a link put in its place (``shutil.rmtree`` refuses one, and on Linux removes the contents through file
    descriptors, so a link inside is removed, not followed).
    """
    import shutil

    pid = os.getpid()
    for owner, path in list(_PRIVATE_FOLDERS):
        if owner != pid:
            continue
        shutil.rmtree(path, ignore_errors=True)
        _PRIVATE_FOLDERS.remove((owner, path))


# --------------------------------------------------------------------------- output folders


def check_replaceable(path, what: str, ours, kind: str) -> Path:
    """Make sure the output file ``path`` may be written: not a symbolic link (flexarm neither writes through
    nor replaces a link it did not make), and, if it exists, a file ``ours(path)`` recognises as one flexarm
    wrote (an earlier export, viewer or video: each carries flexarm's mark), never a file of the user's.

    Parameters
    ----------
    path : path-like
        The file to write.
    what : str
        The option that named it, for the message (e.g. ``"--out"``).
    ours : callable
        ``ours(path) -> bool``: whether the existing file is one flexarm wrote.
    kind : str
        What flexarm writes there, for the message (e.g. ``"an FMU"``).

    Raises
    ------
    flexarm.errors.ParameterError
        One line naming the file and why it is not written.
    """
    from .errors import ParameterError

    path = Path(path)
    if path.is_symlink():
        raise ParameterError(f"{what} {str(path)!r} is a symbolic link: flexarm neither writes through nor replaces a "
                             "link it did not make; give the path of the file itself")
    if path.exists() and not path.is_dir():
        try:
            mine = path.is_file() and bool(ours(path))
        except OSError:  # unreadable: not provably ours
            mine = False
        if not mine:
            raise ParameterError(f"{what} {str(path)!r} exists and is not {kind} flexarm wrote: flexarm overwrites "
                                 "only its own outputs; give another file name, or move that file away")
    return path


def file_starts_with_mark(path, mark: bytes, head: int = 65536) -> bool:
    """Whether ``mark`` occurs in the first ``head`` bytes of the file ``path`` (flexarm's outputs carry one)."""
    with open(path, "rb") as fh:
        return mark in fh.read(head)


def check_output_dir(path, what: str = "path", replaced: bool = False, marks=None, writer: str = "", *,
                     given=None) -> Path:
    """Make sure ``path`` can be an output folder before any work is done; return it.

    The folder may exist (as a folder) or not; its nearest existing ancestor must be a writable folder.
    ``replaced``: the folder is replaced as a whole (a run folder, :func:`staged_folder`), so it can be neither
    the current folder nor one that holds it.  ``marks``: the folder is shared, written file by file (a
    sweep's, a design's): an existing folder that holds anything must hold one of these (glob patterns relative
    to it, e.g. ``"sweep.json"``, ``"nominal/sweep.json"``), the sign that ``writer`` (e.g. ``"flexarm sweep"``)
    wrote it before; a folder of the user's files or of another command's output is refused, since the writer
    would overwrite the files it names as its own (:func:`foreign_entries`).  ``what``: how the caller gave
    ``path``, for the messages (the keyword, ``"path"`` by default; a command passes its option, ``"--out"``,
    through :func:`flexarm.commands.output_folder`).  Nothing is created.

    Raises
    ------
    flexarm.errors.ParameterError
        One line naming the folder and why it cannot be used: an existing file, a path under a file, a
        loop of symbolic links, a link to nothing, a location that is not writable, the current folder for ``replaced``, a folder
        of other files for ``marks``.  ``given``: the path the caller was given, when ``path`` is its folder (an
    output file's): the messages name it (``--out 'x/page.html' cannot be written: 'x' is not writable``).
    """
    import errno

    from .errors import ParameterError

    path = Path(path)
    text = str(path if given is None else given)
    try:
        os.stat(path)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ParameterError(f"{what} {text!r} is invalid: its symbolic links form a loop") from None
        if exc.errno == errno.ENAMETOOLONG:
            raise ParameterError(f"{what} {text!r} is invalid: the path is too long") from None
    if path.exists() and not path.is_dir():
        raise ParameterError(f"{what} {text!r} is an existing file, not a folder: give a folder path")
    probe = path
    while not probe.exists():
        if probe.is_symlink():  # (a run made the folder it names, on a disk not mounted say; a plan's FileExistsError)
            where = f"{text!r} is" if probe == path and given is None else \
                f"{text!r} cannot be written: {str(probe)!r} is"
            raise ParameterError(f"{what} {where} a symbolic link to {os.readlink(probe)!r}, which does not exist: "
                                 f"flexarm makes no folder where a link points; create that folder, or give another "
                                 f"{what}")
        if probe.parent == probe:
            break
        probe = probe.parent
        if probe.exists() and not probe.is_dir():
            raise ParameterError(f"{what} {text!r} is invalid: {str(probe)!r} is a file, not a folder")
    if probe.exists() and not (os.access(probe, os.W_OK | os.X_OK) and _can_create_in(probe)):
        raise ParameterError(f"{what} {text!r} cannot be written: {str(probe)!r} is not writable")
    if replaced and path.is_dir():
        real, here = os.path.realpath(path), os.path.realpath(os.getcwd())
        if here == real or here.startswith(real.rstrip(os.sep) + os.sep) or real == os.path.dirname(real):
            raise ParameterError(f"{what} {text!r} is the current folder or holds it: a run replaces its folder as "
                                 "a whole, so run flexarm from outside that folder")
    if marks is not None and path.is_dir():
        foreign, who = foreign_entries(path, marks), writer or "flexarm"
        if foreign:
            shown = ", ".join(repr(e) for e in foreign[:3]) + (", …" if len(foreign) > 3 else "")
            raise ParameterError(f"{what} {text!r} holds files that {who} did not write ({shown}): {who} writes only "
                                 "into a new or empty folder, or one it wrote before (holding "
                                 f"{marks[0]}), never among other files; give another {what}")
    return path


def _can_create_in(folder: Path) -> bool:
    """Whether a file can be created in the existing folder ``folder``: tried with a probe file, removed at once
    (root passes ``os.access`` for /sys, /proc and folders of a file system that refuses files)."""
    try:
        fd, name = tempfile.mkstemp(prefix=".probe.", suffix=".tmp", dir=folder)
    except OSError:
        return False
    os.close(fd)
    try:
        os.unlink(name)
    except OSError:  # pragma: no cover - created but not removable: still writable
        pass
    return True


def _flexarm_temporary(name: str) -> bool:
    """Whether a folder entry is one of flexarm's own hidden files: an atomic write's temporary, a lock file,
    a staged run folder."""
    return name.startswith(".") and (name.endswith(".tmp") or name == ".lock" or bool(_LOCK_FILE.match(name))
                                     or bool(_STAGE_NAME.match(name)))


def foreign_entries(folder, marks) -> list[str]:
    """The entries of the existing folder ``folder`` that make it not a writer's own: all of them (sorted; the
    writer's hidden temporaries and locks aside) unless one of ``marks`` (glob patterns relative to ``folder``)
    names a real file or folder in it (not a symbolic link), the writer's sign that it wrote the folder; [] for
    an empty folder or one with a mark."""
    folder = Path(folder)
    try:
        entries = sorted(e.name for e in folder.iterdir() if not _flexarm_temporary(e.name))
    except OSError:
        return []
    if not entries:
        return []
    for mark in marks:
        for found in folder.glob(mark):
            if not found.is_symlink() and (found.is_file() or found.is_dir()):
                return []
    return entries


def _lock_path(folder: Path) -> Path:
    return folder.parent / f".{folder.name}.lock"


#: How many lock-file names an output folder has: ``.<name>.lock``, then ``.<name>.lock2`` … while the earlier
#: names are taken by something that is not flexarm's (a link, a folder, a file of other content), which
#: flexarm leaves as it is.  Every writer walks the same names in the same order, so two writers of one folder
#: still meet at the same lock file.
_LOCK_NAMES = 4
_LOCK_FILE = re.compile(r"\A\.(?P<name>.+)\.lock(?P<k>[2-9])?\Z")


def _lock_paths(folder: Path) -> list[Path]:
    return [_lock_path(folder)] + [folder.parent / f".{folder.name}.lock{k}" for k in range(2, _LOCK_NAMES + 1)]


class _ForeignLockFile(Exception):
    """A lock-file name beside the output folder is taken by something that is not flexarm's lock file."""


#: What a lock file of :func:`folder_lock` holds: its writer's pid, then the temporary folders (beside the
#: output folder) that writer made, one a line, recorded *before* each is made, so that the next writer removes
#: a killed one's leftovers and nothing else.  Files of flexarm 0.x before this format held the pid alone.
_LOCK_HEADER = "flexarm lock: pid "
_LOCK_TEXT = re.compile(r"\A(?:flexarm lock: pid )?(?P<pid>\d{1,10})\n?(?P<made>(?:(?:stage|old) [^\n/]+\n)*)\Z")
_LOCK_MAX_BYTES = 4096


class _HeldLock:
    """A lock this process holds: its file descriptor and the temporary folders it recorded."""

    def __init__(self, fd: int, path: Path, folder: Path):
        self.fd, self.path, self.folder, self.count = fd, path, folder, 1
        self.made: list[str] = []

    def record(self, kind: str, name: str) -> None:
        """Write ``kind name`` into the lock file (and to disk) before that folder is made."""
        line = f"{kind} {name}\n".encode()
        os.pwrite(self.fd, line, os.fstat(self.fd).st_size)
        os.fsync(self.fd)
        self.made.append(name)


_HELD_LOCKS: dict = {}


def _lock_error(folder: Path, why: str):
    from .errors import ParameterError

    return ParameterError(f"output folder {str(folder)!r} cannot be used: {why}")


def _open_lock_file(path: Path, folder: Path) -> tuple[int, bool]:
    """Open lock file ``path``, never through a link: (descriptor, whether this call created it).

    A new file is created with ``O_EXCL`` (which never follows a link, dangling or not); an existing one is
    opened with ``O_NOFOLLOW`` and must be a regular file."""
    flags = os.O_RDWR | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    name = repr(path.name)
    for _ in range(100):  # another writer may remove a stale file between the two opens
        try:
            return os.open(path, flags | os.O_CREAT | os.O_EXCL, 0o644), True
        except FileExistsError:
            pass
        except OSError as exc:
            raise _lock_error(folder, f"its lock file {name} cannot be created ({exc.strerror or exc})") from None
        if path.is_symlink():
            raise _ForeignLockFile(f"{name} beside it is a symbolic link, not flexarm's lock file (flexarm does "
                                   "not follow it)")
        try:
            fd = os.open(path, flags | getattr(os, "O_NONBLOCK", 0))
        except FileNotFoundError:
            continue
        except OSError as exc:
            raise _ForeignLockFile(f"{name} beside it cannot be opened as flexarm's lock file "
                                   f"({exc.strerror or exc})") from None
        import stat

        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise _ForeignLockFile(f"{name} beside it is not a regular file, so not flexarm's lock file")
        return fd, False
    raise _lock_error(folder, f"its lock file {name} keeps disappearing")  # pragma: no cover


def _read_lock(fd: int) -> str | None:
    """The text of a lock file if it is one of flexarm's (:data:`_LOCK_TEXT`), else None."""
    size = os.fstat(fd).st_size
    if size > _LOCK_MAX_BYTES:
        return None
    try:
        text = os.pread(fd, size, 0).decode("ascii")
    except UnicodeDecodeError:
        return None
    return text if text == "" or _LOCK_TEXT.match(text) else None


def _stage_names(folder: Path, text: str) -> list[str]:
    """The temporary folders a lock file's text records for ``folder`` (names of the form
    ``.<name>.stage-XXXXXXXX`` / ``.<name>.old-XXXXXXXX`` only)."""
    m = _LOCK_TEXT.match(text)
    names = []
    for line in (m.group("made").splitlines() if m else []):
        name = line.partition(" ")[2]
        if _STAGE_NAME.match(name) and _STAGE_NAME.match(name).group("name") == folder.name:
            names.append(name)
    return names


def _remove_recorded(folder: Path, names) -> bool:
    """Remove the recorded temporary folders ``names`` beside ``folder`` (real folders only, never a link);
    True if none is left."""
    import shutil
    import stat

    left = False
    for name in names:
        path = folder.parent / name
        try:
            mode = os.lstat(path).st_mode
        except FileNotFoundError:
            continue
        if stat.S_ISDIR(mode):
            shutil.rmtree(path, ignore_errors=True)
        left = left or os.path.lexists(path)
    return not left


def _same_file(fd: int, path: Path) -> bool:
    try:
        a, b = os.fstat(fd), os.lstat(path)
    except FileNotFoundError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def lock_holder(folder) -> int | None:
    """The process id recorded in the lock file of output folder ``folder``, or None (no lock file, or not
    one of flexarm's).  Says nothing about whether that process still holds it."""
    for path in _lock_paths(Path(folder)):
        try:
            fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
        except OSError:
            continue
        try:
            text = _read_lock(fd)
        finally:
            os.close(fd)
        m = _LOCK_TEXT.match(text or "")
        if m:
            return int(m.group("pid"))
    return None


def _take_lock_file(path: Path, folder: Path, what: str = "folder") -> tuple[int, bool]:
    """Take the ``flock`` of lock file ``path`` for output folder ``folder`` and write this process's pid into
    it: (descriptor, whether this call created the file).  Raises :class:`_ForeignLockFile` if ``path`` is not
    flexarm's, ParameterError if another process holds it (its remedy names ``what``, as :func:`folder_lock`)."""
    import fcntl

    from .errors import ParameterError

    while True:
        fd, created = _open_lock_file(path, folder)
        for attempt in range(4):  # another process may hold it for an instant (remove_stale_locks' look)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except OSError:
                if attempt < 3:
                    time.sleep(0.05)
        else:
            m = _LOCK_TEXT.match(_read_lock(fd) or "")
            os.close(fd)
            raise ParameterError(
                f"output folder {str(folder)!r} is being written by another flexarm process "
                f"(pid {m.group('pid') if m else 'unknown'}): wait for it to finish or choose another {what}") from None
        if _same_file(fd, path):
            break
        os.close(fd)  # a writer released it and removed the file meanwhile: take the lock of the path's file
    try:
        text = "" if created else _read_lock(fd)
        if text is None:
            raise _ForeignLockFile(f"{path.name!r} beside it is not flexarm's lock file (a file of other content)")
        _remove_recorded(folder, _stage_names(folder, text))  # what a killed writer left
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{_LOCK_HEADER}{os.getpid()}\n".encode("ascii"), 0)
    except BaseException:
        if created:
            _unlink_if_same(fd, path)
        os.close(fd)
        raise
    return fd, created


@contextmanager
def folder_lock(folder, *, what: str = "folder"):
    """Hold an exclusive lock on output folder ``folder`` while writing it (``.<name>.lock`` beside it).

    The lock is an advisory ``flock`` on a small file next to the folder (not inside it, because the
    folder itself is replaced when a run is written, :func:`staged_folder`); the operating system releases
    it when the process ends, however it ends, so a killed writer never leaves a folder locked.  The lock
    file records the holder's process id (for the message) and the temporary folders the holder makes
    beside ``folder``; the next holder removes those a killed writer left, and nothing else.  The file is
    created without following links (``O_EXCL``; an existing one is opened with ``O_NOFOLLOW`` and must hold
    a lock's text), and removed again when the lock is released.  Re-entrant within one process.

    Raises
    ------
    flexarm.errors.ParameterError
        If another process holds the lock (the message names its process id), or the lock file cannot be
        created, or every one of the lock's names (``.<name>.lock``, ``.<name>.lock2`` … ``.<name>.lock4``)
        is taken by something that is not flexarm's (a link, a folder, a file of other content: left as it is;
        the first name free or flexarm's is the lock).

    ``what``: how the caller gave ``folder``, for the remedy of those messages (``… or choose another folder``):
    the keyword by default; a library function passes its own keyword (``out_dir``), a command its option
    (``--out``).
    """
    folder = Path(folder)
    if folder.is_symlink():
        folder = folder.resolve()
    key = str(folder.absolute())
    if key in _HELD_LOCKS:
        # (the holder object, not the dict: a Ctrl-C between this generator's yield and the with-statement's entry
        # leaves it suspended until the garbage collector closes it, after the outer lock removed its key, and
        # the lookup printed a KeyError on the way out of an interrupted `flexarm reproduce`)
        outer = _HELD_LOCKS[key]
        outer.count += 1
        try:
            yield folder
        finally:
            outer.count -= 1
        return
    try:
        import fcntl  # noqa: F401 (used by _take_lock_file)
    except ImportError:  # pragma: no cover - Windows: no advisory locks; the staged move still holds
        yield folder
        return
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _lock_error(folder, exc.strerror or str(exc)) from None
    foreign, held = [], None
    try:
        # Ctrl-C held back from the lock file's creation to its holder's record: one that landed in between left
        # the file beside the folder and its descriptor open, so that the folder stayed locked by this process
        # (a library's caller, a notebook, was told another flexarm process was writing it)
        with deferred():
            for path in _lock_paths(folder):
                try:
                    fd, created = _take_lock_file(path, folder, what)
                    break
                except _ForeignLockFile as exc:
                    foreign.append(str(exc))
            else:
                raise _lock_error(folder, "; ".join(foreign) + "; flexarm leaves these as they are: remove one or "
                                          f"choose another {what}")
            held = _HELD_LOCKS[key] = _HeldLock(fd, path, folder)
        remove_stale_locks(folder.parent)  # left beside other folders by killed writers and older flexarm
        yield folder
    finally:
        if held is not None:  # (else no lock was taken: the error or the interrupt goes on)
            del _HELD_LOCKS[key]
            try:
                # the file goes with the lock unless a temporary folder of this writer is still there to remove
                if _remove_recorded(folder, held.made):
                    _unlink_if_same(held.fd, held.path)
            finally:
                os.close(held.fd)  # releases the lock


def _unlink_if_same(fd: int, path: Path) -> None:
    if _same_file(fd, path):
        try:
            os.unlink(path)
        except OSError:  # pragma: no cover - a read-only folder: the file stays, and is reused
            pass


def remove_stale_locks(parent) -> list[Path]:
    """Remove the lock files of :func:`folder_lock` that nobody holds in folder ``parent`` (left by a killed
    writer, or by flexarm versions that kept them), with the temporary folders they record; returns what was
    removed.  Only files flexarm can tell are its own: ``.<name>.lock`` holding a lock's text, beside a folder
    ``<name>`` or recording its temporary folders, and not locked by any process."""
    import fcntl

    parent = Path(parent)
    removed = []
    try:
        entries = [(e, m.group("name")) for e in parent.iterdir() if (m := _LOCK_FILE.match(e.name))]
    except OSError:
        return removed
    for path, name in entries:
        if not name or path.is_symlink():
            continue
        folder = parent / name
        if str(folder.absolute()) in _HELD_LOCKS:
            continue
        try:
            fd = os.open(path, os.O_RDWR | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
        except OSError:
            continue
        try:
            import stat

            if not stat.S_ISREG(os.fstat(fd).st_mode):
                continue
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                continue  # held: a writer is at work
            text = _read_lock(fd)
            recorded = _stage_names(folder, text) if text is not None else []
            if text is None or not (text.startswith(_LOCK_HEADER) or recorded or (folder / "run.json").is_file()):
                continue  # not recognisably flexarm's
            if _remove_recorded(folder, recorded) and _same_file(fd, path):
                os.unlink(path)
                removed.append(path)
        finally:
            os.close(fd)
    return removed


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


def _new_sibling(folder: Path, kind: str) -> Path:
    """A fresh temporary sibling of ``folder`` (``.<name>.<kind>-XXXXXXXX``), recorded in the lock file that this
    process holds on ``folder`` before it is made (so that only a folder flexarm made is ever removed as
    such); made empty for ``kind = "stage"``, only named for ``"old"`` (a rename target)."""
    import secrets
    import string

    held = _HELD_LOCKS.get(str(folder.absolute()))
    letters = string.ascii_letters + string.digits
    for _ in range(100):
        name = f".{folder.name}.{kind}-" + "".join(secrets.choice(letters) for _ in range(8))
        path = folder.parent / name
        if os.path.lexists(path):
            continue
        if held is not None:
            held.record(kind, name)
        if kind == "stage":
            try:
                os.mkdir(path, 0o700)
            except FileExistsError:  # pragma: no cover - made meanwhile by someone else
                continue
        return path
    raise FileExistsError(f"no free temporary name beside {folder}")  # pragma: no cover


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
def staged_folder(folder, keep=(), on_swapped=None, *, what: str = "folder"):
    """Write a folder as a whole: yield a fresh temporary sibling, then put it in place of ``folder``.

    On success the temporary folder replaces ``folder`` in one step: on Linux an atomic exchange, so at
    every instant ``folder`` is either the complete old content or the complete new one (elsewhere two
    renames, with the old content kept as ``.<name>.old-*`` for the instant between them); the old content
    is then deleted.  Entries of the old folder named in ``keep`` (files the writer does not own, e.g. a
    user's notes) are carried over as hard links before the exchange.  On failure or Ctrl-C before the
    exchange the temporary folder is removed and ``folder`` is untouched.  The exchange and ``on_swapped()``
    (called right after it, e.g. to note that the new content is in place) happen with Ctrl-C held back
    (:func:`flexarm.interrupts.deferred`), so an interrupt is seen either before the new content is in place
    or after it is and noted, never in between.  Holds :func:`folder_lock` on ``folder`` (re-entrant), which
    records the temporary folders: a killed writer's are removed by the next one, and no other folder is.
    ``what``: how the caller gave ``folder``, for the lock's messages (:func:`folder_lock`).
    """
    import shutil

    from . import interrupts

    folder = Path(folder)
    if folder.is_symlink():  # write where the link points; the link stays
        folder = folder.resolve()
    with folder_lock(folder, what=what):
        stage = _new_sibling(folder, "stage")
        swapped = False
        try:
            yield stage
            for name in keep:
                src = folder / name
                if (src.exists() or src.is_symlink()) and not (stage / name).exists():
                    _link_into(src, stage / name)
            os.chmod(stage, 0o755)
            _fsync_dir(stage)
            with interrupts.deferred():
                if not folder.exists():
                    os.rename(stage, folder)
                    leftover = None
                elif _exchange(stage, folder):
                    leftover = stage  # it now holds the old content
                else:
                    leftover = _new_sibling(folder, "old")
                    os.rename(folder, leftover)
                    try:
                        os.rename(stage, folder)
                    except BaseException:
                        os.rename(leftover, folder)
                        raise
                swapped = True
                if on_swapped is not None:
                    on_swapped()
            if leftover is not None:
                shutil.rmtree(leftover, ignore_errors=True)
            _fsync_dir(folder.parent)
        except BaseException:
            if not swapped:
                shutil.rmtree(stage, ignore_errors=True)
            raise


def file_digest(path) -> str:
    """SHA-256 of a file's content (hex), as ``run.json`` → ``files.sha256`` and ``fit.json`` record it."""
    import hashlib

    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
