"""Input shaping: ZV/ZVD cancel a lightly damped mode's residual vibration (closed form and simulated), ZVD is
more robust than ZV, EI is the published closed form, shaped references are exact PPolys, and "auto" finds the
modes each axis of the arm excites."""

import json
import math
import re
import sys

import numpy as np
import pytest
from cli_checks import run_in_process
from scipy.integrate import solve_ivp

from flexarm.references import ShapedReference, StepReference
from flexarm.references.profiles import PPolyReference, trapezoid_ppoly
from flexarm.references.shaping import (Shaper, ei_shaper, insensitivity_width, residual_vibration, zv_shaper,
                                        zvd_shaper, zvdd_shaper)
from flexarm.scenarios import load_scenario

OMEGA, ZETA = 12.0, 0.02  # a lightly damped linear mode, rad/s


def _residual_amplitude(reference, omega, zeta, t_after):
    """Simulate x'' + 2ζωx' + ω²x = ω² ref(t) and return the vibration amplitude about the goal after t_after,
    from the state at t_after (exact for the free decay: sqrt(e² + ((e' + ζωe)/ω_d)²))."""
    wd = omega * math.sqrt(1 - zeta**2)
    breaks = np.unique(np.concatenate([[0.0], reference.to_ppoly()[0].x, [t_after]]))
    breaks = breaks[(breaks >= 0) & (breaks <= t_after)]
    y = np.zeros(2)
    for a, b in zip(breaks[:-1], breaks[1:]):  # integrate piece by piece: the input jumps at breakpoints
        if b <= a:
            continue
        sol = solve_ivp(lambda t, s: [s[1], omega**2 * (reference.position(t)[0] - s[0]) - 2 * zeta * omega * s[1]],
                        (a, b), y, rtol=1e-12, atol=1e-14, method="DOP853")
        y = sol.y[:, -1]
    e, ed = y[0] - 1.0, y[1]
    return math.hypot(e, (ed + zeta * omega * e) / wd)


@pytest.mark.parametrize("make", [zv_shaper, zvd_shaper])
def test_zv_and_zvd_leave_under_one_percent_of_the_unshaped_residual(make):
    shaper = make(OMEGA, ZETA)
    assert shaper.amplitudes.sum() == pytest.approx(1.0, abs=1e-15) and shaper.times[0] == 0.0
    # closed form (Singer & Seering): V at the design frequency
    assert residual_vibration(shaper, OMEGA, ZETA) < 1e-12
    # simulated: a unit step, shaped and not, on the mode; amplitudes compared at the same time after the end
    step = StepReference([1.0], initial=[0.0])
    shaped = ShapedReference(step, [shaper])
    t_after = shaper.duration + 0.3
    unshaped = _residual_amplitude(step, OMEGA, ZETA, t_after)
    # the step response 1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t) has the envelope e^{−ζωt}/√(1−ζ²)
    assert unshaped == pytest.approx(math.exp(-ZETA * OMEGA * t_after) / math.sqrt(1 - ZETA**2), rel=1e-6)
    assert _residual_amplitude(shaped, OMEGA, ZETA, t_after) <= 0.01 * unshaped


def test_zvd_sensitivity_curve_is_wider_than_zvs():
    zv, zvd, zvdd = zv_shaper(OMEGA), zvd_shaper(OMEGA), zvdd_shaper(OMEGA)
    w_zv, w_zvd, w_zvdd = (insensitivity_width(s, OMEGA) for s in (zv, zvd, zvdd))
    # undamped closed forms: V_ZV = |cos(πw/2)|, V_ZVD = cos²(πw/2), w = ω/ω_d, so V <= 5 % for |w − 1| below
    assert w_zv == pytest.approx(4 / math.pi * math.asin(0.05), rel=1e-6)
    assert w_zvd == pytest.approx(4 / math.pi * math.asin(math.sqrt(0.05)), rel=1e-6)
    assert w_zv < w_zvd < w_zvdd
    ratios = np.linspace(0.5, 1.5, 201)
    assert np.all(residual_vibration(zvd, ratios * OMEGA) <= residual_vibration(zv, ratios * OMEGA) + 1e-12)


def test_ei_is_the_closed_form_undamped_and_meets_its_conditions_damped():
    v = 0.05
    s = ei_shaper(OMEGA, 0.0, v)
    T = 2 * math.pi / OMEGA
    assert np.allclose(s.amplitudes, [(1 + v) / 4, (1 - v) / 2, (1 + v) / 4], atol=1e-15)
    assert np.allclose(s.times, [0, T / 2, T], atol=1e-15)
    d = ei_shaper(OMEGA, 0.1, v)
    assert residual_vibration(d, OMEGA, 0.1) == pytest.approx(v, abs=1e-9)
    h = 1e-5
    slope = (residual_vibration(d, OMEGA * (1 + h), 0.1) - residual_vibration(d, OMEGA * (1 - h), 0.1)) / (2 * h)
    assert abs(slope) < 1e-5
    assert insensitivity_width(d, OMEGA, 0.1) > insensitivity_width(zvd_shaper(OMEGA, 0.1), OMEGA, 0.1)


def test_two_modes_by_convolution_cancel_both():
    s = zv_shaper(10.0, 0.01).convolve(zvd_shaper(37.0, 0.0))
    assert s.times.size == 6 and s.amplitudes.sum() == pytest.approx(1.0)
    assert residual_vibration(s, 10.0, 0.01) < 1e-12 and residual_vibration(s, 37.0, 0.0) < 1e-12


def test_shaped_reference_is_the_sum_of_shifted_references_as_an_exact_ppoly():
    base = PPolyReference([trapezoid_ppoly(1.0, 2.0, 0.8, 2.0), trapezoid_ppoly(0.0, 0.5, 1.0, 4.0),
                           StepReference([0.5], initial=[0.0]).to_ppoly()[0]])
    shapers = [Shaper.identity(), zvd_shaper(37.7), zv_shaper(20.0, 0.05)]
    ref = ShapedReference(base, shapers)
    for t in np.linspace(-1.0, 3.0, 801):
        assert np.allclose(ref.position(t), ref.unshaped_sum(t), atol=1e-13, rtol=0)
        assert list(ref.position(t)) == [float(p(t)) for p in ref.to_ppoly()]
    assert ref.to_ppoly()[0] is base.to_ppoly()[0]  # an identity shaper leaves the axis alone
    assert list(ref.position(10.0)) == [2.0, 0.5, 0.5]
    assert ref.end_time == pytest.approx(max(base.end_time, 2 * math.pi / 37.7 + base.to_ppoly()[1].x[-2]), rel=1e-9)


@pytest.fixture(scope="module")
def fast_shaper_json():
    from flexarm.commands.shaper import shaper_design

    return json.loads(json.dumps(shaper_design(load_scenario("fast", ["shaper.type=zvd"]))))  # what --json prints


def test_auto_shaper_targets_the_mode_each_axis_excites(fast_shaper_json):
    axes = fast_shaper_json["axes"]
    # θ excites the first in-plane mode of the extended beam (undamped behind the leadscrew): ZVD on it
    theta = axes["theta"]
    assert len(theta["impulses"]) == 3
    assert theta["targeted"][0]["omega_rad_s"] == pytest.approx(37.72, abs=0.05)
    assert theta["targeted"][0]["zeta"] == pytest.approx(0.0, abs=1e-9)
    assert theta["excited_modes"][0]["dominant_state"].startswith("q11")
    # r excites no bending at the goal without gravity: not shaped, not delayed
    assert len(axes["r"]["impulses"]) == 1 and axes["r"]["duration_s"] == 0.0
    # the modal frequency is flexarm's own closed-loop one, equal to the clamped beam's at r = 2 m
    from flexarm.analysis.frequencies import natural_frequencies
    from flexarm.plant import FlexibleArm

    config = load_scenario("fast")
    w = natural_frequencies(FlexibleArm.from_config(config), (2.0, 0.5, 0.5))
    assert theta["targeted"][0]["omega_rad_s"] == pytest.approx(float(np.min(w)), rel=1e-6)


def test_shaper_command_writes_the_sensitivity_figure(tmp_path):
    # in this process (flexarm.cli.main, the console script's entry: exit status, stdout and stderr as a
    # subprocess's), not a second interpreter importing flexarm and python-control again
    out = run_in_process(["shaper", "base", "--set", "shaper.type=ei", "--set", "shaper.frequencies=[6.0]",
                          "--set", "shaper.frequency_unit=Hz", "--out", str(tmp_path)])
    assert out.returncode == 0, out.stderr
    assert "targets 37.70 rad/s (6.000 Hz)" in out.stdout
    assert (tmp_path / "sensitivity.png").stat().st_size > 10_000
    design = json.loads((tmp_path / "shaper.json").read_text())
    assert design["axes"]["phi"]["impulses"][1]["t_s"] == pytest.approx(1 / 12, rel=1e-6)


def test_an_axis_not_shaped_says_why(fast_shaper_json, capsys):
    """fast's φ step excites one mode, damped (ζ ≈ 0.3 by the servo) above shaper.max_damping: the printout
    and the JSON say so, with both numbers; r excites nothing; an axis left out of shaper.axes says that."""
    from flexarm.cli import main

    phi = fast_shaper_json["axes"]["phi"]
    top = phi["excited_modes"][0]
    assert len(phi["impulses"]) == 1 and top["share"] == 1.0 and top["zeta"] > 0.3
    assert top["not_shaped_because"] == f"damping ratio ζ {top['zeta']:.3g} > shaper.max_damping = 0.3"
    assert "shaper.max_damping = 0.3" in phi["not_shaped_because"]
    assert "excites no vibration" in fast_shaper_json["axes"]["r"]["not_shaped_because"]
    assert "not_shaped_because" not in fast_shaper_json["axes"]["theta"]
    assert main(["shaper", "fast", "--type", "zvd"]) == 0
    out = capsys.readouterr().out
    assert f"phi: not shaped (its strongest mode, {top['omega_rad_s']:.4g} rad/s" in out
    assert f"ζ {top['zeta']:.3g} > shaper.max_damping = 0.3)" in out
    assert "r: not shaped (the axis excites no vibration" in out
    # each residual is per unit step of its own axis's reference: mm per m of r, mm per rad of θ and φ
    per_axis = {a: re.split(r"\n  (?=\S)", out.split(f"\n  {a}: ")[1])[0] for a in ("r", "theta", "phi")}
    assert "mm/m " in per_axis["r"] and "mm/rad" not in per_axis["r"]
    assert "mm/rad" in per_axis["theta"] and "mm/rad" in per_axis["phi"] and "mm/unit" not in out
    # a higher threshold shapes it; an axis outside shaper.axes is not shaped, and says so
    assert main(["shaper", "fast", "--type", "zvd", "--set", "shaper.max_damping=0.5",
                 "--set", "shaper.axes=phi"]) == 0
    out = capsys.readouterr().out
    assert "phi: 3 impulses" in out and "theta: not shaped (theta is not in shaper.axes" in out
    assert "<- shaped" not in out.split("theta: not shaped")[1].split("phi:")[0]


def test_a_design_at_a_goal_without_a_finite_linear_model_is_refused_by_name():
    """reference.r = 1e300 (an LQR's or a shaper's goal linearization: an OverflowError traceback from the
    generated Jacobians) and arm.A2 = 1e300 (the shaper's closed loop with infinities: scipy's ValueError) are
    refused in one ParameterError naming the goal and what is out of range."""
    import re
    import warnings

    from flexarm.design.model import goal_linearization
    from flexarm.design.shaping import excited_modes
    from flexarm.errors import ParameterError
    from flexarm.plants import build_plant
    from flexarm.scenarios import load_scenario

    plant = build_plant(load_scenario("base"))
    for r in (1e300, 1e-300):
        with pytest.raises(ParameterError, match=rf"the arm held at its goal r = {re.escape(f'{r:g}')} m, θ = 0.5, φ = 0.5 rad "
                                                 r"\(reference.r, reference.theta, reference.phi\) has no finite"):
            goal_linearization(plant, (r, 0.5, 0.5))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # (the overflow is said once, not as RuntimeWarnings first)
        with pytest.raises(ParameterError, match="the closed loop of 'servo' held at its goal r = 2 m, .* no finite"):
            excited_modes(load_scenario("base", ["arm.A2=1e300", "solver.r_min=0.1"]))  # (auto r_min: 1e151 m)


def test_a_shaped_move_at_a_time_where_its_impulses_merge_is_refused_by_name(tmp_path, capsys):
    # reference.start = 1e300 s (or 1e15): every shifted breakpoint merged within 1e-12 of the time, an IndexError
    # traceback from shape_ppoly
    from flexarm.cli import main

    code = main(["run", "base", "--set", "shaper.type=zvd", "--set", "reference.start=1e15", "--set",
                 "solver.t_end=0.05", "--no-figures", "--quiet", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and "Traceback" not in err and [ln for ln in lines if "error" in ln] == lines[-1:], err
    assert "the shaped move reaches t = 1e+15 s, where the shaper's impulses" in lines[-1] and "reference.start" in err
