"""The model error of ``flexarm identify`` (flexarm.identification.model_error) without a run: the order
study's rules on given refits, and the record made of them.

The coverage of the intervals it gives is measured with runs elsewhere (tests/test_identification_coverage.py,
a short ring-down; benchmarks/bench_identification.py --coverage, the 10 s base move).  Here: that the model
error is the *largest* shift over the orders, neither the last nor the first one (with n = 4 in the data, n = 3
overshoots n = 4 on the suite's short ring-down and goes only part of the way on the 10 s base move: either
shift alone would be too small in one of them), that the study stops once an order moves no estimate by more than its noise standard error (and not
after the first order, which proves nothing), what the statement says when it did not converge, and that the
richer model's overrides extend the per-mode lists.  Milliseconds of CPU.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from flexarm.identification import model_error
from flexarm.identification.model_error import model_error_record, model_order_check, richer_overrides
from flexarm.scenarios import load_scenario

NAMES = ["arm.EI", "arm.mp", "arm.damping_ratio"]
X = np.array([1050.7, 0.085, 0.0199])
SE = np.array([0.19, 3e-9, 1.6e-4])


def _problem():
    experiment = SimpleNamespace(base=SimpleNamespace(modes=SimpleNamespace(n=2)), channel_names=["strain_V"],
                                 sigma={"strain_V": 1e-6}, name="move")
    return SimpleNamespace(experiments=[experiment], runs=SimpleNamespace(runs=0))


def _study(monkeypatch, estimates, orders, chi2s=None):
    """model_order_check with the refit of ``extra`` modes more returning ``estimates[extra - 1]``."""
    chi2s = chi2s or [100.0] * len(estimates)
    calls = []

    def refit(problem, J, start, extra):
        calls.append((extra, np.array(start)))
        problem.runs.runs += 4
        w = np.full(1, np.sqrt(chi2s[extra - 1]))
        return np.asarray(estimates[extra - 1], dtype=float), [{"strain_V": np.full(10, 1.2e-6)}], w, 2, False

    monkeypatch.setattr(model_error, "_refit", refit)
    check = model_order_check(_problem(), X, np.eye(3), np.full(1, 10.0), SE, orders)
    return check, calls


def test_the_model_error_is_the_largest_shift_over_the_orders_not_the_last(monkeypatch):
    # n = 3 moves EI by -0.4 (an overshoot), n = 4 by +0.1 from the fit: the largest is n = 3's, not the last
    estimates = [X + [-0.4, 1e-11, 2e-4], X + [0.1, -1e-11, 5e-5]]
    check, calls = _study(monkeypatch, estimates, orders=2, chi2s=[90.0, 80.0])
    assert [c[0] for c in calls] == [1, 2]
    np.testing.assert_allclose(calls[1][1], estimates[0])  # each order starts where the one before ended
    assert check["modes"] == {"fitted": [2], "richer": [3, 4]}
    np.testing.assert_allclose(check["largest_shift"], [-0.4, 1e-11, 2e-4], rtol=1e-6)
    np.testing.assert_allclose(check["shift"], [0.1, -1e-11, 5e-5], rtol=1e-6)
    assert not check["converged"]  # n = 4 moved EI by 0.5 = 2.6 of its noise standard errors from n = 3
    assert check["orders"][1]["step_over_se"] == pytest.approx(0.5 / 0.19)
    assert check["richer_fits_better"] and check["best_modes"] == [4] and check["runs"] == 8
    channels = [{"channel": "strain_V", "rms_over_noise": 1.3, "white": False, "at_noise_level": False}]
    record = model_error_record(check, NAMES, X, SE, 1.96, channels)
    np.testing.assert_allclose(record["model_error"], [0.4, 1e-11, 2e-4], rtol=1e-6)
    np.testing.assert_allclose(record["standard_errors"], np.hypot(SE, [0.4, 1e-11, 2e-4]))
    np.testing.assert_allclose(record["intervals"][:, 1] - X, 1.96 * np.hypot(SE, [0.4, 1e-11, 2e-4]))
    text = record["statement"]
    assert "Fitted with modes.n = 3 and 4 the data are explained better by modes.n = 4 (χ²" in text
    assert "arm.EI by -0.4 (2.1 noise standard errors), +0.1 (0.53 noise standard errors)" in text
    assert "did not converge within 2 orders" in text and "raise fit.model_error_orders" in text
    assert "Consider modes.n = 4" in text


def test_the_study_stops_once_an_order_no_longer_moves_the_estimates(monkeypatch):
    # n = 4 moves every estimate by less than its noise standard error from n = 3: converged, n = 5 not fitted
    estimates = [X + [0.6, 0.0, 1e-4], X + [0.7, 1e-9, 0.5e-4], X + [5.0, 0.0, 0.0]]
    check, calls = _study(monkeypatch, estimates, orders=3)
    assert [c[0] for c in calls] == [1, 2] and check["converged"]
    assert check["modes"]["richer"] == [3, 4]
    assert "modes.n = 4 moved no estimate by more than its noise standard error from modes.n = 3" in check["stopped"]
    # ... but never after the first order alone, which may not move while the next does (uneven convergence)
    estimates = [X + [0.01, 0.0, 0.0], X + [0.9, 0.0, 0.0], X + [0.95, 0.0, 0.0]]
    check, calls = _study(monkeypatch, estimates, orders=3)
    assert [c[0] for c in calls] == [1, 2, 3] and check["converged"]
    assert check["largest_shift"][0] == pytest.approx(0.95)


def test_without_sign_of_a_model_error_the_intervals_stay_the_noises(monkeypatch):
    check, _ = _study(monkeypatch, [X + [0.05, 0.0, 0.0], X + [0.06, 0.0, 0.0]], orders=2, chi2s=[99.0, 98.0])
    assert check["converged"] and not check["richer_fits_better"]
    white = [{"channel": "strain_V", "rms_over_noise": 1.0, "white": True, "at_noise_level": True}]
    record = model_error_record(check, NAMES, X, SE, 1.96, white)
    assert record["model_error"] == [0.0, 0.0, 0.0]
    np.testing.assert_allclose(record["standard_errors"], SE)
    assert "no sign of a model error in the 2-mode estimates" in record["statement"]


def test_the_first_richer_model_failing_leaves_the_noise_alone(monkeypatch):
    def refit(problem, J, start, extra):
        raise model_error.ParameterError("modes.n = 9 is out of range")

    monkeypatch.setattr(model_error, "_refit", refit)
    check = model_order_check(_problem(), X, np.eye(3), np.full(1, 10.0), SE, 2)
    assert not check["done"] and "could not be run" in check["reason"]
    record = model_error_record(check, NAMES, X, SE, 1.96, [])
    assert record["model_error"] == [0.0, 0.0, 0.0] and "not checked" in record["statement"]


def test_the_richer_models_extend_the_per_mode_lists():
    config = load_scenario("base", ["arm.damping_ratio=[0.01, 0.03]", "initial.q1=[0.001, 0.0]"])
    assert richer_overrides(config, 2) == ["modes.n=4", "arm.damping_ratio=[0.01, 0.03, 0.03, 0.03]",
                                           "initial.q1=[0.001, 0.0, 0.0, 0.0]"]
    assert richer_overrides(config) == ["modes.n=3", "arm.damping_ratio=[0.01, 0.03, 0.03]",
                                        "initial.q1=[0.001, 0.0, 0.0]"]
    with pytest.raises(model_error.ParameterError, match="more than flexarm allows"):
        richer_overrides(config, 7)
