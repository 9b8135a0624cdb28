"""What flexarm keeps in its cache folder, how much of it this installation still uses, and removing it.

The cache folder is ``$FLEXARM_CACHE`` (default ``~/.cache/flexarm``, :func:`flexarm.provenance.cache_root`).
Everything in it is rebuilt on demand, so removing any of it loses no result, only the time to rebuild:

==========================  ===============================================  ==============================
part                        what                                             rebuilt by
==========================  ===============================================  ==============================
``v<version>/compiled/``    compiled closed loops (machine code): each        the first compiled run of a
                            model's equations, the kernel every model         model (seconds), of this
                            shares, and their parts                           flexarm, numba and CPU
``v<version>/*.py``         equations generated for mode counts that are      the first run with that n
                            not shipped                                       (SymPy, minutes for n = 6)
``designs/``                controller designs (LQR, Kalman filters, ...)     the first run of that design
``v<other version>/``       the same for another flexarm version              that version
==========================  ===============================================  ==============================

Compiled artefacts accumulate: a new flexarm, numba or CPU builds new kernels beside the old ones, and designs
are keyed on the code that computed them.  :func:`prune` removes the files this installation never loads
(:func:`flexarm.compiled.build.stale_artefacts`, :meth:`flexarm.records.JsonRecords.stale_records`); another
environment sharing the folder (another checkout, numba or machine) may still use some of them (it then builds
once more): :func:`prune_report` says, part by part, whose they are likely to be, and ``flexarm cache --prune``
prints it before removing (``--dry-run``: only that, and the files).
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

from .provenance import cache_root, compiled_folder, designs_folder, version_folder
from .records import JsonRecords

__all__ = ["CachePart", "Removal", "clear", "clear_files", "inventory", "prune", "prune_report", "total_size"]


@dataclass(frozen=True)
class CachePart:
    """One part of the cache folder.

    Attributes
    ----------
    name : str
        What it is (``"compiled kernels"``, ``"controller designs"``, ...).
    path : pathlib.Path
    files : int
    size_bytes : int
    stale_files, stale_bytes : int
        Of those, the files this installation never uses (what :func:`prune` removes).
    """

    name: str
    path: Path
    files: int
    size_bytes: int
    stale_files: int = 0
    stale_bytes: int = 0


# What flexarm writes in the cache folder, by part: a file is flexarm's only if its name has one of these forms
# (and, for a design record, its content is a record); anything else there is someone else's and stays.  Compiled:
# a model's closed_loop_<eom>_<digest>.*, the shared kernel's closed_loop_kernel_<digest>.*, parts <stem>+<part>.*
_TMP = r"\.[^/]+\.(?:[a-z0-9_]{8}|\d+)\.tmp"  # an atomic write's temporary file (fileio, compiled.build)
_COMPILED = re.compile(r"closed_loop_[A-Za-z0-9_]+(?:\+[a-z_]+)?\.(?:py|json|[a-z_]+\.o)|" + _TMP)
_COMPILED_BYTECODE = re.compile(r"closed_loop_[^/]+\.(?:nbi|nbc|pyc)")
# the modules flexarm writes and imports from the cache (flexarm.compiled.modules: the vectorised environment's SIMD
# lanes, the environments' compiled step, a stepped arm's sensor readout) in compiled/lanes/, numba's code beside them
_LANES = re.compile(r"(?:lanes|envstep|readout)_[0-9a-f]{16}\.py|" + _TMP)
_LANES_BYTECODE = re.compile(r"(?:lanes|envstep|readout)_[0-9a-f]{16}\.[^/]+\.(?:nbi|nbc|pyc)")
_EQUATIONS = re.compile(r"(?:eom|lin)_[A-Za-z0-9_]+\.py|" + _TMP)
_EQUATIONS_BYTECODE = re.compile(r"(?:eom|lin)_[A-Za-z0-9_]+\.[A-Za-z0-9_.-]+\.pyc")
_DESIGN = re.compile(r"[A-Za-z0-9_.+-]+\.json")


def _is_record(path: Path) -> bool:
    """A keyed JSON record of :class:`flexarm.records.JsonRecords` (``{"key": ..., "value": ...}``)."""
    try:
        with open(path, "rb") as fh:
            data = json.loads(fh.read(64 << 20))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and isinstance(data.get("key"), str) and "value" in data


def _matching(folder: Path, pattern, check=None) -> list[Path]:
    try:
        entries = sorted(folder.iterdir()) if folder.is_dir() and not folder.is_symlink() else []
    except OSError:
        return []
    return [f for f in entries if pattern.fullmatch(f.name) and f.is_file() and not f.is_symlink()
            and (check is None or f.name.startswith(".") or check(f))]


def _design_files() -> list[Path]:
    """The controller design records in ``designs/`` (and their temporary files)."""
    folder = designs_folder()
    return _matching(folder, _DESIGN, _is_record) + _matching(folder, re.compile(_TMP))


def _version_files(folder: Path) -> list[Path]:
    """The files flexarm wrote in version folder ``folder``: compiled artefacts, generated equations and their
    bytecode (by their names: other files there stay)."""
    return (_matching(folder, _EQUATIONS) + _matching(folder / "__pycache__", _EQUATIONS_BYTECODE)
            + compiled_files(folder / "compiled"))


def compiled_files(folder: Path) -> list[Path]:
    """The compiled artefacts flexarm wrote in ``folder`` (a version's ``compiled/``), by their names: the
    kernels and their code, and the modules of :mod:`flexarm.compiled.modules` (the vectorised environment's lanes,
    the environments' compiled step) and their code (``lanes/``)."""
    return (_matching(folder, _COMPILED) + _matching(folder / "__pycache__", _COMPILED_BYTECODE)
            + _matching(folder / "lanes", _LANES) + _matching(folder / "lanes" / "__pycache__", _LANES_BYTECODE))


def total_size(files) -> int:
    """Bytes of ``files`` (a file removed meanwhile counts 0)."""
    total = 0
    for f in files:
        try:
            total += f.stat().st_size
        except OSError:  # removed meanwhile by another process
            pass
    return total


def root() -> Path:
    """The cache folder (``$FLEXARM_CACHE`` or ``~/.cache/flexarm``)."""
    return cache_root()


_VERSION_FOLDER = re.compile(r"v\d+(\.\d+)+[0-9A-Za-z.+-]*")


def _version_folders() -> list[Path]:
    """The per-version folders flexarm made in the cache folder (``v0.1.0``: a version name holding compiled
    kernels or generated equations); nothing else there is touched, whatever ``FLEXARM_CACHE`` points at."""
    if not root().is_dir():
        return []
    return [d for d in sorted(root().iterdir()) if d.is_dir() and not d.is_symlink()
            and _VERSION_FOLDER.fullmatch(d.name) and _version_files(d)]


def _stale() -> dict[str, list[Path]]:
    """Part name -> the files of it this installation never uses (flexarm's files only)."""
    from .compiled.build import stale_artefacts

    ours = set(compiled_files(compiled_folder()))
    designs = set(_design_files())
    other = [f for d in _version_folders() if d.name != version_folder().name for f in _version_files(d)]
    return {"compiled kernels": [f for f in stale_artefacts() if f in ours],
            "controller designs": [f for f in JsonRecords(designs_folder()).stale_records() if f in designs],
            "other flexarm versions": other}


def inventory() -> list[CachePart]:
    """The parts of the cache folder with their sizes, and what of each this installation never uses."""
    here = version_folder()
    compiled = compiled_folder()
    stale = _stale()
    parts = [
        ("compiled kernels", compiled, compiled_files(compiled)),
        ("generated equations", here, _matching(here, _EQUATIONS) + _matching(here / "__pycache__",
                                                                             _EQUATIONS_BYTECODE)),
        ("controller designs", designs_folder(), _design_files()),
        ("other flexarm versions", root(), stale["other flexarm versions"]),
    ]
    out = []
    for name, path, files in parts:
        old = stale.get(name, [])
        out.append(CachePart(name, path, len(files), total_size(files), len(old), total_size(old)))
    return out


@dataclass(frozen=True)
class Removal:
    """What :func:`prune` or :func:`clear` really removed, and what it could not.

    Attributes
    ----------
    files, size_bytes : int
        Removed.
    failed, failed_bytes : int
        Files it tried to remove but could not (a read-only cache folder), and their size.
    reason : str
        Why the first of those failed ("" if none did).
    """

    files: int
    size_bytes: int
    failed: int = 0
    failed_bytes: int = 0
    reason: str = ""

    def __iter__(self):  # (files, bytes), as before
        return iter((self.files, self.size_bytes))


def remove(files) -> Removal:
    """Unlink ``files``; what was removed and what could not be (:class:`Removal`)."""
    count = freed = failed = failed_bytes = 0
    reason = ""
    for f in files:
        try:
            size = f.stat().st_size
        except OSError:  # removed meanwhile
            continue
        try:
            os.unlink(f)
        except FileNotFoundError:
            continue
        except OSError as exc:
            failed += 1
            failed_bytes += size
            reason = reason or (exc.strerror or str(exc))
            continue
        count += 1
        freed += size
    return Removal(count, freed, failed, failed_bytes, reason)


def _kernel_origin(path: Path, toolchain: str) -> str:
    """Why the stale compiled artefact ``path`` is not this installation's, from its kernel's record (the
    ``.json`` beside it names the toolchain it was built with): ``"toolchain"`` (another numba, llvmlite, NumPy,
    Python or CPU), ``"code"`` (the same toolchain, other templates or equations: another checkout or version of
    flexarm's code sharing the folder, or this one before a change) or ``"unknown"`` (no readable record)."""
    stem = path.name.split(".", 1)[0]
    try:
        with open(path.parent / f"{stem}.json", "rb") as fh:
            record = json.loads(fh.read(1 << 20))
    except (OSError, ValueError):
        return "unknown"
    built = record.get("toolchain") if isinstance(record, dict) else None
    if not isinstance(built, str):
        return "unknown"
    return "code" if built == toolchain else "toolchain"


def prune_report() -> list[tuple[str, list[Path], str]]:
    """What :func:`prune` would remove, part by part: (part name, files, why they are not this installation's).

    Nothing here can prove a file unused by every environment sharing the cache folder (another checkout,
    numba or machine with the same ``FLEXARM_CACHE``): the reasons say whose the files are likely to be, so that
    a user sees what a prune costs the others (one rebuild each)."""
    from .compiled.build import _toolchain

    stale = _stale()
    out = []
    kernels = stale["compiled kernels"]
    if kernels:
        toolchain = _toolchain()
        origins: dict[str, int] = {}
        for f in kernels:
            origin = "unknown" if f.parent.name == "__pycache__" else _kernel_origin(f, toolchain)
            origins[origin] = origins.get(origin, 0) + 1
        text = {"toolchain": "built by another numba, NumPy, Python or CPU (another environment or machine)",
                "code": "built by this toolchain from other flexarm code (another checkout or version sharing "
                        "the folder, or this one before a change)",
                "unknown": "without a build record (bytecode, parts of removed kernels)"}
        out.append(("compiled kernels", kernels,
                    "; ".join(f"{n} {text[k]}" for k, n in sorted(origins.items(), key=lambda kv: kv[0]))))
    if stale["controller designs"]:
        out.append(("controller designs", stale["controller designs"], "computed by other flexarm code"))
    if stale["other flexarm versions"]:
        names = sorted({f.relative_to(root()).parts[0] for f in stale["other flexarm versions"]})
        out.append(("other flexarm versions", stale["other flexarm versions"], "of " + ", ".join(names)))
    return out


def prune() -> Removal:
    """Remove the files this installation never uses (stale compiled kernels, controller designs computed by
    other code, other flexarm versions' caches): flexarm's files only (:func:`inventory`'s); returns what was
    removed and what could not be.  Another environment sharing the cache folder may still use some of them
    (:func:`prune_report` says whose they are likely to be); it then builds them once more."""
    folders = _version_folders()  # before their files go: an emptied one no longer looks like flexarm's
    removal = remove([f for files in _stale().values() for f in files])
    for d in folders:
        _remove_empty_folders(d)  # the emptied folders of other versions
    return removal


def clear_files() -> list[Path]:
    """The files :func:`clear` removes: those flexarm wrote in its version folders and its controller designs."""
    return [f for d in _version_folders() for f in _version_files(d)] + _design_files()


def clear() -> Removal:
    """Remove everything flexarm keeps in the cache folder (every part is rebuilt on demand): the files of its
    version folders and its controller designs that flexarm wrote, nothing else (``FLEXARM_CACHE`` may point at
    a folder shared with other programs, and a file someone put beside flexarm's stays); returns what was
    removed and what could not be."""
    folders = _version_folders()
    files = clear_files()
    removal = remove(files)
    for folder in folders + [designs_folder()]:
        _remove_empty_folders(folder)
    from .compiled.build import forget_loaded

    forget_loaded()  # and forget the kernels this process loaded from it
    return removal


def _remove_empty_folders(folder: Path) -> None:
    """Remove ``folder`` and the sub-folders flexarm makes in it (``compiled``, ``__pycache__``) if empty."""
    for sub in ("compiled/lanes/__pycache__", "compiled/lanes", "compiled/__pycache__", "compiled", "__pycache__",
                "."):
        path = folder / sub
        if path.is_dir() and not path.is_symlink():
            try:
                path.rmdir()
            except OSError:  # not empty
                pass


def human_size(size_bytes: int) -> str:
    """``12.3 MB`` (decimal units: 1 MB = 10⁶ bytes)."""
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if size_bytes >= scale:
            return f"{size_bytes / scale:.1f} {unit}"
    return f"{size_bytes} bytes"
