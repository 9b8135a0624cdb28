"""``[servo]``: the report's integral-plus-state-feedback servo, per joint."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..errors import ParameterError
from ._spec import _AXIS_KI_UNIT, _NONNEG, _POS, AXES, _normalise_fields, _real, _Spec

#: A servo damping ratio ζ has no upper limit: the PD loop s² + 2ζω s + ω² has its poles at −ω(ζ ± √(ζ² − 1)),
#: so a large ζ makes a slow rate loop with a fast pole near 2ζω, which the run integrates (an explicit method takes
#: steps of about 6/(2ζω)); a loop too stiff for the explicit method within a million steps stops at t = 0 as
#: ``stiff`` with that reason (:meth:`flexarm.integration.HybridIntegration.stop_if_stiff`; ζ = 1e6 put the
#: fastest eigenvalue at 1e8 rad/s).
_ZETA_NOTE = (" (no upper limit: a large ζ puts a fast pole near 2ζω, and a loop too stiff for the explicit method "
              "within a million steps stops at t = 0 as 'stiff'; solver.method = 'Radau' integrates it)")

_SERVO_SPECS: dict[str, _Spec] = {}
for _a in AXES:
    _SERVO_SPECS[f"omega_{_a}"] = _real("rad/s", f"servo natural frequency, {_a} axis", **_POS,
                                         frequency=True)
for _a in AXES:
    _SERVO_SPECS[f"zeta_{_a}"] = _real("", f"servo damping ratio, {_a} axis", lo=0.0, note=_ZETA_NOTE)
for _a in AXES:
    _SERVO_SPECS[f"ki_{_a}"] = _real(_AXIS_KI_UNIT[_a], f"integral gain, {_a} axis (ignored if ki_rule = 'breakaway')",
                                  **_NONNEG)
_SERVO_SPECS["ki_rule"] = _Spec(
    "choice", "", "where the integral gains come from ('given': ki_*; 'breakaway': root-locus breakaway point)",
    choices=("given", "breakaway"),
)
_SERVO_SPECS["linearization_r"] = _real("m", "r at which the nominal inertia α of the servo design is evaluated", **_POS)
for _a in AXES:
    _SERVO_SPECS[f"proportional_on_{_a}"] = _Spec(
        "choice", "", f"proportional feedback of the {_a} axis on (x − reference) ('error') "
        "or on (x − linearization point) ('state')", choices=("error", "state"),
    )
for _a in AXES:
    _SERVO_SPECS[f"rate_on_{_a}"] = _Spec(
        "choice", "", f"rate feedback of the {_a} axis on its rate ẋ ('state', the report's) or on ẋ − the "
        "reference's rate ('error': tracking a moving reference, e.g. a planned motion)", choices=("state", "error"),
    )
del _a


@dataclass(frozen=True)
class ServoParameters:
    """Integral-plus-state-feedback servo of each joint (TOML table ``[servo]``).

    Parameters
    ----------
    omega_r, omega_theta, omega_phi : float
        Servo natural frequencies, rad/s (> 0). Defaults 4, 4, 8.
    zeta_r, zeta_theta, zeta_phi : float
        Damping ratios (ζ >= 0; a large ζ makes a stiff loop, see ``_ZETA_NOTE``). Defaults 1.
    ki_r : float
        Integral gain of the r axis, N/(m·s) (>= 0). Default 8.8.
    ki_theta, ki_phi : float
        Integral gains of θ and φ, N·m/(rad·s) (>= 0). Defaults 5.8, 44.2.
    ki_rule : {"given", "breakaway"}
        ``"given"`` uses ``ki_*``; ``"breakaway"`` lets the controller compute
        them from the root-locus breakaway point (``ki_*`` then ignored).
    linearization_r : float
        Radial extension at which the nominal inertia α of the servo design is
        evaluated, m (> 0). Default 1.0.
    proportional_on_r, proportional_on_theta, proportional_on_phi : {"error", "state"}
        ``"error"``: proportional feedback on (x − reference), as the report's
        listing does for r; ``"state"``: on (x − linearization point), as the
        listing does for θ and φ. Defaults "error", "state", "state".
    rate_on_r, rate_on_theta, rate_on_phi : {"state", "error"}
        ``"state"``: rate feedback −k_d ẋ (the report's, eq. 46); ``"error"``: −k_d (ẋ − ẋ_ref), which
        leaves a reference followed exactly unopposed (a planned motion with its feed-forward efforts).
        Defaults "state".
    """

    omega_r: float = 4.0
    omega_theta: float = 4.0
    omega_phi: float = 8.0
    zeta_r: float = 1.0
    zeta_theta: float = 1.0
    zeta_phi: float = 1.0
    ki_r: float = 8.8
    ki_theta: float = 5.8
    ki_phi: float = 44.2
    ki_rule: str = "given"
    linearization_r: float = 1.0
    proportional_on_r: str = "error"
    proportional_on_theta: str = "state"
    proportional_on_phi: str = "state"
    rate_on_r: str = "state"
    rate_on_theta: str = "state"
    rate_on_phi: str = "state"

    def __post_init__(self) -> None:
        _normalise_fields(self, _SERVO_SPECS, "servo")

    def for_axis(self, axis: str) -> dict[str, Any]:
        """Servo settings of one axis.

        Parameters
        ----------
        axis : {"r", "theta", "phi"}
            Joint name.

        Returns
        -------
        dict
            ``omega`` (rad/s), ``zeta``, ``ki`` (N/(m·s) or N·m/(rad·s)) and
            ``proportional_on`` and ``rate_on``.
        """
        if axis not in AXES:
            raise ParameterError(f"unknown axis {axis!r}: must be one of {', '.join(AXES)}")
        return {
            "omega": getattr(self, f"omega_{axis}"),
            "zeta": getattr(self, f"zeta_{axis}"),
            "ki": getattr(self, f"ki_{axis}"),
            "proportional_on": getattr(self, f"proportional_on_{axis}"),
            "rate_on": getattr(self, f"rate_on_{axis}"),
        }

