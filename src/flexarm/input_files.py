"""Reading the files a user hands to flexarm: regular files only, and never more than a stated size.

Every file flexarm reads because a user named it — a scenario or sweep TOML file, a reference table, a run
folder's ``run.json`` and samples — goes through :func:`read_bytes` (or :func:`read_text`), so that

- a named pipe (FIFO), a device (``/dev/zero``, a terminal), a socket or a folder is refused at once, with
  what it is, instead of a read that waits forever for a writer or runs until memory is gone (the file is
  opened non-blocking, so not even the ``open`` of a FIFO waits);
- a symbolic-link loop, a missing file or one without read permission is one line saying so;
- a regular file larger than the limit of its kind is refused before it is read, naming the limit, and a file
  that grows while it is read is cut off at the limit (and refused) rather than followed.

:func:`check_folder` does the same for a folder the user names (a run folder, a sweep's results).  Messages
name the path and what is wrong with it; they never quote the file's content.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from .errors import ParameterError, format_value

__all__ = ["read_bytes", "read_lines", "read_text", "check_file", "check_folder", "kind_of", "shown_path", "MiB"]

MiB = 1 << 20
_CHUNK = 1 << 20


_KINDS = ((stat.S_ISREG, "a regular file"), (stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a named pipe (FIFO)"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def kind_of(mode: int) -> str:
    """What a file of ``st_mode`` ``mode`` is, in words ("a named pipe (FIFO)", "a folder", …)."""
    return next((words for test, words in _KINDS if test(mode)), "not a regular file")


def shown_path(path) -> str:
    """A path as messages show it: quoted, whole (a path is what the user typed; cutting it would hide which
    file), but never more than the longest path the system allows."""
    text = os.fspath(path)
    text = text if isinstance(text, str) else os.fsdecode(text)
    return repr(text) if len(text) <= 4096 else format_value(text)



def _os_error(what: str, path, exc: OSError) -> ParameterError:
    if exc.errno == errno.ELOOP:
        why = "a symbolic link loop (the links never reach a file)"
    elif exc.errno == errno.ENOENT:
        why = "does not exist"
    elif exc.errno == errno.ENOTDIR:
        why = "does not exist (a part of the path is a file, not a folder)"
    elif exc.errno in (errno.EACCES, errno.EPERM):
        why = "cannot be read (permission denied)"
    else:
        why = f"cannot be read ({exc.strerror or exc})"
    return ParameterError(f"{what} {shown_path(path)}: {why}")


def _stat(path, what: str) -> os.stat_result:
    """``os.stat(path)`` (links followed), an OSError said in one line."""
    try:
        return os.stat(path)
    except OSError as exc:
        raise _os_error(what, path, exc) from None


def _size_text(n: int) -> str:
    return f"{n / MiB:.3g} MiB" if n >= MiB else f"{n:,} bytes"


def _too_large(what: str, path, limit: int, size: int | None = None) -> ParameterError:
    have = f"{_size_text(size)}, more than" if size is not None else "more than"
    return ParameterError(f"{what} {shown_path(path)}: too large ({have} the limit of {_size_text(limit)} for such a "
                          "file)")


def _open_regular(path, what: str, limit: int) -> int:
    """A descriptor of the regular file ``path`` of at most ``limit`` bytes, opened for reading (the caller closes
    it); ParameterError as :func:`read_bytes`.  Opened without blocking (a FIFO put in its place does not hang the
    open) and checked again on what was opened, in case the path changed since the stat."""
    check_file(path, what, limit)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise _os_error(what, path, exc) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ParameterError(f"{what} {shown_path(path)}: {kind_of(st.st_mode)}, not a regular file: give a file")
    except BaseException:
        os.close(fd)
        raise
    return fd


def read_bytes(path, what: str, limit: int) -> bytes:
    """The content of the regular file ``path``, at most ``limit`` bytes.

    Parameters
    ----------
    path : str or os.PathLike
        The file (a symbolic link to a regular file is followed).
    what : str
        How the message names the file, e.g. ``"reference.table ="`` or ``"configuration file"``.
    limit : int
        Largest accepted size, bytes.

    Raises
    ------
    flexarm.errors.ParameterError
        One line naming the path and what is wrong: not a regular file (and what it is), missing, a link
        loop, unreadable, or larger than ``limit``.
    """
    fd = _open_regular(path, what, limit)
    try:
        chunks, total = [], 0
        while True:
            try:
                chunk = os.read(fd, min(_CHUNK, limit + 1 - total))
            except OSError as exc:
                raise _os_error(what, path, exc) from None
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > limit:
                raise _too_large(what, path, limit)
        return b"".join(chunks)
    finally:
        os.close(fd)


def read_lines(path, what: str, limit: int, line_limit: int = _CHUNK):
    """The lines of the regular file ``path`` (bytes, each with its ``\\n``), read as they are used, the file at
    most ``limit`` bytes: a reader of a large journal holds what it keeps of each line, not the whole file.

    Parameters
    ----------
    path : str or os.PathLike
        The file (a symbolic link to a regular file is followed).
    what : str
        How the message names the file, e.g. ``"sweep journal"``.
    limit : int
        Largest accepted size, bytes.
    line_limit : int
        Most bytes of one line held (default 1 MiB): a longer line is given as its first ``line_limit`` bytes, the
        rest skipped (a torn tail of NUL bytes without a newline, which a crash can leave, is not read whole).

    Returns
    -------
    iterator of bytes
        The lines, in order (the last one without ``\\n`` if the file does not end with one).

    Raises
    ------
    flexarm.errors.ParameterError
        As :func:`read_bytes`, when the file is opened (before the first line) or, for a file that grew past
        ``limit`` while it was read, at that line.
    """
    fd = _open_regular(path, what, limit)
    try:
        handle = os.fdopen(fd, "rb", buffering=_CHUNK)
    except BaseException:
        os.close(fd)
        raise
    return _lines_of(handle, what, path, limit, line_limit)


def _lines_of(handle, what: str, path, limit: int, line_limit: int):
    """The lines of the open binary file ``handle`` (closed at the end), refusing more than ``limit`` bytes, each
    line cut to ``line_limit`` bytes (see :func:`read_lines`)."""
    with handle:
        total = 0
        while True:
            try:
                line = handle.readline(line_limit)
                total += len(line)
                if len(line) == line_limit and not line.endswith(b"\n"):  # too long: the rest of it skipped
                    while True:
                        rest = handle.readline(line_limit)
                        total += len(rest)
                        if total > limit:
                            raise _too_large(what, path, limit)
                        if not rest or rest.endswith(b"\n"):
                            break
            except OSError as exc:
                raise _os_error(what, path, exc) from None
            if not line:
                return
            if total > limit:
                raise _too_large(what, path, limit)
            yield line


def read_text(path, what: str, limit: int, kind: str = "text") -> str:
    """:func:`read_bytes` decoded as UTF-8; a file that is not UTF-8 is refused naming the line and the byte
    offset of the first invalid byte (not the content).  ``kind`` names the format for the message
    ("a TOML file", "a CSV table").  A leading byte-order mark (U+FEFF, which Notepad and Excel's "CSV UTF-8"
    write) is dropped: it is no character of the text, and TOML and CSV readers would take it for one."""
    data = read_bytes(path, what, limit)
    try:
        return data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ParameterError(f"{what} {shown_path(path)}: not UTF-8 text (an invalid byte at line {line}, column "
                             f"{column}): {kind} must be UTF-8; save it as UTF-8") from None


def check_file(path, what: str, limit: int) -> Path:
    """``path`` as a :class:`~pathlib.Path` if it is a regular file of at most ``limit`` bytes, for a reader that
    opens it itself (NetCDF); otherwise one line saying what is wrong, as :func:`read_bytes`."""
    st = _stat(path, what)
    if not stat.S_ISREG(st.st_mode):
        raise ParameterError(f"{what} {shown_path(path)}: {kind_of(st.st_mode)}, not a regular file: give a file")
    if st.st_size > limit:
        raise _too_large(what, path, limit, st.st_size)
    return Path(path)


def check_folder(path, what: str) -> Path:
    """``path`` as a :class:`~pathlib.Path` if it is a folder (or a link to one); otherwise one line saying
    what it is instead (missing, a link loop, a FIFO, a device, a file)."""
    mode = _stat(path, what).st_mode
    if not stat.S_ISDIR(mode):
        raise ParameterError(f"{what} {shown_path(path)}: {kind_of(mode)}, not a folder")
    return Path(path)
