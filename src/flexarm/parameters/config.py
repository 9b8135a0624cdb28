"""The complete run configuration :class:`RunConfig` and the registry of its sections."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ..errors import ParameterError, format_value
from ..motion import Constant, MotionProfile
from ._spec import AXES, _normalise_fields, _section_dict, _Spec
from .arm import _ARM_SPECS, MAX_EI1_RATIO, ArmParameters
from .axes import AxesSettings, _axis_specs
from .controller import _CONTROLLER_SPECS, ControllerSettings
from .design import _DESIGN_SPECS, DesignModel
from .feedforward import _FEEDFORWARD_SPECS, FeedforwardSettings
from .initial import _INITIAL_SPECS, InitialState
from .limits import _LIMIT_SPECS, ActuatorLimits
from .lqg import _LQG_SPECS, KalmanSettings
from .lqr import _LQR_SPECS, LQRWeights
from .reference import _REFERENCE_SPECS, Reference
from .sensors import _SENSOR_SPECS, SensorSettings
from .shaper import _SHAPER_SPECS, ShaperSettings
from .strain_feedback import _STRAIN_SPECS, StrainFeedbackSettings
from .model import _MODEL_SPECS, _MODES_SPECS, ModelOptions, ModeSettings
from .plant_settings import PLANT_SETTINGS, PlantSettings
from .report import _REPORT_SPECS, ReportSettings
from .servo import _SERVO_SPECS, ServoParameters
from .solver import _SOLVER_SPECS, MAX_FORCED_STEPS, SolverSettings
from .two_mass import _TWO_MASS_SPECS, TwoMassParameters
from ..validity.checks import default_r_min

#: Lower end of the "auto" stroke of r as a fraction of L2 (the beam model needs r > 0; its bending
#: frequencies grow as 1/r², 100 times those at L2 at this end).
AUTO_STROKE_MIN_FRACTION = 0.1
#: A run's name is its default output folder (results/<name>): a plain folder name, no path.
NAME_PATTERN = r"[A-Za-z0-9](?:[A-Za-z0-9._+= -]*[A-Za-z0-9._+=-])?"
NAME_LENGTH = 64
#: Longest description (it is shown in the banner and the overview figure's title).
DESCRIPTION_LENGTH = 1000

#: The [sensors] fields that quantize or add noise (not the calibration): they act at a sampled controller's
#: sample instants only (RunConfig._check_sensors).
_QUANTIZING_SENSOR_FIELDS: tuple[str, ...] = tuple(
    name for name in _SENSOR_SPECS if "_resolution" in name or name.endswith("_noise") or "_noise_" in name)

_TOP_SPECS: dict[str, _Spec] = {
    "name": _Spec("str", "", "name of the run (its default output folder results/<name>)",
                  max_length=NAME_LENGTH, pattern=NAME_PATTERN,
                  pattern_text="a plain folder name: ASCII letters, digits, spaces and . _ - + = (starting with a "
                               "letter or digit; no / or \\)"),
    "description": _Spec("str", "", "free-text description of the run", max_length=DESCRIPTION_LENGTH),
    "plant": _Spec("choice", "", "the system simulated ('arm': the report's flexible arm; 'two-mass': the "
                   "two-degree-of-freedom model of the report's Figure 19, see [two_mass])",
                   choices=tuple(PLANT_SETTINGS)),
}

#: The sections of a configuration, in TOML order: table name -> (dataclass, specs of its fields).
#: ``axes`` is nested (one table per joint, :func:`flexarm.parameters.axes._axis_specs`), so its specs are None.
#: A new section is a module holding its dataclass and specs, one entry here and one field of :class:`RunConfig`.
SECTIONS: dict[str, tuple[type, dict[str, _Spec] | None]] = {
    "arm": (ArmParameters, _ARM_SPECS),
    "modes": (ModeSettings, _MODES_SPECS),
    "model": (ModelOptions, _MODEL_SPECS),
    "axes": (AxesSettings, None),
    "initial": (InitialState, _INITIAL_SPECS),
    "reference": (Reference, _REFERENCE_SPECS),
    "servo": (ServoParameters, _SERVO_SPECS),
    "solver": (SolverSettings, _SOLVER_SPECS),
    "report": (ReportSettings, _REPORT_SPECS),
    "two_mass": (TwoMassParameters, _TWO_MASS_SPECS),
    "controller": (ControllerSettings, _CONTROLLER_SPECS),
    "shaper": (ShaperSettings, _SHAPER_SPECS),
    "sensors": (SensorSettings, _SENSOR_SPECS),
    "limits": (ActuatorLimits, _LIMIT_SPECS),
    "strain_feedback": (StrainFeedbackSettings, _STRAIN_SPECS),
    "lqr": (LQRWeights, _LQR_SPECS),
    "lqg": (KalmanSettings, _LQG_SPECS),
    "design": (DesignModel, _DESIGN_SPECS),
    "feedforward": (FeedforwardSettings, _FEEDFORWARD_SPECS),
}
_SECTION_SPECS: dict[str, dict[str, _Spec]] = {k: s for k, (_, s) in SECTIONS.items() if s is not None}
_SECTION_CLASSES: dict[str, type] = {k: cls for k, (cls, _) in SECTIONS.items()}
_SECTIONS: tuple[str, ...] = tuple(SECTIONS)


def _all_specs() -> dict[str, _Spec]:
    out: dict[str, _Spec] = dict(_TOP_SPECS)
    for section in _SECTIONS:
        if section == "axes":
            for axis in AXES:
                out.update({f"axes.{axis}.{k}": s for k, s in _axis_specs(axis).items()})
        else:
            out.update({f"{section}.{k}": s for k, s in _SECTION_SPECS[section].items()})
    return out


_SPECS: dict[str, _Spec] = _all_specs()

#: Dotted parameter name -> (unit, description, allowed range). Unit is ``""``
#: for dimensionless quantities, flags and choices.
PARAMETER_DOCS: dict[str, tuple[str, str, str]] = {
    name: (spec.unit, spec.description, spec.range_text) for name, spec in _SPECS.items()
}

#: Dotted parameter name -> its numeric range (lo, lo_open, hi, hi_open, allow_inf) for the real-valued ones (a
#: list's entries too): what a program outside Python checks a value against (the FMU's parameters), as
#: :data:`PARAMETER_DOCS` words it.  None for no bound.
PARAMETER_BOUNDS: dict[str, tuple[float | None, bool, float | None, bool, bool]] = {
    name: (spec.lo, spec.lo_open, spec.hi, spec.hi_open, spec.allow_inf)
    for name, spec in _SPECS.items() if spec.kind in ("real", "reals", "real_or_reals")
}

#: The parameters that are angular frequencies people read in Hz (``_Spec.frequency``): the parameter table shows
#: f = ω/2π beside their defaults.
FREQUENCY_PARAMETERS: frozenset[str] = frozenset(name for name, spec in _SPECS.items() if spec.frequency)

#: Dotted parameter name -> its short label (at most 40 characters, naming the parameter; ``_Spec.label`` or
#: made from the description): an axis label and the netCDF ``long_name`` of a swept parameter.
PARAMETER_LABELS: dict[str, str] = {name: spec.short_label(name) for name, spec in _SPECS.items()}

#: Every name that may appear as a key: parameters and the tables holding them.
_TABLE_NAMES: tuple[str, ...] = _SECTIONS + tuple(f"axes.{a}" for a in AXES)
_ALL_NAMES: tuple[str, ...] = tuple(_SPECS) + _TABLE_NAMES


@dataclass(frozen=True)
class RunConfig:
    """Complete, validated configuration of one simulation run.

    Parameters
    ----------
    name : str
        Name of the run (used for output names). Default "custom".
    description : str
        Free-text description. Default "".
    arm : ArmParameters
        Geometry, masses, material, gravity (kg, m, kg/m³, N·m², m/s²).
    modes : ModeSettings
        Assumed-modes discretisation.
    model : ModelOptions
        Report-specific model terms.
    axes : AxesSettings
        Joint drives.
    initial : InitialState
        Initial state (m, rad, m/s, rad/s).
    reference : Reference
        Step references (m, rad).
    servo : ServoParameters
        Servo design data (rad/s, gains).
    solver : SolverSettings
        Integrator settings (s).
    report : ReportSettings
        Which report figures the run's plots reproduce (no effect on the numbers).
    two_mass : TwoMassParameters
        The two-mass model of Figure 19 (used when ``plant = "two-mass"``).
    controller : ControllerSettings
        Which controller (the report's servo by default) and its implementation (continuous or sampled).
    shaper : ShaperSettings
        Input shaping of the reference (none by default).
    sensors : SensorSettings
        Encoders, strain gauges and accelerometer (resolution, noise, gauge position).
    limits : ActuatorLimits
        Actuator limits (none by default) and anti-windup.
    strain_feedback : StrainFeedbackSettings
        Gains of the servo's strain-rate feedback (``controller.type = "servo+strain"``).
    lqr : LQRWeights
        LQR weights (``lqr``, ``lqg``).
    lqg : KalmanSettings
        Kalman filter design (``lqg``).
    design : DesignModel
        Where the arm the controllers are designed on differs from the simulated one.
    feedforward : FeedforwardSettings
        Efforts against time added to the controller's output (none by default).
    plant : {"arm", "two-mass"}
        The system simulated. Default "arm".

    Raises
    ------
    ParameterError
        If a section has the wrong type or a cross-section rule fails:
        ``initial.r`` a start the model can take (:meth:`check_start_r`) and the modal vectors
        of ``initial`` being empty or of length ``modes.n``.
    """

    name: str = "custom"
    description: str = ""
    arm: ArmParameters = field(default_factory=ArmParameters)
    modes: ModeSettings = field(default_factory=ModeSettings)
    model: ModelOptions = field(default_factory=ModelOptions)
    axes: AxesSettings = field(default_factory=AxesSettings)
    initial: InitialState = field(default_factory=InitialState)
    reference: Reference = field(default_factory=Reference)
    servo: ServoParameters = field(default_factory=ServoParameters)
    solver: SolverSettings = field(default_factory=SolverSettings)
    report: ReportSettings = field(default_factory=ReportSettings)
    two_mass: TwoMassParameters = field(default_factory=TwoMassParameters)
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    shaper: ShaperSettings = field(default_factory=ShaperSettings)
    sensors: SensorSettings = field(default_factory=SensorSettings)
    limits: ActuatorLimits = field(default_factory=ActuatorLimits)
    strain_feedback: StrainFeedbackSettings = field(default_factory=StrainFeedbackSettings)
    lqr: LQRWeights = field(default_factory=LQRWeights)
    lqg: KalmanSettings = field(default_factory=KalmanSettings)
    design: DesignModel = field(default_factory=DesignModel)
    feedforward: FeedforwardSettings = field(default_factory=FeedforwardSettings)
    plant: str = "arm"

    def __post_init__(self) -> None:
        _normalise_fields(self, _TOP_SPECS, "")
        for section, cls in _SECTION_CLASSES.items():
            value = getattr(self, section)
            if type(value) is not cls and not isinstance(value, cls):
                # a table (dict) is what a user most likely passes: say what turns one into a configuration
                hint = (f" (flexarm.parameters.{cls.__name__}(**table); or config_from_dict({{{section!r}: table}}), "
                        "load_scenario(name, overrides) or dataclasses.replace(config, ...) for a whole RunConfig)"
                        if isinstance(value, Mapping) else "")
                article = "an" if cls.__name__[0] in "AEIOU" else "a"
                raise ParameterError(f"{section} = {format_value(value)} is invalid: must be {article} "
                                     f"{cls.__name__}{hint}")
        if self.initial.r > self.arm.L2:  # (the stroke and r_min are checked below, once they are known valid)
            self.check_start_r(self.initial.r)
        self._check_breakaway()
        n = self.modes.n
        zeta = self.arm.damping_ratio
        per_direction, what_n = (n, "modes.n") if self.model.case != 1 else (n + self.modes.n1, "modes.n1 + modes.n")
        if isinstance(zeta, tuple) and len(zeta) != per_direction:
            raise ParameterError(
                f"arm.damping_ratio = {format_value(list(zeta))} is out of range: must be one value or have "
                f"{what_n} = {per_direction} entries (the modes per direction, lowest first), not {len(zeta)} "
                f"({_ARM_SPECS['damping_ratio'].what})"
            )
        self._check_stroke()
        self.check_start_r(self.initial.r)
        self._check_sensors()
        self._check_reach()
        for name in ("q1", "q2", "q1_dot", "q2_dot"):
            value = getattr(self.initial, name)
            if value and len(value) != n:
                raise ParameterError(
                    f"initial.{name} = {format_value(list(value))} is out of range: must be empty (zeros) or "
                    f"have modes.n = {n} entries, not {len(value)} ({_INITIAL_SPECS[name].what})"
                )

    def _check_stroke(self) -> None:
        r_axis, arm = self.axes.r, self.arm
        if r_axis.stroke is None and r_axis.end_stop == "none":
            return  # no stroke in use: the report's arm (r anywhere in (0, L2])
        if not arm.min_overlap < arm.L2:
            raise ParameterError(
                f"arm.min_overlap = {format_value(arm.min_overlap)} is out of range: must be >= 0 and < arm.L2 = "
                f"{arm.L2:g} ({_ARM_SPECS['min_overlap'].what})"
            )
        r_min, r_max = self.stroke()
        top = arm.L2 - arm.min_overlap
        what = _axis_specs("r")["stroke"].what
        if r_axis.stroke is not None and r_max > top * (1 + 1e-12):
            raise ParameterError(
                f"axes.r.stroke = {format_value(list(r_axis.stroke))} is out of range: r_max must be <= arm.L2 − "
                f"arm.min_overlap = {top:g} ({what})"
            )
        if r_axis.stroke is None and not r_min < r_max:
            raise ParameterError(
                f"axes.r.stroke = 'auto' is out of range: [0.1·arm.L2, arm.L2 − arm.min_overlap] = [{r_min:g}, "
                f"{r_max:g}] is empty; give axes.r.stroke or a smaller arm.min_overlap ({what})"
            )

    def _check_sensors(self) -> None:
        """Quantization and noise act at a sampled controller's sample instants: a continuous controller reads
        ideal sensors, so ``[sensors]`` resolutions and noise need ``controller.sample_time`` (checked here, with
        the configuration, not when the controller is built after the run has started)."""
        if self.controller.sample_time is not None or not self.plant_settings.reads_arm:
            return
        for name in _QUANTIZING_SENSOR_FIELDS:
            value = getattr(self.sensors, name)
            if value > 0:
                raise ParameterError(
                    f"sensors.{name} = {format_value(value)} is invalid with a continuous controller: "
                    "quantization and noise act at a sampled controller's sample instants; give "
                    "controller.sample_time > 0 s, or 0 for an ideal sensor")

    def _check_reach(self) -> None:
        """What a run could not integrate in a bounded time: more sample instants than
        :data:`~flexarm.parameters.solver.MAX_FORCED_STEPS`, or a case-1 beam 1 stiffer than
        :data:`~flexarm.parameters.arm.MAX_EI1_RATIO` times beam 2."""
        T, t_end = self.controller.sample_time, self.solver.t_end
        if T is not None and self.plant_settings.reads_arm and not T * MAX_FORCED_STEPS >= t_end:
            raise ParameterError(
                f"controller.sample_time = {format_value(T)} is out of range: solver.t_end = {t_end:g} s would have "
                f"{t_end / T:.3g} sample instants, at most {MAX_FORCED_STEPS:,} are allowed (each restarts the "
                f"integration and updates the controller): must be >= {t_end / MAX_FORCED_STEPS:.3g} s, or "
                f"'continuous' ({_CONTROLLER_SPECS['sample_time'].what})"
            )
        arm = self.arm
        if self.plant_settings.reads_arm and self.model.case == 1 and not arm.EI1 <= MAX_EI1_RATIO * arm.EI:
            raise ParameterError(
                f"arm.EI1 = {format_value(arm.EI1)} is out of range: must be > 0 and <= {MAX_EI1_RATIO:g} x arm.EI = "
                f"{MAX_EI1_RATIO * arm.EI:.6g} N·m² with model.case = 1: a stiffer beam 1 bends less than ~0.2 % as "
                "much as beam 2 (model.case = 2 is that arm, with beam 1 rigid) and its modes, ∝ √EI1, would need "
                f"more than ~1e5 integrator steps per simulated second ({_ARM_SPECS['EI1'].what})"
            )

    def reference_r_range(self) -> tuple[float, float]:
        """The r references the arm's model can follow: r_min < r <= r_max, m.

        r is the protruding length of beam 2 from the shoulder.  The run stops when r falls to ``solver.r_min``
        (below it the protruding part is no beam, and r -> 0 is singular), so a goal at or below it ends every run
        that follows it; beyond ``arm.L2`` beam 2 would have left beam 1 (the inside part's length L2 − r turns
        negative).  A goal beyond the stroke's end stops (``axes.r.stroke``) is within this range: r stops on
        the stop and the r servo's integrator winds up against it, a run's warning (``reference_beyond_stroke``),
        as in the physical base run (reference.r = L2 = 2 m, stroke up to 1.9 m).  A run's reference outside the
        range is a run too (:meth:`reference_r_note`): the arm moves towards it until the model's validity ends.

        Returns
        -------
        tuple of float
            (r_min, r_max) = (``solver.r_min``, ``arm.L2``), m; ``solver.r_min = "auto"`` resolved
            (10·sqrt(arm.A2), :func:`flexarm.validity.default_r_min`).
        """
        r_min = self.solver.r_min
        return (default_r_min(self.arm) if r_min is None else float(r_min), float(self.arm.L2))

    def _r_min_text(self) -> str:
        """``solver.r_min = 0.131529 m ('auto': 10·sqrt(arm.A2))``: the lower end of :meth:`reference_r_range`
        as the messages of an r outside it name it."""
        auto = " ('auto': 10·sqrt(arm.A2))" if self.solver.r_min is None else ""
        return f"solver.r_min = {self.reference_r_range()[0]:.6g} m{auto}"

    def reference_r_note(self, r: float, name: str = "reference.r") -> str:
        """What a run is told of an r reference outside the range the model can follow (:meth:`reference_r_range`).

        Such a reference is a command the arm can move towards, not an input error: the run follows it until r
        reaches ``solver.r_min`` (it stops there, status "failed", with what it computed) or passes ``arm.L2``
        (the geometry warning, then a singular mass matrix), and says so when and why.  This sentence, a run's
        warning ``reference_outside_model``, says beforehand what will end it.

        Parameters
        ----------
        r : float
            The r reference, m (finite).
        name : str
            What it is, for the sentence (default ``"reference.r"``).

        Returns
        -------
        str
            '' within the range.
        """
        lo, hi = self.reference_r_range()
        if lo < r <= hi:
            return ""
        if r <= lo:
            return (f"{name} = {format_value(r)} m is at or below {self._r_min_text()}: "
                    "r moves towards it and the run stops where r reaches solver.r_min (below it the protruding "
                    "part of beam 2 is no beam)")
        return (f"{name} = {format_value(r)} m lies beyond arm.L2 = {hi:g} m: r moves towards it and "
                "beam 2 leaves beam 1 where r passes L2 (outside the model: its mass matrix turns singular)")

    def goal_deflection_note(self, ratio: float) -> str:
        """What a run is told of a goal whose static equilibrium lies outside the small-deflection model.

        ``ratio`` is the tip deflection over r of the arm held at rest at its goal (``reference.r``, ``.theta``,
        ``.phi``) under its own weight and the payload's, its flexible coordinates in static equilibrium (the
        runner computes it: :func:`flexarm.runner.goal_warnings`).  Beyond ``solver.max_relative_deflection``
        the arm cannot settle at its goal within the model, and a design made on the model at the goal (the
        LQR, the LQG, strain feedback, the shaper's frequencies) is made on that equilibrium.  This sentence, a
        run's warning ``goal_outside_model``, says so before the run's other warnings.

        Parameters
        ----------
        ratio : float
            The goal's static tip deflection over r, m/m.

        Returns
        -------
        str
            '' when ``ratio`` is within the limit (or not a number: an equilibrium that could not be solved).
        """
        limit = float(self.solver.max_relative_deflection)
        if not ratio > limit:
            return ""
        ref = self.reference
        return (f"the arm cannot settle at its goal within the small-deflection model: |tip|/r of its static "
                f"equilibrium at reference.r = {float(ref.r):g} m, theta = {float(ref.theta):g} rad, phi = "
                f"{float(ref.phi):g} rad is {ratio:.3g} > solver.max_relative_deflection = {limit:g} (arm.EI = "
                f"{float(self.arm.EI):g} N·m², arm.g = {float(self.arm.g):g} m/s²): a controller or shaper designed "
                "on the model at the goal (LQR, LQG, strain feedback, the shaper's frequencies) is designed on "
                "that equilibrium, and the run's |tip|/r passes the limit as the arm nears its goal")

    def check_reference_r(self, r: float, name: str = "reference.r") -> None:
        """Refuse an r goal outside the range the model can follow (:meth:`reference_r_range`).

        The check of a goal that must be reached: an environment's and :meth:`flexarm.SimulatedArm.result`'s
        (a run's reference outside the range is a run, :meth:`reference_r_note`).

        Parameters
        ----------
        r : float
            The r reference, m (finite).
        name : str
            What it is, for the message (default ``"reference.r"``).

        Raises
        ------
        flexarm.errors.ParameterError
            Naming ``name``, r and the allowed range, m.
        """
        lo, hi = self.reference_r_range()
        if not lo < r <= hi:
            raise ParameterError(
                f"{name} = {format_value(r)} is out of range: must be > {self._r_min_text()} and <= "
                f"arm.L2 = {hi:g} m (the r goal, a protruding length of beam 2: a run stops when r reaches "
                "solver.r_min, and beyond L2 beam 2 would leave beam 1)")

    def check_start_r(self, r: float, name: str = "initial.r") -> None:
        """Refuse a protruding length r the model cannot start from.

        The one check of a start: the configuration's ``initial.r`` and a stepped arm's start state
        (:meth:`flexarm.SimulatedArm.check_r`).  r > 0 and <= ``arm.L2`` for every plant; for the arm, also
        r > ``solver.r_min`` (a run started at or below it stops at t = 0: below it the protruding part is no beam,
        :meth:`reference_r_range`) and, when the end stops act, within ``axes.r.stroke``.

        Parameters
        ----------
        r : float
            The protruding length at the start, m (finite).
        name : str
            What it is, for the message (default ``"initial.r"``).

        Raises
        ------
        flexarm.errors.ParameterError
            Naming ``name``, r and the allowed range, m.
        """
        what = _INITIAL_SPECS["r"].what if name == "initial.r" else "the protruding length of beam 2, m"
        L2 = self.arm.L2
        if self.plant_settings.reads_arm:
            lo = self.reference_r_range()[0]
            if not lo < r <= L2:
                raise ParameterError(
                    f"{name} = {format_value(r)} is out of range: must be > {self._r_min_text()} and <= "
                    f"arm.L2 = {L2:g} m, since a run started at or below solver.r_min stops at once ({what})")
        elif not 0 < r <= L2:
            raise ParameterError(f"{name} = {format_value(r)} is out of range: must be > 0 and <= arm.L2 = {L2:g} "
                                 f"m ({what})")
        if self.end_stops_active:
            lo, hi = self.stroke()
            if not lo <= r <= hi:
                raise ParameterError(
                    f"{name} = {format_value(r)} is out of range: must lie within axes.r.stroke = [{lo:g}, {hi:g}] m "
                    f"when axes.r.end_stop = {self.axes.r.end_stop!r} ({what})")

    def stroke(self) -> tuple[float, float]:
        """The stroke of the telescoping axis: ``axes.r.stroke``, or for "auto" [0.1·L2, L2 − arm.min_overlap].

        Returns
        -------
        tuple of float
            (r_min, r_max), m.
        """
        if self.axes.r.stroke is not None:
            return tuple(self.axes.r.stroke)
        return (AUTO_STROKE_MIN_FRACTION * self.arm.L2, self.arm.L2 - self.arm.min_overlap)

    @property
    def end_stops_active(self) -> bool:
        """Whether r has end stops that act.

        True when ``axes.r.end_stop`` is not "none", r is not prescribed (a prescribed motion is kinematic:
        no force acts on it) and the plant reads the arm's settings.
        """
        return (self.axes.r.end_stop != "none" and self.axes.r.drive != "prescribed"
                and self.plant_settings.reads_arm)

    @property
    def plant_settings(self) -> PlantSettings:
        """What this configuration's plant reads of it (:mod:`flexarm.parameters.plant_settings`)."""
        return PLANT_SETTINGS[self.plant]

    def _check_breakaway(self) -> None:
        """A breakaway integral gain needs a real breakaway point of the root locus: ζ >= √3/2."""
        limit = math.sqrt(3.0) / 2.0
        settings = self.plant_settings
        if settings.integral_gain_rule(self) != "breakaway":
            return
        zetas = [(name, settings.value(self, name)) for name in settings.breakaway_zetas]
        rule = f"{settings.gain_rule} = 'breakaway'"
        other = f"{settings.gain_rule} = 'given'"
        for name, zeta in zetas:
            if zeta < limit:
                raise ParameterError(
                    f"{name} = {format_value(zeta)} is out of range for {rule}: must be >= sqrt(3)/2 = "
                    f"{limit:.4f} (below it the root locus of the integral loop has no real breakaway point; "
                    f"use {other} with a gain of your own)"
                )

    def motion_for(self, axis: str) -> MotionProfile:
        """Prescribed motion of ``axis``: its profile, or a constant at the initial value.

        Parameters
        ----------
        axis : {"r", "theta", "phi"}
            Joint name.

        Returns
        -------
        MotionProfile
            Positions in m (r) or rad (θ, φ) against time in s.
        """
        drive = self.axes[axis]
        return drive.motion if drive.motion is not None else Constant(getattr(self.initial, axis))

    def to_dict(self) -> dict[str, Any]:
        """Return the configuration as a plain nested dict that :func:`config_from_dict` accepts back.

        Returns
        -------
        dict
            TOML/JSON-ready: tuples become lists, ``inf`` becomes the string
            ``"inf"`` (JSON has no infinity), ``solver.first_step = None``
            becomes ``"auto"`` (TOML has no null), and an axis ``motion`` of
            ``None`` is omitted. Both ``arm.m2`` and ``arm.rho`` are present
            (and consistent).
        """
        out: dict[str, Any] = {"name": self.name, "description": self.description, "plant": self.plant}
        for section in _SECTIONS:
            out[section] = self.section_dict(section)
        return out

    def section_dict(self, section: str) -> dict[str, Any]:
        """One section of :meth:`to_dict` (``"arm"``, ``"axes"``, ...), a new plain dict.

        Parameters
        ----------
        section : str
            The section's name, as in a scenario file.

        Returns
        -------
        dict
            Key -> value (SI units), as the section would be written in TOML.
        """
        obj = getattr(self, section)
        if section == "axes":
            return {a: _section_dict(obj[a], _axis_specs(a)) for a in AXES}
        return _section_dict(obj, _SECTION_SPECS[section])


# --------------------------------------------------------------------------- loading


def default_config() -> RunConfig:
    """Return the report's standard configuration (its base run).

    Returns
    -------
    RunConfig
        All defaults.
    """
    return RunConfig()

