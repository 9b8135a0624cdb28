"""Tests of flexarm.motion: prescribed axis motions and their validation.

Velocities and accelerations are checked against central finite differences
of the positions (and velocities), so a sign or factor slip in a derivative
cannot pass; the Kane–Ryan–Banerjee spin-up is checked for continuity of
position, velocity and acceleration where its two pieces meet.
"""

from __future__ import annotations

import math

import pytest

from flexarm.errors import ParameterError
from flexarm.motion import (
    PROFILES,
    Constant,
    MotionProfile,
    Polynomial,
    Ramp,
    Sine,
    SmoothStep,
    SpinUp,
    profile_from_dict,
)
from flexarm.parameters import ParameterError as ParameterErrorFromParameters

PROFILE_CASES = [
    Constant(0.3),
    Ramp(start=0.2, rate=-1.5),
    Sine(offset=0.1, amplitude=0.4, frequency=3.0, phase=0.7),
    SpinUp(final_rate=6.0, duration=15.0, offset=0.2),
    Polynomial((0.5, -1.0, 0.25, 0.125)),
    SmoothStep(start=1.0, end=2.0, duration=4.0),
]

# Times inside the pieces of every profile (away from the spin-up and
# smooth-step knots, where the one-sided pieces differ in higher derivatives).
TIMES = [-0.7, 0.3, 1.1, 2.9, 7.5, 14.2, 16.0, 22.0]


def _fd(f, t: float, h: float = 1e-5) -> float:
    return (f(t + h) - f(t - h)) / (2.0 * h)


@pytest.mark.parametrize("profile", PROFILE_CASES, ids=lambda p: p.kind)
@pytest.mark.parametrize("t", TIMES)
def test_derivatives_match_finite_differences(profile: MotionProfile, t: float) -> None:
    scale = 1.0 + abs(profile.velocity(t)) + abs(profile.acceleration(t))
    assert profile.velocity(t) == pytest.approx(_fd(profile.position, t), abs=1e-6 * scale)
    assert profile.acceleration(t) == pytest.approx(_fd(profile.velocity, t), abs=1e-6 * scale)


def test_spinup_matches_the_kane_ryan_banerjee_formula() -> None:
    ws, T, off = 6.0, 15.0, 0.2
    p = SpinUp(final_rate=ws, duration=T, offset=off)
    t = 4.0
    expected = off + (ws / T) * (t**2 / 2 + (T / (2 * math.pi)) ** 2 * (math.cos(2 * math.pi * t / T) - 1))
    assert p.position(t) == pytest.approx(expected, rel=1e-14)
    assert p.position(20.0) == pytest.approx(off + ws * (20.0 - T / 2), rel=1e-14)
    assert p.velocity(20.0) == ws
    assert p.acceleration(20.0) == 0.0
    # At rest at the start.
    assert (p.position(0.0), p.velocity(0.0), p.acceleration(0.0)) == (off, 0.0, 0.0)


@pytest.mark.parametrize("method", ["position", "velocity", "acceleration"])
def test_spinup_is_continuous_at_the_end_of_the_spin_up(method: str) -> None:
    p = SpinUp(final_rate=6.0, duration=15.0)
    f = getattr(p, method)
    eps = 1e-9
    assert f(15.0 - eps) == pytest.approx(f(15.0 + eps), abs=1e-7)
    assert f(15.0) == pytest.approx(f(15.0 - eps), abs=1e-7)


def test_spinup_values_at_the_end_of_the_spin_up() -> None:
    p = SpinUp(final_rate=6.0, duration=15.0)
    assert p.position(15.0) == pytest.approx(6.0 * 15.0 / 2)
    assert p.velocity(15.0 - 1e-12) == pytest.approx(6.0)
    assert p.acceleration(15.0 - 1e-12) == pytest.approx(0.0, abs=1e-12)
    # Peak acceleration mid-way: (ω_s/T_s)(1 − cos π) = 2ω_s/T_s.
    assert p.acceleration(7.5) == pytest.approx(2 * 6.0 / 15.0)


def test_smooth_step_is_rest_to_rest() -> None:
    p = SmoothStep(start=1.0, end=3.0, duration=2.0)
    assert p.position(-1.0) == 1.0 and p.position(0.0) == 1.0
    assert p.position(2.0) == 3.0 and p.position(5.0) == 3.0
    assert p.position(1.0) == pytest.approx(2.0)  # symmetric quintic passes the midpoint at half time
    for t in (0.0, 2.0, -1.0, 5.0):
        assert p.velocity(t) == 0.0 and p.acceleration(t) == 0.0
    # Peak velocity of 10s³−15s⁴+6s⁵ is 15/8 of the mean velocity.
    assert p.velocity(1.0) == pytest.approx(15 / 8 * (3.0 - 1.0) / 2.0)


def test_polynomial_ramp_sine_constant_values() -> None:
    assert Polynomial([1.0, 2.0, 3.0]).position(2.0) == pytest.approx(1 + 4 + 12)
    assert Polynomial([1.0, 2.0, 3.0]).velocity(2.0) == pytest.approx(2 + 12)
    assert Polynomial([1.0, 2.0, 3.0]).acceleration(2.0) == pytest.approx(6.0)
    assert Polynomial([4.0]).velocity(1.0) == 0.0
    assert Ramp(start=1.0, rate=2.0).position(3.0) == 7.0
    assert Sine(offset=1.0, amplitude=2.0, frequency=0.5, phase=0.0).position(math.pi) == pytest.approx(3.0)
    assert Constant(0.4).position(100.0) == 0.4


@pytest.mark.parametrize("profile", PROFILE_CASES, ids=lambda p: p.kind)
def test_to_dict_round_trip(profile: MotionProfile) -> None:
    d = profile.to_dict()
    assert d["profile"] == profile.kind
    again = profile_from_dict(d)
    assert again == profile
    assert type(again) is type(profile)


def test_profile_from_dict_defaults_and_normalisation() -> None:
    p = profile_from_dict({"profile": "spinup", "final_rate": 6, "duration": 15})
    assert p == SpinUp(final_rate=6.0, duration=15.0, offset=0.0)
    assert isinstance(p.final_rate, float)
    poly = profile_from_dict({"profile": "polynomial", "coefficients": [0, 1]})
    assert poly.coefficients == (0.0, 1.0)
    assert set(PROFILES) == {"constant", "ramp", "sine", "spinup", "polynomial", "smooth_step"}


def test_parameter_error_is_shared_with_parameters_module() -> None:
    assert ParameterError is ParameterErrorFromParameters
    assert issubclass(ParameterError, ValueError)


@pytest.mark.parametrize(
    ("data", "fragments"),
    [
        ({"profile": "spinup", "final_rate": 6.0, "duration": 0.0},
         ["axes.phi.motion.duration = 0.0", "must be > 0", "s)"]),
        ({"profile": "spinup", "final_rate": 6.0, "duration": -2},
         ["axes.phi.motion.duration = -2", "must be > 0"]),
        ({"profile": "smooth_step", "end": 1.0, "duration": 0.0},
         ["axes.phi.motion.duration = 0.0", "must be > 0"]),
        ({"profile": "spinup", "final_rate": float("nan"), "duration": 1.0},
         ["axes.phi.motion.final_rate = nan", "finite number"]),
        ({"profile": "ramp", "rate": float("inf")}, ["axes.phi.motion.rate = inf", "finite number"]),
        ({"profile": "ramp", "rate": "fast"}, ["axes.phi.motion.rate = 'fast'", "finite number"]),
        ({"profile": "constant", "value": True}, ["axes.phi.motion.value = True", "finite number"]),
        ({"profile": "sine", "amplitude": 1.0, "frequency": -1.0},
         ["axes.phi.motion.frequency = -1.0", ">= 0"]),
        ({"profile": "polynomial", "coefficients": []}, ["axes.phi.motion.coefficients", "non-empty"]),
        ({"profile": "polynomial", "coefficients": [1.0, "x"]}, ["axes.phi.motion.coefficients[1] = 'x'"]),
        ({"profile": "spinup", "final_rat": 6.0, "duration": 1.0},
         ["unknown parameter 'axes.phi.motion.final_rat'", "did you mean 'axes.phi.motion.final_rate'"]),
        ({"profile": "spinup", "duration": 1.0}, ["axes.phi.motion.final_rate is missing"]),
        ({"profile": "spinnup"}, ["axes.phi.motion.profile = 'spinnup'", "did you mean 'spinup'"]),
        ({"final_rate": 6.0}, ["axes.phi.motion.profile is missing", "spinup"]),
        ("spinup", ["axes.phi.motion = 'spinup'", "table"]),
    ],
)
def test_profile_from_dict_rejects_bad_input(data, fragments) -> None:
    with pytest.raises(ParameterError) as info:
        profile_from_dict(data, "axes.phi.motion")
    for fragment in fragments:
        assert fragment in str(info.value)


@pytest.mark.parametrize("key, hint", [
    ("rat", "did you mean 'axes.phi.motion.rate'?"), ("strat", "did you mean 'axes.phi.motion.start'?"),
    ("qqqqq", "valid: 'axes.phi.motion.start', 'axes.phi.motion.rate'"),
    ("x", "valid: 'axes.phi.motion.start', 'axes.phi.motion.rate'"),
])
def test_a_misspelt_field_of_a_profile_is_matched_on_its_own_name(key, hint) -> None:
    """The fields were matched as whole dotted names, whose shared 'axes.phi.motion.' made any word close to one:
    'axes.phi.motion.qqqqq' got "did you mean 'axes.phi.motion.rate'?".  Now a real misspelling gets its field,
    a word close to none the list of them."""
    with pytest.raises(ParameterError) as info:
        profile_from_dict({"profile": "ramp", "rate": 0.1, key: 1.0}, "axes.phi.motion")
    message = str(info.value)
    assert message == f"unknown parameter 'axes.phi.motion.{key}' for profile 'ramp'; {hint}", message


def test_direct_construction_is_validated() -> None:
    with pytest.raises(ParameterError, match=r"motion\.duration = 0 is out of range: must be > 0"):
        SpinUp(final_rate=1.0, duration=0)
    with pytest.raises(ParameterError, match="finite number"):
        Constant(float("nan"))
