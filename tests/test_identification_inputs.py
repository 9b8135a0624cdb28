"""Bad input to ``flexarm identify`` ends with exit status 2 and one line naming what is wrong, before any run.

Missing or unmapped columns, time that does not increase, NaN or infinity in the data, a unit flexarm does not
know, a parameter that is not numeric or outside its range, bounds that exclude the start, and an output folder
holding a file of the user's under a name identify writes.
"""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.cli import main

CSV_HEADER = "t,enc_theta,gauge,F_c,T_c_theta,T_c_phi"


def _csv(rows: int = 100, edit=None) -> str:
    t = np.arange(rows) * 0.01
    lines = [CSV_HEADER] + [f"{float(tk)!r},{0.001 * k!r},{1e-6 * float(np.sin(k))!r},0.0,0.0,0.0"
                            for k, tk in enumerate(t)]  # lines[k] is row k + 1 of the file
    if edit:
        edit(lines)
    return "\n".join(lines) + "\n"


GOOD_PARAMETERS = '"arm.EI" = { bounds = [500.0, 2000.0] }'
GOOD_CHANNELS = ('theta = { column = "enc_theta", unit = "rad", noise = 1e-5 }\n'
                 'strain_V = { column = "gauge", unit = "1", noise = 1e-6 }')
GOOD_EFFORTS = ('efforts = { F_c = { column = "F_c", unit = "N" }, T_c_theta = { column = "T_c_theta", unit = "N*m" }, '
                'T_c_phi = { column = "T_c_phi", unit = "N*m" } }')


def _spec(parameters=GOOD_PARAMETERS, channels=GOOD_CHANNELS, efforts=GOOD_EFFORTS, extra="") -> str:
    return f"""
name = "bad"
[parameters]
{parameters}
[[experiment]]
name = "move"
data = "data.csv"
scenario = "base"
{efforts}
{extra}
[experiment.channels]
{channels}
"""


def _with_r_in_mm(lines):
    """An encoder column of r logged in mm (1 m = 1000.0), the user's spec saying m."""
    lines[0] += ",enc_r"
    for k in range(1, len(lines)):
        lines[k] += ",1000.0"


def _t_in_ms(lines):
    """The time column logged in ms."""
    for k in range(1, len(lines)):
        t, rest = lines[k].split(",", 1)
        lines[k] = f"{1e3 * float(t)!r},{rest}"


CASES = {
    "an encoder in mm declared m: the start from the data is out of range": (
        _spec(channels='r = { column = "enc_r", unit = "m", noise = 1e-6 }'), _csv(edit=_with_r_in_mm),
        "initial.r = 1000.0 is out of range: must be > solver.r_min = 0.131529 m ('auto': 10·sqrt(arm.A2)) and <= arm.L2 = 2 m, since a run started at or below solver.r_min stops at once (initial radial extension r, m); the start "
        "is the first encoder samples (r from column 'enc_r' in 'm', --initial data): check the columns' units, or "
        "start at the scenario's initial state (--initial scenario)"),
    "missing column": (_spec(channels='theta = { column = "enc_x", unit = "rad", noise = 1e-5 }'), _csv(),
                       "column 'enc_x' is not in data.csv (columns: 't', 'enc_theta'"),
    "unmapped channel": (_spec(channels='gyro = { column = "enc_theta", unit = "rad" }'), _csv(),
                         "'gyro' is no channel flexarm can compare"),
    "no efforts to replay": (_spec(efforts=""), _csv(), "map at least one of F_c, T_c_theta, T_c_phi under efforts"),
    "an effort that is no input": (_spec(efforts='efforts = { F_x = "F_c" }'), _csv(), "'F_x' is no input of the arm"),
    "time not increasing": (_spec(), _csv(edit=lambda ls: ls.__setitem__(4, ls[3])),
                            "time column 't' does not increase at row 5"),
    "NaN": (_spec(), _csv(edit=lambda ls: ls.__setitem__(5, "0.04,nan,0.0,0.0,0.0,0.0")),
            "column 'enc_theta' has NaN at row 6"),
    "infinity": (_spec(), _csv(edit=lambda ls: ls.__setitem__(6, "0.05,0.0,inf,0.0,0.0,0.0")),
                 "column 'gauge' has an infinite value at row 7"),
    "not a number": (_spec(), _csv(edit=lambda ls: ls.__setitem__(7, "0.06,abc,0.0,0.0,0.0,0.0")),
                     "row 8, column 'enc_theta': 'abc' is not a number"),
    "unknown unit": (_spec(channels='theta = { column = "enc_theta", unit = "furlong", noise = 1e-5 }'), _csv(),
                     "unit 'furlong' is not a unit of angle"),
    "a unit of another quantity": (_spec(channels='theta = { column = "enc_theta", unit = "mm", noise = 1e-5 }'),
                                   _csv(), "unit 'mm' is not a unit of angle"),
    "no unit for a CSV column": (_spec(channels='theta = { column = "enc_theta", noise = 1e-5 }'), _csv(),
                                 "column 'enc_theta' of data.csv has no unit"),
    "a parameter that is not numeric": (_spec(parameters='"controller.type" = { bounds = [0, 1] }'), _csv(),
                                        "controller.type is not a number"),
    "a parameter given by a quoted key and in its table": (
        _spec(parameters=GOOD_PARAMETERS + '\n[parameters.arm]\nEI = { bounds = [600.0, 900.0] }'), _csv(),
        'parameters: arm.EI is given twice: by the quoted key "arm.EI" and in its table; give it once'),
    "an integer parameter": (_spec(parameters='"modes.n" = { bounds = [1, 4] }'), _csv(), "modes.n is an integer"),
    "an unknown parameter": (_spec(parameters='"arm.EII" = { bounds = [1, 4] }'), _csv(), "did you mean 'arm.EI'"),
    "bounds outside the parameter's range": (_spec(parameters='"arm.EI" = { bounds = [-5.0, 2000.0] }'), _csv(),
                                             "arm.EI.bounds low = -5 is out of range: arm.EI must be > 0"),
    "bounds that exclude the start": (_spec(parameters='"arm.EI" = { bounds = [500.0, 2000.0], start = 5000.0 }'),
                                      _csv(), "arm.EI.start = 5000 is outside its bounds [500, 2000]"),
    "bounds in the wrong order": (_spec(parameters='"arm.mp" = { bounds = [0.5, 0.1] }'), _csv(),
                                  "low must be < high"),
    "a noise that is not positive": (_spec(channels='theta = { column = "enc_theta", unit = "rad", noise = 0 }'),
                                     _csv(), "channels.theta.noise = 0 is invalid: must be a finite number > 0"),
    # a weight 1/noise of 1e300: the least-squares step met infinities (numpy's ValueError traceback)
    "a noise below a double's resolution of the samples": (
        _spec(channels='theta = { column = "enc_theta", unit = "rad", noise = 1e-300 }'), _csv(),
        "channels.theta.noise = 1e-300 is out of range: must be >= 2.2e-17 in the column's unit, ε = 2.22e-16 times "
        "the channel's largest sample (0.099)"),
    # weight = 1e300: the fit's products of weighted residuals overflowed (NaN intervals, RuntimeWarnings, exit 0)
    "a weight beyond 1/ε": (
        _spec(channels='theta = { column = "enc_theta", unit = "rad", noise = 1e-5, weight = 1e300 }'), _csv(),
        "channels.theta.weight = 1e+300 is out of range: must be > 0 and <= 4503599627370496"),
    # highpass = 1e-300: SciPy's LinAlgError traceback (the filter's initial conditions a singular system)
    "a high-pass corner too low for a double": (
        _spec(channels='theta = { column = "enc_theta", unit = "rad", noise = 1e-5, highpass = 1e-300 }'), _csv(),
        "experiment 'move': channels.theta.highpass = 1e-300 Hz is out of range: must be >= 0.0001 Hz (1e-06 times "
        "the data's sampling frequency, 100 Hz: a lower corner is not computable in double precision) and < 25 Hz"),
    # global_samples = 1e12: NumPy's MemoryError traceback (a Latin hypercube of 7 TiB)
    "a global stage beyond a million runs": (
        _spec() + "[fit]\nglobal_samples = 1000000000000\n", _csv(),
        "fit.global_samples = 1000000000000 is out of range: must be an integer >= 2 and <= 1,000,000 (points of the "
        "global stage)"),
    "more local fits than a million": (
        _spec() + "[fit]\nstarts = 1000000000\n", _csv(),
        "fit.starts = 1000000000 is out of range: must be 'auto' or an integer >= 1 and <= 1,000,000 (local fits)"),
    # step = 1e-300: the perturbed runs were the unperturbed ones, arm.EI "not identifiable" (exit 0)
    "a finite-difference step no run resolves": (
        _spec() + "[fit]\nstep = 1e-300\n", _csv(),
        "fit.step = 1e-300 is out of range: must be >= 1e-13 (the Jacobian's relative finite-difference step"),
    # samples 1e-300 s apart: all snapped to t = 0, then "solver.t_end = 0.0 is out of range"
    "samples closer than the run time resolves": (
        _spec(), CSV_HEADER + "\n" + "".join(f"{k * 1e-300!r},0.0,0.0,0,0,0\n" for k in range(100)),
        "experiment 'move': time column 't' has samples 1e-300 s apart at row 3 (read in 's'): must be >= 1e-09 s, "
        "the run time's resolution (1e-9 of max(1 s, |t0|)); check the time column's unit"),
    # a reference of theta logged in degrees (45) against the scenario's goal 0.5 rad: the first run's failure,
    # exit 3, "ParameterError: reference.table ends at theta = 45.0 ... (at profiles.py:562)"
    "a reference from the data that ends away from the scenario's goal": (
        _spec(efforts="", extra='input = "controller"\nreferences = { theta = { column = "enc_theta", unit = "rad" } }'),
        _csv(edit=lambda ls: [ls.__setitem__(k, ls[k].split(",")[0] + ",45.0," + ",".join(ls[k].split(",")[2:]))
                              for k in range(1, len(ls))]),
        "experiment 'move': references.theta (column 'enc_theta' of data.csv, read in 'rad') ends at 45.0 rad, the "
        "scenario's reference.theta = 0.5 rad: the goal of a reference from the data is its last sample; check the "
        "column's unit, or give set = [\"reference.theta=45.0\"]"),
    "a window outside the record": (_spec(extra="window = [0.0, 5.0]"), _csv(), "window = [0, 5] s is outside the record"),
    "a time unit the scenario's horizon contradicts": (
        _spec(extra='time = { column = "t", unit = "ms" }\nset = ["solver.t_end=1"]'), _csv(),
        "experiment 'move': time.unit = 'ms', which the scenario's horizon solver.t_end = 1 s contradicts: column 't' "
        "of data.csv read in 'ms' spans 0.00099 s, 0.00099 times it; read in 's' it spans 0.99 s"),
    "a CSV logged in ms read as s (no unit)": (
        _spec(extra='set = ["solver.t_end=1"]'), _csv(edit=_t_in_ms),
        "time column 't' has no unit in the spec (read as s), which the scenario's horizon solver.t_end = 1 s "
        "contradicts: column 't' of data.csv read in 's' spans 990 s, 990 times it; read in 'ms' it spans 0.99 s"),
    "no experiment": ('[parameters]\n"arm.EI" = { bounds = [500.0, 2000.0] }\n', _csv(), "has no experiment"),
    "not TOML": ("this is = = not toml", _csv(), "is not valid TOML"),
    "a data file that is not there": (_spec(), None, "data file"),
}


def test_identify_from_python_names_initial_as_its_keyword(tmp_path):
    """The start read from an encoder in mm declared m, refused: identify() called from Python names its keyword
    (initial = 'data', initial='scenario'), where flexarm identify says --initial (CASES above)."""
    from flexarm.errors import ParameterError
    from flexarm.identification import identify

    spec, data, _ = CASES["an encoder in mm declared m: the start from the data is out of range"]
    (tmp_path / "spec.toml").write_text(spec, encoding="utf-8")
    (tmp_path / "data.csv").write_text(data, encoding="utf-8")
    with pytest.raises(ParameterError) as refused:
        identify(tmp_path / "spec.toml")
    assert ("the start is the first encoder samples (r from column 'enc_r' in 'm', initial = 'data'): check the "
            "columns' units, or start at the scenario's initial state (initial='scenario')") in str(refused.value)
    assert "--" not in str(refused.value)
    with pytest.raises(ParameterError, match=r"^initial = 'both' is out of range: must be 'data' or 'scenario'$"):
        identify(tmp_path / "spec.toml", initial="both")


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, case):
    spec, data, message = CASES[case]
    (tmp_path / "spec.toml").write_text(spec, encoding="utf-8")
    if data is not None:
        (tmp_path / "data.csv").write_text(data, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["identify", str(tmp_path / "spec.toml"), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("flexarm: error: "), err
    assert message in lines[0], err
    assert "Traceback" not in err
    assert not out.exists()  # nothing written, nothing run


def test_a_users_file_in_the_output_folder_is_not_overwritten(tmp_path, capsys):
    (tmp_path / "spec.toml").write_text(_spec(), encoding="utf-8")
    (tmp_path / "data.csv").write_text(_csv(), encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    (out / "identify.html").write_text("my notes", encoding="utf-8")
    assert main(["identify", str(tmp_path / "spec.toml"), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"--out {str(out)!r}: identify.html there was not written by flexarm identify" in err
    assert (out / "identify.html").read_text(encoding="utf-8") == "my notes"


def test_the_python_api_names_its_out_keyword_not_the_cli_option(tmp_path):
    """identify(spec, out=...) was told of "--out '...'", an option the Python caller never gave."""
    from flexarm.errors import ParameterError
    from flexarm.identification.study import identify

    (tmp_path / "spec.toml").write_text(_spec(), encoding="utf-8")
    (tmp_path / "data.csv").write_text(_csv(), encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    (out / "identify.html").write_text("my notes", encoding="utf-8")
    with pytest.raises(ParameterError) as refused:
        identify(tmp_path / "spec.toml", out=out)
    assert str(refused.value).startswith(f"out {str(out)!r}: identify.html there was not written"), refused.value
    with pytest.raises(ParameterError) as refused:
        identify(tmp_path / "spec.toml", out=tmp_path / "data.csv")  # a file, refused by fileio's check
    assert str(refused.value).startswith(f"out {str(tmp_path / 'data.csv')!r}"), refused.value
    assert "--out" not in str(refused.value)
    assert (out / "identify.html").read_text(encoding="utf-8") == "my notes"



def test_the_identification_writers_check_names_out_by_default(tmp_path):
    """check_folder (identify's writer's check) said --out by default, an option a Python caller never gave: its
    default is the keyword out; flexarm identify passes --out (test_a_users_file_in_the_output_folder_is_not_overwritten)."""
    from flexarm.errors import ParameterError
    from flexarm.identification.report import check_folder

    out = tmp_path / "out"
    out.mkdir()
    (out / "fit.json").write_text("{}", encoding="utf-8")
    with pytest.raises(ParameterError) as refused:
        check_folder(out)
    assert str(refused.value).startswith(f"out {str(out)!r}: fit.json there was not written by flexarm identify")
    with pytest.raises(ParameterError, match=r"^--out '"):
        check_folder(out, "--out")

@pytest.mark.parametrize("args, message", [
    ([], "give the identification spec"),
    (["spec.toml", "--modal", "data.csv"], "not both"),
    (["--modal", "data.csv"], "has none of the vibration channels"),
    (["--modal", "data.csv", "--column", "nope"], "--column 'nope': not in data.csv"),
    (["--modal", "data.csv", "--column", "gauge", "--window", "0.5,0.2"], "--window '0.5,0.2' is invalid"),
    (["--modal", "data.csv", "--column", "gauge", "--window", "-5,0.5"], "--window -5,0.5 is outside the record of "
     "data.csv (run time 0 to 0.99 s: t = 0 is the first sample of 't')"),
    (["--modal", "data.csv", "--column", "gauge", "--window", "-.5,0.5"], "--window -0.5,0.5 is outside the record"),
    (["--modal", "data.csv", "--column", "gauge", "--window=0.5,2"], "--window 0.5,2 is outside the record"),
    (["--modal", "data.csv", "--column", "gauge", "--time-unit", "fortnight"], "unit 'fortnight' is not a unit of time"),
    # the prediction's linear model at a tiny extension: r**-3 overflowed (OverflowError), or the flexible mass
    # matrix was singular (LinAlgError), both tracebacks
    (["--modal", "data.csv", "--column", "gauge", "--r", "1e-300"], "r = 1e-300 m is out of range"),
    (["--modal", "data.csv", "--column", "gauge", "--r", "1e-30"], "r = 1e-30 m is out of range"),
    # a column named twice was analysed twice ("ring-down of gauge, gauge"): the same channel again in the pencil
    (["--modal", "data.csv", "--column", "gauge", "--column", "enc_theta", "--column", "gauge"],
     "--column 'gauge' is given more than once"),
    # more modes than the pencil resolves were cut to what it does without a word: 100 samples, L = 33 columns
    (["--modal", "data.csv", "--column", "gauge", "--modes", "1000000"], "--modes 1000000 is out of range: must be "
     "an integer from 1 to 16 (the 100 samples of the window give a pencil of 33 columns, 2 poles a mode)"),
    (["--modal", "data.csv", "--column", "gauge", "--modes", "17"], "--modes 17 is out of range"),
    (["--modal", "data.csv", "--column", "t"], "--column 't' is the time column (--time t): name the signal columns "
     "to analyse, e.g. --column strain_V"),
    (["--modal", "data.csv", "--column", "gauge", "--window", "0,0.1"], "--window 0,0.1: 11 samples of data.csv in "
     "it; the matrix pencil needs at least 20"),
    (["--modal", "data.csv", "--time", "time"], "--time 'time': no such column in data.csv"),
    (["--modal", "data.csv", "--column", "gauge", "--time-unit", "fortnight"], "--time-unit: unit 'fortnight'"),
])
def test_bad_modal_input_exits_2_with_one_line(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data.csv").write_text(_csv(), encoding="utf-8")
    (tmp_path / "spec.toml").write_text(_spec(), encoding="utf-8")
    assert main(["identify", *args]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and message in err, err


@pytest.mark.parametrize("keywords, message", [
    (dict(columns=["nope"]), "columns 'nope': not in data.csv"),
    (dict(columns=["t"]), "columns 't' is the time column (time = 't'): name the signal columns to analyse, e.g. "
     "columns=['strain_V']"),
    (dict(columns=["gauge", "gauge"]), "columns 'gauge' is given more than once"),
    (dict(time="time"), "time = 'time': no such column in data.csv"),
    (dict(columns=["gauge"], time_unit="fortnight"), "time_unit: unit 'fortnight' is not a unit of time"),
    (dict(columns=["gauge"], window=(-5, 0.5)), "window = (-5, 0.5) is outside the record of data.csv (run time 0 "
     "to 0.99 s: t = 0 is the first sample of 't'): give (T0, T1) within it"),
    (dict(columns=["gauge"], window=(0.0, 0.1)), "window = (0, 0.1): 11 samples of data.csv in it"),
    (dict(columns=["gauge"], modes=17), "modes = 17 is out of range: must be an integer from 1 to 16"),
    (dict(columns=["gauge"], r=3.0), "(r is in m)"),
])
def test_bad_ringdown_study_input_names_the_python_keywords(tmp_path, keywords, message):
    """ringdown_study called from Python names its keywords (``modes = 17``), not flexarm identify's options
    (``--modes 17``, which the command passes it: test_bad_modal_input_exits_2_with_one_line)."""
    from flexarm.errors import ParameterError
    from flexarm.identification import ringdown_study

    (tmp_path / "data.csv").write_text(_csv(), encoding="utf-8")
    with pytest.raises(ParameterError) as refused:
        ringdown_study(tmp_path / "data.csv", **keywords)
    assert message in str(refused.value) and "--" not in str(refused.value), str(refused.value)


@pytest.mark.parametrize("channels, time, message", [
    ('theta = { column = "enc_theta", unit = "deg", noise = 1e-5 }', "", "channels.theta.unit: 'deg' contradicts the "
     "unit data.nc states for column 'enc_theta', 'rad': its values are in 'rad'"),
    ('theta = { column = "enc_theta", noise = 1e-5 }', 'time = { column = "t", unit = "ms" }',
     "time.unit: 'ms' contradicts the unit data.nc states for column 't', 's'"),
])
def test_a_unit_that_contradicts_the_files_own_is_refused(tmp_path, capsys, channels, time, message):
    """A NetCDF file (or a run folder) states its columns' units; a spec's other unit scaled the values silently
    (an r logged in m read as mm: the run started at r = 1 mm and failed on solver.r_min)."""
    xr = pytest.importorskip("xarray")
    pytest.importorskip("netCDF4")
    t = np.arange(100) * 0.01
    xr.Dataset({"enc_theta": ("t", 0.001 * np.arange(100), {"units": "rad"}), "F_c": ("t", 0 * t, {"units": "N"}),
                "T_c_theta": ("t", 0 * t, {"units": "N*m"}), "T_c_phi": ("t", 0 * t, {"units": "N*m"})},
               coords={"t": ("t", t, {"units": "s"})}).to_netcdf(tmp_path / "data.nc")
    spec = _spec(channels=channels, extra=time).replace('data = "data.csv"', 'data = "data.nc"')
    (tmp_path / "spec.toml").write_text(spec, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["identify", str(tmp_path / "spec.toml"), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and message in err, err
    assert not out.exists()


@pytest.mark.parametrize("extra, refused", [
    ('time = { column = "t", unit = "s" }\nset = ["solver.t_end=1"]', None),  # honest: the record spans 0.99 s
    # a 1 ms record, stated so
    ('time = { column = "t", unit = "ms" }\nset = ["solver.t_end=0.00099", "solver.output_step=1e-5"]', None),
    ('time = { column = "t", unit = "s" }', None),  # 0.99 s against the base horizon of 10 s: within 100 times
    ('time = { column = "t", unit = "us" }\nset = ["solver.t_end=1"]', "read in 's' it spans 0.99 s"),
    ('input = "controller"\nset = ["solver.t_end=0.00099", "solver.output_step=1e-5", "controller.sample_time=0.01"]\n'
     'time = { column = "t", unit = "ms" }', "the controller's sample time controller.sample_time = 0.01 s "
     "contradicts: column 't' of data.csv read in 'ms' samples every 1e-05 s"),
    ('input = "controller"\nset = ["solver.t_end=0.99", "controller.sample_time=0.01"]', None),
    ('input = "controller"\nset = ["solver.t_end=0.00099", "solver.output_step=1e-5", '
     '"reference.profile=minimum_jerk", "reference.duration=2"]\ntime = { column = "t", unit = "ms" }',
     "the reference's move reference.duration"),
])
def test_the_time_unit_is_checked_against_the_experiments_time_scales(tmp_path, extra, refused):
    """A CSV states no units: a time unit that the experiment's own time scales (the scenario's horizon, a
    sampled controller's sample time, a minimum-jerk move) contradict by 100 times or more, and that another
    unit 1000 times away would explain, is refused, naming the column, the unit and the evidence."""
    from flexarm.errors import ParameterError
    from flexarm.identification.data import measured
    from flexarm.identification.experiment import check_time_unit
    from flexarm.identification.spec import load_spec
    from flexarm.scenarios import load_scenario

    efforts = GOOD_EFFORTS if "controller" not in extra else ""
    (tmp_path / "spec.toml").write_text(_spec(efforts=efforts, extra=extra), encoding="utf-8")
    (tmp_path / "data.csv").write_text(_csv(), encoding="utf-8")
    experiment = load_spec(tmp_path / "spec.toml").experiments[0]
    data = measured(experiment)
    scenario = load_scenario(experiment.scenario, list(experiment.overrides))
    if refused is None:
        check_time_unit(experiment, data, scenario)
    else:
        with pytest.raises(ParameterError, match="experiment 'move': ") as info:
            check_time_unit(experiment, data, scenario)
        assert refused in str(info.value)


def test_a_spec_that_is_no_text_file_is_refused_as_the_other_inputs_are(tmp_path, capsys):
    """The spec was read with Path.read_text: binary bytes were "cannot be read: 'utf-8' codec can't decode byte
    0xff in position 0: invalid start byte", a named pipe blocked flexarm until someone wrote to it, and a
    gigabyte file was read whole.  Now as a configuration or sweep file is (flexarm.input_files.read_text)."""
    import os
    import threading

    out = tmp_path / "o"
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b'name = "x"\n\xff\xfe\n')
    assert main(["identify", str(binary), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "not UTF-8 text (an invalid byte at line 2, column 1)" in err and "codec" not in err, err
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    done = []
    worker = threading.Thread(target=lambda: done.append(main(["identify", str(fifo), "--out", str(out), "--quiet"])),
                              daemon=True)
    worker.start()
    worker.join(10.0)
    if not done:  # (unblock the reader, so that the test process can end)
        with open(fifo, "w") as fh:
            fh.write("")
        worker.join(10.0)
    assert done == [2]
    assert "a named pipe (FIFO), not a regular file" in capsys.readouterr().err
    assert not out.exists()


def test_an_encoder_column_in_degrees_stated_as_radians_is_warned_of(tmp_path):
    """theta logged in degrees (a constant 30) with unit = "rad" is a valid record: identify fitted it without a
    word (exit 0), where flexarm run of its start, initial.theta = 30, warns of 4.77 turns."""
    from flexarm.identification.experiment import Experiment
    from flexarm.identification.spec import load_spec

    def in_degrees(lines):
        for k in range(1, len(lines)):
            t, _, rest = lines[k].split(",", 2)
            lines[k] = f"{t},30.0,{rest}"

    (tmp_path / "spec.toml").write_text(_spec(), encoding="utf-8")
    (tmp_path / "data.csv").write_text(_csv(edit=in_degrees), encoding="utf-8")
    spec = load_spec(tmp_path / "spec.toml")
    e = Experiment(spec.experiments[0], spec.parameters, tmp_path)
    assert e.warnings == ["experiment 'move': peak channels.theta (column 'enc_theta' of data.csv, read in 'rad') = "
                          "30 rad is 4.77 turns; angles are in radians (30° = 0.5236 rad); if it is in degrees, "
                          "give unit = 'deg'"]  # (the run's words: labels.turns_text)
    (tmp_path / "data.csv").write_text(_csv(), encoding="utf-8")  # 0 ... 0.099 rad: nothing said
    assert Experiment(spec.experiments[0], spec.parameters, tmp_path).warnings == []


def test_a_sample_of_1e300_is_refused_without_numpys_overflow_warning(tmp_path, capsys):
    """A logger's garbage sample of 1e300: the noise estimate's squares overflowed, NumPy's "RuntimeWarning: overflow
    encountered in square" printed above the one-line refusal."""
    import warnings

    (tmp_path / "spec.toml").write_text(_spec(), encoding="utf-8")
    (tmp_path / "data.csv").write_text(_csv(edit=lambda ls: ls.__setitem__(9, "0.08,1e300,0,0,0,0")), encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code = main(["identify", str(tmp_path / "spec.toml"), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.strip().splitlines() == [
        "flexarm: error: experiment 'move': channels.theta.noise = 1e-05 is out of range: must be >= 2.22e+284 in the "
        "column's unit, ε = 2.22e-16 times the channel's largest sample (1e+300): a noise below a double's resolution "
        "of its samples"], err


def test_the_ring_down_options_are_one_table_of_options_keywords_and_defaults():
    """MODAL_OPTIONS (option -> dest, default: a spec's fit refuses an option not at its default) and MODAL_NAMES
    (ringdown_study's keyword -> option, for its messages) come from one table: each option's default is the
    parser's (else a spec's fit would refuse an option nobody gave) and each keyword is ringdown_study's."""
    import inspect

    from flexarm.cli import _parser
    from flexarm.commands.identify import MODAL_NAMES, MODAL_OPTIONS, MODAL_TABLE
    from flexarm.identification.modal import ringdown_study

    parsed = vars(_parser(["identify"]).parse_args(["identify", "spec.toml"]))
    keywords = inspect.signature(ringdown_study).parameters
    for option, (dest, default, keyword) in MODAL_TABLE.items():
        assert parsed[dest] == default and MODAL_OPTIONS[option] == (dest, default), option
        assert keyword in keywords and MODAL_NAMES[keyword] == option, option
    assert len(MODAL_NAMES) == len(MODAL_OPTIONS) == len(MODAL_TABLE)


@pytest.mark.parametrize("given", [["--column", "q11"], ["--window", "0,1"], ["--set", "arm.g=0"], ["--modes", "2"]])
def test_a_ring_down_option_given_to_a_spec_fit_is_refused_naming_it(tmp_path, capsys, given):
    """Refused before the spec is read, in one line naming the option as typed."""
    from cli_checks import one_line_error

    code = main(["identify", str(tmp_path / "spec.toml"), *given, "--quiet"])
    one_line_error(capsys, code, f"flexarm: error: {given[0]} is an option of --modal DATA (a ring-down's modes)")
