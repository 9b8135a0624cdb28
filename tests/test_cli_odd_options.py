"""Odd options a user tries, each answered with one line naming the option, its value and the allowed range
(exit 2) before any work: no traceback, no minutes spent on a request that cannot be served."""

from flexarm.cli import main


def one_line(capsys, code, *needles):
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("flexarm: error: "), err
    for needle in needles:
        assert needle in err, err


def test_derive_refuses_a_mode_count_out_of_range_before_deriving(capsys):
    one_line(capsys, main(["derive", "--n", "-1", "--check"]), "--n -1", ">= 0 and <= 8")  # was a traceback
    one_line(capsys, main(["derive", "--n", "9", "--check"]), "--n 9", "<= 8")  # was minutes, then DIFFERS
    one_line(capsys, main(["derive", "--n", "5", "--check"]), "--n 5 with --check", "shipped: n = 0, 1, 2, 3, 4")


def test_derive_states_its_estimate_in_readable_units(capsys, monkeypatch):
    import flexarm.derivation.__main__ as derivation
    from flexarm.progress import derivation_estimate_s

    asked = []
    monkeypatch.setattr(derivation, "main", lambda argv: asked.append(argv) or 0)  # (no derivation: seconds)
    assert main(["derive", "--n", "5"]) == 0
    err = capsys.readouterr().err
    seconds = derivation_estimate_s(5, jacobians=True)
    # the estimate is tens of seconds: it read "about 0 min" in minutes; and it counts the Jacobian module too,
    # which takes longer than the equations (it said 12 s of a derivation measured at 35 s wall)
    assert derivation_estimate_s(5) < seconds < 90, seconds
    assert f"deriving n = 5 takes about {seconds:.0f} s or more (the equations, then their Jacobians)" in err, err
    assert asked == [["--n", "5"]]

def test_view_of_a_file_says_the_run_folder_is_a_file(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    # was "--out '.../afile/viewer.html' cannot be written": an option the user never gave
    one_line(capsys, main(["view", str(tmp_path / "afile")]), "run folder", "a regular file, not a folder")


def test_run_of_something_that_is_not_a_configuration_says_what_to_pass():
    import pytest

    import flexarm

    for wrong in ("base", None, {"name": "x"}):
        with pytest.raises(TypeError, match="config must be a RunConfig .*load_scenario"):
            flexarm.run(wrong)  # was AttributeError: 'str' object has no attribute 'plant'


def test_a_relative_tolerance_below_what_a_double_resolves_is_refused(capsys):
    # SciPy raises rtol < 100 eps to 100 eps (the reference path), the compiled kernel did not: two answers to one
    # request, neither said
    one_line(capsys, main(["config", "base", "--set", "solver.rtol=1e-20"]), "solver.rtol = 1e-20",
             ">= 1e-13 and < 1")
    assert main(["config", "base", "--set", "solver.rtol=1e-13"]) == 0


def test_compare_names_its_own_option_and_refuses_a_bad_perturbed_arm_before_any_run(tmp_path, capsys):
    one_line(capsys, main(["compare", "fast", "--plan-residual", "-1", "--out", str(tmp_path / "c")]),
             "--plan-residual -1.0", "> 0")  # was named plan's --residual
    code = main(["compare", "fast", "--controllers", "servo", "--perturb", "arm.mp=-1", "--quiet",
                 "--out", str(tmp_path / "c")])
    err = capsys.readouterr().err
    assert code == 2 and "arm.mp = -1 is out of range" in err
    assert not (tmp_path / "c").exists()  # the nominal runs were made first, then the perturbed arm refused


def test_numbers_that_overflow_are_bad_input_not_a_traceback(tmp_path, capsys):
    # s**3 of the servo frequency scale raised OverflowError in the sweep's point resolution (sweep, tradeoff)
    one_line(capsys, main(["sweep", "base", "--grid", "servo.frequency_scale=1e300", "--out", str(tmp_path / "s")]),
             "servo.frequency_scale = 1e+300 is out of range", "overflow")
    one_line(capsys, main(["analyze", "tradeoff", "--scales", "1e300", "--out", str(tmp_path / "t")]),
             "servo.frequency_scale = 1e+300")
    # the steady state squares the rates (OverflowError in the generated Jacobians)
    one_line(capsys, main(["analyze", "frequencies", "base", "--phi-dot", "1e300", "--count", "2",
                           "--out", str(tmp_path / "f")]), "--phi-dot 1e+300", "overflow")
    # a tiny extension: the flexible mass matrix singular (LinAlgError traceback), r**-3 beyond a float
    for r_min in ("1e-60", "1e-300"):
        one_line(capsys, main(["analyze", "frequencies", "base", "--r-min", r_min, "--count", "2",
                               "--out", str(tmp_path / "f")]), f"r = {r_min} m is out of range", "arm.L2 = 2 m")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_stability_map_over_one_parameter_twice_is_refused(tmp_path, capsys):
    out = ["--out", str(tmp_path / "m")]
    one_line(capsys, main(["analyze", "stability", "base", "--x", "arm.EI", "--y", "EI", *out]), "arm.EI is given twice")
    one_line(capsys, main(["analyze", "stability", "base", "--y", "arm.mp", "--y", "arm.mp", *out]),
             "arm.mp is given twice")


def test_modes_keeps_to_the_mode_counts_and_quadrature_flexarm_uses(capsys):
    # --n 100000 computed O(n²) modal integrals for hours; --n 100 printed integrals of 40 Gauss points
    one_line(capsys, main(["modes", "--n", "100"]), "--n 100", ">= 0 and <= 8")
    one_line(capsys, main(["modes", "--quadrature-points", "100000"]), "--quadrature-points 100000", "<= 500")


def test_reproduce_calls_a_horizon_that_is_no_number_invalid(tmp_path, capsys):
    for value, needle in (("nan", "--t-end nan is invalid: must be a finite number >= 0.002"),
                          ("inf", "--t-end inf is invalid")):  # inf was refused as 5e+302 output samples
        one_line(capsys, main(["reproduce", "--out", str(tmp_path / "r"), "--t-end", value, "--quiet"]), needle)


def test_cache_says_when_its_folder_is_a_file(tmp_path, monkeypatch, capsys):
    (tmp_path / "afile").write_text("x")
    monkeypatch.setenv("FLEXARM_CACHE", str(tmp_path / "afile"))
    assert main(["cache"]) == 0
    assert "is a file, not a folder: nothing is cached there" in capsys.readouterr().err


def test_an_integer_parameter_is_refused_where_a_real_one_is_mapped_tuned_or_varied(tmp_path, capsys):
    # modes.n was read at 1.0 (a float grid, a float --values, a tuner's real candidates) and refused as "modes.n =
    # 1.0 is invalid: must be an integer", a value the user never gave
    out = ["--out", str(tmp_path / "o")]
    for command, option in ((["tune", "fast", "--tune", "modes.n=1:3"], "--tune"),
                            (["analyze", "stability", "--x", "modes.n"], "--x"),
                            (["analyze", "frequencies", "--vary", "modes.n", "--values", "1,2"], "--vary")):
        one_line(capsys, main(command + out), f"{option} modes.n: modes.n is an integer (an integer >= 0 and <= 8)",
                 "--set modes.n=N")


def test_a_value_between_two_commas_left_empty_is_refused_not_dropped(tmp_path, capsys):
    # "1,,2" was read as 1 and 2 (sweep --grid refuses it): a value the user meant to type is missing
    out = ["--out", str(tmp_path / "o")]
    one_line(capsys, main(["analyze", "tradeoff", "--scales", "1,,2", *out]),
             "--scales '1,,2' is invalid: a value between two commas is empty")
    one_line(capsys, main(["analyze", "frequencies", "--vary", "arm.mp", "--values", "0.1,,0.2", *out]),
             "--values '0.1,,0.2' is invalid: a value between two commas is empty")
    assert not (tmp_path / "o").exists()


def test_a_parameter_fixed_by_set_and_varied_by_an_option_is_refused(tmp_path, capsys):
    # the varied values replaced the fixed one without a word (sweep already refuses it for --grid and --set)
    out = ["--out", str(tmp_path / "o")]
    one_line(capsys, main(["analyze", "frequencies", "--vary", "arm.EI", "--values", "1000,1100", "--set", "arm.EI=5",
                           *out]), "--set arm.EI=5 fixes arm.EI, which --vary varies")
    one_line(capsys, main(["analyze", "stability", "--x", "arm.EI", "--set", "EI=5", *out]),
             "--set EI=5 fixes arm.EI, which --x varies")
    one_line(capsys, main(["tune", "fast", "--tune", "servo.omega_phi=10:50", "--set", "servo.omega_phi=20", *out]),
             "--set servo.omega_phi=20 fixes servo.omega_phi, which --tune varies")
    one_line(capsys, main(["tune", "fast", "--tune", "arm.mp=0:1", "--perturb", "arm.mp=0.5", *out]),
             "--perturb arm.mp=…: arm.mp is what --tune varies")
