"""A Dask scheduler's address, checked: the one check of ``--scheduler tcp://host:port`` and ``DaskEngine(address=)``.

Its own module below both :mod:`flexarm.sweep.engine_choice` (the commands' options, which imports the Dask engine
only when one is made) and :mod:`flexarm.sweep.dask_engine` (which needs ``distributed``), so that neither imports
the other for it.
"""

from __future__ import annotations

from ..errors import ParameterError, as_given

__all__ = ["scheduler_address"]


def scheduler_address(text: str, name: str = "scheduler") -> str:
    """A Dask scheduler's address, checked: ``host:8786`` -> ``tcp://host:8786``; a known protocol (``tcp``,
    ``tls``, ``inproc``, ``ws``, ``wss``, ``ucx``) and, for ``tcp`` and ``tls``, a port (digits).

    The one check of an address, for the commands' options (:func:`~flexarm.sweep.engine_choice.parse_scheduler`, without starting anything)
    and for :class:`~flexarm.sweep.dask_engine.DaskEngine` (``address=``).  ``name``: how the caller gave
    ``text``, for the messages (the keyword; the commands pass ``"--scheduler"``).

    Raises
    ------
    flexarm.errors.ParameterError
        An unknown protocol, or no port.
    """
    text = str(text).strip()
    if "://" not in text:
        text = "tcp://" + text
    proto, _, rest = text.partition("://")
    if proto not in ("tcp", "tls", "inproc", "ws", "wss", "ucx"):
        raise ParameterError(f"{as_given(name, text)} is invalid: unknown protocol {proto!r} (tcp://host:8786, "
                             "tls://host:8786)")
    port = rest.rpartition(":")[2].split("/")[0]
    if proto in ("tcp", "tls") and not (port and all(c in "0123456789" for c in port)):
        raise ParameterError(f"{as_given(name, text)} is invalid: no port (tcp://host:8786)")
    return text
