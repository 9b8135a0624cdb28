"""Reference profiles: they meet their limits, end at the target, are exact piecewise polynomials, and bad
parameters get a clear error."""

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline, PchipInterpolator, PPoly

from flexarm.errors import ParameterError
from flexarm.references import PPolyReference, StepReference, reference_from_config
from flexarm.references.profiles import (evaluate_ppoly, minimum_jerk_ppoly, read_table, scurve_ppoly,
                                         table_ppolys, trapezoid_ppoly)
from flexarm.scenarios import load_scenario

T = np.linspace(-1.0, 6.0, 14001)


def _max_abs(pp, order, t=T):
    return float(np.max(np.abs(pp.derivative(order)(t)))) if order else float(np.max(np.abs(pp(t))))


@pytest.mark.parametrize("x0,x1,v,a", [(1.0, 2.0, 0.8, 2.0), (0.0, 0.5, 1.0, 4.0), (0.5, -0.3, 3.0, 1.5)])
def test_trapezoid_meets_its_limits_and_ends_at_the_target(x0, x1, v, a):
    pp = trapezoid_ppoly(x0, x1, v, a, start=0.25)
    assert _max_abs(pp, 1) <= v * (1 + 1e-12) and _max_abs(pp, 2) <= a * (1 + 1e-12)
    assert pp(0.0) == x0 and pp(0.25) == x0 and pp(100.0) == x1
    end = pp.x[-2]
    assert pp(end) == x1
    # minimum time: v reached and cruising (d >= v²/a), or a triangle at the acceleration limit
    d = abs(x1 - x0)
    expected = d / v + v / a if d >= v * v / a else 2 * math.sqrt(d / a)
    assert end - 0.25 == pytest.approx(expected, rel=1e-12)
    # position and velocity continuous at every breakpoint
    for b in pp.x[1:-1]:
        assert pp(b - 1e-12) == pytest.approx(pp(b), abs=1e-10)
        assert pp.derivative()(b - 1e-12) == pytest.approx(pp.derivative()(b), abs=1e-9)


@pytest.mark.parametrize("x0,x1,v,a,j", [(0.0, 0.5, 1.0, 4.0, 40.0),   # all limits reached
                                          (1.0, 2.0, 2.0, 1.0, 100.0),  # v and a reached
                                          (0.0, 0.05, 1.0, 4.0, 40.0),  # too short: jerk only
                                          (0.0, 1.0, 0.2, 10.0, 10.0)])  # v reached before a
def test_scurve_meets_jerk_acceleration_and_velocity_limits(x0, x1, v, a, j):
    pp = scurve_ppoly(x0, x1, v, a, j)
    assert _max_abs(pp, 1) <= v * (1 + 1e-9)
    assert _max_abs(pp, 2) <= a * (1 + 1e-9)
    assert _max_abs(pp, 3, T[(T > 0) & (T < pp.x[-2])]) <= j * (1 + 1e-9)
    assert pp(pp.x[-2]) == x1 and pp(-5.0) == x0
    acc = pp.derivative(2)
    for b in pp.x[1:-1]:  # acceleration continuous (jerk-limited)
        assert acc(b - 1e-12) == pytest.approx(acc(b), abs=1e-6 * a)
    # the integrated end meets the target (not only the appended rest piece)
    last_move = pp.c.shape[1] - 2
    tau = pp.x[last_move + 1] - pp.x[last_move]
    end_of_move = np.polyval(pp.c[:, last_move], tau)
    assert end_of_move == pytest.approx(x1, abs=1e-12)


def test_minimum_jerk_is_the_quintic_with_rest_at_both_ends():
    pp = minimum_jerk_ppoly(1.0, 2.0, 1.5, start=0.5)
    s = np.linspace(0, 1, 11)
    assert np.allclose(pp(0.5 + 1.5 * s), 1.0 + (10 * s**3 - 15 * s**4 + 6 * s**5), atol=1e-14)
    for order in (1, 2):
        assert abs(pp.derivative(order)(0.5)) < 1e-12 and abs(pp.derivative(order)(2.0)) < 1e-12
    assert pp(-3.0) == 1.0 and pp(9.0) == 2.0


def test_table_references_interpolate_exactly(tmp_path):
    t = np.array([0.0, 0.2, 0.5, 1.0, 1.6])
    x = np.array([0.0, 0.1, 0.35, 0.45, 0.5])
    ts = np.linspace(-0.5, 2.5, 3001)
    lin = table_ppolys(t, x, "linear")
    assert np.allclose(lin(ts), np.interp(ts, t, x), atol=1e-15, rtol=0)
    assert np.array_equal(lin(t), x)
    inner = ts[(ts >= 0) & (ts <= 1.6)]
    assert np.allclose(table_ppolys(t, x, "pchip")(inner), PchipInterpolator(t, x)(inner), atol=1e-14)
    assert np.allclose(table_ppolys(t, x, "cubic")(inner), CubicSpline(t, x, bc_type="clamped")(inner), atol=1e-14)
    for kind in ("pchip", "cubic"):
        pp = table_ppolys(t, x, kind)
        assert pp(-1.0) == x[0] and pp(10.0) == x[-1]
    path = tmp_path / "move.csv"
    path.write_text("t,theta\n" + "\n".join(f"{a},{b}" for a, b in zip(t, x)) + "\n")
    config = load_scenario("base", ["reference.profile_theta=table", f"reference.table={path}",
                                    "reference.theta=0.5", "initial.theta=0"])
    ref = reference_from_config(config)
    assert isinstance(ref, PPolyReference)
    assert [ref.position(tk)[1] for tk in t] == list(x)
    assert ref.position(0.3)[0] == 2.0  # r keeps the report's step


def test_table_with_non_increasing_time_or_nan_is_refused_with_the_row(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,theta\n0,0\n0.5,0.2\n0.5,0.3\n")
    with pytest.raises(ParameterError, match=r"strictly increase.*line 4.*t = 0\.5"):
        read_table(bad)
    nan = tmp_path / "nan.csv"
    nan.write_text("t,theta\n0,0\n1,nan\n")
    with pytest.raises(ParameterError, match=r"line 3, column 2 \(theta\).*finite"):
        read_table(nan)


@pytest.mark.parametrize("override,pattern", [
    ("reference.v_max_r=0", r"reference\.v_max_r = 0 is out of range: must be > 0"),
    ("reference.a_max_theta=-1", r"reference\.a_max_theta = -1 is out of range: must be > 0"),
    ("reference.j_max_phi=nan", r"reference\.j_max_phi"),
    ("reference.duration=0", r"reference\.duration = 0 is out of range"),
    ("reference.profile=ramp", r"reference\.profile = 'ramp' is out of range: must be one of"),
])
def test_bad_profile_parameters_name_the_parameter_value_and_range(override, pattern):
    with pytest.raises(ParameterError, match=pattern):
        load_scenario("base", [override])


def test_profile_references_start_at_the_arm_and_end_at_the_goal():
    config = load_scenario("base", ["reference.profile=scurve", "reference.start=0.1"])
    ref = reference_from_config(config)
    assert list(ref.position(0.0)) == [1.0, 0.0, 0.0]
    assert list(ref.position(20.0)) == [2.0, 0.5, 0.5]
    assert np.all(ref.velocity(20.0) == 0) and np.all(ref.acceleration(20.0) == 0)
    assert 0.1 < ref.end_time < 5.0
    # position/velocity/acceleration are the PPoly and its derivatives, bit for bit
    for t in np.linspace(-1, 4, 57):
        assert list(ref.position(t)) == [float(p(t)) for p in ref.to_ppoly()]
        assert list(ref.velocity(t)) == [float(p.derivative()(t)) for p in ref.to_ppoly()]
    # the report's step stays the report's StepReference
    assert type(reference_from_config(load_scenario("base"))) is StepReference


def test_scalar_ppoly_evaluation_is_scipys_bit_for_bit(rng):
    c = rng.normal(size=(6, 7))
    pp = PPoly(c, np.sort(rng.uniform(0.0, 10.0, 8)))
    for t in np.concatenate([rng.uniform(-3, 13, 400), pp.x]):
        assert evaluate_ppoly(pp, t) == pp(t)


def test_the_servo_records_a_step_as_its_values_and_any_other_reference_as_it_describes_itself():
    """``ReferenceSignal.servo_record``: the step (delayed too) its goals alone, the form of the report's run.json;
    a profile, a stack, a third-party reference its ``describe()`` (the default)."""
    from flexarm.references.base import ReferenceSignal, StackedReference
    from flexarm.runner import build_controller

    delayed = StepReference([1.0, 0.2, 0.1], initial=[0.5, 0.0, 0.0], start=0.3)
    assert delayed.servo_record() == [1.0, 0.2, 0.1]
    stacked = StackedReference([delayed, StepReference([0.0])])
    assert stacked.servo_record() == stacked.describe() == {"type": "stacked", "parts": [
        {"type": "step", "values": [1.0, 0.2, 0.1], "initial": [0.5, 0.0, 0.0], "start": 0.3},
        {"type": "step", "values": [0.0], "initial": [0.0], "start": 0.0}]}

    class Still(ReferenceSignal):
        def position(self, t):
            return np.zeros(3)

        def to_ppoly(self):
            return [PPoly(np.zeros((1, 1)), [0.0, 1.0]) for _ in range(3)]

    assert Still().servo_record() == {"type": "Still"}
    goal = load_scenario("base").reference
    assert build_controller(load_scenario("base")).describe()["reference"] == [goal.r, goal.theta, goal.phi]
    profiled = build_controller(load_scenario("base", ["reference.profile=trapezoid"]))
    assert profiled.describe()["reference"] == profiled.reference.describe()
    assert profiled.describe()["reference"]["type"] != "step"
