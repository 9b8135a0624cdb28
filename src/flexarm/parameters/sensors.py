"""``[sensors]``: what the controllers measure — encoders, root strain gauges, a tip accelerometer."""

from __future__ import annotations

from dataclasses import dataclass

from ._spec import _NONNEG, _POS, AXES, _normalise_fields, _real, _Spec

_UNIT = {"r": "m", "theta": "rad", "phi": "rad"}

_SENSOR_SPECS: dict[str, _Spec] = {}
for _a in AXES:
    _SENSOR_SPECS[f"encoder_resolution_{_a}"] = _real(_UNIT[_a], f"encoder resolution (quantization step) of {_a}; "
                                                      "0: ideal (sampled controllers only)", **_NONNEG)
for _a in AXES:
    _SENSOR_SPECS[f"encoder_noise_{_a}"] = _real(_UNIT[_a], f"encoder noise standard deviation of {_a} (sampled "
                                                 "controllers only)", **_NONNEG)
_SENSOR_SPECS["strain_half_depth"] = _real("m", "distance h/2 of the root strain gauges from the neutral axis", **_POS)
_SENSOR_SPECS["strain_resolution"] = _real("", "strain gauge resolution (strain; sampled controllers only)", **_NONNEG)
_SENSOR_SPECS["strain_noise"] = _real("", "strain gauge noise standard deviation (strain; sampled only)", **_NONNEG)
_SENSOR_SPECS["accelerometer_noise"] = _real("m/s²", "tip accelerometer noise standard deviation (sampled only)",
                                             **_NONNEG)
# Calibration of the recorded channels, reading = gain · true value + offset: what a data logger writes and
# identification compares (flexarm.sensors.calibrated); the controllers' feedback reads its sensors without it.
_CAL = "(recorded channel: reading = gain·true + offset; not seen by the feedback)"
for _a in AXES:
    _SENSOR_SPECS[f"encoder_offset_{_a}"] = _real(_UNIT[_a], f"zero offset of the encoder of {_a} {_CAL}")
_SENSOR_SPECS["strain_gain"] = _real("", f"gain of both strain gauges (gauge factor, bridge) {_CAL}", **_POS)
for _d in ("V", "W"):
    _SENSOR_SPECS[f"strain_offset_{_d}"] = _real("", f"zero offset (strain) of the strain gauge {_d} {_CAL}")
_SENSOR_SPECS["accelerometer_gain"] = _real("", f"gain of the tip accelerometer {_CAL}", **_POS)
for _d in ("V", "W"):
    _SENSOR_SPECS[f"accelerometer_offset_{_d}"] = _real("m/s²", f"zero offset of the tip accelerometer {_d} {_CAL}")
del _a, _d


@dataclass(frozen=True)
class SensorSettings:
    """Measurement models (TOML table ``[sensors]``); see :mod:`flexarm.sensors`.

    Quantization and noise act at a sampled controller's sample instants (``controller.sample_time``); a
    continuous controller reads ideal sensors (giving them with a continuous controller is an error).

    Parameters
    ----------
    encoder_resolution_r, encoder_resolution_theta, encoder_resolution_phi : float
        Quantization step, m and rad (>= 0). Defaults 0.
    encoder_noise_r, encoder_noise_theta, encoder_noise_phi : float
        Noise standard deviation, m and rad (>= 0). Defaults 0.
    strain_half_depth : float
        Gauge distance from the neutral axis, m (> 0). Default 0.0136: the outer radius of a thin-walled
        aluminium tube (E = 70 GPa) with the report's A2 = 1.73e-4 m² and EI = 1121.9 N·m², R = √(2 EI/(E A2)).
    strain_resolution, strain_noise : float
        Strain gauge quantization step and noise standard deviation (strain, >= 0). Defaults 0.
    accelerometer_noise : float
        Tip accelerometer noise standard deviation, m/s² (>= 0). Default 0.
    encoder_offset_r, encoder_offset_theta, encoder_offset_phi : float
        Zero offset of the recorded encoder channels, m and rad. Default 0.
    strain_gain : float
        Gain of the recorded strain channels (> 0; both gauges). Default 1.
    strain_offset_V, strain_offset_W : float
        Zero offset of the recorded strain channels (strain). Default 0.
    accelerometer_gain : float
        Gain of the recorded accelerometer channels (> 0). Default 1.
    accelerometer_offset_V, accelerometer_offset_W : float
        Zero offset of the recorded accelerometer channels, m/s². Default 0.

    The calibration (offsets and gains) describes the recorded channels, reading = gain · true value + offset
    (:func:`flexarm.sensors.calibrated`): what a data logger writes and what ``flexarm identify`` compares
    with the model (and can fit).  The controllers' feedback reads its sensors without it (their errors are
    the resolution and the noise above).
    """

    encoder_resolution_r: float = 0.0
    encoder_resolution_theta: float = 0.0
    encoder_resolution_phi: float = 0.0
    encoder_noise_r: float = 0.0
    encoder_noise_theta: float = 0.0
    encoder_noise_phi: float = 0.0
    strain_half_depth: float = 0.0136
    strain_resolution: float = 0.0
    strain_noise: float = 0.0
    accelerometer_noise: float = 0.0
    encoder_offset_r: float = 0.0
    encoder_offset_theta: float = 0.0
    encoder_offset_phi: float = 0.0
    strain_gain: float = 1.0
    strain_offset_V: float = 0.0
    strain_offset_W: float = 0.0
    accelerometer_gain: float = 1.0
    accelerometer_offset_V: float = 0.0
    accelerometer_offset_W: float = 0.0

    def __post_init__(self) -> None:
        _normalise_fields(self, _SENSOR_SPECS, "sensors")

    def encoder_resolution(self) -> tuple:
        return tuple(getattr(self, f"encoder_resolution_{a}") for a in AXES)

    def encoder_noise(self) -> tuple:
        return tuple(getattr(self, f"encoder_noise_{a}") for a in AXES)

    @staticmethod
    def encoder_noise_keys() -> tuple:
        """The entries of :meth:`encoder_noise` (``sensors.encoder_noise_r``, …), for the sensors' messages."""
        return tuple(f"sensors.encoder_noise_{a}" for a in AXES)

    def encoder_offset(self) -> tuple:
        return tuple(getattr(self, f"encoder_offset_{a}") for a in AXES)
