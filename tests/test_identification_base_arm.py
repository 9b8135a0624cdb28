"""``flexarm identify`` on the base arm: synthetic truth with honest noise, identified with the default model.

The data: the report's base run (r 1 → 2 m, θ and φ 0 → 0.5 rad, the servo, gravity) of an arm the fit is not
told (EI = 1050 N·m² instead of 1121.9, payload 0.085 kg instead of 0.07, damping ratio 0.02 instead of 0), 4 s of it, and
that is richer than the fit's model: n = 4 assumed modes per direction (the fit has the default n = 2).  It is
recorded as a logger would, at 1 kHz: encoders quantized to 1 µm and 10 µrad (the fit is told their noise,
q/√12), one root strain gauge with 1 µε of white noise (high-passed at 1 Hz alike in data and model: a 2-mode
model's root curvature under the static sag is off by more than the gauge's noise, its vibration is not), a tip
accelerometer with 0.01 m/s² of noise (recorded, not fitted), and the efforts the servo applied, which the fit
replays open loop.  The fit starts where the data say (the ring-down frequency against the frequency map).

Asserted: EI within 1 %, payload within 2 %, damping ratio within 10 %, and each stated 95 % interval (the
noise's and the model error's: the fit repeated with n = 3 and 4) holding the truth; the residual at the noise; the outputs
(fit.json, identified.toml, figures, one self-contained identify.html); and the round trip: ``flexarm run
identified.toml`` reproduces the measured signals to the residual fit.json reports.  The experiment is
:func:`flexarm.identification.synthetic.base_arm_experiment`, the one of the README's example and of
benchmarks/bench_identification.py; docs/identification.md quotes this test's estimates (checked below).
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from identification_docs_blocks import check_or_write, rounded_alike
from scipy.signal import butter, sosfiltfilt

from flexarm.cli import main
from flexarm.identification import identify
from flexarm.identification.channels import simulated_channels
from flexarm.identification.study import FIT_JSON_KEYS, fit_json_table_markdown
from flexarm.identification.synthetic import BASE_ARM_TRUTH, base_arm_experiment
from flexarm.results import load_run
from flexarm.scenarios import load_scenario

# what the figures are is checked here, not their pixels or size (tests/conftest.py: coarse_figures)
pytestmark = pytest.mark.usefixtures("coarse_figures")


TRUTH = BASE_ARM_TRUTH
#: The record's length, s: the servo's move has settled and the vibration decayed several times (1/(ζω) ≈ 1.3 s)
#: by 4 s; the benchmark fits 10 s of the same experiment.
T_END = 4.0


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    folder = tmp_path_factory.mktemp("base_arm")
    spec = base_arm_experiment(folder, seed=7, t_end=T_END)  # move.csv and spec.toml: what a user of a real arm would have
    fit = identify(spec, out=folder / "out", jacobian="serial")
    return folder, fit


def test_ei_payload_and_damping_ratio_are_identified_within_1_2_and_10_percent(identified):
    _, fit = identified
    assert fit.values["arm.EI"] == pytest.approx(TRUTH["arm.EI"], rel=0.01)
    assert fit.values["arm.mp"] == pytest.approx(TRUTH["arm.mp"], rel=0.02)
    assert fit.values["arm.damping_ratio"] == pytest.approx(TRUTH["arm.damping_ratio"], rel=0.10)
    assert fit.non_identifiable == []
    assert all(p["identifiable"] for p in fit.record["parameters"].values())
    for name, value in TRUTH.items():
        lo, hi = fit.intervals[name]
        assert lo <= value <= hi, (name, fit.record["parameters"][name])
    # the truncation's bias of EI is beyond the noise's interval: the model error (n = 3, 4) is what covers it
    p = fit.record["parameters"]["arm.EI"]
    assert not p["interval_95_noise"][0] <= TRUTH["arm.EI"] <= p["interval_95_noise"][1]
    assert p["model_error"] > p["standard_error_noise"] and "model error" in fit.record["model_error"]["statement"]


def test_docs_quote_these_estimates(identified):
    from flexarm.identification.report import estimates_markdown

    _, fit = identified
    # the table prints each estimate, its model error and intervals to its noise's standard error's first digit:
    # the fit stops at a cost change of 1e-8 of itself (χ² ≈ N), which leaves an estimate within
    # √(1e-8 χ²) ≈ 1 % of that standard error, so another CPU's last bits tip at most a rounding of the last
    # digit, and an estimate that moves by one standard error shows
    chi2 = fit.record["cost"]["chi2"]
    assert (1e-8 * chi2) ** 0.5 < 0.05, chi2
    check_or_write("base-arm-estimates", estimates_markdown(fit, TRUTH), agree=rounded_alike)


def test_the_start_comes_from_the_ring_down_against_the_frequency_map(identified):
    _, fit = identified
    start = fit.record["parameters"]["arm.EI"]
    assert "ring-down of strain_V" in start["start_from"] and "frequency map" in start["start_from"]
    # the measured frequency in rad/s with Hz beside it, f = ω/2π within the rounding of both 4-digit values
    w, f = map(float, re.search(r": ([\d.]+) rad/s \(([\d.]+) Hz\), ζ", start["start_from"]).groups())
    assert abs(f - w / (2 * math.pi)) <= 5e-4 * (f + w / (2 * math.pi))
    # the frequency alone puts EI within 10 % (a start, not the answer): the scenario's 1121.9 is 7 % off
    assert start["start"] == pytest.approx(TRUTH["arm.EI"], rel=0.10)
    assert fit.record["strategy"]["kind"] == "single start"


def test_the_residual_of_every_channel_is_at_its_noise(identified):
    _, fit = identified
    for ch in fit.channels:
        # the model has 2 modes, the data 4: within 10 % of the noise, and said so per channel
        assert 0.85 < ch["rms_over_noise"] < 1.1, ch
        assert ch["verdict"]
    assert fit.record["cost"]["chi2_reduced"] < 1.1


def test_fit_json_holds_the_estimates_their_uncertainty_and_how_the_fit_went(identified):
    folder, fit = identified
    record = json.loads((folder / "out" / "fit.json").read_text(encoding="utf-8"))
    for name in TRUTH:
        p = record["parameters"][name]
        assert p["interval_95"][0] < p["value"] < p["interval_95"][1]
        assert p["standard_error"] > 0 and np.isfinite(p["standard_error"])
    corr = np.array(record["correlation"]["matrix"])
    assert corr.shape == (3, 3) and np.allclose(np.diag(corr), 1.0) and np.allclose(corr, corr.T)
    assert record["iterations"] >= 1 and record["runs"]["total"] >= 4 * record["iterations"]
    assert record["cost"]["final"] <= record["cost"]["initial"]
    assert [c["channel"] for c in record["channels"]] == ["r", "theta", "phi", "strain_V"]
    assert record["channels"][0]["unit"] == "m" and record["channels"][3]["unit"] == ""
    assert record["history"][-1]["cost"] == pytest.approx(record["cost"]["final"], rel=1e-6)


def test_the_docs_table_of_fit_json_names_every_key_the_file_has(identified):
    """docs/identification.md's table of fit.json left keys out (name, failures, loss, most entries' own keys): it is
    generated from FIT_JSON_KEYS, which names every key of the written file in its order, and each key of their
    entries (a parameter's, a channel's, a model order's, ...) in its row."""
    folder, _ = identified
    record = json.loads((folder / "out" / "fit.json").read_text(encoding="utf-8"))
    assert list(record) == list(FIT_JSON_KEYS)
    for key, value in record.items():
        if key == "parameters":  # keyed by the parameters' names
            entries = list(value.values())
        elif key == "noise_reestimated":  # keyed by "experiment/channel"
            entries = list(value.values())
        elif isinstance(value, list):
            entries = value
        else:
            entries = [value]
        if key == "model_error":
            entries = entries + value["orders"] + [value["modes"]]
        named = {k for e in entries if isinstance(e, dict) for k in e}
        if key in ("local_fits", "files"):  # start/end and sha256 are keyed by parameter and file names
            named -= set(record["parameters"]) | set(record["files"]["written"])
        missing = sorted(k for k in named if f"`{k}`" not in FIT_JSON_KEYS[key])
        assert not missing, (key, missing)


def test_the_docs_table_of_fit_json_is_current():
    check_or_write("fit-json-keys", fit_json_table_markdown())


def test_identify_html_is_one_self_contained_page(identified):
    folder, _ = identified
    page = (folder / "out" / "identify.html").read_text(encoding="utf-8")
    assert page.count("data:image/png;base64,") >= 6  # four channels, cost, correlation
    assert not re.search(r'(src|href)="(?!data:|#)', page)  # nothing to fetch
    for text in ("arm.EI", "arm.mp", "arm.damping_ratio", "95 % interval", "strain_V", "single start"):
        assert text in page


def test_flexarm_run_identified_toml_reproduces_the_measured_signals_to_the_reported_residual(identified, tmp_path):
    folder, fit = identified
    out = tmp_path / "rerun"
    assert main(["run", str(folder / "out" / "identified.toml"), "--out", str(out), "--no-figures"]) == 0
    result = load_run(out)
    config = load_scenario(folder / "out" / "identified.toml")
    assert config.arm.EI == fit.values["arm.EI"] and config.arm.mp == fit.values["arm.mp"]
    # it describes itself as the identified arm, not with the scenario's "standard parameters"
    assert config.description.startswith("experiment move of ") and "arm.EI, arm.mp, arm.damping_ratio" in \
        config.description and "standard parameters" not in config.description
    sim = simulated_channels(result, config, ["r", "theta", "phi", "strain_V"])
    measured = np.genfromtxt(folder / "move.csv", delimiter=",", names=True)
    assert np.allclose(result.t, measured["t"], atol=1e-12)
    data = {"r": measured["r"] * 1e-3, "theta": measured["theta"], "phi": measured["phi"],
            "strain_V": measured["gauge"] * 1e-6}
    sos = butter(2, 1.0, btype="highpass", fs=1000.0, output="sos")  # the spec's high-pass of the gauge
    for ch in fit.channels:
        name = ch["channel"]
        a, b = sim[name], data[name]
        if name == "strain_V":
            a, b = sosfiltfilt(sos, a), sosfiltfilt(sos, b)
        rms = float(np.sqrt(np.mean((a - b) ** 2)))
        assert rms == pytest.approx(ch["rms"], rel=1e-6), name
