"""The measurement model: what each measured channel is in flexarm's terms, and its value along a run.

A channel is something a real arm's data logger records, named as flexarm names it:

========================  ==================  =====================================================
channel                   quantity            sensor (its interface: :mod:`flexarm.sensors`)
========================  ==================  =====================================================
``r``, ``theta``, ``phi``  length, angle       joint encoders (:class:`~flexarm.sensors.JointEncoders`)
``r_dot`` … ``phi_dot``    (angular) velocity  tachometers (``JointEncoders(rates=True)``)
``strain_V``, ``strain_W`` strain              root strain gauges (:class:`~flexarm.sensors.RootStrainGauges`)
``strain_V_dot`` …         strain rate         their rates
``accel_V``, ``accel_W``   acceleration        tip accelerometer (:class:`~flexarm.sensors.TipAccelerometer`)
``tip_x``, ``tip_y``,      length              an external tracker of the payload (inertial frame: I
``tip_z``                                      horizontal, J vertical up, K), deflection included
``F_c``, ``T_c_theta``,    force, torque       the efforts applied (channels of a closed-loop experiment;
``T_c_phi``                                    an open-loop replay takes them as its input instead)
========================  ==================  =====================================================

:func:`simulated_channels` evaluates them along a :class:`~flexarm.results.SimulationResult` through the
sensors' own ``measure`` (no second copy of a sensor model), then applies the recorded channel's calibration
(:func:`flexarm.sensors.calibrated`: ``[sensors]`` offsets and gains).  The accelerometer needs q̈: the
derivative of the run's q̇ samples (so sample well above the highest mode the accelerometer sees).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CHANNELS", "EFFORTS", "Channel", "simulated_channels"]


@dataclass(frozen=True)
class Channel:
    """A measurable signal: its quantity (:data:`flexarm.identification.units.QUANTITIES`) and what it is."""

    name: str
    quantity: str
    description: str


def _table() -> dict:
    out = {}
    for axis, q, word in (("r", "length", "radial extension r"), ("theta", "angle", "elevation θ"),
                          ("phi", "angle", "azimuth φ")):
        out[axis] = Channel(axis, q, f"encoder of {word}")
        out[f"{axis}_dot"] = Channel(f"{axis}_dot", "velocity" if q == "length" else "angular velocity",
                                     f"rate of {word} (tachometer)")
    for d, plane in (("V", "in the plane of θ"), ("W", "normal to it")):
        out[f"strain_{d}"] = Channel(f"strain_{d}", "strain", f"root strain gauge, bending {plane}")
        out[f"strain_{d}_dot"] = Channel(f"strain_{d}_dot", "strain rate", f"rate of the root strain gauge {d}")
        out[f"accel_{d}"] = Channel(f"accel_{d}", "acceleration", f"tip accelerometer along the arm's axis {d}")
    for c in "xyz":
        out[f"tip_{c}"] = Channel(f"tip_{c}", "length", f"payload position {c} from an external tracker")
    out["F_c"] = Channel("F_c", "force", "force of the r axis")
    out["T_c_theta"] = Channel("T_c_theta", "torque", "torque of the θ axis")
    out["T_c_phi"] = Channel("T_c_phi", "torque", "torque of the φ axis")
    return out


#: Every channel flexarm can compare with a measurement, by name.
CHANNELS: dict[str, Channel] = _table()
#: The plant inputs of the arm and their quantities (the efforts a replay takes from the data).
EFFORTS = {"F_c": "force", "T_c_theta": "torque", "T_c_phi": "torque"}


def _states(result, plant):
    labels = list(plant.coordinate_labels)
    q = np.vstack([np.asarray(result[c], dtype=float) for c in labels])
    qd = np.vstack([np.asarray(result[f"{c}_dot"], dtype=float) for c in labels])
    return q, qd


def simulated_channels(result, config, names, plant=None) -> dict:
    """The recorded channels ``names`` along ``result`` (a run of ``config``), calibrated, in SI units.

    Parameters
    ----------
    result : flexarm.results.SimulationResult
    config : flexarm.parameters.RunConfig
        The run's configuration (its sensors' settings: strain-gauge depth, calibration).
    names : iterable of str
        Channels of :data:`CHANNELS`.
    plant : flexarm.plant.FlexibleArm, optional
        The run's plant (default: one of ``config``'s geometry and modes, shared by runs that differ in what no
        sensor reads).

    Returns
    -------
    dict
        name -> array of the samples of ``result``.
    """
    from ..plants import build_plant
    from ..sensors import JointEncoders, RootStrainGauges, TipAccelerometer, calibrated

    names = list(names)
    plant = plant if plant is not None else _sensing_plant(config, build_plant)
    q, qd = _states(result, plant)
    t = np.asarray(result.t, dtype=float)
    settings = config.sensors
    out = {}
    gauges = {}
    accel = None
    for name in names:
        if name in ("r", "theta", "phi"):
            values = JointEncoders(axes=(name,)).measure(t, q, qd)[0]
        elif name in ("r_dot", "theta_dot", "phi_dot"):
            values = JointEncoders(axes=(name[:-4],), rates=True).measure(t, q, qd)[0]
        elif name.startswith("strain_"):
            rates = name.endswith("_dot")
            if rates not in gauges:
                gauges[rates] = RootStrainGauges(plant.modes, settings.strain_half_depth, rates=rates).measure(t, q, qd)
            values = gauges[rates][0 if name[7] == "V" else 1]
        elif name.startswith("accel_"):
            if accel is None:
                accel = _accelerations(plant, t, q, qd, result, TipAccelerometer(plant))
            values = accel[0 if name[-1] == "V" else 1]
        elif name in ("tip_x", "tip_y", "tip_z", "F_c", "T_c_theta", "T_c_phi"):
            values = np.asarray(result[name], dtype=float)
        else:  # pragma: no cover - the spec admits only CHANNELS
            raise KeyError(name)
        out[name] = calibrated(settings, name, values)
    return out


#: Plants the sensors read, by what they read of them (see :func:`_sensing_plant`).
_PLANTS: dict = {}


def _sensing_plant(config, build_plant):
    """A plant of ``config`` for its sensors: the gauges read the mode shapes (``[modes]``, ``[model]``), the
    accelerometer the tip's kinematics (L1, the shapes) and gravity, none of them the arm's stiffness, masses or
    damping; so a fit's runs, which change those, share one plant (building one costs its modal integrals)."""
    arm = config.arm
    key = (config.plant, config.modes, config.model, arm.L1, arm.L2, arm.g)
    plant = _PLANTS.get(key)
    if plant is None:
        plant = build_plant(config)
        if len(_PLANTS) >= 8:
            _PLANTS.pop(next(iter(_PLANTS)))
        _PLANTS[key] = plant
    return plant


def _accelerations(plant, t, q, qd, result, sensor) -> np.ndarray:
    """The accelerometer's two channels at every sample, q̈ from the run's q̇ samples (the derivative of their
    cubic spline: relative error about (ω Δt)³/24 for a mode ω, 5e-4 for the base arm's second mode at 1 kHz;
    the plant's own q̈ at every sample would cost a run's time again)."""
    from scipy.interpolate import CubicSpline

    qdd = CubicSpline(t, qd, axis=1)(t, 1)
    return sensor.measure(t, q, qd, qdd)
