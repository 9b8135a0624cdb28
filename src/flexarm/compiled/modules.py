"""Python modules that flexarm assembles, writes into its artefact cache and imports from there.

A module whose functions numba compiles with ``cache=True`` keeps their machine code beside its source file.  For a
module of the installed package that would be the package's own folders (``site-packages/flexarm/...``, or numba's
user-wide folder when those are read-only), outside flexarm's cache folder, where ``flexarm cache`` could neither
list nor clear it.  So such code is kept as a template text in the package and loaded through
:func:`cached_module`: the text is written to ``<cache>/<version>/compiled/lanes/<prefix>_<digest>.py`` (the
digest of the text and numba's version) and imported from there, and numba's cache lands in that folder's
``__pycache__`` (``flexarm.cache_inventory`` knows both by their names).  The vectorised environment's SIMD lanes
(:mod:`flexarm.compiled.lanes`), the environments' compiled step (:mod:`flexarm.envs._batch_observe`) and a stepped
arm's sensor readout (:func:`flexarm.stepping.observation.readout_function`) load so.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
from functools import cache
from types import ModuleType

from ..fileio import atomic_write_text

__all__ = ["MODULES_FOLDER", "cached_module", "module_digest"]

#: The sub-folder of the compiled artefacts' folder that holds these modules.
MODULES_FOLDER = "lanes"


def module_digest(text: str) -> str:
    """16 hex digits of the SHA-256 of ``text`` and numba's version (numba's cached code is keyed on its release)."""
    import numba

    return hashlib.sha256((text + numba.__version__).encode()).hexdigest()[:16]


@cache
def cached_module(text: str, prefix: str) -> ModuleType:
    """The module of source ``text``, written to the artefact cache as ``<prefix>_<digest>.py`` (atomically, only if
    absent or different) and imported once per process under the name ``_flexarm_<prefix>_<digest>``; if the cache
    cannot be written, written to a private temporary folder that this process removes when it ends
    (:func:`flexarm.fileio.private_temporary_folder`).

    Parameters
    ----------
    text : str
        The module's source (absolute imports only: it is not part of the package).
    prefix : str
        The file name's prefix, one that ``flexarm.cache_inventory`` lists as flexarm's.
    """
    from ..fileio import private_temporary_folder, writable_folder
    from .build import cache_dir

    digest = module_digest(text)
    folder = cache_dir() / MODULES_FOLDER
    path = folder / f"{prefix}_{digest}.py"
    if writable_folder(folder):
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            atomic_write_text(path, text)  # (its temporary name is one flexarm cache clear knows as flexarm's)
    else:  # a read-only cache: numba's cached code needs a writable __pycache__ beside the module (it refuses to
        # compile otherwise), so the module goes to a private temporary folder, compiled in every process then
        path = private_temporary_folder("flexarm-compiled-") / path.name
        path.write_text(text, encoding="utf-8")
    name = f"_flexarm_{prefix}_{digest}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
