"""``[design]``: the arm the controllers are designed on, where it differs from the simulated arm.

Every model-based design (servo gains, shaper frequencies, strain-feedback gains, LQR/LQG) uses the arm of
``[arm]`` with these values replaced; "auto" (the default) keeps the simulated arm's value.  So a run can ask
how a controller designed on the nominal arm does on a heavier payload or a softer beam
(``flexarm compare --perturb`` sets them).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ._spec import _NONNEG, _POS, _normalise_fields, _real, _Spec

_DESIGN_SPECS: dict[str, _Spec] = {
    "arm_m1": _real("kg", "mass of beam 1 in the design model ('auto': arm.m1)", **_NONNEG, auto=True),
    "arm_mp": _real("kg", "payload mass in the design model ('auto': arm.mp)", **_NONNEG, auto=True),
    "arm_rho": _real("kg/m³", "density of beam 2 in the design model ('auto': arm.rho)", **_POS, auto=True),
    "arm_EI": _real("N·m²", "flexural rigidity in the design model ('auto': arm.EI)", **_POS, auto=True),
    "arm_g": _real("m/s²", "gravity in the design model ('auto': arm.g)", **_NONNEG, auto=True),
}


@dataclass(frozen=True)
class DesignModel:
    """Design-model values that differ from the simulated arm (TOML table ``[design]``).

    Parameters
    ----------
    arm_m1, arm_mp, arm_rho, arm_EI, arm_g : float or None
        The design model's arm.m1 (kg), arm.mp (kg), arm.rho (kg/m³), arm.EI (N·m²), arm.g (m/s²); None
        ("auto", default) = the simulated arm's value.
    """

    arm_m1: float | None = None
    arm_mp: float | None = None
    arm_rho: float | None = None
    arm_EI: float | None = None
    arm_g: float | None = None

    def __post_init__(self) -> None:
        _normalise_fields(self, _DESIGN_SPECS, "design", skip_none=tuple(_DESIGN_SPECS))

    def given(self) -> dict:
        """The values that replace the arm's (arm field name -> value)."""
        return {k[len("arm_"):]: getattr(self, k) for k in _DESIGN_SPECS if getattr(self, k) is not None}

    def arm(self, arm):
        """The design arm: ``arm`` with the given values (beam mass m2 = rho·A2·L2 follows a new rho)."""
        given = self.given()
        if not given:
            return arm
        if "rho" in given:
            given["m2"] = None
        return dataclasses.replace(arm, **given)
