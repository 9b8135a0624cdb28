"""A run of :mod:`flexarm.integration` whose end the caller moves: the hybrid integration, advanced step by step.

:class:`flexarm.integration.HybridIntegration` integrates segments between restarts (events, a sampled
controller's instants) with everything a run does (events, stops, failure classes) and its drivers take the
steps: the compiled kernel (:class:`~flexarm.compiled.CompiledIntegration`) or a SciPy solver
(:class:`~flexarm.integration.ScipyIntegration`, also over the compiled right-hand side).  :class:`Stepped`
adds to either driver what a caller's loop needs:

- the segment ends at the caller's time ``t_target`` (or earlier at a sampled controller's instant);
- :meth:`Stepped.hold` writes the caller's inputs into the held states of the controller (a jump of z, like a
  sampled controller's update: the events' ``after_jump`` run, the integration restarts there);
- :meth:`Stepped.snapshot` / :meth:`Stepped.restore` save and restore the whole integration state.

The integrator state carried from one step to the next is what a restart after a sample instant carries: the
step size reached, the witnesses' signs and the discrete modes.  Each step begins with one evaluation of the
closed loop at the new inputs (the held inputs jump there, so the last derivative is stale); nothing else is
restarted.  A run's horizon ``t_end`` only scales its step-collapse threshold and the Zeno rule; the caller may
step past it.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from ..compiled import _layout
from ..events import StateEvent
from ..integration import GRID_TOL, MODEL_FAILURES, ScipyIntegration
from ..plant import condition_number

_W_T, _W_H, _W_H_STEP = _layout.W_T, _layout.W_H, _layout.W_H_STEP
_IW_STEPS, _IW_SMALL, _IW_FILLED = _layout.IW_STEPS, _layout.IW_SMALL, _layout.IW_FILLED
_IW_K_NEXT, _IW_PHASE = _layout.IW_K_NEXT, _layout.IW_PHASE
_CF_T_END = _layout.CF_T_END
_ADV_FINISHED = _layout.ADV_FINISHED

__all__ = ["Stepped", "SteppedScipy", "stepped_compiled", "stepped_loop", "KernelConditionWitness", "KernelReplay"]

#: Starts whose witness signs an arm keeps (:meth:`SteppedCompiled.prime`): the configuration's and a few more.
START_SIGNS_KEPT = 16


class KernelConditionWitness:
    """The condition limit's witness (:class:`flexarm.validity.checks.ConditionLimit`, the kernel's EVENT_CONDITION)
    evaluated from one evaluation of the compiled right-hand side: the event itself in everything else.

    The Python witness builds the free block of the mass matrix from the plant's mass matrix, the drives' equations
    and the controller's inputs (about 130-200 µs); the kernel's evaluation at (t, x) leaves that block's pieces in
    its work array (M, the free coordinates, the drives' added inertias: the same numbers, bit for bit), and the
    block's condition number is then the one the Python witness computes (:func:`flexarm.plant.condition_number`),
    so the witness is the same float (tests/test_stepping_ends.py compares them along episodes that end at a
    near-singular mass matrix) at about a third of the cost; Brent's method asks for it about five times where
    such an episode ends, and the stop's message and record once more (:meth:`condition`, through the event's
    own ``handle`` run on this object).  The kernel evaluates on copies of its work arrays: the integration's are left as they
    were.  Where the kernel's evaluation fails (a matrix it cannot factor, a non-finite state) the event's own
    witness answers.  For loops without discrete modes only (no drive modes, no friction screw, no modal event):
    there the evaluation has no side effect on the drives.

    Parameters
    ----------
    event : StateEvent
        The condition limit (its kernel form EVENT_CONDITION, ``log_limit`` its float).
    loop : flexarm.compiled.CompiledLoop
    log_limit : float
        log(solver.max_condition), the kernel form's float.
    """

    def __init__(self, event, loop, log_limit: float):
        self.event = event
        self.log_limit = float(log_limit)
        self._loop = loop
        self._tables = None  # (the loop's W it was made for, scratch W, scratch IW, the call's arguments, slots)
        self._buf = np.zeros(2 * loop.nx)
        self._free: tuple = (None, None, None)  # (its bytes, the block's index, the coordinates) of the free set
        self._starts: dict = {}  # the witness at the starts seen, by (t, q, q̇, CF but CF_T_END, IW) bytes (initialize)
        self._start_value = None  # (t, q q̇ bytes, witness) while the event's initialize runs on this object

    def __getattr__(self, name):
        if name == "event":  # (not set yet: an instance being copied)
            raise AttributeError(name)
        return getattr(self.event, name)

    def initialize(self, t, x, context):
        """The event's own check at a run's start (its class's ``initialize``, run on this object: it writes no
        attribute, it asks the witness and, beyond the limit, the event's stop), with this witness: the same
        answer at about half the cost, at every reset; at a start (t, q, q̇) of the loop's parameters (its CF but
        the last segment's end, CF_T_END, which the evaluation does not read) and counters (IW) seen before, the
        witness found there then, without an evaluation (a function of those: the free block of M is a function of
        q in loops without discrete modes, whatever the held inputs z the last episode left)."""
        loop = self._loop
        if self._tables is None or self._tables[0] is not loop.W:  # (the loop's tables rebuilt: nothing kept)
            self._starts.clear()
        cf = loop.CF
        q_qd = np.asarray(x, dtype=float)[: 2 * loop.dof]
        key = (float(t), q_qd.tobytes(), cf[:_CF_T_END].tobytes(), cf[_CF_T_END + 1 :].tobytes(), loop.IW.tobytes())
        value = self._starts.get(key)
        if value is None:
            value = self.witness(t, x)
            if len(self._starts) >= START_SIGNS_KEPT:  # (randomised starts: the oldest goes)
                self._starts.pop(next(iter(self._starts)))
            self._starts[key] = value
        # the event's own initialize decides, asking this object's witness, which answers with the value just found
        self._start_value = (float(t), q_qd.tobytes(), value)
        try:
            return type(self.event).initialize(self, t, x, context)
        finally:
            self._start_value = None

    def _scratch(self):
        """The kernel call on copies of the loop's work arrays (made again if the loop's tables were rebuilt)."""
        loop = self._loop
        if self._tables is None or self._tables[0] is not loop.W:
            k = loop.kernel
            W, IW = loop.W.copy(), loop.IW.copy()
            sp = loop._spare_ptr
            args = (k.MODE_RHS, W.ctypes.data, IW.ctypes.data, loop._args[2], loop._args[3], sp, sp, 0,
                    self._buf.ctypes.data)
            CI = loop.CI
            slots = (int(CI[k.CI_I_FREE]), int(CI[k.CI_W_M]), int(CI[k.CI_W_ADDED]))
            self._tables = (loop.W, W, IW, (k.kernel, args, k.rhs_address), slots)
        return self._tables

    def handle(self, t, x, context):
        """The event's own action at its crossing (its class's ``handle``, run on this object, as ``initialize``):
        the stop whose message and record carry κ₁ at the crossing, from :meth:`condition` (the same float as the
        event's Python condition, at a fraction of its cost: where an episode ends at a near-singular mass
        matrix)."""
        return type(self.event).handle(self, t, x, context)

    def _action(self, t, x):
        """The event's stop at (t, x) (its class's, run on this object: with :meth:`condition`), for ``handle`` and
        ``initialize``."""
        return type(self.event)._action(self, t, x)

    def condition(self, t, x) -> float:
        """κ₁ of the free block at (t, x), the event's ``condition`` (the same float, from one kernel evaluation);
        the event's own where the kernel's evaluation fails or the block is not finite."""
        kappa = self._kappa(t, x)
        return self.event.condition(t, x) if kappa is None else kappa

    def _kappa(self, t, x) -> float | None:
        """κ₁ of the free block at (t, x) from the kernel's evaluation (flexarm.plant.condition_number, inf where it
        is not positive definite), or None where the evaluation fails or the block is not finite."""
        loop = self._loop
        source, W, IW, (fn, args, rhs), (o_free, om, oad) = self._scratch()
        W[:] = source
        IW[:] = loop.IW
        nx = loop.nx
        self._buf[:nx] = x
        if fn(*args, float(t), 1, rhs) != _layout.RHS_OK:
            return None
        CI, d = loop.CI, loop.dof
        nf = int(CI[_layout.CI_NFREE])
        free = CI[o_free : o_free + nf]
        key = free.tobytes()
        if key != self._free[0]:  # the free coordinates (the drives' partition: fixed without discrete modes)
            self._free = (key, np.ix_(free, free), free.tolist())
        _, block, coordinates = self._free
        M_ff = W[om : om + d * d].reshape(d, d)[block]
        for j, fj in enumerate(coordinates):  # the drives' positive added inertias (FlexibleArm.free_mass_block)
            added = W[oad + fj]
            if added > 0:
                M_ff[j, j] += added
        if not math.isfinite(M_ff.sum()):
            return None
        return condition_number(M_ff)

    def witness(self, t, x) -> float:
        """The event's witness at (t, x): log(max_condition) - log κ₁ of the free block (as the event's)."""
        kept = self._start_value
        if kept is not None and kept[:2] == (float(t), np.asarray(x, dtype=float)[: 2 * self._loop.dof].tobytes()):
            return kept[2]  # (asked by the event's initialize, at the start :meth:`initialize` just evaluated)
        kappa = self._kappa(t, x)
        if kappa is None:
            return self.event.witness(t, x)
        return self.log_limit - math.log(kappa if math.isfinite(kappa) else 1e300)


class KernelReplay:
    """A kernel call the fast path made and could not use (an event, a stop or a failure inside the step), kept for
    the full driver, which takes the step again from the same start and so makes the same call first.

    The kernel's MODE_ADVANCE from a segment's start (``IW_PHASE`` = PH_START) is a function of its inputs there:
    the time, the first step, the error history, the state y, the witnesses' signs, the counters IW, the segment's
    end (and the loop's constant tables; its other work entries are written before they are read: the full
    driver's retake already starts with what the fast call left in them).  When the full driver's call has those
    inputs, bit for bit, with no smaller budget than the evaluations the call took, :meth:`replay` sets the loop's
    arrays to the kept call's end instead of running it again: the same arrays, the same code.  Anything else: the
    kernel runs (:meth:`replay` returns None).  Where an episode ends at a near-singular mass matrix the step takes
    hundreds of evaluations; the fast path's call was half of that step's kernel time.  Loops without discrete
    modes only (their drives' mode records, which the kernel also writes, stay out of it).

    Parameters
    ----------
    loop : CompiledLoop
        After the call (its arrays at the call's end).
    t, h : float
        The call's start time and first step (s; the kernel's ``W_T`` and ``W_H`` when it began).
    y : ndarray
        The state it began from (held inputs written).
    iw : ndarray
        Its counters IW when it began (``IW_PHASE`` = PH_START).
    t_end : float
        The segment's end (``CF_T_END``).
    code : int
        What it returned.
    """

    def __init__(self, loop, t: float, h: float, y, iw, t_end: float, code: int):
        CI = loop.CI
        oy, osg = int(CI[_layout.CI_W_Y]), int(CI[_layout.CI_W_SIGNS])
        nev = int(CI[int(CI[_layout.CI_I_EVENTS])])
        self._slices = (oy, oy + loop.nx, osg, osg + nev)
        self._start = (float(t), float(h), np.array(y, dtype=float), np.array(iw, dtype=np.int64), float(t_end),
                       loop.W[osg : osg + nev].copy())
        self._end = (loop.W.copy(), loop.IW.copy(), loop._S.copy(), loop._spare.copy())
        self.code = int(code)
        self._used = int(loop.IW[_layout.IW_NFEV]) - int(iw[_layout.IW_NFEV])

    @classmethod
    def after_batch(cls, loop, batch, i: int, held_offset: int, values, t_end: float) -> KernelReplay:
        """The call of loop ``i`` of a :class:`~flexarm.compiled.batch.BatchAdvance` (its start from the batch's
        ``fsave``/``isave`` and the held ``values`` it wrote, as its ``batch_advance`` part began the call)."""
        f = batch.fsave[i]
        t, h = float(f[0]), float(f[1])
        first = min(h, t_end - t)
        y = f[2:].copy()
        y[held_offset : held_offset + len(values)] = values
        iw = batch.isave[i].copy()
        iw[_layout.IW_PHASE] = _layout.PH_START
        return cls(loop, t, first if first > 0.0 else 0.0, y, iw, t_end, int(batch.codes[i]))

    def replay(self, loop, t_stop: float, budget: int) -> int | None:
        """The kept call's code, the loop's arrays (W, IW, samples, spare) set to its end, if this call of
        MODE_ADVANCE has the kept call's inputs; else None (nothing changed)."""
        t, h, y, iw, t_end, signs = self._start
        oy, oy1, osg, osg1 = self._slices
        W, IW = loop.W, loop.IW
        if not (t_stop == math.inf and budget > self._used and W[_W_T] == t and W[_W_H] == h
                and W[_layout.W_ERR_PREV] == 1e-4 and loop.CF[_layout.CF_T_END] == t_end and np.array_equal(IW, iw)
                and np.array_equal(W[oy:oy1], y) and np.array_equal(W[osg:osg1], signs)):
            return None
        W_end, IW_end, S_end, spare_end = self._end
        W[:] = W_end
        IW[:] = IW_end
        loop._S[:] = S_end
        loop._spare[:] = spare_end
        return self.code


class Stepped:
    """Mixin over a :class:`~flexarm.integration.HybridIntegration` driver (it must come first in the bases).

    ``held``: indices in x of the controller states the caller holds (:mod:`flexarm.stepping.held`).
    """

    #: Whether the next step resumes a compiled kernel where the last one ended (the vectorised environment batches
    #: only such runs); a SciPy driver never does.  SteppedCompiled keeps it up to date.
    resumable = False

    def stiff_words(self) -> tuple[str, str]:
        """The stiffness stop's words for a stepped run: its horizon, and the methods that step such a loop."""
        return f"the horizon {self.t_end:g} s", "step it with solver.method = 'Radau' or 'auto' (implicit)"

    def _init_stepping(self, held, holds_inputs: bool = False) -> None:
        held = np.asarray(held, dtype=np.intp)
        #: Whether the inputs u are the held values themselves (held efforts, no controller inside: u = sat(e)),
        #: held over each step: a screw they lock stops its moving axis where the step begins (:meth:`stop_held`).
        #: A controller inside makes u continuous, zero only at instants, where a lock lasts no time.
        self.holds_inputs = bool(holds_inputs)
        indices = held.tolist()  # (in Python: numpy's comparison of a few indices costs more than the rest)
        #: The axes k whose held input e_k (u_k = sat(e_k)), exactly zero where a step begins, stops axis k if it
        #: moves (x[dof + k] != 0): the held inputs are the inputs (:attr:`holds_inputs`) and the axis's drive can
        #: stop held (:attr:`stoppable`, Drive.can_stop_held); () for none.  The test at each step's start then
        #: reads two floats an axis in Python (:meth:`stop_held`), and the environments' fast steps, whose state is
        #: the kernel's, read the same two there (flexarm.envs).
        self.held_stop_axes = tuple(k for k in self.stoppable if k < len(indices)) if self.holds_inputs else ()
        contiguous = bool(indices) and indices == list(range(indices[0], indices[0] + len(indices)))
        self.held = slice(indices[0], indices[0] + len(indices)) if contiguous else held
        self.t_target = 0.0
        self.started = False
        self.bound = (0.0, False)
        self.pre_update = None  # (t_k, x before the update, F at t_k) of the last sample instant

    # ------------------------------------------------------------------ the segments
    def segment_bound(self):
        """(t_bound, at_instant): the caller's time, or a sampled controller's instant t_k at or before it, or a
        continuous controller's held zero before it (:attr:`held_zeros`)."""
        target = self.t_target
        if self.sample_time is not None:
            t_k = self.k_next * self.sample_time
            if t_k <= target + GRID_TOL * max(1.0, target):
                self.bound = (t_k, True)
                return self.bound
        if self.held_zeros and self.j_held < len(self.held_zeros) and self.held_zeros[self.j_held] < target:
            self.bound = (self.held_zeros[self.j_held], False)
            return self.bound
        self.bound = (target, False)
        return self.bound

    def _update_controller(self, f_end=None):
        t_k = self.k_next * self.sample_time
        xd = f_end if f_end is not None else self.loop.derivative(t_k, self.x)
        self.pre_update = (t_k, self.x.copy(), np.array(xd, dtype=float))
        super()._update_controller(xd)

    def start(self) -> None:
        """The checks at t = 0 of a run (the right-hand side at x0, the events' ``initialize``, a sampled
        controller's first update)."""
        try:
            self._start()
        except MODEL_FAILURES as exc:
            self._fail_in_rhs(exc)
        self.started = True

    def hold(self, values) -> bool:
        """Hold ``values`` from now on (the held states of z jump to them at ``self.t``); False if unchanged."""
        values = np.asarray(values, dtype=float)
        if np.array_equal(self.x[self.held], values) or self.status != "completed":
            return False
        pre = self.pre_update
        if self.sample_time is not None and pre is not None and pre[0] == self.t:
            # the controller's update at this instant ran before the caller's inputs came: run it with them
            t_k, x_pre, f_pre = pre
            x = x_pre.copy()
            x[self.held] = values
            self.x = x
            self.k_next -= 1
            self.updates -= 1
            super()._update_controller(f_pre)  # its events' after_jump run there
        else:
            x = self.x.copy()
            x[self.held] = values
            self.x = x
            self._after_jump(self.t)
        self.t_acc, self.x_acc = self.t, self.x
        return True

    def advance_to(self, t: float) -> None:
        """Integrate to ``t`` (s) or to a stop (``self.status`` then says which)."""
        self.t_target = float(t)
        tol = GRID_TOL * max(1.0, self.t_target)
        try:
            self.stop_held()
            while self.status == "completed" and self.t < self.t_target - tol:
                restarts = self.restarts
                self._segment()
                if self.held_zeros:
                    self.held_zero()
                self._after_segment(restarts)
        except MODEL_FAILURES as exc:
            self._fail_in_rhs(exc)

    def stop_held(self) -> bool:
        """Where the caller's step begins (its inputs held from ``self.t`` on): stop the axes whose screw those
        inputs lock, and let the events act on the stopped state
        (:meth:`~flexarm.integration.HybridIntegration._after_jump`; the reset's inputs, replaced at the same
        instant by the first step's, lock nothing). True if a rate dropped to zero (the step then restarts)."""
        if not self.held_stop_axes or self.status != "completed":
            return False
        # the cheap test first (in Python floats: a few numpy calls cost more): u_k = sat(e_k) is zero only where
        # the held e_k is, and a stop needs the axis moving on a drive that stops (a necessary condition only:
        # _stop_held decides). Asking the plant at every zero effort doubled the step's cost (bench_stepping
        # --baseline: base, inputs=efforts 14.7 -> 27.3 us; Reach-v0 at rest 15.2 -> 31.8 us).
        e = self.x[self.held].tolist()
        if 0.0 not in e:
            return False
        d = self.dof
        x = self.x
        if not any(e[k] == 0.0 and x[d + k] != 0.0 for k in self.held_stop_axes):
            return False
        # the jump of a held input, as at a sampled controller's update: the stop, then the events on the state
        # after it (HybridIntegration._after_jump)
        if not self._after_jump(self.t, held=True, only=self.held_stop_axes):
            return False
        self.t_acc, self.x_acc = self.t, self.x
        return True

    def _after_segment(self, restarts) -> None:
        """After a segment (drivers: what to carry to the next one)."""

    # ------------------------------------------------------------------ save and restore
    #: Attributes that are the run's structure (the loop, the plant, the kernel's views, the sample arrays the
    #: kernel writes into), not its state: a snapshot neither copies nor restores them, so a snapshot of one run
    #: restores into another run of the same loop (after a reset).
    STRUCTURE = frozenset({"loop", "plant", "controller", "context", "samples", "grid", "event_list", "y", "f",
                           "kernel_signs", "k", "resume", "solver_class", "options", "held", "fast", "z_free",
                           "start_signs"})

    def _shared(self) -> dict:
        """The objects a snapshot shares instead of copying (memo for copy.deepcopy): the loop, plant,
        controller and events, whose own state the caller saves."""
        memo = {}
        for obj in (self.loop, self.plant, self.controller, self.context, *self.event_list):
            memo[id(obj)] = obj
        return memo

    def snapshot(self) -> dict:
        """The integration's whole state (a deep copy of its attributes but :data:`STRUCTURE`)."""
        state = {k: v for k, v in vars(self).items() if k not in self.STRUCTURE}
        return {"vars": copy.deepcopy(state, self._shared())}

    def restore(self, snap: dict) -> None:
        """Set the state :meth:`snapshot` saved (the snapshot stays unchanged: it can be restored again)."""
        vars(self).update(copy.deepcopy(snap["vars"], self._shared()))


class SteppedScipy(Stepped, ScipyIntegration):
    """:class:`~flexarm.integration.ScipyIntegration` advanced by the caller (the reference and compiled-rhs
    paths)."""

    def __init__(self, loop, x0, *, held, holds_inputs=False, **kwargs):
        super().__init__(loop, x0, **kwargs)
        self._init_stepping(held, holds_inputs)


def stepped_compiled():
    """The class of a compiled run advanced by the caller (``flexarm.compiled`` is imported only when asked)."""
    global _SteppedCompiled
    if _SteppedCompiled is None:
        from ..compiled import CompiledIntegration

        class SteppedCompiled(Stepped, CompiledIntegration):
            """:class:`~flexarm.compiled.CompiledIntegration` advanced by the caller.

            After a segment that reached the caller's time (no event restarted it), the state's (q, q̇) part
            is kept as the end state: at the next segment's start only z changed (the held inputs), so the
            witnesses that depend on neither z nor t keep their signs, as after a sample instant (no Python
            evaluation of the condition number per step).

            The fast path (:attr:`fast`: no sampled controller, every witness independent of z and t, no event
            that acts on a jump): a step that only changed the held inputs resumes the kernel where the last
            segment finished (:class:`flexarm.compiled.resume.Resume`, one call) and keeps the bookkeeping
            :meth:`_segment` would have kept.  Anything but the segment's end (an event, a stop, a failure)
            rewinds the kernel's counters and takes the step again through :meth:`_segment` from the same
            state, which starts the kernel alike: both paths take the same steps
            (tests/test_stepping.py compares them bit for bit).
            """

            def __init__(self, loop, x0, *, held, holds_inputs=False, witnesses=(), **kwargs):
                from ..compiled.resume import Resume

                super().__init__(loop, x0, **kwargs)
                self._init_stepping(held, holds_inputs)
                self.t_stop = np.inf  # no progress chunks: the kernel runs to each segment's end
                self.resume = Resume(loop)
                # (a continuous controller's held zeros: the segments take them (segment_bound) and the kernel is
                # resumed only once the last has passed, _after_segment's resumable)
                self.fast = self.sample_time is None and all(self.z_free) and not any(
                    type(ev).after_jump is not StateEvent.after_jump for ev in self.event_list)
                self.resumable = False  # the kernel's arrays hold the end of the last segment, at self.t
                self._n_events = len(self.event_list)
                #: The witnesses' signs at the first segment's start, by (q, q̇) there (the arm's, kept across its
                #: resets: :meth:`prime`); None: not kept.
                self.start_signs: dict | None = None
                self._sign_key: bytes | None = None  # the key of the first segment's signs, to keep
                # the events whose witness the kernel evaluates ((index, KernelConditionWitness) pairs, the arm's:
                # the condition limits of loops without discrete modes), the same floats as the events' own
                for i, witness in witnesses:
                    self.event_list[i] = witness

            def _read_signs(self):
                super()._read_signs()
                if self._sign_key is not None:  # the first segment from the start: its signs, for the next resets
                    if self.start_signs is not None:
                        if len(self.start_signs) >= START_SIGNS_KEPT:  # (randomised starts: the oldest goes)
                            self.start_signs.pop(next(iter(self.start_signs)))
                        self.start_signs[self._sign_key] = list(self.signs)
                    self._sign_key = None

            def prime(self, start_signs: dict) -> None:
                """After :meth:`start`: let the first step resume the kernel as every later step does (one call, no
                Python witness evaluation), when the start's witness signs are known from an earlier start at the
                same (q, q̇) (``start_signs``, the arm's; filled in here on the first start).

                The fast path only (:attr:`fast`: every witness a function of (q, q̇) alone) and no discrete modes in
                the loop (no modal event, no drive mode): the signs at the start are then those at any earlier start
                from the same (q, q̇), and the kernel's arrays are set up as :meth:`_segment` sets them up for its
                first segment (the same first step, counters and signs), so the first step takes the kernel steps
                the full driver would take (tests/test_stepping.py compares them bit for bit)."""
                loop = self.loop
                if not (self.fast and self.status == "completed" and not loop._mode_axes and not loop._modal_events
                        and self.j_held >= len(self.held_zeros)):  # (a held zero ahead: the segments take it)
                    return
                self.start_signs = start_signs
                key = self.x[: 2 * self.dof].tobytes()
                signs = start_signs.get(key)
                if signs is None:
                    self._sign_key = key  # the full driver's first segment reads them: kept then
                    return
                self.signs = list(signs)
                self.end_state = self.x[: 2 * self.dof].copy()  # (a full-driver retake keeps these signs)
                first = self.first_step_of_segment(np.inf)  # (h_next is None: first_step, uncapped, as _segment's)
                W, IW = loop.W, loop.IW
                self.kernel_signs[:] = self.signs
                self.y[:] = self.x
                W[_W_T] = self.t
                W[_W_H] = 0.0 if first is None else first
                IW[_IW_SMALL] = self.small_steps
                IW[_IW_FILLED] = self.filled
                IW[_IW_K_NEXT] = self.k_next
                self.resumable = True

            def _after_segment(self, restarts) -> None:
                t_bound, at_instant = self.bound
                if self.status == "completed" and not at_instant and self.restarts == restarts and self.t == t_bound:
                    self.end_state = self.x[: 2 * self.dof].copy()
                    # (a held zero ahead needs the segments' bound: no resuming the kernel past it)
                    self.resumable = self.j_held >= len(self.held_zeros)
                else:
                    self.resumable = False

            def hold(self, values) -> bool:
                if not self.fast:
                    self.resumable = False
                    return super().hold(values)
                if self.status != "completed":
                    return False
                x = self.x.copy()
                x[self.held] = values
                self.x = x
                return True

            def advance_to(self, t: float) -> None:
                if self.stop_held():  # a screw the held inputs lock stopped its axis: a new segment
                    self.resumable = False
                if not (self.fast and self.resumable and self.status == "completed"):
                    self.resumable = False
                    return super().advance_to(t)
                t = float(t)
                if not self.t < t - GRID_TOL * max(1.0, t):
                    self.t_target = t
                    return
                IW = self.loop.IW
                counters = IW.copy()
                self.y[self.held] = self.x[self.held]
                if self.h_next is None:  # the first step after prime(): W_H holds _segment's first step
                    first = float(self.loop.W[_W_H])
                else:
                    first = min(self.h_next, t - self.t)
                h = first if first > 0 else 0.0
                code = self.resume(t, h)
                if code != _ADV_FINISHED:  # the full driver takes this step, from the same start
                    if getattr(self.loop, "replays", False):  # its first kernel call is this one (KernelReplay)
                        counters[_IW_PHASE] = _layout.PH_START
                        self.loop.replay = KernelReplay(self.loop, self.t, h, self.x, counters, t, code)
                    IW[:] = counters
                    self.resumable = False
                    return super().advance_to(t)
                self.sync_from_kernel()

            def sync_from_kernel(self) -> None:
                """The bookkeeping of :meth:`_segment` after segments that finished at their end, from the kernel's
                arrays (its state, step size and counters): after a resumed step, or many (the batched advance)."""
                IW, W = self.loop.IW, self.loop.W
                steps = int(IW[_IW_STEPS])
                t_now = float(W[_W_T])
                x = self.y.copy()  # (one copy for the state, the last accepted one and the end state: none of the
                # three is written in place, each is replaced by a new array)
                if steps > self.steps_seen:
                    self.t_acc, self.x_acc = t_now, x
                    self.t_reached, self.h_last = t_now, float(W[_W_H_STEP])
                    self._step_accepted(self.h_last, steps - self.steps_seen)
                    if self._n_events and any(self.rearmed):
                        self.rearmed = [False] * self._n_events
                self.steps_seen = steps
                self.small_steps = int(IW[_IW_SMALL])
                self.filled = int(IW[_IW_FILLED])
                self.t, self.x = t_now, x
                self.t_target = t_now
                self.h_next = float(W[_W_H])
                self.end_state = x[: 2 * self.dof]
                self.resumable = True

            def snapshot(self) -> dict:
                snap = super().snapshot()
                snap["IW"] = self.loop.IW.copy()
                return snap

            def restore(self, snap: dict) -> None:
                super().restore(snap)
                self.loop.IW[:] = snap["IW"]
                self.resumable = False  # the kernel's arrays hold another state: the next step starts afresh

        _SteppedCompiled = SteppedCompiled
    return _SteppedCompiled


_SteppedCompiled = None


def stepped_loop():
    """The class of a stepped arm's compiled loop: a :class:`~flexarm.compiled.CompiledLoop` whose ``advance`` first
    offers the kept result of the same call (:class:`KernelReplay`, set as ``loop.replay`` by the fast path before
    the full driver takes a step it could not finish; used once).  ``replays``: whether the fast path keeps them
    (True for loops without discrete modes, set by the arm)."""
    global _SteppedLoop
    if _SteppedLoop is None:
        from ..compiled import CompiledLoop

        class SteppedLoop(CompiledLoop):
            """:class:`~flexarm.compiled.CompiledLoop` with a kept call to replay (see :func:`stepped_loop`)."""

            replay: KernelReplay | None = None
            replays = False

            def advance(self, t_stop: float, budget: int) -> int:
                kept, self.replay = self.replay, None
                if kept is not None:
                    code = kept.replay(self, t_stop, budget)
                    if code is not None:
                        return code
                return super().advance(t_stop, budget)

        _SteppedLoop = SteppedLoop
    return _SteppedLoop


_SteppedLoop = None
