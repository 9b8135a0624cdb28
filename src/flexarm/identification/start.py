"""Where a fit starts: from the data where the data can say, else from the scenario.

A beam's bending frequency scales as √EI at fixed masses.  So the data give a first EI: in windows of one
second along each vibration channel (strain gauges, accelerometer; after the channel's high-pass filter, if
any), where the extension r stays within 5 % (the frequency moves with r), the matrix pencil
(:mod:`~flexarm.identification.modal`) finds the modes; the mode with the largest amplitude against the noise
(at least 3 ×) is compared with flexarm's frequency map at the arm's pose in that window (the encoders' mean,
else a run of the scenario), and EI moves by (ω_measured/ω_model)², twice (gravity's axial stiffening is
not ∝ EI).  The same mode's decay starts ζ (a start only: in a closed-loop record the servo adds damping).

A parameter with ``start = "auto"`` that the data cannot start, and every ``start = "scenario"``, starts at
the scenario's value: clipped into its bounds (the midpoint, geometric for positive bounds a decade or more
apart, if the scenario's value is outside them), and a start on a bound of an "auto" parameter is moved 2 % of
the span inside (ζ = 0 on its lower bound would start the fit where the damping's effect has no slope).

The stage that guards against a wrong valley, several starts, is the solver's (:mod:`.solver`).
"""

from __future__ import annotations

import math

import numpy as np

from ..labels import frequency_text

__all__ = ["initial_values", "ringdown_estimate"]

#: Length (s) and spacing of the windows searched for free vibration.
WINDOW, SPACING = 1.0, 0.5
#: Largest relative change of r within a window (the frequency moves with r).
MAX_R_CHANGE = 0.05
#: Smallest amplitude of the mode against the channel's noise.
MIN_SNR = 3.0
#: Pencil parameter of the search (a start needs a few digits, not the pencil's best accuracy), and how many
#: windows of each channel (those of the largest rms) it is run on.
PENCIL, SEARCHED = 120, 3
#: Channels whose vibration shows the bending modes, and the direction (V, W) of the modes they see.
VIBRATION_CHANNELS = {"strain_V": "V", "strain_W": "W", "accel_V": "V", "accel_W": "W"}


def _midpoint(p) -> float:
    if p.lower > 0 and p.upper / p.lower >= 10:
        return math.sqrt(p.lower * p.upper)
    return 0.5 * (p.lower + p.upper)


def _clip(p, value: float) -> float:
    return min(max(float(value), p.lower), p.upper)


def ringdown_estimate(experiment) -> dict | None:
    """The strongest mode of free vibration in the experiment's data (see the module docstring):
    ``{"channel", "omega", "zeta", "window", "direction", "amplitude", "snr", "pose"}`` (ω in rad/s; the
    direction, V or W, of the bending the channel sees; the pose (r, θ, φ) from the encoders or None), or None
    when it has no vibration channel or no mode stands out of the noise."""
    from .modal import ringdown

    data = experiment.data
    names = [c for c in experiment.channel_names if c in VIBRATION_CHANNELS]
    if not names or data.dt is None:
        return None
    lo, hi = data.window
    length = min(WINDOW, hi - lo)
    starts = np.arange(lo, max(lo, hi - length) + 1e-12, SPACING * length)
    best = None
    for name in names:
        y = experiment.target[name]
        sigma = max(experiment.sigma[name], 1e-300)
        windows = []
        for a in starts:
            window = (float(a), float(a + length))
            inside = (data.t >= window[0]) & (data.t <= window[1])
            if "r" in data.channels:
                r = data.channels["r"][inside]
                if r.size and (r.max() - r.min()) > MAX_R_CHANGE * max(abs(r.mean()), 1e-9):
                    continue
            rms = float(np.std(y[inside]))
            if rms >= MIN_SNR * sigma / 2:  # below: noise only, no mode can stand out of it
                windows.append((rms, window, inside))
        for _, window, inside in sorted(windows, key=lambda w: -w[0])[:SEARCHED]:  # the liveliest windows
            try:
                found = ringdown(data.t, {name: y}, window=window, pencil=PENCIL)
            except ValueError:
                continue
            for mode in found.modes:
                snr = mode.amplitude / sigma
                if snr >= MIN_SNR and mode.zeta < 0.3 and (best is None or snr > best["snr"]):
                    pose = tuple(float(np.mean(data.channels[a_][inside])) for a_ in ("r", "theta", "phi")) \
                        if all(a_ in data.channels for a_ in ("r", "theta", "phi")) else None
                    best = {"channel": name, "omega": mode.omega_n, "zeta": mode.zeta, "window": window,
                            "direction": VIBRATION_CHANNELS[name], "snr": snr, "amplitude": mode.amplitude,
                            "pose": pose}
    return best


def _pose(experiment, estimate, config, runs) -> tuple[float, float, float]:
    """(r, θ, φ) in the estimate's window: the encoders' mean, else from a run of the scenario."""
    if estimate["pose"] is not None:
        return estimate["pose"]
    result = runs.run([config], parallel=False, labels=[f"experiment {experiment.name!r} at the scenario's values"])[0]
    inside = (result.t >= estimate["window"][0]) & (result.t <= estimate["window"][1])
    data = experiment.data
    return tuple(float(np.mean(data.channels[a][(data.t >= estimate["window"][0]) & (data.t <= estimate["window"][1])]))
                 if a in data.channels else float(np.mean(result[a][inside])) for a in ("r", "theta", "phi"))


def _model_modes(config, pose, direction: str) -> list[float]:
    from .modal import predicted_modes

    return [m["frequency_rad_s"] for m in predicted_modes(config, *pose) if m["direction"] in (direction, "VW")]


def initial_values(parameters, experiments, runs) -> tuple[list[float], dict]:
    """The start of every parameter and where it comes from: ``(values, {name: {"value", "from"}})``."""
    from .experiment import current_value

    values, origin = [], {}
    base = experiments[0].base
    for p in parameters:
        if not isinstance(p.start, str):
            values.append(float(p.start))
            origin[p.name] = {"value": float(p.start), "from": "given"}
            continue
        v = current_value(base, p)
        text = "the scenario's value"
        if not p.lower <= v <= p.upper:
            text = f"the middle of the bounds (the scenario's {v:g} is outside them)"
            v = _midpoint(p)
        elif p.start == "auto" and v in (p.lower, p.upper):
            v = p.lower + 0.02 * (p.upper - p.lower) if v == p.lower else p.upper - 0.02 * (p.upper - p.lower)
            text = "the scenario's value, 2 % of the bounds' span inside them"
        values.append(float(v))
        origin[p.name] = {"value": float(v), "from": text}
    wants = {p.key: k for k, p in enumerate(parameters) if p.start == "auto" and p.index is None}
    if "arm.EI" not in wants and "arm.damping_ratio" not in wants:
        return values, origin
    from .experiment import parameter_overrides

    for experiment in experiments:
        estimate = ringdown_estimate(experiment)
        if estimate is None:
            continue
        config = experiment.config(values)
        lo, hi = estimate["window"]
        where = (f"ring-down of {estimate['channel']} in {experiment.name!r} (t {lo:.3g}-{hi:.3g} s): "
                 f"{frequency_text(estimate['omega'])}, ζ {estimate['zeta']:.3g}")
        if "arm.damping_ratio" in wants:
            k = wants["arm.damping_ratio"]
            p = parameters[k]
            span = p.upper - p.lower
            values[k] = min(max(float(estimate["zeta"]), p.lower + 0.02 * span), p.upper - 0.02 * span)
            origin[p.name] = {"value": values[k], "from": where}
        if "arm.EI" in wants:
            k = wants["arm.EI"]
            p = parameters[k]
            from ..parameters import apply_overrides

            pose = _pose(experiment, estimate, config, runs)
            EI, index, omega = values[k], None, None
            for _ in range(2):  # the mode nearest the measured one (in log frequency), then the same mode again
                trial = apply_overrides(config, parameter_overrides(config, [p], [EI]))
                modes = _model_modes(trial, pose, estimate["direction"])
                if not modes:
                    break
                if index is None:
                    index = int(np.argmin([abs(math.log(w / estimate["omega"])) for w in modes]))
                omega = modes[index]
                EI = EI * (estimate["omega"] / omega) ** 2
            if omega is not None and omega > 0 and np.isfinite(EI):
                values[k] = _clip(p, EI)
                origin[p.name] = {"value": values[k], "from": f"{where}, against flexarm's frequency map at r = "
                                                              f"{pose[0]:.4g} m (EI ∝ ω²)"}
        break
    return values, origin
