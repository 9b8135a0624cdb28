"""Validated run configuration: arm data, model options, servo gains, initial state, solver.

Everything a simulation run needs is held in one frozen :class:`RunConfig`
made of one frozen dataclass per TOML table:

============  =======================  ==========================================
TOML table    class                    content
============  =======================  ==========================================
``[arm]``     :class:`ArmParameters`   masses, lengths, density, rigidity, gravity
``[modes]``   :class:`ModeSettings`    number of assumed modes, quadrature points
``[model]``   :class:`ModelOptions`    the report's terms beyond a plain Lagrangian
``[axes]``    :class:`AxesSettings`    how each joint is driven (:class:`AxisDrive`)
``[initial]`` :class:`InitialState`    initial joint and modal coordinates
``[reference]`` :class:`Reference`     goals and motion profile per axis (step: the report)
``[servo]``   :class:`ServoParameters` servo natural frequencies, damping, gains
``[solver]``  :class:`SolverSettings`  ODE method, tolerances, output sampling
``[two_mass]`` :class:`TwoMassParameters` the two-mass model of Figure 19
``[controller]`` :class:`ControllerSettings` which controller; continuous or sampled
``[shaper]``  :class:`ShaperSettings`  input shaping of the reference
``[sensors]`` :class:`SensorSettings`  encoders, strain gauges, accelerometer
``[limits]``  :class:`ActuatorLimits`  actuator limits, anti-windup
``[strain_feedback]`` :class:`StrainFeedbackSettings` the servo's strain-rate feedback gains
``[lqr]``     :class:`LQRWeights`      LQR weights (Bryson scales)
``[lqg]``     :class:`KalmanSettings`  Kalman filter of the LQG controller
``[design]``  :class:`DesignModel`     the design model, where it differs from the arm
``[feedforward]`` :class:`FeedforwardSettings` efforts against time added to the controller's output
============  =======================  ==========================================

The defaults are the report's standard parameter set (its base run, Section 5).
All values are SI: kg, m, s, rad, N, N·m.

Every invalid input raises :class:`ParameterError` (a :class:`ValueError`)
whose message names the dotted parameter, the value given, the allowed range
and what the parameter is, e.g.::

    arm.EI = -1.0 is out of range: must be > 0 (flexural rigidity of beam 2, N·m²)

Unknown keys are rejected with a suggestion::

    unknown parameter 'arm.EII'; did you mean 'arm.EI'?

One module per section (``arm``, ``model`` for ``[modes]`` and ``[model]``, ``axes``, ``initial``,
``reference``, ``servo``, ``solver``, ``report``, ``two_mass``, ``controller``, ``shaper``, ``sensors``,
``limits``, ``strain_feedback``, ``lqr``, ``lqg``, ``design``, ``feedforward``), each holding its dataclass
and the specs of its fields (``_spec``: how a field is checked and documented); ``config`` holds
:class:`RunConfig` and :data:`~flexarm.parameters.config.SECTIONS`, the registry a new section joins;
``loading`` reads dicts, TOML and ``--set`` overrides; ``prepared`` applies overrides of the same keys to many
configurations (a sweep's points) as ``apply_overrides`` does, with what they share done once; ``docs`` writes the
parameter table.

Entry points: :func:`default_config`, :func:`config_from_dict`,
:func:`load_config`, :func:`apply_overrides`, :meth:`RunConfig.to_dict`,
:data:`PARAMETER_DOCS`, :func:`parameter_table_markdown`, :func:`parameter_unit` and :func:`parameter_text`.
"""

from __future__ import annotations

from ..errors import ParameterError
from ._spec import AXES
from .arm import M2_RHO_TOLERANCE, ArmParameters
from .axes import AxesSettings, AxisDrive
from .config import PARAMETER_BOUNDS, PARAMETER_DOCS, PARAMETER_LABELS, RunConfig, default_config
from .docs import parameter_table_markdown, parameter_text, parameter_unit
from .controller import ControllerSettings
from .design import DesignModel
from .feedforward import FeedforwardSettings
from .initial import InitialState
from .limits import ActuatorLimits
from .lqg import KalmanSettings
from .lqr import LQRWeights
from .reference import Reference
from .sensors import SensorSettings
from .shaper import ShaperSettings
from .strain_feedback import StrainFeedbackSettings
from .loading import (  # noqa: F401
    _resolve_override_key,
    apply_overrides,
    check_override_list,
    flatten_dotted,
    check_axis_key,
    config_from_dict,
    load_config,
    tomllib,
    unknown_key_message,
)
from .model import ModelOptions, ModeSettings
from .report import REPORT_FIGURE_COORDINATES, ReportSettings
from .servo import ServoParameters
from .solver import SolverSettings
from .two_mass import TwoMassParameters

__all__ = [
    "AXES",
    "check_axis_key",
    "ActuatorLimits",
    "ControllerSettings",
    "DesignModel",
    "FeedforwardSettings",
    "KalmanSettings",
    "LQRWeights",
    "SensorSettings",
    "ShaperSettings",
    "StrainFeedbackSettings",
    "M2_RHO_TOLERANCE",
    "PARAMETER_BOUNDS",
    "PARAMETER_DOCS",
    "PARAMETER_LABELS",
    "REPORT_FIGURE_COORDINATES",
    "ArmParameters",
    "AxesSettings",
    "AxisDrive",
    "InitialState",
    "ModeSettings",
    "ModelOptions",
    "ParameterError",
    "Reference",
    "ReportSettings",
    "RunConfig",
    "ServoParameters",
    "SolverSettings",
    "TwoMassParameters",
    "apply_overrides",
    "check_override_list",
    "flatten_dotted",
    "config_from_dict",
    "default_config",
    "load_config",
    "parameter_table_markdown",
    "parameter_text",
    "parameter_unit",
    "unknown_key_message",
]
