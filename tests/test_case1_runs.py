"""Case 1 as users run it: the base-case1 scenario, the compiled path, the limit EI1 → ∞ of a base run,
exact linearization, modal analysis, and the reproduce report's section comparing it with case 2."""

import json

import numpy as np
import pytest

from flexarm.linear.linearize import plant_jacobians
from flexarm.analysis.modal import modal_analysis
from flexarm.validation.case1 import model_frequencies
from flexarm.parameters import config_from_dict
from flexarm.plant import FlexibleArm
from flexarm.runner import run
from flexarm.scenarios import list_scenarios, load_scenario

from conftest import locked
from cli_checks import run_in_process

# what the figures are is checked here, not their pixels or size (tests/conftest.py: coarse_figures)
pytestmark = pytest.mark.usefixtures("coarse_figures")


SHORT = ["solver.t_end=0.5", "solver.output_step=0.002"]


@pytest.fixture(scope="module")
def case2_base():
    return run(load_scenario("base", SHORT))


def test_base_case1_is_a_scenario_that_pins_its_model():
    assert "base-case1" in list_scenarios()
    c = load_scenario("base-case1")
    assert (c.model.case, c.modes.n1, c.modes.n, c.arm.EI1) == (1, 2, 2, 4806.0)
    base = load_scenario("base")
    assert base.model.case == 2  # the report's runs stay case 2
    assert (c.reference, c.servo, c.initial, c.arm.EI) == (base.reference, base.servo, base.initial, base.arm.EI)


def test_base_case1_runs_compiled_with_both_beams_bending(case2_base):
    res = run(load_scenario("base-case1", SHORT))
    assert res.ok and res.solver_stats["backend"] == "compiled", res.message
    assert res.metadata["coordinates"][-4:] == ["v11", "v12", "w11", "w12"]
    assert np.ptp(res["v11"]) > 1e-5 and np.ptp(res["w11"]) > 1e-6
    # r and θ are leadscrew axes: beam 1's flexibility does not reach them (report eqs. 39-42)
    np.testing.assert_allclose(res["r"], case2_base["r"], atol=1e-8)
    np.testing.assert_allclose(res["theta"], case2_base["theta"], atol=1e-8)
    # the tip column is the model's: beam 1's end displacement + slope × r + beam 2's own bending
    plant = FlexibleArm.from_config(load_scenario("base-case1"))
    k = len(res.t) // 2
    q = [res[c][k] for c in res.metadata["coordinates"]]
    assert res["tip_V"][k] == pytest.approx(plant.tip_deflection(q)[0], rel=1e-12)
    tip = [res[c][k] for c in ("tip_x", "tip_y", "tip_z")]
    np.testing.assert_allclose(tip, plant.tip_position(q), rtol=0, atol=1e-14)


def test_the_lqr_controller_designs_on_the_case1_plant():
    res = run(load_scenario("base-case1", ["solver.t_end=0.02", "solver.output_step=0.01", "controller.type=lqr"]))
    assert res.ok, res.message
    assert np.all(np.isfinite(res["v11"])) and np.any(res["T_c_phi"] != 0.0)


def test_compiled_and_reference_paths_agree():
    cfg = ["solver.t_end=0.01", "solver.output_step=0.001"]
    a = run(load_scenario("base-case1", cfg))
    b = run(load_scenario("base-case1", cfg + ["solver.backend=reference"]))
    assert b.solver_stats["backend"] == "reference"
    for name in ("phi", "q11", "q21", "v11", "w11", "tip_V", "energy_total"):
        assert np.max(np.abs(a[name] - b[name])) <= 1e-7 * max(np.max(np.abs(b[name])), 1e-12), name


def test_stiff_beam1_base_run_tends_to_case2(case2_base):
    """EI1 → ∞: the base run's tip motion and azimuth approach case 2's, the difference falling like 1/EI1."""
    diffs = []
    for factor in (10.0, 100.0):
        res = run(load_scenario("base-case1", SHORT + [f"arm.EI1={4806.0 * factor}"]))
        assert res.ok, res.message
        diffs.append({k: np.max(np.abs(res[k] - case2_base[k])) for k in ("tip_V", "tip_W", "phi")})
    peak_V, peak_W = np.max(np.abs(case2_base["tip_V"])), np.max(np.abs(case2_base["tip_W"]))
    # EI1 = 4.8e5 N·m²: within 3 % of case 2's peak tip deflections, φ within 1e-6 rad
    assert diffs[1]["tip_V"] < 0.03 * peak_V and diffs[1]["tip_W"] < 0.03 * peak_W and diffs[1]["phi"] < 1e-6, diffs
    for k in ("tip_V", "tip_W", "phi"):
        assert 5 < diffs[0][k] / diffs[1][k] < 15, (k, diffs)


def _clamped(r, **model):
    return config_from_dict({"modes": {"n": 2, "n1": 2}, "arm": {"g": 0.0},
                             "model": {"case": 1, "gravity_on_beam": "distributed", **model},
                             "axes": {"r": locked(r), "theta": locked(0.0), "phi": locked(0.0)},
                             "initial": {"r": r}})


def test_modal_analysis_of_case1_gives_the_clamped_frequencies():
    for r in (1.2, 1.8):
        plant = FlexibleArm.from_config(_clamped(r, axial_stiffening=False, distributed_load=False))
        m = modal_analysis(plant, (r, 0.0, 0.0), gyroscopic=False)
        f = model_frequencies(plant, r)
        np.testing.assert_allclose(m.frequencies, np.sort(np.concatenate([f["V"], f["W"]])), rtol=1e-9)
        assert m.directions[:2] in (["V", "W"], ["W", "V"])
        assert m.V_shapes.shape[1] == m.xi.size  # shapes along the whole arm (case 1: x/(L1 + r))


@pytest.mark.parametrize("r", [1.3, 1.8, 2.1])  # inner end behind the pivot, inside beam 1, beyond it (r > L2)
def test_generated_jacobians_are_exact(r):
    """The case-1 Jacobians (with the chain rule through the overlap start x_ov(r)) against central
    differences of the plant's own state derivative, every axis free."""
    cfg = config_from_dict({"modes": {"n": 2, "n1": 2}, "model": {"case": 1},
                            "axes": {"r": "free", "theta": "free", "phi": "free"}})
    plant = FlexibleArm.from_config(cfg)
    rng = np.random.default_rng(5)
    q = np.concatenate([[r, 0.3, 0.2], rng.normal(size=plant.dof - 3) * 1e-3])
    qd = rng.normal(size=plant.dof) * 0.3
    u = np.array([0.5, -0.3, 0.2])
    lin = plant_jacobians(plant, q, qd, u)
    x = np.concatenate([q, qd])
    J = np.zeros_like(lin.A)
    for k in range(x.size):
        h = 1e-6 * max(1.0, abs(x[k])) if k >= 3 else 1e-6
        xp, xm = x.copy(), x.copy()
        xp[k] += h
        xm[k] -= h
        fp = np.concatenate(plant.state_derivative(0.0, xp[: plant.dof], xp[plant.dof :], u))
        fm = np.concatenate(plant.state_derivative(0.0, xm[: plant.dof], xm[plant.dof :], u))
        J[:, k] = (fp - fm) / (2 * h)
    scale = np.max(np.abs(J), axis=1, keepdims=True) + 1e-12
    assert np.max(np.abs(lin.A - J) / scale) < 1e-5


def test_flexarm_list_shows_base_case1():
    listed = run_in_process(["list"])  # flexarm.cli.main, the console script's entry, in this process
    assert listed.returncode == 0 and "base-case1" in listed.stdout


def test_reproduce_section_compares_case1_with_case2(tmp_path, case2_base):
    from flexarm.reporting import providers, study as reproduce_study
    from flexarm.analysis.case1 import case1_section

    assert providers.case1_provider in providers.REPORT_SECTIONS
    assert "base-case1" in reproduce_study.SUPPLEMENTARY_SCENARIOS
    runs = {"base": reproduce_study.ScenarioRun("base", load_scenario("base"), case2_base, tmp_path, [], False, "",
                                                0.0)}
    study = reproduce_study.Study(runs=runs, out_dir=tmp_path, t_end=0.5, output_step=0.002)
    section = case1_section(study, tmp_path / "case1", r_values=(0.75, 1.5, 2.0))
    assert len(section.tables) == 3 and all(f.path.exists() for f in section.figures)
    runs_table = section.tables[2]  # the ringing frequency in rad/s with Hz beside it, f = ω/2π to 4 digits
    w_col = runs_table.header.index("ringing frequency [rad/s]")
    assert runs_table.header[w_col + 1] == "ringing f = ω/2π [Hz]"
    for row in runs_table.rows:
        w, f = float(row[w_col]), float(row[w_col + 1])
        assert abs(f - w / (2 * np.pi)) <= 5e-4 * (f + w / (2 * np.pi)), row
    assert any("HORIZON SHORTENED" in p for p in section.paragraphs)
    data = json.loads((tmp_path / "case1" / "case1.json").read_text())
    ratio = {f: np.array([v[0] for v in data["frequencies"]["case1"][f]["V"]])
             / np.array([v[0] for v in data["frequencies"]["case2"]["V"]]) for f in ("0.25", "1", "4")}
    # beam 1's compliance lowers the first frequency at every r, the more the softer it is
    assert np.all(ratio["0.25"] < ratio["1"]) and np.all(ratio["1"] < ratio["4"]) and np.all(ratio["4"] < 1)
    sag = {f: np.array(v) / np.array(data["static_sag"]["case2"]) for f, v in data["static_sag"]["case1"].items()}
    assert np.all(sag["0.25"] > sag["1"]) and np.all(sag["1"] > sag["4"]) and np.all(sag["4"] > 1)
    assert all(data["runs"][f]["status"] == "completed" for f in ("0.25", "1", "4"))
    d = {f: data["runs"][f]["difference_from_case2"]["tip_V"] for f in ("0.25", "1", "4")}
    assert d["0.25"] > d["1"] > d["4"] > 0
