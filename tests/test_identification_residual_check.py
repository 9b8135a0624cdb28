"""The residual check's verdict states the evidence of its whiteness test (Ljung–Box over the lags), not the
lag-1 autocorrelation alone: a residual coloured at lag 2 has a lag-1 autocorrelation near 0."""

import numpy as np

from flexarm.identification.noise import residual_check


def test_a_residual_coloured_beyond_lag_one_is_not_white_and_the_verdict_names_the_test():
    w = np.random.default_rng(7).standard_normal(20_002)
    e = (w[2:] + w[:-2]) / np.sqrt(2.0)  # unit variance; autocorrelation 0 at lag 1, 0.5 at lag 2
    check = residual_check(e, noise=1.0)
    assert abs(check["lag1_autocorrelation"]) < 0.03 and not check["white"] and check["at_noise_level"]
    assert "Ljung–Box p = " in check["verdict"] and "not white" in check["verdict"]
    assert f"over {check['ljung_box_lags']} lags" in check["verdict"]


def test_white_noise_at_its_level_is_consistent():
    e = np.random.default_rng(8).standard_normal(20_000)
    check = residual_check(e, noise=1.0)
    assert check["white"] and check["verdict"] == "consistent with the noise: at its level and white"
