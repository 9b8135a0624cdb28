"""Measured data made by flexarm: a run read through sensors with noise and quantization, as a logger would.

For testing an identification before the arm exists, and for proving one: the data come from a run at
parameters the fit is not told (and, as it should be, from a model richer than the fit's: more modes,
damping), read by the same measurement model (:mod:`.channels`: the sensors and their calibration) with
seeded white Gaussian noise and quantization to a resolution (an encoder's counts)::

    from flexarm.identification.synthetic import synthetic_record, write_csv
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    truth = load_scenario("base", ["modes.n=4", "arm.damping_ratio=0.02", "solver.output_step=0.001"])
    columns = synthetic_record(run(truth), truth, {"theta": {"resolution": 1e-5}, "strain_V": {"noise": 1e-6}},
                               seed=1)
    write_csv("move.csv", columns)       # t, the channels and the efforts F_c, T_c_theta, T_c_phi (SI)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .channels import CHANNELS, EFFORTS, simulated_channels

__all__ = ["synthetic_record", "write_csv", "measurement_noise", "base_arm_experiment", "base_arm_ringdown",
           "BASE_ARM_TRUTH", "BASE_ARM_RECORDING", "BASE_ARM_SPEC", "BASE_ARM_RINGDOWN"]


def measurement_noise(spec: dict) -> float:
    """Standard deviation of a channel's measurement error: its noise and its quantization (resolution q gives
    q/√12), combined."""
    noise = float(spec.get("noise", 0.0))
    q = float(spec.get("resolution", 0.0))
    return float(np.sqrt(noise**2 + q**2 / 12.0))


def synthetic_record(result, config, channels: dict, seed: int = 0, efforts: bool = True) -> dict:
    """Columns of a measured record of ``result`` (a run of ``config``): ``t``, each channel of ``channels``
    (name -> ``{"noise": σ, "resolution": q}``, SI) read with that noise (white, Gaussian, seeded by ``seed``
    and the channel) and then quantized to q, and the efforts ``F_c, T_c_theta, T_c_phi`` as applied
    (``efforts=True``).  All SI."""
    names = list(channels)
    unknown = [n for n in names if n not in CHANNELS]
    if unknown:
        raise ValueError(f"no such channel(s): {', '.join(unknown)}")
    true = simulated_channels(result, config, names)
    out = {"t": np.asarray(result.t, dtype=float).copy()}
    for k, name in enumerate(names):
        spec = channels[name] or {}
        rng = np.random.default_rng([int(seed), k])
        noise = float(spec.get("noise", 0.0)) * rng.standard_normal(out["t"].size)
        values = np.asarray(true[name], dtype=float) + noise
        q = float(spec.get("resolution", 0.0))
        if q > 0:
            values = np.round(values / q) * q
        out[name] = values
    if efforts:
        for u in EFFORTS:
            out[u] = np.asarray(result[u], dtype=float).copy()
    return out


def write_csv(path, columns: dict) -> Path:
    """Write ``columns`` (name -> samples) as a CSV file with a header row (full precision), atomically."""
    from ..fileio import atomic_write_text

    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    lines = [",".join(names)] + [",".join(repr(float(v)) for v in row) for row in data]
    atomic_write_text(Path(path), "\n".join(lines) + "\n")
    return Path(path)


#: The arm of :func:`base_arm_experiment`: what the fit is not told.
BASE_ARM_TRUTH = {"arm.EI": 1050.0, "arm.mp": 0.085, "arm.damping_ratio": 0.02}
#: Its recording: encoder resolutions (m, rad), gauge and accelerometer noise (strain, m/s²).
BASE_ARM_RECORDING = {"r": {"resolution": 1e-6}, "theta": {"resolution": 1e-5}, "phi": {"resolution": 1e-5},
                      "strain_V": {"noise": 1e-6}, "accel_V": {"noise": 0.01}}

BASE_ARM_SPEC = """\
# flexarm identify: EI, payload and damping of the base arm from one recorded move
name = "base-arm"
description = "the report's base move, recorded at 1 kHz; efforts replayed open loop"

[parameters]
"arm.EI" = {{ bounds = [500.0, 2000.0] }}             # N·m²; start "auto": from the ring-down frequency
"arm.mp" = {{ bounds = [0.0, 0.5] }}                  # kg
"arm.damping_ratio" = {{ bounds = [0.0, 0.2] }}

[[experiment]]
name = "move"
data = "{data}"
scenario = "base"                                   # the arm as it was run: the report's base scenario
input = "efforts"                                   # the logged efforts, replayed open loop
time = {{ column = "t", unit = "s" }}

[experiment.efforts]                                # the plant's inputs, from these columns
F_c = {{ column = "F_c", unit = "N" }}
T_c_theta = {{ column = "T_c_theta", unit = "N*m" }}
T_c_phi = {{ column = "T_c_phi", unit = "N*m" }}

[experiment.channels]                               # noise: standard deviation in the column's unit
r = {{ column = "r", unit = "mm", noise = {r} }}     # encoders: resolution / sqrt(12)
theta = {{ column = "theta", unit = "rad", noise = {theta} }}
phi = {{ column = "phi", unit = "rad", noise = {phi} }}
strain_V = {{ column = "gauge", unit = "ue", noise = {strain}, highpass = 1.0 }}   # the gauge's vibration
"""


def _logged(columns: dict) -> dict:
    """The record's columns in the logger's units: r in mm, the root strain gauge (``strain_V``) as ``gauge`` in
    microstrain; the rest SI."""
    columns["r"] = columns["r"] * 1e3  # mm
    columns["gauge"] = columns.pop("strain_V") * 1e6  # microstrain
    return columns


def base_arm_experiment(folder, seed: int = 7, t_end: float = 10.0) -> Path:
    """A recorded experiment of the base arm for identification, written into ``folder``: ``move.csv`` and the
    spec ``spec.toml`` that fits EI, the payload and the damping ratio to it; returns the spec's path.

    The arm is not the one the fit is told (:data:`BASE_ARM_TRUTH`) and richer than the fit's model (n = 4
    modes against the default n = 2); it makes the report's base move (r 1 → 2 m, θ and φ 0 → 0.5 rad, the
    servo, gravity) for ``t_end`` s, recorded at 1 kHz as a logger would (:data:`BASE_ARM_RECORDING`: encoders
    quantized to 1 µm and 10 µrad, one root strain gauge with 1 µε of noise, the tip accelerometer with
    0.01 m/s² (recorded, not fitted), the efforts the servo applied), in the logger's units (r in mm, the gauge
    in microstrain).  The gauge is high-passed at 1 Hz alike in data and model: a 2-mode model's root curvature
    under the static sag is off by more than the gauge's noise, its vibration is not (docs/identification.md).
    """
    from ..runner import run
    from ..scenarios import load_scenario

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    truth = load_scenario("base", ["modes.n=4", f"solver.t_end={float(t_end)!r}", "solver.output_step=0.001"]
                          + [f"{k}={v!r}" for k, v in BASE_ARM_TRUTH.items()])
    write_csv(folder / "move.csv", _logged(synthetic_record(run(truth), truth, BASE_ARM_RECORDING, seed=seed)))
    q = {k: BASE_ARM_RECORDING[k]["resolution"] / np.sqrt(12.0) for k in ("r", "theta", "phi")}
    spec = folder / "spec.toml"
    from ..fileio import atomic_write_text

    atomic_write_text(spec, BASE_ARM_SPEC.format(data="move.csv", r=f"{q['r'] * 1e3:.6g}", theta=f"{q['theta']:.6g}",
                                                 phi=f"{q['phi']:.6g}",
                                                 strain=f"{BASE_ARM_RECORDING['strain_V']['noise'] * 1e6:g}"))
    return spec


#: The ring-down of :func:`base_arm_ringdown`: the extension r the arm is held at (m, within arm.L2 = 2 m) and
#: the record's length (s).
BASE_ARM_RINGDOWN = {"r": 1.8, "t_end": 3.0}


def base_arm_ringdown(folder, seed: int = 8, r: float = BASE_ARM_RINGDOWN["r"],
                      t_end: float = BASE_ARM_RINGDOWN["t_end"]) -> Path:
    """A ring-down of the arm of :func:`base_arm_experiment`, written as ``folder/ringdown.csv``.

    The same arm (:data:`BASE_ARM_TRUTH`, n = 4 modes) held still by its servo at an extension within arm.L2
    (θ = φ = 0, the references at the initial pose, so the servo applies no effort and the leadscrews hold the
    rigid axes) and its beam let go at t = 0 from straight under gravity (a run's start: the modal coordinates
    zero): a free vibration about the static sag, in the plane of θ, at the extension the model describes (the
    base move's record, ``move.csv``, spends its ring-down beyond L2: errata C7).  Recorded as ``move.csv`` is
    (:data:`BASE_ARM_RECORDING`: the same columns, units and noise; r in mm, the gauge in microstrain).

    Parameters
    ----------
    folder : path
        Folder to write ``ringdown.csv`` into (created if missing).
    seed : int
        Seed of the measurement noise (``move.csv``'s is 7: independent noise).
    r : float
        Extension the arm is held at, m (0 < r <= arm.L2).
    t_end : float
        Length of the record, s (sampled at 1 kHz).

    Returns
    -------
    Path
        The path of ``ringdown.csv``.
    """
    from ..runner import run
    from ..scenarios import load_scenario

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    held = [f"initial.r={float(r)!r}", f"reference.r={float(r)!r}", "reference.theta=0.0", "reference.phi=0.0"]
    truth = load_scenario("base", ["modes.n=4", f"solver.t_end={float(t_end)!r}", "solver.output_step=0.001"] + held
                          + [f"{k}={v!r}" for k, v in BASE_ARM_TRUTH.items()])
    return write_csv(folder / "ringdown.csv",
                     _logged(synthetic_record(run(truth), truth, BASE_ARM_RECORDING, seed=seed)))
