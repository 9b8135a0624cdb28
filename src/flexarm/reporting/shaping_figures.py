"""Figures of input shaping: the sensitivity curve (residual vibration against frequency error)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..labels import frequency_text
from ..references.shaping import SHAPER_TYPES, design_shaper, insensitivity_width, residual_vibration
from ..presentation.figures import plt, save_figure

__all__ = ["sensitivity_figure", "sensitivity_table"]


def sensitivity_table(omega: float, zeta: float = 0.0, v_tol: float = 0.05, level: float = 0.05) -> list[dict]:
    """Per shaper type: duration (s) and the width of the band of ω/ω_design where V ≤ ``level``."""
    rows = []
    for kind in SHAPER_TYPES:
        s = design_shaper(kind, [(omega, zeta)], v_tol)
        rows.append({"type": kind, "impulses": int(s.times.size), "duration_s": s.duration,
                     "width_at_5_percent": insensitivity_width(s, omega, zeta, level)})
    return rows


def sensitivity_figure(path, omega: float, zeta: float = 0.0, chosen: str | None = None, v_tol: float = 0.05,
                       title: str = "") -> Path:
    """V(ω)/V_unshaped against ω/ω_design for every shaper type designed for (ω rad/s, ζ); ``chosen`` bold."""
    ratios = np.linspace(0.3, 1.7, 701)
    fig, ax = plt.subplots(figsize=(7.5, 4.4))
    for kind in SHAPER_TYPES:
        s = design_shaper(kind, [(omega, zeta)], v_tol)
        v = residual_vibration(s, ratios * omega, zeta)
        ax.plot(ratios, 100 * v, lw=2.6 if kind == chosen else 1.2,
                label=f"{kind.upper()} ({s.times.size} impulses, {1e3 * s.duration:.0f} ms)")
    ax.axhline(5.0, color="0.5", ls=":", lw=1)
    ax.set_xlabel(r"actual / design frequency $\omega/\omega_d$")
    ax.set_ylabel("residual vibration [% of unshaped]")
    ax.set_ylim(0, 105)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title or f"Shaper sensitivity, design mode {frequency_text(omega)}, "
                          f"ζ = {zeta:.3g}", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)
