"""The arm as a Gymnasium environment: :class:`ArmEnv` and its tasks ``flexarm/Reach-v0``, ``flexarm/Settle-v0``.

Every environment is a :class:`flexarm.SimulatedArm` (the simulator of ``flexarm run``, stepped) of any
scenario or TOML file, with

- **action** ``Box(-1, 1, (3,))`` (float32): ``action="efforts"``: the efforts u = a · u_max (F_c N, T_c_theta
  N·m, T_c_phi N·m); ``action="residual"``: the servo of the configuration runs inside, following the goal,
  and a · residual_fraction · u_max is added to its output.  u_max is ``[limits]`` where finite, else
  ``effort_limits`` (default :data:`EFFORT_LIMITS`).  Actions outside [−1, 1] are clipped; an action of
  another shape, not real or not finite raises :class:`flexarm.errors.ParameterError` naming it;
- **observation** ``Box(-inf, inf, (m,))`` (float32): the sensor channels ``channels`` (default
  :data:`CHANNELS`: encoders, their rates, the root strain gauges and their rates; ``"accel_V"``, ``"accel_W"``
  add the tip accelerometer) with the configuration's resolution and seeded noise, each divided by its scale
  (:data:`CHANNEL_SCALES`), then, with ``observe_goal``, the joint goal (r m, θ rad, φ rad);
- **reward** :mod:`flexarm.envs.tasks`;
- ``terminated`` when the run stops (the validity monitor's ``diverged``, a singular mass matrix, r at r_min,
  ...; ``info["reason"]`` says why) or an end stop is hit at ``hard_stop_speed`` m/s or more; ``truncated`` at
  the horizon;
- ``reset(seed=..., options=...)`` randomises for robust policies: ``options`` (and the constructor's
  ``randomize``, applied at every reset) may hold ``payload`` (kg, arm.mp), ``EI`` (N·m², arm.EI), ``goal``
  and ``initial`` (dicts axis/coordinate -> value), each a value or a (low, high) range drawn uniformly from the
  environment's seeded generator.  A changed payload or EI rebuilds the arm; the servo stays designed on the
  nominal arm (``[design]``).  ``options={"record": True}`` keeps the episode's steps: ``env.arm.result()`` is then
  a :class:`flexarm.results.SimulationResult` that ``flexarm compare``'s figures of merit apply to.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..compiled._layout import ADV_FINISHED as _FINISHED
from ..compiled._layout import W_H as _W_H
from ..errors import ParameterError, check_real, format_value
from ..parameters import PARAMETER_BOUNDS, PARAMETER_DOCS, apply_overrides, check_override_list
from ..stepping import SimulatedArm
from ..stepping.arm import MAX_TIME, STEP_RESOLUTION, _load, check_time_step, checked_seed
from ..stepping.integration import KernelReplay
from ..stepping.observation import NOISE_BLOCK
from . import gymnasium
from ._batch_observe import BatchObserver, step_functions
from .tasks import REACH, SETTLE, TIP_SCALE, VIBRATION_SCALE, Task

__all__ = ["ArmEnv", "ReachEnv", "SettleEnv", "CHANNELS", "CHANNEL_SCALES", "EFFORT_LIMITS", "ENV_TOLERANCE"]

#: The default observed channels (flexarm.stepping.observation).
CHANNELS = ("r", "theta", "phi", "r_dot", "theta_dot", "phi_dot", "strain_V", "strain_W", "strain_V_dot",
            "strain_W_dot")
#: What each channel is divided by in the observation (its unit): about its size in a move of the arm.
CHANNEL_SCALES = {"r": 1.0, "theta": 1.0, "phi": 1.0, "r_dot": 1.0, "theta_dot": 1.0, "phi_dot": 1.0,
                  "strain_V": 1e-3, "strain_W": 1e-3, "strain_V_dot": 0.1, "strain_W_dot": 0.1,
                  "accel_V": 10.0, "accel_W": 10.0}
#: Effort scale of an action where ``[limits]`` gives none (N, N·m, N·m): about the peak efforts of the
#: ``fast`` scenario's servo move (403 N, 13 N·m, 50 N·m).
EFFORT_LIMITS = (400.0, 15.0, 50.0)
#: The environments' integration tolerances (rtol, atol) by default: the adaptive DOP853 steps of ``flexarm run``
#: with its error control, at an accuracy for learning instead of the report reproductions' (``solver.rtol`` =
#: 1e-8, ``solver.atol`` = 3e-11).  Chosen from the measurements of ``benchmarks/bench_stepping.py`` (docs/stepping.md,
#: "The environments' accuracy"): over 1 s episodes the tip stays within ~2e-8 m of a tight reference (rtol =
#: 1e-12), well under a tenth of a real arm's encoder resolution at the tip (~1e-6 m linear, ~1e-5 m angular), at
#: ~2.4 DOP853 steps per 1 ms control step under uniform random actions instead of ~3.9.  ``tolerance=None``
#: integrates at the configuration's ``[solver]`` rtol and atol (a scenario's: the report's accuracy).
ENV_TOLERANCE = (1e-6, 3e-9)
#: Goal and initial-state keys of ``options``.
_GOAL_KEYS = ("r", "theta", "phi")
_RANDOM_KEYS = ("payload", "EI", "goal", "initial")
_minimum, _maximum = np.minimum, np.maximum
_NO_ACTION = np.zeros(3)  # (a reset's observation: no action, no reward)


def checked_actions(action, shape: tuple, allowed: str, names: str) -> np.ndarray:
    """``action`` as float64 clipped to [-1, 1], or a ParameterError naming what is wrong with it (type, shape,
    NaN); ``allowed`` and ``names`` say what it must be."""
    try:
        arr = np.asarray(action)
    except Exception:  # noqa: BLE001 - ragged and other unconvertible inputs
        arr = None
    noun = "action" if len(shape) == 1 else "actions"
    if arr is None or arr.dtype.kind not in "iuf":
        raise ParameterError(f"{noun} = {format_value(action)} is invalid: must be {allowed}")
    if arr.shape != shape:
        raise ParameterError(f"{noun} of shape {arr.shape} {'is' if len(shape) == 1 else 'are'} invalid: must be shape "
                             f"{shape}" + (f" {names}" if names else ""))
    a = arr.astype(np.float64)
    if not np.all(np.isfinite(a)):
        if len(shape) == 1:
            raise ParameterError(f"action = {a.tolist()} is not finite (NaN or inf)")
        bad = np.flatnonzero(~np.all(np.isfinite(a), axis=1)).tolist()
        raise ParameterError(f"actions of arms {bad} are not finite (NaN or inf)")
    return _minimum(_maximum(a, -1.0), 1.0)


def _is_real(value) -> bool:
    """Whether ``value`` is one real number (not a bool, a string or a complex)."""
    if isinstance(value, np.ndarray) and value.ndim == 0:  # (a NumPy 0-d array, as float() takes it)
        return value.dtype.kind in "iuf"
    return not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer, np.floating))


def _check_bounds(name: str, value: float, parameter: str) -> None:
    """Refuse (ParameterError, naming ``name``) a drawn value outside the range of the dotted ``parameter``."""
    lo, lo_open, hi, hi_open, allow_inf = PARAMETER_BOUNDS[parameter]
    unit, description, _ = PARAMETER_DOCS[parameter]
    check_real(name, value, lo=lo, lo_open=lo_open, hi=hi, hi_open=hi_open, allow_inf=allow_inf,
               what=f"{parameter}: {description}" + (f", {unit}" if unit else ""))


def _real_array(value) -> bool:
    """Whether ``value`` is an array-like of real numbers (not strings, booleans, complex, dicts or objects)."""
    try:
        return np.asarray(value).dtype.kind in "iuf"
    except (TypeError, ValueError):  # (a ragged list)
        return False


def _clip(v: float) -> float:
    """v clipped to [-1, 1] (as np.minimum(np.maximum(v, -1), 1))."""
    return -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)
#: Arms kept per environment for randomised parameters (least recently used first out).
_ARM_CACHE = 4


def _check_r_range(arm, value, name, goal: bool = False) -> None:
    """A (low, high) range of r drawn from (goal or initial r, m): both ends within the model's range (a draw
    from a range that leaves it would fail only now and then)."""
    if isinstance(value, (tuple, list)) and len(value) == 2:
        arm.check_r(value[0], f"{name} low", goal)
        arm.check_r(value[1], f"{name} high", goal)


def _gym():
    """Gymnasium (the ``gym`` extra; importing flexarm.envs, this module's package, required it)."""
    return gymnasium


class ArmEnv(_gym().Env):
    """A Gymnasium environment of the arm (see the module docstring).

    Parameters
    ----------
    config : str, os.PathLike or RunConfig, optional
        A scenario name, a TOML file or a configuration (default: the task's, ``"fast"``).
    task : Task
        :data:`flexarm.envs.tasks.REACH` or :data:`~flexarm.envs.tasks.SETTLE` (or your own).
    overrides : sequence of str
        ``--set``-style overrides applied to ``config``.
    action : {"efforts", "residual"}, optional
        Default: the task's.
    dt : float
        Control step, s (the action is held for dt; default 1 ms): > 0 and >= 2.2e-12·horizon
        (:func:`flexarm.stepping.arm.check_time_step`).
    horizon : float, optional
        Episode length, s (default: the task's): >= dt and <= :data:`flexarm.stepping.arm.MAX_TIME` (1e6 s).
    goal : sequence of 3 floats, optional
        Joint goal (r m, θ rad, φ rad); default the configuration's reference.
    observe_goal : bool
        Append the goal to the observation.
    channels : sequence of str, optional
        Observed sensor channels (default :data:`CHANNELS`).
    effort_limits : sequence of 3 floats, optional
        The u_max (N, N·m, N·m) where ``[limits]`` gives none (default :data:`EFFORT_LIMITS`).
    residual_fraction : float
        Residual actions are this fraction of u_max.
    reward_weights : dict, optional
        ``tip``, ``vibration``, ``effort``: finite weights >= 0 (default: the task's).
    hard_stop_speed : float
        End-stop impact speed that ends the episode, m/s (> 0; inf: an impact never does).
    randomize : dict, optional
        Randomisation applied at every reset (same keys as ``reset``'s ``options``).
    sensors : SensorSettings or dict, optional
        The observed sensors' resolution and noise (``[sensors]`` keys over the configuration's; no
        ``controller.sample_time`` needed: :class:`flexarm.SimulatedArm`'s ``sensors``).
    tolerance : (float, float) or None
        The integration's relative and absolute tolerances (rtol, atol: ``solver.rtol``, ``solver.atol`` of the
        arm's configuration; the adaptive steps keep their error control).  Default :data:`ENV_TOLERANCE`,
        (1e-6, 3e-9): an accuracy for learning, its tip error measured in docs/stepping.md.  None: the
        configuration's own ``[solver]`` tolerances (a scenario's: the report reproductions' 1e-8, 3e-11, at
        which the stepped and whole runs agree).
    fixed_substeps : int, optional
        A cheaper, less accurate integration, asked for explicitly: this many DOP853 steps of
        dt / fixed_substeps per control step without error control (:class:`flexarm.SimulatedArm`'s
        ``fixed_step``; its error against the adaptive steps: docs/stepping.md; ``tolerance`` then does not
        apply).  Default None: the adaptive steps at ``tolerance``.
    render_mode : None
        Gymnasium's argument; only None: the environments do not render (record the run and use
        ``flexarm animate`` or ``flexarm view``).
    """

    metadata = {"render_modes": []}

    def __init__(self, config=None, *, task: Task = REACH, overrides=(), action: str | None = None,
                 dt: float = 1e-3, horizon: float | None = None, goal=None, observe_goal: bool = True,
                 channels=None, effort_limits=None, residual_fraction: float = 0.25, reward_weights=None,
                 hard_stop_speed: float = 0.2, randomize=None, sensors=None, tolerance=ENV_TOLERANCE,
                 fixed_substeps: int | None = None, render_mode=None):
        gym = _gym()
        if render_mode is not None:
            raise ParameterError(f"render_mode = {format_value(render_mode)}: flexarm's environments do not render "
                                 "(record the run and use flexarm animate or flexarm view)")
        self.render_mode = None
        # input validation of what the caller passed (not a plug-in's interface): a task is a Task
        if not isinstance(task, Task):  # (task="reach" was AttributeError: 'str' object has no attribute 'action')
            raise TypeError(f"task must be a Task (flexarm.envs.tasks.REACH or SETTLE, or your own), not "
                            f"{type(task).__name__} {format_value(task)}")
        self.task = task
        base = _load(config if config is not None else task.config)
        check_override_list(overrides)
        base = apply_overrides(base, list(overrides)) if overrides else base
        if tolerance is not None:
            try:
                rtol, atol = (float(v) for v in tolerance)
            except (TypeError, ValueError):
                raise ParameterError(f"tolerance = {format_value(tolerance)} is invalid: must be (rtol, atol) or None "
                                     "(the configuration's solver.rtol, solver.atol)") from None
            base = apply_overrides(base, [f"solver.rtol={rtol!r}", f"solver.atol={atol!r}"])  # (their range checks)
        self.tolerance = (base.solver.rtol, base.solver.atol)
        self.base_config = base
        self.action_mode = task.action if action is None else action
        if self.action_mode not in ("efforts", "residual"):
            raise ParameterError(f"action = {format_value(action)} is out of range: must be 'efforts' or 'residual'")
        self.dt = check_time_step(dt)  # (> 0, finite, <= MAX_TIME)
        if horizon is not None:  # ("abc" was a ValueError of float()'s, [1.0] a TypeError, "1" taken as 1 s)
            check_real("horizon", horizon, lo=0.0, lo_open=True, what="episode length, s")
        self.horizon = float(task.horizon if horizon is None else horizon)
        if horizon is None and not self.dt <= self.horizon:  # (was "horizon = None is out of range")
            raise ParameterError(f"dt = {format_value(dt)} is out of range: must be <= horizon = {self.horizon:g} s "
                                 "(the task's episode length; give horizon=... for a longer one)")
        if not (self.dt <= self.horizon <= MAX_TIME):
            raise ParameterError(f"horizon = {format_value(horizon)} is out of range: must be >= dt = {dt} s and "
                                 f"<= {MAX_TIME:g} s (a stepped arm runs to flexarm.stepping.arm.MAX_TIME at most)")
        least = STEP_RESOLUTION * self.horizon
        if not self.dt >= least:  # the steps' times k·dt resolve dt to 1e-4 (SimulatedArm.step)
            raise ParameterError(f"dt = {format_value(dt)} is out of range: must be >= {least:.3g} s with horizon = "
                                 f"{self.horizon:g} s (the times k·dt up to the horizon resolve a step to 1e-4 of it)")
        self.max_steps = int(round(self.horizon / self.dt))
        limits = np.asarray(self.base_config.limits.u_max(), dtype=float)
        fallback = np.full(1, np.nan)  # (refused below: "abc" was a ValueError of NumPy's, a dict a TypeError)
        if effort_limits is None or _real_array(effort_limits):
            fallback = np.asarray(EFFORT_LIMITS if effort_limits is None else effort_limits, dtype=float)
        if fallback.shape != (3,) or not np.all((fallback > 0) & np.isfinite(fallback)):
            raise ParameterError(f"effort_limits = {format_value(effort_limits)} is invalid: must be 3 finite "
                                 "values > 0 (N, N·m, N·m)")
        self.u_max = np.where(np.isfinite(limits), limits, fallback)
        # (a str or None was a TypeError of '>')
        check_real("residual_fraction", residual_fraction, lo=0.0, lo_open=True,
                   what="residual actions' fraction of u_max")
        self.scale = self.u_max * (float(residual_fraction) if self.action_mode == "residual" else 1.0)
        weights = dict(task.weights)
        if reward_weights is not None and not isinstance(reward_weights, dict):  # (a tuple's values read as keys)
            raise ParameterError(f"reward_weights = {format_value(reward_weights)} is invalid: must be a dict of the "
                                 f"weights {', '.join(weights)} (e.g. {{'tip': 1.0}}), or None (the task's)")
        unknown = set(reward_weights or {}) - set(weights)
        if unknown:
            raise ParameterError(f"reward_weights keys {sorted(unknown)} are unknown: must be among {sorted(weights)}")
        for key, value in (reward_weights or {}).items():  # (a NaN made every reward NaN, a negative one a bonus)
            check_real(f"reward_weights[{key!r}]", value, lo=0.0, what="the weight of that term of the reward")
        weights.update(reward_weights or {})
        self.weights = weights
        self._w3 = (float(weights["tip"]), float(weights["vibration"]), float(weights["effort"]))
        self._scale3 = tuple(float(v) for v in self.scale)
        # (-1 ended an episode at any end-stop contact, nan never)
        self.hard_stop_speed = float(check_real("hard_stop_speed", hard_stop_speed, lo=0.0, lo_open=True,
                                                allow_inf=True,
                                                what="end-stop impact speed that ends the episode, m/s"))
        self.randomize = self._check_random(randomize or {}, "randomize")
        # (a str was read letter by letter: "rr" observed the encoder r twice; a dict by its keys, its values
        # dropped; 3 was "TypeError: 'int' object is not iterable")
        if channels is not None and not isinstance(channels, (list, tuple, np.ndarray)):
            raise ParameterError(f"channels = {format_value(channels)} is invalid: must be a list of channel names, "
                                 "e.g. ['r', 'theta']")
        self.channels = tuple(CHANNELS if channels is None else channels)
        if not self.channels:  # (an observation of nothing, or of the goal alone)
            raise ParameterError(f"channels = {format_value(channels)} is invalid: must name at least one sensor "
                                 "channel (default: the encoders, their rates, the root strain gauges and their rates)")
        twice = next((c for k, c in enumerate(self.channels) if c in self.channels[:k]), None)
        if twice is not None:
            raise ParameterError(f"channels: {twice!r} is given twice")
        if not isinstance(observe_goal, (bool, np.bool_)):  # ("no" or None was taken as true or false silently)
            raise ParameterError(f"observe_goal = {format_value(observe_goal)} is invalid: must be true or false")
        self.observe_goal = bool(observe_goal)
        self.sensor_spec = sensors
        if fixed_substeps is not None and (isinstance(fixed_substeps, bool) or not isinstance(
                fixed_substeps, (int, np.integer)) or fixed_substeps < 1):
            raise ParameterError(f"fixed_substeps = {format_value(fixed_substeps)} is invalid: must be an integer >= 1 "
                                 "or None (adaptive steps)")
        self.fixed_substeps = None if fixed_substeps is None else int(fixed_substeps)
        self._arms: dict = {}
        self._stale = False  # the arm's Python bookkeeping lags its kernel (after fast steps): see the arm property
        self._fast = None  # the fast step's (batch, bound call, values, t_end) for the arm of this episode
        self.tip_goal = None  # (set by reset: a step before it is refused)
        self._fasts: dict = {}  # id(arm) -> its BatchAdvance of one loop
        self._plans: dict = {}  # id(batch) -> (batch, the plan of its arm's fast step, :meth:`_fast_plan`)
        self._outputs: dict = {}  # id(arm) -> (arm, its SensorSuite.linear_outputs())
        #: take the fast step where it applies (the vector environment steps its arms itself: False there)
        self._own_fast_step = True
        self._arm_now = self._arm(None, None)
        missing = [c for c in self.channels if c not in self.arm.channels]
        if missing:
            # (channels not given: the default's strain gauges, which an arm without flexible modes lacks, were
            # named as if the caller had asked for them)
            given = "" if channels is not None else (" (the default channels, flexarm.envs.arm_env.CHANNELS: give "
                                                     "channels=[...] of this arm's)")
            raise ParameterError(f"channels {missing}{given} are not sensors of this arm (it has "
                                 f"{', '.join(self.arm.channels)})")
        self._select = np.array([self.arm.channels.index(c) for c in self.channels], dtype=np.intp)
        self._obs_scale = np.array([CHANNEL_SCALES.get(c, 1.0) for c in self.channels])
        self._needs_qdd = any(c.startswith("accel_") for c in self.channels)
        try:
            self.nominal_goal = np.asarray(self.arm.config_reference() if goal is None else goal, dtype=float)
        except (TypeError, ValueError):
            self.nominal_goal = np.full(1, np.nan)  # (refused below)
        if self.nominal_goal.shape != (3,) or not np.all(np.isfinite(self.nominal_goal)):
            raise ParameterError(f"goal = {format_value(goal)} is invalid: must be 3 finite values (r m, θ rad, φ rad)")
        # (a goal beyond the arm's reach is a typo; without a goal the configuration's reference is the goal, which
        # the message names: it said "goal[0] (r) = 2.0" to a caller who gave no goal, of base-physical)
        self.arm.check_r(self.nominal_goal[0], "goal[0] (r)" if goal is not None else
                         "the goal's r (the configuration's reference.r; give goal=(r, θ, φ))", goal=True)
        # (randomize={"payload": (-1, 1)} was taken here and refused at the first reset, of every episode)
        self._check_randomize()
        n_obs = len(self.channels) + (3 if self.observe_goal else 0)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (n_obs,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        self.goal = self.nominal_goal.copy()
        self._k = 0
        self._records = 0
        # a step's observation, reward and checks from the state: one compiled call (flexarm.envs._batch_observe),
        # the vector environment's, for this one arm; _linear: the arm of this episode has linear outputs
        self._observer = BatchObserver(1, self, NOISE_BLOCK)
        self._fn = step_functions()  # (the compiled observe; flexarm.envs._batch_observe)
        self._linear = False
        self._state = np.zeros((1, 1 + 2 * self._arm_now.dof))  # (t, q, q̇) for _measure
        self._first = np.zeros(1, dtype=np.int64)
        self._observer.largest[0, 0] = math.inf  # (the arm keeps its own validity record: SimulatedArm._largest)

    # ------------------------------------------------------------------ the arm
    @property
    def arm(self) -> SimulatedArm:
        """The stepped arm of this episode (:class:`flexarm.SimulatedArm`), its bookkeeping up to date."""
        if self._stale:
            self._sync()
        return self._arm_now

    @arm.setter
    def arm(self, arm: SimulatedArm) -> None:
        self._sync()
        self._arm_now = arm
        self._fast = None

    def _sync(self) -> None:
        """Bring the arm's Python bookkeeping (time, state, step statistics, steps taken) up to its kernel's state
        after fast steps (:meth:`step`): what :meth:`SimulatedArm.advance_held` would have kept."""
        if self._stale:
            arm = self._arm_now
            arm.run.sync_from_kernel()
            arm.steps = self._k
            self._stale = False

    def _fast_step(self):
        """(bound call, values (1, nheld), t_end (1,), batch) of the fast step for this episode's arm, or None.

        The fast step (the environments' speed target against MuJoCo's Reacher, docs/stepping.md "Speed"): the
        held inputs written, the kernel resumed where the last step ended and the
        end state read in one compiled call (:class:`flexarm.compiled.batch.BatchAdvance` of one loop, the vector
        environment's), with the arm's Python bookkeeping left to :meth:`_sync` (done when anything reads the arm).
        It applies to the compiled kernel's fast resume (:attr:`SteppedCompiled.fast`), the outputs linear in the
        state (:meth:`SensorSuite.linear_outputs`) and no accelerometer or recording; anything but a step's plain
        end (an event, a stop, a failure) puts the loop back and takes the step through
        :meth:`SimulatedArm.advance_held`, which takes the same kernel steps (tests/test_envs.py)."""
        arm = self._arm_now
        run = arm.run
        if not (arm.kernel_loop and run.fast and arm._record is None and not self._needs_qdd
                and self._linear_outputs(arm) is not None and arm.n_inputs):
            return None
        fast = self._fasts.get(id(arm))
        if fast is None or fast[4] is not arm:
            from ..compiled.batch import BatchAdvance

            batch = BatchAdvance(arm.loop.kernel, 1, arm.loop.nx, arm.n_inputs)
            values, t_end = np.zeros((1, arm.n_inputs)), np.zeros(1)
            fast = (batch.bound(values, t_end), values, t_end, batch, arm)
            self._fasts = {k: v for k, v in self._fasts.items() if any(v[4] is a for a in self._arms.values())}
            self._fasts[id(arm)] = fast
        batch = fast[3]
        batch.attach(0, arm.loop, int(arm.held_indices[0]))  # the run's sample arrays are new at each reset
        batch.set_active([True])
        return fast

    def _linear_outputs(self, arm):
        """``arm.sensors.linear_outputs()``, kept per arm (read at every reset)."""
        kept = self._outputs.get(id(arm))
        if kept is None or kept[0] is not arm:
            kept = (arm, arm.sensors.linear_outputs())
            self._outputs = {k: v for k, v in self._outputs.items() if any(v[0] is a for a in self._arms.values())}
            self._outputs[id(arm)] = kept
        return kept[1]

    def _arm(self, payload, EI) -> SimulatedArm:
        """The stepped arm with this payload (kg) and EI (N·m²) (None: the configuration's), cached."""
        key = (payload, EI)
        arm = self._arms.pop(key, None)
        if arm is None:
            config = self.base_config
            inputs = "efforts" if self.action_mode == "efforts" else "reference+residual"
            if payload is not None or EI is not None:
                a, d = config.arm, config.design
                # the servo inside stays designed on the configuration's arm; driven by efforts, no design is read
                # (a pinned design model would be a value the arm does not read, said as a warning)
                pin = inputs != "efforts"
                changes = []
                if payload is not None:
                    changes += [f"arm.mp={payload!r}"] + (
                        [f"design.arm_mp={d.arm_mp if d.arm_mp is not None else a.mp!r}"] if pin else [])
                if EI is not None:
                    changes += [f"arm.EI={EI!r}"] + (
                        [f"design.arm_EI={d.arm_EI if d.arm_EI is not None else a.EI!r}"] if pin else [])
                config = apply_overrides(config, changes)
            fixed = None if self.fixed_substeps is None else self.dt / self.fixed_substeps
            arm = SimulatedArm(config, inputs=inputs, sensors=self.sensor_spec, fixed_step=fixed)
            if len(self._arms) >= _ARM_CACHE:
                self._arms.pop(next(iter(self._arms)))
        self._arms[key] = arm
        return arm

    def _check_random(self, spec, where, extra=()):
        keys = _RANDOM_KEYS + tuple(extra)
        if not isinstance(spec, dict):
            raise ParameterError(f"{where} = {format_value(spec)} is invalid: must be a dict with keys among "
                                 f"{', '.join(keys)}")
        unknown = set(spec) - set(keys)
        if unknown:
            raise ParameterError(f"{where} keys {sorted(unknown, key=str)} are unknown: must be among "
                                 f"{', '.join(keys)}")
        return dict(spec)

    @staticmethod
    def _check_keys(spec, where) -> dict:
        """``goal`` or ``initial`` of the options: None (nothing drawn) or a dict, copied."""
        if spec is None:
            return {}
        if not isinstance(spec, dict):
            raise ParameterError(f"{where} = {format_value(spec)} is invalid: must be a dict of axis or coordinate "
                                 "-> a value or (low, high)")
        return dict(spec)

    def _check_randomize(self) -> None:
        """Refuse (ParameterError) the constructor's ``randomize`` as :meth:`reset` would, without drawing: its
        messages are :meth:`reset`'s (one path, :meth:`_drawn`), the name prefixed by ``randomize``."""
        self._drawn(self.randomize, "randomize ", draw=False)

    def _drawn(self, spec, prefix: str = "", draw: bool = True):
        """The episode's parameters from a randomisation ``spec`` (the constructor's ``randomize`` merged with
        :meth:`reset`'s options), each checked and drawn in turn: payload (kg), EI (N·m²), the goal's axes, the
        initial state's coordinates.

        Parameters
        ----------
        spec : dict
            ``payload``, ``EI`` (a value or (low, high)), ``goal``, ``initial`` (dicts of axis or coordinate -> a
            value or (low, high)); its keys checked (:meth:`_check_random`).
        prefix : str
            Put before each name in a message (``"randomize "`` for the constructor's; ``""`` at reset).
        draw : bool
            False: only checked, with no draw from the generator and no arm made (the values are a range's low
            ends, the arm this environment's).

        Returns
        -------
        payload, EI : float or None
            Drawn (None: the configuration's).
        arm : SimulatedArm
            The arm of that payload and EI (cached; this environment's with ``draw=False``).
        goal : ndarray, shape (3,)
            r (m), θ (rad), φ (rad): the nominal goal with the drawn axes.
        state : ndarray or None
            The initial positions and rates with the drawn coordinates (None: the configuration's, nothing drawn).

        Raises
        ------
        flexarm.errors.ParameterError
            For an unknown goal or initial key, a value or range that is not real and finite, or that leaves
            its parameter's range (payload: arm.mp, EI: arm.EI, a goal's or start's r: the model's).
        """
        payload = None if spec.get("payload") is None else self._draw(
            spec["payload"], f"{prefix}payload", "arm.mp", draw=draw)
        EI = None if spec.get("EI") is None else self._draw(spec["EI"], f"{prefix}EI", "arm.EI", draw=draw)
        arm = self._arm(payload, EI) if draw else self.arm
        goal = self.nominal_goal.copy()
        for k, value in self._check_keys(spec.get("goal"), f"{prefix}goal").items():
            if k not in _GOAL_KEYS:
                raise ParameterError(f"{prefix}goal key {k!r} is unknown: must be among {', '.join(_GOAL_KEYS)}")
            goal[_GOAL_KEYS.index(k)] = self._draw(value, f"{prefix}goal.{k}", draw=draw)
            if k == "r":
                _check_r_range(arm, value, f"{prefix}goal.r", goal=True)
        arm.check_r(goal[0], f"{prefix}goal.r", goal=True)
        state = None
        initial = self._check_keys(spec.get("initial"), f"{prefix}initial")
        if initial:
            state = arm.x[: 2 * arm.dof] * 0.0
            state[:] = arm._x_config[: 2 * arm.dof]
            labels = list(arm.plant.coordinate_labels)
            names = labels + [f"{c}_dot" for c in labels]
            for k, value in initial.items():
                if k not in names:
                    raise ParameterError(f"{prefix}initial key {k!r} is unknown: must be among {', '.join(names)}")
                state[names.index(k)] = self._draw(value, f"{prefix}initial.{k}", draw=draw)
                if names.index(k) == 0:
                    _check_r_range(arm, value, f"{prefix}initial.{k}")
            arm.check_r(state[0], f"{prefix}initial.{names[0]}")
        return payload, EI, arm, goal, state

    def _draw(self, value, name, parameter=None, draw: bool = True):
        """A value, or a uniform draw from a (low, high) range, from the environment's generator; with
        ``parameter`` (the dotted parameter drawn, e.g. ``"arm.mp"``) the value or both ends of the range within
        that parameter's range (a range leaving it would be refused only for some draws, some seeds).  With
        ``draw=False`` only checked: the value, or a range's low end, without drawing."""
        if isinstance(value, (tuple, list)) and len(value) == 2:
            lo, hi = (float(v) if _is_real(v) else math.nan for v in value)  # ("a", 1), True: not numbers
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):  # (high < low: said as such)
                raise ParameterError(f"{name} = {format_value(value)} is invalid: must be a value or (low, high) of "
                                     "finite numbers, low <= high")
            if parameter is not None:
                _check_bounds(f"{name} low", lo, parameter)
                _check_bounds(f"{name} high", hi, parameter)
            return float(self.np_random.uniform(lo, hi)) if draw else lo
        if not _is_real(value):  # ("0.1" was taken as 0.1 kg, True as 1 kg)
            raise ParameterError(f"{name} = {format_value(value)} is invalid: must be a value or (low, high)")
        v = float(value)
        if not math.isfinite(v):
            raise ParameterError(f"{name} = {format_value(value)} is not finite")
        if parameter is not None:
            _check_bounds(name, v, parameter)
        return v

    # ------------------------------------------------------------------ Gymnasium
    def reset(self, *, seed=None, options=None):
        """Start an episode: draw the randomised parameters, reset the arm and observe it.

        Parameters
        ----------
        seed : int, optional
            Seeds the environment's generator (Gymnasium's convention): the draws and the observation noise.
        options : dict, optional
            ``payload`` (kg), ``EI`` (N·m²), ``goal`` and ``initial`` (dicts of axis or coordinate -> value), each a
            value or a (low, high) range drawn uniformly, on top of the constructor's ``randomize``; ``record``
            (bool) keeps the episode's steps for ``env.arm.result()``.

        Returns
        -------
        observation : ndarray of float32
            The scaled sensor channels, then the goal (``observe_goal``).
        info : dict
            ``t`` (s), ``tip_error`` (m), ``goal`` (r m, θ rad, φ rad), ``payload`` (kg) and ``EI`` (N·m²) drawn
            (None: the configuration's).

        Raises
        ------
        flexarm.errors.ParameterError
            For a seed that is not an integer >= 0, an unknown option, goal or initial key, a range that is not (low, high) or leaves the parameter's
            range, or an initial state the arm stops at at once (its integration fails or diverges at t = 0).
        """
        # (-1, 1.5, "3": Gymnasium's seeding error, not flexarm's; the vector environment's seeds were checked)
        super().reset(seed=None if seed is None else checked_seed(seed))
        options = self._check_random({} if options is None else options, "options", extra=("record",))
        # record: keep the steps for arm.result() (flexarm compare's metrics)
        record = options.pop("record", False)
        if not isinstance(record, (bool, np.bool_)):  # ("no" would be taken as true silently)
            raise ParameterError(f"options record = {format_value(record)} is invalid: must be true or false")
        spec = dict(self.randomize)
        spec.update(options)  # (checked above, with its keys)
        # (the constructor's randomize was checked by this same path: its messages are these, prefixed)
        payload, EI, arm, goal, state = self._drawn(spec)
        initial = self._check_keys(spec.get("initial"), "initial")  # (checked: named below if the arm stops)
        self.arm = arm  # (the last episode's bookkeeping brought up to date first)
        self.goal = goal
        noise_seed = int(self.np_random.integers(0, 2**31 - 1))
        arm.restart(state=state, seed=noise_seed, record=record)  # (observed below, by this environment)
        if not arm.running:  # (initial theta_dot = 1e300: an observation of inf returned, the episode over at once)
            # what was drawn or given, named (payload = 1e300 was "the configuration's initial state: ...")
            given = [f"{name} = {format_value(value)} {unit}" for name, value, unit in (
                ("payload", payload, "kg"), ("EI", EI, "N·m²")) if value is not None]
            given += [f"initial = {format_value(initial)}"] if initial else []
            drawn = ", ".join(given) if given else "the configuration's initial state"
            raise ParameterError(f"{drawn}: the arm stops at t = 0 ({arm.status}: {arm.message}); an episode "
                                 "starts from a state it can run from")
        run = arm.run
        if arm.kernel_loop and run.resumable and run.h_next is None and run.loop.W[_W_H] > self.dt:
            # a primed first step (SteppedCompiled.prime) longer than dt: the fast step would cap it at dt, the full
            # driver does not (the configuration's solver.first_step): the full driver takes it
            run.resumable = False
        q_goal = np.zeros(arm.dof)
        q_goal[:3] = goal
        self.tip_goal = arm.tip.position(q_goal)
        L = self._linear_outputs(arm)
        self._linear = L is not None
        if self._linear:
            self._observer.set_arm(0, L, arm.tip.L1, goal, self.tip_goal)
        if self.action_mode == "residual":
            self._held = np.concatenate([goal, np.zeros(3)])
            arm.run.hold(self._held) if arm.running else None
        self._k = 0
        self._records = len(arm.records)
        self._fast = self._fast_plan(self._fast_step()) if self._own_fast_step else None
        obs, e, _ = self._measure(_NO_ACTION)  # (the compiled observation where it applies, as a step's)
        return obs, {"t": 0.0, "tip_error": e, "goal": goal.copy(), "payload": payload, "EI": EI}

    def _check_action(self, action) -> np.ndarray:
        if type(action) is np.ndarray and action.shape == (3,) and action.dtype.kind == "f":
            a0, a1, a2 = action.tolist()  # the common case in scalars (a few numpy calls cost as much as a step)
            if math.isfinite(a0 + a1 + a2):
                return np.array([_clip(a0), _clip(a1), _clip(a2)])
        what = "efforts" if self.action_mode == "efforts" else "residual efforts"
        return checked_actions(action, (3,), f"3 real numbers in [-1, 1] ({what} / u_max)",
                               "(F_c, T_c_theta, T_c_phi)")

    def step(self, action):
        """Hold the action for one control step dt and observe the arm.

        Parameters
        ----------
        action : array_like, shape (3,)
            In [-1, 1] (clipped): the efforts (``action="efforts"``) or the residual efforts on the servo
            (``action="residual"``) over their u_max scale, for F_c, T_c_theta, T_c_phi.

        Returns
        -------
        observation : ndarray of float32
            The scaled sensor channels, then the goal.
        reward : float
            −dt times the task's weighted cost (tip error, vibration speed, effort).
        terminated : bool
            The run stopped (``info["reason"]`` says why) or an end stop was hit at ``hard_stop_speed`` or more.
        truncated : bool
            The horizon is reached.
        info : dict
            ``t`` (s), ``tip_error`` (m), ``vibration`` (m/s); ``reason`` and ``status`` when terminated.

        Raises
        ------
        flexarm.errors.ParameterError
            For an action of another shape, not real or not finite.
        """
        plan = self._fast
        if plan is not None and type(action) is np.ndarray and action.shape == (3,) and action.dtype.kind == "f":
            arm = plan[6]
            if arm._status == "running" and arm.run.resumable:
                a0, a1, a2 = action.tolist()  # the common case in scalars (a few numpy calls cost as much)
                if math.isfinite(a0 + a1 + a2):
                    out = self._step_fast(a0, a1, a2, plan)
                    if out is not None:
                        return out
        if self.tip_goal is None:
            raise gymnasium.error.ResetNeeded("step() before reset(): call env.reset() first")
        a = self._check_action(action)
        arm = self.arm
        if self.action_mode == "efforts":
            held = a * self.scale
        else:
            held = self._held
            held[3:] = a * self.scale
        arm.advance_held((self._k + 1) * self.dt, held)  # times k·dt: no drift, the same in the vector env
        self._k += 1
        run = arm.run
        obs, e, vib = self._measure(a)
        w = self.weights
        a0, a1, a2 = a.tolist()
        effort = (a0 * a0 + a1 * a1 + a2 * a2) / 3.0
        reward = -self.dt * (w["tip"] * e / TIP_SCALE + w["vibration"] * vib / VIBRATION_SCALE + w["effort"] * effort)
        terminated, info = False, {"t": run.t, "tip_error": e, "vibration": vib}
        if not arm.running:
            terminated = True
            info["reason"] = arm.message
            info["status"] = arm.status
        records = arm.records
        if len(records) > self._records:
            for rec in records[self._records :]:
                speed = rec.get("impact_speed")
                if speed is not None and speed >= self.hard_stop_speed and not terminated:
                    terminated = True
                    info["reason"] = (f"end stop hit at {speed:.3g} m/s at t = {rec['time']:.6g} s (hard_stop_speed "
                                      f"= {self.hard_stop_speed:g} m/s)")
                    info["status"] = "hard_stop"
            self._records = len(records)
        if not math.isfinite(reward):
            reward = -self.dt * 1e3
        truncated = self._k >= self.max_steps and not terminated
        return obs, reward, terminated, truncated, info

    def _fast_plan(self, fast):
        """Everything :meth:`_step_fast` reads, in one tuple made at each reset (a step unpacks it into locals: an
        attribute or item lookup per value costs as much as the arithmetic), or None without a fast step
        (:meth:`_fast_step`)."""
        if fast is None:
            return None
        call, values, t_end, batch, arm = fast
        values[0, :] = self._held if self.action_mode == "residual" else 0.0
        run = arm.run
        # the held efforts' axes whose zero may stop a moving screw axis (Stepped.held_stop_axes; () for none, and
        # with a servo inside): (index in values, index of the axis's rate in the kernel's state y)
        stops = tuple((k, arm.dof + k) for k in run.held_stop_axes)
        W = arm.loop.W  # (the kernel's work array, which holds y: the same until the loop's tables are rebuilt)
        kept = self._plans.get(id(batch))
        if kept is not None and kept[0] is batch and kept[2] is W and kept[3] == stops:
            return kept[1]  # (its memoryviews and bound calls: made at its first episode)
        s0, s1, s2 = self._scale3
        ob = self._observer
        observe = functools.partial(self._fn.observe, self._first, batch.yout, ob.lin, ob.arm, ob.k, ob.actions,
                                    ob.noise, ob.largest, ob.obs, ob.out, ob.select, ob.chan, ob.P, ob.rewards,
                                    ob.info, ob.truncated)
        plan = (call, memoryview(values).cast("B").cast("d"), 3 if self.action_mode == "residual" else 0,
                memoryview(t_end).cast("B").cast("d"), memoryview(batch.codes).cast("B").cast("q"), batch, arm,
                observe, memoryview(ob.k).cast("B").cast("q"), memoryview(ob.actions).cast("B").cast("d"), ob.out[0],
                ob.obs[0], ob.noisy, self.dt, s0, s1, s2, stops, memoryview(run.y).cast("B").cast("d"))
        self._plans = {k: v for k, v in self._plans.items() if any(f[3] is v[0] for f in self._fasts.values())}
        self._plans[id(batch)] = (batch, plan, W, stops)
        return plan

    def _step_fast(self, a0: float, a1: float, a2: float, plan):
        """:meth:`step` of the action (a0, a1, a2) by the fast step (:meth:`_fast_step`, its :meth:`_fast_plan`);
        None when the step is the arm's to take (:meth:`step` takes it through the arm): a held effort of exactly
        zero on a moving axis whose screw it may lock (the arm's step stops the axis: Stepped.stop_held), or the
        kernel did not reach the step's end (the loop put back).  The observation, reward and checks of the step
        through the arm (:meth:`_measure`), bit for bit: the same compiled call (tests/test_envs.py)."""
        (call, values, off, t_end, codes, batch, arm, observe, kv, av, out, obs, noisy, dt, s0, s1, s2, stops,
         y) = plan
        a0 = -1.0 if a0 < -1.0 else (1.0 if a0 > 1.0 else a0)  # (clipped to [-1, 1] as np.minimum(np.maximum))
        a1 = -1.0 if a1 < -1.0 else (1.0 if a1 > 1.0 else a1)
        a2 = -1.0 if a2 < -1.0 else (1.0 if a2 > 1.0 else a2)
        e0, e1, e2 = a0 * s0, a1 * s1, a2 * s2
        if stops and not (e0 and e1 and e2):
            # a zero effort on a moving axis (its rate in the kernel's state, where this step starts) whose screw
            # may lock: the arm's own step decides and stops it (Stepped.stop_held's test, on the same floats)
            e = (e0, e1, e2)
            for k, j in stops:
                if e[k] == 0.0 and y[j] != 0.0:
                    return None
        values[off] = e0
        values[off + 1] = e1
        values[off + 2] = e2
        k = self._k + 1
        t_end[0] = k * dt  # times k·dt: no drift, the same in the vector env
        call()
        if codes[0] != _FINISHED:  # an event, a stop or a failure: put back, step through the arm
            loop = arm.loop
            if loop.replays:  # the arm's full driver makes this call first: its result kept (KernelReplay)
                loop.replay = KernelReplay.after_batch(loop, batch, 0, int(arm.held_indices[0]),
                                                       values.tolist(), k * dt)
            batch.put_back(0)
            self._sync()
            # the arm's driver takes the step from this start: not resumed again (the same step the kernel just
            # failed to finish: near a stop, many short steps), but through the full driver at once
            arm.run.resumable = False
            return None
        self._stale = True
        self._k = k
        kv[0] = k
        av[0], av[1], av[2] = a0, a1, a2
        if noisy:
            self._observer.refresh_noise(0, arm.sensors, arm.seed)
        observe()
        reward, e, vib, t, ratio, beyond, horizon = out.tolist()
        if ratio > arm._largest[0]:
            arm._largest = (ratio, t)
        terminated = False
        if beyond:  # beyond the small-deflection limit: the arm's own check (a warning, a stop)
            info = {"t": t}
            self._sync()
            arm._after_advance()
            if not arm.running:
                terminated = True
                info["reason"], info["status"] = arm.message, arm.status
            self._records = len(arm.records)
            info["tip_error"] = e
            info["vibration"] = vib
        else:
            info = {"t": t, "tip_error": e, "vibration": vib}
        return obs.copy(), reward, terminated, bool(horizon) and not terminated, info

    def _measure(self, a):
        """(observation, tip error m, deflection speed m/s) now, after the action ``a`` (clipped): with the arm's
        outputs linear in the state (:meth:`SensorSuite.linear_outputs`) by the compiled call of the fast step
        (:mod:`flexarm.envs._batch_observe`: the formulas of ``SensorSuite.ideal`` and ``TipKinematics.position``,
        equal to rounding; a stopped run's non-finite state too: no model is evaluated), else from the sensors'."""
        arm = self.arm
        d = arm.dof
        run = arm.run
        x = run.x
        if not self._linear or self._needs_qdd:  # (the sensors' own: a stopped run's state may not evaluate)
            Vd, Wd = arm.tip.deflection(x[d : 2 * d])  # the deflections are linear in q: their rates, from q̇
            return self._observation(), self._tip_error(), math.hypot(Vd, Wd)
        ob = self._observer
        state = self._state
        state[0, 0] = run.t
        state[0, 1:] = x[: 2 * d]
        ob.k[0] = arm.steps
        ob.actions[0] = a
        if ob.noisy:
            ob.refresh_noise(0, arm.sensors, arm.seed)
        self._fn.observe(self._first, state, ob.lin, ob.arm, ob.k, ob.actions, ob.noise, ob.largest, ob.obs, ob.out,
                 ob.select, ob.chan, ob.P, ob.rewards, ob.info, ob.truncated)
        out = ob.out[0]
        return ob.obs[0].copy(), float(out[1]), float(out[2])

    def _tip_error(self) -> float:
        x = self.arm.run.x
        p = self.arm.tip.position(x[: self.arm.dof])
        g = self.tip_goal
        e = math.sqrt((p[0] - g[0]) ** 2 + (p[1] - g[1]) ** 2 + (p[2] - g[2]) ** 2)
        return e if math.isfinite(e) else 1e3

    def _observation(self) -> np.ndarray:
        arm = self.arm
        run = arm.run
        d = arm.dof
        x = run.x
        qdd = arm.acceleration() if self._needs_qdd else None
        sensors = arm.sensors
        if arm.running:
            y = sensors.ideal(run.t, x[:d], x[d : 2 * d], qdd)
        else:  # the state a run stopped at may not evaluate
            with np.errstate(all="ignore"):
                y = sensors.ideal(run.t, x[:d], x[d : 2 * d], qdd)
        return self._observed(y)

    def _observed(self, y) -> np.ndarray:
        """The observation from the ideal channels ``y`` (all of the arm's): noise and resolution, the
        selected channels over their scales, the goal; non-finite values (a stopped run's) made finite."""
        arm = self.arm
        sensors = arm.sensors
        if sensors.noisy or sensors.quantized:
            y = sensors.corrupt(y, arm.seed, arm.steps)
        y = y[self._select] / self._obs_scale
        if self.observe_goal:
            y = np.concatenate([y, self.goal])
        if not math.isfinite(float(y.sum())):
            y = np.nan_to_num(y, nan=0.0, posinf=1e6, neginf=-1e6)
        return y.astype(np.float32)

    def render(self):
        """Render nothing: the environments have no render mode.

        Returns
        -------
        None
            Always (record the run and use ``flexarm animate`` or ``flexarm view``).
        """
        return None


class ReachEnv(ArmEnv):
    """``flexarm/Reach-v0``: bring the tip to the goal (:data:`flexarm.envs.tasks.REACH`).

    Parameters
    ----------
    config : str, os.PathLike or RunConfig, optional
        A scenario name, a TOML file or a configuration (default ``"fast"``).
    **kwargs
        The keyword arguments of :class:`ArmEnv` (``dt``, ``horizon``, ``goal``, ``action``, …).
    """

    def __init__(self, config=None, **kwargs):
        super().__init__(config, task=kwargs.pop("task", REACH), **kwargs)


class SettleEnv(ArmEnv):
    """``flexarm/Settle-v0``: damp the vibration of the servo's move (:data:`flexarm.envs.tasks.SETTLE`).

    Parameters
    ----------
    config : str, os.PathLike or RunConfig, optional
        A scenario name, a TOML file or a configuration (default ``"fast"``).
    **kwargs
        The keyword arguments of :class:`ArmEnv` (``dt``, ``horizon``, ``goal``, ``action``, …).
    """

    def __init__(self, config=None, **kwargs):
        super().__init__(config, task=kwargs.pop("task", SETTLE), **kwargs)
