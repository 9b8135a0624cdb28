"""``[reference]``: where the rigid axes go (the goals) and how (the motion profile per axis)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from ._spec import _NONNEG, _POS, AXES, _normalise_fields, _real, _Spec

PROFILES = ("step", "trapezoid", "scurve", "minimum_jerk", "table")
_UNIT = {"r": "m", "theta": "rad", "phi": "rad"}
#: The fields of ``[reference]`` each profile reads, besides the goals and ``start`` (per axis for the limits).
PROFILE_FIELDS = {"step": (), "trapezoid": ("v_max", "a_max"), "scurve": ("v_max", "a_max", "j_max"),
                  "minimum_jerk": ("duration",), "table": ("table", "table_interpolation")}

_REFERENCE_SPECS: dict[str, _Spec] = {
    "r": _real("m", "step reference for r (the goal of any profile)"),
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
    Only finiteness of the goals is checked: whether the arm can reach them is the simulation's business
    (see ``solver.strict_geometry``).  See :mod:`flexarm.references.profiles` for the profiles.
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


def check_given_reference_fields(reference: Reference, given) -> None:
    """Refuse a ``[reference]`` field the user set (``given``: the names set by ``--set`` or a sweep's point, e.g.
    ``duration``, ``v_max_r``) that no axis's profile reads (:data:`PROFILE_FIELDS`): ``--set
    reference.duration=2`` with the step profile ran the step, the duration ignored without a word.

    Parameters
    ----------
    reference : Reference
        The configuration's ``[reference]``, the overrides applied.
    given : iterable of str
        The fields of ``[reference]`` the overrides set.

    Raises
    ------
    flexarm.errors.ParameterError
        Naming the field, its value, the profiles that read it and the axes' profiles.
    """
    from ..errors import ParameterError, format_value

    profiles = {a: reference.profile if getattr(reference, f"profile_{a}") == "inherit"
                else getattr(reference, f"profile_{a}") for a in AXES}
    for name in given:
        kind, _, axis = str(name).rpartition("_")
        axes: tuple[str, ...]
        if kind in ("v_max", "a_max", "j_max") and axis in profiles:
            axes = (axis,)
        elif name in ("duration", "table", "table_interpolation"):
            kind, axes = str(name), AXES
        else:
            continue
        if any(kind in PROFILE_FIELDS[profiles[a]] for a in axes):
            continue
        readers = " or ".join(repr(p) for p, fields in PROFILE_FIELDS.items() if kind in fields)
        if len(axes) == 1:
            whose, shown = f"the {axes[0]} axis's profile is", repr(profiles[axes[0]])
        elif len({profiles[a] for a in axes}) == 1:
            whose, shown = "every axis's profile is", repr(profiles[axes[0]])
        else:
            whose, shown = "the axes' profiles are", ", ".join(f"{a} {profiles[a]!r}" for a in axes)
        value = given[name] if isinstance(given, Mapping) else getattr(reference, str(name))
        raise ParameterError(f"reference.{name} = {format_value(value)} does nothing here: "
                             f"only a {readers} profile reads it, and {whose} {shown} (reference.profile, "
                             "profile_<axis>); set the profile too, or leave it out")
