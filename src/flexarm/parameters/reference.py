"""``[reference]``: where the rigid axes go (the goals) and how (the motion profile per axis)."""

from __future__ import annotations

from dataclasses import dataclass

from ._spec import _NONNEG, _POS, AXES, _normalise_fields, _real, _Spec

PROFILES = ("step", "trapezoid", "scurve", "minimum_jerk", "table")
_UNIT = {"r": "m", "theta": "rad", "phi": "rad"}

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
