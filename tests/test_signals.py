"""Signal measures against synthetic signals with known answers (closed forms)."""

import math

import numpy as np
import pytest

from flexarm.analysis import signals as S

DT = 0.002
T = np.arange(0.0, 10.0 + DT / 2, DT)


def test_mean_and_amplitude_of_an_offset_sine():
    x = 0.3 + 0.02 * np.sin(2 * np.pi * 2.0 * T)
    # whole periods in [1, 9] s: the time average is the offset, half the range the amplitude
    assert S.mean(T, x, 1.0, 9.0) == pytest.approx(0.3, abs=1e-9)
    # sampled peaks miss the true ones by at most half a step: 1 − cos(ω Δt / 2) ≈ 8e-5
    assert S.amplitude(T, x, 1.0, 9.0) == pytest.approx(0.02, rel=1e-4)
    assert S.peak_magnitude(T, x) == pytest.approx(0.32, rel=1e-5)


def test_mean_of_a_ramp_is_its_midpoint():
    assert S.mean(T, 3.0 * T, 2.0, 6.0) == pytest.approx(12.0, rel=1e-12)


@pytest.mark.parametrize("f0", [3.3, 7.77, 38.61])
def test_dominant_frequency_of_a_tone_between_bins(f0):
    x = 1e-4 * np.sin(2 * np.pi * f0 * T + 0.4)
    peak = S.dominant_frequency(T, x, 4.0, 10.0)
    assert abs(peak.hz - f0) < 0.02 * peak.resolution_hz  # a few hundredths of a bin
    assert peak.omega == pytest.approx(2 * np.pi * peak.hz)
    assert peak.magnitude == pytest.approx(1e-4, rel=0.02)
    assert peak.resolution_hz == pytest.approx(1 / 6.0, rel=1e-3)


def test_dominant_frequency_two_tones_and_band():
    x = np.sin(2 * np.pi * 5.7 * T) + 0.3 * np.sin(2 * np.pi * 21.3 * T) + 0.05 * T  # plus a drift
    assert S.dominant_frequency(T, x).hz == pytest.approx(5.7, abs=0.005)
    assert S.dominant_frequency(T, x, f_min=10.0).hz == pytest.approx(21.3, abs=0.005)


def test_aliasing_on_a_coarse_grid_is_the_closed_form():
    """A 38.6 Hz tone sampled every 0.05 s (20 Hz) appears at |38.6 − 2·20| = 1.4 Hz."""
    coarse = T[::25]
    x = np.sin(2 * np.pi * 38.6 * coarse)
    assert S.dominant_frequency(coarse, x).hz == pytest.approx(1.4, abs=0.01)


def test_dominant_frequency_rejects_nonuniform_samples():
    t = np.sort(np.random.default_rng(1).uniform(0, 1, 200))
    with pytest.raises(ValueError, match="uniformly"):
        S.dominant_frequency(t, np.sin(t))


@pytest.mark.parametrize("sigma", [0.4, 0.05, -0.05, -0.4])
def test_growth_rate_of_growing_and_decaying_oscillations(sigma):
    x = -3e-3 + 1e-3 * np.exp(sigma * T) * np.sin(2 * np.pi * 4.1 * T + 1.0)  # about a static offset
    g = S.growth_rate(T, x, 1.0, 10.0)
    assert g.rate == pytest.approx(sigma, abs=2e-3)
    assert g.amplitude_ratio == pytest.approx(math.exp(sigma * 9.0), rel=0.02)
    # even σ = ±0.05 1/s changes the amplitude by e^{0.45} > 1.5 over 9 s: a trend, not "bounded"
    assert S.classify_growth(g) == ("growing" if sigma > 0 else "decaying")


def test_constant_amplitude_gives_zero_rate_within_its_error():
    rng = np.random.default_rng(7)
    cases = {
        "tone": np.sin(2 * np.pi * 6.0 * T),
        "two tones (beat)": np.sin(2 * np.pi * 6.0 * T) + 0.8 * np.sin(2 * np.pi * 6.9 * T),
        "tone + noise": np.sin(2 * np.pi * 6.0 * T) + 0.05 * rng.standard_normal(T.size),
    }
    for name, x in cases.items():
        g = S.growth_rate(T, x, 0.0, 10.0)
        assert abs(g.rate) < 0.02, name
        assert abs(g.rate) <= 3 * g.stderr + 1e-6, name
        assert S.classify_growth(g) == "bounded", name


def test_small_trend_is_bounded():
    """A 10 % change over the window is not called growth, however significant."""
    x = np.exp(0.01 * T) * np.sin(2 * np.pi * 4.1 * T)
    g = S.growth_rate(T, x, 0.0, 10.0)
    assert g.rate == pytest.approx(0.01, abs=1e-3) and g.significance > 3
    assert S.classify_growth(g) == "bounded"


def test_growth_rate_needs_enough_segments():
    with pytest.raises(ValueError, match="4 segments"):
        S.growth_rate(T, np.sin(2 * np.pi * 0.3 * T), 0.0, 2.0, segment_length=1.0)


def test_settling_time_of_first_order_response():
    """1 − e^{−t} stays within 0.02 of 1 from t = ln 50."""
    t = np.arange(0.0, 10.0, 1e-4)
    assert S.settling_time(t, 1 - np.exp(-t), 1.0, 0.02) == pytest.approx(math.log(50), abs=2e-4)
    assert S.settling_time(t, np.sin(t), 0.0, 0.1) == math.inf


def _decaying_ring_settling(sigma, omega, band):
    """Closed form: the last time e^{−σt}|cos ωt| falls to ``band``, by a root of the analytic signal (SciPy)."""
    from scipy.optimize import brentq

    t_env = math.log(1.0 / band) / sigma  # the envelope reaches the band here
    # the last crest of |cos ωt| (at nπ/ω) before t_env is above the band: its falling edge is the last entry
    n = math.floor(t_env * omega / math.pi)
    f = lambda tt: math.exp(-sigma * tt) * abs(math.cos(omega * tt)) - band  # noqa: E731
    later = np.linspace((n + 0.5) * math.pi / omega, (n + 1.5) * math.pi / omega, 20001)
    assert max(f(tt) for tt in later) < 0  # (the next crest stays inside)
    return brentq(f, n * math.pi / omega, (n + 0.5) * math.pi / omega, xtol=1e-12)


def test_settling_time_of_a_decaying_ring_does_not_follow_the_run_length():
    """e^{−t} cos(4πt), band 0.02: it settles where its last crest falls to the band (≈ ln 50 = 3.91 s), and a
    10, 12, 15 or 30 s run gives that same time."""
    sigma, omega, band = 1.0, 4 * math.pi, 0.02
    exact = _decaying_ring_settling(sigma, omega, band)
    assert math.log(50) - math.pi / omega < exact <= math.log(50)
    for t_end in (10.0, 12.0, 15.0, 30.0):
        t = np.arange(0.0, t_end + 5e-5, 1e-4)
        x = np.exp(-sigma * t) * np.cos(omega * t)
        assert S.settling_time(t, x, 0.0, band) == pytest.approx(exact, abs=1e-6), t_end


def test_a_ring_that_dips_into_the_band_as_the_run_ends_has_not_settled():
    """2b cos(2πt) never settles; a run that ends at a zero crossing (t_end = k + 1/4 s) has it inside the band
    only from k + 1/6 s (cos = 1/2) on.  The bare last-entry rule (dwell 0) calls that the settling time, and it
    moves with the run's end; with the default evidence (10 % of the run in the band) it is not settled."""
    band = 1e-3
    for k in (10, 12, 15):
        t = np.linspace(0.0, k + 0.25, int(round((k + 0.25) / 1e-4)) + 1)
        x = 2 * band * np.cos(2 * np.pi * t)
        assert S.settling_time(t, x, 0.0, band, dwell=0.0) == pytest.approx(k + 1 / 6, abs=1e-6)
        assert S.settling_time(t, x, 0.0, band) == math.inf
        assert S.settling_time(t, x, 0.0, band, dwell=0.05) == pytest.approx(k + 1 / 6, abs=1e-6)  # 0.083 s > 0.05 s
        assert S.settling_time(t, x, 0.0, band, dwell=0.1) == math.inf


def test_settling_needs_the_dwell_after_the_entry():
    """1 − e^{−t} enters the 2 % band at ln 50 s: settled in a run of T s only if T − ln 50 >= 0.1 T."""
    boundary = math.log(50) / 0.9
    for t_end, settled in ((boundary - 0.05, False), (boundary + 0.05, True)):
        t = np.linspace(0.0, t_end, 50001)
        got = S.settling_time(t, 1 - np.exp(-t), 1.0, 0.02)
        assert got == (pytest.approx(math.log(50), abs=1e-6) if settled else math.inf), t_end


def test_settling_time_inside_the_band_from_the_start_and_without_samples():
    t = np.linspace(1.0, 3.0, 201)
    assert S.settling_time(t, 0.5 * np.sin(t), 0.0, 1.0) == 1.0  # t[0]: whatever the dwell, the whole run is in
    assert S.settling_time(t[:1], [0.0], 0.0, 1.0) == 1.0
    assert math.isnan(S.settling_time([], [], 0.0, 1.0))
    with pytest.raises(ValueError, match="dwell"):
        S.settling_time(t, np.sin(t), 0.0, 0.1, dwell=-1.0)


def test_window_requires_samples():
    with pytest.raises(ValueError, match="fewer than two samples"):
        S.mean(T, T, 20.0, 30.0)
