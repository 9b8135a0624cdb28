"""``[two_mass]``: the two-degree-of-freedom model of the report's Figure 19."""

from __future__ import annotations

from dataclasses import dataclass

from ._spec import _NONNEG, _POS, _normalise_fields, _real, _Spec
from .servo import _ZETA_NOTE

# The two-mass model of the report's Figure 19 (plant = "two-mass"): the report gives no numbers for it.
_TWO_MASS_SPECS: dict[str, _Spec] = {
    "m_rigid": _real("kg", "two-mass model: mass m1 of the rigid-body coordinate x1 (carries the control force F1)",
                     **_POS, label="two-mass: rigid mass m1"),
    "m_flexible": _real("kg", "two-mass model: mass m2 of the flexible coordinate x2 (F2 = 0)", **_POS,
                        label="two-mass: flexible mass m2"),
    "stiffness": _real("N/m", "two-mass model: stiffness k of the spring between x1 and x2 "
                       "(ω_n1² = k/m1, ω_n2² = k/m2)", **_POS, label="two-mass: spring stiffness k"),
    "damping": _real("N·s/m", "two-mass model: viscous damping between x1 and x2 (0: undamped, as the report)",
                     **_NONNEG, label="two-mass: damping between x1 and x2"),
    "x1": _real("m", "two-mass model: initial x1"),
    "x2": _real("m", "two-mass model: initial x2"),
    "x1_dot": _real("m/s", "two-mass model: initial rate of x1"),
    "x2_dot": _real("m/s", "two-mass model: initial rate of x2"),
    "reference_x1": _real("m", "two-mass model: step reference of the servo on x1"),
    "omega": _real("rad/s", "two-mass model: servo natural frequency on x1", **_POS,
                   label="two-mass: servo natural frequency ω", frequency=True),
    "zeta": _real("", "two-mass model: servo damping ratio on x1", lo=0.0, note=_ZETA_NOTE,
                  label="two-mass: servo damping ratio ζ"),
    "ki": _real("N/(m·s)", "two-mass model: integral gain on x1 (used if gain_rule = 'given')", **_NONNEG,
                label="two-mass: integral gain ki"),
    "gain_rule": _Spec("choice", "", "two-mass model: integral gain 'breakaway' (root-locus breakaway point of the "
                       "rigid-body design, mass m1 + m2) or 'given' (two_mass.ki)", choices=("breakaway", "given")),
}


@dataclass(frozen=True)
class TwoMassParameters:
    """The two-degree-of-freedom model of the report's Figure 19 (TOML table ``[two_mass]``).

    Used only when ``plant = "two-mass"``; see :mod:`flexarm.models.two_mass`.  The report prints its equations,
    ẍ1 + ω_n1²(x1 − x2) = F1/m1 and ẍ2 + ω_n2²(x2 − x1) = F2/m2 (F2 = 0), but no numbers; the defaults are
    flexarm's choice: m1 = 1 kg, m2 = 0.25 kg, k = 80 N/m give the free system's flexible frequency
    √(k (1/m1 + 1/m2)) = 20 rad/s, 2.5 times the φ servo's 8 rad/s (the servo defaults).

    Parameters
    ----------
    m_rigid, m_flexible : float
        Masses m1 (rigid-body coordinate x1) and m2 (flexible coordinate x2), kg (> 0).
        Defaults 1.0 and 0.25.
    stiffness : float
        Spring stiffness k between the masses, N/m (> 0). Default 80.
    damping : float
        Viscous damping between the masses, N·s/m (>= 0). Default 0 (the report's model is undamped).
    x1, x2, x1_dot, x2_dot : float
        Initial state, m and m/s. Defaults x2 = 0.01 m, the others 0 (the report's test: an initial
        condition on x2 with x1 = 0).
    reference_x1 : float
        Servo reference of x1, m. Default 0 (the servo brings x1 back).
    omega, zeta : float
        Servo natural frequency (rad/s, > 0) and damping ratio (>= 0) on x1. Defaults 8 and 1 (the φ servo).
    ki : float
        Integral gain, N/(m·s) (>= 0), used when ``gain_rule = "given"``. Default 0.
    gain_rule : {"breakaway", "given"}
        ``"breakaway"``: the root-locus breakaway gain of the rigid-body design (mass m1 + m2), the report's
        rule. Default "breakaway".
    """

    m_rigid: float = 1.0
    m_flexible: float = 0.25
    stiffness: float = 80.0
    damping: float = 0.0
    x1: float = 0.0
    x2: float = 0.01
    x1_dot: float = 0.0
    x2_dot: float = 0.0
    reference_x1: float = 0.0
    omega: float = 8.0
    zeta: float = 1.0
    ki: float = 0.0
    gain_rule: str = "breakaway"

    def __post_init__(self) -> None:
        _normalise_fields(self, _TWO_MASS_SPECS, "two_mass")

