"""N arms stepped in one compiled call: :class:`ArmVectorEnv`, Gymnasium's ``VectorEnv`` of :class:`ArmEnv`.

Each arm is an :class:`~flexarm.envs.arm_env.ArmEnv` of its own (its own parameters: ``reset(options=...)``
randomises payload, EI, goal and initial state per arm; its own seeded generator), and a step advances every
arm whose last step finished at its end through the kernel's ``batch_advance`` part
(:class:`flexarm.compiled.batch.BatchAdvance`): one call for all of them, no Python per arm.  An arm whose step
meets an event, a stop or a failure is put back and takes that step through its own driver, as the single
environment would; so arm i's trajectory is bit for bit the one of an :class:`ArmEnv` given arm i's actions
(tests/test_envs.py).  The rest of a step is compiled too (:mod:`flexarm.envs._batch_observe`): the actions'
check, the step's masks and lists of arms, and the observations, deflection checks, rewards, truncations and
infos of every arm the batch stepped, in one call of the function :class:`ArmEnv` calls for its one arm, so that
they are the single environment's bit for bit.

Autoreset: Gymnasium's ``NEXT_STEP`` mode (an arm that ended is reset by the next ``step``, which returns its
first observation with reward 0).  ``reset(options={"reset_mask": mask, ...})`` resets only the masked arms.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..compiled._layout import ADV_FINISHED
from ..compiled.lanes import LaneAdvance
from ..compiled.lanes import lane_structure as lane_structure_of
from ..errors import ParameterError, format_value
from ..stepping.arm import checked_seed
from ..stepping.integration import KernelReplay
from ..stepping.observation import NOISE_BLOCK
from ._batch_observe import OUT_BEYOND, BatchObserver, step_functions
from .arm_env import ArmEnv, _gym, checked_actions
from .tasks import REACH, SETTLE

__all__ = ["ArmVectorEnv", "ReachVectorEnv", "SettleVectorEnv"]

_gymnasium = _gym()
_FINISHED = ADV_FINISHED  # the kernel reached the step's end


#: Most arms of a vector environment: each is a stepped arm of its own (about 0.2 MB and 10 ms to build, measured
#: 2026-12-25 on the shared machine): 16,384 of them take about 3 GB and 3 min.
MAX_ARMS = 16_384


class ArmVectorEnv(_gymnasium.vector.VectorEnv):
    """``num_envs`` arms of one configuration, stepped together (Gymnasium's ``VectorEnv``).

    Each arm has its own parameters (``reset(options=...)`` randomises per arm) and seeded generator; arm i's
    trajectory is bit for bit that of a single :class:`~flexarm.envs.arm_env.ArmEnv` given arm i's actions.
    Autoreset mode ``NEXT_STEP``.

    Parameters
    ----------
    num_envs : int
        Number of arms, >= 1 and <= :data:`MAX_ARMS`.
    config : str, os.PathLike or RunConfig, optional
        A scenario name, a TOML file or a configuration (default: the task's, ``"fast"``).
    lanes : bool, optional
        Step the arms LANES at a time in SIMD lanes (:mod:`flexarm.compiled.lanes`; default True) where the
        configuration allows it (held efforts: ``Reach-v0``), else each through the kernel; the same bits either way.
    threads : int, optional
        Threads stepping the lanes (default 1), each with a pool of its own: on two free cores they can shorten
        the wall time of the lanes' part of a step, never its CPU time, and each pool ends its step with its own
        tail of arms that need the most attempts (the "threads=2" rows of benchmarks/records/bench_stepping.md:
        about one thread's wall time, at more CPU, on the shared 2-core machine).
    **kwargs
        The keyword arguments of :class:`flexarm.envs.arm_env.ArmEnv` (``task``, ``dt``, ``horizon``, …), the
        same for every arm.
    """

    metadata = {"render_modes": [], "autoreset_mode": _gymnasium.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, config=None, *, lanes: bool = True, threads: int = 1, **kwargs):
        # (num_envs = 10**9 built arms for days, 0.2 MB each, until the memory ran out)
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or not 1 <= num_envs <= MAX_ARMS:
            raise ParameterError(f"num_envs = {format_value(num_envs)} is invalid: must be an integer >= 1 and <= "
                                 f"{MAX_ARMS:,} (each arm a stepped arm of its own: about 0.2 MB and 10 ms to build)")
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
            raise ParameterError(f"threads = {format_value(threads)} is invalid: must be an integer >= 1")
        if not isinstance(lanes, (bool, np.bool_)):  # ("no" or 0 would be taken as true or false silently)
            raise ParameterError(f"lanes = {format_value(lanes)} is invalid: must be true or false")
        self.num_envs = int(num_envs)
        self.envs = [ArmEnv(config, **kwargs) for _ in range(self.num_envs)]
        for env in self.envs:  # (this environment steps them: their own fast step would not be taken)
            env._own_fast_step = False
        first = self.envs[0]
        self.render_mode = None
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = _gymnasium.vector.utils.batch_space(first.observation_space, self.num_envs)
        self.action_space = _gymnasium.vector.utils.batch_space(first.action_space, self.num_envs)
        self.dt, self.residual = first.dt, first.action_mode == "residual"
        arm = first.arm
        self.dof = arm.dof
        self.nx = arm.loop.nx if arm.kernel_loop else None
        self._batch = None
        self._lanes = None  # the SIMD advance of blocks of arms (flexarm.compiled.lanes), where it applies
        self._lane_structure = None
        self._lane_ok = np.zeros(self.num_envs, dtype=bool)  # arm i's loop has the lanes' structure
        self._lane_loops: list = [None] * self.num_envs  # the loop each flag is of
        if arm.kernel_loop and all(e.arm.run.fast for e in self.envs):
            from ..compiled.batch import BatchAdvance

            self._batch = BatchAdvance(arm.loop.kernel, self.num_envs, self.nx, arm.n_inputs)
            structure, _ = lane_structure_of(arm.loop)
            # the arm's generated equations (StructuralModel.eom); a module made in memory has no __file__
            eom_file = getattr(arm.plant.model.eom, "__file__", None)
            if structure is not None and eom_file is not None and lanes:
                self._lane_structure = structure
                self._lanes = LaneAdvance(self._batch, Path(eom_file).read_text(encoding="utf-8"), structure,
                                          threads=threads)
        # the batched arms' observations, rewards and checks in one compiled call (flexarm.envs._batch_observe, the
        # single environment's arithmetic): where the arms' outputs are linear in the state
        self._vectorised = (self._batch is not None and arm.sensors.linear_outputs() is not None
                            and not first._needs_qdd)
        self._observer = BatchObserver(self.num_envs, first, NOISE_BLOCK)
        self._fn = step_functions()
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._all_reset = False  # every arm has been reset (a step before is refused)
        self._runnable = np.zeros(self.num_envs, dtype=bool)  # (_refresh)
        #: axis k of arm i may stop where its held effort is zero and it moves (its run's held_stop_axes; _attach)
        self._stops = np.zeros((self.num_envs, 3), dtype=bool)
        self._k = self._observer.k  # each arm's steps taken (the observer reads them)
        self._values = np.zeros((self.num_envs, arm.n_inputs))
        self._t_ends = np.zeros(self.num_envs)  # each arm's end of its next step, s
        self._scale = np.ascontiguousarray(first.scale, dtype=float)
        self._obs = self._observer.obs  # every arm's last observation (the observer writes the batched arms')
        self._stale = np.zeros(self.num_envs, dtype=bool)  # the arm's Python bookkeeping lags its kernel
        # a step's masks and lists of arms (flexarm.envs._batch_observe.plan_step, after_lanes, settle)
        self._fast, self._try_lane, self._rest, self._done = (np.zeros(self.num_envs, dtype=bool) for _ in range(4))
        self._lists = np.zeros((2, self.num_envs), dtype=np.int64)
        self._runs: list = [None] * self.num_envs  # the run each arm's record in the batch was attached to
        self._declined = np.full(self.num_envs, -1, dtype=np.int64)  # (the codes of arms no call advanced)
        # each arm's validity record (its largest |tip deflection| / r and when, SimulatedArm._largest) kept here
        # across batched steps, written to the arm when its bookkeeping is brought up to date (_sync)
        self._largest = self._observer.largest[:, 0]
        self._largest_at = self._observer.largest[:, 1]

    # ------------------------------------------------------------------ per arm
    def _sync(self, i: int) -> None:
        """Bring arm i's Python bookkeeping up to its kernel's state (after batched steps)."""
        if self._stale[i]:
            env = self.envs[i]
            arm = env.arm
            arm.run.sync_from_kernel()
            arm.steps = int(self._k[i])
            env._k = int(self._k[i])
            if self._largest[i] > arm._largest[0]:
                arm._largest = (float(self._largest[i]), float(self._largest_at[i]))
            self._stale[i] = False

    def _refresh(self, i: int) -> None:
        """Whether arm i can take its next step in the batch: running, its last step reached its end (resumable).
        Kept per arm (read at every step) and refreshed wherever Python moves the arm: a reset, a step on its
        own, a check of the arm, a call."""
        arm = self.envs[i]._arm_now  # (no sync: read only)
        self._runnable[i] = arm._status == "running" and arm.run.resumable

    def _reload(self, i: int) -> None:
        """Take arm i's validity record from the arm (after it stepped, reset or was called on its own)."""
        self._largest[i], self._largest_at[i] = self.envs[i]._arm_now._largest

    def _attach(self, i: int) -> None:
        """Point the batch's record i at arm i's loop and its run's sample arrays (new at every reset)."""
        env = self.envs[i]
        if self._batch is not None:
            self._batch.attach(i, env.arm.loop, int(env.arm.held_indices[0]))
        if self._lanes is not None and env.arm.loop is not self._lane_loops[i]:  # (a loop's structure is fixed)
            structure, _ = lane_structure_of(env.arm.loop)
            self._lane_ok[i] = structure is not None and np.array_equal(structure, self._lane_structure)
            self._lane_loops[i] = env.arm.loop
        if self.residual:
            self._values[i, :3] = env.goal
        self._runs[i] = env._arm_now.run
        self._stops[i] = [k in env._arm_now.run.held_stop_axes for k in range(3)]
        if self._vectorised:
            arm = env._arm_now
            self._observer.set_arm(i, env._linear_outputs(arm), arm.tip.L1, env.goal, env.tip_goal)

    def _reset_one(self, i: int, seed=None, options=None):
        obs, info = self.envs[i].reset(seed=seed, options=options)
        self._stale[i] = False
        self._k[i] = 0
        self._attach(i)
        self._reload(i)
        self._refresh(i)
        return obs, info

    # ------------------------------------------------------------------ Gymnasium
    def reset(self, *, seed=None, options=None):
        """Reset every arm, or those of ``options["reset_mask"]``.

        Parameters
        ----------
        seed : int or sequence of int, optional
            One seed (arm i gets seed + i) or one per arm.
        options : dict, optional
            As :meth:`flexarm.envs.arm_env.ArmEnv.reset`'s (drawn per arm), and ``reset_mask`` (bool, one per arm:
            Gymnasium's autoreset mask, an array of shape (num_envs,) of bools or of the integers 0 and 1): reset
            only those.

        Returns
        -------
        observations : ndarray of float32, shape (num_envs, m)
            Every arm's observation.
        infos : dict
            Gymnasium's vector info: each key an array over the arms, with its ``_key`` mask.

        Raises
        ------
        flexarm.errors.ParameterError
            For a mask that is not booleans (1.5 or "no" were read as True) or of the wrong length, seeds of the
            wrong length, or ``record`` (the batched steps are not recorded).
        """
        if options is not None and not isinstance(options, dict):
            raise ParameterError(f"options = {format_value(options)} is invalid: must be a dict (reset_mask and "
                                 "the single environment's options)")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if options.get("record"):
            raise ParameterError("options record = True is for the single environment (ArmEnv): the vector "
                                 "environment's batched steps are not recorded")
        mask = np.ones(self.num_envs, dtype=bool) if mask is None else _checked_mask(mask, self.num_envs)
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [checked_seed(seed) + i for i in range(self.num_envs)]  # (-1 was Gymnasium's seeding error)
        elif isinstance(seed, (list, tuple, np.ndarray)):
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ParameterError(f"seed has {len(seeds)} values: must be one int or {self.num_envs}")
            seeds = [None if s is None else checked_seed(s) for s in seeds]
        else:  # (1.5 was "TypeError: 'float' object is not iterable")
            raise ParameterError(f"seed = {format_value(seed)} is invalid: must be None, an integer >= 0 (arm i gets "
                                 f"seed + i) or a list of {self.num_envs} (one per arm)")
        infos = {}
        for i in np.flatnonzero(mask):
            obs, info = self._reset_one(int(i), seeds[i], options)
            self._obs[i] = obs
            infos = self._add_info(infos, info, int(i))
            self._autoreset[i] = False
        self._all_reset = all(env.tip_goal is not None for env in self.envs)
        return self._obs.copy(), infos

    def _add_info(self, infos, info, i):
        for key, value in info.items():
            if key not in infos:
                dtype = float if isinstance(value, (float, int)) and not isinstance(value, bool) else object
                infos[key] = np.zeros(self.num_envs, dtype=dtype) if dtype is float else np.full(
                    self.num_envs, None, dtype=object)
                infos["_" + key] = np.zeros(self.num_envs, dtype=bool)
            try:
                infos[key][i] = value
            except (TypeError, ValueError):
                arr = infos[key].astype(object)
                arr[i] = value
                infos[key] = arr
            infos["_" + key][i] = True
        return infos

    def _check_actions(self, actions) -> np.ndarray:
        """The actions clipped to [-1, 1] in float64 (a new array), the held inputs and each arm's t_end written
        (:attr:`_values`, :attr:`_t_ends`); a ParameterError naming what is wrong with them."""
        n = self.num_envs
        a = np.empty((n, 3))
        off = 3 if self.residual else 0
        if type(actions) is np.ndarray and actions.shape == (n, 3) and actions.dtype.char in "fd":
            if self._fn.prepare(actions, a, self._scale, self._values, off, self._k, self.dt, self._t_ends):
                return a
        a = checked_actions(actions, (n, 3), f"an array ({n}, 3) of real numbers in [-1, 1]", "")
        self._fn.prepare(a, a, self._scale, self._values, off, self._k, self.dt, self._t_ends)
        return a

    def step(self, actions):
        """Hold each arm's action for one control step dt (autoresetting arms that ended last step).

        Parameters
        ----------
        actions : array_like, shape (num_envs, 3)
            Per arm, in [-1, 1] (clipped): efforts or residual efforts over their u_max scale.

        Returns
        -------
        observations : ndarray of float32, shape (num_envs, m)
            Every arm's observation.
        rewards : ndarray, shape (num_envs,)
            −dt times each arm's weighted cost.
        terminated, truncated : ndarray of bool, shape (num_envs,)
            As the single environment's, per arm.
        infos : dict
            Gymnasium's vector info, each key an array over the arms with its ``_key`` mask: the single
            environment's (``t`` s, ``tip_error`` m, ``vibration`` m/s; ``reason``, ``status`` when terminated),
            and an autoreset arm's reset info (``t``, ``tip_error``, ``goal``, ``payload``, ``EI``).

        Raises
        ------
        flexarm.errors.ParameterError
            For actions of another shape, not real or not finite.
        """
        if not self._all_reset:
            never = [i for i, env in enumerate(self.envs) if env.tip_goal is None]
            raise _gymnasium.error.ResetNeeded(f"step() before reset() of arms {never}: call envs.reset() first")
        a = self._check_actions(actions)
        n = self.num_envs
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        infos: dict = {}
        if not self._vectorised:
            resetting = self._autoreset
            for i in np.flatnonzero(resetting).tolist():
                self._obs[i], info = self._reset_one(i)
                infos = self._add_info(infos, info, i)
            for i in np.flatnonzero(~resetting).tolist():
                obs, r, term, trunc, info = self.envs[i].step(a[i])
                self._obs[i], rewards[i], terminated[i], truncated[i] = obs, r, term, trunc
                infos = self._add_info(infos, info, i)
            self._autoreset = terminated | truncated
            return self._obs.copy(), rewards, terminated, truncated, infos
        # the batched arms: running, resumable (their last step reached its end); the others step on their own
        fast, try_lane, rest, done, lists = self._fast, self._try_lane, self._rest, self._done, self._lists
        # (an arm whose zero effort may lock a moving screw axis steps on its own, which stops the axis: plan_step
        # reads its rate in its kernel's state)
        n_reset, n_slow, n_fast = self._fn.plan_step(self._autoreset, self._runnable, self._lane_ok, self._stops,
                                                     self._values, 3 if self.residual else 0, self._batch.records,
                                                     self.dof, fast, try_lane, lists)
        slow = lists[1, :n_slow].tolist() if n_slow else []
        resets = []  # (arm, its reset's info): Gymnasium's next-step autoreset reports it in the step's infos
        for i in lists[0, :n_reset].tolist() if n_reset else ():
            self._obs[i], info = self._reset_one(i)
            resets.append((i, info))
        for i in slow:
            self._sync(i)
        if n_fast:
            values, t_ends = self._values, self._t_ends  # (written by _check_actions; the residual's goals at resets)
            batch = self._batch
            # blocks of arms in SIMD lanes first; the kernel takes what they decline
            lane_codes = self._lanes(try_lane, values, t_ends) if self._lanes is not None else self._declined
            n_rest = self._fn.after_lanes(fast, lane_codes, _FINISHED, rest, done)
            codes = self._declined
            if n_rest:
                batch.set_active(rest)
                codes = batch(values, t_ends)
            n_done, n_back = self._fn.settle(rest, codes, n_rest > 0, _FINISHED, done, self._stale, self._k, lists)
            if n_back:
                for i in lists[1, :n_back].tolist():  # an event, a stop or a failure: put back, step on its own
                    loop = self.envs[i]._arm_now.loop
                    if loop.replays:  # the arm's full driver makes the kernel's call first: its result kept (as
                        # ArmEnv's fast step keeps it: KernelReplay, the same arrays)
                        held = int(self.envs[i]._arm_now.held_indices[0])
                        loop.replay = KernelReplay.after_batch(loop, batch, i, held, values[i].tolist(),
                                                               float(t_ends[i]))
                    batch.put_back(i)
                    self._sync(i)  # (its bookkeeping was at the start already: nothing lags)
                    self.envs[i]._arm_now.run.resumable = False  # the full driver at once, not resumed again
                    slow.append(i)
            if n_done:
                infos = self._finish_batched(lists[0, :n_done], done, a, rewards, terminated, truncated)
        for i in slow:
            env = self.envs[i]
            obs, r, term, trunc, info = env.step(a[i])
            self._k[i] = env._k
            self._reload(i)
            self._refresh(i)
            self._obs[i], rewards[i], terminated[i], truncated[i] = obs, r, term, trunc
            infos = self._add_info(infos, info, i)
        for i, info in resets:
            infos = self._add_info(infos, info, i)
        self._autoreset = terminated | truncated
        return self._obs.copy(), rewards, terminated, truncated, infos

    def _finish_batched(self, idx, done, a, rewards, terminated, truncated) -> dict:
        """Observations, deflection checks, rewards and truncation of the arms the batch stepped (``idx``, ``done``
        their mask), in one compiled call (:func:`flexarm.envs._batch_observe.step_functions`' ``observe``: the single environment's
        arithmetic); their infos."""
        ob = self._observer
        if ob.noisy:  # the arms whose step count entered a new block of noise rows: its block, from the arm
            for i in idx[ob.noise_at[idx] != ob.k[idx] // NOISE_BLOCK].tolist():
                arm = self.envs[i]._arm_now
                ob.refresh_noise(i, arm.sensors, arm.seed)
        info = np.zeros((3, self.num_envs))  # t (s), tip error (m), deflection speed (m/s): the infos' arrays
        beyond = self._fn.observe(idx, self._batch.yout, ob.lin, ob.arm, ob.k, a, ob.noise, ob.largest, ob.obs, ob.out,
                          ob.select, ob.chan, ob.P, rewards, info, truncated)
        infos = {"t": info[0], "_t": done.copy(), "tip_error": info[1], "_tip_error": done.copy(), "vibration": info[2],
                 "_vibration": done.copy()}
        if beyond:  # past the small-deflection limit: the arm's own check (warning, stop), as ArmEnv's
            for i in idx[ob.out[idx, OUT_BEYOND] != 0.0].tolist():
                self._sync(i)
                arm = self.envs[i].arm
                arm._after_advance()
                self._reload(i)
                self._refresh(i)
                if not arm.running:
                    terminated[i], truncated[i] = True, False
                    infos = self._add_info(infos, {"reason": arm.message, "status": arm.status}, i)
                self.envs[i]._records = len(arm.records)
        return infos

    def call(self, name, *args, **kwargs):
        """Call a method (or read an attribute) of every arm's environment.

        Their bookkeeping is brought up to date first.

        Parameters
        ----------
        name : str
            The method or attribute of :class:`~flexarm.envs.arm_env.ArmEnv`.
        *args, **kwargs
            Passed to the method.

        Returns
        -------
        tuple
            One value per arm.
        """
        out = []
        for i, env in enumerate(self.envs):
            self._sync(i)
            attr = getattr(env, name)
            out.append(attr(*args, **kwargs) if callable(attr) else attr)
            # a method may have moved the arm (its steps, its validity record are the arm's again) or reset it
            # (a new run: the batch points at it; no autoreset pending)
            self._k[i] = env._k
            if env._arm_now.run is not self._runs[i]:
                self._attach(i)
                self._autoreset[i] = False
            self._reload(i)
            self._refresh(i)
        return tuple(out)

    def get_attr(self, name):
        """Read an attribute of every arm's environment.

        Parameters
        ----------
        name : str
            The attribute of :class:`~flexarm.envs.arm_env.ArmEnv`.

        Returns
        -------
        tuple
            One value per arm.
        """
        return self.call(name)

    def close_extras(self, **kwargs):
        """Release the arms' environments (Gymnasium's ``close``).

        Parameters
        ----------
        **kwargs
            Gymnasium's, unused.
        """
        if self._lanes is not None:
            self._lanes.close()
        self.envs = []


class ReachVectorEnv(ArmVectorEnv):
    """``flexarm/Reach-v0`` vectorised.

    Parameters
    ----------
    num_envs : int
        Number of arms, >= 1 and <= :data:`MAX_ARMS`.
    config : str, os.PathLike or RunConfig, optional
        A scenario name, a TOML file or a configuration (default: the task's, ``"fast"``).
    **kwargs
        The keyword arguments of :class:`flexarm.envs.arm_env.ArmEnv` (``task``, ``dt``, ``horizon``, …), the
        same for every arm.
    """

    def __init__(self, num_envs: int = 1, config=None, **kwargs):
        kwargs.setdefault("task", REACH)
        super().__init__(num_envs, config, **kwargs)


class SettleVectorEnv(ArmVectorEnv):
    """``flexarm/Settle-v0`` vectorised.

    Parameters
    ----------
    num_envs : int
        Number of arms, >= 1 and <= :data:`MAX_ARMS`.
    config : str, os.PathLike or RunConfig, optional
        A scenario name, a TOML file or a configuration (default: the task's, ``"fast"``).
    **kwargs
        The keyword arguments of :class:`flexarm.envs.arm_env.ArmEnv` (``task``, ``dt``, ``horizon``, …), the
        same for every arm.
    """

    def __init__(self, num_envs: int = 1, config=None, **kwargs):
        kwargs.setdefault("task", SETTLE)
        super().__init__(num_envs, config, **kwargs)


def _checked_mask(mask, n: int) -> np.ndarray:
    """``reset_mask`` as a bool array of shape (n,): booleans (Gymnasium's autoreset mask) or the integers 0 and 1;
    a ParameterError for anything else (a float such as 1.5, a string, None inside), which NumPy's bool cast
    would read as True."""
    try:
        values = np.asarray(mask) if isinstance(mask, (list, tuple, np.ndarray)) else None
    except ValueError:  # (a ragged list)
        values = None
    if values is not None and values.shape == (n,) and (values.dtype == bool or (
            values.dtype.kind in "iu" and bool(np.isin(values, (0, 1)).all()))):
        return values.astype(bool)
    shape = "" if values is None or values.shape == (n,) else f" (shape {values.shape})"
    raise ParameterError(f"reset_mask = {format_value(mask)}{shape} is invalid: must be {n} booleans, one per arm "
                         f"(a bool array of shape ({n},), Gymnasium's autoreset mask; or the integers 0 and 1)")
