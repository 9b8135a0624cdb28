"""Where flexarm keeps what it computed once, and which code computed it: the cache folder and the fingerprints.

Every cache of flexarm lives under one folder, ``$FLEXARM_CACHE`` (default ``~/.cache/flexarm``,
:func:`cache_root`), in a subfolder per version (:func:`version_folder`): equations derived on demand for
mode counts that are not shipped, the compiled kernels (``compiled/``) and the controllers' designs
(``designs/``).  Two fingerprints say which code made a record: :func:`code_fingerprint` covers every Python
file of flexarm (the keyed records of :mod:`flexarm.records`), :func:`model_fingerprint` the code that
computes a run (reproduce's run cache, a sweep's record), so a change elsewhere (a figure) keeps the runs.
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
from pathlib import Path

from .version import __version__

__all__ = ["cache_root", "version_folder", "compiled_folder", "designs_folder", "code_fingerprint",
           "model_fingerprint", "package_versions", "MODEL_SOURCES"]

_PACKAGE = Path(__file__).resolve().parent

#: The files and folders of flexarm whose code computes a run (relative to the package): their digest is
#: :func:`model_fingerprint`.
MODEL_SOURCES = ("plant.py", "plants.py", "plant_protocol.py", "simulator.py", "runner.py", "modes.py", "motion.py",
                 "parameters", "controllers", "design", "linear", "generated", "models", "drives", "elements")


def cache_root() -> Path:
    """The cache folder: ``$FLEXARM_CACHE``, default ``~/.cache/flexarm`` (also when it is set but empty: an empty
    value would otherwise be the current folder, where compiled kernels would be written and ``flexarm cache
    --clear`` would look)."""
    return Path(os.environ.get("FLEXARM_CACHE") or Path.home() / ".cache" / "flexarm")


def version_folder() -> Path:
    """This version's part of the cache folder (``v<version>/``): equations derived on demand live here."""
    return cache_root() / f"v{__version__}"


def compiled_folder() -> Path:
    """Folder of the compiled kernels' artefacts (assembled sources, object code, records)."""
    return version_folder() / "compiled"


def designs_folder() -> Path:
    """Folder of the controllers' design records (:mod:`flexarm.design.design_cache`)."""
    return cache_root() / "designs"


def _digest(paths) -> str:
    digest = hashlib.sha256()
    for f in paths:
        digest.update(str(f.relative_to(_PACKAGE)).encode())
        digest.update(f.read_bytes())
    return digest.hexdigest()


@functools.lru_cache(maxsize=None)
def code_fingerprint() -> str:
    """SHA-256 over every Python source file of flexarm (once per process): any change to the code changes it."""
    return _digest(sorted(_PACKAGE.rglob("*.py")))


def model_fingerprint() -> str:
    """SHA-256 over the source of the model (:data:`MODEL_SOURCES`: generated equations, plant, controllers,
    simulator, modes, parameters, ...).

    Any change to the code that computes a run changes the fingerprint, so a cached run is never reused by
    different code with the same version number.
    """
    files = []
    for entry in MODEL_SOURCES:
        path = _PACKAGE / entry
        files += sorted(path.rglob("*.py")) if path.is_dir() else [path] if path.exists() else []
    return _digest(files)


def package_versions() -> dict[str, str | None]:
    """Versions of Python, flexarm and the libraries that shape the numbers (numba and llvmlite compile the
    closed loop the numbers come from).

    A library this process has imported reports its module's ``__version__`` (the code that ran); one it has
    not imported, its installed distribution's version (``importlib.metadata``: a search of ``sys.path``,
    ~3 ms a package), None if it is not installed.  Found once per process (a sweep writes many records)."""
    return dict(_versions(*(_imported_version(p) for p in _VERSIONED)))


#: The libraries :func:`package_versions` reports, in its order.
_VERSIONED = ("numpy", "scipy", "sympy", "control", "matplotlib", "numba", "llvmlite")


def _imported_version(package: str) -> str | None:
    version = getattr(sys.modules.get(package), "__version__", None)
    return version if isinstance(version, str) else None


def _platform_name() -> str:
    """The operating system, its release, the machine and (on Linux) the C library, as ``platform.platform()``
    names them (``Linux-6.1.0-x86_64-with-glibc2.36``), without the processor field: finding that one starts a
    ``uname -p`` subprocess (~9 ms CPU, ~27 ms wall, once per process that writes a run record), and ``uname -p``
    says "unknown" on most Linux systems, which platform.platform() leaves out too."""
    import platform

    uname = platform.uname()  # (its processor is computed only when read)
    parts = [uname.system, uname.release, uname.machine]
    if uname.system == "Linux":
        name, version = platform.libc_ver()  # (os.confstr on glibc: no file read)
        parts += ["with", name + version]
    text = "-".join(p.strip().replace(" ", "_") for p in parts if p and p.strip())
    return text.replace("/", "-")


@functools.lru_cache(maxsize=None)
def _versions(*imported: str | None) -> tuple:
    """(name, version) pairs of :func:`package_versions`, given the versions already imported (the key: a
    library imported later is then reported as imported)."""
    out: list[tuple[str, str | None]] = [("python", sys.version.split()[0]), ("platform", _platform_name()),
                                         ("flexarm", __version__)]
    for pkg, version in zip(_VERSIONED, imported):
        if version is None:
            from importlib import metadata

            try:
                version = metadata.version(pkg)
            except metadata.PackageNotFoundError:
                version = None
        out.append((pkg, version))
    return tuple(out)
