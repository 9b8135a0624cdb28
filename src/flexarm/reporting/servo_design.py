"""The servo design's figures and report sections: the root loci of Figures 37–39 and the tables of the report's
Section 3 (Table 2, Table 3, K_s), from :func:`flexarm.analysis.servo_design.servo_design`."""

from __future__ import annotations

import math
from pathlib import Path

from ..analysis.servo_design import AXIS_SYMBOLS, KI_UNITS, ROOT_LOCUS_FIGURES, TIME_CONSTANTS_TO_SETTLE, servo_design
from ..controllers.integral_state_feedback import AXES
from ..fileio import written_together
from ..labels import frequency_text, hz
from ..presentation.section import Section

__all__ = ["root_locus_figures", "root_locus_files", "servo_design_section", "design_section"]


# ---------------------------------------------------------------------------------------------- figures
def _tail(config, suffix: str | None) -> str:
    suffix = ("" if config.name == "base" else config.name) if suffix is None else suffix
    return f"_{suffix}" if suffix else ""


def _root_locus_name(axis: str, tail: str) -> str:
    return f"fig{ROOT_LOCUS_FIGURES[axis]}_root_locus_{axis}{tail}.png"


def root_locus_files(config, suffix: str | None = None) -> list[str]:
    """The file names :func:`root_locus_figures` writes for ``config`` (one per servo axis).

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        The configuration whose servo is designed.
    suffix : str, optional
        As for :func:`root_locus_figures`.

    Returns
    -------
    list of str
        ``fig37_root_locus_r.png`` … with the suffix.
    """
    return [_root_locus_name(axis, _tail(config, suffix)) for axis in AXES]


def root_locus_figures(config, out_dir, suffix: str | None = None) -> list[Path]:
    """Figures 37–39: root locus of each axis's integral gain, breakaway and chosen gains marked.

    Files ``fig37_root_locus_r.png``, ``fig38_root_locus_theta.png``, ``fig39_root_locus_phi.png`` (with
    ``_<suffix>`` before ``.png``; default suffix: none for the "base" configuration, else its name).
    Returns the paths written.
    """
    from .design_figures import plot_root_locus

    design = servo_design(config)
    tail = _tail(config, suffix)
    out_dir = Path(out_dir)
    paths = []
    with written_together(out_dir):  # the three land as one set (a Ctrl-C between two: the earlier three)
        for axis, ax_design in design.axes.items():
            number = ROOT_LOCUS_FIGURES[axis]
            path = out_dir / _root_locus_name(axis, tail)
            title = f"Figure {number}. Root locus for {AXIS_SYMBOLS[axis]}" + (f" ({config.name})" if tail else "")
            paths.append(plot_root_locus(ax_design, path, title))
    return paths


# ---------------------------------------------------------------------------------------------- report
def _g(x: float, digits: int = 4) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}g}"


def _poly(m: float, z: float, w: float) -> str:
    return f"s² + {2 * z * w:.4g} s + {w**2:.4g}"


def servo_design_section(config, out_dir, figures: bool = True) -> "Section":
    from ..presentation.section import Figure, Section, Table

    d = servo_design(config)
    ax = d.axes
    label = config.name
    sec = Section(title=f"Servo design: {label} ({config.description})" if config.description else
                  f"Servo design: {label}")
    sec.paragraphs.append(
        f"Linearized at (r, θ, φ) = ({d.linearization_point[0]:g} m, 0, 0) with the leadscrews moving, every axis of "
        f"flexarm's rigid plant is a double integrator 1/(m s²): m = {ax['r'].inertia:.6g} kg for r "
        f"(m2 + mp) and α = {ax['theta'].inertia:.6g} kg·m² for θ and φ (D(r) of eq. 42). "
        "K_s is computed as B⁺(A − A_d) (Appendix IV); the integral gain at each root locus's breakaway "
        "point is found numerically from dK/ds = 0 on the locus."
    )
    rows = []
    for a in AXES:
        x = ax[a]
        rows.append([AXIS_SYMBOLS[a], _g(x.settling_time_rule, 3), _g(x.zeta, 3), str(TIME_CONSTANTS_TO_SETTLE),
                     _g(x.omega_n, 4), _g(hz(x.omega_n), 4), _g(x.time_constant, 3), _g(x.settling_time_inner, 3),
                     _g(x.settling_time_loop, 3)])
    sec.tables.append(Table(
        caption="Desired system parameters (Table 2), with the exact 2 % settling times of the inner loop "
                "(state feedback only) and of the whole loop with the integral gain in use",
        header=["axis", "settling time, rule Nτ [s]", "damping ratio ζ [–]", "number of time constants N [–]",
                "ω_n [rad/s]", "f_n = ω_n/2π [Hz]", "time constant τ = 1/(ζω_n) [s]", "exact 2 % settling, inner loop [s]",
                "exact 2 % settling, with K^I [s]"],
        rows=rows, number="2" if label == "base" else ""))
    ks_rows = []
    states = ["r [u/m]", "θ [u/rad]", "φ [u/rad]", "ṙ [u·s/m]", "θ̇ [u·s/rad]", "φ̇ [u·s/rad]"]
    for k, a in enumerate(AXES):
        ks_rows.append([["F_c [N]", "T_cθ [N·m]", "T_cφ [N·m]"][k]] + [_g(v, 6) if v else "0" for v in d.K_s[k]])
    sec.tables.append(Table(caption="State-feedback gain matrix K_s of eq. 46 (u = −K_s y, u the input of the row; units N/m, N·s/m "
                                    "for r, N·m/rad, N·m·s/rad for θ and φ)",
                            header=["input"] + states, rows=ks_rows))
    tf_rows = []
    for a in AXES:
        x = ax[a]
        tf_rows.append([AXIS_SYMBOLS[a], f"1 / ({x.inertia:.6g} ({_poly(x.inertia, x.zeta, x.omega_n)}))",
                        f"K^I / ({x.inertia:.6g} s ({_poly(x.inertia, x.zeta, x.omega_n)}))"])
    sec.tables.append(Table(caption="Transfer functions for drawing the root locus (Table 3): inner loop "
                                    "(reference force/torque → position) and open loop of the integral gain",
                            header=["axis", "closed-loop TF of the inner loop G(s)", "open-loop TF G'(s)"],
                            rows=tf_rows, number="3" if label == "base" else ""))
    kb_rows = []
    for a in AXES:
        x = ax[a]
        rel = (x.ki_report - x.breakaway_gain) / x.breakaway_gain if x.breakaway_gain else math.nan
        kb_rows.append([AXIS_SYMBOLS[a], KI_UNITS[a], _g(x.breakaway_point, 6), _g(x.breakaway_gain, 6),
                        _g(x.breakaway_gain_closed_form, 6), _g(x.ki_report, 6), f"{100 * rel:+.2f}"])
    sec.tables.append(Table(caption="Integral gain at the breakaway point of each root locus, computed, beside "
                                    "the report's chosen K^I",
                            header=["axis", "unit of K^I", "breakaway point s_b [1/s]", "K^I at breakaway (locus) [unit of K^I]",
                                    "K^I at breakaway (closed form) [unit of K^I]", "K^I of the report [unit of K^I]",
                                    "report − breakaway [%]"],
                            rows=kb_rows))
    for path, a in zip(root_locus_figures(config, out_dir) if figures else [], AXES):
        number = str(ROOT_LOCUS_FIGURES[a]) + ("" if label == "base" else f" ({label})")
        sec.figures.append(Figure(path=path, number=number,
                                  caption=f"Root locus of the integral gain for {AXIS_SYMBOLS[a]} ({label} servo, "
                                          f"ω_n = {frequency_text(ax[a].omega_n)}): breakaway and the report's K^I marked"))
    return sec


def design_section(config=None, out_dir=".") -> "Section":
    """Report section: Tables 2 and 3, K_s, breakaway versus printed K^I, Figures 37–39.

    Parameters
    ----------
    config : RunConfig or sequence of RunConfig, optional
        One subsection per configuration; default the report's base and fast servos (scenarios "base"
        and "fast").
    out_dir : path-like
        Where the root-locus figures are written.
    """
    from ..presentation.section import Section

    if config is None:
        from ..scenarios import load_scenario

        configs = [load_scenario("base"), load_scenario("fast")]
    elif isinstance(config, (list, tuple)):
        configs = list(config)
    else:
        configs = [config]
    sec = Section(title="Servo design (Section 3, Appendix IV, Tables 2–3, Figures 37–39)")
    sec.paragraphs.append(
        "Every number here is computed from the arm's parameters and the servo's ζ and ω_n; the report's "
        "integral gains are shown only for comparison. Table 2's settling times follow the report's rule of "
        "four time constants τ = 1/(ζω_n) (the 2 % band of an exponential envelope); for the critically "
        "damped loops of the report (ζ = 1) the exact 2 % settling time of the inner loop is 5.83/ω_n, "
        "longer than 4/ω_n (see docs/errata.md)."
    )
    sec.subsections = [servo_design_section(c, out_dir) for c in configs]
    return sec
