"""The stated 95 % intervals of ``flexarm identify`` hold: they contain the truth in at least 90 % of 20 noise
seeds, where the fit's model is the data's and where it is not (n = 4 modes in the data, n = 2 in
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

*The full set and the suite's subset.*  All 30 fits take ~25 s of CPU, too much for the suite's budget.  The
counts, spreads and biases above are therefore read from a record of the full set,
``tests/data/identification_coverage.json`` (every seed's estimates, standard errors, intervals, residual checks,
model-order study and summary; dated, with its commit and this file's experiment), and the default suite fits a
stratified subset of the seeds afresh (:func:`stratified_seeds`, a deterministic choice from the record: each
case's first seed, then the first seed of every outcome the full set shows — each parameter's stated and
noise-only intervals holding the truth or not — that the seeds so far do not), runs every seed's own checks on
those fits and checks that they are the record's (:func:`test_identify_gives_the_recorded_fits_now`): a change
that moves the fits fails there, and the record is then rewritten by the full set.  ``FLEXARM_COVERAGE=full``
fits every seed here instead and runs every test on those fits, compared with the record; with
``FLEXARM_WRITE_DOCS=1`` as well it rewrites the record (and the docs' quote)::

    FLEXARM_COVERAGE=full FLEXARM_WRITE_DOCS=1 python3 -m pytest -n 0 tests/test_identification_coverage.py
"""

from __future__ import annotations

import datetime
import json
import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from identification_docs_blocks import NUMBER, check_or_write
from identification_ringdown import HELD, record_ringdown, ringdown_spec

from flexarm.fileio import atomic_write_text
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


def _campaign(folder, case, seeds) -> list:
    """The truth's run and one fit (an :class:`~flexarm.identification.Identification`) per seed of ``seeds``,
    which begin with the first seed of the case: every later seed starts where that one's fit ended, so that a
    seed's fit is the same in a subset of the seeds as in all of them."""
    seeds = list(seeds)
    assert seeds[0] == case["seeds"][0], seeds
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
    for seed in seeds:
        noisy = synthetic_record(result, truth, {k: {"noise": v} for k, v in case["noise"].items()}, seed=seed)
        fits.append(fit(f"seed{seed}", noisy, start))
        start = [fits[0].values[k] for k in TRUTH]  # the later seeds start where the first one's fit ended
    return fits


# ---------------------------------------------------------------------------------------------- the record
#: What the record keeps of each fit's ``record["parameters"][name]``: everything the tests below read.
_PARAMETER_KEYS = ("value", "standard_error", "interval_95", "standard_error_noise", "interval_95_noise",
                   "standard_error_white_noise", "model_error", "value_richer_model")
#: ... of its ``record["model_error"]`` (the model-order study).
_CHECK_KEYS = ("done", "richer_fits_better", "delta_chi2", "threshold", "statement", "modes", "best_modes")


def _facts(seed: int, fit) -> dict:
    """What the tests below read of ``fit`` (one seed's :func:`identify`), as JSON: the estimates, standard errors
    and intervals, each parameter's noise and model-error parts, the channels' residual checks, χ²/(N−p), the
    model-order study (its statement and each order's estimates) and the summary's lines (the cost line, which
    holds the fit's CPU and wall time, left out)."""
    check = fit.record["model_error"]
    for k in TRUTH:  # the result's attributes are its record's (what the record keeps is what a user reads)
        p = fit.record["parameters"][k]
        assert (fit.values[k], fit.standard_errors[k], tuple(fit.intervals[k])) == (
            p["value"], p["standard_error"], tuple(p["interval_95"])), k
    return {
        "seed": int(seed),
        "parameters": {k: {key: fit.record["parameters"][k][key] for key in _PARAMETER_KEYS} for k in TRUTH},
        "channels": [{key: ch[key] for key in ("experiment", "channel", "rms_over_noise", "white")}
                     for ch in fit.channels],
        "chi2_reduced": fit.record["cost"]["chi2_reduced"],
        "model_error": {**{key: check[key] for key in _CHECK_KEYS if key in check},
                        "orders": [{"values": [float(v) for v in o["values"]]} for o in check.get("orders", [])]},
        "summary": [line for line in fit.summary_lines() if not line.startswith("cost ")],
    }


class Recorded:
    """A fit as the record keeps it (:func:`_facts`), read as the tests read an
    :class:`~flexarm.identification.Identification`: ``values``, ``standard_errors``, ``intervals`` (tuples),
    ``channels``, ``record`` (its ``parameters``, ``cost``'s χ²/(N−p), ``model_error``) and ``summary_lines()``."""

    def __init__(self, facts: dict):
        self.facts = facts
        self.seed = facts["seed"]
        parameters = facts["parameters"]
        self.values = {k: p["value"] for k, p in parameters.items()}
        self.standard_errors = {k: p["standard_error"] for k, p in parameters.items()}
        self.intervals = {k: tuple(p["interval_95"]) for k, p in parameters.items()}
        self.channels = facts["channels"]
        self.record = {"parameters": parameters, "cost": {"chi2_reduced": facts["chi2_reduced"]},
                       "model_error": facts["model_error"]}

    def summary_lines(self) -> list:
        return list(self.facts["summary"])


def _design(case) -> dict:
    """The experiment of ``case`` as the record states it (a record of another experiment is stale)."""
    return {"truth": TRUTH, "parameters": PARAMETERS, "noise": case["noise"], "seeds": list(case["seeds"]),
            "t_end": case["t_end"], "truth_modes": case["truth_modes"], "fit": case.get("fit", ""),
            "channels": case["channels"]}


#: The recorded full campaign: every seed of both cases, written by the full run (module docstring).
RECORD = Path(__file__).resolve().parent / "data" / "identification_coverage.json"
CASES = {"matched": MATCHED, "mismatch": MISMATCH}
#: ``FLEXARM_COVERAGE=full``: every seed fitted here, as in the record; otherwise the stratified subset.
FULL = os.environ.get("FLEXARM_COVERAGE") == "full"
WRITE = os.environ.get("FLEXARM_WRITE_DOCS") == "1"
HOW = ("FLEXARM_COVERAGE=full FLEXARM_WRITE_DOCS=1 python3 -m pytest -n 0 tests/test_identification_coverage.py "
       "rewrites it")


def _read_record() -> dict:
    assert RECORD.exists(), f"{RECORD} is missing: {HOW}"
    return json.loads(RECORD.read_text(encoding="utf-8"))


def _holds(interval, value) -> bool:
    return interval[0] <= value <= interval[1]


def _outcomes(facts: dict) -> set:
    """(parameter, whether the stated interval holds the truth, whether the noise's alone does) of one fit."""
    p = facts["parameters"]
    return {(k, _holds(p[k]["interval_95"], v), _holds(p[k]["interval_95_noise"], v)) for k, v in TRUTH.items()}


def stratified_seeds(case_facts: list) -> list:
    """The seeds of a case that the default suite fits (a deterministic choice from the record's fits, no random
    draw): the first (every later seed starts where its fit ended), then, in seed order, the first seed of
    every outcome the full set shows and the seeds so far do not: for each parameter, whether the stated
    interval holds the truth and whether the noise's alone does (where the model is the data's, ζ's interval
    missing the truth in one seed of ten; with the truncated model the noise's intervals holding it in a few
    seeds and missing it in most)."""
    chosen, seen = [case_facts[0]["seed"]], _outcomes(case_facts[0])
    for f in case_facts[1:]:
        new = _outcomes(f) - seen
        if new:
            chosen.append(f["seed"])
            seen |= new
    return chosen


def _counts(fits) -> dict:
    inside = {k: sum(_holds(f.intervals[k], v) for f in fits) for k, v in TRUTH.items()}
    noise_only = {k: sum(_holds(f.record["parameters"][k]["interval_95_noise"], v) for f in fits)
                  for k, v in TRUTH.items()}
    return {"inside": inside, "noise_only": noise_only, "fits": fits}


@pytest.fixture(scope="module")
def live(tmp_path_factory) -> dict:
    """Case -> the fits made here, as :func:`_facts`: every seed with ``FLEXARM_COVERAGE=full`` (and, with
    ``FLEXARM_WRITE_DOCS=1`` too, written as the record, dated), else the stratified subset of the record's
    seeds (:func:`stratified_seeds`)."""
    if FULL:
        seeds = {name: list(case["seeds"]) for name, case in CASES.items()}
    else:
        recorded = _read_record()
        seeds = {name: stratified_seeds(recorded["cases"][name]["fits"]) for name in CASES}
    out = {name: [_facts(seed, fit) for seed, fit in
                  zip(seeds[name], _campaign(tmp_path_factory.mktemp(name), case, seeds[name]))]
           for name, case in CASES.items()}
    if FULL and WRITE:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=RECORD.parent).stdout.strip()
        record = {"written_by": HOW.replace(" rewrites it", ""),
                  "date": f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC", "commit": commit,
                  "cases": {name: {"design": _design(case), "fits": out[name]} for name, case in CASES.items()}}
        atomic_write_text(RECORD, json.dumps(record, indent=1, ensure_ascii=False) + "\n")
    return out


@pytest.fixture(scope="module")
def campaigns(live) -> dict:
    """Case -> every seed's fit (:class:`Recorded`) with the intervals' counts: the fits made here with
    ``FLEXARM_COVERAGE=full``, else the record's, which :func:`test_identify_gives_the_recorded_fits_now` checks
    against the subset fitted here."""
    facts = live if FULL else {name: _read_record()["cases"][name]["fits"] for name in CASES}
    return {name: _counts([Recorded(f) for f in facts[name]]) for name in CASES}


@pytest.fixture(scope="module")
def matched(campaigns):
    return campaigns["matched"]


@pytest.fixture(scope="module")
def mismatch(campaigns):
    return campaigns["mismatch"]


def _table(campaign) -> str:
    return ", ".join(f"`{k}` {campaign['inside'][k]}" for k in TRUTH)


def _no_model_error_seen(fit):
    """Where the model is the data's, the model-order check sees no model error: the stated intervals are the
    noise's."""
    check = fit.record["model_error"]
    assert check["done"] and not check["richer_fits_better"], check["statement"]
    assert check["delta_chi2"] < check["threshold"]
    assert "no sign" in check["statement"]
    assert fit.intervals == {k: tuple(fit.record["parameters"][k]["interval_95_noise"]) for k in TRUTH}


def _residual_is_the_noise(fit):
    for ch in fit.channels:
        assert 0.9 < ch["rms_over_noise"] < 1.1, ch
    assert fit.record["cost"]["chi2_reduced"] == pytest.approx(1.0, abs=0.1)


def test_where_the_model_is_the_datas_the_intervals_hold_the_truth_in_9_of_10_seeds(matched):
    for name, count in matched["inside"].items():
        assert count >= 9, (name, count, [f.values[name] for f in matched["fits"]])
    for fit in matched["fits"]:
        _no_model_error_seen(fit)


def test_where_the_model_is_the_datas_the_residual_is_white_noise_at_its_level(matched):
    for fit in matched["fits"]:
        _residual_is_the_noise(fit)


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


def _the_report_says_the_truncation_biases_the_estimates(fit):
    """With n = 4 in the data and n = 2 in the fit: the residual shows the misfit, the model-order study's
    statement and the summary say so, and the model error enters each standard error and interval."""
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


def test_the_report_says_the_residual_shows_model_error_and_how_far_it_biases_the_estimates(mismatch):
    for fit in mismatch["fits"]:
        _the_report_says_the_truncation_biases_the_estimates(fit)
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


def test_the_record_is_every_seed_of_this_experiment_dated():
    """The record the counts above are read from in the default suite: a full run of this file's experiment (its
    truth, parameters, noise, seeds, durations, model orders and channels, as this file states them now), every
    seed of both cases, dated, with the commit it was written at."""
    record = _read_record()
    assert re.fullmatch(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC", record["date"]) and record["commit"], record["date"]
    for name, case in CASES.items():
        assert record["cases"][name]["design"] == json.loads(json.dumps(_design(case))), f"{name}: stale, {HOW}"
        assert [f["seed"] for f in record["cases"][name]["fits"]] == list(case["seeds"])


def _same_words(a: str, b: str) -> bool:
    return NUMBER.sub("#", a) == NUMBER.sub("#", b)


def _agrees(made: dict, kept: dict) -> None:
    """One seed's fit made here (``made``, :func:`_facts`) is the record's (``kept``): every estimate, standard
    error, interval end, model error and order's estimate within 0.05 of the noise's standard error of its
    parameter (each is fixed by the fit far more closely: SciPy's ftol of 1e-8 of a cost of ~300, χ²/2, stops
    within ~0.003 standard errors of the optimum, and another CPU's last bits move it less), an interval holding
    the truth in both or in neither wherever the truth is further from its end than that; χ² (reduced and the
    order study's drop) to 0.05 (a twentieth of one parameter's χ² unit), the rms residuals to 0.1 %, the
    verdicts exactly, and the statement and summary in the same words (their numbers are the ones compared)."""
    assert made["seed"] == kept["seed"]
    for k, v in TRUTH.items():
        a, b = made["parameters"][k], kept["parameters"][k]
        tol = 0.05 * b["standard_error_noise"]
        for key in _PARAMETER_KEYS:
            if key.startswith("interval"):
                assert np.allclose(a[key], b[key], rtol=0, atol=tol), (k, key, a[key], b[key])
                if min(abs(v - b[key][0]), abs(v - b[key][1])) > tol:
                    assert _holds(a[key], v) == _holds(b[key], v), (k, key, a[key], b[key])
            elif b[key] is None:
                assert a[key] is None, (k, key, a[key])
            else:
                assert abs(a[key] - b[key]) <= tol, (k, key, a[key], b[key])
        for o, q in zip(made["model_error"]["orders"], kept["model_error"]["orders"], strict=True):
            i = list(TRUTH).index(k)
            assert abs(o["values"][i] - q["values"][i]) <= tol, (k, o, q)
    assert [(c["experiment"], c["channel"], c["white"]) for c in made["channels"]] == \
        [(c["experiment"], c["channel"], c["white"]) for c in kept["channels"]]
    assert np.allclose([c["rms_over_noise"] for c in made["channels"]],
                       [c["rms_over_noise"] for c in kept["channels"]], rtol=1e-3, atol=0)
    assert made["chi2_reduced"] == pytest.approx(kept["chi2_reduced"], abs=0.05)
    a, b = made["model_error"], kept["model_error"]
    assert {k: a[k] for k in ("done", "richer_fits_better", "modes", "best_modes")} == \
        {k: b[k] for k in ("done", "richer_fits_better", "modes", "best_modes")}
    assert a["delta_chi2"] == pytest.approx(b["delta_chi2"], abs=0.05)
    assert a["threshold"] == pytest.approx(b["threshold"], rel=1e-9)
    assert _same_words(a["statement"], b["statement"]), (a["statement"], b["statement"])
    assert len(made["summary"]) == len(kept["summary"])
    assert all(_same_words(x, y) for x, y in zip(made["summary"], kept["summary"])), (made["summary"], kept["summary"])


def test_identify_gives_the_recorded_fits_now(live):
    """The seeds fitted here (the stratified subset, or every seed with ``FLEXARM_COVERAGE=full``) pass each seed's
    checks above and are the record's fits of those seeds (:func:`_agrees`): the counts, spreads and biases the
    tests above read from the record are what this code gives."""
    record = _read_record()
    for name, made in live.items():
        kept = {f["seed"]: f for f in record["cases"][name]["fits"]}
        for facts in made:
            fit = Recorded(facts)
            if name == "matched":
                _no_model_error_seen(fit)
                _residual_is_the_noise(fit)
            else:
                _the_report_says_the_truncation_biases_the_estimates(fit)
            _agrees(facts, kept[facts["seed"]])
    # the seeds fitted here show every outcome of the full set (each parameter's stated and noise-only
    # intervals holding the truth or not), in both cases, from the first seed on
    for name, made in live.items():
        assert made[0]["seed"] == CASES[name]["seeds"][0]
        assert set().union(*map(_outcomes, made)) == set().union(*map(_outcomes, record["cases"][name]["fits"]))
