"""Compiled (numba) evaluation and integration of the closed loop, the fast path of :func:`flexarm.runner.run`.

The compiled right-hand side is built from the generated equations themselves (see :mod:`.build`), the
integration loop is a numba DOP853 with dense output (:mod:`.loop`), and the reference path
(:func:`flexarm.simulator.simulate` with SciPy) stays the fallback for anything the compiled loop does not
handle.  Machine code is cached in :func:`cache_dir`; :func:`clear_cache` removes it.
"""

from .build import cache_dir, clear_cache, kernel_for, kernel_module, numba_available
from .loop import CompiledLoop, simulate, unsupported_reason

__all__ = ["CompiledLoop", "cache_dir", "clear_cache", "kernel_for", "kernel_module", "numba_available", "simulate",
           "unsupported_reason"]
