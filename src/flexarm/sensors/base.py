"""What a controller may measure: sensors as objects that map the plant's state to named channels.

A :class:`Sensor` turns (t, q, q̇[, q̈]) into a vector of channels with names and SI units.  A controller
built from sensors (e.g. :class:`flexarm.controllers.linear.LinearController`) sees only those channels,
never the plant's state itself.  Quantization (``resolution``) and seeded noise (``noise_std``) are properties
of the channels; they act where a digital controller reads the sensor, i.e. at its sample instants.

This module holds the interface and the ideal :class:`CoordinateSensor` (joint encoders and tachometers, or
the full state of the assumed-modes model for state-feedback designs); strain gauges and accelerometers build
on the same interface.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..errors import ParameterError, format_value

__all__ = ["Sensor", "CoordinateSensor", "sensor_jacobian"]


class Sensor(ABC):
    """A measurement of the plant: named channels with units.

    Attributes
    ----------
    channels : tuple of str
        Channel names (unique within a controller), e.g. ``("r", "theta", "phi")``.
    units : tuple of str
        SI unit of each channel.
    resolution : ndarray
        Quantization step of each channel in its unit (0: none).
    noise_std : ndarray
        Standard deviation of additive white measurement noise per channel (0: none).
    needs_acceleration : bool
        Whether :meth:`measure` needs q̈ (only a sampled controller can read such a sensor: in continuous
        time the feedback would be an algebraic loop).
    """

    channels: tuple = ()
    units: tuple = ()
    needs_acceleration: bool = False
    #: The configuration entry each channel's noise came from (e.g. ``sensors.encoder_noise_theta``), for messages
    #: (:meth:`noise_text`); () for a sensor not made from a configuration (:meth:`with_noise_keys` sets it).
    noise_keys: tuple = ()

    def __init__(self, resolution=None, noise_std=None):
        n = len(self.channels)
        self.resolution = np.zeros(n) if resolution is None else np.broadcast_to(
            np.asarray(resolution, dtype=float), (n,)).copy()
        self.noise_std = np.zeros(n) if noise_std is None else np.broadcast_to(
            np.asarray(noise_std, dtype=float), (n,)).copy()

    @abstractmethod
    def measure(self, t: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray | None = None) -> np.ndarray:
        """The ideal (unquantized, noiseless) channel values at (t, q, q̇, q̈), shape (len(channels),)."""

    def jacobian(self, t: float, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The channels' exact derivatives at (t, q, q̇), for the linearization (:func:`sensor_jacobian`).

        Parameters
        ----------
        t : float
            Time, s.
        q, qd : ndarray, shape (dof,)
            Coordinates (m, rad) and rates (m/s, rad/s).

        Returns
        -------
        (dy_dq, dy_dqd) or None
            Each shape (len(channels), dof), in the channels' units per coordinate unit; None (the default): no
            closed form, the linearization takes central differences of :meth:`measure` (and refuses a sensor
            that :attr:`needs_acceleration`).
        """
        return None

    def with_noise_keys(self, keys) -> Sensor:
        """This sensor, its channels' noise named as the configuration entries it came from (for messages).

        Parameters
        ----------
        keys : str or sequence of str
            One entry for every channel (``"sensors.strain_noise"``) or one a channel
            (``("sensors.encoder_noise_r", "sensors.encoder_noise_theta", "sensors.encoder_noise_phi")``).

        Returns
        -------
        Sensor
            This sensor (for use in an expression).
        """
        keys = (keys,) * len(self.channels) if isinstance(keys, str) else tuple(keys)
        if len(keys) != len(self.channels):
            raise ValueError(f"noise keys {keys}: give one, or one per channel {self.channels}")
        self.noise_keys = keys
        return self

    def noise_text(self) -> str:
        """The noise this sensor adds, as the user gave it: ``sensors.encoder_noise_theta = 1e-05`` (its
        :attr:`noise_keys`), else per channel (``noise 1e-05 rad on channel theta``); '' when it adds none.

        Returns
        -------
        str
            The noisy channels' entries, each once, comma-separated.
        """
        noisy = [i for i, v in enumerate(np.asarray(self.noise_std, dtype=float)) if v > 0]
        if len(self.noise_keys) == len(self.channels):
            entries = (f"{self.noise_keys[i]} = {format_value(float(self.noise_std[i]))}" for i in noisy)
        else:
            entries = (f"noise {float(self.noise_std[i]):g} {self.units[i] if i < len(self.units) else ''} on channel "
                       f"{self.channels[i]}".replace("  ", " ") for i in noisy)
        return ", ".join(dict.fromkeys(entries))

    def title(self) -> str:
        """How messages name this sensor: by its channels (``the sensor of channels accel_V, accel_W``).

        Returns
        -------
        str
            The phrase.
        """
        return f"the sensor of channel{'s' if len(self.channels) != 1 else ''} {', '.join(self.channels)}"

    def describe(self) -> dict:
        """JSON-ready description recorded in run.json."""
        return {"type": type(self).__name__, "channels": list(self.channels), "units": list(self.units),
                "resolution": self.resolution.tolist(), "noise_std": self.noise_std.tolist()}


class CoordinateSensor(Sensor):
    """Ideal measurement of chosen generalized coordinates and/or their rates.

    Joint encoders (and tachometers) are ``CoordinateSensor`` of the rigid coordinates r, θ, φ; the "full
    state" of a state-feedback design adds the modal coordinates (which no real sensor measures directly).

    Parameters
    ----------
    indices : sequence of int
        Indices of the measured coordinates in q (0 = r, 1 = θ, 2 = φ, then the modal coordinates).
    labels : sequence of str
        Their result-column names (``"r"``, ``"theta"``, ``"q11"``, …); rate channels get ``"_dot"``.
    units : sequence of str
        Units of the coordinates (``"m"``, ``"rad"``); rate channels get ``"/s"``.
    rates : bool
        Measure the rates q̇ instead of the coordinates q.
    resolution, noise_std : float or sequence, optional
        See :class:`Sensor`.
    """

    def __init__(self, indices, labels, units, rates: bool = False, resolution=None, noise_std=None):
        self.indices = np.asarray(indices, dtype=int)
        self.rates = bool(rates)
        suffix, unit_suffix = ("_dot", "/s") if rates else ("", "")
        self.channels = tuple(f"{name}{suffix}" for name in labels)
        self.units = tuple(f"{u}{unit_suffix}" for u in units)
        super().__init__(resolution, noise_std)

    def measure(self, t, q, qd, qdd=None):
        return np.asarray(qd if self.rates else q, dtype=float)[self.indices]

    def jacobian(self, t, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """(∂y/∂q, ∂y/∂q̇), each shape (channels, dof): a selection of coordinates (1 per unit, 0 elsewhere).

        Parameters and returns as :meth:`Sensor.jacobian`.
        """
        n = len(self.channels)
        sel = np.zeros((n, np.size(q)))
        sel[np.arange(n), self.indices] = 1.0
        return (np.zeros_like(sel), sel) if self.rates else (sel, np.zeros_like(sel))

    def describe(self) -> dict:
        return {**super().describe(), "indices": self.indices.tolist(), "rates": self.rates}


def sensor_jacobian(sensor: Sensor, t: float, q, qd) -> tuple[np.ndarray, np.ndarray]:
    """(∂y/∂q, ∂y/∂q̇) of a sensor's channels at (t, q, q̇), for the linearization.

    The sensor's own :meth:`Sensor.jacobian` (a selection for a :class:`CoordinateSensor`, the exact one of the
    strain gauges); central differences of its :meth:`Sensor.measure` (step ``1e-6·max(1, |q_j|)``) where it has
    none (None).  Also importable from :mod:`flexarm.linear.linearize`, where it was first defined.

    Parameters
    ----------
    sensor : Sensor
        The sensor.
    t : float
        Time, s.
    q, qd : array_like, shape (dof,)
        Coordinates (m, rad) and rates (m/s, rad/s).

    Returns
    -------
    dy_dq, dy_dqd : ndarray, shape (len(channels), dof)
        In the channels' units per coordinate (rate) unit.

    Raises
    ------
    ParameterError
        For a sensor without a Jacobian that needs q̈ (its feedback is an algebraic loop in continuous time).
    """
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    exact = sensor.jacobian(t, q, qd)
    if exact is not None:
        return exact
    if sensor.needs_acceleration:
        raise ParameterError(f"sensor {type(sensor).__name__} measures accelerations: a continuous linearization "
                             "cannot include it")
    n = len(sensor.channels)
    Jq, Jqd = np.zeros((n, q.size)), np.zeros((n, q.size))
    for j in range(q.size):
        e = np.zeros(q.size)
        e[j] = h = 1e-6 * max(1.0, abs(q[j]))
        Jq[:, j] = (sensor.measure(t, q + e, qd) - sensor.measure(t, q - e, qd)) / (2 * h)
        e[j] = h = 1e-6 * max(1.0, abs(qd[j]))
        Jqd[:, j] = (sensor.measure(t, q, qd + e) - sensor.measure(t, q, qd - e)) / (2 * h)
    return Jq, Jqd
