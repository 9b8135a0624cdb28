"""Per-run metrics against synthetic responses with closed-form answers."""

import math

import numpy as np
import pytest
from scipy.special import lambertw

from flexarm.analysis.metrics import MetricSettings, metric_names, metric_unit, run_metrics, settling_time
from flexarm.errors import ParameterError
from flexarm.results import SimulationResult


def synthetic(t, axes, tip_V=None, tip_W=None, status="completed", stats=None):
    data = {"t": t, **axes}
    data["tip_V"] = np.zeros_like(t) if tip_V is None else tip_V
    data["tip_W"] = np.zeros_like(t) if tip_W is None else tip_W
    units = {k: "m" for k in data}
    return SimulationResult(data=data, units=units, status=status, message="", solver_stats=stats or {},
                            metadata={"coordinates": ["r", "theta", "phi"]})


def test_first_order_step_settles_at_tau_ln50():
    tau = 0.7
    t = np.linspace(0.0, 10.0, 20001)
    x = 1.0 + 1.0 * (1 - np.exp(-t / tau))  # r from 1 to 2 m
    assert settling_time(t, x, 2.0, 0.02) == pytest.approx(tau * math.log(50), rel=1e-6)


def test_critically_damped_step_settling_time_is_the_lambert_w_solution():
    # x = 1 − (1 + ωt) e^{−ωt}; (1 + ωt) e^{−ωt} = 0.02  <=>  ωt = −1 − W_{−1}(−0.02/e)
    omega = 4.0
    t = np.linspace(0.0, 5.0, 50001)
    x = 1 - (1 + omega * t) * np.exp(-omega * t)
    exact = float(np.real(-1 - lambertw(-0.02 / math.e, -1))) / omega
    res = synthetic(t, {"r": x, "theta": x, "phi": x})
    m = run_metrics(res, reference={"r": 1.0, "theta": 1.0, "phi": 1.0})
    assert m["settling_time_r"] == pytest.approx(exact, rel=1e-6)
    assert m["overshoot_r"] == 0.0
    assert m["move_end_time"] == pytest.approx(exact, rel=1e-6)


def test_underdamped_overshoot_is_the_closed_form():
    zeta, omega = 0.3, 5.0
    wd = omega * math.sqrt(1 - zeta**2)
    t = np.linspace(0.0, 8.0, 80001)
    step = 1 - np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    theta = -0.5 * step  # a negative move: 0 -> −0.5 rad
    res = synthetic(t, {"r": 1 + step, "theta": theta, "phi": 0.5 * step})
    m = run_metrics(res, reference={"r": 2.0, "theta": -0.5, "phi": 0.5})
    expected = 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    for a in ("r", "theta", "phi"):
        assert m[f"overshoot_{a}"] == pytest.approx(expected, rel=1e-5)
    # settled within the 2 % envelope bound e^{−ζωt}/sqrt(1−ζ²) <= 0.02, and not before the last peak above it
    bound = -math.log(0.02 * math.sqrt(1 - zeta**2)) / (zeta * omega)
    peaks = np.arange(1, 40) * math.pi / wd
    last_big = max(p for p in peaks if math.exp(-zeta * omega * p) > 0.02)
    assert last_big < m["settling_time_r"] <= bound
    assert m["settling_time_theta"] == pytest.approx(m["settling_time_r"], rel=1e-9)


def test_the_metric_names_known_before_a_run_are_those_of_its_metrics():
    """:func:`metric_names` (what ``flexarm tune --limit`` may name, before any run) lists exactly the numeric
    metrics :func:`run_metrics` gives a run with these coordinates and inputs, in its order."""
    t = np.linspace(0.0, 1.0, 101)
    coordinates = ["r", "theta", "phi", "q11", "q21"]
    res = synthetic(t, {c: 1 - np.exp(-t) for c in coordinates} | {"F_c": np.sin(t), "T_c_phi": np.cos(t)})
    res.metadata["coordinates"] = coordinates
    m = run_metrics(res, reference={"r": 1.0, "theta": 1.0, "phi": 1.0})
    numbers = tuple(k for k, v in m.items() if not isinstance(v, str))
    assert metric_names(coordinates, ("F_c", "T_c_phi")) == numbers
    assert "peak_F_c" in numbers and "max_abs_q21" in numbers and "warnings" in numbers


def test_never_settling_and_already_settled():
    t = np.linspace(0.0, 3.0, 301)
    res = synthetic(t, {"r": 2.0 + 0.5 * np.sin(3 * t), "theta": np.full_like(t, 0.5), "phi": 0.5 + 0 * t})
    m = run_metrics(res, reference={"r": 2.0, "theta": 0.5, "phi": 0.5})
    assert m["settling_time_r"] == math.inf
    assert m["settling_time_theta"] == 0.0 and m["settling_time_phi"] == 0.0
    assert m["move_end_time"] == math.inf
    assert math.isnan(m["residual_peak_tip"]) and math.isnan(m["residual_rms_V"])
    assert math.isnan(m["overshoot_theta"])  # no move: overshoot undefined


def test_residual_vibration_peak_rms_and_static_part():
    tau, t_end = 0.5, 6.0
    t = np.linspace(0.0, t_end, 60001)
    r = 1 + (1 - np.exp(-t / tau))
    fast = 0.5 * (1 - np.exp(-t / (tau / 3)))
    t_move = tau * math.log(50)
    Omega = 2 * math.pi * 7 / (t_end - t_move)  # 7 whole periods after the move
    A, offset = 2e-3, -1e-3
    V = offset + A * np.sin(Omega * (t - t_move))
    W = A * np.cos(Omega * (t - t_move))
    res = synthetic(t, {"r": r, "theta": fast, "phi": fast}, tip_V=V, tip_W=W,
                    stats={"steps": 12, "rhs_evaluations": 40, "wall_time_s": 0.5, "final_time": t_end})
    m = run_metrics(res, reference={"r": 2.0, "theta": 0.5, "phi": 0.5})
    assert m["move_end_time"] == pytest.approx(t_move, rel=1e-6)
    assert m["tip_mean_V"] == pytest.approx(offset, abs=1e-7)
    assert m["residual_peak_V"] == pytest.approx(A, rel=1e-4)
    assert m["residual_rms_V"] == pytest.approx(A / math.sqrt(2), rel=1e-3)
    assert m["residual_peak_tip"] == pytest.approx(A, rel=1e-4)  # |(sin, cos)| = A throughout
    assert m["residual_rms_tip"] == pytest.approx(A, rel=1e-3)
    assert m["tip_peak_total"] == pytest.approx(math.hypot(abs(offset) + A, 0), rel=1e-2)
    assert (m["steps"], m["rhs_evaluations"], m["wall_time_s"]) == (12, 40, 0.5)


def test_failed_and_empty_runs_give_status_and_nans():
    t = np.zeros(0)
    res = synthetic(t, {"r": t, "theta": t, "phi": t}, status="failed")
    m = run_metrics(res, reference={"r": 2.0, "theta": 0.5, "phi": 0.5})
    assert m["status"] == "failed"
    assert math.isnan(m["settling_time_r"]) and math.isnan(m["residual_peak_tip"])
    assert math.isnan(m["steps"])


def test_band_setting_changes_settling_time():
    tau = 1.0
    t = np.linspace(0.0, 10.0, 10001)
    x = 1 - np.exp(-t / tau)
    res = synthetic(t, {"r": x, "theta": x, "phi": x})
    m5 = run_metrics(res, settings=MetricSettings(settling_fraction=0.05), reference={"r": 1, "theta": 1, "phi": 1})
    assert m5["settling_time_r"] == pytest.approx(math.log(20), rel=1e-5)
    with pytest.raises(ParameterError, match="settling_fraction"):
        MetricSettings(settling_fraction=0.0)


def test_settling_needs_a_dwell_of_the_run_in_the_band():
    """r rings as 2b cos(2πt) about its reference (b = 2 % of the 1 m move) on a run ending at a zero crossing
    (10.25 s): it is inside the band only from 10 + 1/6 s, 0.083 s before the end.  Not settled by the default
    dwell (10 % of the run); the bare last-entry rule (settling_dwell = 0) gives the entry."""
    t = np.linspace(0.0, 10.25, 102501)
    ring = 2.0 + 0.04 * np.cos(2 * np.pi * t)
    ring[0] = 1.0  # (the move: from 1 m to 2 m)
    res = synthetic(t, {"r": ring, "theta": np.ones_like(t), "phi": np.ones_like(t)})
    ref = {"r": 2.0, "theta": 1.0, "phi": 1.0}
    assert run_metrics(res, reference=ref)["settling_time_r"] == math.inf
    bare = run_metrics(res, settings=MetricSettings(settling_dwell=0.0), reference=ref)
    assert bare["settling_time_r"] == pytest.approx(10 + 1 / 6, abs=1e-6)
    assert MetricSettings().settling_dwell == 0.1
    with pytest.raises(ParameterError, match="settling_dwell"):
        MetricSettings(settling_dwell=1.0)


def test_units():
    assert metric_unit("settling_time_theta") == "s"
    assert metric_unit("final_error_r") == "m" and metric_unit("final_error_phi") == "rad"
    assert metric_unit("residual_rms_tip") == "m" and metric_unit("overshoot_r") == "%"
    assert metric_unit("max_abs_q11") == "m" and metric_unit("max_abs_theta") == "rad"


def test_metrics_of_a_real_run_use_the_configured_references():
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    config = load_scenario("rigid", ["solver.t_end=1.5", "solver.rtol=1e-6"])
    res = run(config)
    m = run_metrics(res, config)
    assert m["final_error_r"] == pytest.approx(res.final()["r"] - 2.0)
    assert m["status"] == "completed" and m["steps"] > 0


def test_a_two_mass_run_has_its_forces_peaks_and_tune_reads_them():
    """The two-mass model's inputs are F1 and F2: their peaks were no metric (only the arm's F_c, T_c_*), so
    ``flexarm tune`` of the two-mass scenario had no effort on its front (optimize.tune._peak_effort looked for a
    peak_F1 that never existed)."""
    from flexarm.optimize.tune import _peak_effort
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    result = run(load_scenario("two-mass", ["solver.t_end=0.5"]))
    m = run_metrics(result)
    for u in ("F1", "F2"):
        assert m[f"peak_{u}"] == float(np.max(np.abs(result[u]))) and metric_unit(f"peak_{u}") == "N"
    assert m["peak_F1"] > 0 and _peak_effort({"metrics": m}) == m["peak_F1"]
    # and what tune --limit may name before a run is what the run gives
    assert metric_names(tuple(result.metadata["coordinates"]), ("F1", "F2")) == tuple(
        k for k, v in m.items() if not isinstance(v, str))
