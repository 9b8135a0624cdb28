"""Sweep results as an N-dimensional dataset, sampled studies, configuration lists, and bad input."""

import csv
import json
import sys

import numpy as np
import pytest

import flexarm
from flexarm.cli import main
from flexarm.errors import ParameterError
from flexarm.optional import MissingExtraError
from flexarm.sweep import (
    SampleSpec,
    Sweep,
    SweepError,
    load_spec,
    read_metrics_csv,
    run_configs,
    run_sweep,
)
from flexarm.sweep.sampling import Choice, LogUniform, Normal, Uniform

xr = pytest.importorskip("xarray")
pytest.importorskip("netCDF4")

# the rigid model: milliseconds per run.  The slowest axis (θ with reference r = 1.8 m, the report's servo)
# settles at 5.41 s, on 6, 7 and 9 s runs alike; a 6 s run would show it in the band for less than the settling
# dwell (a tenth of the run) after that, a 7 s run for more
FAST = ["solver.t_end=7", "solver.rtol=1e-6"]


@pytest.fixture(scope="module")
def grid_sweep(tmp_path_factory):
    """A 3 x 2 grid of the rigid model whose reference r = -0.5 fails (r reaches 0)."""
    out = tmp_path_factory.mktemp("grid")
    sweep = Sweep(scenario="rigid", overrides=list(FAST),
                  grid={"reference.r": [-0.5, 1.5, 1.8], "servo.frequency_scale": [1.0, 1.5]})
    outcome = run_sweep(sweep, out, jobs=1, progress=False)
    return out, outcome


def test_grid_sweep_is_a_dataset_with_one_dimension_per_parameter(grid_sweep):
    out, outcome = grid_sweep
    ds = flexarm.load_sweep(out)  # reads sweep.nc
    assert (out / "sweep.nc").is_file() and outcome.dataset == str(out / "sweep.nc")
    # CF names: no dots (a coordinate per swept parameter, the dotted name kept as its attribute)
    assert ds.sizes == {"reference_r": 3, "servo_frequency_scale": 2}
    assert ds.reference_r.values.tolist() == [-0.5, 1.5, 1.8] and ds.reference_r.attrs["parameter"] == "reference.r"
    assert ds["reference_r"].attrs["units"] == "m" and "swept" in ds["reference_r"].attrs["description"]
    assert "servo natural frequencies" in ds["servo_frequency_scale"].attrs["description"]
    assert ds["servo_frequency_scale"].attrs["units"] == "1"
    assert ds["settling_time_theta"].attrs["units"] == "s" and ds["overshoot_r"].attrs["units"] == "%"
    # the failed runs: NaN metrics, status and reason kept
    failed = ds.sel(reference_r=-0.5)
    assert (failed.status == "failed").all() and all("r reached solver.r_min" in e for e in failed.error.values.ravel())
    assert np.isnan(failed.settling_time_theta).all()
    good = ds.where(ds.status == "completed", drop=True)
    assert good.sizes["reference_r"] == 2 and np.isfinite(good.final_error_theta).all()
    # the same numbers as the table, cell for cell
    for row in read_metrics_csv(out / "metrics.csv"):
        cell = ds.sel(reference_r=row["reference.r"], servo_frequency_scale=row["servo.frequency_scale"])
        assert str(cell.run_id.values) == row["run_id"] and str(cell.status.values) == row["status"]
        if row["status"] == "completed":
            for k in ("settling_time_theta", "overshoot_phi", "final_error_r", "steps"):
                assert float(cell[k]) == pytest.approx(row[k], rel=1e-12, nan_ok=True)
    # the servo 1.5 times faster settles θ 1.5 times sooner (the rigid loops keep their pole pattern)
    st = good.settling_time_theta
    ratio = st.sel(servo_frequency_scale=1.0) / st.sel(servo_frequency_scale=1.5)
    np.testing.assert_allclose(ratio.values, 1.5, rtol=0.05)


def test_dataset_is_rebuilt_from_the_record_without_sweep_nc(grid_sweep, tmp_path):
    import shutil

    out, _ = grid_sweep
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    (copy / "sweep.nc").unlink()
    a, b = flexarm.load_sweep(out), flexarm.load_sweep(copy)
    assert a.sizes == b.sizes
    np.testing.assert_array_equal(a.settling_time_phi.values, b.settling_time_phi.values)
    assert (a.status.values == b.status.values).all()


def test_points_and_zip_crossed_with_a_grid_give_a_case_dimension(tmp_path):
    sweep = Sweep(scenario="rigid", overrides=list(FAST), points=[{"arm.mp": 0.3}],
                  zipped={"servo.zeta_r": [0.9, 1.0]}, grid={"servo.omega_r": [3.0, 4.0]})
    run_sweep(sweep, tmp_path, jobs=1, progress=False)
    ds = flexarm.load_sweep(tmp_path)
    assert ds.sizes == {"case": 3, "servo_omega_r": 2}
    assert np.isnan(ds["servo_zeta_r"].values[0]) and ds["servo_zeta_r"].values[1:].tolist() == [0.9, 1.0]
    assert ds["arm_mp"].values[0] == 0.3 and ds["arm_mp"].attrs["units"] == "kg"
    assert ds["arm_mp"].attrs["parameter"] == "arm.mp" and ds["servo_zeta_r"].attrs["parameter"] == "servo.zeta_r"
    assert ds["servo_omega_r"].attrs["units"] == "rad/s" and ds.status.dims == ("case", "servo_omega_r")


def test_run_configs_runs_labelled_configurations_resumably(tmp_path):
    from flexarm.scenarios import load_scenario

    pairs = [({"controller": f"omega_phi={w:g}", "arm": k}, load_scenario("rigid", [*FAST, f"servo.omega_phi={w}",
                                                                                     f"arm.mp={0.1 + 0.1 * k}"]))
             for w in (6.0, 8.0) for k in range(2)]
    pairs.append(("duplicate of the first", pairs[0][1]))
    first = run_configs(pairs, tmp_path, jobs=1, progress=False, spec={"study": "test"})
    assert (first.points, first.runs, first.computed) == (5, 4, 4)  # the duplicate runs once
    rows = read_metrics_csv(tmp_path / "metrics.csv")
    assert [r["controller"] for r in rows[:4]] == ["omega_phi=6", "omega_phi=6", "omega_phi=8", "omega_phi=8"]
    assert rows[4]["label"] == "duplicate of the first" and rows[4]["run_id"] == rows[0]["run_id"]
    doc = json.loads((tmp_path / "sweep.json").read_text())
    assert doc["kind"] == "configs" and doc["spec"] == {"study": "test"} and doc["state"] == "finished"
    assert doc["points"][1]["config"]["arm"]["mp"] == pytest.approx(0.2)  # what ran, in full
    ds = flexarm.load_sweep(tmp_path)
    assert ds.sizes == {"case": 5} and ds.controller.values[2] == "omega_phi=8"
    again = run_configs(pairs, tmp_path, jobs=1, progress=False)
    assert (again.reused, again.computed) == (4, 0)
    with pytest.raises(SweepError, match="not a RunConfig"):
        run_configs([("x", {"arm": {}})], tmp_path / "bad", jobs=1, progress=False)


# --------------------------------------------------------------------------- sampling


def test_latin_hypercube_puts_one_sample_in_each_stratum_of_every_distribution():
    n = 40
    spec = SampleSpec(parameters={"a": Uniform(2.0, 4.0), "b": LogUniform(1.0, 1000.0),
                                  "c": Normal(0.2, 0.02, 0.15, 0.26), "d": Choice((0, 2))},
                      n=n, method="lhs", seed=11)
    u = spec.unit_sample()
    for k in range(u.shape[1]):  # one entry in each [i/n, (i+1)/n)
        assert sorted(np.floor(u[:, k] * n).astype(int).tolist()) == list(range(n))
    pts = spec.draw()
    a = np.array([p["a"] for p in pts])
    b = np.array([p["b"] for p in pts])
    c = np.array([p["c"] for p in pts])
    assert sorted(np.floor((a - 2.0) / 2.0 * n).astype(int).tolist()) == list(range(n))
    assert sorted(np.floor(np.log10(b) / 3.0 * n).astype(int).tolist()) == list(range(n))  # strata in log
    assert c.min() >= 0.15 and c.max() <= 0.26
    from scipy import stats

    # the truncated normal's CDF maps the samples back onto the strata
    cdf = stats.truncnorm.cdf(c, (0.15 - 0.2) / 0.02, (0.26 - 0.2) / 0.02, loc=0.2, scale=0.02)
    assert sorted(np.floor(cdf * n + 1e-9).astype(int).tolist()) == list(range(n))
    assert sorted(p["d"] for p in pts) == [0] * (n // 2) + [2] * (n // 2)
    assert spec.draw() == pts  # reproducible from the seed
    assert SampleSpec(parameters=spec.parameters, n=n, seed=12).draw() != pts
    rnd = SampleSpec(parameters={"a": Uniform(0.0, 1.0)}, n=2000, method="random", seed=3).draw()
    x = np.array([p["a"] for p in rnd])
    assert 0.0 <= x.min() and x.max() <= 1.0 and abs(x.mean() - 0.5) < 0.03


def test_an_integer_parameter_sampled_continuously_is_told_the_choice_as_the_caller_writes_it():
    """A uniform distribution of modes.n in a spec's table (or Sweep.from_dict) is told the choice as a table; flexarm
    sweep's --sample as its option's text (it said --sample to a TOML file's author)."""
    from flexarm.sweep.sampling import parse_sample_option

    with pytest.raises(SweepError, match=r"^sweep: sweep\.sample\.parameters\.modes\.n: modes\.n is an integer .*: a "
                       r"uniform distribution draws real numbers; sample its values with choice \(\{ distribution = "
                       r"\"choice\", values = \[v1, v2, \.\.\.\] \}\)$"):
        Sweep.from_dict({"sweep": {"sample": {"n": 4, "parameters": {"modes.n": {
            "distribution": "uniform", "low": 1, "high": 3}}}}})
    with pytest.raises(ParameterError, match=r"sample its values with choice \(--sample KEY=choice:v1,v2,\.\.\.\)$"):
        parse_sample_option("modes.n=uniform:1:3")


def test_sample_spec_errors_name_the_parameter_and_the_rule():
    with pytest.raises(SweepError, match=r"sweep.sample.parameters.arm.EI.high .* must be > low"):
        Sweep.from_dict({"sweep": {"sample": {"n": 4, "parameters": {"arm.EI": {
            "distribution": "uniform", "low": 5.0, "high": 1.0}}}}})
    with pytest.raises(SweepError, match="distribution = 'gauss' is invalid"):
        Sweep.from_dict({"sweep": {"sample": {"parameters": {"arm.EI": {"distribution": "gauss"}}}}})
    with pytest.raises(SweepError, match="loguniform.*low|low.*> 0"):
        Sweep.from_dict({"sweep": {"sample": {"parameters": {"arm.EI": {
            "distribution": "loguniform", "low": 0.0, "high": 1.0}}}}})
    with pytest.raises(ParameterError, match="sweep.sample.n = 0"):
        SampleSpec(parameters={"a": Uniform(0, 1)}, n=0)
    # a continuous draw of an integer parameter: every sample refused, one line per point ("modes.n = 2.26...")
    for kind, args in (("uniform", {"low": 1, "high": 3}), ("normal", {"mean": 2.0, "std": 1.0})):
        with pytest.raises(SweepError, match=f"modes.n is an integer .*: a {kind} distribution draws real numbers"):
            Sweep.from_dict({"sweep": {"sample": {"n": 4, "parameters": {"modes.n": {"distribution": kind, **args}}}}})
    assert Sweep.from_dict({"sweep": {"sample": {"n": 4, "parameters": {"modes.n": {
        "distribution": "choice", "values": [1, 2]}}}}}) is not None
    # low + u (high - low) with a width beyond the largest double drew inf for every sample, named as the point's
    with pytest.raises(SweepError, match=r"arm.EI: \[low, high\] = \[-1e\+308, 1e\+308\] is out of range: its width"):
        Sweep.from_dict({"sweep": {"sample": {"n": 4, "parameters": {"arm.EI": {
            "distribution": "uniform", "low": -1e308, "high": 1e308}}}}})


def test_the_sampling_example_is_valid_and_crosses_samples_with_the_grid():
    from pathlib import Path

    sweep = load_spec(Path(__file__).resolve().parent.parent / "examples" / "sample_robustness.toml")
    points = sweep.resolve()
    assert len(points) == 400 and sweep.shape() == {"list_dim": "sample", "list_size": 200,
                                                   "grid": {"servo.frequency_scale": [1.0, 2.0]}}
    ei = [p.config.arm.EI for p in points[::2]]
    assert 1010.0 <= min(ei) and max(ei) <= 1235.0 and len(set(ei)) == 200
    assert points[0].config.arm.EI == points[1].config.arm.EI  # one sample, both servo speeds


def test_sampled_study_writes_summary_statistics_and_the_distribution_figure(tmp_path, capsys):
    args = ["sweep", "rigid", "--sample", "arm.mp=uniform:0.1:0.4", "--sample", "servo.omega_phi=loguniform:5:10",
            "--samples", "8", "--seed", "4", "--set", "solver.t_end=3", "--set", "solver.rtol=1e-6",
            "--out", str(tmp_path), "--jobs", "1", "--quiet"]
    assert main(args) == 0
    closing = capsys.readouterr().out.splitlines()[-1]  # names every file the study wrote, as a grid's does
    assert all(str(tmp_path / name) in closing for name in ("metrics.csv", "metrics.json", "sweep.nc", "summary.csv",
                                                            "distributions.png")) and "summary.json" in closing
    rows = read_metrics_csv(tmp_path / "metrics.csv")
    assert len(rows) == 8 and len({r["arm.mp"] for r in rows}) == 8
    stats = {(r["metric"]): r for r in csv.DictReader(open(tmp_path / "summary.csv", newline=""))}
    x = np.array([r["overshoot_phi"] for r in rows])
    s = stats["overshoot_phi"]
    assert float(s["mean"]) == pytest.approx(x.mean(), rel=1e-12) and float(s["p50"]) == pytest.approx(np.median(x))
    assert float(s["std"]) == pytest.approx(x.std(ddof=1), rel=1e-12) and s["unit"] == "%" and s["completed"] == "8"
    assert (tmp_path / "distributions.png").stat().st_size > 10_000
    ds = flexarm.load_sweep(tmp_path)
    assert ds.sizes == {"sample": 8} and ds["arm_mp"].dims == ("sample",) and ds.arm_mp.attrs["parameter"] == "arm.mp"
    doc = json.loads((tmp_path / "sweep.json").read_text())
    assert doc["spec"]["sample"]["seed"] == 4 and doc["summary"]["figure"].endswith("distributions.png")
    capsys.readouterr()
    assert main(args + ["--json"]) == 0  # resumed: the same samples, all reused
    assert json.loads(capsys.readouterr().out)["reused"] == 8


# --------------------------------------------------------------------------- bad input, missing extras


def test_unknown_parameter_and_empty_grid_are_clear_errors_with_exit_2(tmp_path, capsys):
    assert main(["sweep", "rigid", "--grid", "arm.EII=1,2", "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert "unknown sweep variable 'arm.EII'" in err and "did you mean 'arm.EI'" in err and "Traceback" not in err
    spec = tmp_path / "empty.toml"
    spec.write_text('[sweep]\nscenario = "rigid"\n[sweep.grid]\n"arm.mp" = []\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "b")]) == 2
    assert "'arm.mp' has no values" in capsys.readouterr().err
    with pytest.raises(SweepError, match="empty grid"):
        Sweep(scenario="rigid", grid={"arm.mp": []}).resolve()
    assert main(["sweep", "rigid", "--range", "arm.mp=0.1:0.2:0", "--out", str(tmp_path / "c")]) == 2
    assert not any((tmp_path / d).exists() for d in "abc")


def test_a_missing_extra_names_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "xarray", None)  # import xarray -> ImportError: no 'data' extra
    monkeypatch.setitem(sys.modules, "netCDF4", None)
    monkeypatch.setitem(sys.modules, "distributed", None)
    monkeypatch.delitem(sys.modules, "flexarm.sweep.dask_engine", raising=False)
    out = run_sweep(Sweep(scenario="rigid", overrides=list(FAST), grid={"arm.mp": [0.2]}), tmp_path / "s", jobs=1,
                    progress=False)
    assert out.computed == 1 and not (tmp_path / "s" / "sweep.nc").exists()
    assert "not written" in out.dataset and "flexarm[data]" in out.dataset  # the sweep itself works without it
    with pytest.raises(MissingExtraError, match=r"'data' extra"):
        flexarm.load_sweep(tmp_path / "s")
    assert main(["sweep", "rigid", "--grid", "arm.mp=0.2", "--scheduler", "local:2", "--out", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err
    assert "'dask' extra" in err and "pip install 'flexarm[dask]'" in err and not (tmp_path / "d").exists()
    assert "dask[distributed]" in err


def test_stability_map_and_tradeoff_curve_take_the_dataset_form(tmp_path):
    from flexarm.analysis.stability import StabilityMap, stability_map
    from flexarm.scenarios import load_scenario

    smap = stability_map(load_scenario("base-g0"), "servo_scale", [1.0, 4.0], "arm.EI", [2.0, 1121.9], points=1)
    path = smap.write_dataset(tmp_path / "map.nc")
    ds = xr.load_dataset(path)
    assert ds.growth_rate.dims == ("arm_EI", "servo_scale") and ds.growth_rate.attrs["units"] == "1/s"
    assert ds.arm_EI.attrs["units"] == "N*m^2" and ds.arm_EI.attrs["parameter"] == "arm.EI"
    back = StabilityMap.from_dataset(ds)
    np.testing.assert_array_equal(back.growth, smap.growth)
    assert (back.verdicts == smap.verdicts).all() and back.boundary() == smap.boundary()
    # the soft beam with a fast servo is the unstable corner (the report's soft-run finding)
    assert str(ds.verdict.sel(arm_EI=2.0, servo_scale=4.0).values) == "unstable"
    assert str(ds.verdict.sel(arm_EI=1121.9, servo_scale=1.0).values) != "unstable"


def test_the_spec_example_in_the_docs_is_valid(tmp_path):
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "docs" / "sweeps.md").read_text(encoding="utf-8")
    example = text.split("## Spec file", 1)[1].split("```toml\n", 1)[1].split("```", 1)[0]
    (tmp_path / "spec.toml").write_text(example)
    sweep = load_spec(tmp_path / "spec.toml")
    points = sweep.resolve()
    # (1 point + 2 zipped + 100 samples) x 3 EI x 2 omega_phi
    assert len(points) == 103 * 6 and sweep.shape()["list_dim"] == "case"


@pytest.mark.parametrize("grid", [1, 3])
def test_distributions_draw_what_their_title_says(tmp_path, monkeypatch, grid):
    """One group: the grey 5-95 % band and the median line; two or more (a grid crossed with samples): each
    group's 5-95 % bar and dashed median in its own colour, at the group's quantiles; the title says which."""
    from types import SimpleNamespace

    import matplotlib.colors as mcolors

    from flexarm.presentation import figures
    from flexarm.sweep.summary import plot_distributions

    n = 40
    rng = np.random.default_rng(1)
    values = [1.0 + 0.5 * g for g in range(grid)]
    points, records = [], {}
    for k in range(n):
        for g in range(grid):
            run_id = f"{k}-{g}"
            points.append(SimpleNamespace(run_id=run_id, values={"servo.frequency_scale": values[g]}))
            records[run_id] = {"status": "completed", "metrics": {"overshoot_phi": float(10 * g + rng.normal())}}
    plan = SimpleNamespace(grid={"servo.frequency_scale": values} if grid > 1 else {}, list_size=n, points=points)
    drawn = []
    monkeypatch.setattr(figures, "save_figure", lambda fig, path: drawn.append(fig) or path)
    plot_distributions(plan, records, tmp_path / "d.png", metrics=("overshoot_phi",))
    fig = drawn[0]
    ax = fig.axes[0]
    title = fig._suptitle.get_text()
    if grid == 1:
        assert title.endswith("grey: 5-95 %, line: median")
        assert len(ax.patches) >= 2 and len(ax.lines) == 1  # the histogram, the band; the median line
        return
    assert "5-95 % of each group" in title and "median" in title and "grey" not in title
    for g in range(grid):
        x = np.array([records[f"{k}-{g}"]["metrics"]["overshoot_phi"] for k in range(n)])
        lo, med, hi = np.quantile(x, [0.05, 0.5, 0.95])
        band = next(line for line in ax.lines if line.get_gid() == f"band-{g}")
        median = next(line for line in ax.lines if line.get_gid() == f"median-{g}")
        np.testing.assert_allclose(band.get_xdata(), [lo, hi])
        np.testing.assert_allclose(median.get_xdata(), [med, med])
        colour = mcolors.to_rgb(f"C{g}")
        assert mcolors.to_rgb(band.get_color()) == mcolors.to_rgb(median.get_color()) == colour
        hist = [p for p in ax.patches if mcolors.to_rgb(p.get_edgecolor()) == colour]
        assert hist, g  # the group's histogram outline in the same colour
