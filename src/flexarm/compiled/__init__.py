"""Compiled (numba) evaluation and integration of the closed loop, the fast path of :func:`flexarm.runner.run`.

One generic compiled closed loop (:mod:`.loop`, kernel in ``_kernel_template.py``): the plant's generated
equations (emitted in place as LLVM IR by :mod:`._intrinsics`), its axis drives, a continuous
:class:`~flexarm.controllers.linear.LinearController` (the report's servo via ``to_linear()``) and DOP853 with
dense output.  The reference path (:func:`flexarm.simulator.simulate` with SciPy) stays the fallback for anything
the kernel does not handle (:func:`unsupported_reason`).  Machine code is cached in :func:`cache_dir`;
:func:`clear_cache` removes it.  Importing this package imports neither numba nor SciPy.
"""

from .build import cache_dir, clear_cache, kernel_for, kernel_module, numba_available
from .loop import CompiledLoop, linear_form, simulate, unsupported_reason

__all__ = ["CompiledLoop", "cache_dir", "clear_cache", "kernel_for", "kernel_module", "linear_form",
           "numba_available", "simulate", "unsupported_reason"]
