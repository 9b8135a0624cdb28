"""timeseries.nc, sweep.nc, the stability maps (stability_<x>_<y>.nc) and the trade-off curve (tradeoff.nc)
follow the CF conventions: the IOOS compliance-checker (its CF 1.11 suite, run offline on its shipped
standard-name table) reports no error and no warning on any of them, every variable
has a long_name and, when it is a number, UDUNITS units, names have no dots (the dotted parameter name is an
attribute), and the files of the previous version (tests/data/before_cf) still read back."""

import json
from pathlib import Path

import numpy as np
import pytest

import flexarm
from flexarm.analysis.stability import StabilityMap, stability_map
from flexarm.analysis.tradeoff import run_tradeoff
from flexarm.labels import netcdf_name, udunits
from flexarm.runner import run
from flexarm.scenarios import load_scenario
from flexarm.sweep import Sweep, run_sweep

xr = pytest.importorskip("xarray")
pytest.importorskip("netCDF4")
# compliance-checker is imported by cf_problems, not here: every worker imports every test module to collect it, and
# only the worker that runs this file needs the checker (~0.3 s of import)

BEFORE = Path(__file__).resolve().parent / "data" / "before_cf"
SHORT = ["solver.t_end=0.05", "solver.output_step=0.01"]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    out = tmp_path_factory.mktemp("cf")
    result = run(load_scenario("base", SHORT))
    result.save(out / "run", formats=("csv", "netcdf"))
    # a list part (explicit points: the case dimension, a swept coordinate along it) crossed with a grid
    sweep = Sweep(scenario="rigid", overrides=["solver.t_end=0.3"], points=[{"arm.mp": 0.1}, {"arm.mp": 0.3}],
                  grid={"servo.frequency_scale": [1.0, 2.0], "arm.EI": [900.0, 1121.9]})
    run_sweep(sweep, out / "sweep", jobs=1, progress=False)
    # a stability map over a dotted parameter, and the trade-off curve (its sweep on the rigid arm, short)
    smap = stability_map(load_scenario("base-g0"), "servo_scale", [1.0, 4.0], "arm.EI", [2.0, 1121.9], points=1)
    smap.write_dataset(out / "stability_servo_scale_arm.EI.nc")
    tradeoff = run_tradeoff(out / "tradeoff", scenario="rigid", scales=(1.0, 2.0), t_end=0.3, jobs=1,
                            include_fast=False, progress=False)
    return {"timeseries": out / "run" / "timeseries.nc", "sweep": out / "sweep" / "sweep.nc", "run": out / "run",
            "sweep_dir": out / "sweep", "result": result, "smap": smap,
            "stability": out / "stability_servo_scale_arm.EI.nc", "tradeoff": Path(tradeoff["dataset"])}


def cf_problems(path, tmp_path) -> dict:
    """compliance-checker's CF findings on ``path``: {"Errors": [...], "Warnings": [...]} (messages)."""
    runner = pytest.importorskip("compliance_checker.runner")
    report = tmp_path / f"{Path(path).stem}-cf.json"
    runner.CheckSuite.load_all_available_checkers()
    runner.ComplianceChecker.run_checker(str(path), ["cf"], 0, "normal", output_filename=str(report),
                                         output_format="json")
    found = json.loads(report.read_text())["cf"]
    out = {}
    for level, key in (("Errors", "high_priorities"), ("Warnings", "medium_priorities")):
        out[level] = [f"{c['name']}: {m}" for c in found[key] if c["value"][0] < c["value"][1]
                      for m in (c["msgs"] or ["failed"])]
    return out


@pytest.mark.parametrize("name", ["timeseries", "sweep", "stability", "tradeoff"])
def test_the_cf_checker_finds_nothing_to_correct(files, name, tmp_path):
    problems = cf_problems(files[name], tmp_path)
    assert problems == {"Errors": [], "Warnings": []}, problems


def test_the_checker_does_find_the_previous_versions_faults(tmp_path):
    """The check can fail: the timeseries.nc written before the CF conventions has errors (its coordinate t
    has a fill value) and warnings (no Conventions, dotted attribute names).  (Its sweep.nc, with no
    long_name on the metrics, fails too; one file keeps the test's cost at ~3 s of CPU.)"""
    problems = cf_problems(BEFORE / "run" / "timeseries.nc", tmp_path)
    assert any("_FillValue" in e for e in problems["Errors"]), problems
    assert any("Conventions" in w for w in problems["Warnings"]), problems


def _every_variable_is_labelled(ds):
    import cf_units

    for name, var in ds.variables.items():
        assert name == netcdf_name(name), name  # letters, digits, underscores (CF §2.3)
        assert var.attrs.get("long_name"), name
        if var.dtype.kind in "fiu":
            cf_units.Unit(var.attrs["units"])  # a unit UDUNITS parses
    assert not [k for k in ds.attrs if k != netcdf_name(k)]


def test_timeseries_nc_has_a_cf_time_coordinate_and_labelled_variables(files):
    with xr.open_dataset(files["timeseries"], decode_times=False) as ds:
        _every_variable_is_labelled(ds)
        t = ds["t"]
        assert t.attrs["standard_name"] == "time" and t.attrs["axis"] == "T" and "_FillValue" not in t.encoding
        assert t.attrs["units"].startswith("seconds since ")
        np.testing.assert_array_equal(t.values, files["result"].t)  # the seconds, bit for bit
        assert ds.attrs["Conventions"] == "CF-1.11" and ds.attrs["arm_EI"] == 1121.9
    with xr.open_dataset(files["timeseries"]) as decoded:  # a CF reader sees times from the reference date
        elapsed = (decoded["t"].values - decoded["t"].values[0]) / np.timedelta64(1, "s")
        np.testing.assert_allclose(elapsed, files["result"].t, atol=1e-9)


def test_sweep_nc_names_its_coordinates_without_dots_and_keeps_the_parameter(files):
    ds = flexarm.load_sweep(files["sweep_dir"])
    _every_variable_is_labelled(ds)
    assert ds.sizes == {"case": 2, "servo_frequency_scale": 2, "arm_EI": 2}
    assert ds.arm_EI.attrs["parameter"] == "arm.EI" and ds.arm_EI.attrs["units"] == "N*m^2"
    assert ds.arm_mp.dims == ("case",) and ds.arm_mp.attrs["parameter"] == "arm.mp"
    assert ds.servo_frequency_scale.attrs["units"] == "1" and ds.overshoot_phi.attrs["units"] == "%"
    assert ds.peak_T_c_theta.attrs["units"] == "N*m" and ds.steps.attrs["units"] == "1"
    assert "settling" in ds.settling_time_phi.attrs["long_name"]
    # the dataset rebuilt from the record (no sweep.nc) has the same form
    (files["sweep_dir"] / "sweep.nc").rename(files["sweep_dir"] / "sweep.nc.kept")
    try:
        rebuilt = flexarm.load_sweep(files["sweep_dir"])
    finally:
        (files["sweep_dir"] / "sweep.nc.kept").rename(files["sweep_dir"] / "sweep.nc")
    assert list(rebuilt.coords) == list(ds.coords) and rebuilt.arm_EI.attrs == ds.arm_EI.attrs
    np.testing.assert_array_equal(rebuilt.settling_time_phi.values, ds.settling_time_phi.values)


def test_swept_coordinates_are_labelled_shortly_by_parameter_and_unit(files):
    """A swept coordinate's long_name is a label, not a paragraph (xarray's axis label is ``long_name
    [units]``): at most 40 characters, naming the parameter (the report's symbol, or its words); the whole
    description is kept as ``description``.  Likewise the stability map's and the trade-off's axes."""
    from xarray.plot.utils import label_from_attrs

    from flexarm.sweep.spec import variable_doc

    expected = {"arm_EI": ("EI", "N*m^2"), "arm_mp": ("mp", "kg"), "servo_frequency_scale": ("frequency scale", "1")}
    ds = flexarm.load_sweep(files["sweep_dir"])
    with xr.open_dataset(files["stability"]) as smap, xr.open_dataset(files["tradeoff"]) as tradeoff:
        coords = [ds[c] for c in expected] + [smap["arm_EI"], tradeoff["servo_frequency_scale"]]
        for coord in coords:
            name, unit = expected[coord.name]
            long_name = coord.attrs["long_name"]
            assert len(long_name) <= 40 and name in long_name, long_name
            assert coord.attrs["units"] == unit
            axis = label_from_attrs(coord)  # what a plot's axis says (xarray wraps it at 30 characters)
            assert " ".join(axis.split()) == f"{long_name} [{unit}]" and axis.count("\n") <= 1, axis
            assert variable_doc(coord.attrs["parameter"])[1] in coord.attrs["description"]
    # every parameter and derived variable has such a label
    from flexarm.parameters import PARAMETER_DOCS, PARAMETER_LABELS
    from flexarm.sweep.spec import DERIVED_LABELS

    assert set(PARAMETER_LABELS) == set(PARAMETER_DOCS)
    assert all(0 < len(label) <= 40 for label in [*PARAMETER_LABELS.values(), *DERIVED_LABELS.values()])
    # the description was a paragraph where the label is short
    assert len(variable_doc("servo.frequency_scale")[1]) > 100


def test_the_stability_map_and_the_tradeoff_curve_name_their_parameters_without_dots(files):
    with xr.open_dataset(files["stability"]) as ds:
        _every_variable_is_labelled(ds)
        assert ds.attrs["Conventions"] == "CF-1.11" and ds.growth_rate.dims == ("arm_EI", "servo_scale")
        assert ds.arm_EI.attrs["parameter"] == "arm.EI" and ds.arm_EI.attrs["units"] == "N*m^2"
        assert ds.servo_scale.attrs["units"] == "1" and ds.growth_rate.attrs["units"] == "1/s"
        assert "_FillValue" not in ds.arm_EI.encoding  # a coordinate has no missing values (CF 2.5.1)
        back = StabilityMap.from_dataset(ds)  # read back: the same map
        smap = files["smap"]
        assert (back.x_name, back.y_name) == ("servo_scale", "arm.EI")
        np.testing.assert_array_equal(back.growth, smap.growth)
        assert (back.verdicts == smap.verdicts).all()
    with xr.open_dataset(files["tradeoff"]) as ds:
        _every_variable_is_labelled(ds)
        assert ds.attrs["Conventions"] == "CF-1.11" and ds.sizes == {"servo_frequency_scale": 2}
        assert ds.servo_frequency_scale.attrs["parameter"] == "servo.frequency_scale"
        assert ds.servo_frequency_scale.values.tolist() == [1.0, 2.0]
        assert ds.settling_time_phi.attrs["units"] == "s" and ds.omega_phi.attrs["units"] == "rad/s"
        assert ds.residual_peak_tip.attrs["units"] == "m" and ds.overshoot_r.attrs["units"] == "%"
        # the servo's frequencies scale with s: omega(s = 2) = 2 omega(s = 1)
        np.testing.assert_allclose(ds.omega_phi.values[1], 2 * ds.omega_phi.values[0], rtol=1e-12)


def test_a_stability_map_of_the_previous_version_still_reads_back():
    """Before CF the map's dimensions were the dotted parameter names."""
    growth = np.array([[-0.1, 0.2], [-0.3, -0.2]])
    old = xr.Dataset({"growth_rate": (("arm.EI", "servo_scale"), growth),
                      "verdict": (("arm.EI", "servo_scale"), np.array([["stable", "unstable"], ["stable", "stable"]]))},
                     coords={"arm.EI": [2.0, 1121.9], "servo_scale": [1.0, 4.0]},
                     attrs={"x": "servo_scale", "y": "arm.EI", "marks": "{}", "definition": "{}"})
    back = StabilityMap.from_dataset(old)
    np.testing.assert_array_equal(back.growth, growth)
    assert back.y_values.tolist() == [2.0, 1121.9] and back.verdicts[0, 1] == "unstable"


def test_files_of_the_previous_version_still_read_back():
    run = flexarm.load_run(BEFORE / "run")  # its run.json names timeseries.nc
    record = json.loads((BEFORE / "run" / "run.json").read_text())
    assert run.status == "completed" and len(run.t) == record["samples"] == 5
    assert run.units["t"] == "s" and run.units == record["columns"]
    old = flexarm.load_sweep(BEFORE / "sweep")  # dotted names, display units: given today's form
    assert old.sizes == {"arm_mp": 2, "servo_frequency_scale": 2}
    assert old.arm_mp.attrs["parameter"] == "arm.mp" and old.arm_mp.attrs["units"] == "kg"
    assert old.servo_frequency_scale.attrs["units"] == "1" and old.arm_mp.values.tolist() == [0.1, 0.2]
    assert (old.status == "completed").all() and old.sel(arm_mp=0.2, servo_frequency_scale=2).steps > 0


def test_units_in_udunits_form():
    assert [udunits(u) for u in ("N·m²", "kg/m³", "N·s^½", "", "N*m", "state units (m, rad)")] == [
        "N*m^2", "kg/m^3", "N*s^0.5", "1", "N*m", "1"]
