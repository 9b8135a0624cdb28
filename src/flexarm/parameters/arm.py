"""``[arm]``: geometry, masses and material of the arm."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ParameterError, format_value
from ._spec import _NONNEG, _POS, _normalise_fields, _real, _Spec

#: Relative tolerance within which a given ``arm.m2`` must equal rho·A2·L2
#: (loose enough for the report's 4-digit print 0.9366 of 0.936622).
M2_RHO_TOLERANCE = 1e-3

#: Largest EI1/EI of case 1 (model.case = 1). Under a tip load F, beam 1 (a cantilever of length L1 carrying
#: beam 2's force and moment) adds ≈ F (L1³/3 + r L1² + r² L1)/EI1 to beam 2's F r³/(3 EI) at the tip: 1.5 EI/EI1
#: of it with the report's arm at r = 1 m, 0.15 % at the limit, where case 1 is case 2 (beam 1 rigid) to that
#: accuracy. Beam 1's modes rise as √EI1: the default arm's (EI1/EI = 4.3) fastest eigenvalue is 7e3 rad/s
#: and the explicit integrator takes ~1.5 steps per radian; at the limit 9e4 rad/s (~1.1e5 steps per simulated
#: second), at EI1 = 1e12 9e7 rad/s, beyond any horizon (such a run was accepted before 2026-12-23).
MAX_EI1_RATIO = 1000.0

_ARM_SPECS: dict[str, _Spec] = {
    "m1": _real("kg", "mass of beam 1 (the rigid inner link)", **_NONNEG, label="mass m1 of beam 1"),
    "mp": _real("kg", "payload point mass at the tip of beam 2", **_NONNEG, label="payload mass mp"),
    "A2": _real("m²", "cross-section area of beam 2", **_POS, label="cross-section area A2 of beam 2"),
    "L1": _real("m", "length of beam 1", **_NONNEG, label="length L1 of beam 1"),
    "L2": _real("m", "length of beam 2 (flexible, telescoping)", **_POS, label="length L2 of beam 2"),
    "rho": _real("kg/m³", "density of beam 2", **_POS, label="density ρ of beam 2"),
    "m2": _real("kg", "mass of beam 2 (the report prints rho·A2·L2 rounded, 0.9366)",
             note=" (and = rho·A2·L2 to relative 1e-3)", **_POS, label="mass m2 of beam 2"),
    # The report gives EI in "Pa"; a flexural rigidity is N·m².
    "EI": _real("N·m²", "flexural rigidity of beam 2", **_POS, label="flexural rigidity EI of beam 2"),
    "g": _real("m/s²", "gravitational acceleration", **_NONNEG, label="gravitational acceleration g"),
    "EI1": _real("N·m²", "flexural rigidity of beam 1 (model.case = 1 only; default: beam 1 as the aluminium "
                 "sleeve of beam 2, docs/model.md)", note=f" and <= {MAX_EI1_RATIO:g} x arm.EI with model.case = 1",
                 **_POS, label="flexural rigidity EI1 of beam 1"),
    "min_overlap": _real("m", "shortest length of beam 2 that must stay inside beam 1 for the telescope to hold "
                         "(bounds the stroke of r: axes.r.stroke)", note=" and < arm.L2", **_NONNEG,
                         label="minimum overlap of beams 1 and 2"),
    "damping_ratio": _Spec("real_or_reals", "", "modal damping ratio ζ of the flexible modes (one value for every "
                           "mode, or one per mode of a direction, lowest first, the same for V and W; 0: undamped as "
                           "the report)", lo=0.0, hi=1.0, hi_open=True,
                           note=" (a list: modes.n entries; case 1: modes.n1 + modes.n)",
                           label="modal damping ratio ζ"),
}


@dataclass(frozen=True)
class ArmParameters:
    """Geometry, masses and material of the arm (TOML table ``[arm]``).

    The report's standard values are the defaults. Beam 2 is the flexible,
    telescoping link; beam 1 is rigid (case 2) or flexible (case 1). One material (``rho``) is used for the
    rigid and flexible parts of beam 2, so its mass is ``m2 = rho·A2·L2``.

    Parameters
    ----------
    m1 : float
        Mass of beam 1, kg (>= 0). Default 0.465.
    mp : float
        Payload point mass at the tip of beam 2, kg (>= 0; zero is legal).
        Default 0.07.
    A2 : float
        Cross-section area of beam 2, m² (> 0). Default 0.000173.
    L1 : float
        Length of beam 1, m (>= 0; zero is legal). Default 0.361.
    L2 : float
        Length of beam 2, m (> 0). Default 2.0.
    rho : float or None
        Density of beam 2, kg/m³ (> 0). Default 2707.0. ``None`` derives it
        as ``m2/(A2·L2)``.
    m2 : float or None
        Mass of beam 2, kg (> 0). Default 0.9366 (the report's print of
        rho·A2·L2 = 0.936622). ``None`` derives it as ``rho·A2·L2``. If both
        ``m2`` and ``rho`` are given they must agree to relative 1e-3. After
        construction ``m2`` is stored as ``rho·A2·L2`` exactly, so the model
        never sees two slightly different masses of the same beam.
    EI : float
        Flexural rigidity of beam 2, N·m² (> 0). Default 1121.9. (The report
        writes the unit as "Pa"; a flexural rigidity is N·m².)
    g : float
        Gravitational acceleration, m/s² (>= 0). Default 9.81.
    EI1 : float
        Flexural rigidity of beam 1, N·m² (> 0, and <= :data:`MAX_EI1_RATIO` · EI with case 1), used by
        case 1 (``model.case = 1``) only. Default 4806: the report gives none; beam 1
        taken as the aluminium sleeve beam 2 slides in, with the report's m1 and
        L1 (:func:`flexarm.models.case1.constants.tube_flexural_rigidity`).
    min_overlap : float
        Shortest length of beam 2 that must stay inside beam 1, m (>= 0, < L2): the stroke of r ends at
        L2 − min_overlap (``axes.r.stroke``). Default 0.1. It only bounds the stroke; the model's own
        geometry stays valid up to r = L2.
    damping_ratio : float or tuple of float
        Modal damping ratio ζ of the flexible modes (0 <= ζ < 1): one value for every mode, or one per
        mode index i = 1..n (the V and W modes i get the same ζ). Each mode of the clamped arm then decays
        with its ζ at the current r (:mod:`flexarm.elements.damping`). Default 0 (undamped, as the report).

    Raises
    ------
    ParameterError
        If a value is out of range, or ``m2`` and ``rho`` disagree.
    """

    m1: float = 0.465
    mp: float = 0.07
    A2: float = 0.000173
    L1: float = 0.361
    L2: float = 2.0
    rho: float | None = 2707.0
    m2: float | None = 0.9366
    EI: float = 1121.9
    g: float = 9.81
    EI1: float = 4806.0
    min_overlap: float = 0.1
    damping_ratio: float | tuple = 0.0

    def __post_init__(self) -> None:
        given_m2 = self.m2
        _normalise_fields(self, _ARM_SPECS, "arm", skip_none=("m2", "rho"))
        if self.m2 is None and self.rho is None:
            raise ParameterError(
                "arm.m2 and arm.rho are both missing: give at least one of them "
                "(mass of beam 2, kg; density of beam 2, kg/m³)"
            )
        area_length = self.A2 * self.L2
        if self.rho is None:
            object.__setattr__(self, "rho", self.m2 / area_length)
        elif self.m2 is not None:
            product = self.rho * area_length
            if abs(self.m2 - product) > M2_RHO_TOLERANCE * product:
                raise ParameterError(
                    f"arm.m2 = {format_value(given_m2)} is inconsistent with arm.rho·arm.A2·arm.L2 = "
                    f"{product:.6g} kg (relative tolerance 1e-3): give one of them"
                )
        object.__setattr__(self, "m2", self.rho * area_length)
        self._check_derived(given_m2)

    def _check_derived(self, given_m2) -> None:
        """The derived quantities must be usable too: m2 and rho > 0 and finite, D(r) finite."""
        for key in ("rho", "m2"):
            value = getattr(self, key)
            if not (0.0 < value < math.inf):  # (the message is made only then: a sweep makes many arms)
                shape = f"arm.A2 = {self.A2:g}, arm.L2 = {self.L2:g}"
                derived_from = (f"arm.m2/(arm.A2·arm.L2) with arm.m2 = {format_value(given_m2)}, {shape}"
                                if key == "rho" else f"arm.rho·arm.A2·arm.L2 with arm.rho = {self.rho:g}, {shape}")
                raise ParameterError(
                    f"arm.{key} = {value:g} (derived: {derived_from}) is out of range: must be > 0 and finite "
                    f"({_ARM_SPECS[key].what})"
                )
        try:
            inertia = self.pivot_inertia(self.L2)
        except OverflowError:
            inertia = math.inf
        if not inertia < math.inf or not self.mass_per_length < math.inf:
            raise ParameterError(
                f"arm: the pivot inertia D(r = L2) = m1·L1²/3 + m2·L2²/12 + m2·(L1 + L2/2)² + mp·(L1 + L2)² "
                f"overflows with arm.m1 = {self.m1:g}, arm.L1 = {self.L1:g}, arm.m2 = {self.m2:g}, "
                f"arm.L2 = {self.L2:g}, arm.mp = {self.mp:g}: these values are out of the range a simulation "
                "can use (the inertia must be finite, kg·m²)"
            )

    def damping_ratios(self, n: int) -> tuple:
        """ζ of each of the ``n`` modes per direction (a single value repeated)."""
        z = self.damping_ratio
        return tuple(z) if isinstance(z, tuple) else (float(z),) * int(n)

    @property
    def damped(self) -> bool:
        """Whether any flexible mode is damped (ζ > 0)."""
        z = self.damping_ratio
        return any(v > 0 for v in z) if isinstance(z, tuple) else z > 0

    @property
    def mass_per_length(self) -> float:
        """Mass per unit length of beam 2, ``rho·A2``, kg/m."""
        return self.rho * self.A2

    def pivot_inertia(self, r: float) -> float:
        """D(r) of eq. 42: rigid moment of inertia of the undeflected arm about the pivot, kg·m².

        m1 L1²/3 + m2 L2²/12 + m2 (L1 + r − L2/2)² + mp (L1 + r)², with r the protruding length (m).
        The leadscrew θ axis and the servo's nominal inertia α = D(r_lin) both use it.
        """
        return (
            self.m1 * self.L1**2 / 3
            + self.m2 * self.L2**2 / 12
            + self.m2 * (self.L1 + r - self.L2 / 2) ** 2
            + self.mp * (self.L1 + r) ** 2
        )

