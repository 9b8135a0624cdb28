"""What the data cannot separate is reported as such, with the reason and the experiment that would separate it.

One low-amplitude experiment: the base arm held at r = 2 m without gravity, its beam released from a 0.2 mm
deflection, ringing for 2 s, read by one root strain gauge (1 µε noise).  Its frequency is set by the stiffness
over the mass, √(EI/ρA) with the payload's share, so EI and the density ρ fitted together are one combination,
not two numbers; EI alone (ρ known) is one confident number.  A parameter the ring-down does not feel at all
(beam 1's mass: the leadscrews hold θ) is named as such.
"""

from __future__ import annotations

import json

import pytest

from flexarm.identification import identify
from flexarm.identification.modal import predicted_modes
from flexarm.scenarios import load_scenario
from identification_ringdown import HELD, record_ringdown, ringdown_spec

# what the figures are is checked here, not their pixels or size (tests/conftest.py: coarse_figures)
pytestmark = pytest.mark.usefixtures("coarse_figures")

HOLD = HELD + ["arm.g=0", "initial.q1=[0.0002, 0.0]", "arm.damping_ratio=0.01"]
TRUTH = {"arm.EI": 1121.9, "arm.rho": 2707.0}


def _spec(parameters: str) -> str:
    return ringdown_spec(parameters, 'strain_V = { column = "strain_V", unit = "1", noise = 1e-6 }', HOLD)


@pytest.fixture(scope="module")
def tap(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tap")
    record_ringdown(folder, HOLD, {"strain_V": {"noise": 1e-6}}, seed=3, t_end=2.0)
    return folder


def _fit(folder, name, parameters, out=None):
    path = folder / f"{name}.toml"
    path.write_text(_spec(parameters), encoding="utf-8")
    return identify(path, out=out, initial="scenario", jacobian="serial")


def test_ei_with_rho_from_one_low_amplitude_experiment_is_reported_as_one_combination(tap):
    fit = _fit(tap, "pair", '"arm.EI" = { bounds = [500.0, 2000.0] }\n"arm.rho" = { bounds = [1500.0, 4000.0] }',
               out=tap / "out")
    (issue,) = fit.non_identifiable
    assert issue["parameters"] == ["arm.EI", "arm.rho"] and issue["kind"] == "correlated"
    assert abs(issue["correlation"]) > 0.95
    # not two confident numbers: both flagged, in fit.json and in the report
    record = json.loads((tap / "out" / "fit.json").read_text(encoding="utf-8"))
    assert not record["parameters"]["arm.EI"]["identifiable"] and not record["parameters"]["arm.rho"]["identifiable"]
    assert "not identifiable" in "\n".join(fit.summary_lines())
    page = (tap / "out" / "identify.html").read_text(encoding="utf-8")
    assert "What the data cannot separate" in page and "F_c" in page
    # the reason: what the data do fix, EI over a power of ρ near 1 (the payload takes a share of the modal mass)
    combo = issue["combination"]
    assert -1.1 < combo["exponent"] < -0.6
    assert "the data fix arm.EI/arm.rho" in issue["reason"]
    # ... and what they fix is the physics: along the valley (curved: the payload's share of the modal mass
    # changes with ρ) the first bending frequency stays the truth's, though EI and ρ are far from it
    at = {k: predicted_modes(load_scenario("base", HOLD + [f"{k}={v!r}" for k, v in values.items()]), 2.0)[0]
          for k, values in (("estimate", fit.values), ("truth", TRUTH))}
    # (ω ∝ √(the combination): the frequency's relative error is half the combination's)
    assert at["estimate"]["frequency_hz"] == pytest.approx(at["truth"]["frequency_hz"],
                                                           rel=3 * 0.5 * combo["relative_error"])
    assert abs(fit.values["arm.EI"] / TRUTH["arm.EI"] - 1) > 0.05
    # the experiment that would separate them weighs the beam: a move of r with its force logged
    assert "F_c" in issue["separating_experiment"] and "r" in issue["separating_experiment"]


def test_ei_alone_from_the_same_experiment_is_one_confident_number(tap):
    fit = _fit(tap, "alone", '"arm.EI" = { bounds = [500.0, 2000.0] }')
    assert fit.non_identifiable == []
    lo, hi = fit.intervals["arm.EI"]
    assert lo < TRUTH["arm.EI"] < hi
    assert fit.standard_errors["arm.EI"] < 1e-3 * TRUTH["arm.EI"]


def test_a_parameter_the_data_do_not_depend_on_is_named(tap):
    fit = _fit(tap, "m1", '"arm.EI" = { bounds = [500.0, 2000.0] }\n"arm.m1" = { bounds = [0.1, 2.0] }')
    issues = {tuple(i["parameters"]): i for i in fit.non_identifiable}
    assert ("arm.m1",) in issues and issues[("arm.m1",)]["kind"] == "insensitive"
    assert fit.record["parameters"]["arm.EI"]["identifiable"]
    assert not fit.record["parameters"]["arm.m1"]["identifiable"]


def test_a_second_ring_down_at_another_extension_does_not_separate_ei_and_rho(tap):
    # the payload's share of the modal mass changes with r, and with it the combination each ring-down fixes,
    # but too little to tell EI from ρ (EI/ρ^0.67 at both): the joint fit of r = 2 m and 1.2 m is still one
    # combination, and the advice is the experiment that does weigh the beam (a move of r with F_c logged)
    near = ["initial.r=1.2", "reference.r=1.2"] + HOLD[2:]
    record_ringdown(tap, near, {"strain_V": {"noise": 1e-6}}, seed=4, t_end=1.0, data="near.csv")
    channel = 'strain_V = { column = "strain_V", unit = "1", noise = 1e-6 }'
    pair = '"arm.EI" = { bounds = [500.0, 2000.0] }\n"arm.rho" = { bounds = [1500.0, 4000.0] }'
    text = ringdown_spec(pair, channel, HOLD, name="far")
    second = ringdown_spec(pair, channel, near, data="near.csv", name="near")
    path = tap / "two.toml"
    path.write_text(text[:text.index("[fit]")] + second[second.index("[[experiment]]"):], encoding="utf-8")
    fit = identify(path, initial="scenario", jacobian="serial")
    assert [e["name"] for e in fit.record["experiments"]] == ["far", "near"]  # fitted jointly
    (issue,) = fit.non_identifiable
    assert issue["parameters"] == ["arm.EI", "arm.rho"] and abs(issue["correlation"]) > 0.99  # (docs say so)
    assert "F_c" in issue["separating_experiment"] and "two or more extensions" not in issue["separating_experiment"]


@pytest.mark.parametrize("weak_scale, undetermined", [(1e-4, True), (1.0, False)])
def test_a_parameter_the_data_barely_depend_on_is_undetermined_whatever_its_correlations(weak_scale, undetermined):
    """A linear model y = a f + b g with unit noise, f and g orthogonal (no correlation to flag), g scaled by
    weak_scale: b's standard error is 1/(weak_scale |g|) (closed form), at weak_scale 1e-4 its 95 % interval is
    hundreds of times wider than its bounds [-1, 1] and b is reported as undetermined, with the experiment for
    an offset; at weak_scale 1 it is determined.  Without bounds the correlations and the sensitivity alone say
    nothing (the case of an encoder's offset read at the start, whose correlation follows the data's last bits)."""
    import numpy as np

    from flexarm.identification.identifiability import diagnose
    from flexarm.identification.uncertainty import Uncertainty

    n = 1000
    t = np.linspace(0.0, 1.0, n)
    f, g = np.ones(n), np.sin(2 * np.pi * 5 * t) * weak_scale  # orthogonal on the grid's whole periods
    v = np.random.default_rng(3).standard_normal(n)
    unc = Uncertainty(np.column_stack([f, g]), v, [1.0, 0.0])
    se_b = 1.0 / np.linalg.norm(g)
    assert unc.standard_errors[1] == pytest.approx(se_b, rel=0.2)  # (the sandwich's estimate of a white residual)
    assert abs(unc.correlation[0, 1]) < 0.1
    names = ["arm.EI", "sensors.encoder_offset_theta"]
    assert diagnose(names, unc.x, unc) == []
    issues = diagnose(names, unc.x, unc, bounds=[(0.0, 10.0), (-1.0, 1.0)])
    if undetermined:
        assert [(i["parameters"], i["kind"]) for i in issues] == [(["sensors.encoder_offset_theta"], "undetermined")]
        assert "known position" in issues[0]["separating_experiment"]
        assert "wider than its bounds [-1, 1]" in issues[0]["reason"]
    else:
        assert issues == []
