"""Ctrl-C that is never lost: the ``flexarm`` command's SIGINT handler remembers the signal.

Python turns SIGINT into ``KeyboardInterrupt`` in whatever code runs at that moment.  If that happens inside
a finaliser (``__del__``, a weakref callback: Matplotlib and tempfile have them), CPython prints "Exception
ignored" and carries on, and a long command would finish as if the user had not pressed Ctrl-C.  The handler
that :func:`install` sets also marks the signal pending; code that handles a ``KeyboardInterrupt`` calls
:func:`handled`; :func:`check`, called between units of work (runs and report sections of ``flexarm
reproduce``, and by the command line after a command returns), raises it again if it was swallowed.  Nothing
here is active in a program that imports flexarm as a library (the handler is only installed by the command).
"""

from __future__ import annotations

import signal
import threading

__all__ = ["check", "handled", "install", "restore"]

_pending = False


def _handler(signum, frame):
    global _pending
    _pending = True
    raise KeyboardInterrupt


def install():
    """Set the handler (only in the main thread, and only over Python's default one); returns what to
    :func:`restore`, or None if nothing was changed."""
    if threading.current_thread() is not threading.main_thread():
        return None
    if signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        return None
    handled()
    return signal.signal(signal.SIGINT, _handler)


def restore(previous) -> None:
    """Put back the handler :func:`install` replaced."""
    if previous is not None:
        signal.signal(signal.SIGINT, previous)


def handled() -> None:
    """The pending Ctrl-C has been dealt with (its ``KeyboardInterrupt`` was caught and acted on)."""
    global _pending
    _pending = False


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a Ctrl-C is pending: its first ``KeyboardInterrupt`` was swallowed."""
    if _pending:
        handled()
        raise KeyboardInterrupt
