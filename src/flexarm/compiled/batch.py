"""Many closed loops advanced in one call: the vectorised environment's fast path.

:class:`BatchAdvance` calls the kernel's ``batch_advance`` part (``_kernel_template.py``; compiled on first use
and cached like the kernel) on a table of closed loops (:class:`~flexarm.compiled.CompiledLoop` objects, each
with its own parameters): each one resumes where its last segment finished, as :class:`~flexarm.compiled.
resume.Resume` does for one, with its new held inputs.  The loops' starts are saved, so that a loop whose
step did not reach its end (an event, a stop, a failure) can be put back and stepped by the full driver.
"""

from __future__ import annotations

import ctypes
import functools

import numpy as np

from . import _layout as _L

__all__ = ["BatchAdvance"]

_PROTOTYPE = ctypes.CFUNCTYPE(ctypes.c_int64, ctypes.c_int64, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int64,
                              ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p,
                              ctypes.c_int64)
#: Evaluations per kernel call inside the batch (it calls again until the loop's step ends).
BATCH_BUDGET = 1_000_000_000


class BatchAdvance:
    """Advance the loops of a table together.

    Parameters
    ----------
    kernel : flexarm.compiled.build.Kernel
        The kernel whose ``batch_advance`` part runs the table (any loaded kernel: the records name each loop's
        own kernel).
    n : int
        Number of loops.
    nx : int
        Size of their state vectors (all equal).
    nheld : int
        Held inputs per loop.

    Attributes
    ----------
    codes : ndarray (n,) of int64
        The kernel's code of each loop after a call (ADV_FINISHED: reached t_end; -1: not active).
    yout : ndarray (n, 1 + nx)
        Each loop's time (s) and state at its end.
    fsave, isave : ndarray
        Each loop's start (t, h, y) and counters IW before the call.
    """

    def __init__(self, kernel, n: int, nx: int, nheld: int):
        self._fn = _PROTOTYPE(kernel.part("batch_advance"))
        self.n, self.nx, self.nheld = int(n), int(nx), int(nheld)
        self.records = np.zeros((self.n, _L.BATCH_REC), dtype=np.int64)
        self.codes = np.zeros(self.n, dtype=np.int64)
        self.fsave = np.zeros((self.n, 2 + self.nx))
        self.isave = np.zeros((self.n, _L.IW_SIZE), dtype=np.int64)
        self.yout = np.zeros((self.n, 1 + self.nx))
        self._loops: list = [None] * self.n

    def attach(self, i: int, loop, held_offset: int) -> None:
        """Loop ``i`` is ``loop`` (a CompiledLoop attached to its run's samples), its held inputs at y[held_offset:]."""
        if loop.nx != self.nx:
            raise ValueError(f"closed loop of {loop.nx} states in a batch of {self.nx}")
        k = loop.kernel
        S, grid, ngrid = loop._run
        W, IW, CF, CI = loop._args
        rec = self.records[i]
        rec[[_L.BR_W, _L.BR_IW, _L.BR_CF, _L.BR_CI, _L.BR_S, _L.BR_GRID, _L.BR_NGRID, _L.BR_OUT]] = (
            W, IW, CF, CI, S, grid, ngrid, loop._spare_ptr)
        rec[_L.BR_KERNEL] = ctypes.cast(k.kernel, ctypes.c_void_p).value
        rec[_L.BR_RHS] = k.rhs_address
        rec[_L.BR_HELD] = int(held_offset)
        rec[_L.BR_FSAVE] = i * (2 + self.nx)
        rec[_L.BR_ISAVE] = i * _L.IW_SIZE
        rec[_L.BR_YOUT] = i * (1 + self.nx)
        self._loops[i] = loop  # keep its arrays alive while the table points at them

    def set_active(self, active) -> None:
        """Which loops the next call advances (bool per loop)."""
        self.records[:, _L.BR_ACTIVE] = np.asarray(active, dtype=np.int64)

    def __call__(self, values, t_ends) -> np.ndarray:
        """Advance each active loop i to ``t_ends[i]`` (s) with held inputs ``values[i]`` (values: (n, nheld));
        returns the codes."""
        values = np.ascontiguousarray(values, dtype=np.float64)
        t_ends = np.ascontiguousarray(np.broadcast_to(np.asarray(t_ends, dtype=np.float64), (self.n,)))
        if values.shape != (self.n, self.nheld):
            raise ValueError(f"held inputs of shape {values.shape}: expected ({self.n}, {self.nheld})")
        self._t_ends = t_ends  # alive during the call
        self._fn(self.n, self.records.ctypes.data, values.ctypes.data, self.nheld, t_ends.ctypes.data,
                 self.codes.ctypes.data,
                 self.fsave.ctypes.data, self.isave.ctypes.data, self.yout.ctypes.data, BATCH_BUDGET)
        return self.codes

    def bound(self, values: np.ndarray, t_ends: np.ndarray):
        """The call of :meth:`__call__` on these buffers (float64, C-contiguous, shapes (n, nheld) and (n,), kept
        alive by the caller and rewritten in place before each call), its arguments converted once: ``call()``
        advances the active loops (the codes are in :attr:`codes`).  A single environment's step,
        where converting the arguments at each call costs as much as the Python around it."""
        if values.shape != (self.n, self.nheld) or t_ends.shape != (self.n,) or not (
                values.flags.c_contiguous and t_ends.flags.c_contiguous and values.dtype == t_ends.dtype == np.float64):
            raise ValueError("bound() needs float64 C-contiguous buffers of shapes (n, nheld) and (n,)")
        args = [ctypes.c_int64(self.n), ctypes.c_void_p(self.records.ctypes.data), ctypes.c_void_p(values.ctypes.data),
                ctypes.c_int64(self.nheld), ctypes.c_void_p(t_ends.ctypes.data),
                ctypes.c_void_p(self.codes.ctypes.data), ctypes.c_void_p(self.fsave.ctypes.data),
                ctypes.c_void_p(self.isave.ctypes.data), ctypes.c_void_p(self.yout.ctypes.data),
                ctypes.c_int64(BATCH_BUDGET)]
        self._bound_buffers = (values, t_ends)  # alive while the call may run
        return functools.partial(self._fn, *args)

    def put_back(self, i: int) -> None:
        """Restore loop ``i``'s start (t, step size, y and counters) as saved by the last call."""
        loop = self._loops[i]
        W, IW, CI = loop.W, loop.IW, loop.CI
        oy = int(CI[_L.CI_W_Y])
        W[_L.W_T], W[_L.W_H] = self.fsave[i, 0], self.fsave[i, 1]
        W[oy : oy + self.nx] = self.fsave[i, 2:]
        IW[:] = self.isave[i]
