"""One experiment bound to its data: the run that reproduces it at given parameter values, and its residuals.

The run is the experiment's scenario (with its ``set`` overrides) and

* the parameter values being tried (any numeric configuration parameter, or one entry of a list parameter:
  :func:`parameter_overrides`);
* how the arm was driven: ``input = "efforts"`` replays the measured efforts open loop
  (``controller.type = "open-loop"`` with ``[feedforward]`` reading a table of them written beside the fit,
  ``feedforward.start`` being the input delay); ``input = "controller"`` runs the scenario's controller on
  its reference (or on references from the data, as a ``reference.profile = "table"``), with the design model
  pinned at the scenario's arm (``design.arm_*``), so that fitting the arm does not redesign the controller
  that was really there;
* the rigid coordinates' initial values from the first encoder samples (``initial = "data"``, the default)
  less the encoders' offsets;
* the run's end and output step on the data's samples, and a relative tolerance of at most 1 % of the smallest
  noise-to-signal ratio of the channels (an encoder resolving 1 µm of a 2 m stroke asks for 1.4e-9): a run
  less accurate than that makes the cost rough at the scale of a standard error, and the fit stops short.

The residual of a channel is simulated − measured at the data's samples in the window, both through the same
zero-phase high-pass filter where the channel asks for one, weighted by 1/noise (and √weight).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import ParameterError, as_given
from ..labels import turns_text
from .channels import EFFORTS, simulated_channels
from .data import measured
from .noise import noise_from_data
from .units import QUANTITIES, unit_factor

#: Lowest high-pass corner, as a fraction of the data's sampling frequency: a second-order Butterworth high-pass at
#: 1e-9 of it gives NaN, at 1e-10 a singular system (double precision); 1e-6 keeps three decades from the NaN.
HIGHPASS_FLOOR = 1e-6

__all__ = ["Experiment", "parameter_overrides", "current_value", "check_time_unit", "fitted_set_warnings"]

#: A time scale the experiment states (its scenario's horizon, a reference move's duration) contradicts the
#: record's time unit when the record's span differs from it by more than this factor and, read in a unit 1000 or
#: 10⁶ times larger or smaller (s, ms, µs: a log's usual misreadings), it is within TIME_UNIT_EXPLAINED of it
#: (check_time_unit).  A sampled controller's sample time against the record's step: SAMPLE_TIME_CONTRADICTION
#: (a logger may sample a 1 ms servo at 100 kHz).
TIME_UNIT_CONTRADICTION, SAMPLE_TIME_CONTRADICTION, TIME_UNIT_EXPLAINED = 100.0, 300.0, 10.0

#: Design-model parameters pinned at the scenario's arm in a closed-loop experiment.
DESIGN_PINNED = ("m1", "mp", "rho", "EI", "g")
#: The runs' relative tolerance is at most this fraction of the smallest noise-to-signal ratio of the channels,
#: and at least MIN_RTOL (DOP853 in double precision).
RTOL_MARGIN, MIN_RTOL = 0.01, 1e-12


def _check_resolved(where: str, channel, stated: float, values) -> None:
    """Refuse a stated noise below a double's resolution of the channel's samples (ε times the largest |sample|):
    no record held in floating point resolves it, and its weight 1/noise made the fit's arithmetic overflow (noise =
    1e-300: numpy's "array must not contain infs or NaNs" traceback from the least-squares step).  ``stated`` is the
    noise in SI, ``channel.noise`` as the spec gives it, in the column's unit."""
    scale = float(np.max(np.abs(values))) if len(values) else 0.0
    eps = float(np.finfo(float).eps)
    if stated < eps * scale:
        factor = float(channel.noise) / stated  # SI -> the column's unit
        raise ParameterError(f"{where}: channels.{channel.name}.noise = {channel.noise:g} is out of range: must be >= "
                             f"{eps * scale * factor:.3g} in the column's unit, ε = {eps:.3g} times the channel's "
                             f"largest sample ({scale * factor:.3g}): a noise below a double's resolution of its "
                             "samples")


def current_value(config, parameter) -> float:
    """The value of ``parameter`` (a :class:`~flexarm.identification.spec.ParameterSpec`) in ``config``."""
    from ..json_values import flatten

    flat = flatten(config.to_dict())
    value = flat.get(parameter.key)
    if value is None:
        raise ParameterError(f"parameters: {parameter.key} has no value in this configuration")
    index = parameter.index
    if index is None:
        if isinstance(value, list):  # a per-mode list given for a one-value parameter
            return float(value[0])
        return float(value)
    items = list(value) if isinstance(value, list) else None
    if items is None:  # one value for every entry (arm.damping_ratio)
        return float(value)
    if not items:  # an empty list: zeros (initial.q1)
        return 0.0
    if index >= len(items):
        raise ParameterError(f"parameters: {parameter.name}: {parameter.key} has {len(items)} entries")
    return float(items[index])


def _list_length(config, key: str) -> int:
    if key in ("initial.q1", "initial.q2", "initial.q1_dot", "initial.q2_dot"):
        return int(config.modes.n)
    if key == "arm.damping_ratio":
        n = int(config.modes.n)
        return n + int(config.model.n1) if int(config.model.case) == 1 else n
    return 0


def parameter_overrides(config, parameters, values) -> list[str]:
    """``--set`` overrides that give ``parameters`` the ``values`` (SI) on top of ``config``; an indexed
    parameter (``arm.damping_ratio[1]``) rewrites its whole list, the other entries kept."""
    from ..json_values import flatten

    flat: dict | None = None  # flattened for an indexed parameter's list only (half of a trial point's set-up)
    lists: dict = {}
    out = []
    for p, v in zip(parameters, values):
        v = float(v)
        if p.index is None:
            out.append(f"{p.key}={v!r}")
            continue
        if p.key not in lists:
            if flat is None:
                flat = flatten(config.to_dict())
            current = flat.get(p.key)
            n = _list_length(config, p.key)
            if isinstance(current, list) and current:
                items = [float(x) for x in current]
            elif isinstance(current, list):
                items = [0.0] * n
            else:
                items = [float(current)] * max(n, 1)
            lists[p.key] = items
        items = lists[p.key]
        if p.index >= len(items):
            raise ParameterError(f"parameters: {p.name}: {p.key} has {len(items)} entries here (modes.n = "
                                 f"{config.modes.n})")
        items[p.index] = v
    out += [f"{key}=[{', '.join(repr(x) for x in items)}]" for key, items in lists.items()]
    return out


class Experiment:
    """An experiment's data and the runs that reproduce it.

    Parameters
    ----------
    spec : flexarm.identification.spec.ExperimentSpec
    parameters : sequence of ParameterSpec
        What the fit varies (to check early that the scenario has them).
    workdir : path
        Folder for the tables the runs read (the replayed efforts, the references).
    initial : {"data", "scenario"}
        Where the rigid coordinates start: the first encoder samples, or the scenario's ``[initial]``.
    initial_name : str
        How the caller gave ``initial``, for the messages: the keyword (``initial = 'data'``) by default;
        ``flexarm identify`` passes its option (``--initial data``).

    Attributes
    ----------
    data : flexarm.identification.data.Measured
    base : flexarm.parameters.RunConfig
        The scenario with the run settings of this experiment (no parameter changed yet).
    sigma : dict
        Channel -> noise standard deviation used as the weight (SI): stated, or estimated
        (:meth:`reestimate_noise`).
    noise_estimate : dict
        Channel -> the noise estimated from the data alone (:func:`~flexarm.identification.noise.noise_from_data`).
    """

    def __init__(self, spec, parameters, workdir, initial: str = "data", initial_name: str = "initial"):
        from ..scenarios import load_scenario

        self.spec = spec
        self.name = spec.name
        self.parameters = tuple(parameters)
        self.data = measured(spec)
        where = f"experiment {spec.name!r}"
        from ..plants import require_arm

        try:
            scenario = load_scenario(spec.scenario, list(spec.overrides))
            require_arm(scenario, "flexarm identify (the arm's sensors read what it fits)")
        except ParameterError as exc:
            raise ParameterError(f"{where}: scenario {spec.scenario!r}: {exc}") from None
        check_time_unit(spec, self.data, scenario)
        self.scenario = scenario
        self.workdir = Path(workdir)
        self.tables: dict = {}
        self.initial = initial
        self._initial_name = initial_name
        self.filters = {}
        for ch in spec.channels:
            if ch.highpass is not None:
                if self.data.dt is None:
                    raise ParameterError(f"{where}: channels.{ch.name}.highpass needs uniformly sampled data (the "
                                         "samples in the window are not evenly spaced)")
                nyquist = 0.5 / self.data.dt
                # (highpass = 1e-300: a corner this far below the sampling frequency makes the filter's initial
                # conditions a singular system, SciPy's LinAlgError traceback; at 1e-9 of it NaN warnings)
                lowest = HIGHPASS_FLOOR / self.data.dt
                if not lowest <= ch.highpass < 0.5 * nyquist:
                    raise ParameterError(f"{where}: channels.{ch.name}.highpass = {ch.highpass:g} Hz is out of range: "
                                         f"must be >= {lowest:.3g} Hz ({HIGHPASS_FLOOR:g} times the data's sampling "
                                         f"frequency, {1.0 / self.data.dt:.4g} Hz: a lower corner is not computable in "
                                         f"double precision) and < {0.5 * nyquist:g} Hz (half the Nyquist frequency "
                                         "of the data)")
                from scipy.signal import butter

                self.filters[ch.name] = butter(2, ch.highpass, btype="highpass", fs=1.0 / self.data.dt, output="sos")
        self.target = {ch.name: self._filtered(ch.name, self.data.channels[ch.name]) for ch in spec.channels}
        self.noise_estimate = {name: noise_from_data(values) for name, values in self.data.channels.items()}
        self.sigma = {}
        for ch in spec.channels:
            stated = self.data.noise[ch.name]
            if stated is not None:
                _check_resolved(where, ch, stated, self.data.channels[ch.name])
            sigma = stated if stated is not None else self.noise_estimate[ch.name]
            if not sigma > 0:
                scale = float(np.max(np.abs(self.data.channels[ch.name]))) or 1.0
                sigma = 1e-6 * scale
            self.sigma[ch.name] = float(sigma)
        self.weights = {ch.name: float(ch.weight) for ch in spec.channels}
        self.base = apply_run_settings(self)
        for p in self.parameters:
            current_value(self.base, p)  # the parameter exists in this configuration
        #: What the report should say of this experiment before any number (sentences).
        self.warnings = replay_warnings(self) + fitted_set_warnings(spec, self.parameters) + turn_warnings(self)

    # ------------------------------------------------------------------ the run
    def _filtered(self, name: str, values) -> np.ndarray:
        sos = self.filters.get(name)
        values = np.asarray(values, dtype=float)
        if sos is None:
            return values
        from scipy.signal import sosfiltfilt

        return sosfiltfilt(sos, values)

    @property
    def channel_names(self) -> list[str]:
        return [ch.name for ch in self.spec.channels]

    def config(self, values):
        """The run configuration at parameter ``values`` (SI, in the order of the parameters).

        Raises
        ------
        ParameterError
            If a value makes the configuration invalid (the message names the parameter).
        """
        from ..parameters import apply_overrides

        config = apply_overrides(self.base, parameter_overrides(self.base, self.parameters, values))
        if self.initial == "data":
            offsets = config.sensors.encoder_offset()
            changes = [f"initial.{axis}={float(self.data_initial[axis] - offsets[k])!r}"
                       for k, axis in enumerate(("r", "theta", "phi")) if axis in self.data_initial]
            if changes:
                try:
                    config = apply_overrides(config, changes)
                except ParameterError as exc:  # not the user's initial.*: say where the start came from
                    columns = {ch.name: ch.column for ch in self.spec.channels}
                    read = ", ".join(f"{a} from column {columns[a].column!r}"
                                     + (f" in {columns[a].unit!r}" if columns[a].unit else "")
                                     for a in ("r", "theta", "phi") if a in self.data_initial and a in columns)
                    name = self._initial_name
                    option = name.startswith("--")
                    instead = f"{name} scenario" if option else f"{name}='scenario'"
                    raise ParameterError(f"experiment {self.spec.name!r}: {exc}; the start is the first encoder "
                                         f"samples ({read}, {as_given(name, 'data', quoted=not option)}): check the "
                                         f"columns' units, or start at the scenario's initial state ({instead})"
                                         ) from None
        return config

    @property
    def data_initial(self) -> dict:
        """The rigid coordinates' readings at the run's t = 0 (the encoder channels' first samples)."""
        if self.data.t[0] > 1e-12 * max(1.0, self.data.t[-1]):
            return {}
        return {a: float(self.data.channels[a][0]) for a in ("r", "theta", "phi") if a in self.data.channels}

    # ------------------------------------------------------------------ the residuals
    def simulated(self, result, config) -> dict:
        """Channel -> the run's reading at the data's samples (before the high-pass filter)."""
        values = simulated_channels(result, config, self.channel_names)
        t_sim = np.asarray(result.t, dtype=float)
        t = self.data.t
        step = config.solver.output_step
        k = np.rint(t / step).astype(int)
        on_grid = bool(np.all(np.abs(t - k * step) <= 1e-6 * step)) and k.size and k[-1] < t_sim.size
        if on_grid:
            return {name: np.asarray(v)[k] for name, v in values.items()}
        from scipy.interpolate import CubicSpline

        return {name: CubicSpline(t_sim, v)(t) for name, v in values.items()}

    def residuals(self, result, config) -> dict:
        """Channel -> simulated − measured at the data's samples (SI, filtered alike where asked)."""
        sim = self.simulated(result, config)
        return {name: self._filtered(name, sim[name]) - self.target[name] for name in self.channel_names}

    def weighted(self, residuals: dict) -> np.ndarray:
        """The residual vector of this experiment: √weight · residual / noise, channel after channel."""
        return np.concatenate([math.sqrt(self.weights[n]) * residuals[n] / self.sigma[n] for n in self.channel_names])

    @property
    def size(self) -> int:
        return len(self.channel_names) * self.data.t.size

    def reestimate_noise(self, residuals: dict) -> dict:
        """For the channels whose noise is to be estimated: the noise becomes the rms of the fit's residual
        (what the model does not explain).  Returns channel -> (before, after)."""
        changed = {}
        for ch in self.spec.channels:
            if self.data.noise[ch.name] is None:
                rms = float(np.sqrt(np.mean(residuals[ch.name] ** 2)))
                if rms > 0:
                    changed[ch.name] = (self.sigma[ch.name], rms)
                    self.sigma[ch.name] = rms
        return changed


def check_time_unit(spec, data, scenario) -> None:
    """Refuse a time unit that the experiment's own time scales contradict.

    A CSV states no units: its time column is read in the spec's ``time.unit`` (default s), and a wrong one
    (a log in s read as ms) scales the record by 1000, which the fit would only show as a residual ~1e6 times
    its noise.  The evidence is what the experiment states in seconds: its scenario's horizon
    ``solver.t_end`` (against the record's span from run time 0), with ``input = "controller"`` a sampled
    controller's ``controller.sample_time`` (against the record's step) and a minimum-jerk reference's
    ``reference.duration`` (against the span: a record far shorter than the move).  A unit is refused when one
    of them differs from the record by more than :data:`TIME_UNIT_CONTRADICTION` and the record read in s, ms or
    µs (a factor 1000 or 10⁶ away) would agree with it within :data:`TIME_UNIT_EXPLAINED`; a unit the file
    states itself (NetCDF, a run folder) is trusted.  A record far longer than the horizon is evidence of a unit
    too small only when its samples are coarse too: a record in ms read as s has its step 1000 times too long as
    well (a 1 kHz log reads 1 s), while an honest long log (half an hour at 1 kHz against a scenario of 10 s)
    samples at least as finely as the scenario's own output step ``solver.output_step`` and passes.  Other
    honest data that the horizon contradicts passes once the experiment states its horizon (``set =
    ["solver.t_end=3600", "solver.output_step=0.001"]``: the runs take the record's span and step anyway).

    Raises
    ------
    ParameterError
        Naming the experiment, the time column, the unit, the evidence and the unit that would agree.
    """
    if data.time_unit_from == "file" or data.t_all.size < 2:
        return
    span = float(data.t_all[-1])
    step = data.dt if data.dt is not None else float(np.median(np.diff(data.t)))
    horizon = (f' or, if the record is right, state the experiment\'s horizon in its set (set = ["solver.t_end='
               f'{span:.6g}", "solver.output_step={step:.6g}"]: the runs take the record\'s span and step anyway)')
    # (a long record sampled at least as finely as the scenario's output: its length is no evidence of a wrong unit)
    long_allowed = step <= float(scenario.solver.output_step)
    evidence = [("the scenario's horizon solver.t_end", float(scenario.solver.t_end), span, "spans",
                 TIME_UNIT_CONTRADICTION, not long_allowed, horizon)]
    if spec.input == "controller":
        T = scenario.controller.sample_time
        if T:
            evidence.append(("the controller's sample time controller.sample_time", float(T), step,
                             "samples every", SAMPLE_TIME_CONTRADICTION, True, ""))
        if not data.references and scenario.reference.profile == "minimum_jerk":
            evidence.append(("the reference's move reference.duration", float(scenario.reference.duration), span,
                             "spans", TIME_UNIT_CONTRADICTION, False, ""))
    used = unit_factor(data.time_unit, "time", f"experiment {spec.name!r}: time.unit")
    others = {factor: name for name, factor in reversed(QUANTITIES["time"].items())
              if factor != used and abs(round(math.log10(factor / used) / 3) * 3 - math.log10(factor / used)) < 1e-9}
    column = spec.time.column
    for what, stated, value, verb, limit, both, escape in evidence:
        ratio = value / stated
        if not (ratio < 1 / limit or (both and ratio > limit)):
            continue
        agree = [(abs(math.log(ratio * f / used)), f) for f in others
                 if 1 / TIME_UNIT_EXPLAINED <= ratio * f / used <= TIME_UNIT_EXPLAINED]
        if not agree:
            continue
        factor = min(agree)[1]
        how = (f"time.unit = {data.time_unit!r}" if data.time_unit_from == "spec"
               else f"time column {column!r} has no unit in the spec (read as s)")
        raise ParameterError(
            f"experiment {spec.name!r}: {how}, which {what} = {stated:g} s contradicts: column {column!r} of "
            f"{Path(data.source).name} read in {data.time_unit!r} {verb} {value:.4g} s, {ratio:.3g} times it; read "
            f"in {others[factor]!r} it {verb} {value * factor / used:.4g} s. A CSV states no units: give the unit "
            f"its time column logs (time = {{ column = {column!r}, unit = {others[factor]!r} }}){escape}")


def apply_run_settings(experiment):
    """The scenario of ``experiment`` with what every run of it shares: the input (replayed efforts or the
    pinned controller), the end time and output step on the data's samples."""
    from ..parameters import apply_overrides
    from ..references.efforts import write_effort_table

    spec, data, config = experiment.spec, experiment.data, experiment.scenario
    where = f"experiment {spec.name!r}"
    step = data.dt if data.dt is not None else float(np.min(np.diff(data.t)))
    t_end = float(data.t[-1]) + 0.5 * step
    overrides = [f"solver.t_end={t_end!r}", f"solver.output_step={step!r}"]
    # the runs must be accurate far below the noise, or the cost is rough at the scale of a standard error and the
    # fit stops short of its minimum: a relative tolerance of at most 1 % of the smallest noise-to-signal ratio
    ratios = [experiment.sigma[n] / max(float(np.max(np.abs(v))), 1e-300) for n, v in data.channels.items()]
    rtol = max(min([config.solver.rtol] + [RTOL_MARGIN * r for r in ratios]), MIN_RTOL)
    if rtol < config.solver.rtol:
        overrides.append(f"solver.rtol={rtol!r}")
    experiment.workdir.mkdir(parents=True, exist_ok=True)
    if spec.input == "efforts":
        path = experiment.workdir / f"efforts_{spec.name}.csv"
        write_effort_table(path, data.t_all, data.efforts, tuple(EFFORTS))
        experiment.tables["efforts"] = path
        overrides += ["controller.type=open-loop", f"feedforward.table={str(path.resolve())!r}",
                      f"feedforward.interpolation={spec.interpolation}"]
    else:
        arm = config.arm
        overrides += [f"design.arm_{name}={float(getattr(arm, name))!r}" for name in DESIGN_PINNED
                      if getattr(config.design, f"arm_{name}") is None]
        if data.references:
            path = experiment.workdir / f"references_{spec.name}.csv"
            _write_reference_table(path, data.t_all, data.references)
            experiment.tables["references"] = path
            overrides += ["reference.profile=table", f"reference.table={str(path.resolve())!r}"]
            for axis in ("r", "theta", "phi"):
                if axis not in data.references:
                    overrides.append(f"reference.profile_{axis}=step")
                    continue
                # the table's goal must be the configuration's (flexarm.references.profiles refuses it otherwise):
                # refused here, before any run, naming the column (it was the first run's failure, exit 3)
                end, goal = float(data.references[axis][-1]), float(getattr(config.reference, axis))
                if abs(end - goal) > 1e-9 * max(1.0, abs(goal)):
                    col, unit = spec.references[axis], "m" if axis == "r" else "rad"
                    read = f"read in {col.unit!r}" if col.unit else "in the file's unit"
                    raise ParameterError(f"{where}: references.{axis} (column {col.column!r} of "
                                         f"{Path(data.source).name}, {read}) ends at {end!r} {unit}, the "
                                         f"scenario's reference.{axis} = {goal!r} {unit}: the goal of a reference from the data is "
                                         f"its last sample; check the column's unit, or give set = "
                                         f"[\"reference.{axis}={end!r}\"]")
    try:
        return apply_overrides(config, overrides)
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from None


def fitted_set_warnings(spec, parameters) -> list[str]:
    """Warnings of an experiment's ``set`` that gives a value to a parameter the fit estimates.

    The fit varies such a parameter, with one value for every experiment, so the value the set gives is not
    what the experiment runs at: at most where the fit starts (``start = "scenario"``, or ``"auto"`` where the
    data cannot say, takes the first experiment's value), unused with a numeric start. Said, because a set
    reads as a statement of how the arm was in that experiment.

    Parameters
    ----------
    spec : flexarm.identification.spec.ExperimentSpec
        The experiment (its name and ``set`` overrides).
    parameters : sequence of flexarm.identification.spec.ParameterSpec
        What the fit estimates.

    Returns
    -------
    list of str
        One sentence per such override, naming the experiment, the override and the parameter.
    """
    from ..parameters import _resolve_override_key

    fitted: dict[str, list] = {}
    for p in parameters:
        fitted.setdefault(p.key, []).append(p)
    out = []
    for override in spec.overrides:
        key = override.partition("=")[0].strip().strip("\"'")
        try:
            dotted = ".".join(_resolve_override_key(key))
        except ParameterError:  # refused when the experiment's configuration is built, with its own message
            continue
        for p in fitted.get(dotted, ()):
            start = (f"start = {p.start!r}: the fit starts from the first experiment's value"
                     if isinstance(p.start, str) else f"start = {p.start:g}: this value is not used")
            out.append(f"experiment {spec.name!r}: set {override!r} gives {p.name}, which the fit estimates with "
                       f"one value for every experiment ({start})")
    return out


def turn_warnings(experiment) -> list[str]:
    """Warnings of a measured angle (an encoder channel ``theta`` or ``phi``, a reference of them) beyond one turn
    in the data: a column in degrees stated as radians (``unit = "rad"`` over a log of 0 … 30°) is a valid record,
    fitted without a word, as ``initial.theta = 30`` runs (:func:`flexarm.runner.angle_warnings` warns of it).

    Parameters
    ----------
    experiment : Experiment
        The experiment, its data read (SI: rad).

    Returns
    -------
    list of str
        One sentence per such column, naming the experiment, the column, its unit and its peak angle (rad, the
        value farthest from 0), in :func:`flexarm.labels.turns_text`'s words (the run's and the commands'), with
        the remedy ``give unit = 'deg'`` where the number could be degrees; empty when every angle stays within
        a turn.
    """
    spec, data = experiment.spec, experiment.data
    columns = [(f"channels.{ch.name}", ch.column, data.channels[ch.name]) for ch in spec.channels
               if ch.name in ("theta", "phi")]
    columns += [(f"references.{axis}", column, data.references[axis]) for axis, column in spec.references.items()
                if axis in ("theta", "phi") and axis in data.references]
    out = []
    for where, column, values in columns:
        values = np.asarray(values, dtype=float)
        if not len(values):
            continue
        peak = float(values[np.argmax(np.abs(values))])  # (signed: the degrees' reading keeps the sign)
        read = f"read in {column.unit!r}" if column.unit else "in the file's unit"
        text = turns_text(f"experiment {spec.name!r}: peak {where} (column {column.column!r} of "
                          f"{Path(data.source).name}, {read}) =", peak, remedy="give unit = 'deg'")
        if text:
            out.append(text)
    return out


def replay_warnings(experiment) -> list[str]:
    """Warnings about replaying ``experiment``'s efforts open loop: on an axis whose drive switches mode at its
    own events (stick and slip of a friction screw, a screw lock with a breakaway force), the replay is
    sensitive to the effort between the logged samples (docs/identification.md, "Friction and open-loop
    replay")."""
    if experiment.spec.input != "efforts":
        return []
    from ..drives import make_drive
    from ..plant import RIGID_AXES

    config = experiment.base
    axes = [name for k, name in enumerate(RIGID_AXES)
            if make_drive(name, k, getattr(config.axes, name), config.arm).has_mode]
    if not axes:
        return []
    step = experiment.data.dt if experiment.data.dt is not None else float(np.min(np.diff(experiment.data.t)))
    return [f"experiment {experiment.spec.name!r}: the {' and '.join(axes)} axis' drive sticks and slips (its mode "
            f"switches at its own events), and its efforts are replayed open loop from samples {1e3 * step:g} ms "
            "apart: a switch that the replay makes and the arm did not (or the reverse), near where the friction "
            "force just touches its limit, moves the axis by a finite amount that no feedback corrects, and the "
            "effort between samples decides it. A residual above the noise on that axis may be this, not the "
            "parameters: log the efforts faster, fit a window before the first stick or reversal, or give "
            "input = 'controller' (docs/identification.md, \"Friction and open-loop replay\")"]


def _write_reference_table(path, t, references: dict) -> None:
    from ..fileio import atomic_write_text

    names = [a for a in ("r", "theta", "phi") if a in references]
    lines = [",".join(["t", *names])]
    for k in range(len(t)):
        lines.append(",".join(repr(float(v)) for v in (t[k], *(references[a][k] for a in names))))
    atomic_write_text(Path(path), "\n".join(lines) + "\n")
