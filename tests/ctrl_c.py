"""A Ctrl-C landed in a window between two statements that must not be separated, deterministically: a function
made to do its real work, then raise SIGINT in the process itself (Python runs the handler, which raises
KeyboardInterrupt, at the next bytecode: right after the real effect)."""

import signal


def ctrl_c_after(monkeypatch, owner, name, when=None, nth=1):
    """Replace ``owner.name`` (a function or method) with one that calls it, then raises SIGINT at the ``nth``
    call for which ``when(*args, **kwargs)`` holds (every call counts without ``when``).

    Returns the list of the counted calls' positional arguments (what the test may read afterwards)."""
    real = getattr(owner, name)
    counted: list = []

    def wrapped(*args, **kwargs):
        out = real(*args, **kwargs)
        if when is None or when(*args, **kwargs):
            counted.append(args)
            if len(counted) == nth:
                signal.raise_signal(signal.SIGINT)
        return out

    monkeypatch.setattr(owner, name, wrapped)
    return counted


def named(filename):
    """A ``when`` for a writer whose first argument is the path: true for the file ``filename``."""
    from pathlib import Path

    return lambda path, *args, **kwargs: Path(path).name == filename
