"""``[initial]``: the initial state (the references are in :mod:`.reference`)."""

from __future__ import annotations

from dataclasses import dataclass

from ._spec import _POS, _normalise_fields, _real, _Spec
from .model import MAX_MODES
from .reference import _REFERENCE_SPECS, Reference  # noqa: F401  (kept importable from here)

_INITIAL_SPECS: dict[str, _Spec] = {
    "r": _real("m", "initial radial extension r", note=" and <= arm.L2 (above solver.r_min for the arm)", **_POS),
    "theta": _real("rad", "initial elevation θ"),
    "phi": _real("rad", "initial azimuth φ"),
    "r_dot": _real("m/s", "initial radial velocity"),
    "theta_dot": _real("rad/s", "initial elevation rate"),
    "phi_dot": _real("rad/s", "initial azimuth rate"),
    "q1": _Spec("reals", "m", "initial modal coordinates, direction V (in the plane of θ)",
                note=", empty (zeros) or modes.n entries", max_length=MAX_MODES),
    "q2": _Spec("reals", "m", "initial modal coordinates, direction W (normal to the plane of θ)",
                note=", empty (zeros) or modes.n entries", max_length=MAX_MODES),
    "q1_dot": _Spec("reals", "m/s", "initial modal velocities, direction V",
                    note=", empty (zeros) or modes.n entries", max_length=MAX_MODES),
    "q2_dot": _Spec("reals", "m/s", "initial modal velocities, direction W",
                    note=", empty (zeros) or modes.n entries", max_length=MAX_MODES),
}



@dataclass(frozen=True)
class InitialState:
    """Initial joint and modal coordinates (TOML table ``[initial]``).

    Parameters
    ----------
    r : float
        Radial extension of beam 2, m (0 < r <= arm.L2). Default 1.0.
    theta : float
        Elevation θ, rad. Default 0.
    phi : float
        Azimuth φ, rad. Default 0.
    r_dot : float
        Radial velocity, m/s. Default 0.
    theta_dot : float
        Elevation rate, rad/s. Default 0.
    phi_dot : float
        Azimuth rate, rad/s. Default 0.
    q1, q2 : sequence of float
        Modal coordinates of the transverse directions V (in the plane of θ)
        and W, m. Empty (the default) means zeros; otherwise the length must
        equal ``modes.n`` (checked by :class:`RunConfig`).
    q1_dot, q2_dot : sequence of float
        Modal velocities, m/s; empty or ``modes.n`` entries.
    """

    r: float = 1.0
    theta: float = 0.0
    phi: float = 0.0
    r_dot: float = 0.0
    theta_dot: float = 0.0
    phi_dot: float = 0.0
    q1: tuple[float, ...] = ()
    q2: tuple[float, ...] = ()
    q1_dot: tuple[float, ...] = ()
    q2_dot: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        _normalise_fields(self, _INITIAL_SPECS, "initial")

    def modal(self, name: str, n: int) -> tuple[float, ...]:
        """Modal vector ``name`` with the "empty means zeros" rule applied.

        Parameters
        ----------
        name : {"q1", "q2", "q1_dot", "q2_dot"}
            Which vector (m or m/s).
        n : int
            Number of modes per direction.

        Returns
        -------
        tuple of float
            ``n`` values, m or m/s.
        """
        value = getattr(self, name)
        return value if value else (0.0,) * n
