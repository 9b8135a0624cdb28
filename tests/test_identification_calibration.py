"""Sensor calibration and the input delay are parameters like any other: fitted from the data, with intervals.

The arm replays the report's base move (3 s) with its efforts arriving 4 ms late (``feedforward.start``), and
the logger records the θ encoder 0.2 mrad off zero (``sensors.encoder_offset_theta``) and the strain gauges with
a gain of 1.08, the out-of-plane one (W) 3 µε off zero (``sensors.strain_gain``, ``sensors.strain_offset_W``).  The fit is told the
efforts as they were commanded and that the arm started at rest at the scenario's position (``initial =
"scenario"``: a homed arm), and finds the delay, the gain and both offsets.  Started instead where its encoders
read (``initial = "data"``, the default), an encoder's offset moves the start and the reading alike: it is then
reported as not identifiable, with the experiment that would fix it (a known position).  (The in-plane gauge
V would not do for its own offset: it reads mostly the static sag, which a gain and an offset explain almost
alike, |ρ| = 0.97; the W gauge reads the vibration of the φ move about zero.)
"""

from __future__ import annotations

import pytest

from flexarm.identification import identify
from flexarm.identification.synthetic import synthetic_record, write_csv
from flexarm.references.efforts import write_effort_table
from flexarm.runner import run
from flexarm.scenarios import load_scenario

INPUTS = ("F_c", "T_c_theta", "T_c_phi")
TRUTH = {"feedforward.start": 0.004, "sensors.encoder_offset_theta": 2e-4, "sensors.strain_gain": 1.08,
         "sensors.strain_offset_W": 3e-6}
SPEC = """
name = "calibration"
[fit]
jacobian = "serial"
model_error = "none"
[parameters]
"feedforward.start" = { bounds = [0.0, 0.02] }
"sensors.encoder_offset_theta" = { bounds = [-0.01, 0.01] }
"sensors.strain_gain" = { bounds = [0.5, 1.5] }
"sensors.strain_offset_W" = { bounds = [-1e-4, 1e-4] }
[[experiment]]
name = "move"
data = "move.csv"
scenario = "base"
efforts = { F_c = { column = "F_c", unit = "N" }, T_c_theta = { column = "T_c_theta", unit = "N*m" }, T_c_phi = { column = "T_c_phi", unit = "N*m" } }
[experiment.channels]
r = { column = "r", unit = "m", noise = 1e-6 }
theta = { column = "theta", unit = "rad", noise = 1e-6 }
strain_W = { column = "strain_W", unit = "1", noise = 1e-6 }
"""


@pytest.fixture(scope="module")
def calibration(tmp_path_factory):
    folder = tmp_path_factory.mktemp("calibration")
    common = ["solver.t_end=3.0", "solver.output_step=0.002"]
    servo = run(load_scenario("base", common))
    table = write_effort_table(folder / "commanded.csv", servo.t, {u: servo[u] for u in INPUTS}, INPUTS)
    truth = load_scenario("base", common + ["controller.type=open-loop", f"feedforward.table={table}",
                                            "feedforward.interpolation=cubic"]
                          + [f"{k}={v!r}" for k, v in TRUTH.items()])
    columns = synthetic_record(run(truth), truth, {"r": {"noise": 1e-6}, "theta": {"noise": 1e-6},
                                                   "strain_W": {"noise": 1e-6}}, seed=11)
    for u in INPUTS:  # the logger has the efforts as commanded, not as they arrived
        columns[u] = servo[u]
    write_csv(folder / "move.csv", columns)
    (folder / "spec.toml").write_text(SPEC, encoding="utf-8")
    return folder, identify(folder / "spec.toml", initial="scenario")


def test_the_input_delay_and_the_sensor_calibration_are_identified(calibration):
    _, fit = calibration
    assert fit.non_identifiable == []
    for name, truth in TRUTH.items():
        lo, hi = fit.intervals[name]
        assert lo < truth < hi, (name, truth, fit.values[name], fit.standard_errors[name])
    assert fit.values["feedforward.start"] == pytest.approx(0.004, abs=1e-4)  # a tenth of a millisecond
    assert fit.values["sensors.strain_gain"] == pytest.approx(1.08, rel=5e-3)
    assert fit.values["sensors.encoder_offset_theta"] == pytest.approx(2e-4, abs=1e-6)


def test_identified_toml_carries_the_calibration_and_the_delay(calibration):
    _, fit = calibration
    config = fit.configs["move"]
    assert config.feedforward.start == fit.values["feedforward.start"]
    assert config.sensors.strain_gain == fit.values["sensors.strain_gain"]
    assert config.sensors.encoder_offset_theta == fit.values["sensors.encoder_offset_theta"]
    assert config.initial.theta == 0.0  # the homed start


def test_an_encoder_offset_with_the_start_read_from_that_encoder_is_not_identifiable(calibration):
    folder, _ = calibration
    fit = identify(folder / "spec.toml", initial="data")
    flagged = {n for issue in fit.non_identifiable for n in issue["parameters"]}
    assert "sensors.encoder_offset_theta" in flagged
    issue = next(i for i in fit.non_identifiable if "sensors.encoder_offset_theta" in i["parameters"])
    assert "known position" in issue["separating_experiment"]
