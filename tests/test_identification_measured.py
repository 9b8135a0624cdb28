"""``flexarm identify`` on data as a logger of a real arm writes it: a NetCDF file of 1-D variables in the
logger's own units (mm, mrad, µε), an external tracker of the tip, a channel whose noise nobody wrote down,
and the arm run by its own servo (``input = "controller"``: the references are known, the efforts were not
logged).

The truth: the report's base arm (n = 2, as the fit) with EI = 1050 N·m² and a 0.085 kg payload, 1.5 s of its
servo's move (the servo designed for the nominal arm), recorded at 500 Hz: encoders quantized to 1 µm and 10 µrad, the tracker's tip z with 0.1 mm of
white noise, a root strain gauge with 2 µε (its noise "estimate" in the spec).
"""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.identification import identify
from flexarm.identification.synthetic import synthetic_record
from flexarm.runner import run
from flexarm.scenarios import load_scenario

TRUTH = {"arm.EI": 1050.0, "arm.mp": 0.085}
RUN = ["solver.t_end=1.5", "solver.output_step=0.002"]
CHANNELS = {"r": {"resolution": 1e-6}, "theta": {"resolution": 1e-5}, "tip_z": {"noise": 1e-4},
            "strain_V": {"noise": 2e-6}}
#: The logger's units: column name, unit, factor from SI.
LOGGED = {"r": ("r_mm", "mm", 1e3), "theta": ("theta_mrad", "mrad", 1e3), "tip_z": ("tracker_z", "mm", 1e3),
          "strain_V": ("gauge", "ue", 1e6)}
SPEC = f"""
name = "logged-move"
[fit]
model_error = "none"
[parameters]
"arm.EI" = {{ bounds = [700.0, 1500.0], start = 1000.0 }}  # a guess 5 % off
"arm.mp" = {{ bounds = [0.0, 0.3], start = "scenario" }}
[[experiment]]
name = "move"
data = "logger.nc"
scenario = "base"
set = {RUN!r}
input = "controller"
time = {{ column = "time", unit = "ms" }}
[experiment.channels]
r = {{ column = "r_mm", unit = "mm", noise = {float(1e-3 / np.sqrt(12))!r} }}
theta = {{ column = "theta_mrad", unit = "mrad", noise = {float(1e-2 / np.sqrt(12))!r} }}
tip_z = {{ column = "tracker_z", unit = "mm", noise = 0.1 }}
strain_V = {{ column = "gauge", unit = "ue", noise = "estimate", highpass = 1.0 }}
""".replace("'", '"')


@pytest.fixture(scope="module")
def logged(tmp_path_factory):
    import xarray as xr

    from flexarm.labelled import NETCDF_ENGINE

    folder = tmp_path_factory.mktemp("measured")
    # the servo was designed for the nominal arm (the scenario's), not for the arm it runs
    nominal = load_scenario("base").arm
    designed = [f"design.arm_{k}={float(getattr(nominal, k))!r}" for k in ("m1", "mp", "rho", "EI", "g")]
    truth = load_scenario("base", RUN + designed + [f"{k}={v!r}" for k, v in TRUTH.items()])
    columns = synthetic_record(run(truth), truth, CHANNELS, seed=11, efforts=False)
    t_ms = columns["t"] * 1e3
    variables = {col: ("time", columns[name] * factor, {"units": unit}) for name, (col, unit, factor) in LOGGED.items()}
    ds = xr.Dataset(variables, coords={"time": ("time", t_ms, {"units": "ms"})})
    ds.to_netcdf(folder / "logger.nc", engine=NETCDF_ENGINE)
    (folder / "spec.toml").write_text(SPEC, encoding="utf-8")
    return identify(folder / "spec.toml", out=folder / "out", figures=False, jacobian="serial")


def test_ei_and_payload_from_a_netcdf_log_of_the_servoed_arm(logged):
    fit = logged
    for name, truth in TRUTH.items():
        value, se = fit.values[name], fit.standard_errors[name]
        # the model is the data's: the error is the noise's, a few standard errors at most
        assert abs(value - truth) < 4 * se, (name, value, se)
    assert fit.values["arm.EI"] == pytest.approx(TRUTH["arm.EI"], rel=0.01)
    assert fit.values["arm.mp"] == pytest.approx(TRUTH["arm.mp"], rel=0.02)
    assert fit.non_identifiable == []
    assert fit.record["experiments"][0]["input"] == "controller"


def test_the_loggers_units_are_read_and_the_outputs_are_si(logged):
    fit = logged
    units = {ch["channel"]: ch["unit"] for ch in fit.channels}
    assert units == {"r": "m", "theta": "rad", "tip_z": "m", "strain_V": ""}
    used = {ch["channel"]: ch["noise_used"] for ch in fit.channels}
    # the stated noise in the column's unit, used in SI
    assert used["r"] == pytest.approx(1e-6 / np.sqrt(12)) and used["tip_z"] == pytest.approx(1e-4)
    assert fit.record["experiments"][0]["samples"] == 751  # 1.5 s at 2 ms, the time column in ms


def test_a_noise_nobody_stated_is_estimated_from_the_residual(logged):
    gauge = next(ch for ch in logged.channels if ch["channel"] == "strain_V")
    assert gauge["noise_stated"] is None and gauge["noise_source"] == "estimated from the fit's residual"
    # 2 µε of white noise, high-passed at 1 Hz (which removes ~1 % of its power over 1.5 s)
    assert gauge["noise_used"] == pytest.approx(2e-6, rel=0.1)
    assert "move/strain_V" in logged.record["noise_reestimated"]
