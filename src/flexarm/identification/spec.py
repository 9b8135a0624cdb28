"""What an identification fits: the spec file (TOML), read and checked before any run.

A spec names one or more experiments (a data file each, the scenario the arm was run with, how the columns
map onto flexarm's channels and inputs, their units and noise), the parameters to fit (bounds, a start) and
the options of the fit::

    name = "my-arm"

    [fit]                               # all optional
    loss = "linear"                     # or soft_l1, huber, cauchy, arctan (robust; f_scale in noise units)
    starts = "auto"                     # "auto": more starts only where the first fit leaves the noise; or N
    model_error = "order"               # refit with more assumed modes: their shifts bound the truncation's bias
    model_error_orders = 2              # how many orders beyond modes.n the convergence study goes at most

    [parameters]
    "arm.EI" = { bounds = [500, 2000], start = "auto" }     # "auto": from the data where it can, else the scenario
    "arm.mp" = { bounds = [0.0, 0.5] }
    "arm.damping_ratio" = { bounds = [0.0, 0.2] }

    [[experiment]]
    name = "move"
    data = "move.csv"                   # CSV with a header row, NetCDF (flexarm's timeseries.nc), or a run folder
    scenario = "base"                   # bundled name or TOML file (relative to this file)
    input = "efforts"                   # replay the efforts open loop; or "controller" (the scenario's controller)
    time = { column = "t", unit = "s" }
    window = [0.0, 10.0]                # run time, s (optional)
    efforts = { F_c = { column = "F_c", unit = "N" }, T_c_theta = { column = "T_c_theta", unit = "N*m" },
                T_c_phi = { column = "T_c_phi", unit = "N*m" } }
    [experiment.channels]
    theta = { column = "theta", unit = "rad", noise = 2.9e-6 }              # noise: standard deviation, its unit
    strain_V = { column = "gauge", unit = "ue", noise = "estimate", highpass = 1.0 }

Every mistake is a :class:`~flexarm.errors.ParameterError` naming the experiment, the entry and what is
allowed (exit status 2 on the command line).  Paths are relative to the spec file's folder.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ParameterError, check_real, choice_hint, format_value, read_float, unknown_names
from ..parameters import flatten_dotted
from ..parameters.solver import RTOL_FLOOR
from .channels import CHANNELS, EFFORTS

__all__ = ["ChannelSpec", "ColumnSpec", "ExperimentSpec", "FitOptions", "IdentificationSpec", "ParameterSpec",
           "load_spec", "spec_from_dict", "fit_options", "LOSSES", "INPUT_KINDS"]


def _unknown(unknown, allowed) -> str:
    """``'scenaro' (did you mean 'scenario'?)`` for each unknown key, its closest allowed one when there is one
    (:func:`flexarm.errors.unknown_names`)."""
    return unknown_names(unknown, allowed)


#: Robust losses of :func:`scipy.optimize.least_squares`.
LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")
#: How an experiment drives the model: the measured efforts replayed open loop, or the scenario's controller.
INPUT_KINDS = ("efforts", "controller")
#: Interpolation of replayed efforts between the data's samples (``[feedforward]`` interpolation).
INTERPOLATIONS = ("previous", "linear", "pchip", "cubic")
_INDEXED = re.compile(r"^(?P<name>[A-Za-z0-9_.]+)\[(?P<index>\d+)\]$")


#: Most runs a count of the fit may ask for (fit.global_samples, max_evaluations, starts): flexarm tune's --budget's.
MAX_RUNS = 1_000_000
#: What the bounded counts count, for their messages.
_COUNTED = {"max_evaluations": "residual evaluations of a local fit", "global_samples": "points of the global stage"}


@dataclass(frozen=True)
class ColumnSpec:
    """A column of a data file and its unit (None: the unit the file itself states)."""

    column: str
    unit: str | None = None


@dataclass(frozen=True)
class ChannelSpec:
    """A measured channel (:data:`~flexarm.identification.channels.CHANNELS`) and how it enters the fit.

    Attributes
    ----------
    name : str
        flexarm's channel (``theta``, ``strain_V``, …).
    column : ColumnSpec
    noise : float or None
        Standard deviation of the measurement noise, in the column's unit (None: estimate it from the data,
        then from the fit's residual).
    weight : float
        Extra weight of the channel's residuals (1: by its noise only).
    highpass : float or None
        Corner frequency (Hz) of a zero-phase high-pass filter applied alike to the measured and simulated
        channel (None: none): fits the vibration of a gauge, not its static part or drift.
    """

    name: str
    column: ColumnSpec
    noise: float | None = None
    weight: float = 1.0
    highpass: float | None = None

    @property
    def quantity(self) -> str:
        return CHANNELS[self.name].quantity


@dataclass(frozen=True)
class ExperimentSpec:
    """One experiment: its data, the arm's scenario, the mapping and the window.

    Attributes
    ----------
    name : str
    data : pathlib.Path
        CSV file, NetCDF file or flexarm run folder.
    scenario : str
        Bundled scenario name or TOML path (absolute, resolved against the spec's folder).
    overrides : tuple of str
        ``--set`` style overrides on the scenario.
    input : {"efforts", "controller"}
        ``"efforts"``: the measured efforts replayed open loop (``controller.type = "open-loop"`` and
        ``[feedforward]``); ``"controller"``: the scenario's controller and reference (with ``references``
        from the data, if given), its design pinned at the scenario's arm.
    time : ColumnSpec
    t0 : float or None
        Data time (in the time column's unit, converted) of the run's t = 0 (None: the first sample).
    window : tuple of float or None
        (start, end) in run time, s (None: the whole record).
    efforts : dict
        Plant input -> ColumnSpec (input ``"efforts"``).
    references : dict
        Axis -> ColumnSpec of a reference fed to the controller (input ``"controller"``; optional).
    interpolation : str
        Between effort samples (``[feedforward]`` interpolation).
    channels : tuple of ChannelSpec
    """

    name: str
    data: Path
    scenario: str
    overrides: tuple = ()
    input: str = "efforts"
    time: ColumnSpec = ColumnSpec("t", None)
    t0: float | None = None
    window: tuple | None = None
    efforts: dict = field(default_factory=dict)
    references: dict = field(default_factory=dict)
    interpolation: str = "cubic"
    channels: tuple = ()


@dataclass(frozen=True)
class ParameterSpec:
    """A parameter to fit: a numeric configuration parameter (``arm.EI``) or one entry of a list parameter
    (``arm.damping_ratio[0]``, ``initial.q2[0]``), its bounds (SI) and start.

    ``start``: a number, ``"auto"`` (from the data where :mod:`~flexarm.identification.start` can, else the
    scenario's value) or ``"scenario"``; ``scale``: its typical size (finite-difference steps, the solver's
    scaling), default from the bounds and the start.
    """

    name: str
    lower: float
    upper: float
    start: float | str = "auto"
    scale: float | None = None
    unit: str = ""
    description: str = ""

    @property
    def key(self) -> str:
        """The configuration parameter (without an index)."""
        m = _INDEXED.match(self.name)
        return m.group("name") if m else self.name

    @property
    def index(self) -> int | None:
        m = _INDEXED.match(self.name)
        return int(m.group("index")) if m else None

    def typical(self, value: float) -> float:
        """The parameter's scale (of its finite-difference step and of the solver's trust region): ``scale``,
        else the larger of |value| and 5 % of the bounds' span (a damping ratio starting near 0 needs a step
        that moves the response well above the runs' own accuracy)."""
        if self.scale:
            return float(self.scale)
        span = self.upper - self.lower
        return max(abs(float(value)), 0.05 * span if math.isfinite(span) else 0.0, 1e-12)


@dataclass(frozen=True)
class FitOptions:
    """Options of the fit (TOML ``[fit]``).

    Attributes
    ----------
    loss : str
        :data:`LOSSES`; ``f_scale`` is the residual (in noise standard deviations) beyond which a robust loss
        discounts a sample.
    max_evaluations : int
        Largest number of residual evaluations of one local fit (each is one run per experiment).
    starts : "auto" or int
        ``"auto"``: one local fit, and a global stage (sampled starts) only where that fit leaves the residual
        above ``landscape_threshold`` times the noise; an integer: that many local fits from the best points
        of the global stage (1: never).
    global_samples : int or None
        Points of the global stage (None: 8 per parameter, at least 16).
    seed : int
        Seed of the global stage's Latin hypercube.
    step : float
        Relative finite-difference step of the Jacobian (the runs' own accuracy, rtol 1e-8, makes 1e-4 right).
    jacobian : {"auto", "serial", "parallel"}
        Where the perturbed runs go: this process, or the sweep engine's workers (local processes or Dask);
        ``"auto"``: parallel when more than one worker is available and a Jacobian has two runs or more.
    jobs : int or None
    scheduler : str or None
        As ``flexarm sweep`` (``local:N`` or a Dask scheduler address).
    connect_timeout : float
        With a scheduler's address: how long to wait for it to answer, and for its first worker, s (> 0; 10).
    correlation_threshold : float
        |correlation| above which two parameters are reported as not separable (0.95).
    landscape_threshold : float
        Residual rms / noise above which the first local fit is not trusted to be the global one (2).
    model_error : {"order", "none"}
        ``"order"``: after the fit, the experiments are fitted again with one, two, … assumed modes more (an
        order-convergence study, :mod:`~flexarm.identification.model_error`); where the data show a model
        error, the largest shift of each estimate over the orders is its model error and enters its standard
        error and interval.  ``"none"``: not checked (the intervals state the noise only).
    model_error_orders : int
        Orders beyond ``modes.n`` the convergence study fits at most (2: n + 1 and n + 2); it stops earlier
        once an order moves no estimate by more than its noise standard error.
    """

    loss: str = "linear"
    f_scale: float = 3.0
    max_evaluations: int = 60
    starts: object = "auto"
    global_samples: int | None = None
    seed: int = 0
    step: float = 1e-4
    jacobian: str = "auto"
    jobs: int | None = None
    scheduler: str | None = None
    connect_timeout: float = 10.0
    correlation_threshold: float = 0.95
    landscape_threshold: float = 2.0
    model_error: str = "order"
    model_error_orders: int = 2


#: What ``fit.model_error`` may be.
MODEL_ERRORS = ("order", "none")


@dataclass(frozen=True)
class IdentificationSpec:
    """A whole identification: name, experiments, parameters, options, and the folder paths are relative to."""

    name: str
    experiments: tuple
    parameters: tuple
    options: FitOptions = FitOptions()
    description: str = ""
    folder: Path = Path(".")

    @property
    def parameter_names(self) -> list[str]:
        return [p.name for p in self.parameters]


# --------------------------------------------------------------------------------------------- reading


def load_spec(path) -> IdentificationSpec:
    """Read and check a spec file (TOML).

    Raises
    ------
    ParameterError
        If the file cannot be read, is not TOML, or any entry is wrong (the message names it).
    """
    from ..input_files import read_text
    from ..parameters.loading import MAX_TOML_BYTES
    from ..sweep import tomllib

    path = Path(path)
    # (as a configuration or sweep file: Path.read_text blocked on a named pipe, read any size whole, and said
    # "'utf-8' codec can't decode byte 0xff in position 0" of a binary file)
    text = read_text(path, "identification spec", MAX_TOML_BYTES, kind="a TOML file")
    try:
        data = tomllib.loads(text, parse_float=read_float)  # (1e309 kept as typed: refused by its check)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"identification spec {str(path)!r} is not valid TOML: {exc}") from None
    return spec_from_dict(data, path.resolve().parent, default_name=path.stem)


def _where(experiment: str, entry: str = "") -> str:
    return f"experiment {experiment!r}" + (f": {entry}" if entry else "")


#: The largest extra weight of a channel, 1/ε (ε the double's resolution, 2.2e-16): relative to a channel of weight 1,
#: a larger one leaves the other's squared residuals below the cost's resolution, as if they were not fitted.
MAX_WEIGHT = 1.0 / 2.220446049250313e-16


def _real(value, where: str, lo: float | None = None, lo_open: bool = False) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if ok and lo is not None:
        ok = value > lo if lo_open else value >= lo
    if not ok:
        rng = "" if lo is None else f" {'>' if lo_open else '>='} {lo:g}"
        raise ParameterError(f"{where} = {value!r} is invalid: must be a finite number{rng}")
    return float(value)


def _column(value, where: str) -> ColumnSpec:
    """A column given as its name, or as a table {column, unit}."""
    if isinstance(value, str) and value.strip():
        return ColumnSpec(value.strip(), None)
    if isinstance(value, dict):
        unknown = set(value) - {"column", "unit", "noise", "weight", "highpass"}
        if unknown:
            raise ParameterError(f"{where}: unknown key(s) {_unknown(unknown, ('column', 'unit', 'noise', 'weight', 'highpass'))} (allowed: column, "
                                 "unit, noise, weight, highpass)")
        column = value.get("column")
        if not isinstance(column, str) or not column.strip():
            raise ParameterError(f"{where}.column = {column!r} is invalid: give the name of a column of the data file")
        unit = value.get("unit")
        if unit is not None and not isinstance(unit, str):
            raise ParameterError(f"{where}.unit = {unit!r} is invalid: must be a string such as 'rad' or 'N*m'")
        return ColumnSpec(column.strip(), unit)
    raise ParameterError(f"{where} = {value!r} is invalid: give a column name or a table "
                         "{ column = ..., unit = ... }")


def _channel(name: str, value, where: str) -> ChannelSpec:
    if name not in CHANNELS:
        raise ParameterError(f"{where}: {name!r} is no channel flexarm can compare (channels: "
                             f"{', '.join(CHANNELS)})")
    column = _column(value, where)
    from .units import unit_factor

    if column.unit is not None:
        unit_factor(column.unit, CHANNELS[name].quantity, f"{where}.unit")
    noise, weight, highpass = None, 1.0, None
    if isinstance(value, dict):
        raw = value.get("noise", "estimate")
        if isinstance(raw, str) and raw.strip().lower() == "estimate":
            noise = None
        else:
            noise = _real(raw, f"{where}.noise", lo=0.0, lo_open=True)  # in the column's unit (SI: data.py)
        weight = _real(value.get("weight", 1.0), f"{where}.weight", lo=0.0, lo_open=True)
        # (weight = 1e300 made the fit's products of weighted residuals overflow: NaN intervals, RuntimeWarnings)
        check_real(f"{where}.weight", weight, lo=0.0, lo_open=True, hi=MAX_WEIGHT,
                   what="factor on the channel's weight, at most 1/ε: beyond it every other channel's residual is "
                        "below a double's resolution in the cost")
        if value.get("highpass") is not None:
            highpass = _real(value["highpass"], f"{where}.highpass", lo=0.0, lo_open=True)
    return ChannelSpec(name, column, noise, weight, highpass)


def _experiment(raw, k: int, folder: Path, names: set) -> ExperimentSpec:
    if not isinstance(raw, dict):
        raise ParameterError(f"experiment {k + 1} must be a table ([[experiment]]), not {raw!r}")
    name = raw.get("name", f"experiment{k + 1}")
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.+=-]{0,63}", name):
        raise ParameterError(f"experiment {k + 1}: name = {name!r} is invalid: letters, digits and _ . + = - "
                             "(starting with a letter or digit), at most 64 characters")
    if name in names:
        raise ParameterError(f"experiment {name!r} is named twice: give each experiment its own name")
    names.add(name)
    allowed = {"name", "data", "scenario", "set", "input", "time", "t0", "window", "efforts", "references",
               "interpolation", "channels"}
    unknown = set(raw) - allowed
    if unknown:
        raise ParameterError(f"{_where(name)}: unknown key(s) {_unknown(unknown, allowed)} (allowed: "
                             f"{', '.join(sorted(allowed))})")
    data = raw.get("data")
    if not isinstance(data, str) or not data.strip():
        raise ParameterError(f"{_where(name, 'data')} = {data!r} is invalid: give the data file (CSV with a header, "
                             "NetCDF, or a flexarm run folder), relative to the spec file")
    data_path = Path(data).expanduser()
    data_path = data_path if data_path.is_absolute() else folder / data_path
    scenario = raw.get("scenario", "base")
    if not isinstance(scenario, str) or not scenario.strip():
        raise ParameterError(f"{_where(name, 'scenario')} = {scenario!r} is invalid: a bundled scenario name or a "
                             "TOML file")
    from ..scenarios import _looks_like_path

    if _looks_like_path(scenario):
        p = Path(scenario).expanduser()
        scenario = str(p if p.is_absolute() else folder / p)
    overrides = raw.get("set", [])
    if isinstance(overrides, str):
        overrides = [overrides]
    if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
        raise ParameterError(f"{_where(name, 'set')} = {overrides!r} is invalid: a list of 'key=value' strings")
    kind = raw.get("input", "efforts")
    if kind not in INPUT_KINDS:
        raise ParameterError(f"{_where(name, 'input')} = {kind!r} is out of range: must be one of "
                             f"{', '.join(map(repr, INPUT_KINDS))}" + choice_hint(kind, INPUT_KINDS))
    time = _column(raw.get("time", {"column": "t", "unit": None}), f"{_where(name)}: time")
    if time.unit is not None:
        from .units import unit_factor

        unit_factor(time.unit, "time", f"{_where(name)}: time.unit")
    t0 = raw.get("t0", "first")
    t0 = None if t0 == "first" else _real(t0, f"{_where(name, 't0')}")
    window = raw.get("window")
    if window is not None:
        if not (isinstance(window, list) and len(window) == 2):
            raise ParameterError(f"{_where(name, 'window')} = {window!r} is invalid: give [start, end] in run time, s")
        lo, hi = (_real(v, f"{_where(name, 'window')}[{i}]", lo=0.0) for i, v in enumerate(window))
        if not lo < hi:
            raise ParameterError(f"{_where(name, 'window')} = {window!r} is invalid: start must be < end (s)")
        window = (lo, hi)
    interpolation = raw.get("interpolation", "cubic")
    if interpolation not in INTERPOLATIONS:
        raise ParameterError(f"{_where(name, 'interpolation')} = {interpolation!r} is out of range: must be one of "
                             f"{', '.join(map(repr, INTERPOLATIONS))}" + choice_hint(interpolation, INTERPOLATIONS))
    efforts = {}
    raw_efforts = raw.get("efforts", {})
    if not isinstance(raw_efforts, dict):
        raise ParameterError(f"{_where(name, 'efforts')} must be a table: input = column (F_c, T_c_theta, T_c_phi)")
    for inp, value in raw_efforts.items():
        if inp not in EFFORTS:
            raise ParameterError(f"{_where(name, 'efforts')}: {inp!r} is no input of the arm (inputs: "
                                 f"{', '.join(EFFORTS)})")
        efforts[inp] = _column(value, f"{_where(name)}: efforts.{inp}")
        if efforts[inp].unit is not None:
            from .units import unit_factor

            unit_factor(efforts[inp].unit, EFFORTS[inp], f"{_where(name)}: efforts.{inp}.unit")
    if kind == "efforts" and not efforts:
        raise ParameterError(f"{_where(name)}: input = 'efforts' replays the measured efforts open loop: map at "
                             "least one of F_c, T_c_theta, T_c_phi under efforts (or use input = 'controller')")
    if kind == "controller" and efforts:
        raise ParameterError(f"{_where(name)}: input = 'controller' runs the scenario's controller: its efforts are "
                             "outputs, map them under channels (or use input = 'efforts' to replay them)")
    references = {}
    raw_refs = raw.get("references", {})
    if not isinstance(raw_refs, dict):
        raise ParameterError(f"{_where(name, 'references')} must be a table: axis = column (r, theta, phi)")
    for axis, value in raw_refs.items():
        if axis not in ("r", "theta", "phi"):
            raise ParameterError(f"{_where(name, 'references')}: {axis!r} is no axis (r, theta, phi)")
        references[axis] = _column(value, f"{_where(name)}: references.{axis}")
        if references[axis].unit is not None:
            from .units import unit_factor

            unit_factor(references[axis].unit, CHANNELS[axis].quantity, f"{_where(name)}: references.{axis}.unit")
    if references and kind != "controller":
        raise ParameterError(f"{_where(name)}: references feed a controller: give input = 'controller'")
    raw_channels = raw.get("channels", {})
    if not isinstance(raw_channels, dict) or not raw_channels:
        raise ParameterError(f"{_where(name)}: channels is empty: map at least one measured channel (e.g. theta = "
                             "{ column = 'enc_theta', unit = 'rad', noise = 1e-5 })")
    channels = tuple(_channel(c, v, f"{_where(name)}: channels.{c}") for c, v in raw_channels.items())
    if kind == "efforts":
        replayed = [c.name for c in channels if c.name in efforts]
        if replayed:
            raise ParameterError(f"{_where(name)}: channel(s) {', '.join(replayed)} are the replayed efforts (the "
                                 "input of an open-loop replay): they cannot also be fitted")
    return ExperimentSpec(name=name, data=data_path, scenario=scenario, overrides=tuple(overrides), input=kind,
                          time=time, t0=t0, window=window, efforts=efforts, references=references,
                          interpolation=interpolation, channels=channels)


def _flat_parameters(raw, prefix: str = "") -> dict:
    """``[parameters]`` as dotted name -> table: ``"arm.EI" = {...}`` and ``arm.EI = {...}`` (TOML dotted keys,
    which nest) both name arm.EI (:func:`flexarm.parameters.flatten_dotted`); a name given both ways is refused."""
    return flatten_dotted(
        raw, prefix, lambda name, value: not value or bool({"bounds", "start", "scale"} & set(value)),
        # "arm.EI" = {...} beside [parameters.arm] EI = {...}: one of the two would be dropped unseen
        twice=lambda dotted, at: ParameterError(f"parameters: {dotted} is given twice: by the quoted key "
                                                f"\"{dotted}\" and in its table; give it once"))


def parameter_spec(name: str, lower, upper, start="auto", scale=None) -> ParameterSpec:
    """One parameter to fit, checked: a numeric configuration parameter (a bare name such as ``EI`` is
    completed as ``--set`` does), bounds inside its allowed range, a start within the bounds.

    Raises
    ------
    ParameterError
        For an unknown or non-numeric parameter, bounds outside its range or in the wrong order, a start outside
        the bounds.
    """
    from ..parameters.config import _SPECS
    from ..parameters.loading import _resolve_override_key, unknown_key_message

    m = _INDEXED.match(str(name))
    base = m.group("name") if m else str(name)
    try:
        dotted = ".".join(_resolve_override_key(base))
    except ParameterError as exc:
        raise ParameterError(f"parameters: {exc}") from None
    spec = _SPECS.get(dotted)
    if spec is None:
        raise ParameterError(f"parameters: {unknown_key_message(dotted)}")
    full = f"{dotted}[{m.group('index')}]" if m else dotted
    if spec.kind == "int":
        raise ParameterError(f"parameters: {dotted} is an integer ({spec.range_text}): least squares fits continuous "
                             "parameters only; run the fit for each value instead")
    numeric = spec.kind == "real" or spec.kind == "real_or_reals" or (spec.kind == "reals" and m)
    if not numeric:
        extra = " (give one entry, e.g. " + dotted + "[0])" if spec.kind == "reals" else ""
        raise ParameterError(f"parameters: {dotted} is not a number ({spec.range_text}){extra}: give a numeric "
                             "parameter, e.g. arm.EI, arm.mp, arm.damping_ratio, sensors.strain_gain")
    if not (isinstance(lower, (int, float)) and isinstance(upper, (int, float))) or isinstance(lower, bool) or \
            isinstance(upper, bool) or not (math.isfinite(lower) and math.isfinite(upper)):
        raise ParameterError(f"parameters: {full}.bounds = [{lower!r}, {upper!r}] is invalid: give two finite numbers "
                             f"[low, high] in {spec.unit or 'its unit'}")
    lower, upper = float(lower), float(upper)
    if not lower < upper:
        raise ParameterError(f"parameters: {full}.bounds = [{lower:g}, {upper:g}] is invalid: low must be < high")
    for label, value in (("low", lower), ("high", upper)):
        below = spec.lo is not None and (value < spec.lo or (spec.lo_open and value <= spec.lo and label == "low"
                                                             and value == spec.lo))
        above = spec.hi is not None and (value > spec.hi or (spec.hi_open and value >= spec.hi))
        if below or above:
            raise ParameterError(f"parameters: {full}.bounds {label} = {value:g} is out of range: {dotted} must be "
                                 f"{spec.range_text} ({spec.what})")
    if isinstance(start, str):
        if start not in ("auto", "scenario"):
            raise ParameterError(f"parameters: {full}.start = {start!r} is invalid: a number, 'auto' (from the data "
                                 "where it can, else the scenario's value) or 'scenario'")
    else:
        if isinstance(start, bool) or not isinstance(start, (int, float)) or not math.isfinite(start):
            raise ParameterError(f"parameters: {full}.start = {start!r} is invalid: must be a finite number")
        start = float(start)
        if not lower <= start <= upper:
            raise ParameterError(f"parameters: {full}.start = {start:g} is outside its bounds [{lower:g}, {upper:g}]")
    if scale is not None:
        scale = _real(scale, f"parameters: {full}.scale", lo=0.0, lo_open=True)
    return ParameterSpec(full, lower, upper, start, scale, spec.unit, spec.description)


def _parameters(raw) -> tuple:
    if not isinstance(raw, dict) or not raw:
        raise ParameterError("parameters is empty: name at least one parameter to fit, e.g. "
                             "\"arm.EI\" = { bounds = [500, 2000] }")
    out, seen = [], set()
    for name, value in _flat_parameters(raw).items():
        if not isinstance(value, dict):
            raise ParameterError(f"parameters: {name} = {value!r} is invalid: give a table "
                                 "{ bounds = [low, high], start = ... }")
        unknown = set(value) - {"bounds", "start", "scale"}
        if unknown:
            raise ParameterError(f"parameters: {name}: unknown key(s) {_unknown(unknown, ('bounds', 'start', 'scale'))} "
                                 "(allowed: bounds, start, scale)")
        bounds = value.get("bounds")
        if not (isinstance(bounds, list) and len(bounds) == 2):
            raise ParameterError(f"parameters: {name}.bounds = {bounds!r} is invalid: give [low, high] (SI units)")
        p = parameter_spec(name, bounds[0], bounds[1], value.get("start", "auto"), value.get("scale"))
        if p.name in seen:
            raise ParameterError(f"parameters: {p.name} is given twice")
        seen.add(p.name)
        out.append(p)
    return tuple(out)


def fit_options(raw) -> FitOptions:
    """The ``[fit]`` table ``raw`` (a dict, or None for the defaults) as checked :class:`FitOptions`.

    Raises
    ------
    flexarm.errors.ParameterError
        Naming ``fit.<option>``, its value and what is allowed.
    """
    if raw is None:
        return FitOptions()
    if not isinstance(raw, dict):
        raise ParameterError(f"fit must be a table of options, not {raw!r}")
    fields = FitOptions.__dataclass_fields__
    unknown = set(raw) - set(fields)
    if unknown:
        raise ParameterError(f"fit: unknown option(s) {_unknown(unknown, fields)} (options: "
                             f"{', '.join(fields)})")
    out = dict(raw)
    if "loss" in out and out["loss"] not in LOSSES:
        raise ParameterError(f"fit.loss = {out['loss']!r} is out of range: must be one of "
                             f"{', '.join(map(repr, LOSSES))}" + choice_hint(out["loss"], LOSSES))
    if "jacobian" in out and out["jacobian"] not in ("auto", "serial", "parallel"):
        raise ParameterError(f"fit.jacobian = {out['jacobian']!r} is out of range: must be 'auto', 'serial' or "
                             "'parallel'" + choice_hint(out["jacobian"], ("auto", "serial", "parallel")))
    if "model_error" in out and out["model_error"] not in MODEL_ERRORS:
        raise ParameterError(f"fit.model_error = {out['model_error']!r} is out of range: must be one of "
                             f"{', '.join(map(repr, MODEL_ERRORS))}" + choice_hint(out["model_error"], MODEL_ERRORS))
    for key in ("f_scale", "step", "landscape_threshold", "connect_timeout"):
        if key in out:
            out[key] = _real(out[key], f"fit.{key}", lo=0.0, lo_open=True)
    if out.get("step", RTOL_FLOOR) < RTOL_FLOOR:  # (step = 1e-300: no run changed, every parameter "insensitive")
        raise ParameterError(f"fit.step = {out['step']!r} is out of range: must be >= {RTOL_FLOOR:g} (the Jacobian's "
                             "relative finite-difference step: a smaller one changes the runs by less than the "
                             f"smallest solver.rtol, {RTOL_FLOOR:g}, resolves, and every parameter would seem to leave "
                             "the data unchanged)")
    if "correlation_threshold" in out:
        c = _real(out["correlation_threshold"], "fit.correlation_threshold", lo=0.0, lo_open=True)
        if c >= 1:
            raise ParameterError(f"fit.correlation_threshold = {c!r} is out of range: must be > 0 and < 1")
        out["correlation_threshold"] = c
    # (global_samples = 1e12: NumPy's MemoryError traceback for the 7 TiB of its Latin hypercube) a count of runs at
    # most MAX_RUNS, as flexarm tune's --budget
    for key, lo, hi in (("max_evaluations", 2, MAX_RUNS), ("seed", 0, None), ("global_samples", 2, MAX_RUNS),
                        ("jobs", 1, None), ("model_error_orders", 1, None)):
        if key in out and out[key] is not None:
            v = out[key]
            if isinstance(v, bool) or not isinstance(v, int) or v < lo or (hi is not None and v > hi):
                raise ParameterError(f"fit.{key} = {format_value(v)} is out of range: must be an integer >= {lo}"
                                     + (f" and <= {hi:,} ({_COUNTED[key]})" if hi is not None else ""))
    if "starts" in out:
        v = out["starts"]
        if not (v == "auto" or (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= MAX_RUNS)):
            raise ParameterError(f"fit.starts = {format_value(v)} is out of range: must be 'auto' or an integer >= 1 "
                                 f"and <= {MAX_RUNS:,} (local fits)")
    if "scheduler" in out and out["scheduler"] is not None and not isinstance(out["scheduler"], str):
        raise ParameterError(f"fit.scheduler = {out['scheduler']!r} is invalid: 'local', 'local:N' or an address")
    return FitOptions(**out)


def spec_from_dict(data: dict, folder=".", default_name: str = "identification") -> IdentificationSpec:
    """An :class:`IdentificationSpec` from the parsed TOML ``data``; paths relative to ``folder``."""
    folder = Path(folder)
    if not isinstance(data, dict):
        raise ParameterError("identification spec must be a table")
    unknown = set(data) - {"name", "description", "fit", "parameters", "experiment", "experiments"}
    if unknown:
        raise ParameterError(f"identification spec: unknown key(s) {_unknown(unknown, ('name', 'description', 'fit', 'parameters', 'experiment'))} "
                             "(allowed: name, description, [fit], [parameters], [[experiment]])")
    raw_experiments = data.get("experiment", data.get("experiments"))
    if isinstance(raw_experiments, dict):
        raw_experiments = [raw_experiments]
    if not isinstance(raw_experiments, list) or not raw_experiments:
        raise ParameterError("identification spec has no experiment: add at least one [[experiment]] table with its "
                             "data file, scenario and channels")
    names: set = set()
    experiments = tuple(_experiment(raw, k, folder, names) for k, raw in enumerate(raw_experiments))
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise ParameterError(f"name = {name!r} is invalid: give the identification a name")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ParameterError(f"description = {description!r} is invalid: must be a string")
    return IdentificationSpec(name=name.strip(), experiments=experiments,
                              parameters=_parameters(data.get("parameters")), options=fit_options(data.get("fit")),
                              description=description, folder=folder)
