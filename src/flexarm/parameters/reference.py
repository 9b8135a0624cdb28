"""``[reference]``: where the rigid axes go (the goals) and how (the motion profile per axis)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..run_warnings import RunWarning
from ._spec import _NONNEG, _POS, AXES, _normalise_fields, _real, _Spec

PROFILES = ("step", "trapezoid", "scurve", "minimum_jerk", "table")
_UNIT = {"r": "m", "theta": "rad", "phi": "rad"}
#: The fields of ``[reference]`` each profile reads, besides the goals and ``start`` (per axis for the limits).
PROFILE_FIELDS = {"step": (), "trapezoid": ("v_max", "a_max"), "scurve": ("v_max", "a_max", "j_max"),
                  "minimum_jerk": ("duration",), "table": ("table", "table_interpolation")}

_REFERENCE_SPECS: dict[str, _Spec] = {
    "r": _real("m", "step reference for r (the goal of any profile)", note=" (a run's beyond (solver.r_min, arm.L2] is warned of)"),
    "theta": _real("rad", "step reference for θ (the goal of any profile)"),
    "phi": _real("rad", "step reference for φ (the goal of any profile)"),
    "profile": _Spec("choice", "", "motion profile of every axis from its initial value to its goal: 'step' "
                     "(the report), 'trapezoid' (v_max, a_max), 'scurve' (v_max, a_max, j_max), 'minimum_jerk' "
                     "(duration), 'table' (CSV file reference.table)", choices=PROFILES),
}
for _a in AXES:
    _REFERENCE_SPECS[f"profile_{_a}"] = _Spec(
        "choice", "", f"motion profile of the {_a} axis ('inherit': reference.profile)", choices=("inherit",) + PROFILES)
_REFERENCE_SPECS["start"] = _real("s", "time the move starts (the reference rests at the initial value before)",
                                  **_NONNEG)
for _a in AXES:
    _REFERENCE_SPECS[f"v_max_{_a}"] = _real(f"{_UNIT[_a]}/s", f"velocity limit of the {_a} profile (trapezoid, "
                                            "scurve)", **_POS)
for _a in AXES:
    _REFERENCE_SPECS[f"a_max_{_a}"] = _real(f"{_UNIT[_a]}/s²", f"acceleration limit of the {_a} profile "
                                            "(trapezoid, scurve)", **_POS)
for _a in AXES:
    _REFERENCE_SPECS[f"j_max_{_a}"] = _real(f"{_UNIT[_a]}/s³", f"jerk limit of the {_a} profile (scurve)", **_POS)
_REFERENCE_SPECS["duration"] = _real("s", "duration of a minimum_jerk move", **_POS)
_REFERENCE_SPECS["table"] = _Spec("str", "", "CSV file of a 'table' profile: header t and axis names (r, theta, "
                                  "phi), one row per time (s, strictly increasing); relative to the working folder")
_REFERENCE_SPECS["table_interpolation"] = _Spec(
    "choice", "", "interpolation of a table profile: 'linear', 'pchip' (monotone cubic, C¹) or 'cubic' (spline with "
    "zero end velocities, C²)", choices=("linear", "pchip", "cubic"))
del _a


@dataclass(frozen=True)
class Reference:
    """References of the rigid axes (TOML table ``[reference]``).

    Parameters
    ----------
    r, theta, phi : float
        Goals, m and rad. Defaults 2.0, 0.5, 0.5 (the report's steps).
    profile : {"step", "trapezoid", "scurve", "minimum_jerk", "table"}
        How every axis moves from its initial value (``[initial]``) to its goal. Default "step" (the report:
        the goal from t = 0 on).
    profile_r, profile_theta, profile_phi : str
        Per-axis profile; "inherit" (default) uses ``profile``.
    start : float
        Time the move starts, s (>= 0). Default 0.
    v_max_r, v_max_theta, v_max_phi : float
        Velocity limits of trapezoid and S-curve moves, m/s and rad/s (> 0). Defaults 1.
    a_max_r, a_max_theta, a_max_phi : float
        Acceleration limits, m/s² and rad/s² (> 0). Defaults 4.
    j_max_r, j_max_theta, j_max_phi : float
        Jerk limits of S-curve moves, m/s³ and rad/s³ (> 0). Defaults 40.
    duration : float
        Duration of a minimum-jerk move, s (> 0). Default 1.
    table : str
        CSV file of a table profile (header ``t`` and the axis names). Default "" (none).
    table_interpolation : {"linear", "pchip", "cubic"}
        Default "linear".

    Notes
    -----
    The goals are checked finite here; an r outside what the model follows (solver.r_min < r <= arm.L2,
    :meth:`flexarm.parameters.RunConfig.reference_r_note`) or beyond the end stops' stroke is a run, warned of
    (``reference_outside_model``, ``reference_beyond_stroke``), θ and φ beyond one turn too (``angle_turns``).  Whether
    the arm reaches a goal is the simulation's business (see ``solver.strict_geometry``).  See
    :mod:`flexarm.references.profiles` for the profiles.
    """

    r: float = 2.0
    theta: float = 0.5
    phi: float = 0.5
    profile: str = "step"
    profile_r: str = "inherit"
    profile_theta: str = "inherit"
    profile_phi: str = "inherit"
    start: float = 0.0
    v_max_r: float = 1.0
    v_max_theta: float = 1.0
    v_max_phi: float = 1.0
    a_max_r: float = 4.0
    a_max_theta: float = 4.0
    a_max_phi: float = 4.0
    j_max_r: float = 40.0
    j_max_theta: float = 40.0
    j_max_phi: float = 40.0
    duration: float = 1.0
    table: str = ""
    table_interpolation: str = "linear"

    def __post_init__(self) -> None:
        _normalise_fields(self, _REFERENCE_SPECS, "reference")


#: Each ``[reference]`` field's default: a field at it is not "given" (unread_reference_warnings).
_DEFAULTS = {f.name: f.default for f in dataclasses.fields(Reference)}


def unread_reference_warnings(reference: Reference) -> list[RunWarning]:
    """The warnings of ``[reference]`` fields given a value (other than their default) that no axis's profile
    reads (:data:`PROFILE_FIELDS`): ``--set reference.duration=2`` with the step profile runs the step, the
    duration ignored; said as a warning of kind ``unread_reference``, not refused, since a field kept for another
    profile is legitimate (a sweep crossing ``reference.profile`` with ``reference.duration``, a file toggled
    between profiles).

    Parameters
    ----------
    reference : Reference
        The configuration's ``[reference]``.

    Returns
    -------
    list of flexarm.run_warnings.RunWarning
        One per such field, naming it, its value, the profiles that read it and the axes' profiles; the
        quantity is the field's value (SI) by its parameter's name, for a number.
    """
    from ..errors import format_value

    profiles = {a: reference.profile if getattr(reference, f"profile_{a}") == "inherit"
                else getattr(reference, f"profile_{a}") for a in AXES}
    out = []
    for name in [*(f"{k}_{a}" for k in ("v_max", "a_max", "j_max") for a in AXES), "duration", "table",
                 "table_interpolation"]:
        value = getattr(reference, name)
        if value == _DEFAULTS[name]:
            continue
        kind, _, axis = name.rpartition("_")
        if kind in ("v_max", "a_max", "j_max") and axis in profiles:
            axes: tuple[str, ...] = (axis,)
        else:
            kind, axes = name, AXES
        if any(kind in PROFILE_FIELDS[profiles[a]] for a in axes):
            continue
        readers = " or ".join(repr(p) for p, fields in PROFILE_FIELDS.items() if kind in fields)
        if len(axes) == 1:
            whose, shown = f"the {axes[0]} axis's profile is", repr(profiles[axes[0]])
        elif len({profiles[a] for a in axes}) == 1:
            whose, shown = "every axis's profile is", repr(profiles[axes[0]])
        else:
            whose, shown = "the axes' profiles are", ", ".join(f"{a} {profiles[a]!r}" for a in axes)
        quantities = {f"reference.{name}": float(value)} if isinstance(value, (int, float)) else {}
        shown_value = f"{value:g}" if isinstance(value, (int, float)) else format_value(value)
        out.append(RunWarning("unread_reference", f"reference.{name} = {shown_value} is not read: only a "
                              f"{readers} profile reads it, and {whose} {shown} (reference.profile, profile_<axis>); "
                              "the run ignores it", quantities))
    return out
