"""The Python API as a careless user drives it: every mistake is refused at the call, with an error of flexarm's
own (ParameterError, or a TypeError saying what to pass) naming the argument, what was given and what is allowed,
instead of an IndexError, a ZeroDivisionError or an AttributeError from deep inside, or a result of NaNs.

Errors are raised before anything is integrated, so these tests cost milliseconds (the n = 2 arm of the ``fast``
scenario, 0.1 s horizons).
"""

import re

import numpy as np
import pytest

import flexarm
from flexarm.errors import ParameterError, check_array
from flexarm.runner import initial_state


@pytest.fixture(scope="module")
def parts():
    config = flexarm.load_scenario("fast", ["solver.t_end=0.1"])
    plant = flexarm.build_plant(config)
    controller = flexarm.build_controller(config, plant)
    q0, qd0 = initial_state(config, plant)
    return config, plant, controller, q0, qd0


# --------------------------------------------------------------------------- check_array, the helper

def test_check_array_names_the_argument_the_shape_and_the_values():
    assert check_array("q0", [1, 2.5], 2).tolist() == [1.0, 2.5]
    from decimal import Decimal
    from fractions import Fraction

    assert check_array("q0", [Fraction(1, 2), Decimal("0.25")], 2).tolist() == [0.5, 0.25]  # (as NumPy takes them)
    with pytest.raises(ParameterError, match=r"q0 of shape \(3,\) is invalid: must be shape \(2,\)"):
        check_array("q0", [1.0, 2.0, 3.0], 2)
    with pytest.raises(ParameterError, match=r"q0 of shape \(1, 2\)"):
        check_array("q0", [[1.0, 2.0]], 2)
    for bad in ("ab", None, [1.0, "x"], [True, False], [[1.0], [1.0, 2.0]]):
        with pytest.raises(ParameterError, match="q0 = .* is invalid: must be 2 finite numbers"):
            check_array("q0", bad, 2)
    with pytest.raises(ParameterError, match=r"q0 = \[nan, 1.0\] is invalid: must be 2 finite numbers \(m\)"):
        check_array("q0", [np.nan, 1.0], 2, what="m")


# --------------------------------------------------------------------------- simulate

@pytest.mark.parametrize("t_end, output_step, match", [
    (-1.0, 0.01, "t_end = -1.0 is out of range: must be > 0"),     # was an IndexError inside the integrator
    (0.0, 0.01, "t_end = 0.0 is out of range"),
    (np.inf, 0.01, "t_end = inf is invalid"),                      # was an OverflowError
    (np.nan, 0.01, "t_end = nan is invalid"),
    ("0.1", 0.01, "t_end = '0.1' is invalid: must be a finite number"),
    (0.1, 0.0, r"output_step = 0.0 is out of range: must be > 0 and <= 0.1 = t_end"),  # was ZeroDivisionError
    (0.1, -0.01, "output_step = -0.01 is out of range"),
    (0.1, 1.0, r"output_step = 1.0 is out of range"),             # was one sample, at t = 0, of a 0.1 s run
    (10.0, 1e-9, r"output_step = 1e-09 is out of range: t_end = 10 s would need 1e\+10 output samples"),
])
def test_simulate_refuses_a_bad_horizon(parts, t_end, output_step, match):
    _, plant, controller, q0, qd0 = parts
    with pytest.raises(ParameterError, match=match):
        flexarm.simulate(plant, controller, q0, qd0, t_end=t_end, output_step=output_step)


@pytest.mark.parametrize("which, value, match", [
    ("q0", lambda q: q[:3], r"q0 of shape \(3,\) is invalid: must be shape \(7,\)"),  # was an IndexError
    ("q0", lambda q: q[None, :], r"q0 of shape \(1, 7\)"),
    ("q0", lambda q: q * np.nan, "q0 = .* is invalid: must be 7 finite numbers"),  # was NaN samples, "completed"
    ("q0", lambda q: "1, 0, 0", "q0 = '1, 0, 0' is invalid"),
    ("qd0", lambda q: np.zeros(6), r"qd0 of shape \(6,\)"),
    ("z0", lambda q: np.zeros(5), r"z0 of shape \(5,\) is invalid: must be shape \(3,\)"),
])
def test_simulate_refuses_a_start_of_the_wrong_shape_or_not_finite(parts, which, value, match):
    _, plant, controller, q0, qd0 = parts
    args = {"q0": q0, "qd0": qd0, "z0": None}
    args[which] = value(q0)
    with pytest.raises(ParameterError, match=match):
        flexarm.simulate(plant, controller, args["q0"], args["qd0"], z0=args["z0"], t_end=0.01, output_step=0.01)


@pytest.mark.parametrize("options, match", [
    (dict(rtol=-1.0), r"rtol = -1.0 is out of range: must be > 0 and < 1"),  # was raised to SciPy's floor, silently
    (dict(rtol="1e-6"), "rtol = '1e-6' is invalid: must be a finite number"),  # was a UFuncTypeError from SciPy
    (dict(atol=-1e-9), "atol = -1e-09 is out of range: must be >= 0"),
    (dict(max_step=0.0), r"max_step = 0.0 is out of range: must be > 0 \(inf allowed\)"),  # was one sample
    (dict(first_step=1.0), "first_step = 1.0 is out of range: must be > 0 and <= 0.01"),
    # (was a plain ValueError "solver.method = 'rk4'", a keyword the caller never wrote)
    (dict(method="rk4"), r"^method = 'rk4' is out of range: must be one of 'LSODA', 'BDF', 'Radau', 'RK45', 'DOP853'"),
    (dict(method="radua"), r"^method = 'radua' is out of range: .*; did you mean 'Radau'\?$"),
])
def test_simulate_refuses_tolerances_and_step_limits_out_of_range(parts, options, match):
    _, plant, controller, q0, qd0 = parts
    with pytest.raises(ParameterError, match=match):
        flexarm.simulate(plant, controller, q0, qd0, t_end=0.01, output_step=0.01, **options)


def test_simulate_given_a_configuration_as_the_plant_says_what_to_pass(parts):
    config, plant, controller, q0, qd0 = parts
    with pytest.raises(TypeError, match=r"plant must be a Plant \(flexarm.build_plant\(config\)\).*not RunConfig"):
        flexarm.simulate(config, controller, q0, qd0, t_end=0.01, output_step=0.01)
    with pytest.raises(TypeError, match="controller a Controller .*not FlexibleArm and NoneType"):
        flexarm.simulate(plant, None, q0, qd0, t_end=0.01, output_step=0.01)


def test_simulate_accepts_lists_and_integers(parts):
    _, plant, controller, q0, qd0 = parts
    a = flexarm.simulate(plant, controller, q0.tolist(), [0] * plant.dof, t_end=0.004, output_step=0.002)
    b = flexarm.simulate(plant, controller, q0, qd0, t_end=0.004, output_step=0.002)
    assert a.status == b.status == "completed"
    assert np.array_equal(a.data["r"], b.data["r"]) and np.array_equal(a.data["q11"], b.data["q11"])


# --------------------------------------------------------------------------- build_plant, build_controller, run

@pytest.mark.parametrize("call", [flexarm.build_plant, flexarm.build_controller, flexarm.run])
@pytest.mark.parametrize("config", ["fast", {"arm": {"EI": 1000.0}}, None])
def test_a_scenario_name_or_a_dict_for_the_configuration_says_what_to_pass(call, config):
    # (build_plant and build_controller raised AttributeError: 'str' object has no attribute 'plant')
    with pytest.raises(TypeError, match=r"config must be a RunConfig \(flexarm.load_scenario\(name, overrides\) "
                                        rf"makes one\), not {type(config).__name__}"):
        call(config)


@pytest.mark.parametrize("controller", ["lqr", {"type": "lqr"}])
def test_run_given_a_controller_name_says_how_to_choose_one(parts, controller):
    # (was AttributeError: 'str' object has no attribute 'linear_form', from the compiled kernel's packing)
    config = parts[0]
    with pytest.raises(TypeError, match=r"controller must be a Controller .*'controller.type=lqr'"):
        flexarm.run(config, controller=controller)


@pytest.mark.parametrize("controller", [3, "plant"])
def test_run_given_something_else_as_the_controller_says_what_to_pass(parts, controller):
    # (3 or the plant was AttributeError: 'int' object has no attribute 'linear_form', from the kernel's packing)
    config, plant = parts[0], parts[1]
    controller = plant if controller == "plant" else controller
    with pytest.raises(TypeError, match=r"^run\(config, controller\): controller must be a Controller "
                                        r"\(flexarm.build_controller\(config, plant\) makes one\) or None "
                                        rf"\(the configuration's\), not {type(controller).__name__}"):
        flexarm.run(config, controller=controller)


# --------------------------------------------------------------------------- holding_state, linearize

@pytest.mark.parametrize("rigid, rates, match", [
    ((1.0, 0.3), (0.0, 0.0, 0.0), r"rigid of shape \(2,\) is invalid: must be shape \(3,\)"),  # was a NumPy
    (1.0, (0.0, 0.0, 0.0), r"rigid of shape \(\) is invalid"),               # was r = θ = φ = 1, silently
    ((np.nan, 0.3, 0.2), (0.0, 0.0, 0.0), r"rigid = \[nan, 0.3, 0.2\] is invalid: must be 3 finite numbers"),
    ((0.0, 0.3, 0.2), (0.0, 0.0, 0.0), "rigid r = 0.0 m is out of range: must be > 0"),  # was ZeroDivisionError
    ((-1.0, 0.3, 0.2), (0.0, 0.0, 0.0), "rigid r = -1.0 m is out of range"),            # was an answer
    # beyond the beam's length (the inside part of beam 2 of negative length): was an answer too
    ((9.0, 0.3, 0.2), (0.0, 0.0, 0.0), r"rigid r = 9.0 m is out of range: must be > 0 and <= arm.L2 = 2 m"),
    ((1.0, 0.3, 0.2), (0.0, 0.0), r"rates of shape \(2,\) is invalid"),
])
def test_holding_state_refuses_a_bad_operating_point(parts, rigid, rates, match):
    _, plant, controller, _, _ = parts
    with pytest.raises(ParameterError, match=match):
        flexarm.holding_state(plant, controller, rigid, rates)


@pytest.mark.parametrize("change, match", [
    (dict(q=lambda op: op[0][:3]), r"q of shape \(3,\) is invalid: must be shape \(7,\)"),
    (dict(q=lambda op: op[0][None, :]), r"q of shape \(1, 7\)"),  # was a broadcasting error in the controller
    (dict(q=lambda op: op[0] + [0, 0, 0, np.nan, 0, 0, 0]), "q = .* is invalid: must be 7 finite numbers"),
    (dict(q=lambda op: op), "q = .* is invalid"),                   # the whole (q, qd, z) of holding_state
    (dict(z=lambda op: op[2][:1]), r"z of shape \(1,\) is invalid: must be shape \(3,\)"),  # was a StateSpace
    (dict(z=lambda op: np.zeros(9)), r"z of shape \(9,\)"),
    (dict(reference=lambda op: (1.0, 0.0)), r"reference of shape \(2,\) is invalid"),
    (dict(t=lambda op: "0"), "t = '0' is invalid: must be a number"),
    # (said "operating point r = np.float64(0.0) m"; r beyond arm.L2 is linearized, as a run goes there: the
    # report's case 1 reaches 2.03 m, tests/test_case1_runs.py's Jacobians at 2.1 m)
    (dict(q=lambda op: np.r_[0.0, op[0][1:]]), r"^q\[0\] \(r\) = 0.0 m is out of range: must be > 0 \(the beam "
                                               r"model is singular at r = 0\)"),
])
def test_linearize_refuses_an_operating_point_of_the_wrong_shape(parts, change, match):
    _, plant, controller, _, _ = parts
    op = flexarm.holding_state(plant, controller, (1.0, 0.3, 0.2))
    args = dict(q=op[0], qd=op[1], z=op[2])
    args.update({key: make(op) for key, make in change.items()})
    with pytest.raises(ParameterError, match=match):
        flexarm.linearize(plant, controller, **args)


def test_linearize_plant_refuses_non_finite_inputs_and_names_what_to_pass(parts):
    config, plant, controller, _, _ = parts
    q, qd, _ = flexarm.holding_state(plant, controller, (1.0, 0.3, 0.2))
    with pytest.raises(ParameterError, match=r"u = \[nan, 0.0, 0.0\] is invalid: must be 3 finite numbers"):
        flexarm.linearize_plant(plant, q, qd, u=(np.nan, 0.0, 0.0))  # was accepted
    with pytest.raises(ParameterError, match=r"u of shape \(2,\)"):
        flexarm.linearize_plant(plant, q, qd, u=(0.0, 0.0))
    with pytest.raises(TypeError, match=r"plant must be a Plant \(flexarm.build_plant\(config\) makes one\), not "
                                        "RunConfig"):
        flexarm.linearize_plant(config, q, qd)
    with pytest.raises(TypeError, match="controller must be a Controller .*not NoneType"):
        flexarm.linearize(plant, None, q, qd)


# --------------------------------------------------------------------------- SimulatedArm

def test_another_arms_state_is_refused_and_leaves_the_arm_as_it_was(parts):
    # (was a ValueError "ctypes objects containing pointers cannot be pickled" from copy.deepcopy, or "cannot
    # pickle 'module' object" for another model, after part of the arm's bookkeeping had been overwritten)
    config = parts[0]
    a = flexarm.SimulatedArm(config, inputs="efforts")
    b = flexarm.SimulatedArm(config, inputs="efforts")
    b.reset(record=True)
    a.step([10.0, 1.0, 1.0], 0.01)
    b.step([-10.0, 0.0, 0.0], 0.005)
    before = b.get_state()
    saved = a.get_state()
    for restore in (b.set_state, lambda s: b.reset(state=s)):
        with pytest.raises(ParameterError, match=r"state \(t = 0.01 s\) is another SimulatedArm's ArmState: .*"
                                                 r"reset\(state=state.x\[:14\]\)"):
            restore(saved)
    assert b.t == 0.005 and np.array_equal(b.get_state().x, before.x) and len(b.result().data["t"]) == 2
    b.reset(state=saved.x[:14])  # what the message proposes: this arm from the other's coordinates and rates
    assert b.t == 0.0 and np.array_equal(b.observe().q, a.observe().q)
    b.set_state(before)  # its own state restores as before
    assert b.t == 0.005
    # an arm of other coordinates (the rigid arm's 3): the message proposed reset(state=state.x[:6]), the rigid
    # arm started at r, θ, φ and the 7-coordinate arm's q11, q12, q21 as its rates
    rigid = flexarm.SimulatedArm(flexarm.load_scenario("rigid"), inputs="efforts")
    with pytest.raises(ParameterError, match=r"is another SimulatedArm's ArmState, of an arm of 7 coordinates \(this "
                                             r"one has 3\): .*its coordinates are state.x\[:7\], its rates "
                                             r"state.x\[7:14\]$") as err:
        rigid.set_state(saved)
    assert "state.x[:6]" not in str(err.value)


# --------------------------------------------------------------------------- Sweep, run_sweep

@pytest.mark.parametrize("fields, match", [
    (dict(grid=["arm.EI"]), r"sweep.grid = \['arm.EI'\] is invalid: must be a dict of variable -> list of values"),
    (dict(grid={"arm.EI": 1000.0}), r"sweep.grid: 'arm.EI' = 1000.0 is invalid: each variable takes a list"),
    (dict(zipped={"arm.EI": "1000"}), r"sweep.zipped: 'arm.EI' = '1000' is invalid"),
    (dict(points={"arm.EI": 1000.0}), r"sweep.points = \{'arm.EI': 1000.0\} is invalid: must be a list of dicts"),
    (dict(scenario=None, grid={"arm.EI": [1000.0]}), "sweep.scenario = None .* is invalid: must be a scenario name"),
])
def test_a_sweep_made_in_python_with_fields_of_the_wrong_form_says_which(fields, match):
    # (a list as the grid was a TypeError "'list' object is not a mapping", a number as a variable's values
    # "object of type 'float' has no len()", a dict as the points one problem per letter of its keys)
    from flexarm.sweep import Sweep, SweepError

    sweep = Sweep(**{"scenario": "fast", **fields})
    with pytest.raises(SweepError, match=match):
        sweep.resolve()


def test_a_sweep_grid_of_a_numpy_array_is_accepted():
    from flexarm.sweep import Sweep

    points = Sweep("fast", grid={"arm.EI": np.linspace(900.0, 1100.0, 3)}).expand()
    assert [p["arm.EI"] for p in points] == [900.0, 1000.0, 1100.0]


@pytest.mark.parametrize("spec", ["sweep.toml", {"scenario": "fast"}])
def test_run_sweep_given_a_path_or_a_dict_says_what_to_pass(tmp_path, spec):
    # (was AttributeError: 'str' object has no attribute 'resolve')
    with pytest.raises(TypeError, match=r"sweep must be a Sweep \(flexarm.load_sweep\(path\) reads a spec file"):
        flexarm.run_sweep(spec, tmp_path / "out")
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------- export_fmu (refused before any build)

def test_export_fmu_refuses_a_scenario_name_a_folder_and_unknown_kinds(parts, tmp_path):
    from flexarm.export.fmu import export_fmu

    config = parts[0]
    with pytest.raises(TypeError, match=r"export_fmu\(config, out\): config must be a RunConfig .*not str 'fast'"):
        export_fmu("fast", tmp_path / "arm.fmu")  # (was AttributeError: 'str' object has no attribute ...)
    with pytest.raises(TypeError, match="out must be the path of the FMU file to write, not NoneType"):
        export_fmu(config, None)
    # (a folder was an IsADirectoryError at the end, after the C compiler had run)
    with pytest.raises(ParameterError, match=rf"out '{tmp_path}' is an existing folder, not a file: .*fast.fmu"):
        export_fmu(config, tmp_path)
    for kinds in (("cs", "xx"), (), "cd", "both"):  # ("cs", "xx") dropped "xx" silently; "both" is the CLI's word
        with pytest.raises(ParameterError, match=r"kinds = .* is invalid: must name \"cs\", \"me\" or both, e.g. "
                                                 r"kinds=\(\"cs\", \"me\"\)"):
            export_fmu(config, tmp_path / "arm.fmu", kinds=kinds)
    # the keywords a Python caller typed, not the command line's --fmi / --kind / --out
    for version in (4, "2", True):
        with pytest.raises(ParameterError, match=r"^fmi_version = .* is out of range: must be 2 or 3$") as err:
            export_fmu(config, tmp_path / "arm.fmu", fmi_version=version)
        assert "--" not in str(err.value)
    for flag in ("yes", 1, None):  # ("yes": int()'s ValueError from inside the C sources' writer)
        with pytest.raises(ParameterError, match=rf"^with_controller = {re.escape(repr(flag))} is invalid: must be "
                                                 r"true or false$"):
            export_fmu(config, tmp_path / "arm.fmu", with_controller=flag)
    (tmp_path / "mine.fmu").write_text("a user's file")
    with pytest.raises(ParameterError, match=r"^out '.*mine.fmu' ") as err:
        export_fmu(config, tmp_path / "mine.fmu")
    assert "--out" not in str(err.value)
    (tmp_path / "mine.fmu").unlink()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kwargs, message", [
    (dict(jobs=0), "jobs = 0 is out of range: must be an integer >= 1 (worker processes)"),
    (dict(jobs=3, scheduler="local:2"), "jobs = 3 contradicts scheduler = 'local:2'; give one of them"),
    (dict(jobs=2, scheduler="tcp://127.0.0.1:9"), "jobs = 2 does not apply to scheduler = 'tcp://127.0.0.1:9': the "
                                                  "cluster's workers are those connected to its scheduler"),
    (dict(scheduler="local:0"), "scheduler = 'local:0' is invalid: local:N needs an integer N >= 1"),
    (dict(scheduler="local:"), "scheduler = 'local:' is invalid: local:N needs an integer N >= 1"),  # (N left out)
    # (forked until the process table was full: a 2-CPU machine at a load average of ~1500)
    (dict(jobs=100000), "jobs = 100000 is out of range: must be an integer from 1 to "),
    (dict(scheduler="local:100000"), "scheduler = 'local:100000' is out of range: must be an integer from 1 to "),
    (dict(scheduler="nowhere"), "scheduler = 'nowhere' is invalid: must be local, local:N or a scheduler address"),
])
def test_the_sweep_engines_options_are_named_as_the_keywords_a_caller_passed(tmp_path, kwargs, message):
    """run_sweep(jobs=0) said "jobs = 0" but run_sweep(jobs=3, scheduler="local:2") "--jobs 3 contradicts
    --scheduler local:2", options the caller never typed (the command line's wording: tests/test_cli_misuse.py)."""
    from flexarm.sweep import Sweep, check_engine_options

    with pytest.raises(ParameterError) as err:
        check_engine_options(**kwargs)
    assert str(err.value).startswith(message) and "--" not in str(err.value)
    with pytest.raises(ParameterError) as err:  # the same through the API a user calls, before any run
        flexarm.run_sweep(Sweep("fast", grid={"arm.EI": [1000.0]}), tmp_path / "sw", **kwargs)
    assert str(err.value).startswith(message)
    assert not (tmp_path / "sw" / "records.jsonl").exists()


# --------------------------------------------------------------------------- load_run

@pytest.fixture(scope="module")
def saved_run(parts, tmp_path_factory):
    folder = tmp_path_factory.mktemp("api_misuse") / "run"
    flexarm.run(parts[0]).save(folder)
    return folder


def test_load_run_of_a_run_whose_file_lost_a_column_says_which(saved_run, tmp_path):
    # (was a result without the column: an AttributeError or KeyError when a figure or a metric asked for it)
    import shutil

    folder = tmp_path / "run"
    shutil.copytree(saved_run, folder)
    lines = (folder / "timeseries.csv").read_text().splitlines()
    drop = lines[0].split(",").index("theta")
    (folder / "timeseries.csv").write_text("\n".join(",".join(x for k, x in enumerate(line.split(",")) if k != drop)
                                                     for line in lines) + "\n")
    with pytest.raises(ParameterError, match="timeseries.csv: the samples lack the column.s. theta that run.json "
                                             "lists"):
        flexarm.load_run(folder)
    # an emptied file, a header without rows, a row cut short: said in one message without NumPy's warnings
    # (an empty file printed "UserWarning: loadtxt: input contained no data" and the source line before the
    # message; a header alone loaded as a run of no samples)
    import warnings

    (folder / "run.json").write_text((saved_run / "run.json").read_text())
    for text, words in (("", "holds no samples"), (lines[0] + "\n", "holds no samples"),
                        ("\n".join(lines[:3]) + "\n" + lines[3][: len(lines[3]) // 2] + "\n", "row 3")):
        (folder / "timeseries.csv").write_text(text)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(ParameterError, match=rf"timeseries.csv: .*{words}"):
                flexarm.load_run(folder)
    for text, holds in (("[1, 2]", "a list"), ('{"files": 3}', "a files entry that is no table")):
        (folder / "run.json").write_text(text)  # (was "unreadable run record (AttributeError)")
        with pytest.raises(ParameterError, match=rf"run.json: not a run record `flexarm run` writes .*{holds}\)$"):
            flexarm.load_run(folder)
    (folder / "run.json").write_text("{}")  # (was reported as unreadable samples, KeyError)
    with pytest.raises(ParameterError, match=r"run.json: no 'columns' table \(each column's unit\)"):
        flexarm.load_run(folder)
    assert flexarm.load_run(saved_run).data["theta"].size > 1  # the file as written loads


def test_load_run_of_samples_whose_time_is_nan_or_goes_back_says_which_row(saved_run, tmp_path):
    """t = nan in a row of timeseries.csv (edited): flexarm view wrote a page of it and flexarm animate a video,
    without a word."""
    import shutil

    folder = tmp_path / "run"
    shutil.copytree(saved_run, folder)
    lines = (folder / "timeseries.csv").read_text().splitlines()
    for k, t in ((2, "nan"), (3, "-1.0")):  # (line k + 1 of the file: the header is line 1)
        edited = list(lines)
        edited[k] = t + edited[k][edited[k].index(","):]
        (folder / "timeseries.csv").write_text("\n".join(edited) + "\n")
        with pytest.raises(ParameterError, match=rf"timeseries.csv: the time t = {t} s of row {k} of the samples "
                                                 rf"\(line {k + 1}\) is not finite and non-decreasing"):
            flexarm.load_run(folder)


@pytest.mark.parametrize("directory", [None, 3])
def test_load_run_of_something_that_is_not_a_path_says_what_to_pass(directory):
    with pytest.raises(TypeError, match="directory must be the path of a run folder, not"):
        flexarm.load_run(directory)


# --------------------------------------------------------------------------- identify

def _identification_spec(data) -> dict:
    return {"name": "misuse", "parameters": {"arm.EI": {"bounds": [500.0, 2000.0]}},
            "experiment": [{"name": "move", "data": str(data), "scenario": "fast", "set": ["solver.t_end=0.1"],
                            "input": "efforts",
                            "efforts": {axis: {"column": axis} for axis in ("F_c", "T_c_theta", "T_c_phi")},
                            "channels": {"r": {"column": "r", "unit": "m", "noise": 1e-4}}}]}


@pytest.mark.parametrize("options, match", [
    (dict(jobs="2"), "fit.jobs = '2' is out of range: must be an integer >= 1"),  # was a TypeError str > int
    (dict(jobs=0), "fit.jobs = 0 is out of range"),                              # was taken as the default
    (dict(jacobian="paralel"), "fit.jacobian = 'paralel' is out of range: must be 'auto', 'serial' or"),  # same
])
def test_identify_checks_its_options_as_the_spec_checks_them(tmp_path, options, match):
    data = tmp_path / "move.csv"
    data.write_text("t,F_c,T_c_theta,T_c_phi,r\n" + "".join(f"{0.01 * k:.2f},0,0,0,1\n" for k in range(11)))
    with pytest.raises(ParameterError, match=match):
        flexarm.identify(_identification_spec(data), figures=False, **options)


@pytest.mark.parametrize("spec", [None, [{"name": "move"}]])
def test_identify_given_neither_a_path_nor_a_spec_says_what_to_pass(spec):
    with pytest.raises(TypeError, match=r"identify\(spec\): spec must be the path of a spec file \(TOML\), its "
                                        "parsed content"):
        flexarm.identify(spec)


# --------------------------------------------------------------------------- plan_motion (refused before CasADi)

def test_plan_motion_given_a_name_or_a_dict_says_what_to_pass(parts):
    from flexarm.trajectory import PlanRequest, plan_motion

    with pytest.raises(TypeError, match=r"plan_motion\(config, request\): config must be a RunConfig"):
        plan_motion("fast", PlanRequest(residual=1e-4))  # (was AttributeError: 'str' object has no attribute ...)
    for request in ({"residual": 1e-4}, {}, 1e-4):  # ({} was the default request, silently)
        with pytest.raises(TypeError, match=r"request must be a PlanRequest \(e.g. PlanRequest\(residual=1e-4\)\) "
                                            f"or None, not {type(request).__name__}"):
            plan_motion(parts[0], request)


LIMITS = {"F_c": 20, "T_c_theta": 15, "T_c_phi": 15}


@pytest.mark.parametrize("fields, message", [
    (dict(duration=-1.0), "duration = -1.0 is out of range: must be > 0 (duration of the move, s)"),
    (dict(residual=0.0), "residual = 0.0 is out of range: must be > 0"),
    (dict(degree=9), "degree = 9 is out of range: must be an integer >= 1 and <= 6"),
    (dict(intervals=2), "intervals = 2 is out of range: must be an integer >= 4"),
    (dict(goal={"r": "x"}), "goal['r'] = 'x' is invalid: must be a finite number"),
    (dict(limits={"F_c": -1.0}), "limits['F_c'] = -1.0 is out of range: must be > 0"),
    (dict(bounds={"theta": (0.6, -0.1)}), "bounds['theta'] = (0.6, -0.1) is out of range: must be (low, high) "
                                          "with low < high"),
    (dict(efforts="steps", objective="jerk", duration=1.0), "efforts = 'steps' is invalid with objective='jerk': "
                                                             "objective='jerk' makes the efforts continuous"),
    (dict(objective="effort"), "objective='effort' minimises over a move of given length: give duration (s)"),
])
def test_a_plan_request_names_its_fields_as_the_keywords_a_caller_passed(fields, message):
    """PlanRequest(duration=-1) said "--duration = -1.0", an option of flexarm plan the caller never typed (the
    command's wording: tests/test_cli_misuse.py)."""
    from flexarm.trajectory import PlanRequest

    with pytest.raises(ParameterError) as err:
        PlanRequest(**fields)
    assert str(err.value).startswith(message) and "--" not in str(err.value), str(err.value)


@pytest.mark.parametrize("fields, message", [
    (dict(goal={"q": 1.0}), "goal['q']: no such coordinate to move (the goals are of r, theta, phi)"),
    (dict(goal={"r": 9.0}, limits=LIMITS), "goal['r'] = 9 is unreachable: the goal lies outside the stroke of r"),
    (dict(bounds={"q": (0.0, 1.0)}, limits=LIMITS), "bounds['q']: no such coordinate (bounds apply to r, theta, phi)"),
    (dict(bounds={"r": (5.0, 6.0)}, limits=LIMITS), "bounds['r'] = (5.0, 6.0) leaves nothing of the stroke"),
    (dict(velocity_limits={"q": 1.0}, limits=LIMITS), "velocity_limits['q']: no such coordinate (of r, theta, phi)"),
    (dict(limits={"X": 1.0}), "limits['X']: no such input (the planned inputs are F_c, T_c_theta, T_c_phi)"),
    (dict(), "limits.F_c = inf: the planner needs a finite limit on every effort it plans (the time-optimal move "
             "with an unlimited F_c takes no time); give limits={'F_c': VALUE} or the configuration's limits.F_c"),
    (dict(duration=0.1, limits=LIMITS), "duration = 0.1 s is infeasible: with F_c within ±20"),
    (dict(residual=1e-4, limits=LIMITS), "residual needs a flexible model with a tip (modes.n >= 1)"),
])
def test_plan_motion_names_the_request_as_the_keywords_a_caller_passed(fields, message):
    """plan_motion said "--to r = 9 is unreachable", "--duration 0.1 s is infeasible ... give a longer --duration"
    to a Python caller; refused before any solving (the rigid arm's planning model, cached after the first)."""
    pytest.importorskip("casadi")
    from flexarm.trajectory import PlanRequest, plan_motion

    with pytest.raises(ParameterError) as err:
        plan_motion(flexarm.load_scenario("rigid"), PlanRequest(**fields))
    assert str(err.value).startswith(message) and "--" not in str(err.value), str(err.value)


@pytest.mark.parametrize("fields, message", [
    (dict(parameters={"servo.omega_phi": (50.0, 10.0)}), "parameters['servo.omega_phi'] = (50.0, 10.0) is out of "
                                                         "range: must be (low, high), finite, low < high"),
    (dict(parameters={}), "parameters is empty: give at least one {key: (low, high)}"),
    # ("10:50": ValueError "too many values to unpack"; a list of pairs: AttributeError, no .items())
    (dict(parameters={"servo.omega_phi": "10:50"}), "parameters['servo.omega_phi'] = '10:50' is invalid: must be "
                                                    "(low, high), two finite numbers, low < high"),
    (dict(parameters={"servo.omega_phi": (10, 20, 50)}), "parameters['servo.omega_phi'] = (10, 20, 50) is invalid"),
    (dict(parameters=[("servo.omega_phi", (10, 50))]), "parameters = [('servo.omega_phi', (10, 50))] is invalid: "
                                                       "must be a dict {key: (low, high)}"),
    (dict(constraints={"peak_F_c": -1.0}), "constraints['peak_F_c'] = -1.0 is out of range: must be > 0"),
    (dict(robust="best"), "robust = 'best' is out of range: must be 'worst' or 'mean'"),
    (dict(objective="tip"), "objective = 'tip' is out of range: must be one of tip_settling_time_band"),
])
def test_a_tune_problem_names_its_fields_as_the_keywords_a_caller_passed(fields, message):
    """TuneProblem said "--tune servo.omega_phi=50:10", "--limit", "--robust": flexarm tune's options."""
    from flexarm.optimize import TuneProblem

    with pytest.raises(ParameterError) as err:
        TuneProblem("fast", **{"parameters": {"servo.omega_phi": (10.0, 50.0)}, **fields})
    assert str(err.value).startswith(message) and "--" not in str(err.value), str(err.value)


@pytest.mark.parametrize("method, budget, message", [
    ("nelder", 40, "method = 'nelder' is out of range: must be 'differential-evolution' or 'nelder-mead'"),
    ("nelder-mead", 3, "budget = 3 is out of range: must be an integer >= 4 and <= 1000000 (candidates evaluated at most)"),
    ("differential-evolution", 4, "budget = 4 is out of range: must be an integer >= 5 and <= 1000000 (candidates "
                                  "evaluated at most; differential evolution's: 5 at least, SciPy's smallest "
                                  "population, or use method='nelder-mead')"),
    ("differential-evolution", 0, "budget = 0 is out of range: must be an integer >= 5 and <= 1000000 (candidates "
                                  "evaluated at most; differential evolution's: 5 at least, SciPy's smallest "
                                  "population, or use method='nelder-mead')"),
])
def test_tune_names_its_method_and_budget_as_keywords_before_any_run(tmp_path, method, budget, message):
    from flexarm.optimize import TuneProblem, tune

    problem = TuneProblem("fast", parameters={"servo.omega_phi": (10.0, 50.0)})
    with pytest.raises(ParameterError) as err:
        tune(problem, tmp_path / "t", method=method, budget=budget)
    assert str(err.value) == message
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("options, message", [
    (dict(fps=0), "fps = 0 is out of range: must be an integer from 1 to 120 (frames/s)"),
    (dict(speed=-1.0), "speed = -1.0 is out of range: must be a number > 0"),
    (dict(scale="big"), "scale = 'big' is invalid: must be 'auto' or a number > 0"),
    (dict(out="arm.avi"), "out = 'arm.avi' is invalid: the file must end in .mp4"),
])
def test_animate_names_its_keywords(tmp_path, options, message):
    """animate(run, fps=0) said "--fps 0", an option of flexarm animate (checked before the run is read)."""
    from flexarm.viz.animate import animate

    with pytest.raises(ParameterError) as err:
        animate(tmp_path / "no-run", **options)
    assert str(err.value).startswith(message), str(err.value)


def test_reproduce_and_the_dask_engine_name_their_keywords(tmp_path):
    """reproduce(t_end=-1) said "--t-end = -1.0", DaskEngine(connect_timeout=0) "--connect-timeout = 0.0"."""
    from flexarm.reporting.reproduce import reproduce
    from flexarm.sweep.dask_engine import DaskEngine

    with pytest.raises(ParameterError, match=r"^t_end = -1.0 is out of range: must be >= 0.002 and <= 1999.998 \(the shortened horizon"):
        reproduce(tmp_path, t_end=-1.0)
    with pytest.raises(ParameterError, match=r"^only = \['nope'\]: not a scenario of the study \(its scenarios: "):
        reproduce(tmp_path, only=["nope"])
    with pytest.raises(ParameterError, match=r"^connect_timeout = 0.0 is out of range: must be > 0"):
        DaskEngine(connect_timeout=0.0)
    assert list(tmp_path.iterdir()) == []


def test_a_progress_that_is_not_callable_is_refused_at_the_call(parts):
    # (progress=True, as run_sweep's progress is a bool, was "TypeError: 'bool' object is not callable" from inside
    # the integration, after the kernel had been prepared)
    config, plant, controller, q0, qd0 = parts
    with pytest.raises(TypeError, match=r"run\(config, controller, progress\): progress must be None or a callable "
                                        r"progress\(t, t_end\) \(s\), not bool True"):
        flexarm.run(config, progress=True)
    with pytest.raises(TypeError, match="progress must be None or a callable"):
        flexarm.simulate(plant, controller, q0, qd0, t_end=0.01, output_step=0.01, progress=1)


@pytest.mark.parametrize("path", [None, {"scenario": "fast"}])
def test_load_sweep_of_something_that_is_not_a_path_says_what_to_pass(path):
    with pytest.raises(TypeError, match=r"load_sweep\(path\): path must be a sweep spec file \(TOML\) or a sweep's "
                                        "results folder"):
        flexarm.load_sweep(path)


# --------------------------------------------------------------------------- run_compare (refused before any run)

def test_run_compare_takes_a_list_of_labels_and_perturbations_as_the_command_line_writes_them(tmp_path):
    """The labels and KEY=v1,v2 texts are the command line's, the messages name run_compare's keywords
    (controllers, perturb: they said --controllers and --perturb, options its caller never typed, also for a
    dict of perturbations); flexarm compare keeps its options (test_cli_misuse)."""
    from flexarm.compare import run_compare

    out = tmp_path / "compare"
    # (a list of labels was AttributeError: 'str' object has no attribute 'planned')
    with pytest.raises(ParameterError, match="^controllers: 'pidd' names no controller; registered: servo"):
        run_compare("fast", controllers=["lqr", "pidd"], out=out)
    with pytest.raises(ParameterError, match=r"^controllers = \['lqr', 3\] is invalid: must be labels"):
        run_compare("fast", controllers=["lqr", 3], out=out)
    with pytest.raises(ParameterError, match="^controllers: 'lqr' is given twice"):
        run_compare("fast", controllers="lqr,lqr", out=out)
    with pytest.raises(ParameterError, match="^controllers = ' , ' is empty: give e.g. "):
        run_compare("fast", controllers=" , ", out=out)
    # the labels accepted, the perturbation given as --perturb's text is parsed (was a ValueError "not enough
    # values to unpack"), and refused by what it says
    with pytest.raises(ParameterError, match=r"^perturb\['arm.EII'\]: unknown parameter"):
        run_compare("fast", controllers=["lqr", "servo"], perturb="arm.EII=900,1300", out=out)
    with pytest.raises(ParameterError, match=r"^perturb\['arm.EI'\]: 'x' is not a number"):
        run_compare("fast", controllers=["servo"], perturb=["arm.mp=0,0.2", "arm.EI=900,x"], out=out)
    with pytest.raises(ParameterError, match=r"^perturb = 'arm.EI' is invalid: give KEY=v1,v2,..."):
        run_compare("fast", controllers=["servo"], perturb="arm.EI", out=out)
    with pytest.raises(ParameterError, match=r"^perturb\['arm.EII'\]: unknown parameter"):
        run_compare("fast", controllers="servo", perturb={"arm.EII": [900.0]}, out=out)
    assert not out.exists()


def test_a_refused_advance_leaves_the_held_inputs_as_they_were(parts):
    """advance_to held the new inputs before checking the time, so a refused call (a time already passed) left
    them held: the next step's state differed from an arm that never made the mistake."""
    a = flexarm.SimulatedArm(parts[0], inputs="efforts")
    b = flexarm.SimulatedArm(parts[0], inputs="efforts")
    for arm in (a, b):
        arm.step([10.0, 1.0, 1.0], 0.01)
    with pytest.raises(ParameterError, match="t = 0.005 is out of range: must be finite, >= the time reached 0.01 s"):
        a.advance_to(0.005, [-50.0, 0.0, 0.0])
    assert np.array_equal(a.get_state().x, b.get_state().x)
    for arm in (a, b):
        arm.step([10.0, 1.0, 1.0], 0.01)
    assert np.array_equal(a.get_state().x, b.get_state().x) and a.t == b.t == pytest.approx(0.02)


def test_advance_to_a_time_that_is_not_a_number_is_refused(parts):
    # (a str was TypeError: '<=' not supported between instances of 'float' and 'str')
    arm = flexarm.SimulatedArm(parts[0], inputs="none")
    for t in ("0.01", [0.01, 0.02]):
        with pytest.raises(ParameterError, match="t = .* is out of range: must be finite, >= the time reached 0 s"):
            arm.advance_to(t)
    assert arm.t == 0.0


# --------------------------------------------------------------------------- load_scenario

def test_overrides_given_as_a_dict_say_how_to_write_them():
    # (a dict was iterated over its keys: "override 'arm.g' is not of the form key=value (e.g. arm.g=0)")
    with pytest.raises(ParameterError, match=r"overrides = \{'arm.g': 0\} is invalid: must be a list of 'key=value' "
                                             r"strings, e.g. \['arm.g=0'\] \(of a dict: \[f'\{k\}=\{v\}' for k, v in "):
        flexarm.load_scenario("fast", {"arm.g": 0})
    overrides = {"arm.g": 0, "controller.type": "lqr"}
    config = flexarm.load_scenario("fast", [f"{k}={v}" for k, v in overrides.items()])  # what the message says
    assert config.arm.g == 0.0 and config.controller.type == "lqr"
    from flexarm.sweep import Sweep, SweepError

    with pytest.raises(SweepError, match=r"overrides = \{'arm.g': 0\} is invalid"):
        Sweep("fast", grid={"arm.EI": [1000.0]}, overrides={"arm.g": 0}).resolve()


def test_a_start_given_as_separate_q_and_qd_says_how_to_join_them(parts):
    config, plant, controller, q0, qd0 = parts
    arm = flexarm.SimulatedArm(config)
    for state in ((q0, qd0), flexarm.holding_state(plant, controller, (1.0, 0.0, 0.0)), np.vstack([q0, qd0])):
        with pytest.raises(ParameterError, match=r"must be an ArmState or \(q, q̇\) as 14 finite numbers .*; of "
                                                 r"separate q and q̇: np.concatenate\(\[q, qd\]\)"):
            arm.reset(state=state)
    assert arm.reset(state=np.concatenate([q0, qd0])).t == 0.0
    with pytest.raises(ParameterError, match=r"as 14 finite numbers \(m, rad; m/s, rad/s\)$"):
        arm.reset(state=[1.0] * 5)


def test_result_table_names_an_unknown_column_and_a_bad_every(saved_run):
    result = flexarm.load_run(saved_run)
    with pytest.raises(ParameterError, match="columns 'thetaa' are not in the result: must be among t, r, theta"):
        result.table(columns=["thetaa"])  # (was KeyError: 'thetaa')
    lines = result.table(columns="theta").splitlines()  # one column by its name (its letters were the columns)
    for bad in (3, [], {"theta": 1}):  # (3 was "'int' object is not iterable", [] the default columns)
        with pytest.raises(ParameterError, match=r"^columns = .* is invalid: must be a column name, a list of them, "
                                                 r"or None \(t and the coordinates\)$"):
            result.table(columns=bad)
    assert lines[0].split() == ["theta", "[rad]"] and len(lines) == result.t.size + 1
    for every, match in ((0, "every = 0 is out of range"), (-1, "every = -1 is out of range"),  # -1: no rows
                         ("2", "every = '2' is invalid: must be an integer >= 1")):
        with pytest.raises(ParameterError, match=match):
            result.table(every=every)


def test_save_and_run_sweep_without_a_folder_name_the_argument(saved_run):
    from flexarm.sweep import Sweep

    with pytest.raises(TypeError, match=r"save\(directory\): directory must be the path of the run folder to "
                                        "write, not NoneType"):
        flexarm.load_run(saved_run).save(None)
    for empty in ("", " "):  # ("" was Path("."): timeseries.csv and run.json written into the working folder)
        with pytest.raises(ParameterError, match=r"^directory = '\s*' is empty: must name the run folder to write "
                                                 r"\(e.g. 'out'; '.' for the working folder\)"):
            flexarm.load_run(saved_run).save(empty)
    with pytest.raises(TypeError, match=r"run_sweep\(sweep, directory\): directory must be the path of the "
                                        "results folder, not NoneType"):
        flexarm.run_sweep(Sweep("fast", grid={"arm.EI": [1000.0]}), None)


# --------------------------------------------------------------------------- the Gymnasium environments

def test_a_randomised_range_out_of_order_or_not_numbers_says_low_le_high():
    gym = pytest.importorskip("gymnasium")
    import flexarm.envs  # noqa: F401  (registers the environments)

    env = gym.make("flexarm/Reach-v0", config="fast", dt=1e-3)
    for payload in ((0.2, 0.0), ("a", 0.2)):  # ("a", 0.2) was a ValueError of float()'s
        with pytest.raises(ParameterError, match=r"payload = .* is invalid: must be a value or \(low, high\) of "
                                                 "finite numbers, low <= high"):
            env.reset(seed=0, options={"payload": payload})
    env.close()


def test_a_runconfig_section_given_as_a_table_says_how_to_make_one():
    # (was "arm = {...} is invalid: must be a ArmParameters", no hint)
    from flexarm.parameters import ArmParameters, RunConfig, config_from_dict

    with pytest.raises(ParameterError, match=r"arm = \{'EI': 500.0\} is invalid: must be an ArmParameters "
                                             r"\(flexarm.parameters.ArmParameters\(\*\*table\); or "
                                             r"config_from_dict\(\{'arm': table\}\)"):
        RunConfig(arm={"EI": 500.0})
    # both ways the message proposes make the configuration
    assert RunConfig(arm=ArmParameters(EI=500.0)).arm.EI == config_from_dict({"arm": {"EI": 500.0}}).arm.EI == 500.0


def test_overrides_given_as_one_text_or_a_dict_are_refused_by_apply_overrides(tmp_path):
    """apply_overrides(config, "arm.EI=900") read the text letter by letter ("override 'a' is not of the form
    key=value"); load_scenario and the environments refused it, with the same message now from one place."""
    from flexarm.parameters import apply_overrides

    config = flexarm.load_scenario("fast")
    for bad, hint in (("arm.EI=900", "'arm.EI=900'"), ({"arm.EI": 900}, "of a dict")):
        with pytest.raises(ParameterError, match="^overrides = .* is invalid: must be a list of 'key=value'") as err:
            apply_overrides(config, bad)
        assert hint in str(err.value)
    assert apply_overrides(config, ["arm.EI=900"]).arm.EI == 900.0


def test_plan_and_verify_with_no_controller_is_refused_before_planning(tmp_path):
    """plan_and_verify(controllers=()) planned, wrote the plan, then failed with an IndexError (checks[0])."""
    from flexarm.optimize.verify import plan_and_verify

    with pytest.raises(ParameterError, match=r"^controllers = \(\) is empty: give at least one controller"):
        plan_and_verify(flexarm.load_scenario("fast"), None, tmp_path / "plan", controllers=())
    assert not (tmp_path / "plan").exists()


@pytest.mark.parametrize("kwargs, match", [
    # ("abc" was a ValueError of float()'s)
    (dict(horizon="abc"), r"^horizon = 'abc' is invalid: must be a finite number > 0 \(episode length, s\)"),
    (dict(horizon=[1.0]), r"^horizon = \[1.0\] is invalid"),                      # was a TypeError of float()'s
    (dict(horizon="1"), r"^horizon = '1' is invalid"),                            # was taken as 1 s (dt="1" refused)
    (dict(residual_fraction="0.5"), r"^residual_fraction = '0.5' is invalid: must be a finite number > 0"),
    (dict(residual_fraction=None), r"^residual_fraction = None is invalid"),      # was a TypeError of '>'
    (dict(observe_goal="no"), r"^observe_goal = 'no' is invalid: must be true or false"),  # was taken as true
    (dict(effort_limits="abc"), r"^effort_limits = 'abc' is invalid: must be 3 finite values > 0"),  # a ValueError
    (dict(effort_limits={"F_c": 100.0}), r"^effort_limits = \{'F_c': 100.0\} is invalid"),  # was a TypeError
    (dict(channels={"r": 1.0}), r"^channels = \{'r': 1.0\} is invalid: must be a list of channel names"),  # its keys
    (dict(channels=3), r"^channels = 3 is invalid: must be a list of channel names"),  # was a TypeError
])
def test_an_environment_keyword_of_the_wrong_kind_is_refused_before_any_arm_is_built(kwargs, match):
    pytest.importorskip("gymnasium")
    from flexarm.envs.arm_env import ReachEnv

    with pytest.raises(ParameterError, match=match):
        ReachEnv("fast", **kwargs)


def test_an_environment_task_given_by_name_says_what_to_pass():
    # (task="reach" was AttributeError: 'str' object has no attribute 'action')
    pytest.importorskip("gymnasium")
    from flexarm.envs.arm_env import ArmEnv

    with pytest.raises(TypeError, match=r"^task must be a Task \(flexarm.envs.tasks.REACH or SETTLE, or your own\), "
                                        "not str 'reach'"):
        ArmEnv("fast", task="reach")


def test_a_randomised_payload_or_ei_range_leaving_the_parameters_range_is_refused_whatever_the_draw():
    """payload=(-1, 1) was refused only for the seeds that drew a negative mass (as "arm.mp = -0.48"), run for the
    others; "0.1" was taken as 0.1 kg and True as 1 kg. Both ends are checked against arm.mp's and arm.EI's range."""
    gym = pytest.importorskip("gymnasium")
    import flexarm.envs  # noqa: F401  (registers the environments)

    env = gym.make("flexarm/Reach-v0", config="fast", dt=1e-3)
    for options, match in (({"payload": (-1.0, 1.0)}, r"^payload low = -1.0 is out of range: must be >= 0 \(arm.mp: "
                                                      r"payload point mass at the tip of beam 2, kg\)"),
                           ({"EI": (1.0, -1.0e3)}, "^EI = .* is invalid: must be a value or \\(low, high\\)"),
                           ({"EI": (-1.0e3, 1.0e3)}, r"^EI low = -1000.0 is out of range: must be > 0 \(arm.EI"),
                           ({"payload": "0.1"}, r"^payload = '0.1' is invalid: must be a value or \(low, high\)"),
                           ({"payload": True}, r"^payload = True is invalid")):
        for seed in (0, 1):  # (both drew a positive mass from (-1, 1): 0.27 and 0.024 kg, and ran)
            with pytest.raises(ParameterError, match=match):
                env.reset(seed=seed, options=options)
    env.close()


def test_the_vector_environments_seeds_are_checked_as_integers_at_least_zero():
    # (seed=1.5 was "TypeError: 'float' object is not iterable", seed=-1 Gymnasium's seeding error)
    pytest.importorskip("gymnasium")
    from flexarm.envs.vector import ReachVectorEnv

    envs = ReachVectorEnv(num_envs=2, config="fast")
    for seed, match in ((1.5, r"^seed = 1.5 is invalid: must be None, an integer >= 0 \(arm i gets seed \+ i\) or a "
                              r"list of 2 \(one per arm\)"), (True, "^seed = True is invalid"),
                        (-1, "^seed = -1 is invalid: must be an integer >= 0"), ([3, -1], "^seed = -1 is invalid")):
        with pytest.raises(ParameterError, match=match):
            envs.reset(seed=seed)
    envs.close()


def test_a_fixed_step_given_as_a_numpy_number_is_taken_as_horizon_and_dt_are(parts):
    # (np.float32(1e-3) was refused as "fixed_step = 0.0010000000474974513 is out of range: must be > 0 s")
    config = parts[0]
    arm = flexarm.SimulatedArm(config, fixed_step=np.float32(1e-3), horizon=np.float32(0.1))
    assert arm.fixed_step == pytest.approx(1e-3, rel=1e-7) and type(arm.fixed_step) is float
    for bad in (np.bool_(True), "1e-3", np.float64(np.nan)):
        with pytest.raises(ParameterError, match="^fixed_step = .* is out of range: must be > 0 s and finite, or None"):
            flexarm.SimulatedArm(config, fixed_step=bad)


def test_a_saved_states_x_is_read_only_as_set_state_ignores_it(parts):
    # (state.x[0] = 1.5 was allowed and set_state then restored the saved r = 1 m, silently; the message proposes
    # the way to start from changed coordinates)
    arm = flexarm.SimulatedArm(parts[0], inputs="efforts")
    state = arm.get_state()
    with pytest.raises(ValueError, match="read-only"):
        state.x[0] = 1.5
    x = state.x[:2 * arm.dof].copy()
    x[0] = 1.5
    arm.reset(state=x)
    assert arm.observe().q[0] == 1.5
    arm.set_state(state)
    assert arm.observe().q[0] == state.x[0] == parts[3][0]


def test_a_result_column_misspelt_or_asked_for_as_a_list_says_what_to_write(saved_run):
    result = flexarm.load_run(saved_run)
    with pytest.raises(KeyError, match=r"no column 'tipx'; did you mean 'tip_x'\?; columns are: t, r, theta"):
        result["tipx"]
    with pytest.raises(KeyError, match=r"no column 0; columns are: t, r"):  # (no hint for what is not a name)
        result[0]
    # (was "TypeError: unhashable type: 'list'", from the dict of columns)
    with pytest.raises(TypeError, match=r"^result\[name\] takes one column name \(a str\), not list \['r', 'theta'\]; "
                                        r"several columns: \[result\[c\] for c in names\], or result.table"):
        result[["r", "theta"]]
    assert [result[c].size for c in ("r", "theta")] == [result.t.size] * 2  # what the message proposes


def test_a_stepped_results_goal_is_checked_as_three_finite_numbers_within_reach(parts):
    # (goal="x" or (1, 0) was a ValueError of NumPy's from the tip columns, (nan, 0, 0) a result of NaN tip errors)
    arm = flexarm.SimulatedArm(parts[0], inputs="efforts")
    arm.reset(record=True)
    arm.step([0.0, 0.0, 0.0], 0.002)
    for goal, match in (("x", r"^goal = 'x' is invalid: must be 3 finite numbers \(r m, θ rad, φ rad\)"),
                        ((1.0, 0.0), r"^goal of shape \(2,\) is invalid: must be shape \(3,\)"),
                        ((np.nan, 0.0, 0.0), r"^goal = \[nan, 0.0, 0.0\] is invalid"),
                        ((9.0, 0.0, 0.0), r"^goal\[0\] \(r\) = 9.0 is out of range: must be > solver\.r_min = 0\.131529 m \('auto': 10·sqrt\(arm\.A2\)\) and <= arm\.L2 = 2 m")):
        with pytest.raises(ParameterError, match=match):
            arm.result(goal=goal)
    given = arm.result(goal=list(arm.config_reference())).metadata["tip_goal"]  # a list, as the default's tuple
    assert given == arm.result().metadata["tip_goal"]
    assert arm.result(goal=[1, 0, 0]).metadata["tip_goal"] == pytest.approx([parts[1].arm.L1 + 1.0, 0.0, 0.0])


def test_an_observations_sensor_of_an_unknown_name_names_the_closest_channel(parts):
    # (was "ValueError: tuple.index(x): x not in tuple")
    observation = flexarm.SimulatedArm(parts[0], inputs="efforts").observe()
    with pytest.raises(ParameterError, match=r"^sensor\(name\): name = 'strain_v' is not a channel of this "
                                             r"observation; did you mean 'strain_V'\? \(its channels: r, theta, phi"):
        observation.sensor("strain_v")
    with pytest.raises(ParameterError, match=r"^sensor\(name\): name = 3 is not a channel"):
        observation.sensor(3)
    assert observation.sensor("strain_V") == observation.sensors[observation.channels.index("strain_V")]


@pytest.mark.parametrize("config, match", [
    ("rigid", r"^channels \['strain_V', 'strain_W', 'strain_V_dot', 'strain_W_dot'\] \(the default channels, "
              r"flexarm.envs.arm_env.CHANNELS: give channels=\[...\] of this arm's\) are not sensors of this arm"),
    ("base-physical", r"^the goal's r \(the configuration's reference.r; give goal=\(r, θ, φ\)\) = 2.0 is out of "
                      r"range: must lie within axes.r.stroke = \[0.2, 1.9\] m"),
])
def test_an_environment_refusing_a_default_says_it_is_the_default(config, match):
    # (both named channels and goal[0] as if the caller had given them: "channels [...] are not sensors of this
    # arm", "goal[0] (r) = 2.0 is out of range")
    pytest.importorskip("gymnasium")
    from flexarm.envs.arm_env import ReachEnv

    with pytest.raises(ParameterError, match=match):
        ReachEnv(config)
    with pytest.raises(ParameterError, match=r"^channels \['q'\] are not sensors"):
        ReachEnv("rigid", channels=["r", "q"])


def test_an_episode_from_a_state_the_arm_stops_at_at_once_is_refused_at_reset():
    # (theta_dot = 1e300 returned an observation of inf, the arm already "failed"; q11 = 10 m a tip deflection of
    # ten times r, "diverged" at t = 0, an observation and the episode over at the first step)
    pytest.importorskip("gymnasium")
    from flexarm.envs.arm_env import ReachEnv

    env = ReachEnv("fast", horizon=0.01)
    for initial, match in (({"theta_dot": 1e300}, r"^initial = \{'theta_dot': 1e\+300\}: the arm stops at t = 0 "
                                                  r"\(failed: non finite state"),
                           ({"q11": 10.0}, r"^initial = \{'q11': 10.0\}: the arm stops at t = 0 \(diverged: ")):
        with pytest.raises(ParameterError, match=match):
            env.reset(seed=0, options={"initial": initial})
    obs, _ = env.reset(seed=0, options={"initial": {"q11": 1e-3}})  # a deflection it runs from
    assert np.all(np.isfinite(obs)) and env.arm.running


def test_a_step_too_short_to_move_the_time_is_refused_from_the_start(parts):
    # (dt = 1e-12 from t = 0 was taken, counted as a step and recorded, and left t = 0: the integration takes a
    # target within 1e-12 s as reached)
    arm = flexarm.SimulatedArm(parts[0], inputs="efforts")
    arm.reset(record=True)
    with pytest.raises(ParameterError, match=r"^dt = 1e-12 is out of range: must be > 0 s and finite, >= 2.2e-12 s "
                                             r"\(a step within 1e-12 s of its end does not move t\)"):
        arm.step([0.0, 0.0, 0.0], 1e-12)
    assert arm.steps == 0
    arm.step([0.0, 0.0, 0.0], 3e-12)
    assert arm.t == 3e-12 and arm.steps == 1


def test_save_names_its_formats_keyword_and_writes_each_format_once(saved_run, tmp_path):
    # (None or 3 was "TypeError: 'NoneType' object is not iterable"; 'xml' was named "format = ('xml',)", the
    # command line's --format; ("csv", "csv") listed timeseries.csv twice in run.json)
    result = flexarm.load_run(saved_run)
    for bad in (None, 3, "xml", [], ["csv", "CSV"]):
        with pytest.raises(ParameterError, match=r"^formats = .* is invalid: must be 'csv', 'netcdf' or a list of "
                                                 r"them \(the sample files to write\)$"):
            result.save(tmp_path / "out", formats=bad)
    assert not (tmp_path / "out").exists()
    paths = result.save(tmp_path / "out", formats=("csv", "csv"))
    assert [p.name for p in paths["data"]] == ["timeseries.csv"]
    assert flexarm.load_run(tmp_path / "out").metadata["files"]["data"] == ["timeseries.csv"]


def test_a_scenario_name_or_a_dict_as_the_configuration_to_merge_over_says_what_to_pass(tmp_path):
    # (each was "AttributeError: 'str' object has no attribute 'name'")
    from flexarm.parameters import apply_overrides, config_from_dict, load_config

    toml = tmp_path / "arm.toml"
    toml.write_text("[arm]\nEI = 900.0\n")
    overriding = r"apply_overrides\(config, overrides\): config"
    for call, what in ((lambda: apply_overrides("fast", ["arm.EI=900"]), overriding),
                       (lambda: apply_overrides({"arm": {}}, []), overriding),
                       (lambda: config_from_dict({"arm": {}}, base="fast"), r"config_from_dict\(data, base\): base"),
                       (lambda: load_config(toml, base="fast"), r"config_from_dict\(data, base\): base")):
        with pytest.raises(TypeError, match=rf"^{what} must be a RunConfig \(flexarm.load_scenario\(name\) makes "
                                            r"one\), not (str 'fast'|dict \{'arm': \{\}\})$"):
            call()
    assert load_config(toml, base=flexarm.load_scenario("fast")).arm.EI == 900.0
