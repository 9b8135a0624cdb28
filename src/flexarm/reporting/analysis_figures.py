"""Figures of the linear analyses: flexible frequencies against r with the servo bandwidths, mode shapes,
and the closed-loop stability map with its boundary and the report's runs marked."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import labels
from ..fileio import written_together
from ..parameters import parameter_text, parameter_unit
from ..presentation.figures import plt, save_figure

_SERVO_STYLES = {"r": ("k", ":"), "theta": ("0.45", "--"), "phi": ("tab:purple", "-.")}


def frequency_figure(sweep: dict, servo_omega: dict, path, title: str = "") -> Path:
    """Flexible natural frequencies against r (m), one line per mode (V, in the plane of θ: wide translucent
    solid line; W, normal to it: dashed with markers, so that coinciding V and W curves both show), servo
    frequencies as horizontal lines; rad/s on the left axis, Hz on the right.

    Parameters
    ----------
    sweep : dict
        From :func:`flexarm.analysis.modal.frequency_sweep`.
    servo_omega : dict
        Axis name -> servo natural frequency ω (rad/s).
    """
    fig, ax = plt.subplots(figsize=(6.8, 4.4))
    r = np.asarray(sweep["r"])
    for c, curve in enumerate(sweep["curves"]):
        f = np.asarray(curve["frequencies_rad_s"])
        dirs = curve["directions"][0]
        # (with its unit: 'arm.mp = 0.5' said no kg)
        label_value = "" if curve["parameter"] is None else f"{analysis_parameter_text(curve['parameter'], curve['value'])}: "
        seen = set()
        for k in range(f.shape[1]):
            d = dirs[k]
            style = (dict(ls="-", lw=3.2, alpha=0.45) if d == "V" else
                     dict(ls="--", lw=1.1, marker="o", ms=3, markevery=max(1, len(r) // 8)))
            ax.plot(r, f[:, k], color=f"C{c}", label=f"{label_value}{d} modes" if d not in seen else None, **style)
            seen.add(d)
    for axis, w in servo_omega.items():
        color, ls = _SERVO_STYLES.get(axis, ("k", ":"))
        ax.axhline(w, color=color, ls=ls, lw=1.0,
                   label=f"servo ω_{labels.text_symbol(axis)} = {labels.frequency_text(w)}")
    ax.set_yscale("log")
    ax.set_xlabel("protruding length $r$ [m]")
    ax.set_ylabel(r"natural frequency $\omega$ [rad/s]")
    hz = ax.secondary_yaxis("right", functions=(labels.hz, lambda f: 2 * np.pi * f))
    hz.set_ylabel("$f = \\omega / 2\\pi$ [Hz]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(title or "flexible frequencies against r", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, Path(path))


def mode_shape_figure(modal, path, title: str = "", count: int = 4) -> Path:
    """The first ``count`` mode shapes of a :class:`~flexarm.analysis.modal.ModalAnalysis` (solid: V(ξ), in the
    plane of θ; dashed: W(ξ)); case 1's shapes run along the whole arm (``modal.shape_axis``)."""
    x, axis_label = getattr(modal, "shape_axis", ("ξ", "ξ = y / r [–]"))
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for k in range(min(count, len(modal.frequencies))):
        d = modal.directions[k]
        lbl = f"mode {k + 1}, {labels.frequency_text(modal.frequencies[k])}"
        if "V" in d:
            ax.plot(modal.xi, modal.V_shapes[k], color=f"C{k}", lw=1.4, label=f"V({x}), {lbl}")
        if "W" in d:
            ax.plot(modal.xi, modal.W_shapes[k], color=f"C{k}", lw=1.1, ls="--", label=f"W({x}), {lbl}")
    ax.set_xlabel(axis_label)
    ax.set_ylabel("deflection, normalized [–]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    c = modal.configuration
    ax.set_title(title or f"mode shapes at r = {c['r']:g} m, θ = {c['theta']:g} rad, φ̇ = {c['phi_dot']:g} rad/s", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, Path(path))


#: The analyses' parameter that is no configuration key: every servo natural frequency times it (a factor).
SERVO_SCALE = "servo_scale"


def _unit(name: str) -> str:
    """The unit of an analysis parameter as an axis shows it (the parameter table's; ``–`` dimensionless)."""
    return "–" if name == SERVO_SCALE else labels.display_unit(parameter_unit(name))


def analysis_parameter_text(name: str, value: float) -> str:
    """``arm.mp = 0.5 kg``: a value of a parameter the analyses vary (:data:`SERVO_SCALE` or a configuration key).

    Parameters
    ----------
    name : str
        ``"servo_scale"`` or the parameter's dotted name.
    value : float
        Its value, SI units (the scale: a factor).

    Returns
    -------
    str
        ``name = value unit`` (:func:`flexarm.parameters.parameter_text`, 6 significant digits); the scale and a
        dimensionless parameter without a unit.
    """
    return f"{name} = {value:g}" if name == SERVO_SCALE else parameter_text(name, value)


def _axis_label(name: str) -> str:
    special = {SERVO_SCALE: "servo frequency scale [–] (× ω_r, ω_θ, ω_φ; K^I × scale³)",
               "arm.EI": f"flexural rigidity EI [{_unit('arm.EI')}]", "arm.mp": f"payload m_p [{_unit('arm.mp')}]"}
    return special.get(name, f"{name} [{_unit(name)}]")  # ('servo.omega_phi' alone said no rad/s)


#: Grid values beyond which a log axis gets decade ticks of flexarm's (:func:`_log_axis`): Matplotlib's own
#: locator thins hundreds of decades to a few with a stride that runs past a double's largest power of ten (a
#: grid up to EI = 1e300 put a tick at 1e340 = inf, and its formatter's OverflowError was the command's traceback).
_EXTREME_DECADE = 250


def _log_axis(axis, values) -> None:
    """Put ``axis`` (a Matplotlib x or y axis) on a log scale for the grid ``values``; a grid reaching beyond
    10^±250 gets at most nine decade ticks within a double's range (any other grid keeps Matplotlib's ticks)."""
    x = axis is axis.axes.xaxis
    set_scale, set_limits = (axis.axes.set_xscale, axis.axes.set_xlim) if x else (axis.axes.set_yscale,
                                                                                  axis.axes.set_ylim)
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    if v.size == 0 or (np.log10(v.max()) < _EXTREME_DECADE and np.log10(v.min()) > -_EXTREME_DECADE):
        set_scale("log")
        return
    from matplotlib.ticker import FixedLocator, NullLocator

    low, high = max(math.floor(np.log10(v.min())), -307), min(math.ceil(np.log10(v.max())), 308)
    # the view within the decades first: Matplotlib's own margins about it, 10^(308 + margin), overflow
    set_limits(10.0**low, 10.0**high)
    set_scale("log")
    stride = max(1, math.ceil((high - low) / 8))
    axis.set_major_locator(FixedLocator((10.0 ** np.arange(low, high + 1, stride)).tolist()))
    axis.set_minor_locator(NullLocator())


def stability_map_figure(smap, path, title: str = "", log_x: bool = True, log_y: bool = True) -> Path:
    """Largest closed-loop growth rate over the grid (colour), the instability boundary (black line), and
    the marked runs."""
    fig, ax = plt.subplots(figsize=(6.8, 4.8))
    X, Y = np.meshgrid(smap.x_values, smap.y_values)
    g = np.asarray(smap.growth, dtype=float)
    unstable = (smap.verdicts == "unstable").astype(float)
    level = np.where(unstable > 0, np.maximum(g, 1e-6), np.nan)
    mesh = ax.pcolormesh(X, Y, np.log10(level), shading="nearest", cmap="Reds", alpha=0.85)
    ax.pcolormesh(X, Y, np.where(unstable > 0, np.nan, 0.0), shading="nearest", cmap="Greens", vmin=-1, vmax=3,
                  alpha=0.5)
    if unstable.any() and not unstable.all():
        ax.contour(X, Y, unstable, levels=[0.5], colors="k", linewidths=1.5)
    cb = fig.colorbar(mesh, ax=ax)
    cb.set_label("log10 growth rate σ [1/s] (unstable cells)")
    for k, (name, (mx, my, mg, mv)) in enumerate(smap.marks.items()):
        ax.plot(mx, my, "o" if mv != "unstable" else "X", color="k", ms=8, mfc="w" if mv != "unstable" else "k")
        ax.annotate(f"{name} ({mv})", (mx, my), textcoords="offset points", xytext=(6, 6 if k % 2 == 0 else -12),
                    fontsize=8)
    if log_x:
        _log_axis(ax.xaxis, smap.x_values)
    if log_y:
        _log_axis(ax.yaxis, smap.y_values)
    ax.set_xlabel(_axis_label(smap.x_name))
    ax.set_ylabel(_axis_label(smap.y_name))
    # the colour key goes with any title: the command's own title used to replace it, and green (stable or
    # neutral alike) read as "stable" beside a mark that says "neutral"
    key = "green: not growing (stable or neutral), red: unstable, black line: the boundary"
    ax.set_title(f"{title}\n{key}" if title else f"closed-loop stability ({key})", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, Path(path))


# ---------------------------------------------------------------------------------------------- pipelines
def servo_frequencies(config) -> dict:
    """Servo natural frequencies (rad/s) of ``config`` by axis."""
    s = config.servo
    return {"r": s.omega_r, "theta": s.omega_theta, "phi": s.omega_phi}


#: The records of the files :func:`frequency_study` and :func:`stability_study` write, each as one set
#: (:func:`flexarm.fileio.written_together`); the two share a folder (results/analysis/<scenario>).
FREQUENCIES_RECORD = ".flexarm-frequencies.json"
STABILITY_RECORD = ".flexarm-stability.json"


def frequency_study_files(config) -> list[str]:
    """The files :func:`frequency_study` writes for ``config``.

    ``frequencies_vs_r.png`` and the mode shapes at the initial and the final r (``mode_shapes_r{r}.png``, r
    in m).

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        The configuration studied.

    Returns
    -------
    list of str
        File names, in the order they are written.
    """
    return ["frequencies_vs_r.png"] + [f"mode_shapes_r{r:g}.png" for r in _mode_shape_lengths(config)]


#: The smallest r the frequency analysis draws by default for an arm without end stops, m: the report's range
#: (r = 0.5 ... 2 m), whose lower end the report's runs never go below.
REPORT_R_MIN = 0.5


def frequency_r_range(config) -> tuple[float, float]:
    """The protruding lengths the frequency analysis draws by default, m.

    The report's range, ``REPORT_R_MIN`` (0.5 m) to ``arm.L2``, unless r has end stops that act
    (:attr:`~flexarm.parameters.RunConfig.end_stops_active`: the physical preset): then the stroke
    (``axes.r.stroke``, by default [0.1·L2, L2 − min_overlap]), where the arm can be and nowhere else.

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        The configuration studied.

    Returns
    -------
    tuple of float
        (r_min, r_max), m.
    """
    if config.end_stops_active:
        lo, hi = config.stroke()
        return (float(lo), float(hi))
    return (REPORT_R_MIN, float(config.arm.L2))


def stroke_note(config, lower: bool = True, upper: bool = True) -> str:
    """What the frequency analysis says when the end stops set its default r range (:func:`frequency_r_range`);
    '' otherwise.

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        The configuration studied.
    lower, upper : bool
        Which ends of the range were taken from the stroke (the others given: ``--r-min``, ``--r-max``).

    Returns
    -------
    str
        One line, or ``""`` for an arm without end stops (the report's) or when neither end was taken.
    """
    if not config.end_stops_active or not (lower or upper):
        return ""
    lo, hi = frequency_r_range(config)
    L2 = config.arm.L2
    ends, instead = {
        (True, True): (f"over the stroke of the end stops, [{lo:g}, {hi:g}] m", f"{REPORT_R_MIN:g} m to arm.L2 = {L2:g} m"),
        (True, False): (f"from the stroke's lower end stop, {lo:g} m", f"{REPORT_R_MIN:g} m"),
        (False, True): (f"up to the stroke's upper end stop, {hi:g} m", f"arm.L2 = {L2:g} m")}[(lower, upper)]
    return (f"r is drawn {ends} (axes.r.stroke; axes.r.end_stop = {config.axes.r.end_stop}), not the report's "
            f"{instead}: the arm does not go beyond it (--r-min, --r-max choose another range)")


def reference_stroke_note(config) -> str:
    """What the frequency analysis says of a reference r beyond the end stops' stroke; '' otherwise.

    The mode shapes at the final r are taken where r stops (:func:`frequency_study_files`); the closed loop
    "at the reference" is held at reference.r itself, a linearization without the end stop at a length where
    the arm never rests (on the stop the r servo's integrator winds up: the run's ``reference_beyond_stroke``
    warning).  The physical base run's reference r = L2 = 2 m lies beyond its stroke's upper end, 1.9 m.

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        The configuration studied.

    Returns
    -------
    str
        One line, or ``""`` when r has no end stops that act or the reference lies within the stroke.
    """
    if not config.end_stops_active:
        return ""
    lo, hi = config.stroke()
    r = float(config.reference.r)
    if lo <= r <= hi:
        return ""
    end, which = (hi, "upper") if r > hi else (lo, "lower")
    return (f"reference.r = {r:g} m lies beyond the stroke's {which} end stop, {end:g} m: the mode shapes at the "
            f"final r are at {end:g} m, where r stops; the closed loop at the reference (closed_loop_at_reference) "
            f"is held at r = {r:g} m, where the arm never rests (on the end stop the r servo's integrator winds "
            "up)")


def _mode_shape_lengths(config) -> list[float]:
    # (with end stops, a length beyond the stroke is where r stops: the physical base run's reference r = L2)
    lo, hi = config.stroke() if config.end_stops_active else (-np.inf, np.inf)
    return sorted({float(min(max(r, lo), hi)) for r in (config.initial.r, config.reference.r)})


def stability_stem(x_name: str, y_name: str) -> str:
    """The file name, without its suffix, of the stability map over ``x_name`` and ``y_name``.

    E.g. ``stability_servo_scale_EI`` (``.png``, ``.nc``) for ``servo_scale`` and ``arm.EI``.

    Parameters
    ----------
    x_name, y_name : str
        The map's parameters.

    Returns
    -------
    str
        The stem.
    """
    return f"stability_{x_name.split('.')[-1]}_{y_name.split('.')[-1]}"


def frequency_study(config, out_dir, r_values=None, rigid_angles=(0.0, 0.0), rates=(0.0, 0.0, 0.0),
                    parameter=None, values=None) -> dict:
    """Frequencies against r (figure ``frequencies_vs_r.png``), the modes at the initial and final r
    (``mode_shapes_r{r}.png``), closed-loop eigenvalues held at rest along r (every tenth r) and at the
    references (with a ``note`` when the reference r lies beyond the end stops' stroke,
    :func:`reference_stroke_note`; "" otherwise); JSON-ready dict."""
    from ..analysis.modal import closed_loop_sweep, frequency_sweep, modal_analysis
    from ..analysis.stability import trajectory_stability
    from ..plant import FlexibleArm

    out_dir = Path(out_dir)
    if r_values is None:
        r_values = np.linspace(*frequency_r_range(config), 31)
    theta, phi = rigid_angles
    sweep = frequency_sweep(config, r_values, rates, theta, phi, parameter, values)
    omega = servo_frequencies(config)
    plant = FlexibleArm.from_config(config)
    # the figures land as one set at the study's end: a Ctrl-C or a failure between two of them leaves the earlier
    # study's (a new frequencies_vs_r.png beside the earlier study's mode shapes was a mix of two studies)
    with written_together(out_dir, record=FREQUENCIES_RECORD):
        paths = [frequency_figure(sweep, omega, out_dir / "frequencies_vs_r.png",
                                  title=f"{config.name}: flexible frequencies vs r (θ = {theta:g} rad) and servo ω")]
        modes = []
        for r in _mode_shape_lengths(config):
            m = modal_analysis(plant, (r, theta, phi), rates)
            modes.append(m.to_dict())
            paths.append(mode_shape_figure(m, out_dir / f"mode_shapes_r{r:g}.png"))
        # (in the block: a failure of the closed-loop study leaves no figures of a study that did not finish)
        closed = closed_loop_sweep(config, r_values[:: max(1, len(r_values) // 10)], theta, phi, parameter, values)
        held = trajectory_stability(config, points=1)
    return {"scenario": config.name, "servo_omega_rad_s": omega,
            "servo_hz": {axis: labels.hz(w) for axis, w in omega.items()}, "sweep": sweep, "modes": modes,
            "closed_loop_vs_r": closed,
            "closed_loop_at_reference": {**held["points"][0], "note": reference_stroke_note(config)},
            "figures": [str(p) for p in paths]}



def varied_modes(config, parameter: str, values, rigid_angles=(0.0, 0.0), rates=(0.0, 0.0, 0.0)) -> list[dict]:
    """For each value of a varied parameter, what :func:`frequency_study` gives the scenario itself: the servo
    frequencies and the flexible modes at the initial and final r (the figure holds the curves along r).

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        The scenario.
    parameter : str
        The varied parameter (:func:`flexarm.analysis.modal.configured`: a dotted key or ``"servo_scale"``).
    values : sequence of float
        Its values, SI units (the scale: a factor).
    rigid_angles : tuple of float
        θ, φ of the configuration, rad.
    rates : tuple of float
        Steady rates ṙ (m/s), θ̇, φ̇ (rad/s).

    Returns
    -------
    list of dict
        One per value: ``parameter``, ``value``, ``servo_omega_rad_s`` (axis -> rad/s) and ``modes`` (one
        :meth:`flexarm.analysis.modal.ModalAnalysis.to_dict` per r of that configuration's initial and final r).
    """
    from ..analysis.modal import configured, modal_analysis
    from ..plant import FlexibleArm

    theta, phi = rigid_angles
    out = []
    for value in values:
        cfg = configured(config, parameter, value)
        plant = FlexibleArm.from_config(cfg)
        modes = [modal_analysis(plant, (r, theta, phi), rates, shape_points=2).to_dict()
                 for r in _mode_shape_lengths(cfg)]
        out.append({"parameter": parameter, "value": float(value), "servo_omega_rad_s": servo_frequencies(cfg),
                    "modes": modes})
    return out

DEFAULT_GRIDS = {
    "servo_scale": ("log", 0.25, 40.0, 21),
    "arm.EI": ("log", 1.0, 5000.0, 19),
    "arm.mp": ("lin", 0.0, 2.0, 11),
}


def grid(name: str, spec=None) -> np.ndarray:
    """Grid values of a map parameter: ``spec`` = (``"log"``/``"lin"``, low, high, count) or the default."""
    kind, lo, hi, count = spec or DEFAULT_GRIDS.get(name, ("lin", 0.5, 2.0, 16))
    return np.geomspace(lo, hi, int(count)) if kind == "log" else np.linspace(lo, hi, int(count))


def report_marks(config, x_name: str, y_name: str) -> dict:
    """Where the report's runs sit on a map of ``config``: the map's own scenario and each of ``soft``,
    ``fast`` and ``base-g0`` that differs from it only in the servo and the two map parameters; x of
    ``servo_scale`` is the ratio of the run's ω_φ to the map scenario's."""
    from ..analysis.modal import configured
    from ..analysis.stability import scenario_value
    from ..scenarios import load_scenario

    marks = {config.name: (scenario_value(config, x_name), scenario_value(config, y_name))}
    for name in ("soft", "fast", "base-g0"):
        if name == config.name:
            continue
        other = load_scenario(name)
        x = other.servo.omega_phi / config.servo.omega_phi if x_name == "servo_scale" else scenario_value(other, x_name)
        y = scenario_value(other, y_name)
        moved = configured(config, y_name, y)
        if x_name != "servo_scale":
            moved = configured(moved, x_name, x)
        if all(getattr(moved, s) == getattr(other, s) for s in ("arm", "modes", "model", "axes", "initial", "reference")):
            marks[name] = (x, y)
    return marks


def stability_study(config, out_dir, maps=None, points: int = 5, grids: dict | None = None, check: bool = False,
                    progress=None, log=None) -> dict:
    """Stability maps (``stability_{x}_{y}.png``) with boundary and marks; optional nonlinear checks.

    ``progress(done, total)`` is called after each grid point; ``log(text)``, when given, receives one line
    as each map starts and, unless ``progress`` is given, a progress line every few seconds of wall time.
    """
    from ..analysis.stability import DEFAULT_MAPS, perturbation_check, stability_map, trajectory_stability
    from ..analysis.modal import configured
    from ..scenarios import load_scenario

    out_dir = Path(out_dir)
    grids = grids or {}
    results = []
    # every map's figure and dataset land as one set at the end: a Ctrl-C or a failure in the second map
    # leaves the earlier study's files, not a new first map beside an earlier second one; the maps of other
    # parameters that an earlier study drew stay (each names its parameters), so replaces=False
    with written_together(out_dir, record=STABILITY_RECORD, replaces=False):
        for x_name, y_name in maps or DEFAULT_MAPS:
            marks = report_marks(config, x_name, y_name)
            xs, ys = grid(x_name, grids.get(x_name)), grid(y_name, grids.get(y_name))
            step, bar = progress, None
            if log is not None:
                log(f"stability over {x_name} x {y_name}: {len(xs)} x {len(ys)} grid, {points} operating points each")
                if progress is None:
                    from ..progress import Progress

                    bar = Progress(len(xs) * len(ys), label=f"flexarm: {x_name} x {y_name}", unit="points",
                                   delay=2.0)
                    step = lambda done, total: bar.update(done)  # noqa: E731
            smap = stability_map(config, x_name, xs, y_name, ys, points=points, marks=marks, progress=step)
            if bar is not None:
                bar.close()
            # a mark that is a scenario of its own is judged with its own configuration (its own gains)
            for name in list(smap.marks):
                if name != config.name:
                    own = trajectory_stability(load_scenario(name), points=points)
                    mx, my, _, _ = smap.marks[name]
                    smap.marks[name] = (mx, my, own["growth_rate"], own["verdict"])
            stem = stability_stem(x_name, y_name)
            path = stability_map_figure(
                smap, out_dir / f"{stem}.png", log_x=DEFAULT_GRIDS.get(x_name, ("lin",))[0] == "log",
                log_y=DEFAULT_GRIDS.get(y_name, ("lin",))[0] == "log",
                title=f"{config.name}: closed-loop stability, {points} operating points on the path")
            entry = smap.to_dict()
            entry["boundary"] = smap.boundary()
            entry["figure"] = str(path)
            entry["dataset"] = smap.write_dataset(out_dir / f"{stem}.nc")  # the sweep dataset form (data extra)
            if check:
                entry["nonlinear_checks"] = []
                for name, (mx, my, _, _) in smap.marks.items():
                    cfg = config if name == config.name else load_scenario(name)
                    worst = trajectory_stability(cfg, points=points)["worst_point"]
                    rigid = (worst["r"], worst["theta"], worst["phi"])
                    entry["nonlinear_checks"].append({"mark": name, **perturbation_check(cfg, rigid, t_end=6.0)})
                bad = np.argwhere(smap.verdicts == "unstable")
                if bad.size:  # the unstable cell of the slowest servo (cheapest to simulate), most unstable in its column
                    j = bad[:, 1].min()
                    i = max((b[0] for b in bad if b[1] == j), key=lambda i: smap.growth[i, j])
                    cfg = configured(configured(config, y_name, smap.y_values[i]), x_name, smap.x_values[j])
                    worst = trajectory_stability(cfg, points=points)["worst_point"]
                    rigid = (worst["r"], worst["theta"], worst["phi"])
                    entry["nonlinear_checks"].append({"mark": f"grid ({smap.x_values[j]:.3g}, {smap.y_values[i]:.3g})",
                                                      **perturbation_check(cfg, rigid, t_end=6.0)})
            results.append(entry)
    return {"scenario": config.name, "maps": results}


# ---------------------------------------------------------------------------------------------- report sections
def frequencies_section(config, out_dir):
    """A :class:`~flexarm.presentation.section.Section`: flexible frequencies against r with the servo
    frequencies, and the modes at the initial and final r of ``config``."""
    from ..presentation.section import Figure, Section, Table

    data = frequency_study(config, out_dir)
    rows = []
    for m in data["modes"]:
        c = m["configuration"]
        for w, d in zip(m["frequencies_rad_s"], m["directions"]):
            rows.append([f"{c['r']:g}", f"{c['theta']:g}", d, f"{w:.4g}", f"{labels.hz(w):.4g}"])
    omega = data["servo_omega_rad_s"]
    paragraphs = [
        "Natural frequencies of the flexible motion with the rigid axes held (exact linearization of the derived "
        "equations, flexible coordinates at their static equilibrium). V: in the plane of θ; W: normal to it. "
        f"Servo natural frequencies: ω_r = {labels.frequency_text(omega['r'])}, ω_θ = "
        f"{labels.frequency_text(omega['theta'])}, ω_φ = {labels.frequency_text(omega['phi'])}.",
        "The report expects instability where a servo frequency approaches a flexible one; the stability map "
        "shows where that actually happens.",
    ]
    figures = [Figure(Path(data["figures"][0]), "", f"{config.name}: flexible frequencies against r, servo frequencies")]
    figures += [Figure(Path(p), "", f"{config.name}: mode shapes") for p in data["figures"][1:]]
    table = Table("Flexible natural frequencies", ["r [m]", "θ [rad]", "direction (V in the plane of θ, W normal)",
                                                   "ω [rad/s]", "f [Hz]"], rows)
    return Section(f"Flexible frequencies ({config.name})", paragraphs, [table], figures)


def stability_section(config, out_dir):
    """A :class:`~flexarm.presentation.section.Section`: the closed-loop stability maps of ``config`` (servo
    scale × EI and × payload) with the boundary and the report's runs marked."""
    from ..presentation.section import Figure, Section, Table

    data = stability_study(config, out_dir)
    rows, figures = [], []
    for m in data["maps"]:
        figures.append(Figure(Path(m["figure"]), "", f"closed-loop stability over {m['x']['name']} × {m['y']['name']}"))
        for name, mark in m["marks"].items():
            xu, yu = _unit(m["x"]["name"]), _unit(m["y"]["name"])
            rows.append([m["y"]["name"], name, f"{mark['x']:g} {xu}".strip(), f"{mark['y']:g} {yu}".strip(), mark["verdict"],
                         f"{mark['growth_rate_per_s']:.3g}"])
    paragraphs = [
        "Largest real part of the closed-loop eigenvalues over operating points on the path from the initial state "
        "to the references, each held at rest with the servo's holding input (docs/analysis.md). 'neutral' means "
        "undamped but not growing (the in-plane modes behind the leadscrew θ axis). The map says whether the arm "
        "can be held at each configuration; it does not contain the transient (rates, accelerations, the changing "
        "length), which the nonlinear runs do.",
    ]
    table = Table("The report's runs on the maps", ["map", "run", "x [unit in the cell]", "y [unit in the cell]",
                                                    "verdict", "max Re λ [1/s]"], rows)
    return Section(f"Closed-loop stability ({config.name})", paragraphs, [table], figures)
