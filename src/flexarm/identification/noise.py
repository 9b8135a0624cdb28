"""Noise: its level estimated from the data alone, and whether a fit's residual looks like it.

:func:`noise_from_data` estimates a channel's noise standard deviation without any model, from its second
differences: for a smooth signal sampled well above its bandwidth they cancel the signal, and white noise of
standard deviation σ gives differences of standard deviation √6 σ.  (Quantization of a signal that barely
moves is not white: it gives less, which is why a stated noise is better where it is known: an encoder's
resolution q gives σ = q/√12.)

:func:`residual_check` says whether a residual is what the noise would leave: its rms against the noise
(``rms_over_noise`` near 1), and whether it is white (Ljung–Box test over 20 lags, and the lag-1
autocorrelation): a coloured residual at the noise level points at slow unmodelled effects; a residual well
above the noise at a model that misses part of the signal (or an understated noise).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["noise_from_data", "residual_check", "LJUNG_BOX_LAGS", "NOISE_BAND"]

#: Lags of the Ljung–Box whiteness test.
LJUNG_BOX_LAGS = 20
#: rms/noise within which a residual is "at the noise level".
NOISE_BAND = (0.8, 1.25)


def noise_from_data(y) -> float:
    """Noise standard deviation of the samples ``y`` estimated from their second differences (robust: the
    median absolute deviation; its plain standard deviation where the median is zero, e.g. a quantized
    signal at rest most of the time).  0 for a constant signal."""
    y = np.asarray(y, dtype=float)
    if y.size < 5:
        return _std(y)
    # (halved: the second difference of samples near the largest double, 1e308, would overflow to inf)
    d = 0.5 * y[2:] - y[1:-1] + 0.5 * y[:-2]
    mad = float(np.median(np.abs(d - np.median(d))))
    sigma = 2.0 * 1.4826 * mad / np.sqrt(6.0)
    if sigma == 0.0:
        sigma = 2.0 * _std(d) / np.sqrt(6.0)
    return sigma


def _std(x: np.ndarray) -> float:
    """np.std of ``x``; where its squares overflow (samples beyond 1e154: a logger's garbage value of 1e300, whose
    RuntimeWarning came on the user's terminal before the message that refuses the data), of ``x`` scaled by its
    largest magnitude."""
    with np.errstate(over="ignore", invalid="ignore"):
        plain = float(np.std(x))
    if math.isfinite(plain):
        return plain
    scale = float(np.max(np.abs(x)))
    return float(np.std(x / scale)) * scale


def _autocorrelation(e: np.ndarray, lags: int) -> np.ndarray:
    e = e - e.mean()
    n = e.size
    denom = float(e @ e)
    if denom == 0.0 or n < 3:
        return np.zeros(lags)
    spectrum = np.fft.rfft(e, 2 * n)
    acov = np.fft.irfft(spectrum * np.conj(spectrum))[: lags + 1]
    return acov[1:] / acov[0]


def residual_check(residual, noise: float, lags: int = LJUNG_BOX_LAGS) -> dict:
    """How a channel's residual (simulated − measured, SI) compares with its noise standard deviation.

    Returns
    -------
    dict
        ``rms`` (SI), ``rms_over_noise``, ``lag1_autocorrelation``, ``ljung_box_q`` and ``ljung_box_p`` (20
        lags), ``white`` (p >= 0.01), ``at_noise_level`` (rms/noise within :data:`NOISE_BAND`) and a
        ``verdict`` in words.
    """
    from scipy import stats

    e = np.asarray(residual, dtype=float)
    n = e.size
    rms = float(np.sqrt(np.mean(e * e))) if n else 0.0
    ratio = rms / noise if noise > 0 else float("inf")
    lags = max(1, min(lags, n // 4))
    rho = _autocorrelation(e, lags)
    q = float(n * (n + 2) * np.sum(rho * rho / (n - np.arange(1, lags + 1)))) if n > lags + 1 else 0.0
    p = float(stats.chi2.sf(q, lags))
    white = p >= 0.01
    at_level = NOISE_BAND[0] <= ratio <= NOISE_BAND[1]
    if ratio > NOISE_BAND[1]:
        verdict = (f"above the noise (rms {ratio:.2f} × the noise): the model misses part of this signal, or the "
                   "noise is understated")
    elif ratio < NOISE_BAND[0]:
        verdict = (f"below the noise (rms {ratio:.2f} × the noise): the stated noise is too large, so the "
                   "intervals are conservative")
    elif white:
        verdict = "consistent with the noise: at its level and white"
    else:
        # the test is Ljung-Box over all the lags: name it and its p, not the lag-1 autocorrelation alone, which
        # may be near 0 for a residual correlated at longer lags
        verdict = (f"at the noise level but not white (Ljung–Box p = {p:.2g} < 0.01 over {lags} lags; lag-1 "
                   f"autocorrelation {rho[0]:.2f}): slow errors the model "
                   "or the noise statement misses (e.g. quantization of a slow signal, unmodelled dynamics)")
    return {"rms": rms, "noise": float(noise), "rms_over_noise": float(ratio), "lag1_autocorrelation": float(rho[0]),
            "ljung_box_q": q, "ljung_box_p": p, "ljung_box_lags": int(lags), "white": bool(white),
            "at_noise_level": bool(at_level), "verdict": verdict}
