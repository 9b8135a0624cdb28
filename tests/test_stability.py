"""Stability map: linear verdicts against nonlinear simulations, the exact time-scaling law of the
gravity-free arm, and the shape of the instability boundary."""

import numpy as np
import pytest

from flexarm.analysis.modal import configured
from flexarm.analysis.stability import perturbation_check, stability_map, trajectory_stability
from flexarm.scenarios import load_scenario


@pytest.fixture(scope="module")
def soft():
    return load_scenario("soft")


def test_a_point_the_map_calls_unstable_grows_in_the_nonlinear_model(soft):
    cfg = configured(soft, "servo_scale", 3.0)
    check = perturbation_check(cfg, (2.0, 0.5, 0.5), t_end=5.0)
    assert check["status"] == "completed"
    assert check["linear_growth_rate"] > 0.05
    assert check["nonlinear_growth_rate"] == pytest.approx(check["linear_growth_rate"], rel=0.25)
    assert check["amplification"] > 1.3


def test_a_point_the_map_calls_stable_does_not_grow(soft):
    check = perturbation_check(soft, (2.0, 0.5, 0.5), t_end=5.0)
    assert check["linear_growth_rate"] <= 1e-9
    assert check["amplification"] < 1.01


def test_time_scaling_law_without_gravity(soft):
    """With g = 0, at rest, K ∝ EI and the servo gains scale as (s², s, s³): scaling the servo by s and EI by
    s² scales every closed-loop eigenvalue by s, so the growth rate scales by s and the stability boundary in
    the (servo scale, EI) plane is exactly EI ∝ scale²."""
    a = trajectory_stability(configured(soft, "servo_scale", 2.5), points=3, details=False)
    b = trajectory_stability(configured(configured(soft, "servo_scale", 5.0), "arm.EI", 4 * soft.arm.EI),
                             points=3, details=False)
    assert a["verdict"] == b["verdict"] == "unstable"
    assert b["growth_rate"] == pytest.approx(2 * a["growth_rate"], rel=1e-6)


def test_boundary_is_monotonic_faster_servo_needs_stiffer_beam():
    base = load_scenario("base-g0")
    smap = stability_map(base, "servo_scale", [0.5, 1.0, 2.0, 4.0], "arm.EI", [2.0, 8.0, 32.0, 128.0, 512.0],
                         points=3)
    unstable = smap.verdicts == "unstable"
    critical = []
    for j in range(unstable.shape[1]):
        col = unstable[:, j]
        k = int(np.argmin(col)) if not col.all() else col.size  # cells below the first stable one
        assert not col[k:].any(), "a column must be unstable only below a critical EI"
        critical.append(k)
    assert np.all(np.diff(critical) >= 0) and critical[-1] > critical[0]
    assert (smap.verdicts[~unstable] != "unstable").all()


def test_soft_run_is_linearly_stable_with_margin_below_twice_its_servo(soft):
    """The report's soft run (servo scale 1) is not unstable about its path; doubling the servo is."""
    assert trajectory_stability(soft, points=5, details=False)["verdict"] != "unstable"
    assert trajectory_stability(configured(soft, "servo_scale", 2.0), points=5, details=False)["verdict"] == "unstable"


def test_full_soft_runs_across_the_boundary(soft):
    """The whole soft run (step references, nonlinear model) with the servo scaled: q21 decays on the
    stable side and grows at the linear growth rate of the final configuration on the unstable side."""
    from flexarm.runner import run

    def q21_growth(scale):
        cfg = configured(load_scenario("soft", ["solver.t_end=12", "solver.output_step=0.01"]), "servo_scale", scale)
        res = run(cfg)
        t, q21 = res.t, np.abs(res["q21"])
        early, late = q21[(t >= 4) & (t < 8)].max(), q21[(t >= 8) & (t < 12)].max()
        return np.log(late / early) / 4.0

    assert q21_growth(1.5) < 0
    sigma = trajectory_stability(configured(soft, "servo_scale", 3.0), points=2, details=False)["growth_rate"]
    assert q21_growth(3.0) == pytest.approx(sigma, rel=0.3)


def test_the_help_says_the_grids_are_values_in_the_parameters_unit(capsys):
    """--x-grid log:0.25:20:19 with --x arm.EI: a factor on the nominal EI, or N·m²?  The help said neither (the
    map's values are the parameter's own, in its SI unit; servo_scale is a factor)."""
    from flexarm.cli import main

    with pytest.raises(SystemExit):
        main(["analyze", "stability", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for option, following in (("--x-grid GRID", "--y-grid GRID"), ("--y-grid GRID", "--points POINTS")):
        described = text.split(option + " ", 1)[1].split(following, 1)[0]
        assert "SI unit" in described and "servo_scale" in described, (option, described)


def test_the_marks_are_printed_with_their_units(capsys, tmp_path):
    """'base at (1, 0.07): neutral' said neither that 1 is the servo scale nor that 0.07 is a payload in kg."""
    from flexarm.cli import main

    code = main(["analyze", "stability", "base", "--set", "modes.n=1", "--y", "arm.mp", "--x-grid", "lin:0.5:1:2",
                 "--y-grid", "lin:0:0.5:2", "--points", "1", "--quiet", "--out", str(tmp_path / "s")])
    printed = capsys.readouterr().out
    assert code == 0 and f"at (servo_scale = 1, arm.mp = {load_scenario('base').arm.mp:g} kg): " in printed, printed


def test_a_point_whose_mass_matrix_is_singular_is_refused_naming_the_operating_point(soft, tmp_path, capsys):
    # arm.mp = 1e300 kg against the beam's modal masses of ~1 kg: M_ff is singular to working precision, and the
    # stability map's linearization was numpy's LinAlgError traceback
    from flexarm.cli import main
    from flexarm.errors import ParameterError

    with pytest.raises(ParameterError, match=r"mass matrix of the free coordinates at the operating point \(r = "):
        stability_map(soft, "servo_scale", [1.0], "arm.mp", [1e300], points=1)
    code = main(["analyze", "stability", "base-g0", "--quiet", "--points", "1", "--x-grid", "lin:1:2:2", "--y",
                 "arm.mp", "--y-grid", "lin:1e299:1e300:2", "--out", str(tmp_path / "m")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "singular to working precision" in err, err


def test_a_grid_whose_width_overflows_is_a_usage_error(tmp_path, capsys):
    # lin:-1e308:1e308:2: linspace's step was inf, its values NaN, refused as "servo_scale = np.float64(nan)"
    from flexarm.cli import main

    with pytest.raises(SystemExit) as stop:
        main(["analyze", "stability", "base-g0", "--x-grid", "lin:-1e308:1e308:2", "--out", str(tmp_path / "m")])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and "--x-grid: 'lin:-1e308:1e308:2': HIGH - LOW overflows a double" in err, err
    assert "nan" not in err and not (tmp_path / "m").exists()


def test_a_closed_loop_without_a_finite_linear_model_is_refused_by_name():
    # arm.A2 = 1e300: numpy's "Array must not contain infs or NaNs" traceback from the eigenvalues; a servo scale
    # whose integral gains scale³ K^I overflow (the marks' scale with servo.omega_phi = 1e-300): OverflowError
    from flexarm.errors import ParameterError

    with pytest.raises(ParameterError, match="the closed loop held at r = 2 m, .* has no finite linear model"):
        trajectory_stability(load_scenario("base-g0", ["arm.A2=1e300", "solver.r_min=0.1"]), points=1)
    with pytest.raises(ParameterError, match=r"servo_scale = 1e\+300 is out of range: the servo it makes overflows"):
        configured(load_scenario("base-g0"), "servo_scale", 1e300)
    with pytest.raises(ParameterError, match=r"servo_scale = 1e\+300 is out of range"):
        configured(load_scenario("base-g0"), "servo_scale", np.float64(1e300))
    assert configured(load_scenario("base-g0"), "servo_scale", 2.0).servo.ki_r == 8 * load_scenario("base-g0").servo.ki_r


def test_a_grid_point_without_a_linear_model_is_named_by_its_values():
    """analyze stability --y-grid log:1e-300:1e300:3 (arm.mp = 1e300 at its last point): "the mass matrix ... is
    singular ...: a parameter is out of any physical range", naming no value of the grid."""
    from flexarm.errors import ParameterError

    with pytest.raises(ParameterError, match=r"^the map's point servo_scale = 1, arm.mp = 1e\+300: the mass matrix of "
                                             r"the free coordinates at the operating point .* is singular"):
        stability_map(load_scenario("base-g0"), "servo_scale", [1.0], "arm.mp", [0.1, 1e300], points=1)


def test_a_map_over_hundreds_of_decades_is_drawn_with_ticks_a_double_holds(tmp_path):
    """analyze stability --y arm.EI --y-grid lin:1:1e300:3 was an OverflowError traceback from Matplotlib's log
    axis (its locator's stride put a tick at 1e340 = inf), after a RuntimeWarning of its margins."""
    import warnings
    from types import SimpleNamespace

    from matplotlib.image import imread

    from flexarm.reporting.analysis_figures import stability_map_figure

    y = np.array([1.0, 5e299, 1e300])
    smap = SimpleNamespace(x_values=np.array([0.5, 1.0]), y_values=y, x_name="servo_scale", y_name="arm.EI",
                           growth=np.array([[0.0, 0.05]] * 3), marks={"base": (1.0, 1121.9, 0.0, "neutral")},
                           verdicts=np.array([["stable", "unstable"]] * 3))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        path = stability_map_figure(smap, tmp_path / "map.png")
    assert imread(path).shape[0] > 100  # a picture, not an empty file
