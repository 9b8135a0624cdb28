"""``[limits]``: actuator limits per axis and the anti-windup of every controller integrator."""

from __future__ import annotations

from dataclasses import dataclass

from ._spec import _normalise_fields, _real, _Spec

_LIMIT_SPECS: dict[str, _Spec] = {
    "F_c": _real("N", "largest |F_c| the r actuator gives (inf: unlimited)", lo=0.0, lo_open=True, allow_inf=True,
                 label="effort limit of F_c"),
    "T_c_theta": _real("N·m", "largest |T_c_theta| the θ actuator gives (inf: unlimited)", lo=0.0, lo_open=True,
                       allow_inf=True, label="effort limit of T_c_theta"),
    "T_c_phi": _real("N·m", "largest |T_c_phi| the φ actuator gives (inf: unlimited)", lo=0.0, lo_open=True,
                     allow_inf=True, label="effort limit of T_c_phi"),
    "anti_windup": _Spec("bool", "", "back-calculation anti-windup on every integrator of the controller"),
    "tracking_time": _real("s", "time constant with which anti-windup pulls a saturated integrator back ('auto': "
                           "1/ω of each servo loop; for LQR/LQG 1/(the slowest integrator pole))", lo=0.0,
                           lo_open=True, auto=True),
}


@dataclass(frozen=True)
class ActuatorLimits:
    """Actuator limits (TOML table ``[limits]``): u = clip(u, −limit, +limit) per input.

    Parameters
    ----------
    F_c : float
        N (> 0, inf allowed). Default inf (the report: no limit).
    T_c_theta, T_c_phi : float
        N·m (> 0, inf allowed). Defaults inf.
    anti_windup : bool
        Back-calculation ż_int += K_aw (sat(u) − u) on every integrator (default true; only acts when a
        limit is reached).
    tracking_time : float or None
        Anti-windup time constant T_t, s (> 0); None ("auto", default): see the spec text.
    """

    F_c: float = float("inf")
    T_c_theta: float = float("inf")
    T_c_phi: float = float("inf")
    anti_windup: bool = True
    tracking_time: float | None = None

    def __post_init__(self) -> None:
        _normalise_fields(self, _LIMIT_SPECS, "limits", skip_none=("tracking_time",))

    def u_max(self) -> tuple:
        """(F_c N, T_c_theta N·m, T_c_phi N·m)."""
        return (self.F_c, self.T_c_theta, self.T_c_phi)

    @property
    def limited(self) -> bool:
        return any(v != float("inf") for v in self.u_max())
