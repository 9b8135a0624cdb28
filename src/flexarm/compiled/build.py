"""Assemble, cache and import the compiled closed loop for one generated equations module.

The compiled module for ``n`` modes (case 2) is the text of the generated equations ``eom_n{n}.py`` (any
model's: :func:`kernel_for`) followed by the
kernel template (``_kernel_template.py``), written once to the artefact cache and imported from there, so
that numba's ``cache=True`` keeps the machine code beside it (in its ``__pycache__``).  The file name carries
a digest of both texts and of the numba, NumPy and Python versions: a changed equation, kernel or toolchain
gives a new file and a fresh compilation, never a stale artefact.

Cache location: ``$FLEXARM_CACHE/v<version>/compiled`` (default ``~/.cache/flexarm/v<version>/compiled``);
:func:`clear_cache` (or ``rm -r`` of that folder) removes it.  If the folder cannot be written, a temporary
folder is used for this process (compiled again in every process then).
"""

from __future__ import annotations

import hashlib
import importlib.util
import platform
import re
import shutil
import sys
import tempfile
from functools import lru_cache
from pathlib import Path
from types import ModuleType

TEMPLATE = Path(__file__).with_name("_kernel_template.py")


def numba_available() -> bool:
    """Whether numba can be imported (the compiled path needs it)."""
    try:
        import numba  # noqa: F401
    except Exception:  # ImportError, or a broken install (e.g. llvmlite mismatch)
        return False
    return True


def cache_dir() -> Path:
    """Folder of the compiled artefacts (assembled sources and numba's machine code)."""
    from .. import __version__
    from ..generated import cache_dir as generated_cache

    return generated_cache() / f"v{__version__}" / "compiled"


def clear_cache() -> None:
    """Delete every compiled artefact (they are rebuilt on the next compiled run)."""
    shutil.rmtree(cache_dir(), ignore_errors=True)
    _kernel_from_file.cache_clear()


#: Generated functions that also get an ``<name>_into(..., out)`` variant writing into a given array.
INTO_VARIANTS = ("mass_matrix", "inertial_forces", "generalized_forces")


def into_variant(text: str, name: str) -> str:
    """The generated function ``name`` rewritten to fill a caller's ``out`` instead of allocating it.

    A mechanical transformation of the generated text (signature gains ``out``; the one
    ``out = numpy.empty(...)`` line goes), so the compiled right-hand side allocates nothing per call.  Every
    entry of ``out`` is assigned by the generated code (zeros included), so no clearing is needed.
    """
    start = text.index(f"\ndef {name}(")
    end = text.find("\ndef ", start + 1)
    block = text[start:] if end < 0 else text[start:end]
    header, rest = block.split("\n", 2)[1], block.split("\n", 2)[2]
    if not header.endswith("):"):
        raise ValueError(f"unexpected generated signature {header!r}")
    new_header = header[: -len("):")].replace(f"def {name}(", f"def {name}_into(", 1) + ", out):"
    body, count = re.subn(r"\n    out = numpy\.empty\([^\n]*\)\n", "\n", "\n" + rest, count=1)
    if count != 1:
        raise ValueError(f"generated function {name} does not allocate its output as expected")
    return "\n\n" + new_header + body.rstrip() + "\n"


def _describe(eom) -> tuple[str, str]:
    """(what the module is, name stem of its artefact) for a generated equations module."""
    if getattr(eom, "CASE", 2) == 1:
        n1, n2 = eom.N_MODES_BEAM1, eom.N_MODES_BEAM2
        return f"case 1, n1 = {n1}, n2 = {n2} modes", f"c1_n{n1}_{n2}"
    return f"n = {eom.N_MODES} modes", f"n{eom.N_MODES}"


def _source_for(eom) -> tuple[str, str]:
    import numba
    import numpy

    what, _ = _describe(eom)
    eom_text = Path(eom.__file__).read_text(encoding="utf-8")
    kernel_text = TEMPLATE.read_text(encoding="utf-8")
    text = (
        f"# Compiled closed loop for {what}, ASSEMBLED by flexarm.compiled.build; do not edit.\n"
        f"# Part 1: the generated equations {Path(eom.__file__).name}, verbatim.  Part 2: the kernel template.\n"
        + eom_text
        + "\n\n# " + "-" * 70 + " output-argument variants (flexarm.compiled.build.into_variant)\n"
        + "".join(into_variant(eom_text, name) for name in INTO_VARIANTS)
        + "\n\n# " + "-" * 70 + " kernel (flexarm/compiled/_kernel_template.py)\n"
        + kernel_text
    )
    toolchain = f"{numba.__version__}|{numpy.__version__}|{sys.version}|{platform.machine()}"
    digest = hashlib.sha256((text + toolchain).encode("utf-8")).hexdigest()[:16]
    return text, digest


def _source(n: int) -> tuple[str, str]:
    from ..generated import load_equations

    return _source_for(load_equations(n))


def kernel_module(n: int) -> ModuleType:
    """The imported compiled-loop module for ``n`` modes of case 2 (compiled lazily by numba on first call)."""
    from ..generated import load_equations

    return kernel_for(load_equations(n))


def kernel_for(eom) -> ModuleType:
    """The imported compiled-loop module of any model's generated equations module ``eom`` (same interface:
    ``mass_matrix``, ``inertial_forces``, ``generalized_forces``, ``energies``; compiled lazily on first call)."""
    return _kernel_from_file(str(Path(eom.__file__).resolve()))


@lru_cache(maxsize=None)
def _kernel_from_file(eom_path: str) -> ModuleType:
    from ..fileio import atomic_write_text

    eom = _module_of(eom_path)
    what, stem = _describe(eom)
    text, digest = _source_for(eom)
    name = f"closed_loop_{stem}_{digest}"
    path = cache_dir() / f"{name}.py"
    try:
        if not path.exists():
            atomic_write_text(path, text)
    except OSError:  # read-only home: compile in a private temporary folder (no reuse across processes)
        path = Path(tempfile.mkdtemp(prefix="flexarm-compiled-")) / f"{name}.py"
        path.write_text(text, encoding="utf-8")
    if not any((path.parent / "__pycache__").glob(f"{name}.*.nbi")):
        print(f"flexarm: compiling the closed loop for {what} with numba (first use, about a minute; "
              f"cached in {path.parent})", file=sys.stderr)
    spec = importlib.util.spec_from_file_location(f"flexarm_compiled_{name}", path)
    module = importlib.util.module_from_spec(spec)
    # numba's cache re-imports the defining module by name when it loads machine code: register it.
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _module_of(path: str):
    """The already imported generated module at ``path`` (the loaders keep them in sys.modules or cache)."""
    for module in list(sys.modules.values()):
        f = getattr(module, "__file__", None)
        if f and str(Path(f).resolve()) == path and hasattr(module, "mass_matrix"):
            return module
    spec = importlib.util.spec_from_file_location(f"flexarm_generated_{Path(path).stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
