"""``[strain_feedback]``: strain-rate feedback added to the report's servo (controller.type = 'servo+strain')."""

from __future__ import annotations

from dataclasses import dataclass

from ._spec import _normalise_fields, _real, _Spec

_STRAIN_SPECS: dict[str, _Spec] = {
    "gain_theta": _real("N·m·s", "T_c_theta += gain_theta · ε̇_V (root strain rate, in-plane; either sign); "
                        "'auto': the smallest gain whose smallest closed-loop damping ratio along the move is within 1 % "
                        "of the best any gain reaches", auto=True, label="strain-rate gain on T_c_theta"),
    "gain_phi": _real("N·m·s", "T_c_phi += gain_phi · ε̇_W (root strain rate, out of plane); 'auto' as above",
                      auto=True, label="strain-rate gain on T_c_phi"),
}


@dataclass(frozen=True)
class StrainFeedbackSettings:
    """Gains of the strain-rate feedback (TOML table ``[strain_feedback]``), see
    :mod:`flexarm.design.strain_feedback`.

    Parameters
    ----------
    gain_theta, gain_phi : float or None
        N·m per unit strain rate (N·m·s), either sign (T_c += gain · ε̇); None ("auto", default) chooses each
        (sign and size) to maximise the smallest damping ratio of the closed-loop flexible modes of that plane
        at the goal configuration.
    """

    gain_theta: float | None = None
    gain_phi: float | None = None

    def __post_init__(self) -> None:
        _normalise_fields(self, _STRAIN_SPECS, "strain_feedback", skip_none=("gain_theta", "gain_phi"))
