"""Joint encoders: the rigid coordinates r [m], θ [rad], φ [rad] (and, optionally, their rates).

The report's servo reads the joints and their rates; a real drive has an encoder (position, quantized to its
resolution) and a tachometer or a differentiated encoder signal (rate).  :class:`JointEncoders` is that
measurement: a :class:`~flexarm.sensors.base.CoordinateSensor` of the rigid coordinates with per-axis
resolution (quantization at the controller's sample instants) and seeded noise.
"""

from __future__ import annotations

from .base import CoordinateSensor

__all__ = ["JointEncoders", "AXES", "AXIS_UNITS"]

AXES = ("r", "theta", "phi")
AXIS_UNITS = ("m", "rad", "rad")


class JointEncoders(CoordinateSensor):
    """Encoders (``rates=False``: channels r, theta, phi) or rate sensors (``rates=True``: r_dot, …).

    Parameters
    ----------
    axes : sequence of str
        Which rigid axes are measured (default all three), in coordinate order.
    rates : bool
        Measure the rates (m/s, rad/s) instead of the positions.
    resolution : float or sequence
        Quantization step per channel (m or rad; m/s or rad/s for rates); 0 = none.
    noise_std : float or sequence
        Standard deviation of the measurement noise per channel, in the channel's unit.
    """

    def __init__(self, axes=AXES, rates: bool = False, resolution=None, noise_std=None):
        axes = tuple(axes)
        unknown = [a for a in axes if a not in AXES]
        if unknown:
            raise ValueError(f"encoder axes {unknown}: must be among {AXES}")
        indices = [AXES.index(a) for a in axes]
        super().__init__(indices, list(axes), [AXIS_UNITS[i] for i in indices], rates=rates,
                         resolution=resolution, noise_std=noise_std)
