"""The fit does not stop silently in a wrong valley of the cost.

An oscillating response's cost has a valley per whole cycle of frequency error over the record: a ring-down of
the base arm at r = 2 m (1 s: its first bending mode at 6.0 Hz, the second at 38.7 Hz, from the linearized arm)
fitted for EI from a start 43 % too stiff (1600 N·m² for 1121.9: each frequency 19 % high, the first a cycle
and the second seven cycles off by the end) lands a local fit in a wrong valley.  The residual of
that fit stands far above the gauge's noise, so the global stage runs and the best of its fits is the truth;
with the global stage refused (``starts = 1``) the wrong valley is reported as such, never as a good fit.
The same record with outliers in it shows the robust loss (``soft_l1``) against the plain one.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.identification import identify
from flexarm.identification.data import read_table
from flexarm.identification.synthetic import write_csv
from identification_ringdown import HELD, record_ringdown, ringdown_spec

HOLD = HELD + ["initial.q1=[0.001, 0.0]", "arm.damping_ratio=0.01"]
TRUE_EI = 1121.9  # the scenario's: the model is the data's
NOISE = 1e-6


def _spec(start: float, fit: str = "", data: str = "tap.csv") -> str:
    return ringdown_spec(f'"arm.EI" = {{ bounds = [700.0, 2000.0], start = {start!r} }}',
                         f'strain_V = {{ column = "strain_V", unit = "1", noise = {NOISE!r} }}', HOLD,
                         data=data, fit='model_error = "none"\n' + fit)


@pytest.fixture(scope="module")
def tap(tmp_path_factory):
    folder = tmp_path_factory.mktemp("landscape")
    record_ringdown(folder, HOLD, {"strain_V": {"noise": NOISE}}, seed=2, t_end=1.0)
    return folder


def _fit(folder, name: str, text: str):
    path = folder / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    return identify(path, jacobian="serial", initial="scenario")


def test_a_start_in_a_wrong_valley_triggers_the_global_stage_which_finds_the_truth(tap):
    fit = _fit(tap, "auto", _spec(1600.0))
    strategy = fit.record["strategy"]
    first = fit.record["local_fits"][0]["end"]["arm.EI"]
    assert abs(first / TRUE_EI - 1) > 0.05  # the local fit from the start stopped in a wrong valley ...
    assert strategy["kind"] == "multi-start" and strategy["first_fit_noise_ratio"] > 2  # ... which was noticed
    assert fit.values["arm.EI"] == pytest.approx(TRUE_EI, rel=1e-3)
    assert abs(fit.values["arm.EI"] - TRUE_EI) < 4 * fit.standard_errors["arm.EI"]
    assert strategy["best_noise_ratio"] < 1.2 and "at the noise level" in strategy["note"]


def test_with_the_global_stage_refused_the_wrong_valley_is_reported_not_passed_off(tap):
    fit = _fit(tap, "single", _spec(1600.0, fit="starts = 1"))
    assert fit.record["strategy"]["kind"] == "single start"
    assert abs(fit.values["arm.EI"] / TRUE_EI - 1) > 0.05
    (gauge,) = fit.channels
    assert gauge["rms_over_noise"] > 2 and not gauge["at_noise_level"]
    assert "above the noise" in gauge["verdict"]
    assert fit.record["cost"]["chi2_reduced"] > 4


def test_the_robust_loss_keeps_outliers_from_pulling_the_estimate(tap):
    columns, _ = read_table(tap / "tap.csv")
    spiked = dict(columns)
    rng = np.random.default_rng(4)
    rows = rng.choice(spiked["t"].size, size=spiked["t"].size // 50, replace=False)  # 2 % of the samples
    spiked["strain_V"] = spiked["strain_V"].copy()
    spiked["strain_V"][rows] += 200 * NOISE * rng.choice([-1.0, 1.0], size=rows.size) * (1 + rng.random(rows.size))
    write_csv(tap / "spiked.csv", spiked)
    plain = _fit(tap, "plain", _spec(1150.0, data="spiked.csv"))
    robust = _fit(tap, "robust", _spec(1150.0, fit='loss = "soft_l1"', data="spiked.csv"))
    assert robust.record["loss"]["loss"] == "soft_l1"
    err = {k: abs(f.values["arm.EI"] - TRUE_EI) for k, f in (("plain", plain), ("robust", robust))}
    # soft_l1 keeps the estimate within a few of its standard errors of the truth; the plain loss is pulled
    # further (its residual, far above the noise, says so)
    assert err["robust"] < 4 * robust.standard_errors["arm.EI"]
    assert err["robust"] < err["plain"]
    assert plain.channels[0]["rms_over_noise"] > 5
