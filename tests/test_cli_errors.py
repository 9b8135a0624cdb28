"""What a user meets when something is wrong: one line naming what and why, exit 2, never a traceback.

Each case is one a review of bad input found (a traceback before), driven through the command line.
"""

import json
import os
import math
import subprocess
import sys
from pathlib import Path

import pytest

import flexarm
from flexarm.cli import main

from cli_checks import one_line_error, run_in_process

SRC = str(Path(flexarm.__file__).parents[1])


# --------------------------------------------------------------------------- unusable --out, before any work

@pytest.mark.parametrize("command", [
    ["run", "base", "--no-figures"], ["design"], ["validate", "--quick"], ["reproduce"],
    ["analyze", "frequencies"], ["analyze", "stability"], ["analyze", "tradeoff"],
    ["sweep", "base", "--grid", "arm.EI=500,1000"], ["compare", "fast", "--controllers", "servo"],
    ["shaper", "fast"],
])
def test_an_unusable_out_is_one_line_before_any_work(tmp_path, capsys, command):
    afile = tmp_path / "afile"
    afile.write_text("mine")
    one_line_error(capsys, main(command + ["--out", str(afile)]), "is an existing file")
    one_line_error(capsys, main(command + ["--out", str(afile / "sub")]), "is a file, not a folder")
    assert afile.read_text() == "mine"


@pytest.mark.parametrize("command", ["animate", "view"])
def test_an_unusable_output_file_is_one_line_before_any_work(tmp_path, capsys, command):
    assert main(["run", "rigid", "--no-figures", "--set", "solver.t_end=0.1", "--out", str(tmp_path / "run")]) == 0
    capsys.readouterr()
    afile = tmp_path / "afile"
    afile.write_text("mine")
    name = "a.gif" if command == "animate" else "v.html"
    one_line_error(capsys, main([command, str(tmp_path / "run"), "--out", str(afile / name)]),
                   "cannot be written", "is a file, not a folder")
    one_line_error(capsys, main([command, str(tmp_path / "run"), "--out", str(tmp_path / "run")]),
                   "is an existing folder, not a file")
    assert afile.read_text() == "mine"


def test_a_folder_of_other_files_is_not_replaced_by_a_run(tmp_path, capsys):
    (tmp_path / "thesis.tex").write_text("years of work")
    one_line_error(capsys, main(["run", "rigid", "--no-figures", "--out", str(tmp_path)]),
                   "not a flexarm run", "thesis.tex")
    assert (tmp_path / "thesis.tex").read_text() == "years of work"
    assert not (tmp_path / "run.json").exists()


def test_user_files_in_a_run_folder_are_kept(tmp_path):
    assert main(["run", "rigid", "--no-figures", "--set", "solver.t_end=0.2", "--out", str(tmp_path)]) == 0
    (tmp_path / "notes.txt").write_text("my notes")
    assert main(["run", "rigid", "--no-figures", "--set", "solver.t_end=0.3", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "notes.txt").read_text() == "my notes"
    assert json.loads((tmp_path / "run.json").read_text())["config"]["solver"]["t_end"] == 0.3


# --------------------------------------------------------------------------- options that name parameters

@pytest.mark.parametrize(("args", "needles"), [
    (["analyze", "stability", "--x", "arm.EII"], ["--x arm.EII", "did you mean 'arm.EI'"]),
    (["analyze", "stability", "--y", "arm.mpp"], ["--y arm.mpp", "did you mean 'arm.mp'"]),
    (["analyze", "stability", "--y", "servo.ki_rule"], ["not a number"]),
    (["analyze", "frequencies", "--vary", "arm.EII", "--values", "1,2"], ["did you mean 'arm.EI'"]),
    (["analyze", "frequencies", "--vary", "EI", "--values", "1,x"], ["--values"]),
    (["analyze", "frequencies", "--count", "100000000"], ["count"]),
    (["run", "base", "--set", "arm.EII=3"], ["did you mean 'arm.EI'"]),
])
def test_parameter_options_say_did_you_mean(tmp_path, capsys, args, needles):
    one_line_error(capsys, main(args + ["--out", str(tmp_path / "o")]), *needles)


def test_a_bad_grid_is_a_usage_error_without_internal_names(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["analyze", "stability", "--x-grid", "foo"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--x-grid" in err and "KIND:LOW:HIGH:COUNT" in err and "_grid" not in err


# --------------------------------------------------------------------------- the fuzzing findings

@pytest.mark.parametrize(("overrides", "needles"), [
    (["axes.phi.motion.profile=[1]"], ["axes.phi.motion.profile = [1]", "one of"]),
    (["servo.ki_rule=breakaway", "servo.zeta_r=0.5"], ["servo.zeta_r = 0.5", "breakaway", "sqrt(3)/2"]),
    (["arm.L1=1e300"], ["pivot inertia", "arm.L1 = 1e+300"]),
    (["solver.t_end=1e300", "solver.output_step=1e-300"], ["solver.output_step", "1,000,000"]),
    (["solver.t_end=1000", "solver.output_step=1e-7"], ["output samples", "must be >= 0.001"]),
    (["modes.quadrature_points=1000000000000"], ["modes.quadrature_points", "<= 500"]),
    (["modes.n=100000"], ["modes.n = 100000", "<= 8"]),
    (["arm.rho=5e-324"], ["arm.m2 = 0", "derived"]),
    (["arm.A2=1e300", "arm.rho=1e300"], ["arm.m2 = inf", "derived"]),
    (["solver.first_step=20"], ["solver.first_step = 20", "<= solver.t_end"]),
    (["name=../../escaped"], ["name = '../../escaped'", "folder name"]),
    (["name=/abs/dir"], ["name = '/abs/dir'"]),
    (["name="], ["name = ''"]),
    (["two_mass.zeta=0.1", "plant=two-mass"], ["two_mass.zeta", "breakaway"]),
])
def test_fuzzing_findings_are_parameter_errors(tmp_path, capsys, overrides, needles):
    args = sum((["--set", o] for o in overrides), [])
    one_line_error(capsys, main(["config", "base", *args]), *needles)
    one_line_error(capsys, main(["run", "base", "--no-figures", "--out", str(tmp_path), *args]), *needles)
    assert not any(tmp_path.iterdir())  # nothing simulated, nothing written


def test_name_escaping_results_is_refused_before_writing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # in this process (flexarm.cli.main, the console script's entry)
    done = run_in_process(["run", "base", "--set", "name=../../escaped", "--no-figures"])
    code, err = done.returncode, done.stderr
    assert code == 2 and "Traceback" not in err and "folder name" in err
    assert not (tmp_path.parent / "escaped").exists() and not (tmp_path / "results").exists()


def test_a_huge_value_gives_a_short_message(tmp_path, capsys):
    toml = tmp_path / "big.toml"
    toml.write_text("[initial]\nq1 = [" + "0.0, " * 200_000 + "]\n")
    line = one_line_error(capsys, main(["config", str(toml)]), "initial.q1", "200000 items")
    assert len(line) < 400


@pytest.mark.parametrize(("text", "needles"), [
    (b'name = "\xc3\x28"\n', ["not UTF-8", "line 1"]),
    (b"arm = {\n", ["invalid TOML"]),
    (b"a" + b".a" * 100_000 + b" = 1\n", ["dotted key"]),
    (b"x = " + b"{a = " * 1000 + b"1" + b"}" * 1000 + b"\n", ["nested more than"]),
    (b'description = "' + b"x" * 20_000 + b'"\n', ["string of 20,000 characters"]),
    (b"# " + b"x" * (1 << 21) + b"\n", ["too large"]),
])
def test_bad_toml_files_are_one_line(tmp_path, capsys, text, needles):
    path = tmp_path / "bad.toml"
    path.write_bytes(text)
    one_line_error(capsys, main(["config", str(path)]), str(path), *needles)


def test_mathtext_in_captions_is_shown_literally(tmp_path):
    assert main(["run", "rigid", "--set", r"report.caption=$\undefinedmacro$", "--set", "description=$x^{$",
                 "--set", "solver.t_end=0.2", "--out", str(tmp_path)]) == 0
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["config"]["report"]["caption"] == r"$\undefinedmacro$"
    assert len(record["files"]["figures"]) == 4 and all((tmp_path / f).exists() for f in record["files"]["figures"])


def test_library_calls_with_wrong_types_are_parameter_errors():
    from flexarm.errors import ParameterError
    from flexarm.scenarios import load_scenario

    with pytest.raises(ParameterError, match="scenario = None"):
        load_scenario(None)
    with pytest.raises(ParameterError, match="overrides = 'arm.g=0'"):
        load_scenario("base", "arm.g=0")
    with pytest.raises(ParameterError, match="overrides = 3"):
        load_scenario("base", 3)


# --------------------------------------------------------------------------- pipes and help

def test_a_closed_pipe_is_quiet():
    proc = subprocess.Popen([sys.executable, "-m", "flexarm", "modes", "--n", "4", "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env={**__import__("os").environ, "PYTHONPATH": SRC})
    proc.stdout.read(10)
    proc.stdout.close()  # as `| head -c 10` does
    err = proc.stderr.read().decode()
    code = proc.wait(timeout=60)
    assert "Traceback" not in err and "BrokenPipe" not in err and err.strip() == ""
    assert code in (0, 141)


def test_help_has_no_restructuredtext_markup(capsys):
    texts = []
    for args in (["--help"], ["run", "--help"], ["reproduce", "--help"], ["validate", "--help"],
                 ["analyze", "stability", "--help"], ["config", "--help"], ["init", "--help"]):
        with pytest.raises(SystemExit):
            main(args)
        texts.append(capsys.readouterr().out)
    text = "\n".join(texts)
    assert "``" not in text and ":mod:" not in text and ":func:" not in text
    assert "Exit status: 0 completed, 2 bad input" in texts[0]


# --------------------------------------------------------------------------- a study of the arm on the two masses

@pytest.mark.parametrize("command, needle", [
    (["analyze", "frequencies", "two-mass"], "flexarm analyze frequencies"),
    (["analyze", "stability", "two-mass"], "flexarm analyze stability"),
    (["compare", "two-mass", "--controllers", "servo"], "flexarm compare"),  # (ran every run, then KeyError 'tip_x')
    (["identify", "--modal", "ring.csv", "--column", "gauge", "--r", "1.5", "--scenario", "two-mass"],
     "the modal analysis is of the beam's modes"),
])
def test_a_study_of_the_arm_refuses_the_two_mass_plant_before_any_run(tmp_path, capsys, monkeypatch, command, needle):
    """These built the arm's model from the two-mass configuration (a broadcast ValueError or, for compare, a
    KeyError after all its runs): now one line naming the plant, before anything runs or is written."""
    monkeypatch.chdir(tmp_path)
    t = [k * 1e-3 for k in range(400)]
    (tmp_path / "ring.csv").write_text("t,gauge\n" + "".join(f"{x!r},{math.exp(-x) * math.sin(40 * x)!r}\n"
                                                            for x in t), encoding="utf-8")
    out = tmp_path / "out"
    given = [] if "--modal" in command else ["--out", str(out)]  # (--modal writes no file: --out is refused)
    one_line_error(capsys, main(command + given), "plant = 'two-mass' is not the arm", needle)
    assert not out.exists()


# --------------------------------------------------------------------------- sweep options that lost values silently

@pytest.mark.parametrize("args, needles", [
    (["--grid", "arm.EI=1000,1100", "--grid", "arm.EI=1200,1300"],  # (the second grid replaced the first)
     ["--grid arm.EI=… is invalid: arm.EI is already swept by --grid"]),
    (["--grid", "arm.EI=1000,1100", "--range", "arm.EI=1:2:3"], ["--range arm.EI=… is invalid", "already swept"]),
    (["--grid", "arm.EI=1000,1100", "--set", "arm.EI=5"],  # (every point replaced the --set value)
     ["arm.EI (set arm.EI=…) are swept and also fixed by set/--set"]),
    (["--grid", "EI=1000,1100", "--set", "arm.EI=5"], ["EI (set arm.EI=…) are swept and also fixed"]),
    (["--sample", "arm.EI=uniform:900:1200", "--samples", "0"], ["--samples 0 is out of range"]),  # (10 drawn; sweep.sample.n = 0 named the spec key)
    (["--range", "arm.EI=1:2:100000000"],  # (listed 1e8 values for minutes)
     ["num = 100,000,000 is out of range", "<= 1,000,000"]),
    (["--range", "arm.EI=1:2:2000", "--range", "arm.mp=0:1:1000"], ["the sweep has 2,000,000 points: at most 1,000,000"]),
    # --dry-run refuses the engine's and the batch's options as the run does (it listed the points, exit 0)
    (["--grid", "arm.EI=1000,1100", "--jobs", "0"], ["--jobs 0 is out of range: must be an integer >= 1"]),
    (["--grid", "arm.EI=1000,1100", "--batch", "0"], ["--batch 0 is out of range: must be an integer >= 1"]),
    (["--grid", "arm.EI=1000,1100", "--jobs", "2", "--scheduler", "tcp://127.0.0.1:9"],
     ["--jobs 2 does not apply to --scheduler tcp://127.0.0.1:9"]),
])
def test_sweep_options_that_would_drop_values_are_refused(tmp_path, capsys, args, needles):
    code = main(["sweep", "fast", "--dry-run", *args, "--out", str(tmp_path / "sw")])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, err
    assert not (tmp_path / "sw").exists()


def test_a_fixed_value_of_a_variable_some_points_leave_out_is_kept(tmp_path, capsys):
    """An explicit point that does not give arm.EI keeps the set value: only a variable every point gives
    makes the fixed value dead."""
    spec = tmp_path / "s.toml"
    spec.write_text('[sweep]\nscenario = "fast"\nset = ["arm.EI=1000"]\npoints = [{"arm.EI" = 1200.0}, {"arm.mp" = 0.1}]\n',
                    encoding="utf-8")
    assert main(["sweep", str(spec), "--dry-run"]) == 0
    assert "2 points, 2 distinct runs" in capsys.readouterr().err


# --------------------------------------------------------------------------- a user's file or link at an output file

@pytest.fixture(scope="module")
def rigid_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("rigid") / "run"
    assert main(["run", "rigid", "--no-figures", "--set", "solver.t_end=0.1", "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("command, name", [(["animate", "{run}"], "a.gif"), (["animate", "{run}"], "a.mp4"),
                                           (["view", "{run}"], "v.html"), (["export", "fmu", "rigid"], "arm.fmu")])
def test_a_users_file_or_a_link_at_out_is_never_replaced(tmp_path, capsys, rigid_run, command, name):
    """They were overwritten (a user's notes.txt given as --out became an FMU) and a link was replaced by a file."""
    argv = [a.format(run=rigid_run) for a in command]
    mine = tmp_path / name
    mine.write_text("mine")
    one_line_error(capsys, main(argv + ["--out", str(mine)]), "exists and is not", "flexarm wrote")
    target = tmp_path / "target.txt"
    target.write_text("target")
    for link, points_at in ((tmp_path / ("link" + mine.suffix), target), (tmp_path / ("dangling" + mine.suffix),
                                                                           tmp_path / "nowhere")):
        link.symlink_to(points_at)
        one_line_error(capsys, main(argv + ["--out", str(link)]), "is a symbolic link")
        assert link.is_symlink() and os.readlink(link) == str(points_at)
    assert mine.read_text() == "mine" and target.read_text() == "target"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["dangling" + mine.suffix, "link" + mine.suffix,
                                                                 name, "target.txt"])


def test_flexarms_own_viewer_is_replaced(tmp_path, capsys, rigid_run):
    out = tmp_path / "v.html"
    assert main(["view", str(rigid_run), "--out", str(out)]) == 0
    assert main(["view", str(rigid_run), "--out", str(out), "--title", "again"]) == 0
    assert "again" in out.read_text(encoding="utf-8")


def test_the_marks_of_flexarms_outputs_are_recognised(tmp_path):
    """An FMU's generationTool, a GIF's comment, an MP4's moov metadata (with +faststart, moov comes first)."""
    import zipfile

    from PIL import Image

    from flexarm.export.fmu import is_flexarm_fmu
    from flexarm.viz.animate import VIDEO_MARK, is_flexarm_video

    for tool, ours in (('generationTool="flexarm 0.1.0"', True), ('generationTool="OpenModelica"', False)):
        path = tmp_path / f"{ours}.fmu"
        with zipfile.ZipFile(path, "w") as archive:
            archive.writestr("modelDescription.xml", f'<?xml version="1.0"?><fmiModelDescription {tool}/>')
        assert is_flexarm_fmu(path) is ours
    frames = [Image.new("P", (8, 8), k) for k in range(2)]
    for comment, ours in ((VIDEO_MARK, True), (b"holiday", False)):
        path = tmp_path / f"{ours}.gif"
        frames[0].save(path, format="GIF", save_all=True, append_images=frames[1:], comment=comment)
        assert is_flexarm_video(path) is ours

    def box(kind, payload):
        return (8 + len(payload)).to_bytes(4, "big") + kind + payload

    for meta, ours in ((b"\xa9cmt" + VIDEO_MARK, True), (b"\xa9cmt" + b"holiday", False)):
        path = tmp_path / f"{ours}.mp4"
        path.write_bytes(box(b"ftyp", b"isom\0\0\2\0") + box(b"moov", box(b"udta", meta)) + box(b"mdat", b"\0" * 64))
        assert is_flexarm_video(path) is ours
    # a moov box with a 64-bit size (size 1, then the largesize after the type): its content starts 16 bytes in.
    # The box after it spells the mark's tail in its header (size b" ani", type b"mate"): read 8 bytes too far,
    # the content "...flexarm" ran on into it and the user's file passed for flexarm's.
    def large_box(kind, payload):
        return (1).to_bytes(4, "big") + kind + (16 + len(payload)).to_bytes(8, "big") + payload

    head, tail = VIDEO_MARK[:-8], VIDEO_MARK[-8:]
    for moov, ours in ((large_box(b"moov", box(b"udta", b"\xa9cmt" + VIDEO_MARK)), True),
                       (large_box(b"moov", box(b"udta", b"\xa9cmt" + head)), False)):
        path = tmp_path / f"large_{ours}.mp4"
        path.write_bytes(box(b"ftyp", b"isom\0\0\2\0") + moov + tail + b"\0" * 64)
        assert is_flexarm_video(path) is ours
    # a largesize box before moov is stepped over by its 64-bit size
    path = tmp_path / "large_free.mp4"
    path.write_bytes(box(b"ftyp", b"isom\0\0\2\0") + large_box(b"free", b"\0" * 24)
                     + box(b"moov", box(b"udta", b"\xa9cmt" + VIDEO_MARK)))
    assert is_flexarm_video(path)
    (tmp_path / "notes.mp4").write_text("mine")
    assert not is_flexarm_fmu(tmp_path / "notes.mp4") and not is_flexarm_video(tmp_path / "notes.mp4")


@pytest.mark.parametrize("args, needle", [
    (["analyze", "frequencies", "fast", "--vary", "g", "--values", "-1,0"], "arm.g = -1.0 is out of range"),
    (["sweep", "base", "--grid", "arm.EI=500", "--set", "-5"], "-5"),
    # minus infinity was read as an option too: "argument --output-step: expected one argument"
    (["compare", "base", "--output-step", "-inf"], "--output-step -inf is invalid: must be a finite number > 0"),
    (["analyze", "frequencies", "base", "--theta", "-Infinity"], "--theta -inf is invalid: must be a finite number"),
    (["analyze", "frequencies", "fast", "--vary", "g", "--values", "-inf,0"], "--values '-inf,0' is invalid"),
])
def test_a_value_that_starts_with_a_minus_sign_is_a_value_not_an_option(tmp_path, capsys, args, needle):
    # argparse before CPython 3.12.7 read "-1,0" as an unknown option ("expected one argument"): every command's
    # parser reads a word of "-" and a digit as a value (cli.NEGATIVE_NUMBER), which then meets its own check
    line = one_line_error(capsys, main(args + ["--out", str(tmp_path / "out")]), needle)
    assert "expected one argument" not in line
