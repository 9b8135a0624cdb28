"""``[report]``: how a run's figures relate to the report's (changes no number)."""

from __future__ import annotations

from dataclasses import dataclass

from ._spec import _normalise_fields, _Spec

#: Coordinates a scenario may map to a figure number of the report.
REPORT_FIGURE_COORDINATES: tuple[str, ...] = ("r", "theta", "phi", "q11", "q12", "q21", "q22", "x1", "x2")
#: Longest figure caption (characters).
CAPTION_LENGTH = 200
_REPORT_SPECS: dict[str, _Spec] = {
    "caption": _Spec("str", "", "text after the coordinate in each figure title (default: the run name)",
                     max_length=CAPTION_LENGTH),
    **{
        f"fig_{c}": _Spec("int", "", f"report figure number that the {c} plot reproduces (0: none)", lo=0.0)
        for c in REPORT_FIGURE_COORDINATES
    },
}



@dataclass(frozen=True)
class ReportSettings:
    """How a run's figures relate to the report's (TOML table ``[report]``); changes no number.

    Parameters
    ----------
    caption : str
        Text after the coordinate in each figure title; default "" (the run name).
    fig_r, fig_theta, fig_phi, fig_q11, fig_q12, fig_q21, fig_q22, fig_x1, fig_x2 : int
        Number of the report figure that the plot of that coordinate reproduces; 0 (default) for none.
        Numbered figures are written as ``figNN_<coordinate>.png``.
    """

    caption: str = ""
    fig_r: int = 0
    fig_theta: int = 0
    fig_phi: int = 0
    fig_q11: int = 0
    fig_q12: int = 0
    fig_q21: int = 0
    fig_q22: int = 0
    fig_x1: int = 0
    fig_x2: int = 0

    def __post_init__(self) -> None:
        _normalise_fields(self, _REPORT_SPECS, "report")

    @property
    def figures(self) -> dict[str, int]:
        """Coordinate -> report figure number, for the numbered ones."""
        numbers = {c: getattr(self, f"fig_{c}") for c in REPORT_FIGURE_COORDINATES}
        return {c: int(k) for c, k in numbers.items() if k}

