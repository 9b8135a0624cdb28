"""Ctrl-C that is never lost: the ``flexarm`` command's SIGINT handler remembers the signal.

Python turns SIGINT into ``KeyboardInterrupt`` in whatever code runs at that moment.  If that happens inside
a finaliser (``__del__``, a weakref callback: Matplotlib and tempfile have them), CPython prints "Exception
ignored" and carries on, and a long command would finish as if the user had not pressed Ctrl-C.  The handler
that :func:`install` sets also marks the signal pending; code that handles a ``KeyboardInterrupt`` calls
:func:`handled`; :func:`check`, called between units of work (runs and report sections of ``flexarm
reproduce``, and by the command line after a command returns), raises it again if it was swallowed.  Nothing
here is active in a program that imports flexarm as a library (the handler is only installed by the command).

:func:`deferred` holds a Ctrl-C back for a few statements that must happen together (a run folder's swap and
the note that it happened), in a library too: the interrupt is raised right after them.
"""

from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager

__all__ = ["caused_by", "check", "deferred", "handled", "ignore_from_now", "install", "restore"]

_pending = False


def _handler(signum, frame):
    global _pending
    _pending = True
    raise KeyboardInterrupt


def _unraisable(previous_hook):
    """A ``sys.unraisablehook`` that drops the ``KeyboardInterrupt`` of a Ctrl-C swallowed by a finaliser (it
    is pending, and :func:`check` raises it again) instead of printing "Exception ignored in ..." with a
    traceback beside the command's one line; anything else goes to ``previous_hook``."""

    def hook(unraisable):
        if isinstance(unraisable.exc_value, KeyboardInterrupt) and _pending:
            return
        previous_hook(unraisable)

    hook.flexarm_previous = previous_hook  # type: ignore[attr-defined]
    return hook


def install():
    """Set the handler (only in the main thread, and only over Python's default one); returns what to
    :func:`restore`, or None if nothing was changed.  Also sets a ``sys.unraisablehook`` that keeps a Ctrl-C
    swallowed by a finaliser from printing a traceback (seen in ``flexarm compare`` and ``reproduce``: a
    weakref callback of ``WeakKeyDictionary``)."""
    if threading.current_thread() is not threading.main_thread():
        return None
    if signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        return None
    handled()
    sys.unraisablehook = _unraisable(sys.unraisablehook)
    return signal.signal(signal.SIGINT, _handler)


def restore(previous) -> None:
    """Put back the handler :func:`install` replaced (and the ``sys.unraisablehook`` it wrapped)."""
    if previous is not None:
        signal.signal(signal.SIGINT, previous)
        wrapped = getattr(sys.unraisablehook, "flexarm_previous", None)
        if wrapped is not None:
            sys.unraisablehook = wrapped


def handled() -> None:
    """The pending Ctrl-C has been dealt with (its ``KeyboardInterrupt`` was caught and acted on)."""
    global _pending
    _pending = False


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a Ctrl-C is pending: its first ``KeyboardInterrupt`` was swallowed."""
    if _pending:
        handled()
        raise KeyboardInterrupt


@contextmanager
def deferred():
    """Hold SIGINT back while the block runs; deliver it (to the handler that was set) when the block ends.

    For statements that must not be separated by a ``KeyboardInterrupt`` (replacing a folder and recording
    that it was replaced).  Only the main thread receives Python's signals; elsewhere this does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append((signum, frame)))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught and callable(previous):
            previous(*caught[0])  # the handler that was set: it raises KeyboardInterrupt (or does what it does)
        elif caught and previous == signal.SIG_DFL:  # pragma: no cover - nobody handles SIGINT: it ends the process
            signal.raise_signal(signal.SIGINT)


def caused_by(exc: BaseException) -> bool:
    """Whether ``exc`` is what Python made of a Ctrl-C: a ``KeyboardInterrupt`` is among its causes, or one is
    pending (the handler of :func:`install` ran and nobody has dealt with it).

    Python 3.11 wraps what a descriptor's ``__set_name__`` raises while a class is created (an import) in a
    ``RuntimeError`` ("Error calling __set_name__ ..."), the interrupt its ``__cause__``; an error raised while
    a ``KeyboardInterrupt`` unwinds has it as ``__context__``; and C code may drop the interrupt and report
    an error of its own (Matplotlib's Agg renderer: "ValueError: Invalid bounding box"), which only the pending
    mark tells.  Code that treats an ``Exception`` as a failure (a sweep's failed run, a report's broken
    section, the command line) asks this first: a Ctrl-C is not a failure.

    Parameters
    ----------
    exc : BaseException
        The exception caught.

    Returns
    -------
    bool
        True if ``exc`` is a ``KeyboardInterrupt``, one is in its ``__cause__``/``__context__`` chain, or a
        Ctrl-C is pending.
    """
    if _pending:
        return True
    seen = set()
    inner: BaseException | None = exc
    while inner is not None and id(inner) not in seen:
        if isinstance(inner, KeyboardInterrupt):
            return True
        seen.add(id(inner))
        inner = inner.__cause__ or inner.__context__
    return False


def ignore_from_now() -> None:
    """Ignore SIGINT for the rest of the process: the command is done, and a Ctrl-C during the interpreter's
    exit (which restores the default action, that kills the process with no word) has nothing left to stop."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
