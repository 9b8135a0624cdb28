"""Measures on sampled signals: means, amplitudes, dominant frequencies, envelope growth rates.

Every function takes the sample times ``t`` (s, increasing, uniformly spaced for the spectral measures) and
the samples ``x`` (any unit; the results carry the same unit, or 1/s, rad/s, Hz as stated), plus an
optional time window ``[t_start, t_end]`` (s, inclusive) that restricts the measure to part of the run,
e.g. "after the motion has stopped" (``t_start = 4``).

These are the measures the report's Section 5 findings are checked with (:mod:`flexarm.analysis.findings`):

- :func:`mean` and :func:`amplitude` (half the peak-to-peak range) over a window;
- :func:`dominant_frequency`: the strongest spectral line, by a Hann-windowed, zero-padded FFT with
  parabolic interpolation of the log magnitude of the peak (accurate to a small fraction of the bin 1/T);
- :func:`growth_rate`: the exponential growth rate σ (1/s) of an oscillation's envelope, x ~ e^{σt}, by a
  least-squares line through the logarithm of the envelope sampled segment by segment, with its standard
  error so that a constant-amplitude oscillation gives σ ≈ 0 within a stated uncertainty;
- :func:`classify_growth`: "growing", "decaying" or "bounded" from a :class:`GrowthRate`, by a rule that
  depends on no particular run (significance and the total change of amplitude over the window).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = [
    "window",
    "mean",
    "amplitude",
    "peak_magnitude",
    "SpectralPeak",
    "dominant_frequency",
    "GrowthRate",
    "growth_rate",
    "classify_growth",
    "settling_time",
    "SETTLING_DWELL_FRACTION",
]


def window(t, x, t_start: float | None = None, t_end: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The samples with ``t_start <= t <= t_end`` (either bound may be None: open).

    Parameters
    ----------
    t : array_like
        Sample times, s.
    x : array_like
        Samples (same length as ``t``).
    t_start, t_end : float, optional
        Window bounds, s.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Times and samples inside the window.

    Raises
    ------
    ValueError
        If ``t`` and ``x`` differ in length, or fewer than two samples fall in the window.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.shape != x.shape or t.ndim != 1:
        raise ValueError(f"t and x must be 1-D of equal length, not {t.shape} and {x.shape}")
    keep = np.ones(t.shape, dtype=bool)
    if t_start is not None:
        keep &= t >= t_start - 1e-12
    if t_end is not None:
        keep &= t <= t_end + 1e-12
    if np.count_nonzero(keep) < 2:
        raise ValueError(f"fewer than two samples in the window [{t_start}, {t_end}] s "
                         f"(samples span [{t[0] if t.size else 'nan'}, {t[-1] if t.size else 'nan'}] s)")
    return t[keep], x[keep]


def mean(t, x, t_start=None, t_end=None) -> float:
    """Time average of ``x`` over the window (trapezoidal rule; unit of ``x``)."""
    tw, xw = window(t, x, t_start, t_end)
    return float(np.sum(0.5 * (xw[1:] + xw[:-1]) * np.diff(tw)) / (tw[-1] - tw[0]))


def amplitude(t, x, t_start=None, t_end=None) -> float:
    """Half the peak-to-peak range of ``x`` over the window (unit of ``x``): A for A sin(ωt) + c."""
    _, xw = window(t, x, t_start, t_end)
    return float(0.5 * (xw.max() - xw.min()))


def peak_magnitude(t, x, t_start=None, t_end=None) -> float:
    """max |x| over the window (unit of ``x``)."""
    _, xw = window(t, x, t_start, t_end)
    return float(np.max(np.abs(xw)))


@dataclass(frozen=True)
class SpectralPeak:
    """The dominant spectral line of a signal.

    Attributes
    ----------
    omega : float
        Angular frequency, rad/s.
    hz : float
        Frequency, Hz (= omega / 2π).
    resolution_hz : float
        Bin width 1/T of the unpadded window, Hz; the interpolated peak is accurate to a small fraction of
        it for a clean tone, and two lines closer than about 2/T are not separated.
    magnitude : float
        Amplitude estimate of the line (unit of x): the peak of the window-normalised spectrum.
    t_start, t_end : float
        The window analysed, s.
    """

    omega: float
    hz: float
    resolution_hz: float
    magnitude: float
    t_start: float
    t_end: float

    def as_dict(self) -> dict:
        return asdict(self)


def dominant_frequency(t, x, t_start=None, t_end=None, f_min: float = 0.0, f_max: float | None = None,
                       pad_factor: int = 8) -> SpectralPeak:
    """Frequency of the strongest spectral line of ``x`` in the window.

    The window's mean and linear trend are removed, a Hann window applied, the record zero-padded to
    ``pad_factor`` times the next power of two, and the largest magnitude with ``f_min <= f <= f_max`` is
    refined by a parabola through the logarithms of the three bins around it (exact for a Gaussian peak,
    within about 1 % of a bin for a Hann-windowed tone).

    Parameters
    ----------
    t, x : array_like
        Uniformly sampled times (s) and values.
    t_start, t_end : float, optional
        Window, s.
    f_min, f_max : float
        Search band, Hz (default: above 0 up to the Nyquist frequency). A lower bound above 1/T keeps a
        slow drift out of the search.
    pad_factor : int
        Zero-padding factor (>= 1).

    Returns
    -------
    SpectralPeak

    Raises
    ------
    ValueError
        If the samples are not uniformly spaced, the window holds fewer than 8 samples, or the band is empty.
    """
    tw, xw = window(t, x, t_start, t_end)
    if tw.size < 8:
        raise ValueError(f"dominant_frequency needs at least 8 samples in the window, not {tw.size}")
    dt = np.diff(tw)
    step = float(np.median(dt))
    if np.max(np.abs(dt - step)) > 1e-6 * step + 1e-12:
        raise ValueError("dominant_frequency needs uniformly spaced samples")
    n = tw.size
    y = xw - np.polyval(np.polyfit(tw - tw[0], xw, 1), tw - tw[0])
    hann = np.hanning(n)
    nfft = int(2 ** math.ceil(math.log2(n))) * max(1, int(pad_factor))
    spec = np.abs(np.fft.rfft(y * hann, nfft)) * 2.0 / hann.sum()
    freqs = np.fft.rfftfreq(nfft, step)
    band = (freqs >= max(f_min, 0.0)) & (freqs > 0)
    if f_max is not None:
        band &= freqs <= f_max
    if not np.any(band):
        raise ValueError(f"empty frequency band [{f_min}, {f_max}] Hz for sample step {step} s")
    idx = np.flatnonzero(band)
    k = idx[np.argmax(spec[idx])]
    f = freqs[k]
    mag = spec[k]
    if 0 < k < spec.size - 1 and spec[k - 1] > 0 and spec[k + 1] > 0 and spec[k] > 0:
        a, b, c = np.log(spec[k - 1]), np.log(spec[k]), np.log(spec[k + 1])
        denom = a - 2 * b + c
        if denom < 0:
            delta = 0.5 * (a - c) / denom
            if abs(delta) <= 1:
                f = freqs[k] + delta * (freqs[1] - freqs[0])
                mag = float(np.exp(b - 0.25 * (a - c) * delta))
    duration = tw[-1] - tw[0] + step
    return SpectralPeak(omega=float(2 * np.pi * f), hz=float(f), resolution_hz=float(1.0 / duration),
                        magnitude=float(mag), t_start=float(tw[0]), t_end=float(tw[-1]))


@dataclass(frozen=True)
class GrowthRate:
    """Exponential growth rate of an oscillation's envelope, x ~ A e^{σ t}.

    Attributes
    ----------
    rate : float
        σ, 1/s (positive: growing; negative: decaying).
    stderr : float
        Standard error of σ from the least-squares fit, 1/s.
    amplitude_ratio : float
        e^{σ (t_end − t_start)}: the fitted change of amplitude over the window (1 = constant).
    segments : int
        Number of envelope samples (segments) fitted.
    segment_length : float
        Length of each segment, s.
    t_start, t_end : float
        The window analysed, s.
    """

    rate: float
    stderr: float
    amplitude_ratio: float
    segments: int
    segment_length: float
    t_start: float
    t_end: float

    @property
    def significance(self) -> float:
        """|σ| / stderr: how many standard errors σ is away from zero (inf for an exact fit)."""
        if self.stderr == 0:
            return math.inf if self.rate != 0 else 0.0
        return abs(self.rate) / self.stderr

    def as_dict(self) -> dict:
        return {**asdict(self), "significance": self.significance}


def growth_rate(t, x, t_start=None, t_end=None, segment_length: float | None = None,
                periods_per_segment: float = 2.0) -> GrowthRate:
    """Exponential growth rate of the envelope of the oscillation in ``x`` over the window.

    The window is cut into equal segments, each at least ``periods_per_segment`` periods of the dominant
    frequency long (or ``segment_length`` s); the envelope sample of a segment is half its peak-to-peak
    range, which ignores a constant offset (an oscillation about a static deflection) and needs no peak
    picking (so a signal with two tones, or with a beat, is handled). σ is the slope of a least-squares
    line through the logarithm of these amplitudes against the segment mid-times; its standard error comes
    from the residuals. For A e^{σt} sin(ωt) the segment amplitude is A e^{σ t_k} times a factor that is
    the same for every segment, so the slope is σ.

    Parameters
    ----------
    t, x : array_like
        Sample times (s) and values.
    t_start, t_end : float, optional
        Window, s.
    segment_length : float, optional
        Segment length, s; default ``periods_per_segment`` periods of :func:`dominant_frequency`, and at most
        a quarter of the window (at least four segments are fitted).
    periods_per_segment : float
        Periods of the dominant frequency per segment when ``segment_length`` is not given.

    Returns
    -------
    GrowthRate

    Raises
    ------
    ValueError
        If the window holds fewer than four segments of the chosen length, or the signal is identically
        constant in a segment (no oscillation).
    """
    tw, xw = window(t, x, t_start, t_end)
    duration = tw[-1] - tw[0]
    if segment_length is None:
        peak = dominant_frequency(tw, xw, f_min=2.0 / duration if duration > 0 else 0.0)
        segment_length = periods_per_segment / peak.hz
        segment_length = min(segment_length, duration / 4)
    count = int(math.floor(duration / segment_length + 1e-9))
    if count < 4:
        raise ValueError(f"growth_rate needs at least 4 segments of {segment_length:.4g} s in a window of "
                         f"{duration:.4g} s")
    edges = tw[0] + segment_length * np.arange(count + 1)
    mids, amps = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (tw >= a) & (tw <= b)
        if np.count_nonzero(sel) < 2:
            continue
        amp = 0.5 * np.ptp(xw[sel])
        if not amp > 0:
            raise ValueError(f"no oscillation in [{a:.4g}, {b:.4g}] s: the signal is constant there")
        mids.append(0.5 * (a + b))
        amps.append(amp)
    mids = np.asarray(mids)
    logs = np.log(np.asarray(amps))
    if mids.size < 4:
        raise ValueError("growth_rate needs at least 4 segments holding samples")
    A = np.vstack([mids - mids.mean(), np.ones_like(mids)]).T
    coef, *_ = np.linalg.lstsq(A, logs, rcond=None)
    slope = float(coef[0])
    resid = logs - A @ coef
    dof = mids.size - 2
    sxx = float(np.sum((mids - mids.mean()) ** 2))
    stderr = float(math.sqrt(np.sum(resid**2) / dof / sxx)) if dof > 0 and sxx > 0 else math.inf
    return GrowthRate(rate=slope, stderr=stderr, amplitude_ratio=float(math.exp(slope * duration)),
                      segments=int(mids.size), segment_length=float(segment_length),
                      t_start=float(tw[0]), t_end=float(tw[-1]))


def classify_growth(g: GrowthRate, min_significance: float = 3.0, min_ratio: float = 1.5) -> str:
    """"growing", "decaying" or "bounded" for a measured envelope growth rate.

    A trend counts only if it is both statistically significant (``|σ| >= min_significance`` standard
    errors) and large (the fitted amplitude changes by at least a factor ``min_ratio`` over the window, i.e.
    ``|σ| T >= ln(min_ratio)``); otherwise the oscillation is "bounded". The rule is about the measured
    envelope only and holds for any run.

    Parameters
    ----------
    g : GrowthRate
    min_significance : float
        Required |σ| / stderr.
    min_ratio : float
        Required change of amplitude over the window (> 1).
    """
    duration = g.t_end - g.t_start
    large = abs(g.rate) * duration >= math.log(min_ratio)
    if g.significance >= min_significance and large:
        return "growing" if g.rate > 0 else "decaying"
    return "bounded"


#: Default evidence of settling: the fraction of the sampled span t[-1] − t[0] the signal must stay in the band
#: after its last entry (1 s of a 10 s run: six periods of the fast arm's 6 Hz in-plane mode).
SETTLING_DWELL_FRACTION = 0.1


def settling_time(t, x, target: float, band: float, dwell: float | None = None) -> float:
    """Time after which ``|x − target| <= band`` holds to the end of the samples, s, if it holds long enough.

    A last entry into the band only shortly before the run ends is no evidence of settling (a ringing
    signal that dips into the band as the run ends would give a "settling time" that follows the run's
    length), so the signal must stay in the band for at least ``dwell`` seconds after its last entry;
    otherwise it has not settled within the run (``inf``).

    Parameters
    ----------
    t : array of float
        Sample times, s (increasing).
    x : array of float
        Samples of the coordinate.
    target : float
        The value settled to.
    band : float
        Half-width of the band (same unit as ``x``), > 0.
    dwell : float, optional
        Least time, s, the signal must stay in the band after its last entry to count as settled.  Default
        (None): :data:`SETTLING_DWELL_FRACTION` of the sampled span ``t[-1] − t[0]``.  0 takes the last
        entry however late (the bare last-entry rule).

    Returns
    -------
    float
        The instant the error last enters the band (linear interpolation between the last sample outside
        and the next one); ``t[0]`` if never outside; ``inf`` if outside at the last sample or inside for
        less than ``dwell`` after the last entry (not settled within the run); NaN if there are no samples.
    """
    t = np.asarray(t, dtype=float)
    err = np.abs(np.asarray(x, dtype=float) - target)
    if err.size == 0:
        return math.nan
    span = float(t[-1] - t[0])
    need = SETTLING_DWELL_FRACTION * span if dwell is None else float(dwell)
    if not need >= 0.0:  # (NaN too)
        raise ValueError(f"dwell = {dwell!r} s is invalid: the least time in the band must be >= 0 s")
    outside = np.flatnonzero(~(err <= band))  # NaN counts as outside
    if outside.size == 0:
        return float(t[0])
    k = int(outside[-1])
    if k == err.size - 1:
        return math.inf
    e0, e1 = err[k], err[k + 1]
    if not np.isfinite(e0) or e0 == e1:
        entry = float(t[k + 1])
    else:
        frac = (e0 - band) / (e0 - e1)
        entry = float(t[k] + frac * (t[k + 1] - t[k]))
    # (a relative slack of 1e-12 of the span: a dwell of exactly the fraction is not lost to rounding)
    return entry if float(t[-1]) - entry >= need - 1e-12 * abs(span) else math.inf
