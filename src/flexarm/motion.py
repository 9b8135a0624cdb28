"""Prescribed motions of an arm axis (position, velocity, acceleration of time).

An axis whose drive is ``"prescribed"`` follows one of these profiles exactly
instead of being driven by its servo, e.g. the azimuth spin-up of Kane, Ryan and
Banerjee (1987), the classic benchmark for flexible beams on a rotating hub.

All quantities are SI: positions in m (the r axis) or rad (θ, φ), time in s,
velocities in m/s or rad/s, accelerations in m/s² or rad/s². The functions take
and return scalar Python floats.

A profile is described in a configuration by a table whose ``profile`` key
names the kind, e.g. ``{ profile = "spinup", final_rate = 6.0, duration = 15.0 }``;
:func:`profile_from_dict` builds and validates it and
:meth:`MotionProfile.to_dict` gives the table back.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar

from .errors import ParameterError, check_real, closest_dotted, closest_name, did_you_mean, format_value

__all__ = [
    "MotionProfile",
    "Constant",
    "Ramp",
    "Sine",
    "SpinUp",
    "Polynomial",
    "SmoothStep",
    "PROFILES",
    "profile_from_dict",
]

#: Marks a field without a default in ``_FIELDS`` (the user must give it).
_REQUIRED = object()


class MotionProfile:
    """Base class of the prescribed-motion profiles.

    Subclasses are frozen dataclasses whose fields are the profile's
    parameters. They define ``kind`` (the ``profile`` name used in TOML) and
    ``_FIELDS``: field name -> (default or ``_REQUIRED``, check keyword
    arguments for :func:`flexarm.errors.check_real`, description with unit).
    """

    kind: ClassVar[str] = ""
    _FIELDS: ClassVar[dict[str, tuple[Any, dict[str, Any], str]]] = {}

    def position(self, t: float) -> float:
        """Position of the axis at time ``t``.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        float
            Position, m (r axis) or rad (θ, φ).
        """
        raise NotImplementedError

    def velocity(self, t: float) -> float:
        """Velocity of the axis at time ``t``.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        float
            Velocity, m/s or rad/s.
        """
        raise NotImplementedError

    def acceleration(self, t: float) -> float:
        """Acceleration of the axis at time ``t``.

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        float
            Acceleration, m/s² or rad/s².
        """
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        """Return the profile as a TOML/JSON-ready table that :func:`profile_from_dict` accepts.

        Returns
        -------
        dict
            ``{"profile": kind, <field>: value, ...}``; sequences become lists.
        """
        out: dict[str, Any] = {"profile": self.kind}
        for f in fields(self):  # type: ignore[arg-type]
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out

    @classmethod
    def _checked(cls, values: Mapping[str, Any], prefix: str = "motion") -> dict[str, Any]:
        """Validate field values and return them normalised (int -> float, list -> tuple).

        Parameters
        ----------
        values : mapping
            Field name -> value, SI units (m or rad, s).
        prefix : str
            Dotted name of the profile's table, for error messages.

        Returns
        -------
        dict
            The normalised values.
        """
        out = {}
        for name, (_default, check, what) in cls._FIELDS.items():
            value = values[name]
            if name == "coefficients":
                out[name] = _check_coefficients(f"{prefix}.{name}", value, what)
            else:
                out[name] = check_real(f"{prefix}.{name}", value, what=what, **check)
        return out

    def __post_init__(self) -> None:
        checked = self._checked({name: getattr(self, name) for name in self._FIELDS})
        for name, value in checked.items():
            # Frozen dataclass: the normalised value must still be stored so
            # that equality, hashing and to_dict see floats and tuples.
            object.__setattr__(self, name, value)


def _check_coefficients(name: str, value: Any, what: str) -> tuple[float, ...]:
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__"):
        raise ParameterError(
            f"{name} = {format_value(value)} is invalid: must be a non-empty list of finite numbers ({what})"
        )
    items = list(value)
    if not items:
        raise ParameterError(f"{name} = [] is out of range: must be a non-empty list of finite numbers ({what})")
    return tuple(check_real(f"{name}[{i}]", c, what=what) for i, c in enumerate(items))


_FINITE: dict[str, Any] = {}
_POSITIVE: dict[str, Any] = {"lo": 0.0, "lo_open": True}
_NONNEG: dict[str, Any] = {"lo": 0.0}


@dataclass(frozen=True)
class Constant(MotionProfile):
    """Hold the axis at a fixed position.

    Parameters
    ----------
    value : float
        Position held, m or rad.
    """

    kind: ClassVar[str] = "constant"
    _FIELDS: ClassVar[dict[str, tuple[Any, dict[str, Any], str]]] = {
        "value": (0.0, _FINITE, "held position, m or rad"),
    }

    value: float = 0.0

    def position(self, t: float) -> float:  # noqa: D102 - documented on the base class
        return self.value

    def velocity(self, t: float) -> float:  # noqa: D102
        return 0.0

    def acceleration(self, t: float) -> float:  # noqa: D102
        return 0.0


@dataclass(frozen=True)
class Ramp(MotionProfile):
    """Constant-rate motion, ``position = start + rate·t``.

    Parameters
    ----------
    start : float
        Position at t = 0, m or rad.
    rate : float
        Constant velocity, m/s or rad/s.
    """

    kind: ClassVar[str] = "ramp"
    _FIELDS: ClassVar[dict[str, tuple[Any, dict[str, Any], str]]] = {
        "start": (0.0, _FINITE, "position at t = 0, m or rad"),
        "rate": (_REQUIRED, _FINITE, "constant velocity, m/s or rad/s"),
    }

    start: float = 0.0
    rate: float = 0.0

    def position(self, t: float) -> float:  # noqa: D102
        return self.start + self.rate * t

    def velocity(self, t: float) -> float:  # noqa: D102
        return self.rate

    def acceleration(self, t: float) -> float:  # noqa: D102
        return 0.0


@dataclass(frozen=True)
class Sine(MotionProfile):
    """Harmonic motion, ``position = offset + amplitude·sin(frequency·t + phase)``.

    Parameters
    ----------
    offset : float
        Mean position, m or rad.
    amplitude : float
        Amplitude, m or rad.
    frequency : float
        Angular frequency, rad/s (>= 0).
    phase : float
        Phase at t = 0, rad.
    """

    kind: ClassVar[str] = "sine"
    _FIELDS: ClassVar[dict[str, tuple[Any, dict[str, Any], str]]] = {
        "offset": (0.0, _FINITE, "mean position, m or rad"),
        "amplitude": (_REQUIRED, _FINITE, "amplitude, m or rad"),
        "frequency": (_REQUIRED, _NONNEG, "angular frequency, rad/s"),
        "phase": (0.0, _FINITE, "phase at t = 0, rad"),
    }

    offset: float = 0.0
    amplitude: float = 0.0
    frequency: float = 0.0
    phase: float = 0.0

    def position(self, t: float) -> float:  # noqa: D102
        return self.offset + self.amplitude * math.sin(self.frequency * t + self.phase)

    def velocity(self, t: float) -> float:  # noqa: D102
        return self.amplitude * self.frequency * math.cos(self.frequency * t + self.phase)

    def acceleration(self, t: float) -> float:  # noqa: D102
        return -self.amplitude * self.frequency**2 * math.sin(self.frequency * t + self.phase)


@dataclass(frozen=True)
class SpinUp(MotionProfile):
    """Kane–Ryan–Banerjee (1987) spin-up: smooth rise of the rate from 0 to ``final_rate``.

    For ``0 <= t < T_s``::

        θ(t) = offset + (ω_s/T_s)·[t²/2 + (T_s/2π)²·(cos(2πt/T_s) − 1)]

    and ``θ(t) = offset + ω_s·(t − T_s/2)`` afterwards. Position, velocity and
    acceleration are continuous at ``T_s`` (the acceleration
    ``(ω_s/T_s)(1 − cos 2πt/T_s)`` returns to zero there). Before t = 0 the axis
    rests at ``offset``, which is also continuous.

    Parameters
    ----------
    final_rate : float
        Final angular rate ω_s, rad/s (or m/s on the r axis).
    duration : float
        Spin-up time T_s, s (> 0).
    offset : float
        Position at t = 0, rad or m.
    """

    kind: ClassVar[str] = "spinup"
    _FIELDS: ClassVar[dict[str, tuple[Any, dict[str, Any], str]]] = {
        "final_rate": (_REQUIRED, _FINITE, "final rate ω_s, rad/s or m/s"),
        "duration": (_REQUIRED, _POSITIVE, "spin-up duration T_s, s"),
        "offset": (0.0, _FINITE, "position at t = 0, rad or m"),
    }

    final_rate: float = 0.0
    duration: float = 1.0
    offset: float = 0.0

    def position(self, t: float) -> float:  # noqa: D102
        w, T = self.final_rate, self.duration
        if t <= 0.0:
            return self.offset
        if t < T:
            c = T / (2.0 * math.pi)
            return self.offset + (w / T) * (0.5 * t * t + c * c * (math.cos(t / c) - 1.0))
        return self.offset + w * (t - 0.5 * T)

    def velocity(self, t: float) -> float:  # noqa: D102
        w, T = self.final_rate, self.duration
        if t <= 0.0:
            return 0.0
        if t < T:
            c = T / (2.0 * math.pi)
            return (w / T) * (t - c * math.sin(t / c))
        return w

    def acceleration(self, t: float) -> float:  # noqa: D102
        w, T = self.final_rate, self.duration
        if t <= 0.0 or t >= T:
            return 0.0
        return (w / T) * (1.0 - math.cos(2.0 * math.pi * t / T))


@dataclass(frozen=True)
class Polynomial(MotionProfile):
    """Polynomial motion, ``position = Σ c_k·t^k``.

    Parameters
    ----------
    coefficients : sequence of float
        ``[c0, c1, c2, ...]``; ``c_k`` has unit m/s^k or rad/s^k. At least one.
    """

    kind: ClassVar[str] = "polynomial"
    _FIELDS: ClassVar[dict[str, tuple[Any, dict[str, Any], str]]] = {
        "coefficients": (_REQUIRED, _FINITE, "coefficients c_k of t^k, m/s^k or rad/s^k"),
    }

    coefficients: tuple[float, ...] = (0.0,)

    def _horner(self, coeffs: list[float], t: float) -> float:
        acc = 0.0
        for c in reversed(coeffs):
            acc = acc * t + c
        return acc

    def position(self, t: float) -> float:  # noqa: D102
        return self._horner(list(self.coefficients), t)

    def velocity(self, t: float) -> float:  # noqa: D102
        c = self.coefficients
        return self._horner([k * c[k] for k in range(1, len(c))], t)

    def acceleration(self, t: float) -> float:  # noqa: D102
        c = self.coefficients
        return self._horner([k * (k - 1) * c[k] for k in range(2, len(c))], t)


@dataclass(frozen=True)
class SmoothStep(MotionProfile):
    """Rest-to-rest move from ``start`` to ``end`` along the quintic ``10s³ − 15s⁴ + 6s⁵``.

    ``s = t/duration`` clipped to [0, 1], so the axis rests at ``start`` before
    t = 0 and at ``end`` after ``duration``; velocity and acceleration are zero
    at both ends (the quintic is the lowest-order polynomial with that
    property, so the move excites the beam as little as a polynomial can).

    Parameters
    ----------
    start : float
        Initial position, m or rad.
    end : float
        Final position, m or rad.
    duration : float
        Duration of the move, s (> 0).
    """

    kind: ClassVar[str] = "smooth_step"
    _FIELDS: ClassVar[dict[str, tuple[Any, dict[str, Any], str]]] = {
        "start": (0.0, _FINITE, "initial position, m or rad"),
        "end": (_REQUIRED, _FINITE, "final position, m or rad"),
        "duration": (_REQUIRED, _POSITIVE, "duration of the move, s"),
    }

    start: float = 0.0
    end: float = 0.0
    duration: float = 1.0

    def _s(self, t: float) -> float:
        return min(max(t / self.duration, 0.0), 1.0)

    def position(self, t: float) -> float:  # noqa: D102
        s = self._s(t)
        return self.start + (self.end - self.start) * s**3 * (10.0 - 15.0 * s + 6.0 * s * s)

    def velocity(self, t: float) -> float:  # noqa: D102
        if t <= 0.0 or t >= self.duration:
            return 0.0
        s = self._s(t)
        return (self.end - self.start) / self.duration * 30.0 * s * s * (1.0 - s) ** 2

    def acceleration(self, t: float) -> float:  # noqa: D102
        if t <= 0.0 or t >= self.duration:
            return 0.0
        s = self._s(t)
        return (self.end - self.start) / self.duration**2 * 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)


#: Profile name (the TOML ``profile`` key) -> class.
PROFILES: dict[str, type[MotionProfile]] = {
    cls.kind: cls for cls in (Constant, Ramp, Sine, SpinUp, Polynomial, SmoothStep)
}


def _suggest(word: str, options: list[str]) -> str:
    """``did you mean 'x'?`` of the closest of ``options`` to ``word``, or the list of them when none is close (a
    dotted ``word`` is matched on its last component: :func:`flexarm.errors.closest_dotted`)."""
    best = closest_dotted(word, options) if "." in word else closest_name(word, options)
    return did_you_mean(best, "") or "valid: " + ", ".join(repr(o) for o in options)


def profile_from_dict(data: Mapping[str, Any] | MotionProfile, name: str = "motion") -> MotionProfile:
    """Build and validate a motion profile from its table.

    Parameters
    ----------
    data : mapping or MotionProfile
        ``{"profile": <kind>, <field>: <value>, ...}`` with values in SI units
        (m or rad, s); a profile instance is returned unchanged.
    name : str
        Dotted name of the table, for error messages (e.g. ``"axes.phi.motion"``).

    Returns
    -------
    MotionProfile
        The validated profile.

    Raises
    ------
    ParameterError
        On a missing or unknown ``profile``, an unknown or missing field (with
        a suggestion), or an invalid value.
    """
    if isinstance(data, MotionProfile):
        return data
    if not isinstance(data, Mapping):
        raise ParameterError(
            f"{name} = {format_value(data)} is invalid: must be a table with a 'profile' key "
            f"(one of {', '.join(PROFILES)})"
        )
    kind = data.get("profile")
    if kind is None:
        raise ParameterError(f"{name}.profile is missing: must be one of {', '.join(PROFILES)}")
    if not isinstance(kind, str) or kind not in PROFILES:  # a list or table is unhashable: not a kind
        hint = _suggest(str(kind), list(PROFILES)) if isinstance(kind, str) else ""
        raise ParameterError(
            f"{name}.profile = {format_value(kind)} is out of range: must be one of "
            f"{', '.join(PROFILES)}" + (f"; {hint}" if hint.startswith("did") else "")
        )
    cls = PROFILES[kind]
    values: dict[str, Any] = {}
    for key, value in data.items():
        if key == "profile":
            continue
        if key not in cls._FIELDS:
            options = [f"{name}.{f}" for f in cls._FIELDS]
            raise ParameterError(
                f"unknown parameter '{name}.{key}' for profile {kind!r}; "
                + _suggest(f"{name}.{key}", options)
            )
        values[key] = value
    for key, (default, _check, what) in cls._FIELDS.items():
        if key not in values:
            if default is _REQUIRED:
                raise ParameterError(f"{name}.{key} is missing: required for profile {kind!r} ({what})")
            values[key] = default
    # Validate with the full dotted name first, so the message says
    # "axes.phi.motion.duration"; the constructor then re-checks valid values.
    return cls(**cls._checked(values, name))
