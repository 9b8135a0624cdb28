"""Python's cyclic garbage collector paused around work that makes many objects and no garbage cycles worth
collecting on the way (a run's figures, a command's imports)."""

from __future__ import annotations

import contextlib
import gc


@contextlib.contextmanager
def paused(freeze: bool = False):
    """A context (or decorator) in which the cyclic garbage collector does not run; it resumes after, if it
    ran before.  ``freeze``: what exists then is moved out of the collector's generations first
    (``gc.freeze``: modules, classes and functions that live as long as the process, which no later
    collection then needs to walk)."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            if freeze:
                gc.freeze()
            gc.enable()
