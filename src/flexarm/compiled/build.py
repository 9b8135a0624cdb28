"""Assemble, cache and import the compiled closed loop for one generated equations module.

The compiled module is a header (the text of the generated equations ``eom_n{n}.py`` as the string
``EOM_SOURCE``, verbatim, and the mode count) followed by the kernel template (``_kernel_template.py``), written
once to the artefact cache and imported from there, so that numba's ``cache=True`` keeps the machine code beside
it (in its ``__pycache__``).  The file name carries a digest of the equations, the template, the emitter
(``_intrinsics.py``) and the numba, llvmlite, NumPy and Python versions: a changed equation, kernel or
toolchain gives a new file and a fresh compilation, never a stale artefact.  Each jitted entry point of the
template (the integration loop, the result columns, the Python-callable right-hand side) is compiled or loaded
on its first call, so a run loads only what it uses.

Cache location: ``$FLEXARM_CACHE/v<version>/compiled`` (default ``~/.cache/flexarm/v<version>/compiled``);
:func:`clear_cache` (or ``rm -r`` of that folder) removes it.  If the folder cannot be written, a temporary
folder is used for this process (compiled again in every process then).
"""

from __future__ import annotations

import hashlib
import importlib.util
import platform
import shutil
import sys
import tempfile
from functools import cache
from pathlib import Path
from types import ModuleType

HERE = Path(__file__).parent
TEMPLATE = HERE / "_kernel_template.py"
#: Sources whose text determines the machine code besides the equations (part of the digest).
KERNEL_SOURCES = (TEMPLATE, HERE / "_intrinsics.py")

#: Rough cold-compile CPU time (s) per entry point and mode count on the project's machine
#: (docs/performance.md, "Cache"); used only for the message printed while compiling.
COLD_COMPILE_ESTIMATE_S = {"advance": (2.0, 0.5), "derived_columns": (1.0, 0.25), "rhs": (1.5, 0.4)}


def numba_available() -> bool:
    """Whether numba can be imported (the compiled path needs it)."""
    try:
        import numba  # noqa: F401
    except Exception:  # noqa: BLE001 (ImportError, or a broken install, e.g. an llvmlite mismatch)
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
    kernel_for.cache_clear()


def _toolchain() -> str:
    import llvmlite
    import numba
    import numpy

    return f"{numba.__version__}|{llvmlite.__version__}|{numpy.__version__}|{sys.version}|{platform.machine()}"


def assemble(eom_text: str, n: int) -> tuple[str, str]:
    """(module text, digest) of the compiled closed loop for the generated equations ``eom_text``."""
    kernel_text = TEMPLATE.read_text(encoding="utf-8")
    header = (
        f"# Compiled closed loop for n = {n} modes, ASSEMBLED by flexarm.compiled.build; do not edit.\n"
        "# EOM_SOURCE: the generated equations, verbatim (emitted as LLVM IR by flexarm.compiled._intrinsics).\n"
        f"N_MODES = {n}\n"
        f"EOM_SOURCE = {eom_text!r}\n\n"
    )
    text = header + "# " + "-" * 70 + " kernel (flexarm/compiled/_kernel_template.py)\n" + kernel_text
    extra = "".join(p.read_text(encoding="utf-8") for p in KERNEL_SOURCES[1:])
    digest = hashlib.sha256((text + extra + _toolchain()).encode("utf-8")).hexdigest()[:16]
    return text, digest


def kernel_module(n: int) -> ModuleType:
    """The imported compiled-loop module for the arm's generated equations with ``n`` modes."""
    from ..generated import load_equations

    return kernel_for(load_equations(n))


@cache
def kernel_for(eom: ModuleType) -> ModuleType:
    """The imported compiled-loop module for the generated equations module ``eom`` (any model whose generated
    module has the functions mass_matrix, inertial_forces, generalized_forces, energies and the constants DOF,
    PARAMETERS, FORCE_TERMS, ENERGY_TERMS).  Its entry points compile (or load from the cache) on first call."""
    from ..fileio import atomic_write_text

    text, digest = assemble(Path(eom.__file__).read_text(encoding="utf-8"), int(getattr(eom, "N_MODES", 0)))
    stem = Path(eom.__file__).stem
    name = f"closed_loop_{stem}_{digest}"
    path = cache_dir() / f"{name}.py"
    try:
        if not path.exists():
            atomic_write_text(path, text)
    except OSError:  # read-only home: compile in a private temporary folder (no reuse across processes)
        path = Path(tempfile.mkdtemp(prefix="flexarm-compiled-")) / f"{name}.py"
        path.write_text(text, encoding="utf-8")
    spec = importlib.util.spec_from_file_location(f"flexarm_compiled_{name}", path)
    module = importlib.util.module_from_spec(spec)
    # numba's cache re-imports the defining module by name when it loads machine code: register it.
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    module.KERNEL_PATH = path
    module.KERNEL_DIGEST = digest
    return module


def is_cached(module: ModuleType, entry: str) -> bool:
    """Whether numba's cache holds machine code of ``module``'s entry point ``entry`` (an index file)."""
    path = Path(module.KERNEL_PATH)
    return any((path.parent / "__pycache__").glob(f"{path.stem}.{entry}-*.nbi"))


def announce_compile(module: ModuleType, entries, n: int, stream=None) -> None:
    """Print what is about to be compiled (first use of a model) and roughly how long it takes."""
    missing = [e for e in entries if not is_cached(module, e)]
    if not missing:
        return
    seconds = sum(COLD_COMPILE_ESTIMATE_S.get(e, (1.0, 0.3))[0] + COLD_COMPILE_ESTIMATE_S.get(e, (1.0, 0.3))[1] * n
                  for e in missing)
    what = ", ".join({"advance": "integration loop", "derived_columns": "result columns",
                      "rhs": "right-hand side"}.get(e, e) for e in missing)
    print(f"flexarm: compiling the closed loop for n = {n} modes with numba ({what}; first use, about "
          f"{seconds:.0f} s of CPU; cached in {Path(module.KERNEL_PATH).parent})", file=stream or sys.stderr)
