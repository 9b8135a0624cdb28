"""Hostile and unlucky inputs: every one ends with one line and exit 2 (or an honest exit 3), never a
traceback, a hang or a read that runs out of memory.

The cases are the issue's findings, driven through the command line in this process (``main``) where that is
quick, and in a subprocess where the case could hang (a FIFO, a silent socket), each with a bound.
"""

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import flexarm
from flexarm.cli import main
from flexarm.errors import ParameterError, check_real, format_value
from cli_checks import one_line_error

SRC = str(Path(flexarm.__file__).parents[1])
HUGE = "1" + "0" * 400  # an integer literal beyond the largest float (10^400)


# --------------------------------------------------------------------------- 1. numbers beyond a float

def test_an_integer_beyond_the_largest_float_is_out_of_range(capsys):
    line = one_line_error(capsys, main(["config", "base", "--set", f"arm.EI={HUGE}"]), "arm.EI", "out of range")
    assert len(line) < 400  # the 401 digits are cut


def test_an_integer_beyond_the_largest_float_in_a_toml_file(tmp_path, capsys):
    path = tmp_path / "huge.toml"
    path.write_text(f"[arm]\nEI = {HUGE}\n")
    one_line_error(capsys, main(["config", str(path)]), "arm.EI", "out of range")


def test_an_integer_literal_of_more_digits_than_python_converts(tmp_path, capsys):
    digits = "1" + "0" * 5000  # beyond Python's int/str conversion limit (4300 digits)
    one_line_error(capsys, main(["config", "base", "--set", f"arm.EI={digits}"]), "arm.EI")
    path = tmp_path / "digits.toml"
    path.write_text(f"[arm]\nEI = {digits}\n")
    one_line_error(capsys, main(["config", str(path)]), "digits")


def test_check_real_refuses_huge_integers_and_shows_them_short():
    with pytest.raises(ParameterError, match="out of range"):
        check_real("arm.EI", 10**400, lo=0.0, lo_open=True)
    assert check_real("arm.EI", 10**300) == 1e300
    shown = format_value(10**5000)  # repr() of it would raise ValueError (int max str digits)
    assert "5001 digits" in shown and len(shown) < 100
    assert math.isinf(float("inf"))


def test_a_table_as_the_preset_is_a_parameter_error(capsys):
    one_line_error(capsys, main(["config", "base", "--set", "model.preset={a=1}"]), "model.preset")


# --------------------------------------------------------------------------- 1. designs without a solution

def test_an_lqr_on_a_prescribed_axis_names_the_uncontrollable_modes(tmp_path, capsys):
    code = main(["run", "soft", "--set", "controller.type=lqr", "--set", "axes.phi.drive=prescribed",
                 "--set", "solver.t_end=0.05", "--no-figures", "--quiet", "--out", str(tmp_path / "o")])
    line = one_line_error(capsys, code, "the LQR has no stabilising solution", "uncontrollable",
                          "axes.phi.drive = 'prescribed'", "T_c_phi")
    # the soft beam's out-of-plane modes (φ bends the beam out of plane): 4.649 and 29.98 rad/s
    assert "4.649 rad/s" in line and "in q21" in line and "29.98 rad/s" in line and "0 rad/s" in line
    # f = ω/2π to as many digits as ω (it printed '0.74 Hz' beside 4.649 rad/s; docs/controllers.md: 0.7399)
    assert "4.649 rad/s (0.7399 Hz) in q21" in line and "29.98 rad/s (4.771 Hz) in q22" in line


def test_a_kalman_filter_with_intensities_spanning_1e18_is_refused_naming_them(tmp_path, capsys):
    code = main(["run", "base-g0", "--set", "controller.type=lqg", "--set", "lqg.disturbance_F_c=1e12",
                 "--set", "solver.t_end=0.05", "--no-figures", "--quiet", "--out", str(tmp_path / "o")])
    one_line_error(capsys, code, "the Kalman filter", "could not be solved", "lqg.disturbance_F_c = 1e+12",
                   "lqg.strain_intensity")


def test_uncontrollable_modes_of_a_small_system():
    from flexarm.design.riccati import solve_regulator, uncontrollable_modes
    from flexarm.errors import DesignError

    # two undamped oscillators (1 and 3 rad/s); the input reaches only the first
    w1, w2 = 1.0, 3.0
    A = np.array([[0, 1, 0, 0], [-w1**2, 0, 0, 0], [0, 0, 0, 1], [0, 0, -w2**2, 0]], float)
    B = np.array([[0.0], [1.0], [0.0], [0.0]])
    names = ["a", "a_dot", "b", "b_dot"]
    (mode,) = uncontrollable_modes(A, B, names)
    assert mode["omega"] == pytest.approx(w2) and mode["states"] == ["b"]
    assert uncontrollable_modes(A, np.array([[0.0], [1.0], [0.0], [1.0]]), names) == []
    with pytest.raises(DesignError, match=r"3 rad/s \(0.4775 Hz\) in b"):
        solve_regulator("test LQR", A, B, np.eye(4), np.eye(1), names)
    # damped, the second oscillator needs no input: the design exists
    A[3, 3] = -0.5
    K, _, poles = solve_regulator("test LQR", A, B, np.eye(4), np.eye(1), names)
    assert np.all(np.real(poles) < 0) and K[0, 2:] == pytest.approx([0.0, 0.0], abs=1e-12)


def _run_warnings(capsys, argv) -> tuple[int, list]:
    """(exit status, the warnings the command issued) of ``flexarm argv`` in this process; stderr stays for
    ``capsys`` (pytest keeps a warning off stderr: the warnings are recorded here instead, as a user sees them)."""
    import warnings

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        code = main(argv)
    return code, [f"{w.category.__name__}: {w.message} ({w.filename})" for w in seen]


def _library_noise(seen) -> list:
    return [w for w in seen if f"{os.sep}numpy{os.sep}" in w or f"{os.sep}scipy{os.sep}" in w]


@pytest.mark.parametrize("scenario, controller, override, needles", [
    # a beam of A2 = 1e300 m²: its mass leaves the inputs nothing to move (B ~ 1e-300); EI = 1e300 N·m²: modes
    # at 1e150 rad/s beside the rigid ones. SciPy's Riccati solve said "QZ iteration failed", "overflow
    # encountered in multiply", "invalid value encountered in cast" before the refusal
    ("base", "lqr", "arm.A2=1e300 solver.r_min=0.1",  # (r_min auto: 1e151 m)
     ("the LQR has no stabilising solution", "uncontrollable")),
    # EI = 1e300: the modes' √(EI/(ρ A2))/L² ~ 1e150 rad/s beside the axes' few rad/s, a span no double resolves
    # and no weight fixes (it said "undamped modes that the weights do not penalize ... give a finite scale")
    ("base-g0", "lqg", "arm.EI=1e300", ("the LQR cannot be solved in double precision", "differ by 10^150",
                                        "arm.EI = 1e+300 N·m² is 10^297 times the default 1121.9 N·m²")),
])
def test_a_riccati_design_of_an_arm_beyond_a_float_is_refused_without_library_warnings(
        tmp_path, capsys, scenario, controller, override, needles):
    sets = [arg for setting in override.split() for arg in ("--set", setting)]
    code, seen = _run_warnings(capsys, ["run", scenario, "--set", f"controller.type={controller}", *sets,
                                        "--set", "solver.t_end=0.05", "--no-figures", "--quiet",
                                        "--out", str(tmp_path / "o")])
    line = one_line_error(capsys, code, f"controller.type = '{controller}': {needles[0]}", *needles[1:])
    assert "penalize" not in line and "lqr.*_scale" not in line  # no weight is to blame
    assert _library_noise(seen) == [], seen
    assert not (tmp_path / "o").exists()


def test_an_lqr_of_a_beam_beyond_a_float_names_its_frequencies_beside_the_axes():
    import re

    from flexarm.design.lqr import lqr_design
    from flexarm.design.model import design_linearization
    from flexarm.design.riccati import MAX_FREQUENCY_SPREAD
    from flexarm.errors import DesignError
    from flexarm.scenarios import load_scenario

    # without gravity the stiffness is EI times a matrix and the mass does not depend on EI: every modal frequency
    # scales as √EI, so EI = 1e300 puts the nominal arm's (EI = 1121.9 N·m², eig A) at ω·√(1e300/1121.9), 1e150
    # rad/s; the axes' poles (set by the [lqr] weights) stay at a few rad/s
    nominal = np.abs(np.linalg.eigvals(design_linearization(load_scenario("base-g0")).A))
    low, high = (w * math.sqrt(1e300 / 1121.9) for w in (nominal[nominal > 1].min(), nominal.max()))
    with pytest.raises(DesignError) as refused:
        lqr_design(load_scenario("base-g0", ["controller.type=lqr", "arm.EI=1e300"]))
    text = str(refused.value)
    said = re.search(r"the beam's modal frequencies \((\S+) rad/s \((\S+) Hz\) to (\S+) rad/s \((\S+) Hz\)\) and the "
                     r"rigid axes' closed-loop poles that the weights ask \((\S+) rad/s .* to (\S+) rad/s .*\) differ by "
                     r"10\^150, beyond the (\S+) that a Riccati solve in double precision resolves", text)
    assert said, text
    w_lo, f_lo, w_hi, f_hi, axes_lo, axes_hi, bound = said.groups()
    assert [float(w_lo), float(w_hi)] == pytest.approx([low, high], rel=1e-3)
    assert [float(f_lo), float(f_hi)] == pytest.approx([low / (2 * math.pi), high / (2 * math.pi)], rel=1e-3)
    assert 0.1 < float(axes_lo) < float(axes_hi) < 1e3
    assert float(bound) == pytest.approx(MAX_FREQUENCY_SPREAD, rel=0.05)
    assert MAX_FREQUENCY_SPREAD == pytest.approx(1e-6 / 2.220446049250313e-16)  # RESIDUAL_TOL / eps


def test_a_kalman_filter_of_a_beam_beyond_a_float_names_its_frequencies_beside_the_axes():
    """kalman_design called alone (lqg_block designs the LQR first, which refuses it): EI = 1e300 put the beam's
    modes at 1e150 rad/s, and the filter's observability test, on that rounding, called four "modes" at 1e-15
    rad/s unobservable.  Refused as the LQR is, the axes' side being each rigid axis's filter alone (a double
    integrator x'' = b (u + w) seen by its encoder: python-control's lqe here)."""
    import re

    import control

    from flexarm.design.lqg import kalman_design
    from flexarm.design.model import design_linearization
    from flexarm.errors import DesignError
    from flexarm.scenarios import load_scenario

    nominal_config = load_scenario("base-g0", ["controller.type=lqg"])
    nominal = design_linearization(nominal_config)
    w = np.abs(np.linalg.eigvals(nominal.A))
    low, high = (x * math.sqrt(1e300 / 1121.9) for x in (w[w > 1].min(), w.max()))
    k, dof = nominal_config.lqg, nominal.plant.dof
    axes = []
    for i, (u, a) in enumerate(zip(("F_c", "T_c_theta", "T_c_phi"), ("r", "theta", "phi"))):
        b = nominal.B[dof + i, i]  # (the rigid axes' inputs move the same inertias whatever EI is)
        _, _, poles = control.lqe(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [b]]), np.array([[1.0, 0.0]]),
                                  np.array([[getattr(k, f"disturbance_{u}") ** 2]]),
                                  np.array([[getattr(k, f"encoder_intensity_{a}") ** 2]]))
        axes += list(np.abs(poles))
    for sampled in ([], ["controller.sample_time=0.002"]):
        config = load_scenario("base-g0", ["controller.type=lqg", "arm.EI=1e300", *sampled])
        with pytest.raises(DesignError) as refused:
            kalman_design(config, sample_time=config.controller.sample_time)
        text = str(refused.value)
        said = re.search(r"the Kalman filter cannot be solved in double precision: the beam's modal frequencies "
                         r"\((\S+) rad/s \(\S+ Hz\) to (\S+) rad/s \(\S+ Hz\)\) and the rigid axes' filter poles "
                         r"that the intensities ask \((\S+) rad/s .* to (\S+) rad/s .*\) differ by 10\^1(49|50), "
                         r"beyond", text)
        assert said, text
        assert [float(x) for x in said.groups()[:4]] == pytest.approx([low, high, min(axes), max(axes)], rel=1e-3)
        assert "arm.EI = 1e+300 N·m² is 10^297 times the default 1121.9 N·m²" in text and "unobservable" not in text


def test_an_lqr_that_leaves_the_beams_undamped_modes_unpenalized_says_so(monkeypatch):
    import types

    # lqr.tip_scale = inf: Q sees no bending, and base's undamped in-plane modes (37.77 and 243.3 rad/s; report
    # damping 0) sit on the imaginary axis unseen by the weights; SciPy's lqr here fails ("Failed to find a finite
    # solution"), which is forced (the round-off may solve it elsewhere, the poles then left on the axis, accepted)
    from flexarm.design import design_cache, riccati
    from flexarm.design.lqr import lqr_design
    from flexarm.errors import DesignError
    from flexarm.scenarios import load_scenario

    monkeypatch.setattr(design_cache, "_MEMORY", {})
    monkeypatch.setenv("FLEXARM_DESIGN_CACHE", "0")

    def failing_lqr(*args):
        raise np.linalg.LinAlgError("Failed to find a finite solution.")

    # the design's solve only (riccati's own name for python-control), not the small per-axis LQRs that measure the
    # time scales (flexarm.design.lqr), which must find the axes' poles and no span beyond double precision
    solver = types.SimpleNamespace(lqr=failing_lqr, dlqr=riccati.control.dlqr, lqe=riccati.control.lqe,
                                   dlqe=riccati.control.dlqe)
    monkeypatch.setattr(riccati, "control", solver)
    with pytest.raises(DesignError, match=r"undamped modes that the weights do not penalize \(Q does not see them\): "
                                          r"37\.7\d rad/s \(6\.0\d+ Hz\) in q11; 243\.\d rad/s \(38\.\d+ Hz\) in "
                                          r"q12; give a finite scale to a state they move \(lqr\.\*_scale\)"):
        lqr_design(load_scenario("base", ["controller.type=lqr", "lqr.tip_scale=inf"]))


def test_an_lqg_whose_strain_gauges_overflow_a_float_is_refused_without_library_warnings(tmp_path, capsys):
    # sensors.strain_half_depth = 1e300 m: the strain rows of RN^-1/2 C are ~1e306; C v overflowed ("overflow
    # encountered in dot") in the filter's observability test
    code, seen = _run_warnings(capsys, ["run", "base", "--set", "controller.type=lqg", "--set",
                                        "sensors.strain_half_depth=1e300", "--set", "solver.t_end=0.05",
                                        "--no-figures", "--quiet", "--out", str(tmp_path / "o")])
    # the φ encoder sees φ; the strain rows, 10^303 larger, swamped it in μ (it said φ "cannot be seen in r, theta,
    # phi, strain_V, strain_W"): the channels are judged one by one, and the swamping one named with its parameter
    line = one_line_error(capsys, code, "lqg.sensors = 'encoders+strain': the measurements' scales differ too much",
                          "strain_V, strain_W read 10^303 times more", "than phi, the channel that alone sees 0 rad/s",
                          "sensors.strain_half_depth = 1e+300 m is 10^302 times the default 0.0136 m")
    assert "cannot be seen" not in line
    assert _library_noise(seen) == [], seen


def test_each_channel_judges_a_mode_by_itself_however_large_the_others_read():
    from flexarm.design.lqg import channel_observability, observability

    # two undamped oscillators (1 and 3 rad/s), each read by its own sensor; the second sensor's gain 1e300
    # swamps the first in μ, not channel by channel
    A = np.array([[0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 1], [0, 0, -9, 0]], float)
    C = np.array([[1.0, 0, 0, 0], [0, 0, 1e300, 0]])
    names = ["a", "a_dot", "b", "b_dot"]
    assert [m["verdict"] for m in observability(A, C, np.eye(2), names)] == ["unobservable", "observable"]
    slow, fast = channel_observability(A, C, np.eye(2), names, ["y1", "y2"])
    assert slow["omega"] == pytest.approx(1.0) and slow["seen_by"] == ["y1"] and fast["seen_by"] == ["y2"]
    # |ĉ v| with v the unit eigenvector (1, ±i)/√2 of ω = 1 and ĉ = (1, 0, 0, 0): 1/√2; the other channel's 0
    assert slow["channel_mu"] == pytest.approx({"y1": 2 ** -0.5, "y2": 0.0}, abs=1e-15)
    assert slow["scale"] == {"y1": 1.0, "y2": 1e300}


def test_the_observability_of_a_huge_measurement_is_its_ratio_not_an_overflow():
    from flexarm.design.lqg import observability

    # an undamped oscillator whose position one sensor reads at gain c: μ = |C v| / |C| does not depend on c
    A = np.array([[0.0, 1.0], [-4.0, 0.0]])
    RN = np.eye(1)
    small, huge = (observability(A, np.array([[c, 0.0]]), RN, ["x", "x_dot"]) for c in (1.0, 1e306))
    assert [m["mu"] for m in huge] == pytest.approx([m["mu"] for m in small], rel=1e-15)
    assert [m["verdict"] for m in huge] == ["observable"]


def test_servo_strain_on_a_nearly_weightless_arm_runs_without_library_warnings(tmp_path, capsys):
    # g = 1e-300 m/s² is physical (an arm nearly without weight, as g = 0 of base-g0): the strain gain search's
    # refinement met an unstable gain beside the best one, and Brent's step made NaN of its infinite cost (SciPy's
    # "invalid value encountered in scalar multiply"); the run went on and exited 0
    code, seen = _run_warnings(capsys, ["run", "base", "--set", "controller.type=servo+strain", "--set",
                                        "arm.g=1e-300", "--set", "solver.t_end=0.05", "--no-figures", "--quiet",
                                        "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 0, err
    assert "Warning" not in err and "error" not in err
    assert _library_noise(seen) == [], seen
    assert (tmp_path / "o" / "run.json").is_file()


def test_the_best_strain_gain_beside_an_unstable_one_is_refined():
    import warnings

    from flexarm.design.strain_feedback import smallest_best_gain

    # ζ_min(g) peaks at g = 10^4.4 (0.1) and the loop is unstable above 10^4.5: the refinement's bracket
    # (the grid neighbours 10^4.25 and 10^4.75 of the best grid point) holds unstable gains
    def damping(g):
        x = math.log10(abs(g)) if g else -math.inf
        return -math.inf if g < 0 or x > 4.5 else 0.1 - (x - 4.4) ** 2

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gain, zeta, best, zeta0 = smallest_best_gain(damping)
    assert best == pytest.approx(0.1, abs=1e-12)  # the peak found (the grid alone gives 0.1 - 0.15² = 0.0775)
    assert zeta == pytest.approx(0.99 * best, rel=1e-9) and math.log10(gain) < 4.4


def test_a_design_that_is_kept_shows_its_solvers_warnings(monkeypatch):
    import warnings

    from scipy.linalg import LinAlgWarning

    from flexarm.design import design_cache, riccati

    monkeypatch.setattr(design_cache, "_MEMORY", {})  # a solve, not a stored solution
    monkeypatch.setenv("FLEXARM_DESIGN_CACHE", "0")
    lqr = riccati.control.lqr

    def noisy_lqr(*args):
        warnings.warn("the solver's own warning", LinAlgWarning)
        return lqr(*args)

    monkeypatch.setattr(riccati.control, "lqr", noisy_lqr)
    A, B = np.array([[0.0, 1.0], [-1.0, -0.1]]), np.array([[0.0], [1.0]])
    with pytest.warns(LinAlgWarning, match="the solver's own warning"):
        K, _, poles = riccati.solve_regulator("test LQR", A, B, np.eye(2), np.eye(1), ["a", "a_dot"])
    assert np.all(np.real(poles) < 0)


# --------------------------------------------------------------------------- reference tables

def table_run(tmp_path, table, *extra):
    return ["run", "base", "--set", "reference.profile_theta=table", "--set", f"reference.table={table}",
            "--set", "solver.t_end=0.05", "--no-figures", "--quiet", "--out", str(tmp_path / "out"), *extra]


def test_a_reference_table_that_is_not_utf8_names_the_line(tmp_path, capsys):
    path = tmp_path / "latin1.csv"
    path.write_bytes(b"t,theta\n0,0\n0.5,\xe9\n1,0.5\n")
    one_line_error(capsys, main(table_run(tmp_path, path)), "reference.table", "not UTF-8", "line 3, column 5")


@pytest.mark.parametrize("interpolation", ["linear", "pchip", "cubic"])
def test_a_table_whose_rate_overflows_a_float_is_refused(tmp_path, capsys, interpolation):
    path = tmp_path / "huge.csv"
    path.write_text("t,theta\n0,0\n1e-9,1e300\n2e-9,-1e300\n1,0.5\n")
    one_line_error(capsys, main(table_run(tmp_path, path, "--set", f"reference.table_interpolation={interpolation}")),
                   "reference.table", "theta", "overflows a float", "t = 1e-09")


def test_table_messages_never_quote_a_foreign_file(tmp_path, capsys):
    secret = "root:$6$Zs3cr3tHash$abcdef:19000:0:99999:7:::"
    cases = {
        "shadow": f"{secret}\nuser:x:1000\n",                     # a foreign file's first line as the header
        "header": f"t,{secret}\n0,1\n",                          # a known column beside a foreign one
        "cell": f"t,theta\n0,0\n1,{secret}\n",                    # a foreign cell among numbers
        "count": f"t,theta\n0,0\n{secret},1,2\n",                # a row of the wrong length
    }
    for name, text in cases.items():
        path = tmp_path / f"{name}.csv"
        path.write_text(text)
        line = one_line_error(capsys, main(table_run(tmp_path, path)), "reference.table", "line")
        assert "s3cr3t" not in line and "root:" not in line and "19000" not in line, (name, line)


def test_a_header_with_a_typo_says_what_was_expected(tmp_path, capsys):
    path = tmp_path / "typo.csv"
    path.write_text("t,thta\n0,0\n1,0.5\n")
    one_line_error(capsys, main(table_run(tmp_path, path)), "line 1 (the header), column 2 of 2",
                   "not one of t, r, theta, phi", "did you mean 'theta'?")
    path.write_text("t,theta\n0,0\n1,x\n")
    one_line_error(capsys, main(table_run(tmp_path, path)), "line 3, column 2 (theta) is not a number")


def test_a_table_beyond_the_row_limit_is_refused_naming_the_limit(tmp_path, capsys, monkeypatch):
    from flexarm.references import profiles

    monkeypatch.setattr(profiles, "MAX_TABLE_ROWS", 100)
    path = tmp_path / "long.csv"
    for rows in (101, 100):
        t = np.linspace(0.0, 1.0, rows).tolist()
        path.write_text("t,theta\n" + "".join(f"{tk!r},{0.5 * tk!r}\n" for tk in t))
        if rows > 100:
            one_line_error(capsys, main(table_run(tmp_path, path)), "more than 100 rows", "limit")
    assert main(table_run(tmp_path, path)) == 0
    monkeypatch.setattr(profiles, "MAX_TABLE_BYTES", 1000)
    one_line_error(capsys, main(table_run(tmp_path, path)), "too large", "the limit of 1,000 bytes")


def test_a_long_table_is_the_same_reference_read_fast_or_line_by_line(tmp_path):
    from flexarm.references import profiles

    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.001, 0.01, 5000))
    x = rng.normal(size=(5000, 3))
    path = tmp_path / "t.csv"
    rows = zip(t.tolist(), x.tolist())
    path.write_text("t,r,theta,phi\n" + "".join(f"{a!r},{b!r},{c!r},{d!r}\n" for a, (b, c, d) in rows))
    text = path.read_text()
    fast = profiles._parse_fast(text, "reference.table", path)
    slow, lines = profiles._parse_lines(text, "reference.table", path)
    assert list(lines[:2]) == [2, 3]
    for k, name in enumerate(("r", "theta", "phi")):
        assert np.array_equal(fast[name], x[:, k]) and np.array_equal(slow[name], x[:, k])
    assert np.array_equal(fast["t"], t)
    # the evaluation of a table reference beyond the list limit is SciPy's, bit for bit
    pp = profiles.table_ppolys(t, x[:, 1], "cubic")
    f = profiles._FastPPoly(pp)
    assert not isinstance(f.c, list)
    for tk in rng.uniform(t[0] - 1, t[-1] + 1, 300):
        assert f(tk) == pp(tk)


# --------------------------------------------------------------------------- 3. special files as inputs
# A FIFO, /dev/zero, a folder and a link loop in the place of every file the command line reads: the matrix is
# tests/test_fuzz_cli.py::test_a_special_file_as_any_file_valued_input_is_refused_at_once (each case bounded).

def test_reading_a_special_file_never_waits(tmp_path):
    from flexarm.input_files import check_folder, read_bytes, read_text

    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for path, words in ((fifo, "named pipe"), (Path("/dev/zero"), "character device"), (tmp_path, "folder")):
        with pytest.raises(ParameterError, match=words):
            read_bytes(path, "input", 100)
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    with pytest.raises(ParameterError, match="symbolic link loop"):
        read_text(tmp_path / "a", "input", 100)
    with pytest.raises(ParameterError, match="named pipe.*not a folder"):
        check_folder(fifo, "run folder")
    (tmp_path / "big").write_bytes(b"x" * 101)
    with pytest.raises(ParameterError, match="too large.*101 bytes.*limit of 100 bytes"):
        read_bytes(tmp_path / "big", "input", 100)
    assert read_bytes(tmp_path / "big", "input", 101) == b"x" * 101


# --------------------------------------------------------------------------- 6. checked before any work

@pytest.mark.parametrize("override", ["sensors.encoder_noise_r=1e-5", "sensors.encoder_resolution_theta=1e-4",
                                      "sensors.strain_noise=1e-7", "sensors.accelerometer_noise=0.01"])
def test_sensor_noise_without_a_sample_time_is_refused_before_the_run_starts(tmp_path, capsys, override):
    code = main(["run", "base", "--set", override, "--set", "solver.t_end=0.05", "--no-figures",
                 "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "flexarm: running" not in err, err
    assert override.split("=")[0] in err and "controller.sample_time" in err


@pytest.mark.parametrize("table", ["", "missing.csv", "bad"])
def test_reference_table_problems_are_refused_before_the_run_starts(tmp_path, capsys, table):
    if table == "bad":
        (tmp_path / "bad.csv").write_text("t,theta\n0,0\n1,x\n")
        table = str(tmp_path / "bad.csv")
    code = main(["run", "base", "--set", "reference.profile_theta=table", "--set", f"reference.table={table}",
                 "--set", "solver.t_end=0.05", "--no-figures", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "flexarm: running" not in err and "reference.table" in err, err


def test_a_sweep_point_with_a_bad_table_is_refused_before_any_run(tmp_path, capsys):
    good = tmp_path / "good.csv"
    good.write_text("t,theta\n0,0\n1,0.5\n")
    code = main(["sweep", "base", "--set", "reference.profile_theta=table", "--grid",
                 f"reference.table={good},{tmp_path / 'missing.csv'}", "--dry-run"])
    err = capsys.readouterr().err
    assert code == 2 and "point 1" in err and "does not exist" in err, err


def test_a_sampled_lqg_takes_noisy_quantized_sensors(tmp_path, capsys):
    from flexarm.runner import build_controller
    from flexarm.scenarios import load_scenario

    sampled = ["controller.type=lqg", "controller.sample_time=0.002", "sensors.encoder_noise_r=1e-5",
               "sensors.encoder_resolution_theta=1e-5", "sensors.strain_noise=1e-7", "solver.t_end=0.05"]
    controller = build_controller(load_scenario("base-g0", sampled))
    encoders, gauges = controller.sensors
    assert list(encoders.noise_std) == [1e-5, 0.0, 0.0] and list(encoders.resolution) == [0.0, 1e-5, 0.0]
    assert list(gauges.noise_std) == [1e-7, 1e-7]
    assert main(["run", "base-g0", *sum((["--set", s] for s in sampled), []), "--no-figures", "--quiet",
                 "--out", str(tmp_path / "o")]) == 0


# --------------------------------------------------------------------------- 2. a Dask address that is no scheduler

@pytest.fixture
def not_a_scheduler():
    """Two servers on 127.0.0.1 that accept TCP but are not Dask schedulers: a silent socket and an HTTP server
    (threads of this process, closed after the test).  Yields {"silent": port, "http": port, "accepted": list}."""
    import http.server
    import socket
    import threading

    silent = socket.socket()
    silent.bind(("127.0.0.1", 0))
    silent.listen(8)
    # short waits, so that the teardown's stop is noticed at once: serve_forever's default poll of 0.5 s made every
    # test of this fixture end ~0.5 s after its assertions (8 tests: ~4 s of a worker's wall time, idle)
    silent.settimeout(0.02)
    accepted, stop = [], threading.Event()

    def hold():
        while not stop.is_set():
            try:
                accepted.append(silent.accept()[0])  # accept, say nothing
            except OSError:
                continue

    web = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    threads = [threading.Thread(target=hold, daemon=True),
               threading.Thread(target=web.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True)]
    for t in threads:
        t.start()
    try:
        yield {"silent": silent.getsockname()[1], "http": web.server_address[1], "accepted": accepted}
    finally:
        stop.set()
        web.shutdown()
        web.server_close()
        for t in threads:
            t.join(timeout=5)
        for c in accepted:
            c.close()
        silent.close()


SWEEP = ["sweep", "base", "--grid", "arm.EI=500,1000", "--set", "solver.t_end=0.05", "--quiet"]


# (the silent server with 0.5 s: it is waited for twice the timeout, the handshake then the HTTP question, 2 s of
# a worker's idle wall time with 1 s; the HTTP server keeps 1 s, the bound of its answer to that question)
@pytest.mark.parametrize("server,words,timeout", [("silent", "it sent nothing", "0.5"),
                                                  ("http", "it answers HTTP", "1")])
def test_a_dask_address_that_is_not_a_scheduler_fails_within_the_connect_timeout(not_a_scheduler, tmp_path, capsys,
                                                                                 server, words, timeout):
    import time

    pytest.importorskip("distributed")
    address = f"tcp://127.0.0.1:{not_a_scheduler[server]}"
    start = time.monotonic()
    code = main([*SWEEP, "--scheduler", address, "--connect-timeout", timeout, "--out", str(tmp_path / "o")])
    elapsed = time.monotonic() - start
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err, err
    for needle in (address, "accepts connections but is not a Dask scheduler", words,
                   f"waited {timeout} s (--connect-timeout)"):
        assert needle in err, err
    assert elapsed < 15, (elapsed, err)  # the timeout for the handshake, at most as long again for the HTTP question
    assert not (tmp_path / "o").exists()  # refused before the results folder is made


def test_a_sweep_not_quiet_says_a_silent_scheduler_in_one_line(not_a_scheduler, tmp_path, capsys):
    """Without --quiet the engine is checked before the sweep is announced: "flexarm: sweep of 2 points …" came
    first, then the error."""
    pytest.importorskip("distributed")
    address = f"tcp://127.0.0.1:{not_a_scheduler['silent']}"
    args = [a for a in SWEEP if a != "--quiet"]
    code = main([*args, "--scheduler", address, "--connect-timeout", "0.5", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("flexarm: error:") and "--connect-timeout" in err, err
    assert not (tmp_path / "o").exists()


def test_run_sweep_names_its_keywords_for_an_address_that_is_not_a_scheduler(not_a_scheduler, tmp_path):
    """run_sweep(scheduler=..., connect_timeout=0.5) said "(--connect-timeout)" and "a longer --connect-timeout",
    options its caller never typed: its keywords now (flexarm sweep keeps its options, the test above).  (Half a
    second: the silent server is waited for twice the timeout, and the words do not depend on it.)"""
    pytest.importorskip("distributed")
    from flexarm.sweep import Sweep, SweepError, run_sweep

    address = f"tcp://127.0.0.1:{not_a_scheduler['silent']}"
    sweep = Sweep("base", grid={"arm.EI": [500.0, 1000.0]}, overrides=["solver.t_end=0.05"])
    with pytest.raises(SweepError) as err:
        run_sweep(sweep, tmp_path / "o", scheduler=address, connect_timeout=0.5, progress=False)
    message = str(err.value)
    for needle in (address, "it sent nothing", "waited 0.5 s (connect_timeout) for its handshake",
                   "or give a longer connect_timeout for a slow network"):
        assert needle in message, message
    assert "--" not in message, message
    assert not (tmp_path / "o").exists()


def test_an_address_without_a_port_is_named_as_the_caller_gave_it(tmp_path, capsys):
    """A scheduler address without a port: the keyword for DaskEngine and run_sweep's callers, --scheduler for
    flexarm sweep's users (now refused with the other options, also by --dry-run; the engine said --scheduler
    to everyone, when it first connected)."""
    pytest.importorskip("distributed")
    from flexarm.sweep import Sweep, check_engine_options, run_sweep
    from flexarm.sweep.dask_engine import DaskEngine

    message = "scheduler = 'tcp://127.0.0.1' is invalid: no port (tcp://host:8786)"
    with pytest.raises(ParameterError) as err:
        DaskEngine(address="tcp://127.0.0.1").check()
    assert str(err.value) == message
    with pytest.raises(ParameterError) as err:
        check_engine_options("tcp://127.0.0.1")
    assert str(err.value) == message
    with pytest.raises(ParameterError) as err:
        run_sweep(Sweep("base", grid={"arm.EI": [500.0, 1000.0]}), tmp_path / "o", scheduler="tcp://127.0.0.1")
    assert str(err.value) == message
    for extra in (["--out", str(tmp_path / "o")], ["--dry-run"]):
        line = one_line_error(capsys, main([*SWEEP, "--scheduler", "tcp://127.0.0.1", *extra]))
        assert line.endswith("--scheduler 'tcp://127.0.0.1' is invalid: no port (tcp://host:8786)"), line
    assert not (tmp_path / "o").exists()


def test_ctrl_c_while_waiting_for_a_scheduler_is_one_line_and_130(not_a_scheduler, tmp_path):
    import signal
    import time

    pytest.importorskip("distributed")
    proc = subprocess.Popen([sys.executable, "-m", "flexarm", *SWEEP, "--scheduler",
                             f"tcp://127.0.0.1:{not_a_scheduler['silent']}", "--connect-timeout", "120", "--out",
                             str(tmp_path / "o")], stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": SRC},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        while not not_a_scheduler["accepted"] and time.monotonic() < deadline:  # connected: now waiting
            time.sleep(0.1)
        assert not_a_scheduler["accepted"], "flexarm never connected"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=15)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 130 and "Traceback" not in err and "Exception ignored" not in err, err
    assert err.strip().splitlines()[-1].startswith("flexarm: interrupted"), err


# --------------------------------------------------------------------------- 2. a full standard output

@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (Linux)")
@pytest.mark.parametrize("argv", [["config", "base", "--toml"], ["modes", "--json"], ["list"], ["--version"],
                                  ["run", "rigid", "--set", "solver.t_end=0.05", "--no-figures", "--quiet", "--table"]])
def test_a_full_standard_output_is_one_line_and_exit_3(tmp_path, argv):
    if argv[0] == "run":
        argv = [*argv, "--out", str(tmp_path / "o")]
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "flexarm", *argv], stdout=full, stderr=subprocess.PIPE,
                              text=True, timeout=120, env={**os.environ, "PYTHONPATH": SRC})
    assert proc.returncode == 3, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == ("flexarm: error: cannot write to standard output: No space left "
                                                    "on device"), proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr
    if argv[0] == "run":
        assert (tmp_path / "o" / "run.json").is_file()  # the run itself is complete


# --------------------------------------------------------------------------- 5. the stepped arm and its environments
@pytest.fixture(scope="module")
def fast_arm():
    return flexarm.SimulatedArm("fast", inputs="efforts")


@pytest.mark.parametrize("r", [0.0, -0.5, 2.5])
def test_a_start_outside_the_beam_model_is_refused_naming_r(fast_arm, r):
    """reset(state=) with r <= 0 (no beam: its root strain, ∝ 1/r², was observed as NaN) or r beyond L2 (the
    inside part of beam 2 negative: a 'singular mass matrix' at the first step) is the caller's mistake, refused
    as the configuration refuses initial.r, before the arm is touched."""
    x = np.zeros(2 * fast_arm.dof)
    x[0] = r
    with pytest.raises(ParameterError, match=r"state\[0\] \(r\) = .* is out of range: must be > solver\.r_min = 0\.131529 m \('auto': 10·sqrt\(arm\.A2\)\) and <= arm\.L2 = 2 m"):
        fast_arm.reset(state=x)
    x[0] = 1.5
    obs = fast_arm.reset(state=x)  # an r inside the model starts, and its strains are finite
    assert obs.q[0] == 1.5 and np.all(np.isfinite(obs.sensors))


@pytest.mark.parametrize("seed", [np.random.default_rng(0), -1, 1.5, "3", True, None])
def test_a_seed_that_is_not_an_integer_is_refused_by_the_constructor_as_by_reset(fast_arm, seed):
    with pytest.raises(ParameterError, match="seed = .* is invalid: must be an integer >= 0"):
        flexarm.SimulatedArm(fast_arm.config, seed=seed)
    if seed is not None:
        with pytest.raises(ParameterError, match="seed = .* is invalid: must be an integer >= 0"):
            fast_arm.reset(seed=seed)


def test_a_generator_as_the_seed_says_how_to_draw_one(fast_arm):
    with pytest.raises(ParameterError, match=r"int\(rng.integers"):
        fast_arm.reset(seed=np.random.default_rng(1))


@pytest.mark.parametrize("kwargs, match", [({"horizon": "1"}, "horizon = '1' is invalid"),
                                           ({"inputs": ["efforts"]}, r"inputs = \['efforts'\] is out of range")])
def test_constructor_arguments_of_the_wrong_type_are_refused(fast_arm, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        flexarm.SimulatedArm(fast_arm.config, **kwargs)


gymnasium = pytest.importorskip("gymnasium")


@pytest.fixture(scope="module")
def reach():
    import flexarm.envs  # noqa: F401  (registers the environments)

    return gymnasium.make("flexarm/Reach-v0")


@pytest.mark.parametrize("options, match", [
    ({"initial": {"r": 0}}, r"initial.r = 0.0 is out of range: must be > solver\.r_min = 0\.131529 m \('auto': 10·sqrt\(arm\.A2\)\) and <= arm\.L2 = 2 m"),
    ({"initial": {"r": 50}}, r"initial.r = 50.0 is out of range"),
    ({"initial": {"r": (0, 1)}}, r"initial.r low = 0.0 is out of range"),
    ({"goal": {"r": 100}}, r"goal.r = 100.0 is out of range"),
    ({"goal": {"r": (1, 3)}}, r"goal.r high = 3.0 is out of range"),
    # a goal within (0, L2] at which the run stops (solver.r_min): refused as the configuration's reference.r is
    ({"goal": {"r": 0.05}}, r"goal.r = 0.05 is out of range: must be > solver.r_min = 0.131529 m"),
    ({"goal": {"r": (0.05, 1)}}, r"goal.r low = 0.05 is out of range: must be > solver.r_min"),
    ("notadict", "options = 'notadict' is invalid: must be a dict"),
    ({"initial": [1, 2]}, r"initial = \[1, 2\] is invalid: must be a dict"),
    ({"goal": 2.0}, "goal = 2.0 is invalid: must be a dict"),
    ({"record": "no"}, "options record = 'no' is invalid: must be true or false"),
])
def test_reset_options_out_of_the_model_or_of_the_wrong_type_are_refused(reach, options, match):
    with pytest.raises(ParameterError, match=match):
        reach.reset(seed=0, options=options)
    obs, _ = reach.reset(seed=0, options={"initial": {"r": (0.5, 1.0)}, "goal": {"r": 1.5}})
    assert 0.5 <= obs[0] <= 1.0


@pytest.mark.parametrize("seed", [-1, 1.5, "3", True])
def test_an_environments_seed_that_is_not_an_integer_is_refused_as_the_arms(reach, seed):
    """reset(seed=-1) of the single environment was Gymnasium's seeding error (gymnasium.error.Error: Seed must be
    greater or equal to zero), not flexarm's, as the vector environment's and the stepped arm's are."""
    with pytest.raises(ParameterError, match=f"^seed = {re.escape(repr(seed))} is invalid: must be an integer >= 0$"):
        reach.reset(seed=seed)
    assert reach.reset(seed=3)[0].shape == reach.observation_space.shape  # still usable


def test_a_drawn_payload_the_arm_stops_at_is_named(reach):
    """options payload = 1e300 (in arm.mp's range, >= 0): the arm's mass matrix is singular at t = 0; the message
    said "the configuration's initial state: the arm stops at t = 0", naming nothing the caller gave."""
    with pytest.raises(ParameterError, match=r"^payload = 1e\+300 kg: the arm stops at t = 0 \(failed: singular mass "
                                             r"matrix"):
        reach.reset(seed=0, options={"payload": 1e300})
    assert reach.reset(seed=0)[0].shape == reach.observation_space.shape


@pytest.mark.parametrize("randomize, match", [
    ({"payload": (-1, 1)}, r"^randomize payload low = -1.0 is out of range: must be >= 0 \(arm.mp: payload point mass"),
    ({"EI": 0}, r"^randomize EI = 0.0 is out of range: must be > 0 \(arm.EI: flexural rigidity"),
    ({"goal": {"r": (1, 3)}}, r"^randomize goal.r high = 3.0 is out of range: must be > solver.r_min = 0.131529 m"),
    ({"initial": {"q9": 1}}, r"^randomize initial key 'q9' is unknown: must be among r, theta, phi, q11"),
])
def test_the_constructors_randomize_is_refused_when_the_environment_is_made(reach, randomize, match):
    """randomize= was taken by the constructor and refused at the first reset (the range's own check), of every
    episode; refused now when the environment is made, naming the value, without drawing."""
    with pytest.raises(ParameterError, match=match):
        gymnasium.make("flexarm/Reach-v0", randomize=randomize)


@pytest.mark.parametrize("randomize", [
    {"payload": (-1, 1)}, {"EI": (0.0, 1e3)}, {"payload": (2, 1)}, {"goal": {"r": (1, 3)}}, {"goal": {"r": 0.05}},
    {"goal": {"theta": ("a", 1)}}, {"goal": {"x": 1}}, {"initial": {"r": (0, 1)}}, {"initial": {"q9": 1}},
    {"initial": [1, 2]}])
def test_a_bad_randomisation_is_refused_in_the_same_words_when_made_and_at_reset(reach, randomize):
    """randomize= (checked when the environment is made) and reset's options (checked as drawn) are refused by
    one path: the same message, naming the parameter, its value and the allowed range, the constructor's
    prefixed by 'randomize '."""
    with pytest.raises(ParameterError) as made:
        gymnasium.make("flexarm/Reach-v0", randomize=randomize)
    with pytest.raises(ParameterError) as reset:
        reach.reset(seed=0, options=randomize)
    assert str(made.value) == "randomize " + str(reset.value)
    assert reach.reset(seed=0)[0].shape == reach.observation_space.shape  # still usable


def test_a_goal_beyond_the_arm_is_refused_when_the_environment_is_made(reach):
    with pytest.raises(ParameterError, match=r"goal\[0\] \(r\) = 100.0 is out of range"):
        gymnasium.make("flexarm/Reach-v0", goal=(100.0, 0.0, 0.0))
    with pytest.raises(ParameterError, match="goal = 'abc' is invalid: must be 3 finite values"):
        gymnasium.make("flexarm/Reach-v0", goal="abc")


def test_an_episode_from_an_angle_beyond_one_turn_warns_as_the_configuration_does(reach):
    """initial.theta = 1e300 in a configuration warns; the environment's reset to it said nothing."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        reach.reset(seed=0, options={"initial": {"theta": 1e300}})
    assert [str(w.message) for w in caught if "turns" in str(w.message)] == [
        "state[1] (theta) = 1e+300 rad is 1.59e+299 turns; angles are in radians"]  # (no degrees: no angle in °)


@pytest.mark.parametrize("mask", [[1.5, 0], [0.0, 1.0], ["yes", "no"], [None, True], [True], [[1], 0], "10", 1])
def test_a_reset_mask_that_is_not_booleans_is_refused(mask):
    """reset_mask = [1.5, 0] was read as [True, False] (NumPy's bool cast): Gymnasium's autoreset mask is a bool
    array of shape (num_envs,); 0/1 integers are taken, anything else is refused naming the mask."""
    from flexarm.envs.vector import _checked_mask

    with pytest.raises(ParameterError, match=r"^reset_mask = .* is invalid: must be 2 booleans, one per arm \(a bool "
                                             r"array of shape \(2,\), Gymnasium's autoreset mask; or the integers 0 "
                                             r"and 1\)"):
        _checked_mask(mask, 2)
    for good in ([True, False], np.array([0, 1]), (1, 1), np.array([False, True])):
        assert _checked_mask(good, 2).tolist() == [bool(v) for v in good]


@pytest.mark.parametrize("num_envs", [0, 10**9, 2.0])
def test_a_vector_environment_of_too_many_arms_is_refused_before_any_is_built(num_envs):
    """num_envs = 10**9 built stepped arms (about 0.2 MB and 10 ms each) for days, until the memory ran out."""
    from flexarm.envs.vector import MAX_ARMS, ArmVectorEnv

    with pytest.raises(ParameterError, match=rf"^num_envs = {num_envs!r} is invalid: must be an integer >= 1 and <= "
                                             rf"{MAX_ARMS:,} \(each arm a stepped arm of its own"):
        ArmVectorEnv(num_envs)


def test_a_step_before_reset_is_gymnasiums_reset_needed():
    """Gymnasium's own wrapper refuses it for gym.make; the environment made directly and the vector one (no
    wrapper) raised AttributeError: 'ArmEnv' object has no attribute 'tip_goal'."""
    from flexarm.envs.arm_env import ArmEnv
    from flexarm.envs.vector import ArmVectorEnv

    with pytest.raises(gymnasium.error.ResetNeeded):
        ArmEnv().step(np.zeros(3, dtype=np.float32))
    envs = ArmVectorEnv(2)
    with pytest.raises(gymnasium.error.ResetNeeded, match=r"arms \[0, 1\]"):
        envs.step(np.zeros((2, 3), dtype=np.float32))
    envs.reset(seed=0, options={"reset_mask": [False, True]})
    with pytest.raises(gymnasium.error.ResetNeeded, match=r"arms \[0\]"):
        envs.step(np.zeros((2, 3), dtype=np.float32))
    with pytest.raises(ParameterError, match="options = 'x' is invalid: must be a dict"):
        envs.reset(seed=0, options="x")
    with pytest.raises(ParameterError, match=r"reset_mask = \[1.5, 0\] is invalid: must be 2 booleans"):
        envs.reset(seed=0, options={"reset_mask": [1.5, 0]})  # (read as [True, False])
    envs.reset(seed=0)
    with pytest.raises(ParameterError, match=r"^actions of shape \(3,\) are invalid: must be shape \(2, 3\)$"):
        envs.step(np.zeros(3, dtype=np.float32))  # (was "actions of shape (3,) is invalid")
    assert envs.step(np.zeros((2, 3), dtype=np.float32))[1].shape == (2,)


# --------------------------------------------------------------------------- 6. the cache folder's variable
def test_an_empty_flexarm_cache_is_the_default_folder_not_the_current_one(monkeypatch, tmp_path):
    """FLEXARM_CACHE= (set, empty: a shell script's unset variable) was Path(""), the current folder: kernels
    would be compiled into it and `flexarm cache --clear` would look there."""
    from flexarm.provenance import cache_root

    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setenv("FLEXARM_CACHE", "")
    assert cache_root() == tmp_path / ".cache" / "flexarm"
    monkeypatch.setenv("FLEXARM_CACHE", str(tmp_path / "c"))
    assert cache_root() == tmp_path / "c"


# flexarm tune and flexarm identify take --scheduler too: a scheduler that does not answer is said in one line naming
# their --connect-timeout (they had none, and the engine's message named the Python keyword connect_timeout)

TUNE = ["tune", "fast", "--tune", "servo.omega_phi=10:50", "--budget", "5"]
IDENTIFY_SPEC = """
name = "silent"
[parameters]
"arm.EI" = { bounds = [500.0, 2000.0] }
[[experiment]]
name = "move"
data = "data.csv"
scenario = "base"
efforts = { F_c = { column = "F_c", unit = "N" }, T_c_theta = { column = "T_c_theta", unit = "N*m" }, T_c_phi = { column = "T_c_phi", unit = "N*m" } }
[experiment.channels]
theta = { column = "enc_theta", unit = "rad", noise = 1e-5 }
"""


def _identify_spec(folder: Path) -> Path:
    """A one-parameter spec and 100 samples of data (nothing runs before the engine is checked)."""
    rows = ["t,enc_theta,F_c,T_c_theta,T_c_phi"] + [f"{0.01 * k!r},{0.001 * k!r},0.0,0.0,0.0" for k in range(100)]
    (folder / "data.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    (folder / "spec.toml").write_text(IDENTIFY_SPEC, encoding="utf-8")
    return folder / "spec.toml"


@pytest.mark.parametrize("command", ["tune", "identify"])
def test_tune_and_identify_name_their_connect_timeout_for_a_scheduler_that_does_not_answer(not_a_scheduler, tmp_path,
                                                                                            capsys, command):
    import time

    pytest.importorskip("distributed")
    address = f"tcp://127.0.0.1:{not_a_scheduler['silent']}"
    out = tmp_path / "o"
    args = (TUNE if command == "tune" else ["identify", str(_identify_spec(tmp_path)), "--jacobian", "parallel",
                                            "--quiet"])
    start = time.monotonic()
    code = main([*args, "--scheduler", address, "--connect-timeout", "0.5", "--out", str(out)])
    elapsed = time.monotonic() - start
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("flexarm: error: "), err
    for needle in (address, "it sent nothing", "waited 0.5 s (--connect-timeout)", "a longer --connect-timeout"):
        assert needle in lines[0], err
    assert "connect_timeout" not in err, err
    assert elapsed < 10, (elapsed, err)  # 0.5 s for the handshake, at most 0.5 s more for the HTTP question
    assert not out.exists()
    assert len(not_a_scheduler["accepted"]) == 1  # one contact: the command's check, its engine then used


def test_identify_takes_its_connect_timeout_from_the_spec_unless_the_option_or_the_keyword_gives_it(not_a_scheduler,
                                                                                                      tmp_path, capsys):
    """[fit] connect_timeout (it had scheduler and jobs, not the wait for the scheduler): checked with the spec's
    other entries; --connect-timeout and identify(connect_timeout=...) override it, and each message names the
    one that set the wait."""
    pytest.importorskip("distributed")
    from flexarm.identification import identify
    from flexarm.sweep import SweepError

    address = f"tcp://127.0.0.1:{not_a_scheduler['silent']}"
    spec = _identify_spec(tmp_path)
    text = spec.read_text(encoding="utf-8")
    for bad, shown in (("0", "0"), ('"10"', "'10'")):
        spec.write_text(text + f"[fit]\nconnect_timeout = {bad}\n", encoding="utf-8")
        line = one_line_error(capsys, main(["identify", str(spec), "--quiet", "--out", str(tmp_path / "o")]))
        assert line.endswith(f"fit.connect_timeout = {shown} is invalid: must be a finite number > 0"), line
    spec.write_text(text + f'[fit]\nscheduler = "{address}"\njacobian = "parallel"\nconnect_timeout = 0.1\n',
                    encoding="utf-8")
    for extra, words in (([], "waited 0.1 s (fit.connect_timeout)"), (["--connect-timeout", "0.15"],
                                                                        "waited 0.15 s (--connect-timeout)")):
        line = one_line_error(capsys, main(["identify", str(spec), "--quiet", *extra, "--out", str(tmp_path / "o")]))
        assert words in line and address in line, line
    with pytest.raises(SweepError, match=r"waited 0\.15 s \(connect_timeout\)"):
        identify(spec, connect_timeout=0.15)
    with pytest.raises(SweepError, match=r"waited 0\.1 s \(fit\.connect_timeout\).*a longer fit\.connect_timeout"):
        identify(spec)
    assert not (tmp_path / "o").exists()


def test_tune_and_identify_name_their_keyword_for_a_scheduler_that_does_not_answer(not_a_scheduler, tmp_path):
    pytest.importorskip("distributed")
    from flexarm.identification import identify
    from flexarm.optimize import TuneProblem, tune
    from flexarm.sweep import SweepError

    address = f"tcp://127.0.0.1:{not_a_scheduler['silent']}"
    problem = TuneProblem("fast", parameters={"servo.omega_phi": (10.0, 50.0)})
    calls = {"tune": lambda: tune(problem, tmp_path / "t", budget=5, scheduler=address, connect_timeout=0.5),
             "identify": lambda: identify(_identify_spec(tmp_path), tmp_path / "i", scheduler=address,
                                          jacobian="parallel", connect_timeout=0.5)}
    for name, call in calls.items():
        contacts = len(not_a_scheduler["accepted"])
        with pytest.raises(SweepError) as err:
            call()
        assert len(not_a_scheduler["accepted"]) == contacts + 1, name
        message = str(err.value)
        for needle in (address, "it sent nothing", "waited 0.5 s (connect_timeout) for its handshake",
                       "or give a longer connect_timeout for a slow network"):
            assert needle in message, (name, message)
        assert "--" not in message, (name, message)
    assert not (tmp_path / "t" / "evaluations").exists() and not (tmp_path / "i").exists()  # refused before any run
    for call in (lambda: tune(problem, tmp_path / "t", budget=5, connect_timeout=0),
                 lambda: identify(_identify_spec(tmp_path), connect_timeout=-1.0)):
        with pytest.raises(ParameterError, match=r"^connect_timeout = -?[01]\S* is out of range: must be > 0"):
            call()
