"""The stated 95 % intervals of ``flexarm identify`` hold: they contain the truth in at least 90 % of 20 noise
seeds, where the fit's model is the data's and where it is not (issue 24: n = 4 modes in the data, n = 2 in
the fit).

The experiment is kept cheap so that the fits fit in the suite: a ring-down of the base arm held at r = 2 m
(the leadscrews locked, no effort applied), released undeformed under gravity so that it rings about its sag,
recorded at 500 Hz.  EI, the payload and the damping ratio are fitted.  The intervals are a property of the
optimum, not of the way there (the data-driven start is tested with the full base run, a far start in
tests/test_identification_landscape.py): the first seed starts 1 %, 1.2 % and 5 % off, the others where the
first one's fit ended (another seed's optimum, a few noise standard errors from theirs), which saves each
fit an iteration or two.

*Where the model is the data's* (n = 2 in both; 1.5 s; the root strain gauge with 1 µε of white noise and the
tip accelerometer with 0.05 m/s²): 10 seeds.  At a true coverage of 95 %, 9 or more of 10 intervals hold the
truth with probability 0.91 (binomial), as 18 of 20 would with 0.92: ten seeds test the noise's intervals as
strictly as twenty, at half the cost.  The model-order study (here one order: the fit repeated with n = 3)
finds no model that explains the data better, so the intervals stay the noise's.

*Where it is not* (n = 4 in the data, n = 2 in the fit; 1.2 s; the gauge alone, 1 µε, high-passed at 1 Hz, as
on a real arm): the truncation biases EI, the payload and ζ by 2-3 of the noise's standard errors in every seed
alike, so the noise's intervals miss the truth in most seeds; the residual shows it (not white, above the
noise), the fits with n = 3 and 4 explain the data better and move the estimates, and the largest shift, added to the
standard errors, makes the stated intervals hold the truth in 18 or more of 20 seeds (the issue's demand).  The
seeds' spread is the noise's: the white-noise standard error, checked against it.

The seeds are fixed, so the counts are the same on every run.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from identification_docs_blocks import check_or_write
from identification_ringdown import HELD, record_ringdown, ringdown_spec

from flexarm.identification import identify
from flexarm.identification.synthetic import synthetic_record, write_csv

TRUTH = {"arm.EI": 1050.0, "arm.mp": 0.085, "arm.damping_ratio": 0.02}
PARAMETERS = ('"arm.EI" = {{ bounds = [700.0, 1500.0], start = {} }}\n'
              '"arm.mp" = {{ bounds = [0.0, 0.3], start = {} }}\n'
              '"arm.damping_ratio" = {{ bounds = [0.0, 0.1], start = {} }}')
# where the model is the data's, one order of the model-order study shows that it finds no model error (the
# default's two orders are the mismatch's, below): the n = 4 refits of ten fits saved
MATCHED = {"noise": {"strain_V": 1e-6, "accel_V": 0.05}, "seeds": range(10), "t_end": 1.5, "truth_modes": 2,
           "fit": "\nmodel_error_orders = 1",
           "channels": 'strain_V = { column = "strain_V", unit = "1", noise = 1e-06 }\n'
                       'accel_V = { column = "accel_V", unit = "m/s^2", noise = 0.05 }'}
MISMATCH = {"noise": {"strain_V": 1e-6}, "seeds": range(20), "t_end": 1.2, "truth_modes": 4,
            "channels": 'strain_V = { column = "strain_V", unit = "1", noise = 1e-06, highpass = 1.0 }'}


def _campaign(folder, case) -> dict:
    """The truth's run and one fit per seed."""
    truth, result = record_ringdown(folder, HELD + [f"modes.n={case['truth_modes']}"]
                                    + [f"{k}={v!r}" for k, v in TRUTH.items()], {}, seed=0, t_end=case["t_end"])
    # starts = 1: the fits start near their optimum (the global stage is tested in test_identification_landscape)
    fit_options = 'starts = 1\njacobian = "serial"' + case.get("fit", "")

    def fit(name, columns, start):
        write_csv(folder / f"{name}.csv", columns)
        spec = folder / f"{name}.toml"
        spec.write_text(ringdown_spec(PARAMETERS.format(*map(repr, start)), case["channels"], HELD,
                                      data=f"{name}.csv", name="ringdown", fit=fit_options), encoding="utf-8")
        return identify(spec, initial="scenario")

    fits, start = [], [1060.0, 0.086, 0.019]  # 1 %, 1.2 % and 5 % off
    for seed in case["seeds"]:
        noisy = synthetic_record(result, truth, {k: {"noise": v} for k, v in case["noise"].items()}, seed=seed)
        fits.append(fit(f"seed{seed}", noisy, start))
        start = [fits[0].values[k] for k in TRUTH]  # the later seeds start where the first one's fit ended

    inside = {k: sum(f.intervals[k][0] <= v <= f.intervals[k][1] for f in fits) for k, v in TRUTH.items()}
    noise_only = {k: sum(f.record["parameters"][k]["interval_95_noise"][0] <= v
                         <= f.record["parameters"][k]["interval_95_noise"][1] for f in fits) for k, v in TRUTH.items()}
    return {"inside": inside, "noise_only": noise_only, "fits": fits}


@pytest.fixture(scope="module")
def matched(tmp_path_factory):
    return _campaign(tmp_path_factory.mktemp("matched"), MATCHED)


@pytest.fixture(scope="module")
def mismatch(tmp_path_factory):
    return _campaign(tmp_path_factory.mktemp("mismatch"), MISMATCH)


def _table(campaign) -> str:
    return ", ".join(f"`{k}` {campaign['inside'][k]}" for k in TRUTH)


def test_where_the_model_is_the_datas_the_intervals_hold_the_truth_in_9_of_10_seeds(matched):
    for name, count in matched["inside"].items():
        assert count >= 9, (name, count, [f.values[name] for f in matched["fits"]])
    # the model-order check sees no model error: the stated intervals are the noise's
    for fit in matched["fits"]:
        check = fit.record["model_error"]
        assert check["done"] and not check["richer_fits_better"], check["statement"]
        assert check["delta_chi2"] < check["threshold"]
        assert "no sign" in check["statement"]
        assert fit.intervals == {k: tuple(fit.record["parameters"][k]["interval_95_noise"]) for k in TRUTH}


def test_where_the_model_is_the_datas_the_residual_is_white_noise_at_its_level(matched):
    for fit in matched["fits"]:
        for ch in fit.channels:
            assert 0.9 < ch["rms_over_noise"] < 1.1, ch
        assert fit.record["cost"]["chi2_reduced"] == pytest.approx(1.0, abs=0.1)


def test_with_n_4_in_the_data_and_n_2_in_the_fit_the_intervals_hold_the_truth_in_18_of_20_seeds(mismatch):
    for name, count in mismatch["inside"].items():
        assert count >= 18, (name, count, [f.values[name] for f in mismatch["fits"]],
                             [f.standard_errors[name] for f in mismatch["fits"]])


def test_the_noise_alone_does_not_cover_a_truncated_model(mismatch):
    # the truncation biases EI and the payload by more than two of the noise's standard errors (the long-run
    # covariance included), the same in every seed, so the noise's intervals miss the truth in most seeds
    for name in ("arm.EI", "arm.mp"):
        errors = np.array([f.values[name] - TRUTH[name] for f in mismatch["fits"]])
        se = np.median([f.record["parameters"][name]["standard_error_noise"] for f in mismatch["fits"]])
        assert abs(errors.mean()) > 2 * se and np.all(np.sign(errors) == np.sign(errors.mean())), (name, errors, se)
        assert mismatch["noise_only"][name] < 10, mismatch["noise_only"]


def test_the_report_says_the_residual_shows_model_error_and_how_far_it_biases_the_estimates(mismatch):
    for fit in mismatch["fits"]:
        (gauge,) = fit.channels
        assert not gauge["white"]  # the misfit is visible in the residual
        check = fit.record["model_error"]
        assert check["done"] and check["richer_fits_better"] and check["modes"] == {"fitted": [2], "richer": [3, 4]}
        assert check["delta_chi2"] > check["threshold"]
        text = check["statement"]
        assert "noise only" in text and "the residual shows a misfit: strain_V" in text and "not white" in text
        assert f"Consider modes.n = {check['best_modes'][0]}" in text
        assert "model error (the truncation's bias, not noise)" in text and "Fitted with modes.n = 3 and 4" in text
        summary = fit.summary_lines()
        assert "model error:" in "\n".join(summary)
        # the gauge's strain is dimensionless: its line has no unit and no empty gap before the '='
        (line,) = [s for s in summary if s.startswith(f"{gauge['experiment']}/strain_V: rms residual")]
        assert re.match(r"\S+: rms residual [0-9.e+-]+ = [0-9.]+ × noise; ", line), line
        for k, name in enumerate(TRUTH):
            p = fit.record["parameters"][name]
            # the largest shift over the orders (n = 3, 4) is the model error, and enters the interval
            shifts = [o["values"][k] - p["value"] for o in check["orders"]]
            assert p["model_error"] == pytest.approx(max(map(abs, shifts)))
            assert p["value_richer_model"] == pytest.approx(check["orders"][-1]["values"][k])
            assert p["standard_error"] == pytest.approx(np.hypot(p["standard_error_noise"], p["model_error"]))
            assert name in text
    # the model error is of the size of the truncation's bias (the mean error over the seeds): enough to cover it,
    # not an interval made wide enough to hold anything (n = 3 overshoots n = 4: 1.6-1.8 × on EI and the payload,
    # and the largest shift is n = 3's)
    for name in TRUTH:
        bias = abs(np.mean([f.values[name] for f in mismatch["fits"]]) - TRUTH[name])
        model = np.median([f.record["parameters"][name]["model_error"] for f in mismatch["fits"]])
        se = np.median([f.record["parameters"][name]["standard_error_noise"] for f in mismatch["fits"]])
        assert 0.5 * bias < model < 5 * (bias + se), (name, bias, model, se)


def test_the_spread_of_the_estimates_is_the_noises_standard_error(matched, mismatch):
    # where the model is the data's, the spread of the estimates is the stated standard error, within the
    # sampling error of a standard deviation from 10 draws (±24 % at one sigma: a factor 1.5 either way is a
    # 1.7-sigma band; the seeds are fixed)
    for name in TRUTH:
        values = np.array([f.values[name] for f in matched["fits"]])
        stated = np.median([f.standard_errors[name] for f in matched["fits"]])
        assert 1 / 1.5 < values.std(ddof=1) / stated < 1.5, (name, values.std(ddof=1), stated)
    # with the truncated model the truncation moves every seed alike, the noise varies: EI's and the payload's
    # spread over 20 seeds is the white-noise standard error (±16 % at one sigma from 20 draws); ζ's is larger
    # (the model error's residual, twice the noise, makes the cost's curvature in ζ differ from JᵀJ's), and
    # the stated standard error, the model error in it, is never below the spread
    for name in TRUTH:
        values = np.array([f.values[name] for f in mismatch["fits"]])
        white = np.median([f.record["parameters"][name]["standard_error_white_noise"] for f in mismatch["fits"]])
        stated = np.median([f.standard_errors[name] for f in mismatch["fits"]])
        if name != "arm.damping_ratio":
            assert 1 / 1.5 < values.std(ddof=1) / white < 1.5, (name, values.std(ddof=1), white)
        assert values.std(ddof=1) < stated, (name, values.std(ddof=1), stated)


def test_docs_quote_this_coverage(matched, mismatch):
    noise_only = ", ".join(f"`{k}` {v}" for k, v in mismatch["noise_only"].items())
    check_or_write("coverage", f"the stated 95 % intervals hold the truth where the model is the data's in "
                               f"{_table(matched)} of 10 seeds, and with n = 4 in the data and n = 2 in the fit in "
                               f"{_table(mismatch)} of 20 seeds (the noise's intervals alone: {noise_only} of 20)")
