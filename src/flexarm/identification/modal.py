"""Natural frequencies and damping ratios of a measured ring-down (the matrix pencil), beside flexarm's.

The matrix pencil (Hua & Sarkar, IEEE Trans. ASSP 38, 1990) fits free vibration y_c[k] = Σ_m a_cm z_m^k with
poles z_m = exp(s_m Δt), s_m = −ζ_m ω_m ± i ω_m √(1 − ζ_m²), from the samples alone: the Hankel matrices of
every channel, stacked, are truncated to their M dominant right singular vectors V; the poles are the
eigenvalues of V₁⁺ V₂ (V without its last / first row).  M is the number of singular values above the noise floor
(five times their median, and 10⁻⁴ of the largest) unless the number of modes is given.  Only oscillating,
decaying poles below 0.95 of the Nyquist frequency are kept, as modes with ω_n (rad/s) and ζ.

:func:`ringdown` decimates long records first (a zero-phase FIR low-pass and every q-th sample, keeping the
band asked for), so the pencil stays a few thousand samples.  :func:`predicted_modes` gives flexarm's
frequencies of the same arm held at (r, θ, φ) (:func:`flexarm.analysis.modal.modal_analysis`: the
linearization about the static equilibrium), and :func:`compare_modes` pairs each measured mode with the
nearest predicted one and the EI that would move the model's onto it (ω ∝ √EI at fixed masses).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["Mode", "matrix_pencil", "pencil_size", "ringdown", "scale_warnings", "predicted_modes", "compare_modes", "RingDown", "ringdown_study"]

#: Largest pencil parameter L (columns of the Hankel matrix): its SVD costs O(N L²).
MAX_PENCIL = 300
#: Longest record the pencil sees after decimation.
MAX_SAMPLES = 3000


@dataclass(frozen=True)
class Mode:
    """A mode of free vibration: natural frequency ω_n (rad/s), damping ratio ζ, damped frequency ω_d
    (rad/s) and the largest amplitude over the channels (the channels' unit)."""

    omega_n: float
    zeta: float
    omega_d: float
    amplitude: float

    @property
    def hz(self) -> float:
        """Natural frequency in Hz."""
        return self.omega_n / (2 * math.pi)

    def to_dict(self) -> dict:
        return {"frequency_hz": self.hz, "frequency_rad_s": self.omega_n, "damping_ratio": self.zeta,
                "damped_frequency_rad_s": self.omega_d, "amplitude": self.amplitude}


def matrix_pencil(y, dt: float, modes: int | None = None, pencil: int | None = None) -> list[Mode]:
    """The modes of the free vibration ``y`` (one channel (N,) or several (C, N)), sampled every ``dt`` s.

    Parameters
    ----------
    modes : int, optional
        Number of oscillating modes to fit (2 poles each); default: from the singular values.
    pencil : int, optional
        Pencil parameter L (default N/3, at most :data:`MAX_PENCIL`).

    Returns
    -------
    list of Mode
        Oscillating, decaying modes, lowest frequency first.
    """
    y = np.atleast_2d(np.asarray(y, dtype=float))
    y = y - y.mean(axis=1, keepdims=True)
    n = y.shape[1]
    if n < 8:
        return []
    L = pencil_size(n, pencil)
    rows = n - L
    idx = np.arange(rows)[:, None] + np.arange(L + 1)[None, :]
    scale = np.abs(y).max(axis=1, keepdims=True)
    scale = np.where(scale > 0, scale, 1.0)
    Y = np.vstack([(yc / s)[idx] for yc, s in zip(y, scale[:, 0])])
    # the right singular vectors and values from the Gram matrix YᵀY ((L+1)², symmetric): the same subspace as
    # the SVD of Y to the precision a pencil needs (the noise floor is far above ε·σ₀²), at a fraction of its
    # cost for the tall Y of a long record
    w, U = np.linalg.eigh(Y.T @ Y)
    order = np.argsort(w)[::-1]
    S = np.sqrt(np.clip(w[order], 0.0, None))
    Vh = U[:, order].T
    if modes is not None:
        M = min(2 * int(modes), S.size - 1)
    else:
        floor = max(5.0 * float(np.median(S)), 1e-4 * float(S[0]))
        M = int(np.sum(S > floor))
        M = max(1, min(M, S.size - 1, 40))
    V = Vh[:M].conj().T
    try:
        z = np.linalg.eigvals(np.linalg.pinv(V[:-1]) @ V[1:])
    except np.linalg.LinAlgError:
        return []
    z = np.asarray(z, dtype=complex)  # eigvals gives a real array when every pole is real
    z = z[np.isfinite(z) & (np.abs(z) > 1e-12)]
    if z.size == 0:
        return []
    logz = np.log(z)
    s = logz / dt
    # amplitudes of the poles, every channel: y ≈ Z a
    logz = np.minimum(logz.real, 0.0) + 1j * logz.imag  # a growing pole (discarded below) must not overflow
    Z = np.exp(np.outer(np.arange(n), logz))
    try:
        amplitudes = np.abs(np.linalg.lstsq(Z, y.T.astype(complex), rcond=None)[0])  # (poles, channels)
    except np.linalg.LinAlgError:
        return []
    out = []
    nyquist = math.pi / dt
    for m, sm in enumerate(s):
        wn = abs(sm)
        if sm.imag <= 0 or wn == 0:
            continue
        zeta = -sm.real / wn
        if not (0.0 <= zeta < 1.0) or sm.imag > 0.95 * nyquist:
            continue
        out.append(Mode(float(wn), float(zeta), float(sm.imag), float(2 * amplitudes[m].max())))
    if not out:
        return []
    big = max(m.amplitude for m in out)
    out = [m for m in out if m.amplitude >= 1e-3 * big]
    return sorted(out, key=lambda m: m.omega_n)


def pencil_size(n: int, pencil: int | None = None) -> int:
    """The pencil parameter L (columns of the Hankel matrix less one) :func:`matrix_pencil` uses for ``n``
    samples: ``pencil`` if given, else n/3, at most :data:`MAX_PENCIL`, within [2, n − 2].

    Parameters
    ----------
    n : int
        Samples per channel (after decimation).
    pencil : int, optional
        The pencil parameter asked for.

    Returns
    -------
    int
        L; the pencil resolves at most L/2 modes (2 poles each).
    """
    L = int(pencil) if pencil else min(MAX_PENCIL, n // 3)
    return max(2, min(L, n - 2))


@dataclass
class RingDown:
    """The modes of a ring-down and how they were found: channels, window (s), sampling step after
    decimation (s) and the decimation factor."""

    modes: list
    channels: list
    window: tuple
    dt: float
    decimation: int

    def to_dict(self) -> dict:
        return {"channels": list(self.channels), "window_s": list(self.window), "step_s": self.dt,
                "decimation": self.decimation, "modes": [m.to_dict() for m in self.modes]}


def ringdown(t, channels: dict, window=None, modes: int | None = None, max_frequency: float | None = None,
             pencil: int | None = None, *, modes_name: str = "modes") -> RingDown:
    """The modes of the channels' free vibration within ``window`` (run time, s; default all).

    ``max_frequency`` (Hz): the highest frequency of interest; the record is decimated to keep it (and to at
    most :data:`MAX_SAMPLES` samples); ``pencil``: the pencil parameter (default N/3, at most
    :data:`MAX_PENCIL`).  The samples must be uniform (a ValueError says otherwise).  ``modes`` (the number of
    modes to fit) must be an integer from 1 to what the decimated record's pencil resolves (L/2, 2 poles a mode;
    a ParameterError naming ``modes_name`` and the range says otherwise): more was silently cut to it.
    ``modes_name``: how the caller gave ``modes``, for that message: the keyword (``modes = 17 is out of
    range``) by default; ``flexarm identify --modal`` passes its option (``--modes 17``).
    """
    from ..errors import ParameterError, as_given
    from .data import uniform_step

    t = np.asarray(t, dtype=float)
    inside = np.ones(t.size, bool) if window is None else (t >= window[0]) & (t <= window[1])
    t_w = t[inside]
    dt = uniform_step(t_w)
    if dt is None:
        raise ValueError("the ring-down's samples are not uniformly spaced")
    names = list(channels)
    y = np.vstack([np.asarray(channels[c], dtype=float)[inside] for c in names])
    dt0 = dt
    q = max(1, math.ceil(y.shape[1] / MAX_SAMPLES))
    if max_frequency is not None:
        q = max(1, min(q, int((0.5 / dt) / (1.25 * max_frequency))) if q > 1 else 1)
    if q > 1:
        from scipy.signal import decimate

        y = y - y.mean(axis=1, keepdims=True)
        while q > 1:  # scipy advises factors of at most 13 per stage
            step = min(q, 10)
            y = decimate(y, step, ftype="fir", axis=1, zero_phase=True)
            dt *= step
            q = math.ceil(q / step) if q > step else 1
    if modes is not None:
        most = pencil_size(y.shape[1], pencil) // 2
        if isinstance(modes, bool) or not isinstance(modes, (int, np.integer)) or not 1 <= modes <= most:
            raise ParameterError(
                f"{as_given(modes_name, modes)} is out of range: must be an integer from 1 to {most} (the {y.shape[1]} samples "
                f"of the window{f' after decimation by {round(dt / dt0)}' if dt > dt0 else ''} give a pencil of "
                f"{pencil_size(y.shape[1], pencil)} columns, 2 poles a mode)")
    found = matrix_pencil(y, dt, modes=modes, pencil=pencil)
    return RingDown(found, names, (float(t_w[0]), float(t_w[-1])), float(dt), int(round(dt / dt0)))


def predicted_modes(config, r: float, theta: float = 0.0, phi: float = 0.0) -> list[dict]:
    """flexarm's modes of ``config``'s arm held at (r, θ, φ): frequency (rad/s, Hz), direction (V, W) and the
    configuration's damping ratio, lowest first.

    The configured ζ_i is the linearized clamped arm's (``linearize_plant`` with the structural damping): the
    modal damping is classical, so each clamped mode's eigenvalues are −ζ_i ω_i ± i ω_i √(1 − ζ_i²) exactly
    (tests/test_linearize_force_elements.py); the frequency is the undamped ω_i."""
    from ..analysis.modal import modal_analysis
    from ..plants import build_plant

    plant = build_plant(config)
    m = modal_analysis(plant, (float(r), float(theta), float(phi)), shape_points=2)
    zetas = config.arm.damping_ratios(config.modes.n)
    out = []
    counts = {"V": 0, "W": 0, "VW": 0}
    for omega, direction in zip(m.frequencies, m.directions):
        i = counts.get(direction, 0)
        counts[direction] = i + 1
        out.append({"frequency_rad_s": float(omega), "frequency_hz": float(omega) / (2 * math.pi),
                    "direction": direction, "index": i + 1,
                    "damping_ratio": float(zetas[min(i, len(zetas) - 1)]) if zetas else 0.0})
    return out


def compare_modes(measured: list, predicted: list, EI: float) -> list[dict]:
    """Each measured mode beside the nearest predicted one: relative difference and the EI that would put the
    predicted frequency on the measured one (EI · (f_measured / f_predicted)²)."""
    out = []
    for mode in measured:
        best = min(predicted, key=lambda p: abs(math.log(p["frequency_rad_s"] / mode.omega_n))) if predicted else None
        row = {"measured": mode.to_dict()}
        if best is not None:
            ratio = mode.omega_n / best["frequency_rad_s"]
            row.update(predicted=best, relative_difference=ratio - 1.0, EI_matching=EI * ratio * ratio)
        out.append(row)
    return out


#: Columns a ring-down is read from when none is named: flexarm's vibration channels and coordinates.
VIBRATION_COLUMNS = ("strain_V", "strain_W", "accel_V", "accel_W", "tip_V", "tip_W")


def ringdown_study(data, columns=None, time: str = "t", time_unit: str | None = None, window=None,
                   scenario: str = "base", overrides=(), r: float | None = None, modes: int | None = None, *,
                   names: Mapping[str, str] | None = None) -> dict:
    """The modes of a measured ring-down beside flexarm's predicted modes at the same extension r.

    Parameters
    ----------
    data : path
        CSV with a header, NetCDF, or a flexarm run folder (:func:`flexarm.identification.data.read_table`).
    columns : list of str, optional
        Columns to analyse together (default: those of :data:`VIBRATION_COLUMNS`, else the modal coordinates
        q11, q21, … the file has).  Their units do not matter: frequencies and damping come from the shape of
        the signal alone.
    time, time_unit : str
        The time column and its unit (default: the file's, else s); t = 0 is the first sample.
    window : (float, float), optional
        Run-time window (s) of the free vibration, within the record (0 to its last sample; refused otherwise).
    scenario, overrides :
        The arm flexarm predicts for (bundled name or TOML, ``--set`` overrides).
    r : float, optional
        Extension r (m) of the prediction; default the mean of the data's ``r`` column in the window, else the
        scenario's initial r.  θ and φ likewise from ``theta`` and ``phi``.
    modes : int, optional
        Number of modes to fit (default: from the singular values).
    names : mapping, optional
        How the caller gave the keywords, for the messages: keyword -> name (``"columns"``, ``"time"``,
        ``"time_unit"``, ``"window"``, ``"r"``, ``"modes"``); a keyword not in it is named as itself
        (``window = (-5, 0.5) is outside the record``).  ``flexarm identify --modal`` passes its options
        (``{"columns": "--column", "window": "--window", ...}``: ``--window -5,0.5 is outside the record``).

    Returns
    -------
    dict
        ``measured`` (modes), ``predicted`` (flexarm's), ``comparison`` (each measured mode beside the nearest
        predicted one and the EI that would match it), the pose used and where it came from.

    Raises
    ------
    ParameterError
        For a file or column that does not exist, non-uniform or non-finite samples, a window outside the record
        or with too few.
    """
    from pathlib import Path

    from ..errors import ParameterError, as_given
    from ..scenarios import load_scenario
    from .data import read_table, seconds_unit, uniform_step
    from .units import SI_UNITS, to_si

    called = dict(names or {})

    def named(key: str) -> str:  # (how the caller gave keyword key)
        return called.get(key, key)

    def option(key: str) -> bool:
        return named(key).startswith("--")

    def column_list(items) -> str:  # ("--column 'a', 'b'" or "columns 'a', 'b'")
        return f"{named('columns')} {', '.join(map(repr, items))}"

    def window_text(lo: float, hi: float) -> str:  # ("--window 0,5" or "window = (0, 5)")
        return as_given(named("window"), None, shown=f"{lo:g},{hi:g}" if option("window") else f"({lo:g}, {hi:g})")

    path = Path(data)
    table, units = read_table(path)
    if time not in table:
        raise ParameterError(f"{as_given(named('time'), time)}: no such column in {path.name} (columns: "
                             f"{', '.join(map(repr, list(table)[:40]))})")
    unit = seconds_unit(time_unit or units.get(time) or "s")
    # (a unit the file states, not given, is named as the file's: it said "--time-unit" to a user who gave none)
    t = to_si(table[time], unit, "time", named("time_unit") if time_unit else f"{path.name}'s unit of {time!r}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ParameterError(f"{path.name}: time column {time!r} must be finite and strictly increasing")
    t = t - t[0]
    if columns:
        missing = [c for c in columns if c not in table]
        if missing:
            raise ParameterError(f"{column_list(missing)}: not in {path.name} (columns: "
                                 f"{', '.join(map(repr, list(table)[:40]))})")
        if time in columns:  # (the time column analysed as a signal: "no mode found", exit 0)
            example = f"{named('columns')} strain_V" if option("columns") else f"{named('columns')}=['strain_V']"
            raise ParameterError(f"{column_list([time])} is the time column ({as_given(named('time'), time, quoted=False)}"
                                 f"): name the signal columns to analyse, e.g. {example}")
        twice = sorted({c for c in columns if list(columns).count(c) > 1})
        if twice:  # (each column is one channel of the pencil: a repeat was analysed again, as "gauge, gauge")
            raise ParameterError(f"{column_list(twice)} is given more than once: each column is "
                                 "analysed once, name it once")
        chosen = list(columns)
    else:
        chosen = [c for c in VIBRATION_COLUMNS if c in table]
        if not chosen:
            chosen = [c for c in table if re.fullmatch(r"q[12]_?\d+", c)]
        if not chosen:
            raise ParameterError(f"{path.name} has none of the vibration channels {', '.join(VIBRATION_COLUMNS)}: name "
                                 f"the columns to analyse with {named('columns')}{'' if option('columns') else '=[...]'}")
    lo, hi = (0.0, float(t[-1])) if window is None else (float(window[0]), float(window[1]))
    tol = 1e-9 * max(1.0, abs(hi))  # (as an experiment's window: flexarm.identification.data.measured)
    if lo < -tol or hi > t[-1] + tol:  # refused, not clipped: a window off the record is a wrong origin or unit
        within = "T0,T1" if option("window") else "(T0, T1)"
        raise ParameterError(f"{window_text(lo, hi)} is outside the record of {path.name} (run time 0 to "
                             f"{t[-1]:g} s: t = 0 is the first sample of {time!r}): give {within} within it")
    inside = (t >= lo - tol) & (t <= hi + tol)
    if int(inside.sum()) < 20:
        where = (f"{window_text(lo, hi)}: {int(inside.sum())} samples of {path.name} in it" if window is not None
                 else f"{path.name} holds {int(inside.sum())} samples (t = 0 to {hi:g} s)")  # (a window not given: not named)
        raise ParameterError(f"{where}; the matrix pencil needs at least 20")
    if uniform_step(t[inside]) is None:
        raise ParameterError(f"{path.name}: the samples in the window are not uniformly spaced (the matrix pencil "
                             "needs a constant step)")
    for c in chosen:
        if not np.all(np.isfinite(table[c][inside])):
            raise ParameterError(f"{path.name}: column {c!r} has NaN or infinite samples in the window")
    found = ringdown(t, {c: table[c] for c in chosen}, window=(lo, hi), modes=modes, modes_name=named("modes"))
    config = load_scenario(scenario, list(overrides))
    pose, source = [], []
    for axis, given, default, quantity in (("r", r, config.initial.r, "length"),
                                           ("theta", None, config.initial.theta, "angle"),
                                           ("phi", None, config.initial.phi, "angle")):
        if given is not None:
            pose.append(float(given))
            source.append(f"{axis} given")
        elif axis in table and np.all(np.isfinite(table[axis][inside])):
            # in the unit the file states for the column (a run folder's, a NetCDF variable's), else SI (a CSV's
            # header states none)
            unit = units.get(axis)
            values = to_si(table[axis][inside], unit or SI_UNITS[quantity], quantity, f"column {axis!r}")
            pose.append(float(np.mean(values)))
            where = f"in its unit {unit}" if unit else "read as " + SI_UNITS[quantity]
            source.append(f"{axis} from the data ({where})")
        else:
            pose.append(float(default))
            source.append(f"{axis} from the scenario")
    length = float(config.arm.L2)
    if not 0.0 < pose[0] <= length:  # the model's extension: at most the second link's length L2
        if source[0] == "r given":
            hint = f"{named('r')} is in m"
        elif source[0] == "r from the scenario":
            hint = "the scenario's initial.r"
        elif units.get("r"):
            hint = f"the mean of {path.name}'s r column in the window, converted from its unit {units['r']}"
        else:
            hint = (f"the mean of {path.name}'s r column in the window, read as m (the file states no unit for it); "
                    f"if it logs another unit, give {named('r')} in m")
        raise ParameterError(f"r = {pose[0]:g} m for the prediction is out of range: must lie in (0, arm.L2 = "
                             f"{length:g}] m ({hint})")
    predicted = predicted_modes(config, *pose)
    comparison = compare_modes(found.modes, predicted, float(config.arm.EI))
    if time_unit:
        read_as = as_given(named("time_unit"), time_unit)
    elif units.get(time):
        read_as = f"{units[time]!r}, as {path.name} states it"
    else:
        read_as = f"read as 's': {path.name} states none; {named('time_unit')} gives one"
    return {"data": str(path), "channels": chosen, "window_s": [lo, hi], "samples": int(inside.sum()),
            "ringdown": found.to_dict(), "measured": [m.to_dict() for m in found.modes], "scenario": scenario,
            "set": list(overrides), "pose": {"r": pose[0], "theta": pose[1], "phi": pose[2], "from": source},
            "EI": float(config.arm.EI), "predicted": predicted, "comparison": comparison,
            "warnings": scale_warnings(comparison, predicted, scenario, f"the unit of the time column {time!r} ({read_as})")}


#: The strongest measured mode more than this factor from each of flexarm's (above or below) is warned of: no
#: arm's stiffness or mass is that far off its model's, a time unit (s for ms: 1000, min for s: 1/60) or a wrong
#: scenario is.
SCALE_FACTOR = 10.0


def scale_warnings(comparison: list, predicted: list, scenario: str, time_read: str) -> list[str]:
    """A warning when the strongest measured mode is more than :data:`SCALE_FACTOR` times above or below each
    of flexarm's predicted ones: the likely cause is the time column's unit, which scales every frequency.

    The strongest mode, not every one: a record read in min instead of s puts its fundamental at 1/60 of the
    model's, and its second mode (6.3 times the first on a cantilever) within a factor 10 of the model's first.

    Parameters
    ----------
    comparison : list of dict
        :func:`compare_modes`'s rows.
    predicted : list of dict
        :func:`predicted_modes`'s modes, lowest first.
    scenario : str
        The scenario predicted for, for the message.
    time_read : str
        What to check: the time column and the unit it was read in, for the message.

    Returns
    -------
    list of str
        One warning, or none (no measured mode, or the strongest within the factor of a predicted one).  Only a
        warning: the data may be right (an arm far from the scenario's).
    """
    from ..labels import frequency_text

    rows = [c for c in comparison if "predicted" in c]
    if not rows:
        return []
    strongest = max(rows, key=lambda c: c["measured"]["amplitude"])
    ratio = 1.0 + strongest["relative_difference"]  # to the nearest predicted mode (on a log scale)
    if 1.0 / SCALE_FACTOR <= ratio <= SCALE_FACTOR:
        return []
    lowest, highest = predicted[0]["frequency_rad_s"], predicted[-1]["frequency_rad_s"]
    model = frequency_text(lowest) + (f" to {frequency_text(highest)}" if len(predicted) > 1 else "")
    return [f"the strongest measured mode, {frequency_text(strongest['measured']['frequency_rad_s'])}, is more than "
            f"{SCALE_FACTOR:g} times {'above' if ratio > 1 else 'below'} flexarm's ({scenario}: {model}), "
            f"{ratio:.3g} times the nearest: check {time_read}, a wrong one scales every frequency (else the arm "
            "is far from the scenario's)"]
