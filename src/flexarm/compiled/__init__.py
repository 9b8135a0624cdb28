"""Compiled (numba) evaluation and integration of the closed loop, the fast path of :func:`flexarm.runner.run`.

One generic compiled closed loop (:mod:`.loop`, kernel in ``_kernel_template.py``): the plant's generated
equations (emitted in place as LLVM IR by :mod:`._intrinsics`), its axis drives, a
:class:`~flexarm.controllers.linear.LinearController` (continuous or sampled; the report's servo via
``to_linear()``), the event witnesses (:mod:`flexarm.validity`, linear state events) and DOP853 with dense
output.  The run (:mod:`.hybrid`) is :mod:`flexarm.integration`'s hybrid integration: the same stop criteria,
events, sample instants and failure classes as the reference path (:func:`flexarm.simulator.simulate` with
SciPy), which stays the fallback for anything the kernel does not handle (:mod:`.support` decides, and says why:
:func:`select_backend`, :func:`unsupported_reason`).  Machine
code is cached in :func:`cache_dir`; ``flexarm cache clear`` removes it.  Importing this package imports neither
numba nor SciPy.
"""

from .build import cache_dir, kernel_for, kernel_module, numba_available
from .hybrid import CompiledIntegration, evaluated_checks, simulate
from .loop import CompiledLoop
from .packing import linear_form
from .support import select_backend, unsupported_reason

__all__ = ["CompiledIntegration", "CompiledLoop", "cache_dir", "evaluated_checks", "kernel_for", "kernel_module",
           "linear_form", "numba_available", "select_backend", "simulate", "unsupported_reason"]
