"""The ``flexarm`` sub-commands, one module each.

Every module here defines

``NAME``
    the sub-command (``"run"``), or ``GROUP`` and ``NAME`` for a nested one
    (``GROUP = "analyze"``, ``NAME = "frequencies"`` gives ``flexarm analyze frequencies``);
``HELP``
    one line for ``flexarm --help``;
``add_arguments(parser)``
    its options (an :class:`argparse.ArgumentParser`);
``execute(args) -> int``
    the work, as a few calls of the library API; returns the exit code
    (0 success, 2 bad input, 3 a run that stopped early or a check that failed);

and may define ``interrupted(args) -> str``, the rest of the one line printed on Ctrl-C (what was kept,
how to go on).  :mod:`flexarm.cli` turns a ParameterError into exit 2 and Ctrl-C into exit 130.

:mod:`flexarm.cli` discovers the modules, so a new command is a new file and nothing else.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
from types import ModuleType

GROUP_HELP = {
    "analyze": "linear analysis: frequencies, stability maps, trade-off curves",
    "export": "export the arm for other tools: an FMU (FMI 2 or 3)",
}

#: The metavar of each group's subcommand in ``--help`` (what the word after the group names).
GROUP_METAVAR = {"analyze": "ANALYSIS", "export": "FORMAT"}


def add_overrides(parser, help: str = "override a parameter, e.g. --set g=0 --set servo.omega_phi=40 (repeatable)"):
    """The ``--set KEY=VALUE`` option (repeatable; collected in ``args.overrides``) every scenario command has,
    read by :func:`flexarm.scenarios.load_scenario`.  A parameter set twice to different values is refused as the
    command line is read (:func:`check_repeated_overrides`)."""
    parser.add_argument("--set", dest="overrides", action=_Overrides, default=[], metavar="KEY=VALUE", help=help)


class _Overrides(argparse.Action):
    """``--set``: appends to ``args.overrides``; a parameter given a second, different value is an error."""

    def __call__(self, parser, namespace, values, option_string=None):
        items = [*(getattr(namespace, self.dest, None) or []), values]
        check_repeated_overrides(items, option_string or "--set")
        setattr(namespace, self.dest, items)


def _override_entry(item):
    """(dotted parameter, parsed value) of a ``--set`` item, or None when it is malformed (the command's loading
    of the overrides then says what is wrong with it)."""
    from ..errors import ParameterError
    from ..parameters.loading import _parse_override_value, _resolve_override_key

    if not isinstance(item, str) or "=" not in item:
        return None
    key, _, raw = item.partition("=")
    try:
        path = _resolve_override_key(key.strip())
        value = _parse_override_value(raw.strip())
    except ParameterError:
        return None
    if path[0] == "axes" and len(path) == 2 and isinstance(value, str):  # axes.phi=free is axes.phi.drive=free
        path = [*path, "drive"]
    return ".".join(path), value


def refuse_fixed_and_varied(overrides, varied: dict) -> None:
    """Refuse a ``--set`` of a parameter that an option of the command varies (``varied``: dotted name -> the option
    that varies it, e.g. ``{"arm.EI": "--vary"}``): the varied values would replace the fixed one silently, as
    ``flexarm sweep`` refuses a swept variable also fixed by ``--set``."""
    from ..errors import ParameterError

    for item in overrides or ():
        entry = _override_entry(item)
        if entry is not None and entry[0] in varied:
            option = varied[entry[0]]
            raise ParameterError(f"--set {item} fixes {entry[0]}, which {option} varies: its values would replace "
                                 f"the fixed one at every point; give one of them")


def _same_value(a, b) -> bool:
    """Whether two ``--set`` values are the same value (``0`` and ``0.0`` are; ``1`` and ``true`` are not)."""
    numbers = (int, float)
    if isinstance(a, numbers) and isinstance(b, numbers) and not isinstance(a, bool) and not isinstance(b, bool):
        return a == b
    return type(a) is type(b) and a == b


def check_repeated_overrides(overrides, option: str = "--set") -> None:
    """Refuse a parameter that ``overrides`` (``KEY=VALUE`` items, as given on the command line) set twice to
    different values, whatever its spelling (``g=0`` and ``arm.g=1`` are the same parameter): the last would win
    silently.  The same value twice is harmless and passes.

    Raises
    ------
    flexarm.errors.ParameterError
        Naming the parameter and both items.
    """
    from ..errors import ParameterError

    seen: dict = {}
    for item in overrides:
        entry = _override_entry(item)
        if entry is None:
            continue
        dotted, value = entry
        if dotted in seen and not _same_value(seen[dotted][1], value):
            raise ParameterError(f"{option} {dotted} is given twice with different values: {option} {seen[dotted][0]} "
                                 f"and {option} {item} (the last would silently win): give it once")
        seen.setdefault(dotted, (item, value))


def collector_off_until_exit(args) -> None:
    """Turn Python's cyclic garbage collector off for the rest of the process when the command is the
    process's own (the ``flexarm`` program; not :func:`flexarm.cli.main` called from Python or a test) and what
    is left of it is bounded: writing one run's files and figures.  The process gives the memory back as it
    ends (the base run: ~6 MB more at its peak); collecting Matplotlib's objects on the way would cost ~0.1 s
    CPU of a ``flexarm run`` with figures, and the interpreter's exit then skips its final collections too
    (:func:`flexarm.cli.console_main`)."""
    if getattr(args, "_program", False):
        import gc

        gc.disable()


def collector_paused(args):
    """A context in which Python's cyclic garbage collector does not run, for the imports and set-up of a
    command that is the process's own (:func:`collector_off_until_exit`); what they create is then frozen
    (:func:`flexarm.collector.paused` with ``freeze``) and the collector resumes.  The imports of ``flexarm run``
    (NumPy, flexarm) otherwise trigger ~30 collections that find next to nothing (43 -> 8 ms CPU of
    collections in the base run).  Called from Python (a test), it does nothing."""
    import contextlib

    from ..collector import paused

    return paused(freeze=True) if getattr(args, "_program", False) else contextlib.nullcontext()


#: The environment variables that set the threads of NumPy's BLAS (OpenBLAS, MKL, OpenMP builds).
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


def one_blas_thread(args) -> None:
    """One BLAS thread for the rest of the process, when the command is the process's own
    (:func:`collector_off_until_exit`), NumPy is not imported yet (its BLAS reads the setting once, as it loads)
    and the user set none of :data:`BLAS_THREAD_VARIABLES`.

    A run's matrices are small (a few dozen rows: the plant's mass matrix, the servo's gains, a condition
    number), where a second BLAS thread has no work to share and only spins, waiting for more, after each call
    that woke it: 0.04-0.14 s CPU of ``flexarm run base --no-figures`` on the shared 2-core machine (medians of
    10-11 interleaved processes; the more, the freer the other core), and that core taken from the other
    processes.  The numbers do not change (benchmarks/result_identity.py; the test suite runs with one thread
    throughout).  Child processes inherit it."""
    import os
    import sys

    if (getattr(args, "_program", False) and "numpy" not in sys.modules
            and not any(v in os.environ for v in BLAS_THREAD_VARIABLES)):
        os.environ["OPENBLAS_NUM_THREADS"] = "1"
        os.environ["MKL_NUM_THREADS"] = "1"


#: The files whose presence shows that ``flexarm analyze frequencies`` or ``stability`` wrote a folder (they share
#: the default folder results/analysis/<scenario>).
ANALYSIS_MARKS = ("frequencies_vs_r.png", "mode_shapes_r*.png", "stability_*.png", "stability_*.nc")
#: ... that ``flexarm compare`` wrote it (an interrupted comparison holds its runs' sweep folders alone).
COMPARE_MARKS = ("compare.json", "compare.csv", "compare.html", "nominal/sweep.json", "perturbed/sweep.json",
                 "plan/plan.json")


def output_folder(path, what: str = "--out", replaced: bool = False, marks=None, writer: str = ""):
    """``path`` checked as an output folder before any work (:func:`flexarm.fileio.check_output_dir`;
    ``replaced``: a run folder, replaced as a whole; ``marks``: a folder ``writer`` writes file by file, which
    must be new, empty or hold one of these files of its earlier output)."""
    from ..fileio import check_output_dir

    return check_output_dir(path, what, replaced, marks, writer)


#: The sweep engine's options as the commands name them (:func:`flexarm.sweep.check_engine_options`'s ``names``:
#: its messages then say ``--jobs 0``, not the keyword's ``jobs = 0``).
ENGINE_OPTIONS = ("--scheduler", "--jobs")


#: The Dask connection's wait when --connect-timeout is not given, s.
CONNECT_TIMEOUT = 10.0


def dask_options(kind: str, connect_timeout: float | None, dashboard: bool = True) -> float:
    """``--connect-timeout`` and ``--no-dashboard`` checked against the engine ``kind``
    (:func:`flexarm.sweep.check_engine_options`'s: ``pool`` without ``--scheduler``, ``local``, ``address``): each
    given where it does nothing is refused (both were silently ignored without ``--scheduler``); the connect
    timeout, :data:`CONNECT_TIMEOUT` when not given.

    Parameters
    ----------
    kind : str
        ``"pool"`` (local worker processes, no Dask), ``"local"`` (``--scheduler local[:N]``, a local Dask cluster)
        or ``"address"`` (a running scheduler).
    connect_timeout : float or None
        The ``--connect-timeout`` given, s; None when it was not.
    dashboard : bool
        False for ``--no-dashboard``.

    Returns
    -------
    float
        The connect timeout, s (checked > 0).

    Raises
    ------
    flexarm.errors.ParameterError
        An option given where it does not apply, or a connect timeout that is not > 0.
    """
    from ..errors import ParameterError, check_real

    if connect_timeout is not None:  # (a value that cannot work is said first, wherever it is given)
        connect_timeout = check_real("--connect-timeout", connect_timeout, lo=0.0, lo_open=True,
                                     what="how long to wait for the Dask scheduler, s")
    if connect_timeout is not None and kind == "pool":
        raise ParameterError(f"--connect-timeout {connect_timeout:g} applies only with --scheduler (local[:N] or a "
                             "scheduler's address): without it the runs are local worker processes, with nothing "
                             "to connect to; leave it out, or add --scheduler")
    if not dashboard and kind != "local":
        raise ParameterError("--no-dashboard applies only with --scheduler local[:N] (the Dask cluster flexarm "
                             "starts on this machine): " + ("without --scheduler the runs are local worker "
                                                            "processes, with no dashboard" if kind == "pool" else
                                                            "a running scheduler's dashboard is its own"))
    return CONNECT_TIMEOUT if connect_timeout is None else connect_timeout


def output_file(path, what: str = "--out", ours=None, kind: str = "a file"):
    """``path`` checked as an output file before any work: not an existing folder, not a symbolic link, not an
    existing file flexarm did not write (``ours(path)`` recognises flexarm's; None: none is, so an existing
    file is refused; :func:`flexarm.fileio.check_replaceable`), and its folder usable
    (:func:`flexarm.fileio.check_output_dir`)."""
    from pathlib import Path

    from ..errors import ParameterError
    from ..fileio import check_output_dir, check_replaceable

    path = Path(path)
    if path.is_dir() and not path.is_symlink():
        raise ParameterError(f"{what} {str(path)!r} is an existing folder, not a file: give a file path")
    check_replaceable(path, what, ours if ours is not None else (lambda _: False), kind)
    folder = path.parent
    if folder.exists() and not folder.is_dir():
        raise ParameterError(f"{what} {str(path)!r} cannot be written: {str(folder)!r} is a file, not a folder")
    check_output_dir(folder, what, given=path)  # a path under a file, or a folder that is not writable: it says which
    return path


def load_variant(args):
    """The configuration of ``args.scenario`` with ``args.overrides``, named and captioned as a variant of
    the scenario when the overrides change it (:func:`flexarm.scenarios.load_variant`), its inputs checked
    (:func:`flexarm.runner.check_inputs`)."""
    from ..runner import check_inputs
    from ..scenarios import load_variant as _load_variant

    variant = _load_variant(args.scenario, args.overrides)
    check_inputs(variant.config)  # a reference table that cannot be used: said before any work
    return variant


def parameter_name(name: str, option: str, extra: tuple = ()) -> str:
    """A parameter named by an option (``--x arm.EI``), resolved like ``--set`` keys: a unique bare name is
    completed, an unknown one gets a "did you mean"."""
    from ..errors import ParameterError
    from ..parameters import PARAMETER_DOCS
    from ..parameters.loading import _resolve_override_key

    if name in extra:
        return name
    try:
        dotted = ".".join(_resolve_override_key(name))
        if dotted not in PARAMETER_DOCS:
            from ..parameters import unknown_key_message

            raise ParameterError(unknown_key_message(dotted))
    except ParameterError as exc:
        also = f" (or {', '.join(extra)})" if extra else ""
        raise ParameterError(f"{option} {name}: {exc}{also}") from None
    return dotted


def numeric_parameter(name: str, option: str, extra: tuple = ()) -> str:
    """:func:`parameter_name`, and it must be a real number: a map's, a curve's or a tuned parameter, given a
    continuous range or real values (an integer one, ``modes.n``, was read at 1.0 and refused as "must be an
    integer")."""
    from ..errors import ParameterError
    from ..parameters.config import _SPECS

    dotted = parameter_name(name, option, extra)
    if dotted not in extra and _SPECS[dotted].kind == "int":
        raise ParameterError(f"{option} {name}: {dotted} is an integer ({_SPECS[dotted].range_text}): {option} takes "
                             f"a real parameter over real values; give each value instead (--set {dotted}=N)")
    if dotted not in extra and _SPECS[dotted].kind != "real":
        raise ParameterError(f"{option} {name}: {dotted} is not a number ({_SPECS[dotted].range_text}); give a "
                             "numeric parameter, e.g. arm.EI, arm.mp, servo.omega_phi")
    return dotted


def number_list(text: str, option: str, most: int = 1000, least: int = 1) -> list:
    """Comma-separated finite numbers of an option (``--values 0,0.5,1``), ``least`` to ``most`` of them."""
    import math

    from ..errors import ParameterError

    if any(not v.strip() for v in text.split(",")[:-1]) and text.strip(", "):  # (1,,2 dropped a value silently)
        raise ParameterError(f"{option} {text[:60]!r} is invalid: a value between two commas is empty: must be "
                             "comma-separated numbers, e.g. 0,0.5,1")
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ParameterError(f"{option} {text[:60]!r} is invalid: must be comma-separated numbers, e.g. 0,0.5,1") from None
    if not least <= len(values) <= most or not all(math.isfinite(v) for v in values):
        count = str(most) if least == most else f"{least} to {most}"
        raise ParameterError(f"{option} {text[:60]!r} is invalid: must be {count} comma-separated finite numbers")
    return values


def command_modules() -> list[ModuleType]:
    """Every command module of this package, sorted by (group, name)."""
    mods = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(mod, "NAME") and hasattr(mod, "execute"):
            mods.append(mod)
    return sorted(mods, key=lambda m: (getattr(m, "GROUP", ""), m.NAME))
