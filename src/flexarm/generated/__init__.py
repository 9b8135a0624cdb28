"""Generated numeric equations of motion, one module per mode count (``eom_n{n}.py``).

The modules for the shipped mode counts are part of the package; any other mode count is derived on first
use (SymPy, seconds to minutes) and cached under ``$FLEXARM_CACHE`` (default ``~/.cache/flexarm``), so no
symbolic work happens while a simulation runs.  Regenerate the shipped ones with
``python -m flexarm.derivation``.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from functools import lru_cache
from pathlib import Path
from types import ModuleType


def equations_available(n: int) -> bool:
    """Whether the equations for ``n`` modes exist already (shipped or cached), i.e. need no derivation."""
    from ..provenance import version_folder

    return (Path(__file__).parent / f"eom_n{n}.py").exists() or (
        version_folder() / f"eom_n{n}.py"
    ).exists()


def load_generated(prefix: str, n: int, generate, what: str, estimate_s: float | None = None) -> ModuleType:
    """The generated module ``{prefix}_n{n}``: shipped in this package, else generated once into the cache.

    Parameters
    ----------
    prefix : {"eom", "lin"}
        Which generated code: equations of motion or their exact Jacobians.
    n : int
        Modes per direction.
    generate : callable
        ``generate(n) -> str``, the module's source (a SymPy derivation; only called on first use).
    what : str
        What is derived, for the message printed on first use.
    estimate_s : float, optional
        Rough duration of ``generate`` (s), said in that message before it starts.
    """
    return load_generated_module(f"{prefix}_n{n}", lambda: generate(n), f"{what} for n = {n} modes", estimate_s)


def load_generated_module(stem: str, generate, what: str, estimate_s: float | None = None) -> ModuleType:
    """The generated module ``stem`` (e.g. ``eom_n2``, ``eom_c1_n2_2``): shipped, else generated once into the
    cache by ``generate() -> str`` (printing ``what`` is derived, with ``estimate_s``, a rough duration in s, and
    that Ctrl-C stops it, on first use: the work starts silently otherwise, for tens of seconds)."""
    try:
        return importlib.import_module(f"{__name__}.{stem}")
    except ModuleNotFoundError:
        pass
    from ..provenance import version_folder
    from ..fileio import atomic_write_text, writable_folder
    from ..interrupts import check as raise_pending_interrupt

    path = version_folder() / f"{stem}.py"
    if not path.exists():
        cached = writable_folder(path.parent)
        where = f"cached in {path}" if cached else f"not cached: {path.parent} cannot be written"
        if estimate_s is not None:
            from ..progress import duration_text

            where = f"about {duration_text(estimate_s)} of SymPy, once; {where}; Ctrl-C stops it"
        print(f"flexarm: deriving {what} (first use; {where})", file=sys.stderr, flush=True)
        text = generate()
        # a Ctrl-C whose KeyboardInterrupt was swallowed during the derivation (e.g. raised in a finaliser, which
        # Python reports as unraisable and drops: flexarm.interrupts; seen once on Python 3.10, where the command
        # derived, printed its output, then said it was interrupted) ends the command here, before anything is
        # cached or printed
        raise_pending_interrupt()
        if cached:
            try:
                atomic_write_text(path, text)
            except OSError as exc:  # e.g. the disk filled up meanwhile
                print(f"flexarm: {path} could not be written ({exc.strerror or exc}): not cached", file=sys.stderr)
                cached = False
        if not cached:  # this process imports it from a private temporary folder, removed when it ends
            from ..fileio import private_temporary_folder

            path = private_temporary_folder("flexarm-generated-") / f"{stem}.py"
            path.write_text(text, encoding="utf-8")
    spec = importlib.util.spec_from_file_location(f"flexarm_generated_{stem}", path)
    if spec is None or spec.loader is None:  # (a .py path always has a source loader)
        raise ImportError(f"cannot import the generated equations at {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@lru_cache(maxsize=None)
def load_equations(n: int) -> ModuleType:
    """The generated equations-of-motion module for ``n`` modes per direction."""
    if not isinstance(n, int) or isinstance(n, bool) or n < 0:
        raise ValueError(f"modes.n = {n!r} is out of range: must be an integer >= 0")
    def generate_source(n):  # SymPy is imported only when a mode count must be derived (~0.4 s otherwise)
        from ..derivation.codegen import generate_source as generate

        return generate(n)

    from ..progress import derivation_estimate_s

    return load_generated("eom", n, generate_source, "the equations of motion", derivation_estimate_s(n))


@lru_cache(maxsize=None)
def load_jacobians(n: int) -> ModuleType:
    """The generated exact-Jacobian module ``lin_n{n}`` (shipped for n = 0..4, else derived once and cached)."""
    if not isinstance(n, int) or isinstance(n, bool) or n < 0:
        from ..errors import ParameterError

        raise ParameterError(f"modes.n = {n!r} is out of range: must be an integer >= 0")
    from ..derivation.linear_codegen import generate_linear_source

    return load_generated("lin", n, generate_linear_source, "the exact Jacobians")


_PRIMES = ("", "'", "''", "'''")


def describe_integral(power: int, factors) -> str:
    """Readable definition of a modal-integral symbol, e.g. ``∫₀¹ ξ Φ1' Φ2 dξ``."""
    xi = "" if power == 0 else ("ξ " if power == 1 else f"ξ^{power} ")
    body = " ".join(f"Φ{mode}{_PRIMES[d]}" for d, mode in factors)
    return f"∫₀¹ {xi}{body} dξ"


def equation_integrals(n: int, quadrature_points: int = 40) -> dict:
    """The modal integrals that enter the generated equations for ``n`` modes, with definitions and values.

    Names are those of the generated code (``I_x{power}_{factors}``; P = Φ, D = Φ', E = Φ'').
    """
    from ..modes import ClampedFreeModes

    modes = ClampedFreeModes(n, quadrature_points)
    eom = load_equations(n)
    return {
        name: {"definition": describe_integral(power, factors),
               "value": modes.integral(power, tuple(tuple(f) for f in factors))}
        for name, (power, factors) in eom.INTEGRALS.items()
    }
