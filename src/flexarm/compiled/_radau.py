"""The compiled implicit method: Radau IIA of order 5 on the kernel's closed loop (``solver.method = "Radau"``).

The steps are taken in machine code by the kernel's ``radau_advance`` part (``_radau_template.py``: step for
step the algorithm of :class:`scipy.integrate.Radau`, over the loop's compiled right-hand side, with its
Jacobian by forward differences of that function, as SciPy's when it is given none); :class:`RadauIntegration`
is its driver of :class:`flexarm.integration.HybridIntegration`, as :class:`~flexarm.compiled.hybrid.
CompiledIntegration` is DOP853's: the same error control (rtol, atol: SciPy's Radau norm), dense output (the
collocation polynomial, written into the output grid in machine code), events (the part checks the witnesses
of the loop's event table after every accepted step and returns when one changed sign; Python locates and
handles the crossing on the step's dense output, as on the other paths) and stop criteria.

When it is used (the rule, docs/performance.md "The compiled Radau"): when the run asks for ``solver.method =
"Radau"``, or for ``"auto"`` and the measured rule of :mod:`flexarm.compiled.method_choice` estimates it cheaper
than DOP853, and :func:`radau_unsupported_reason` has no objection (a continuous controller; event witnesses the
part evaluates: linear ones and the mass matrix's condition number).  It pays where DOP853's step is set by the
stability of a stiff mode the motion does not excite (the smooth spin-up: ~5x fewer evaluations at n = 4);
where the servo excites the modes (the report's runs) an explicit method takes fewer steps, and the report's
scenarios keep DOP853 (bit-identical results).  Otherwise a ``Radau`` run takes the compiled-rhs path (SciPy's
Radau over the compiled right-hand side), as before.
"""

from __future__ import annotations

import ctypes
import time

import numpy as np

from ..integration import HybridIntegration
from ..parameters.solver import RADAU
from . import _layout as _L
from .packing import kernel_event

__all__ = ["RADAU", "RadauIntegration", "radau_unsupported_reason", "radau_events_reason"]

INTEGRATOR_TEXT = "Radau IIA (order 5) with dense output, numba-compiled (flexarm.compiled._radau)"
#: Accepted steps per call of the part (a return to Python: wall-time limit, Ctrl-C, progress).
STEPS_PER_CALL = 200
_PROTOTYPE = ctypes.CFUNCTYPE(ctypes.c_int64, *[ctypes.c_void_p] * 7, ctypes.c_int64, ctypes.c_double,
                              ctypes.c_int64, ctypes.c_int64)
#: Event witness kinds the part evaluates.
_PART_EVENTS = (_L.EVENT_LINEAR, _L.EVENT_CONDITION, _L.EVENT_TIP_RATIO)
_EPS = np.finfo(float).eps


def radau_unsupported_reason(controller) -> str | None:
    """Why the compiled Radau cannot run this closed loop's controller (None: it can).  Its sample instants are
    DOP853's (the kernel's in-loop updates); a sampled controller's Radau run takes the compiled-rhs path."""
    if controller.sample_time:
        return "a sampled controller (its updates run in the DOP853 loop)"
    return None


def radau_events_reason(events) -> str | None:
    """Why the compiled Radau cannot watch ``events`` (None: it can): it evaluates linear witnesses, the
    condition number and the tip-deflection ratio; contacts, impacts and friction switches are the kernel's DOP853
    loop's."""
    for ev in events:
        packed = kernel_event(ev)
        if packed is None or packed[0] not in _PART_EVENTS:
            # (a StateEvent has no name: its class names it, as the run's method choice has always recorded)
            return f"event {type(ev).__name__} has no witness in the Radau part"
    return None


class RadauIntegration(HybridIntegration):
    """The hybrid integration with the compiled Radau IIA part on ``loop`` (:class:`~flexarm.compiled.loop.
    CompiledLoop` whose event table holds ``events``), tolerances ``rtol``, ``atol`` and ``max_step`` (s).
    Other parameters: :class:`flexarm.integration.HybridIntegration`."""

    def __init__(self, loop, x0, *, rtol: float, atol: float, max_step: float = np.inf, **kwargs):
        super().__init__(loop, x0, **kwargs)
        reason = radau_unsupported_reason(loop.controller) or radau_events_reason(self.event_list)
        if reason is not None:
            raise ValueError(f"the compiled Radau cannot run this closed loop: {reason}")
        k = loop.kernel
        self._fn = _PROTOTYPE(k.part("radau_advance"))
        # the run's wall clock starts after the part is loaded (its first build, 13-16 s CPU, is no part of the run,
        # as the kernel's is not: solver.max_wall_time's automatic limit, solver_stats["wall_time_s"])
        self.wall0 = time.perf_counter()
        nx = self.nx = loop.nx
        nr, ni = _L.radau_sizes(nx)
        self.R, self.RI = np.zeros(nr), np.zeros(ni, dtype=np.int64)
        R = self.R
        R[_L.RD_RTOL], R[_L.RD_ATOL], R[_L.RD_MAX_STEP] = rtol, atol, max_step
        R[_L.RD_NEWTON_TOL] = max(10 * _EPS / rtol, min(0.03, rtol ** 0.5))  # scipy.integrate.Radau's
        o = int(loop.CI[k.CI_W_SIGNS])
        self.kernel_signs = loop.W[o : o + len(self.event_list)]
        self.y = R[_L.RD_ARRAYS : _L.RD_ARRAYS + nx]
        oyo = _L.RD_ARRAYS + 2 * nx
        self.y_old, self.Q = R[oyo : oyo + nx], R[oyo + 4 * nx : oyo + 7 * nx].reshape(3, nx)
        self.kernel_returns = 0
        self.chunk = self.t_end / 100 if self.progress is not None else np.inf
        self.t_stop = min(self.chunk, self.t_end)
        self._args = (*loop._args[:1], *loop._args[2:], R.ctypes.data, self.RI.ctypes.data,
                      self.samples.ctypes.data, self.grid.ctypes.data)
        self._ngrid, self._rhs = int(self.grid.size), int(k.rhs_address)
        if not (self.samples.flags.c_contiguous and self.grid.flags.c_contiguous):
            raise ValueError("samples and grid must be C-contiguous")

    def _call(self, t_stop: float, max_steps: int) -> int:
        W, CF, CI, R, RI, S, grid = self._args
        return int(self._fn(W, CF, CI, R, RI, S, grid, self._ngrid, float(t_stop), int(max_steps), self._rhs))

    def dense(self, t: float) -> np.ndarray:
        """The last accepted step's collocation polynomial at t (s)."""
        R = self.R
        x = (t - R[_L.RD_T_OLD]) / (R[_L.RD_T] - R[_L.RD_T_OLD])
        return self.y_old + x * (self.Q[0] + x * (self.Q[1] + x * self.Q[2]))

    def _segment(self):
        """Integrate from (self.t, self.x) to t_end, an event or a stop (a continuous controller: one segment
        between restarts)."""
        t_bound, _ = self.segment_bound()
        first = self.first_step_of_segment(t_bound)
        R, RI, loop = self.R, self.RI, self.loop
        self.t_acc, self.x_acc = self.t, self.x
        self._read_signs()
        loop.sync_modes()
        loop.refresh_events()
        self.kernel_signs[:] = self.signs
        self.y[:] = self.x
        R[_L.RD_T], R[_L.RD_T_BOUND] = self.t, t_bound
        R[_L.RD_H] = 0.0 if first is None else first  # 0: SciPy's initial-step rule
        RI[_L.RDI_FILLED] = self.filled
        code = self._call(t_bound, 0)
        if code != _L.RHS_OK:
            raise loop.failure(code, float(R[_L.RD_FAIL_T]), loop._view(loop.kernel.CI_W_FAILX).copy())
        while True:
            steps0 = int(RI[_L.RDI_STEPS])
            code = self._call(self.t_stop, STEPS_PER_CALL)
            self.kernel_returns += 1
            self.filled = int(RI[_L.RDI_FILLED])
            t_now = float(R[_L.RD_T])
            new = int(RI[_L.RDI_STEPS]) - steps0
            if new:
                self.t_acc, self.x_acc, self.t_reached = t_now, self.y.copy(), t_now
                self.h_last = float(R[_L.RD_H_STEP])
                self.h_next = float(R[_L.RD_H])
                self._step_accepted(self.h_last, new)
            if code in (_L.ADV_BUDGET, _L.ADV_CHUNK):
                if not self._within_wall_time(t_now, self.y.copy()):
                    return
                if code == _L.ADV_CHUNK:
                    self.t_stop = min(self.t_stop + self.chunk, self.t_end)
                    if self.progress is not None:
                        self.progress(t_now, self.t_end)
                continue
            if code == _L.ADV_FINISHED:
                self.t, self.x = t_now, self.y.copy()
                if self.progress is not None:
                    self.progress(t_now, self.t_end)
                return
            if code == _L.ADV_ATTENTION:
                x_new = self.y.copy()
                outcome = self._events_in_step(self.dense, float(R[_L.RD_T_OLD]), t_now, x_new)
                if outcome != "continue":
                    return
                self.t, self.x = t_now, x_new
                self._call(t_now, -1)  # the step's samples
                self.filled = int(RI[_L.RDI_FILLED])
                if not self._after_step(t_now, x_new, self.h_last, cut_short=t_now >= t_bound):
                    return
                self.kernel_signs[:] = self.signs
                if t_now >= t_bound:
                    return
                continue
            if code == _L.ADV_TOO_SMALL_STEP:
                msg = "Required step size is less than spacing between numbers."
                self._stop("solver_failure", t_now, self.y.copy(), f"solver failure at t = {t_now:.6g} s: {msg}",
                           event_message=msg)
                return
            if code == _L.ADV_NONFINITE_STEP:
                self._stop("non_finite_state", t_now, self.y_old.copy(), f"non-finite state at t = {t_now:.6g} s",
                           event_message="state became NaN/inf after this time")
                return
            # a right-hand-side check failed: in a trial stage, retried from the last accepted state
            self.t_acc, self.x_acc = t_now, self.y.copy()
            if RI[_L.RDI_FAIL_STAGE] and self._stage_failed(t_now, self.y.copy(), float(R[_L.RD_H]), t_bound):
                return
            raise loop.failure(code, float(R[_L.RD_FAIL_T]), loop._view(loop.kernel.CI_W_FAILX).copy())

    def evaluations(self) -> int:
        return int(self.RI[_L.RDI_NFEV]) + int(self.loop.rhs_evaluations)

    def forced_step(self) -> float:
        return float(self.R[_L.RD_MAX_STEP])

    def statistics(self) -> dict:
        stats = super().statistics()
        RI = self.RI
        stats.update(steps=int(RI[_L.RDI_STEPS]), rhs_evaluations=int(RI[_L.RDI_NFEV]),
                     rhs_evaluations_total=int(RI[_L.RDI_NFEV]) + int(self.loop.rhs_evaluations),
                     jacobian_evaluations=int(RI[_L.RDI_NJEV]), lu_decompositions=int(RI[_L.RDI_NLU]),
                     rejected_steps=int(RI[_L.RDI_REJECTED]), kernel_returns=self.kernel_returns)
        return stats
