"""What flexarm keeps in its cache folder, how much of it this installation still uses, and removing it.

The cache folder is ``$FLEXARM_CACHE`` (default ``~/.cache/flexarm``, :func:`flexarm.generated.cache_dir`).
Everything in it is rebuilt on demand, so removing any of it loses no result, only the time to rebuild:

==========================  ===============================================  ==============================
part                        what                                             rebuilt by
==========================  ===============================================  ==============================
``v<version>/compiled/``    compiled closed loops (machine code; a few MB     the first compiled run of a
                            each) and their parts                             model (seconds)
``v<version>/*.py``         equations generated for mode counts that are      the first run with that n
                            not shipped                                       (SymPy, minutes for n = 6)
``designs/``                controller designs (LQR, Kalman filters, ...)     the first run of that design
``v<other version>/``       the same for another flexarm version              that version
==========================  ===============================================  ==============================

Compiled artefacts accumulate: a new flexarm, numba or CPU builds new kernels beside the old ones, and designs
are keyed on the code that computed them.  :func:`prune` removes the files this installation never loads
(:func:`flexarm.compiled.build.stale_artefacts`, :meth:`flexarm.cache.JsonRecords.stale_records`); another
environment sharing the folder may still use some of them (it then builds once more).
"""

from __future__ import annotations

import re
import shutil
from dataclasses import dataclass
from pathlib import Path

__all__ = ["CachePart", "clear", "inventory", "prune"]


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


def _files(folder: Path) -> list[Path]:
    return [f for f in folder.rglob("*") if f.is_file()] if folder.is_dir() else []


def _size(files) -> int:
    total = 0
    for f in files:
        try:
            total += f.stat().st_size
        except OSError:  # removed meanwhile by another process
            pass
    return total


def root() -> Path:
    """The cache folder (``$FLEXARM_CACHE`` or ``~/.cache/flexarm``)."""
    from .generated import cache_dir

    return cache_dir()


_VERSION_FOLDER = re.compile(r"v\d+(\.\d+)+[0-9A-Za-z.+-]*")


def _version_folders() -> list[Path]:
    """The per-version folders flexarm made in the cache folder (``v0.1.0``: a version name holding compiled
    kernels or generated equations); nothing else there is touched, whatever ``FLEXARM_CACHE`` points at."""
    if not root().is_dir():
        return []
    return [d for d in sorted(root().iterdir()) if d.is_dir() and _VERSION_FOLDER.fullmatch(d.name)
            and ((d / "compiled").is_dir() or any(d.glob("eom_*.py")) or any(d.glob("lin_*.py")))]


def _stale() -> dict[str, list[Path]]:
    """Part name -> the files of it this installation never uses."""
    from . import __version__
    from .cache import JsonRecords
    from .compiled.build import stale_artefacts

    other = [f for d in _version_folders() if d.name != f"v{__version__}" for f in _files(d)]
    return {"compiled kernels": stale_artefacts(), "controller designs": JsonRecords(root() / "designs").stale_records(),
            "other flexarm versions": other}


def inventory() -> list[CachePart]:
    """The parts of the cache folder with their sizes, and what of each this installation never uses."""
    from . import __version__
    from .compiled.build import cache_dir as compiled_dir

    here = root() / f"v{__version__}"
    compiled = compiled_dir()
    stale = _stale()
    parts = [
        ("compiled kernels", compiled, _files(compiled)),
        ("generated equations", here, [f for f in here.glob("*.py") if f.is_file()] if here.is_dir() else []),
        ("controller designs", root() / "designs", _files(root() / "designs")),
        ("other flexarm versions", root(), stale["other flexarm versions"]),
    ]
    out = []
    for name, path, files in parts:
        old = stale.get(name, [])
        out.append(CachePart(name, path, len(files), _size(files), len(old), _size(old)))
    return out


def prune() -> tuple[int, int]:
    """Remove the files this installation never uses (stale compiled kernels, controller designs computed by
    other code, other flexarm versions' caches); returns (files removed, bytes freed)."""
    count = freed = 0
    folders = _version_folders()  # before their files go: an emptied one no longer looks like flexarm's
    for files in _stale().values():
        for f in files:
            try:
                size = f.stat().st_size
                f.unlink()
            except OSError:  # removed meanwhile, or not ours to remove
                continue
            count += 1
            freed += size
    for d in folders:
        _remove_empty_folders(d)  # the emptied folders of other versions
    return count, freed


def clear() -> tuple[int, int]:
    """Remove everything flexarm keeps in the cache folder (every part is rebuilt on demand): its version folders
    and its controller designs, nothing else (``FLEXARM_CACHE`` may point at a folder shared with other
    programs); returns (files, bytes)."""
    folders = _version_folders() + ([root() / "designs"] if (root() / "designs").is_dir() else [])
    files = [f for d in folders for f in _files(d)]
    size = _size(files)
    for folder in folders:
        shutil.rmtree(folder, ignore_errors=True)
    from .compiled.build import clear_cache

    clear_cache()  # and forget the kernels this process loaded from it
    return len(files), size


def _remove_empty_folders(folder: Path) -> None:
    if not folder.is_dir():
        return
    for child in folder.iterdir():
        if child.is_dir():
            _remove_empty_folders(child)
    try:
        folder.rmdir()
    except OSError:  # not empty
        pass


def human_size(size_bytes: int) -> str:
    """``12.3 MB`` (decimal units: 1 MB = 10⁶ bytes)."""
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if size_bytes >= scale:
            return f"{size_bytes / scale:.1f} {unit}"
    return f"{size_bytes} bytes"
