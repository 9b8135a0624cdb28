"""The command line as a careless or hostile user drives it: a parameter given twice, an empty option, a value
that cannot work, an output folder of another command, a read-only package, a cache shared with other checkouts.

Each error is one line naming the parameter, its value and what is allowed, exit status 2, no traceback; each
case is cheap (refused before any simulation, or a library call without a run).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from flexarm.cli import _parser, main
from flexarm.commands import analyze_frequencies, modes, plan, sweep
from flexarm.errors import ParameterError

from cli_checks import one_line_error


# --------------------------------------------------------------------------- a parameter given twice

@pytest.mark.parametrize("command", [
    ["config", "base"], ["run", "base", "--no-figures"], ["analyze", "frequencies", "base"],
    ["sweep", "base", "--grid", "arm.EI=500,1000", "--dry-run"], ["design", "fast"], ["init", "my_arm"],
])
def test_a_parameter_set_twice_to_different_values_is_refused_naming_both(tmp_path, capsys, monkeypatch, command):
    """``--set g=0 --set arm.g=1``: the last used to win silently; now one line names the parameter and both
    values, before any work, in every command that takes --set."""
    monkeypatch.chdir(tmp_path)
    code = main(command + ["--set", "g=0", "--set", "arm.g=1"])
    one_line_error(capsys, code, "--set arm.g is given twice with different values", "g=0", "arm.g=1")
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_the_same_value_twice_and_a_drive_given_both_ways(capsys):
    """The same value twice (0 and 0.0 are one value) passes; ``axes.phi=free`` is ``axes.phi.drive=free``."""
    assert main(["config", "base", "--set", "g=0", "--set", "arm.g=0.0"]) == 0
    capsys.readouterr()
    one_line_error(capsys, main(["config", "base", "--set", "axes.phi=free", "--set", "axes.phi.drive=prescribed"]),
                   "axes.phi.drive is given twice")


def test_a_sampled_parameter_given_twice_is_refused(capsys):
    """Two ``--sample`` of one parameter: the second replaced the first silently."""
    code = main(["sweep", "base", "--sample", "arm.EI=uniform:500:600", "--sample", "arm.EI=uniform:1:2", "--dry-run"])
    one_line_error(capsys, code, "--sample arm.EI=… is invalid: arm.EI is already swept by --sample")


@pytest.mark.parametrize("sample, said", [
    ("arm.EI=uniform:3:1", "high = 1.0 is out of range: must be > low = 3.0"),
    ("arm.EI=normal:3:-1", "std = -1.0 is out of range: must be > 0"),
    ("arm.EI=loguniform:0:3", "low = 0.0 is out of range: must be > 0"),
])
def test_a_sampled_distribution_out_of_range_is_named_as_typed(capsys, sample, said):
    """``--sample arm.EI=uniform:3:1`` was told ``sweep.sample.parameters.arm.EI.high = 1.0 …``, the spec file's
    table, which a command user never typed; it is named as typed, as --perturb's and --to's entries are.  A spec's
    table (or its dict from Python) keeps the table's path."""
    from flexarm.sweep import Sweep

    code = main(["sweep", "base", "--sample", sample, "--dry-run"])
    line = one_line_error(capsys, code)
    assert line == f"flexarm: error: --sample {sample}: {said}", line
    key, _, spec = sample.partition("=")
    kind, *numbers = spec.split(":")
    entries = dict(zip(("mean", "std") if kind == "normal" else ("low", "high"), map(float, numbers)))
    with pytest.raises(ParameterError, match=r"^sweep: sweep\.sample\.parameters\.arm\.EI\." + said.replace(
            ".", r"\.").replace("(", r"\(") + "$"):
        Sweep.from_dict({"sweep": {"scenario": "base", "sample": {"n": 4, "parameters": {
            key: {"distribution": kind, **entries}}}}})


@pytest.mark.parametrize("key, needle", [
    ("axes.r.led", "unknown parameter 'axes.r.led'; did you mean 'axes.r.lead'?"),
    ("axes.x.lead", "unknown parameter 'axes.x'; valid keys of [axes]: r, theta, phi"),
])
def test_a_misspelt_axis_key_in_a_sweep_is_one_line_not_one_per_point(tmp_path, capsys, key, needle):
    """An unknown axis or axis field was refused point by point: a 100-point sweep printed 100 lines of it."""
    code = main(["sweep", "fast", "--grid", f"{key}=0.01,0.02", "--range", "arm.EI=100:200:50", "--quiet",
                 "--out", str(tmp_path / "s")])
    one_line_error(capsys, code, needle)
    assert not (tmp_path / "s").exists()


def test_an_axis_field_whose_keys_depend_on_its_value_is_still_checked_per_point(capsys):
    """``axes.r.motion.duration`` is a key of some motion profiles: the point's own configuration decides."""
    code = main(["sweep", "fast", "--grid", "axes.r.motion.duration=1,2", "--dry-run", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "the sweep has 2 problems" in err and err.count("axes.r.motion.profile is missing") == 2


# --------------------------------------------------------------------------- plan: an option given empty

@pytest.mark.parametrize("option, needle", [
    (["--to", ""], "--to '' is empty"), (["--to", ","], "--to ',' is empty"),
    (["--limit", ""], "--limit '' is empty"), (["--rate-limit", " "], "--rate-limit ' ' is empty"),
    (["--velocity-limit", ""], "--velocity-limit '' is empty"), (["--bound", ","], "--bound ',' is empty"),
])
def test_an_empty_plan_option_is_refused_not_taken_as_not_given(tmp_path, capsys, option, needle):
    """``--to ""`` planned to the scenario's reference without a word (an empty text was "not given"); it is
    refused before the planner is imported (CasADi may be missing), and nothing is written."""
    out = tmp_path / "plan"
    one_line_error(capsys, main(["plan", "fast", *option, "--out", str(out)]), needle)
    assert not out.exists()


# --------------------------------------------------------------------------- solver.first_step below the collapse floor

def test_a_first_step_below_the_collapse_threshold_is_a_range_error_naming_it(capsys):
    """``solver.first_step=1e-300`` ran and ended as a "step-size collapse" blamed on solver.min_step_ratio (the
    step grows ~10 times per step: 100 steps from 1e-300 s stay below min_step_ratio·t_end).  The range now
    follows from that criterion, and the message names first_step, its value and the floor."""
    one_line_error(capsys, main(["config", "base", "--set", "solver.first_step=1e-300"]),
                   "solver.first_step = 1e-300 is out of range", "must be >= solver.min_step_ratio·solver.t_end = 1e-08 s",
                   "<= solver.t_end = 10 s")
    assert main(["config", "base", "--set", "solver.first_step=1e-8"]) == 0  # the floor itself (1e-9 · 10 s)
    # without the collapse criterion (min_step_ratio = 0) any positive first step is allowed
    assert main(["config", "base", "--set", "solver.first_step=1e-300", "--set", "solver.min_step_ratio=0"]) == 0


def test_a_run_from_the_smallest_first_step_completes(tmp_path, capsys):
    """At the floor the run is not stopped as collapsed: its step grows out of the collapse range in a few
    steps (the criterion needs 100 consecutive ones)."""
    out = tmp_path / "run"
    code = main(["run", "base", "--no-figures", "--quiet", "--set", "solver.t_end=0.2",
                 "--set", "solver.first_step=2e-10", "--out", str(out)])
    assert code == 0, capsys.readouterr().err


# --------------------------------------------------------------------------- derive: where the generated code goes

def test_derive_of_a_count_not_shipped_writes_into_the_cache_runs_read(tmp_path, capsys, monkeypatch):
    """``flexarm derive --n 5`` wrote eom_n5.py into the package (site-packages for an installed flexarm); it
    goes where a run looks for a derived count, the cache's version folder.  (SymPy is replaced by stand-ins:
    where the files go is the point, not the minutes of the derivation.)"""
    import flexarm.derivation.__main__ as derivation
    from flexarm.generated import equations_available

    monkeypatch.setenv("FLEXARM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(derivation, "derive", lambda n: None)
    monkeypatch.setattr(derivation, "generate_source", lambda n, m: f"# eom {n}\n")
    monkeypatch.setattr(derivation, "generate_linear_source", lambda n, m: f"# lin {n}\n")
    assert not equations_available(5)
    assert main(["derive", "--n", "5"]) == 0
    folder = derivation.version_folder()
    assert (folder / "eom_n5.py").read_text() == "# eom 5\n" and (folder / "lin_n5.py").is_file()
    assert not (derivation.GENERATED_DIR / "eom_n5.py").exists()
    assert equations_available(5)  # a run of modes.n = 5 now loads it instead of deriving
    assert str(folder / "eom_n5.py") in capsys.readouterr().out  # it says where


def test_derive_refuses_to_regenerate_an_installed_package_or_write_an_unwritable_folder(tmp_path, capsys,
                                                                                         monkeypatch):
    """In an installed package (no source checkout around flexarm/generated) regenerating the shipped code would
    change the installation: one line, exit 2, before any derivation; --check still compares.  A folder that
    cannot be written (a read-only checkout or cache) is said before the minutes of SymPy, not as a traceback
    after them."""
    import flexarm.derivation.__main__ as derivation

    derived = []
    monkeypatch.setattr(derivation, "derive", lambda n: derived.append(n))
    installed = tmp_path / "site-packages" / "flexarm" / "generated"
    installed.mkdir(parents=True)
    monkeypatch.setattr(derivation, "GENERATED_DIR", installed)
    for argv in (["derive"], ["derive", "--n", "2"]):
        one_line_error(capsys, main(argv), "are part of the installed package", str(installed), "--check")
    monkeypatch.setattr(derivation, "writable_folder", lambda folder: False)
    monkeypatch.setenv("FLEXARM_CACHE", str(tmp_path / "cache"))
    one_line_error(capsys, main(["derive", "--n", "6"]), str(tmp_path / "cache"), "cannot be written",
                   "set FLEXARM_CACHE")
    assert derived == [] and list(installed.iterdir()) == []


# --------------------------------------------------------------------------- cache --prune in a shared cache folder

def _shared_cache(root):
    """A cache folder shared with another checkout (a kernel of this toolchain from other code), another numba
    (a kernel of another toolchain) and another flexarm version; and this installation's own kernel."""
    import json

    from flexarm import __version__
    from flexarm.compiled import build

    compiled = root / f"v{__version__}" / "compiled"
    compiled.mkdir(parents=True)
    stems = {"own": build.current_kernel_stems()["eom_n2"], "checkout": "closed_loop_eom_n2_00000000000000aa",
             "numba": "closed_loop_eom_n2_00000000000000bb"}
    toolchains = {"own": build._toolchain(), "checkout": build._toolchain(), "numba": "numba 0.1|llvmlite 0.1|..."}
    for who, stem in stems.items():
        (compiled / f"{stem}.json").write_text(json.dumps({"toolchain": toolchains[who]}))
        (compiled / f"{stem}.rhs.o").write_bytes(b"x" * 1000)
    other = root / "v0.0.9" / "compiled" / "closed_loop_eom_n2_fedcba9876543210.rhs.o"
    other.parent.mkdir(parents=True)
    other.write_bytes(b"x" * 100)
    return compiled, stems, other


def test_prune_says_what_it_removes_and_whose_it_is_likely_to_be(tmp_path, capsys, monkeypatch):
    """--prune removed the kernels of another checkout or numba sharing the folder without a word; it now says,
    part by part, how many files of whom, and --dry-run lists them and removes nothing."""
    monkeypatch.setenv("FLEXARM_CACHE", str(tmp_path))
    compiled, stems, other = _shared_cache(tmp_path)
    before = sorted(tmp_path.rglob("*"))
    assert main(["cache", "--prune", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert sorted(tmp_path.rglob("*")) == before  # nothing removed
    kernels = next(line for line in out.splitlines() if line.startswith("  compiled kernels:"))
    assert "4 files" in kernels, out  # two stale kernels, each a record and an object file
    assert "2 built by another numba, NumPy, Python or CPU" in kernels, kernels
    assert "2 built by this toolchain from other flexarm code (another checkout" in kernels, kernels
    assert "other flexarm versions: 1 files (100 bytes): of v0.0.9" in out, out
    assert str(compiled / f"{stems['checkout']}.rhs.o") in out and str(other) in out  # each file listed
    assert str(compiled / f"{stems['own']}.rhs.o") not in out
    assert "nothing removed (5 files" in out

    assert main(["cache", "--prune"]) == 0
    out = capsys.readouterr().out
    assert "removing from" in out and "another checkout" in out and "removed 5 files" in out, out
    assert sorted(f.name for f in compiled.iterdir()) == [f"{stems['own']}.json", f"{stems['own']}.rhs.o"]
    one_line_error(capsys, main(["cache", "--dry-run"]), "--dry-run lists what --prune or --clear would remove")


# --------------------------------------------------------------------------- an unshipped mode count: minutes of SymPy

def test_a_derivation_on_first_use_says_its_estimate_up_front_and_stops_on_ctrl_c(tmp_path):
    """``flexarm config base --set modes.n=8`` starts a SymPy derivation of tens of seconds: the line before it
    gives its estimate (flexarm.progress.derivation_estimate_s, as flexarm derive says it) and that Ctrl-C stops
    it; Ctrl-C then ends the command with exit 130, one line, and no half-written module in the cache."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    import flexarm
    from flexarm.progress import derivation_estimate_s, duration_text

    src = str(Path(flexarm.__file__).resolve().parents[1])
    cache = tmp_path / "cache"
    env = {**os.environ, "PYTHONPATH": src, "FLEXARM_CACHE": str(cache)}
    proc = subprocess.Popen([sys.executable, "-m", "flexarm", "config", "base", "--set", "modes.n=8"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
    try:
        first = proc.stderr.readline()
        time.sleep(0.3)  # inside SymPy
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert first.startswith("flexarm: deriving the equations of motion for n = 8 modes (first use; "), first
    assert f"about {duration_text(derivation_estimate_s(8))} of SymPy" in first and "Ctrl-C stops it" in first, first
    assert proc.returncode in (130, -signal.SIGINT), err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines == ["flexarm: interrupted; nothing half-written was left"], err
    assert out == "" and not list(cache.rglob("eom_n8*"))


# --------------------------------------------------------------------------- identify: an honest long record

def _record(folder, seconds: float, rate: float, time_scale: float = 1.0, extra: str = ""):
    """A measured CSV of ``seconds`` at ``rate`` (Hz) and its spec; the time column multiplied by
    ``time_scale`` (1000: logged in ms)."""
    import numpy as np

    t = np.arange(int(round(seconds * rate)) + 1) / rate
    data = np.zeros((t.size, 5))
    data[:, 0] = t * time_scale
    data[:, 1] = 1e-3 * np.sin(2.0 * t)
    np.savetxt(folder / "data.csv", data, delimiter=",", header="t,enc_theta,F_c,T_c_theta,T_c_phi", comments="",
               fmt="%.10g")
    (folder / "spec.toml").write_text(f"""
name = "long"
[parameters]
"arm.EI" = {{ bounds = [500.0, 2000.0] }}
[[experiment]]
name = "move"
data = "data.csv"
scenario = "base"
{extra}
efforts = {{ F_c = {{ column = "F_c", unit = "N" }}, T_c_theta = {{ column = "T_c_theta", unit = "N*m" }}, T_c_phi = {{ column = "T_c_phi", unit = "N*m" }} }}
[experiment.channels]
theta = {{ column = "enc_theta", unit = "rad", noise = 1e-5 }}
""", encoding="utf-8")


def _check_time_unit(folder):
    from flexarm.identification.data import measured
    from flexarm.identification.experiment import check_time_unit
    from flexarm.identification.spec import load_spec
    from flexarm.scenarios import load_scenario

    experiment = load_spec(folder / "spec.toml").experiments[0]
    check_time_unit(experiment, measured(experiment), load_scenario(experiment.scenario, list(experiment.overrides)))


def test_an_honest_long_record_passes_the_time_unit_check_and_one_in_ms_is_still_refused(tmp_path):
    """A record 200 times the scenario's horizon (2000 s at 1 kHz against the base run's 10 s; here 20 s against
    0.1 s, the same ratio in a tenth of the rows) was refused as "time in ms" unless the spec stated a horizon.
    Its step (1 ms) is finer than the scenario's output step: a log in ms read as s would have steps 1000 times
    too long as well.  A record whose time is in ms is still refused."""
    from flexarm.errors import ParameterError

    honest = tmp_path / "honest"
    honest.mkdir()
    _record(honest, 20.0, 1000.0, extra='set = ["solver.t_end=0.1"]')
    _check_time_unit(honest)
    in_ms = tmp_path / "in_ms"
    in_ms.mkdir()
    _record(in_ms, 5.0, 1000.0, time_scale=1000.0, extra='set = ["solver.t_end=1"]')  # 5 s logged in ms
    with pytest.raises(ParameterError, match="time column 't' has no unit in the spec") as info:
        _check_time_unit(in_ms)
    assert "read in 's' spans 5000 s" in str(info.value) and "read in 'ms' it spans 5 s" in str(info.value)


# --------------------------------------------------------------------------- identify --out a run's folder

def test_identify_into_a_run_folder_writes_beside_the_run_and_drops_none_of_its_files(tmp_path, capsys):
    """``flexarm identify SPEC --out DIR`` with DIR a folder ``flexarm run`` wrote: the identification goes
    beside the run (identify replaces only the files its own fit.json lists, and carries every other file over),
    the run's files are byte for byte as they were, and a later ``flexarm run`` into DIR keeps identify's."""
    from identification_ringdown import HELD, record_ringdown, ringdown_spec

    hold = HELD + ["initial.q1=[0.001, 0.0]"]
    record_ringdown(tmp_path, hold, {"strain_V": {"noise": 1e-6}}, seed=3, t_end=0.6)
    (tmp_path / "spec.toml").write_text(ringdown_spec('"arm.EI" = { bounds = [500.0, 2000.0], start = 1100.0 }',
                                                      'strain_V = { column = "strain_V", unit = "1", noise = 1e-6 }',
                                                      hold, extra="window = [0.0, 0.5]"), encoding="utf-8")
    folder = tmp_path / "run"
    run = ["run", "base", "--no-figures", "--quiet", "--set", "solver.t_end=0.1", "--out", str(folder)]
    assert main(run) == 0
    written = {p.name: p.read_bytes() for p in folder.iterdir()}
    assert {"run.json", "timeseries.csv"} <= set(written)
    assert main(["identify", str(tmp_path / "spec.toml"), "--out", str(folder), "--quiet", "--no-figures",
                 "--jobs", "1"]) == 0, capsys.readouterr().err
    after = {p.name: p.read_bytes() for p in folder.iterdir()}
    assert {name: after.get(name) for name in written} == written  # the run's files, untouched
    assert {"fit.json", "identified.toml"} <= set(after)
    capsys.readouterr()
    assert main(run) == 0
    assert "fit.json (not written by flexarm run)" in capsys.readouterr().out  # said, and kept
    assert (folder / "fit.json").read_bytes() == after["fit.json"]


# --------------------------------------------------------------------------- found trying mistakes

@pytest.mark.parametrize("option, needle", [
    (["--timeout", "-1"], "--timeout -1.0 is out of range: must be > 0"),
    (["--timeout", "nan"], "--timeout nan is invalid"),
    (["--connect-timeout", "-1", "--scheduler", "local:1"], "--connect-timeout -1.0 is out of range: must be > 0"),
])
def test_sweep_refuses_a_bad_timeout_before_it_starts_and_in_a_dry_run(tmp_path, capsys, option, needle):
    """--timeout -1 was refused only after the sweep's first line ("sweep of 2 points ..."), and --dry-run
    accepted it: now one line before anything, in both."""
    out = tmp_path / "sweep"
    for extra in (["--out", str(out)], ["--dry-run"]):
        one_line_error(capsys, main(["sweep", "base", "--grid", "arm.EI=1000,1100", *option, *extra]), needle)
    assert not out.exists()


def test_a_name_with_a_non_ascii_letter_is_refused_saying_ascii(tmp_path, capsys, monkeypatch):
    """``flexarm init "ü arm"`` said "must be letters, digits, ..." of a name made of letters: the allowed ones
    are ASCII (a run's name is its folder, and more)."""
    monkeypatch.chdir(tmp_path)
    one_line_error(capsys, main(["init", "ü arm"]), "name 'ü arm' is invalid", "ASCII letters")
    one_line_error(capsys, main(["config", "base", "--set", "name=ü"]), "name = 'ü'", "ASCII letters")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("option, needle", [
    (["--controllers", "servo,servo"], "'servo' is given twice"), (["--controllers", ""], "is empty"),
    (["--controllers", "nosuch"], "'nosuch' names no controller"), (["--jobs", "0"], "--jobs 0 is out of range"),
    (["--timeout", "-5"], "--timeout -5.0 is out of range"),
])
def test_compare_refuses_its_options_before_it_says_it_is_comparing(tmp_path, capsys, option, needle):
    """These were refused after the "flexarm: comparing ..." line (two lines, the first saying it had begun)."""
    out = tmp_path / "cmp"
    code = main(["compare", "fast", *option, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("flexarm: error: ") and needle in err, err
    assert not out.exists()


@pytest.mark.parametrize("command, needle", [
    (["compare", "fast", "--perturb", "arm.EII=900"], "--perturb arm.EII: unknown parameter"),
    (["compare", "fast", "--perturb", "arm.EI=900,x"], "--perturb arm.EI: 'x' is not a number"),
    (["compare", "fast", "--perturb", "arm.EI"], "--perturb 'arm.EI' is invalid: give KEY=v1,v2,..."),
    (["compare", "fast", "--controllers", "servo,pidd"], "--controllers: 'pidd' names no controller"),
    # (a --check was named as "--perturb arm.EII": the two options share the parser)
    (["tune", "fast", "--tune", "servo.omega_phi=10:50", "--check", "arm.EII=1"], "--check arm.EII: unknown parameter"),
    (["tune", "fast", "--tune", "servo.omega_phi=10:50", "--perturb", "arm.mp=x"], "--perturb arm.mp: 'x' is not a"),
])
def test_compare_and_tune_name_their_arm_options_as_typed(tmp_path, capsys, command, needle):
    out = tmp_path / "o"
    code = main([*command, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err, err
    assert err.splitlines()[-1].startswith(f"flexarm: error: {needle}"), err
    assert not out.exists()


def test_sweep_says_when_the_command_line_replaces_a_value_of_its_spec_file(tmp_path, capsys):
    """A sweep spec's grid key or ``set`` value given again on the command line: the command line wins (as it
    does over a scenario file), and says so in one note each, instead of replacing it silently."""
    spec = tmp_path / "spec.toml"
    spec.write_text('[sweep]\nscenario = "base"\nset = ["solver.t_end=8"]\n[sweep.grid]\n"arm.EI" = [500.0, 1000.0]\n'
                    '"arm.mp" = [0.1, 0.2]\n', encoding="utf-8")
    assert main(["sweep", str(spec), "--grid", "arm.EI=700", "--set", "solver.t_end=3", "--dry-run"]) == 0
    captured = capsys.readouterr()
    notes = [line for line in captured.err.splitlines() if line.startswith("flexarm: note: ")]
    assert notes == ["flexarm: note: --grid arm.EI=… replaces the spec's arm.EI",
                     "flexarm: note: --set solver.t_end=3 replaces the spec's set solver.t_end=8"], captured.err
    assert len(captured.out.splitlines()) == 2 and "arm.EI=700" in captured.out  # 1 x 2 points
    assert main(["sweep", str(spec), "--set", "solver.t_end=8.0", "--dry-run"]) == 0  # the same value: no note
    assert "note" not in capsys.readouterr().err


@pytest.mark.parametrize("option, needle", [
    (["--tune", "servo.omega_ph=10:50"], "did you mean 'servo.omega_phi'"),  # was scipy's RuntimeError, exit 1
    (["--tune", "arm.EI=-5:10"], "--tune arm.EI=-5:10: its LOW end is not allowed: arm.EI = -5.0 is out of range"),
    (["--tune", "controller.type=1:2"], "controller.type is not a number"),
    (["--tune", "servo.omega_phi=10:50", "--budget", "0"], "--budget 0 is out of range: must be an integer >= 5"),
])
def test_tune_refuses_an_unknown_parameter_or_a_range_outside_its_values_before_tuning(tmp_path, capsys, option,
                                                                                      needle):
    """An unknown --tune parameter, or a range reaching outside the parameter's allowed values, failed inside the
    optimiser as a traceback (scipy's RuntimeError, exit 1) after the "flexarm: tuning ..." line; a bad --budget
    came after that line too.  Now one line, exit 2, nothing written."""
    out = tmp_path / "tune"
    code = main(["tune", "fast", *option, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("flexarm: error: ") and needle in err, err
    assert not out.exists()


def test_identify_refuses_a_device_or_a_pipe_as_its_data_instead_of_reading_it_for_ever(tmp_path, capsys):
    """``flexarm identify --modal /dev/zero`` read the device until memory ran out (a FIFO: until a writer came);
    the data file is now read as every file flexarm is given (flexarm.input_files: a regular file, bounded,
    UTF-8), with one line saying what it is instead."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    import flexarm

    env = {**os.environ, "PYTHONPATH": str(Path(flexarm.__file__).resolve().parents[1])}
    proc = subprocess.run([sys.executable, "-m", "flexarm", "identify", "--modal", "/dev/zero"], capture_output=True,
                          text=True, timeout=60, env=env)
    assert proc.returncode == 2 and proc.stderr == ("flexarm: error: data file '/dev/zero': a character device, not "
                                                    "a regular file: give a file\n"), proc.stderr
    latin = tmp_path / "ring.csv"
    latin.write_bytes(b"t,gauge\n0,1\n\xe9,2\n")
    one_line_error(capsys, main(["identify", "--modal", str(latin)]), "not UTF-8 text (an invalid byte at line 3")


_EXPERIMENT = ('[[experiment]]\nname = "t"\ndata = "d.csv"\nscenario = "base"\n'
               'efforts = { F_c = { column = "F_c", unit = "N" } }\n'
               'channels = { strain_V = { column = "g", unit = "1", noise = 1e-6 } }\n')
_PARAMETERS = '[parameters]\n"arm.EI" = { bounds = [500.0, 2000.0] }\n'


@pytest.mark.parametrize("spec, needle", [
    (_PARAMETERS + _EXPERIMENT.replace("scenario =", "scenaro ="), "unknown key(s) 'scenaro' (did you mean 'scenario'?)"),
    (_PARAMETERS.replace("[parameters]", "[paramters]") + _EXPERIMENT, "'paramters' (did you mean 'parameters'?)"),
    (_PARAMETERS.replace("] }", "], strat = 1000.0 }") + _EXPERIMENT, "'strat' (did you mean 'start'?)"),
    (_PARAMETERS + _EXPERIMENT + '[fit]\nmodel_eror = "none"\n',
     "unknown option(s) 'model_eror' (did you mean 'model_error'?)"),
])
def test_a_misspelt_key_of_an_identification_spec_gets_a_did_you_mean(tmp_path, capsys, spec, needle):
    """The spec's unknown keys were listed with every allowed one; the closest is now named, as for --set."""
    (tmp_path / "spec.toml").write_text(spec, encoding="utf-8")
    one_line_error(capsys, main(["identify", str(tmp_path / "spec.toml"), "--out", str(tmp_path / "o")]), needle)


def _no_runs(monkeypatch):
    """Make any sweep of runs fail the test: what is refused must be refused before the first batch."""
    import flexarm.sweep

    def run_sweep(*args, **kwargs):
        raise AssertionError("a sweep of runs was started")

    monkeypatch.setattr(flexarm.sweep, "run_sweep", run_sweep)


def test_tune_refuses_a_limit_on_a_metric_the_runs_do_not_have(tmp_path, capsys, monkeypatch):
    """``--limit nosuch=1``: no candidate could ever meet a limit on a metric that does not exist, so every one
    was 'infeasible' and the command ended with exit 3 after its whole budget; then it was found at the first
    completed run, after a batch of runs; now before any run (and before the 'tuning' line), one line naming the
    limit, the closest metric and the metrics there are (the misspelt objective is refused by argparse)."""
    _no_runs(monkeypatch)
    out = tmp_path / "tune"
    code = main(["tune", "fast", "--tune", "servo.omega_phi=30:50", "--limit", "tip_peak_totl=0.05",
                 "--method", "nelder-mead", "--budget", "4", "--set", "t_end=0.5", "--out", str(out)])
    line = one_line_error(capsys, code, "--limit tip_peak_totl=0.05: unknown metric 'tip_peak_totl'; did you mean "
                          "'tip_peak_total'?", "peak_F_c", "max_abs_q11")
    assert "status" not in line.partition("metrics of these runs: ")[2].rstrip(")").split(", ")  # numbers only
    assert not out.exists()


@pytest.mark.parametrize("limit, needle", [
    ("peak_T_c_phi<=60", "--limit 'peak_T_c_phi<=60' is invalid: give METRIC=VALUE"),  # was metric 'peak_T_c_phi<'
    ("peak_T_c_phi", "--limit 'peak_T_c_phi' is invalid: give METRIC=VALUE"),  # (its example was r=2,theta=0.5)
    ("peak_T_c_phi=inf", "--limit peak_T_c_phi=inf is out of range: must be > 0 and finite"),
    ("peak_F1=60", "unknown metric 'peak_F1'"),  # the two-mass inputs' peaks are no metric of the arm
])
def test_tune_refuses_a_malformed_limit_before_any_run(capsys, monkeypatch, limit, needle):
    """A limit written as a comparison, without its value or infinite is refused before any run."""
    _no_runs(monkeypatch)
    one_line_error(capsys, main(["tune", "fast", "--tune", "servo.omega_phi=30:50", "--limit", limit]), needle)


def test_tune_from_python_refuses_an_unknown_limit_before_any_run(tmp_path, monkeypatch):
    """:func:`flexarm.optimize.tune` checks the constraints' metrics before its first batch too."""
    from flexarm.errors import ParameterError
    from flexarm.optimize import TuneProblem, tune

    _no_runs(monkeypatch)
    problem = TuneProblem("two-mass", parameters={"servo.omega_phi": (10.0, 50.0)}, constraints={"peak_F_c": 1.0})
    with pytest.raises(ParameterError, match=r"constraints\['peak_F_c'\] = 1.0: unknown metric 'peak_F_c'"):
        tune(problem, tmp_path / "t", budget=5)


@pytest.mark.parametrize("command, needle", [
    (["sweep", "fast", "--grid", "arm.EI=1000,1100", "--dry-run", "--connect-timeout", "5"],
     "--connect-timeout 5 applies only with --scheduler"),
    (["tune", "fast", "--tune", "servo.omega_phi=10:50", "--connect-timeout", "5"],
     "--connect-timeout 5 applies only with --scheduler"),
    (["identify", "spec.toml", "--connect-timeout", "5", "--out", "o"],
     "--connect-timeout 5 applies only with a Dask scheduler (--scheduler, or the spec's [fit] scheduler"),
    (["sweep", "fast", "--grid", "arm.EI=1000,1100", "--dry-run", "--no-dashboard"],
     "--no-dashboard applies only with --scheduler local[:N]"),
    (["sweep", "fast", "--grid", "arm.EI=1000,1100", "--dry-run", "--no-dashboard", "--scheduler", "tcp://h:8786"],
     "--no-dashboard applies only with --scheduler local[:N]"),
])
def test_the_dask_options_without_a_dask_scheduler_are_refused(tmp_path, capsys, monkeypatch, command, needle):
    """``--connect-timeout`` without ``--scheduler`` (local worker processes: nothing to connect to) and
    ``--no-dashboard`` without a local Dask cluster were ignored without a word; refused before any run."""
    monkeypatch.chdir(tmp_path)
    _no_runs(monkeypatch)
    (tmp_path / "spec.toml").write_text(_PARAMETERS + _EXPERIMENT, encoding="utf-8")
    (tmp_path / "d.csv").write_text("t,F_c,g\n0,0,0\n0.001,0,0\n0.002,0,0\n", encoding="utf-8")
    one_line_error(capsys, main(command), needle)
    assert not (tmp_path / "o").exists()


def test_the_dask_options_with_a_dask_scheduler_pass(capsys):
    """With ``--scheduler local:1`` both apply (the dry run contacts nothing)."""
    assert main(["sweep", "fast", "--grid", "arm.EI=1000,1100", "--dry-run", "--scheduler", "local:1",
                 "--no-dashboard", "--connect-timeout", "5"]) == 0
    capsys.readouterr()


def test_tune_evaluates_at_most_its_budget(tmp_path, capsys):
    """``--budget`` is the most candidates evaluated: SciPy's differential evolution has at least 5 members per
    generation, so --budget 4 gave 10 candidates (1 parameter) and 16 (2 parameters); now a budget below one
    population is refused and a small one is kept."""
    import json

    code = main(["tune", "fast", "--tune", "servo.omega_phi=30:50", "--budget", "4", "--out", str(tmp_path / "a")])
    one_line_error(capsys, code, "--budget 4 is out of range: must be an integer >= 5 and <= 1000000 (candidates "
                   "evaluated at most; differential evolution's: 5 at least, SciPy's smallest population, or use "
                   "--method nelder-mead)")
    out = tmp_path / "b"
    code = main(["tune", "fast", "--tune", "servo.omega_phi=30:50,servo.zeta_phi=0.5:1.5", "--budget", "6",
                 "--set", "t_end=0.3", "--out", str(out)])
    capsys.readouterr()
    assert code in (0, 3)  # 0.3 s is too short to settle: no candidate meets the objective, which is not the point
    report = json.loads((out / "tune.json").read_text())
    assert 5 <= report["evaluations"] <= 6 and report["runs"] <= 6, report["evaluations"]


@pytest.mark.parametrize("overrides, needle", [
    (["servo.omega_phi=1e308"], "the phi servo's gains overflow (k_p = α ω² = inf, k_d = 2 ζ ω α = inf) with "
                                "servo.omega_phi = 1e+308 rad/s, servo.zeta_phi = 1"),
    (["servo.omega_r=1e200", "servo.ki_rule=breakaway"], "the r servo's gains overflow (k_p = α ω² = inf, k_I = nan"),
    # the reproducer "infinite mass": a payload that passes its own check and overflows the servo's gains (it ran
    # into a non-finite state at t = 0)
    (["arm.mp=1e307"], "the theta servo's gains overflow (k_p = α ω² = inf) with servo.omega_theta = 4 rad/s"),
])
def test_a_servo_whose_gains_overflow_is_refused_naming_why(tmp_path, capsys, overrides, needle):
    """A finite ω (or payload) whose gains k_p = α ω² overflow printed NumPy's overflow warnings with source
    lines, then the run failed at t = 0 (u not finite, exit 3); now one line names the axis' parameters, the arm's
    nominal inertia and the gains."""
    out = tmp_path / "run"
    code = main(["run", "base", *sum((["--set", o] for o in overrides), []), "--no-figures", "--out", str(out)])
    one_line_error(capsys, code, needle, "must give finite gains")
    assert not out.exists()


# --------------------------------------------------------------------------- the options a user typed

@pytest.mark.parametrize("command, needle", [
    (["sweep", "fast", "--grid", "arm.EI=1000,1100", "--dry-run", "--jobs", "0"],
     "--jobs 0 is out of range: must be an integer >= 1 (worker processes)"),
    (["sweep", "fast", "--grid", "arm.EI=1000,1100", "--dry-run", "--jobs", "3", "--scheduler", "local:2"],
     "--jobs 3 contradicts --scheduler local:2; give one of them"),
    (["sweep", "fast", "--grid", "arm.EI=1000,1100", "--dry-run", "--scheduler", "nowhere"],
     "--scheduler 'nowhere' is invalid: must be local, local:N or a scheduler address"),
    (["tune", "fast", "--tune", "servo.omega_phi=10:50", "--jobs", "0"], "--jobs 0 is out of range"),
    (["compare", "fast", "--jobs", "100000"], "--jobs 100000 is out of range: must be an integer from 1 to "),
    (["tune", "fast", "--tune", "servo.omega_phi=10:50", "--scheduler", "local:0"],
     "--scheduler 'local:0' is invalid: local:N needs an integer N >= 1"),
    (["identify", "spec.toml", "--scheduler", "local:x"], "--scheduler 'local:x' is invalid"),
    (["tune", "fast", "--tune", "servo.omega_phi=10:50", "--connect-timeout", "0"],
     "--connect-timeout 0.0 is out of range: must be > 0"),
    (["identify", "spec.toml", "--scheduler", "local:2", "--connect-timeout", "0"],
     "--connect-timeout 0.0 is out of range: must be > 0"),
])
def test_the_engine_and_fmu_options_are_named_as_the_user_typed_them(tmp_path, capsys, monkeypatch, command, needle):
    """The command line's messages name its options (``--jobs 0``), not the Python keywords the library's messages
    name (``jobs = 0``: tests/test_api_misuse.py); refused before anything is written.  (``flexarm export fmu``'s
    --fmi and --kind are argparse's choices, below.)"""
    monkeypatch.chdir(tmp_path)
    line = one_line_error(capsys, main(command), needle)
    assert "jobs = " not in line and "scheduler = " not in line and "fmi_version" not in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("option, needle", [(["--fmi", "4"], "argument --fmi: invalid choice: 4"),
                                            (["--kind", "cd"], "argument --kind: invalid choice: 'cd'")])
def test_export_fmu_names_its_options_not_export_fmus_keywords(tmp_path, capsys, monkeypatch, option, needle):
    """argparse refuses them (its usage line and one error line, exit 2) before export_fmu, whose own messages
    name its keywords fmi_version and kinds."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_:
        main(["export", "fmu", "fast", *option])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and needle in err and "Traceback" not in err
    assert "fmi_version" not in err and "kinds" not in err and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("spec, needle", [
    ('[sweep]\nscenaro = "fast"\ngrid = { "arm.EI" = [1000.0] }\n',
     "unknown key(s) in [sweep]: 'scenaro' (did you mean 'scenario'?) (known: grid, metrics, points, sample, "
     "scenario, set, zip)"),
    ('[sweep]\nscenario = "fast"\ngird = { "arm.EI" = [1000.0] }\n', "'gird' (did you mean 'grid'?)"),
    ('[sweep]\nscenario = "fast"\ngrid = { "arm.EI" = [1000.0] }\nmetrics = { settling_fracton = 0.02 }\n',
     "keys are settling_fraction, settling_floor, tip_band, late_fraction, settling_dwell (unknown: "
     "'settling_fracton' (did you mean 'settling_fraction'?))"),
    ('[sweep]\nscenario = "fast"\n[sweep.sample]\nn = 2\nmethd = "sobol"\n'
     '[sweep.sample.parameters]\n"arm.EI" = { distribution = "uniform", low = 900.0, high = 1100.0 }\n',
     "unknown key(s) in [sweep.sample]: 'methd' (did you mean 'method'?)"),
    ('[sweep]\nscenario = "fast"\n[sweep.sample]\nn = 2\n'
     '[sweep.sample.parameters]\n"arm.EI" = { distribution = "uniform", low = 900.0, hihg = 1100.0 }\n',
     "'hihg' (did you mean 'high'?) for distribution 'uniform'"),
])
def test_a_misspelt_key_of_a_sweep_spec_gets_a_did_you_mean(tmp_path, capsys, spec, needle):
    """The spec's own keys, not only the parameters it sweeps: the closest known key is named (one line, exit 2),
    before any run, nothing written."""
    (tmp_path / "sw.toml").write_text(spec, encoding="utf-8")
    one_line_error(capsys, main(["sweep", str(tmp_path / "sw.toml"), "--out", str(tmp_path / "o")]), needle)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("casadi", ["installed", "missing"])
@pytest.mark.parametrize("scenario, goal, names", [("fast", "thta=0.4", "r, theta, phi"), ("two-mass", "x=0.05", "x1")])
def test_plan_refuses_a_goal_of_no_such_axis_before_it_imports_casadi(tmp_path, capsys, monkeypatch, casadi, scenario,
                                                                       goal, names):
    """A misspelt axis of --to was refused only once the planning model was built (CasADi imported; without it the
    missing extra was named instead): now the same line either way, before the "planning" line, nothing written."""
    import sys

    if casadi == "missing":
        monkeypatch.setitem(sys.modules, "casadi", None)  # import casadi raises ImportError
    elif "casadi" not in sys.modules:
        pytest.importorskip("casadi")
    out = tmp_path / "p"
    axis = goal.partition("=")[0]
    code = main(["plan", scenario, "--to", goal, "--limit", "F1=1", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and err.count("\n") == 1, err  # one line: no "planning ..." before
    assert err.startswith(f"flexarm: error: --to {axis}: no such coordinate to move (the goals are of {names})"), err
    assert not out.exists()
    if casadi == "missing":  # the library's check too, before planning_model's import
        from flexarm.errors import ParameterError
        from flexarm.scenarios import load_scenario
        from flexarm.trajectory import PlanRequest, plan_motion

        with pytest.raises(ParameterError, match=f"no such coordinate to move \\(the goals are of {names}\\)"):
            plan_motion(load_scenario(scenario), PlanRequest(goal={axis: 0.05}))


# --------------------------------------------------------------------------- the options, not the keywords

@pytest.mark.parametrize("options, needle", [
    (["--duration", "-1"], "--duration -1.0 is out of range: must be > 0 (duration of the move, s)"),
    (["--residual", "0"], "--residual 0.0 is out of range: must be > 0"),
    (["--degree", "9"], "--degree 9 is out of range: must be an integer >= 1 and <= 6"),
    (["--limit", "F_c=-1"], "--limit F_c=-1.0 is out of range: must be > 0"),
    (["--bound", "theta=0.6:-0.1"], "--bound theta=0.6:-0.1 is out of range: must be LOW:HIGH with LOW < HIGH"),
    (["--objective", "effort"], "--objective effort minimises over a move of given length: give --duration (s)"),
    (["--efforts", "steps", "--rate-limit", "F_c=5"], "--efforts steps is invalid with --rate-limit: "
                                                      "--rate-limit makes the efforts continuous"),
])
def test_plan_names_its_options_in_the_request_checks(tmp_path, capsys, options, needle):
    """PlanRequest words its fields as flexarm plan's options (its names; the keywords for a Python caller:
    tests/test_api_misuse.py): one line, exit 2, before CasADi, nothing written."""
    out = tmp_path / "p"
    one_line_error(capsys, main(["plan", "rigid", *options, "--out", str(out)]), needle)
    assert not out.exists()


@pytest.mark.parametrize("options, needle", [
    (["--bound", "q=0:1"], "--bound q: no such coordinate (bounds apply to r, theta, phi)"),
    (["--bound", "r=5:6"], "--bound r=5:6 leaves nothing of the stroke"),
    (["--velocity-limit", "q=1"], "--velocity-limit q: no such coordinate (of r, theta, phi)"),
    (["--limit", "X=1"], "--limit X: no such input (the planned inputs are F_c, T_c_theta, T_c_phi)"),
    (["--residual", "1e-4"], "--residual needs a flexible model with a tip (modes.n >= 1)"),
    (["--duration", "0.1"], "give a longer --duration or a larger --limit F_c"),
])
def test_plan_names_its_options_in_the_planners_checks(tmp_path, capsys, options, needle):
    """plan_motion's refusals before any solving, worded as the options the user typed (the request's names)."""
    pytest.importorskip("casadi")
    limits = [] if "--limit" in options else ["--limit", "F_c=20,T_c_theta=15,T_c_phi=15"]
    one_line_error(capsys, main(["plan", "rigid", *limits, *options, "--out", str(tmp_path / "p")]), needle)


def test_compare_names_its_plan_residual_option_in_the_planners_check(tmp_path, capsys):
    """flexarm compare --plan-residual gives the planned move's bound: the planner's refusal names that option,
    not plan's --residual (the request's names)."""
    pytest.importorskip("casadi")
    code = main(["compare", "rigid", "--controllers", "plan+servo", "--plan-residual", "1e-4",
                 "--set", "limits.F_c=20", "--set", "limits.T_c_theta=15", "--set", "limits.T_c_phi=15",
                 "--out", str(tmp_path / "c")])
    one_line_error(capsys, code, "--plan-residual needs a flexible model with a tip (modes.n >= 1)")


@pytest.mark.parametrize("options, needle", [
    (["--t-end", "-1"], "--t-end -1.0 is out of range: must be >= 0.002 and <= 1999.998 (the shortened horizon, s;"),
    (["--only", "nope"], "--only nope: not a scenario of the study"),
])
def test_reproduce_names_its_options_before_it_makes_its_folder(tmp_path, capsys, options, needle):
    out = tmp_path / "r"
    one_line_error(capsys, main(["reproduce", "--out", str(out), *options, "--quiet"]), needle)
    assert not out.exists()


# --------------------------------------------------------------------------- one form for an option's value

SWEEP_DRY = ["sweep", "base", "--grid", "arm.EI=1000,1100", "--dry-run"]
SAMPLED_DRY = ["sweep", "base", "--sample", "arm.EI=uniform:900:1100", "--dry-run"]


@pytest.mark.parametrize("command, option, value", [
    (SWEEP_DRY, "--timeout", "-5"), (SWEEP_DRY, "--jobs", "0"), (SWEEP_DRY + ["--scheduler", "local:1"],
                                                                 "--connect-timeout", "0"),
    (SWEEP_DRY, "--batch", "0"), (SAMPLED_DRY, "--samples", "0"), (SAMPLED_DRY, "--seed", "-1"),
    (["compare", "fast"], "--output-step", "0"), (["compare", "fast"], "--timeout", "-1"),
    (["plan", "rigid"], "--duration", "-1"), (["plan", "rigid"], "--refinements", "9"),
    (["tune", "fast", "--tune", "servo.omega_phi=10:50"], "--budget", "0"),
    (["analyze", "tradeoff"], "--jobs", "0"), (["analyze", "tradeoff"], "--t-end", "-1"),
    (["analyze", "stability", "base"], "--points", "0"), (["validate"], "--max-n", "0"),
    (["modes"], "--n", "100"), (["derive", "--check"], "--n", "9"), (["reproduce"], "--t-end", "nan"),
])
def test_an_option_out_of_range_is_named_as_the_user_typed_it(tmp_path, capsys, monkeypatch, command, option, value):
    """``--timeout = -5.0 is out of range`` (check_real given an option) beside ``--jobs 0 is out of range``: now
    every option's refusal says ``--option VALUE`` (the keywords' ``name = value`` is the Python API's and the
    parameters'), one line, exit 2, nothing written."""
    import re

    monkeypatch.chdir(tmp_path)
    line = one_line_error(capsys, main([*command, option, value, "--out", str(tmp_path / "o")]
                                       if command[0] not in ("modes", "derive") else [*command, option, value]))
    said = re.match(r"flexarm: error: (--[a-z-]+) (\S+) is (out of range|invalid)", line)
    assert said and said.group(1) == option, line
    assert said.group(2) in (value, repr(float(value))), line  # (argparse made -5 the float -5.0)
    assert list(tmp_path.iterdir()) == []


def test_no_message_of_the_source_says_option_equals_value():
    """The ``--option = value`` form is gone from every message of the source (an option's value follows it
    as typed, :func:`flexarm.errors.as_given`)."""
    import re
    from pathlib import Path

    import flexarm

    form = re.compile(r"""f?["']--[a-z][a-z-]*( \{[^}]*\}| [A-Za-z_][A-Za-z_0-9.]*)? = """)
    found = [f"{path.name}:{n}: {line.strip()}" for path in Path(flexarm.__file__).parent.rglob("*.py")
             for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if form.search(line)]
    assert not found, found


@pytest.mark.parametrize("variable, needle", [
    ("servo.omega_ph", "unknown sweep variable 'servo.omega_ph'; did you mean 'servo.omega_phi'?"),
    # (was "did you mean 'solver.rtol'?"; now the section's variables, as for an unknown --set key)
    ("solver.qqqqq", "unknown sweep variable 'solver.qqqqq'; the variables of [solver]: method, rtol, atol, t_end, "),
    # the derived variable servo.frequency_scale, which the parameter loading does not know (a bare name was
    # matched against the parameters and the sections: servo_scal was "did you mean 'servo'?", no sweep variable)
    ("frequency_scal", "unknown sweep variable 'frequency_scal'; did you mean 'servo.frequency_scale'?"),
    ("servo_frequency_scal", "unknown sweep variable 'servo_frequency_scal'; did you mean 'servo.frequency_scale'?"),
    ("servo_scal", "unknown sweep variable 'servo_scal'; the variables of [servo]: omega_r, omega_theta, "),
    ("servo.scal", "unknown sweep variable 'servo.scal'; the variables of [servo]: omega_r, omega_theta, "),
    ("EII", "unknown sweep variable 'EII'; did you mean 'arm.EI'?"),  # (a parameter's bare name, as --set's)
    # the axis tables and their fields are sweep variables too (axes_r was "did you mean 'shaper.axes'?")
    ("axes_r", "unknown sweep variable 'axes_r'; did you mean 'axes.r'?"),
    ("axes_r_drve", "unknown sweep variable 'axes_r_drve'; did you mean 'axes.r.drive'?"),
    ("drve", "unknown sweep variable 'drve'; did you mean 'axes.r.drive', 'axes.theta.drive' or 'axes.phi.drive'?"),
])
def test_a_sweep_variable_is_matched_on_its_last_name_within_its_section(capsys, variable, needle):
    line = one_line_error(capsys, main(["sweep", "base", "--grid", f"{variable}=1,2", "--dry-run"]), needle)
    if needle.endswith("?"):
        assert line.endswith(needle), line
    else:  # no variable close: every one of the section listed, the derived one with the parameters
        assert "did you mean" not in line and ("servo" not in variable or line.endswith(", frequency_scale")), line


#: A misspelt name, as a TOML file would hold it ([section] then key; "" for a top-level key), and the hint every
#: way of naming it gets.
SAME_MISTAKES = [
    ("omega_ph", "", "omega_ph", "'servo.omega_phi'"),
    ("servo.omega_ph", "servo", "omega_ph", "'servo.omega_phi'"),
    ("axes.r.drve", "axes.r", "drve", "'axes.r.drive'"),
    ("axes_r", "", "axes_r", "'axes.r'"),  # (the run said 'axes', the sweep 'shaper.axes')
    ("axes_r_drve", "", "axes_r_drve", "'axes.r.drive'"),
    ("drve", "", "drve", "'axes.r.drive', 'axes.theta.drive' or 'axes.phi.drive'"),  # (was 'axes.phi.drive')
    ("servo_omega_ph", "", "servo_omega_ph", "'servo.omega_phi'"),
]


@pytest.mark.parametrize("name, section, key, hint", SAME_MISTAKES)
def test_a_misspelt_name_gets_the_same_suggestion_wherever_it_is_written(tmp_path, capsys, name, section, key,
                                                                         hint):
    """--set (flexarm config/run), --grid (flexarm sweep), a scenario file's table, a sweep file's grid and the
    Python API (load_scenario's overrides, Sweep(...).resolve()) name the same parameter for one mistake: they
    had two implementations that picked differently."""
    from flexarm.errors import ParameterError
    from flexarm.scenarios import load_scenario
    from flexarm.sweep import Sweep, SweepError

    did = f"did you mean {hint}?"
    for command in (["config", "base", "--set", f"{name}=1"], ["sweep", "base", "--grid", f"{name}=1,2", "--dry-run"]):
        assert one_line_error(capsys, main(command), did).endswith(did)
    scenario = tmp_path / "mine.toml"
    scenario.write_text((f"[{section}]\n" if section else "") + f"{key} = 1\n", encoding="utf-8")
    assert one_line_error(capsys, main(["config", str(scenario)]), did).endswith(did)
    spec = tmp_path / "sweep.toml"
    spec.write_text(f'[sweep]\nscenario = "base"\n[sweep.grid]\n"{name}" = [1, 2]\n', encoding="utf-8")
    assert one_line_error(capsys, main(["sweep", str(spec), "--dry-run"]), did).endswith(did)
    with pytest.raises(ParameterError) as info:
        load_scenario("base", [f"{name}=1"])
    assert str(info.value).endswith(did), str(info.value)
    with pytest.raises(SweepError) as info:
        Sweep(scenario="base", grid={name: [1, 2]}).resolve()
    assert info.value.problems[0].endswith(did), info.value.problems


@pytest.mark.parametrize("argv, shown, suggested", [
    (["sweep", "rigid", "--grdi", "arm.mp=1", "--dry-run"], "flexarm sweep: unrecognized option '--grdi'", "--grid"),
    (["analyze", "frequencies", "base", "--thetaa", "1"], "flexarm analyze frequencies: unrecognized option "
                                                          "'--thetaa'", "--theta"),
    (["identify", "--modl", "ring.csv"], "flexarm identify: unrecognized option '--modl'", "--modal"),
    (["list", "extra"], "flexarm list: unexpected argument 'extra'", None)])
def test_a_misspelt_option_is_one_line_naming_the_command_and_the_option_meant(capsys, argv, shown, suggested):
    """--grdi for --grid was argparse's top-level usage and "flexarm: error: unrecognized arguments: --grdi
    arm.mp=1": two lines, the top-level usage, not the command's, and no word of the option meant."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"flexarm: error: {shown}"), err
    assert (f"did you mean {suggested}?" in err) if suggested else ("did you mean" not in err), err
    assert f"flexarm {' '.join(argv[:2] if argv[0] == 'analyze' else argv[:1])} --help" in err


# --------------------------------------------------------------------------- a number literal too large for a float

_BEYOND = "is out of range (beyond the largest float, ±1.8e308)"


@pytest.mark.parametrize("files, command, needles", [
    ({}, ["config", "base", "--set", "arm.EI=1e309"], ["arm.EI = 1e309 " + _BEYOND, "must be a finite number > 0"]),
    # a parameter that allows inf (unlimited) took 1e309 for it without a word
    ({}, ["config", "base", "--set", "limits.F_c=1e309"], ["limits.F_c = 1e309 " + _BEYOND, "(inf allowed)"]),
    ({}, ["config", "base", "--set", "arm.EI=-2e400"], ["arm.EI = -2e400 " + _BEYOND]),
    ({"a.toml": "[limits]\nF_c = 1e309\n"}, ["config", "a.toml"], ["a.toml: limits.F_c = 1e309 " + _BEYOND]),
    ({}, ["sweep", "base", "--grid", "limits.F_c=1e309,1000", "--dry-run"], ["limits.F_c = 1e309 " + _BEYOND]),
    ({"s.toml": '[sweep]\nscenario = "base"\n[sweep.grid]\n"arm.EI" = [1e309, 1000.0]\n'},
     ["sweep", "s.toml", "--dry-run"], ["arm.EI = 1e309 " + _BEYOND]),
    ({}, ["sweep", "base", "--sample", "arm.EI=uniform:1:1e309", "--dry-run"], ["--sample arm.EI=uniform:1:1e309: high = 1e309 " + _BEYOND]),
    ({}, ["sweep", "base", "--range", "arm.EI=100:1e309:5", "--dry-run"],
     ["--range 'arm.EI=100:1e309:5' is invalid: start = 100 and stop = 1e309 must be finite numbers"]),
    ({}, ["tune", "fast", "--tune", "servo.omega_phi=10:1e309"], ["--tune servo.omega_phi=10:1e309 is out of range"]),
    ({}, ["plan", "base", "--to", "r=1e309"], ["--to r=1e309 " + _BEYOND]),
])
def test_a_literal_beyond_the_largest_float_is_refused_as_typed(tmp_path, capsys, monkeypatch, files, command, needles):
    """``1e309`` reads as inf (Python's float, TOML): it was refused as ``arm.EI = inf`` (not what the user typed)
    and taken for unlimited by a parameter that allows inf; now every path refuses it as typed, with the range."""
    monkeypatch.chdir(tmp_path)
    for name, text in files.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    line = one_line_error(capsys, main(command), *needles)
    assert "= inf " not in line and "=inf " not in line


def test_inf_where_it_is_allowed_still_is_and_the_python_api_refuses_an_overflowing_literal(capsys):
    """``limits.F_c = inf`` (unlimited) spelt out is still accepted; ``load_scenario`` refuses the literal."""
    from flexarm.errors import ParameterError
    from flexarm.scenarios import load_scenario

    assert load_scenario("base", ["limits.F_c=inf"]).limits.F_c == float("inf")
    with pytest.raises(ParameterError, match=r"^limits\.F_c = 1e309 is out of range \(beyond the largest float"):
        load_scenario("base", ["limits.F_c=1e309"])


def test_read_float_is_float_except_for_a_literal_that_overflows():
    """The TOML documents' and override values' parse_float: the same float bit for bit, and 1e309 keeps its text
    through a copy and a pickle (a sweep's points travel to worker processes)."""
    import copy
    import math
    import pickle

    from flexarm.errors import OverflowedNumber, read_float

    for text in ("0.1", "-1e-300", "1.7976931348623157e308", "5e-324", "inf", "-inf", "nan", "+1_0.5".replace("_", "")):
        value = read_float(text)
        assert type(value) is float and (value == float(text) or math.isnan(value)), text
    big = read_float("1e309")
    assert isinstance(big, OverflowedNumber) and big == math.inf and repr(big) == "1e309" and f"{big:g}" == "1e309"
    assert repr(copy.deepcopy(big)) == "1e309" and repr(pickle.loads(pickle.dumps(big))) == "1e309"


# --------------------------------------------------------------------------- a misspelt choice

@pytest.mark.parametrize("setting, needle", [
    ("controller.type=lqrr", "controller.type = 'lqrr' is out of range: must be one of 'servo', 'servo+strain', "
                             "'lqr', 'lqg', 'open-loop'; did you mean 'lqr'?"),
    ("controller.type=LQG", "did you mean 'lqg'?"),
    ("axes.phi.drive=fre", "axes.phi.drive = 'fre' is out of range"),
    ("solver.method=radua", "did you mean 'Radau'?"),  # (a case-insensitive choice: matched ignoring case)
    ("shaper.type=zvv", "did you mean 'zv'?"),
    ("reference.table_interpolation=cubc", "did you mean 'cubic'?"),
])
def test_a_misspelt_choice_is_told_the_closest_one(capsys, setting, needle):
    """An enumerated parameter's misspelt value listed the choices without the one meant (an unknown parameter
    name had the 'did you mean' of errors.closest_name; now its values have it too)."""
    line = one_line_error(capsys, main(["config", "base", "--set", setting]), needle)
    assert line.count("did you mean") == 1 and line.endswith("?")


def test_a_choice_far_from_every_one_gets_no_hint_and_a_spec_choice_gets_one(tmp_path, capsys):
    """No close choice: the list alone; an identification spec's [fit] choices are told the closest too."""
    line = one_line_error(capsys, main(["config", "base", "--set", "controller.type=zzz"]), "controller.type = 'zzz'")
    assert "did you mean" not in line
    (tmp_path / "spec.toml").write_text(_PARAMETERS + _EXPERIMENT + '[fit]\nloss = "sof_l1"\n', encoding="utf-8")
    one_line_error(capsys, main(["identify", str(tmp_path / "spec.toml"), "--out", str(tmp_path / "o")]),
                   "fit.loss = 'sof_l1' is out of range", "did you mean 'soft_l1'?")


# --------------------------------------------------------------------------- an option of one value given twice

@pytest.mark.parametrize("command, needle", [
    (["modes", "--n", "2", "--n", "3"], "flexarm modes: --n is given twice with different values (--n 2 and --n 3)"),
    (["modes", "--n=2", "--n", "3"], "(--n 2 and --n 3)"),
    (["run", "base", "--out", "a", "--ou", "b"], "flexarm run: --out is given twice"),  # (an abbreviation argparse takes)
    (["sweep", "base", "--grid", "arm.EI=1,2", "--dry-run", "--jobs", "1", "-j2"],
     "--jobs is given twice with different values (--jobs 1 and -j 2)"),
    (["sweep", "base", "--grid", "arm.EI=1,2", "--dry-run", "-j2", "-j3"], "(-j 2 and -j 3)"),
    (["run", "base", "--out=a", "--out", "b"], "(--out a and --out b)"),
    (["plan", "base", "--to", "r=1", "--to", "r=2"], "flexarm plan: --to is given twice"),
    (["analyze", "frequencies", "base", "--count", "5", "--count", "6"], "flexarm analyze frequencies: --count is"),
])
def test_an_option_of_one_value_given_twice_is_refused(tmp_path, capsys, monkeypatch, command, needle):
    """argparse keeps the last of ``--out a --out b`` without a word (the first was ignored); now one line names
    both, before any work."""
    monkeypatch.chdir(tmp_path)
    one_line_error(capsys, main(command), needle, "the last would silently win; give it once")
    assert list(tmp_path.iterdir()) == []


def test_an_option_given_twice_with_one_value_passes(capsys):
    """The same value twice is harmless; repeatable options (--set, --grid) are not of one value."""
    assert main(["modes", "--n", "2", "--n", "2", "--json"]) == 0
    assert main(["sweep", "base", "--grid", "arm.EI=1000,1100", "--grid", "arm.mp=0.1,0.2", "--dry-run"]) == 0
    capsys.readouterr()


def test_an_option_of_several_words_given_twice_is_refused_whatever_its_first_word():
    """``--only base rigid --only base fast`` (nargs="+") kept the last list; the command line was read by hand,
    one word a value, so the two agreed on ``base`` and passed.  argparse gives the option its whole value."""
    with pytest.raises(ParameterError, match=r"^flexarm reproduce: --only is given twice with different values "
                                             r"\(--only base rigid and --only base fast\): the last would"):
        _parse(["reproduce", "--only", "base", "rigid", "--only", "base", "fast"])


@pytest.mark.parametrize("module, command, dest, value", [
    (modes, ["modes", "--n", "2", "--n", "02", "--json"], "n", 2),
    (analyze_frequencies, ["analyze", "frequencies", "base", "--theta", "-1", "--theta=-1.0", "--theta", "-1e0"],
     "theta", -1.0),
    (sweep, ["sweep", "base", "--grid", "arm.EI=1,2", "-j2", "--jobs=02", "-j", "2"], "jobs", 2),
    (plan, ["plan", "base", "--out", "p", "--ou", "./p/"], "out", Path("p")),  # (one folder)
])
def test_an_option_given_twice_as_one_value_in_other_words_passes(monkeypatch, module, command, dest, value):
    """One value is one value however it is written: argparse resolves ``--ou``, ``-j2`` and ``--theta=-1.0`` and
    converts by the option's type before the value is compared (the words were compared: ``--n 2 --n 02`` was
    refused); nothing of the comparison stays in the namespace."""
    seen = []
    monkeypatch.setattr(module, "execute", lambda args: seen.append(args) or 0)  # (the parse alone: nothing run)
    assert main(command) == 0
    assert getattr(seen[0], dest) == value
    assert not [name for name in vars(seen[0]) if "given" in name]


def test_an_option_given_twice_is_told_where_argparse_meets_it_as_a_set_given_twice_is(tmp_path, capsys):
    """Refused as the command line is read (as ``--set g=0 --set g=1`` is), so before a misspelt option that
    argparse sets aside for flexarm to name once it has read the whole line (``--grdi``)."""
    out = [str(tmp_path / "a"), str(tmp_path / "b")]
    one_line_error(capsys, main(["run", "base", "--grdi", "x", "--out", out[0], "--out", out[1]]),
                   "flexarm run: --out is given twice")
    one_line_error(capsys, main(["run", "base", "--grdi", "x", "--set", "g=0", "--set", "g=1"]),
                   "--set arm.g is given twice")
    one_line_error(capsys, main(["run", "base", "--grdi", "x", "--out", out[0], "--out", out[0]]),
                   "flexarm run: unrecognized option '--grdi'")
    assert list(tmp_path.iterdir()) == []


def test_each_parse_starts_with_no_option_given():
    """A namespace parsed into again is a new command line; an option's default is not a value given (``--n 3``
    where ``--n`` defaults to 2 passes)."""
    parser = _parser(["modes"])
    namespace = argparse.Namespace()
    assert parser.parse_args(["modes", "--n", "2"], namespace).n == 2
    assert parser.parse_args(["modes", "--n", "3"], namespace).n == 3
    assert parser.parse_args(["modes", "--n", "3"]).n == 3 and parser.parse_args(["modes"]).n != 3


def test_a_command_run_again_meets_none_of_the_last_run(monkeypatch):
    """The parser is built once per command and reused: a command that changes its list options in place (an
    option not given: its default) leaves the next command line's as given, and the command that runs is its
    module's as it runs (a replaced ``execute``)."""
    assert _parser(["sweep", "a.toml"]) is _parser(["sweep", "b.toml", "--grid", "arm.EI=1,2"])

    def execute(args):
        seen.append((list(args.grid), list(args.overrides)))
        args.grid.append("arm.mp=9")  # in place: the option's default when it is not given
        args.overrides.append("g=9")
        return 0

    seen = []
    monkeypatch.setattr(sweep, "execute", execute)
    assert main(["sweep", "base"]) == 0
    assert main(["sweep", "base", "--set", "g=0"]) == 0
    assert main(["sweep", "base"]) == 0
    assert seen == [([], []), ([], ["g=0"]), ([], [])]
    monkeypatch.setattr(sweep, "execute", lambda args: 7)
    assert main(["sweep", "base"]) == 7


def _parse(argv):
    """The namespace of ``flexarm ARGV`` (its parser, nothing run)."""
    return _parser(argv).parse_args(argv)


def test_the_shaper_of_a_plant_that_takes_none_is_refused(capsys):
    """``flexarm shaper two-mass`` printed impulses for r, θ and φ against the arm's modes (q11_dot, ...): the
    two-mass servo follows its own step, not [reference] and [shaper]."""
    one_line_error(capsys, main(["shaper", "two-mass"]), "plant = 'two-mass' takes no input shaper")


def test_a_sweep_of_a_scenario_with_nothing_to_sweep_is_refused(tmp_path, capsys, monkeypatch):
    """``flexarm sweep base`` (the --grid forgotten) ran the scenario once, as a one-point sweep folder."""
    monkeypatch.chdir(tmp_path)
    one_line_error(capsys, main(["sweep", "base"]), "flexarm sweep base: nothing to sweep: give --grid",
                   "flexarm run base")
    assert list(tmp_path.iterdir()) == []


def test_a_grid_with_an_empty_value_between_commas_is_refused(capsys):
    """``--grid arm.EI=1000,,2000`` swept two values, the one between the commas dropped without a word (a
    trailing comma stays harmless)."""
    one_line_error(capsys, main(["sweep", "base", "--grid", "arm.EI=1000,,2000", "--dry-run"]),
                   "--grid 'arm.EI=1000,,2000' is invalid: a value between two commas is empty")
    assert main(["sweep", "base", "--grid", "arm.EI=1000,2000,", "--dry-run"]) == 0
    capsys.readouterr()


def test_a_dry_run_with_json_prints_the_points_as_json(capsys):
    """``--dry-run --json`` printed the text listing: --json was ignored."""
    import json

    assert main(["sweep", "base", "--grid", "arm.EI=1000,2000", "--dry-run", "--json"]) == 0
    points = json.loads(capsys.readouterr().out)
    assert [p["values"] for p in points] == [{"arm.EI": 1000}, {"arm.EI": 2000}]
    assert [p["index"] for p in points] == [0, 1] and all(len(p["run_id"]) == 12 for p in points)


def test_a_deflection_scale_beyond_a_billion_is_refused(tmp_path, capsys):
    """``flexarm animate RUN --scale 1e300`` was a LinAlgError traceback from Matplotlib's projection (the drawn
    coordinates overflow); the scale is checked before the run folder is read."""
    from flexarm.viz.geometry import MAX_SCALE, parse_scale

    one_line_error(capsys, main(["animate", str(tmp_path), "--scale", "1e300"]),
                   "--scale '1e300' is out of range: must be 'auto' or a number > 0 and <= 1e+09")
    assert parse_scale(str(MAX_SCALE)) == MAX_SCALE


def test_a_ring_down_of_the_time_column_or_of_too_few_samples_is_told_so(tmp_path, capsys):
    """``--column t`` analysed the time column as a signal ("no mode found", exit 0); a record of too few samples
    was told as "--window 0,0.004: ...", a --window the user never gave."""
    data = tmp_path / "d.csv"
    data.write_text("t,strain_V\n" + "".join(f"{k * 0.001},{k % 3}\n" for k in range(40)), encoding="utf-8")
    one_line_error(capsys, main(["identify", "--modal", str(data), "--column", "t"]),
                   "--column 't' is the time column (--time t)")
    data.write_text("t,strain_V\n" + "".join(f"{k * 0.001},{k % 3}\n" for k in range(5)), encoding="utf-8")
    line = one_line_error(capsys, main(["identify", "--modal", str(data)]),
                          "d.csv holds 5 samples (t = 0 to 0.004 s); the matrix pencil needs at least 20")
    assert "--window" not in line


@pytest.mark.parametrize("command, needle", [
    (["sweep", "base", "--grid", "arm.EI=1000,2000", "--timeout", "1e309", "--dry-run"],
     "--timeout 1e309 is out of range (beyond the largest float, ±1.8e308): must be a finite number > 0"),
    (["plan", "base", "--to", "r=1", "--duration", "1e309"], "--duration 1e309 is out of range (beyond the largest"),
])
def test_a_float_option_beyond_the_largest_float_is_refused_as_typed(capsys, command, needle):
    """A float option's 1e309 was refused as 'inf' (argparse's float()), not as typed."""
    one_line_error(capsys, main(command), needle)


def test_a_tune_budget_beyond_a_sweeps_points_is_refused(capsys, monkeypatch):
    """``--budget 99999999999999999999`` ran generation after generation without end."""
    _no_runs(monkeypatch)
    one_line_error(capsys, main(["tune", "fast", "--tune", "servo.omega_phi=10:50", "--budget",
                                 "99999999999999999999"]), "--budget 99999999999999999999 is out of range: must be an integer >= 5 and <= 1000000")


def test_an_output_file_in_a_folder_that_cannot_be_written_is_named_as_given(tmp_path, capsys, monkeypatch):
    """``flexarm export fmu base --out /sys/kernel/x.fmu`` (or view's, animate's --out) said "--out '/sys/kernel'
    cannot be written", naming the folder as the value of --out; now the file as given, and the folder."""
    from pathlib import Path

    import flexarm.fileio

    folder = tmp_path / "ro"
    folder.mkdir()
    monkeypatch.setattr(flexarm.fileio, "_can_create_in", lambda where: Path(where) != folder)  # (root writes anywhere)
    line = one_line_error(capsys, main(["export", "fmu", "base", "--out", f"{folder}/x.fmu"]),
                          f"--out '{folder}/x.fmu' cannot be written: '{folder}' is not writable")
    assert f"--out '{folder}' " not in line


@pytest.mark.parametrize("command, needle", [
    (["tune", "fast", "--tune", "servo.omega_phi=10:50", "--method", "nelder-mead", "--seed", "3"],
     "--seed 3 applies only to --method differential-evolution"),
    (["compare", "fast", "--controllers", "servo,lqr", "--plan-residual", "0.001"],
     "--plan-residual 0.001 applies only to a planned move: give a plan+<controller> in --controllers"),
])
def test_an_option_that_does_nothing_with_the_others_is_refused(capsys, monkeypatch, command, needle):
    """Nelder-Mead draws nothing (--seed was ignored), and --plan-residual bounds only a plan+ controller's move
    (ignored without one): each said, before any run."""
    _no_runs(monkeypatch)
    one_line_error(capsys, main(command), needle)


def test_a_varied_value_that_another_parameter_refuses_is_named(tmp_path, capsys):
    """``analyze frequencies --vary arm.L2 --values 0.1`` (and a stability map's arm.L2 grid) said only
    'initial.r = 1.0 is out of range: ... <= arm.L2 = 0.1', not which value of the varied parameter did it."""
    one_line_error(capsys, main(["analyze", "frequencies", "base", "--vary", "arm.L2", "--values", "0.1",
                                 "--out", str(tmp_path / "a")]),
                   "arm.L2 = 0.1: initial.r = 1.0 is out of range: must be > solver.r_min = 0.131529 m ('auto': 10·sqrt(arm.A2)) and <= arm.L2 = 0.1 m")


@pytest.mark.parametrize("setting, needle", [
    ("servo.omega_phi=1e300", "the phi servo's gains overflow (k_p = α ω² = inf) with servo.omega_phi = 1e+300"),
    ("arm.mp=1e300", "the servo design's linearized rigid arm at servo.linearization_r = 1 m is not finite"),
])
def test_the_servo_design_of_absurd_values_is_one_line(capsys, setting, needle):
    """``flexarm design`` of an absurd but finite value was a traceback (OverflowError, numpy's LinAlgError), where
    ``flexarm run`` refused the same overflowing gains by name."""
    one_line_error(capsys, main(["design", "base", "--set", setting]), needle)


@pytest.mark.parametrize("setting", ["servo.zeta_phi=1e300", "servo.omega_phi=1e-300"])
def test_a_design_whose_settling_cannot_be_computed_says_so_without_a_traceback(capsys, setting):
    """The step response of such a loop does not settle within its grid, or its state matrix is singular to working
    precision: the settling time is not a number (—), not a traceback, and no NumPy warning is printed."""
    import json

    assert main(["design", "base", "--set", setting, "--json"]) == 0
    captured = capsys.readouterr()
    assert "Warning" not in captured.err and "Traceback" not in captured.err, captured.err
    assert json.loads(captured.out)


def test_frequencies_overflowing_at_rest_do_not_blame_the_rates(tmp_path, capsys):
    """``analyze frequencies base --set arm.EI=1e-300`` said '--theta-dot 0.0, --phi-dot 0.0: ... give rates of a
    physical arm' (the rates are zero)."""
    line = one_line_error(capsys, main(["analyze", "frequencies", "base", "--set", "arm.EI=1e-300", "--out",
                                        str(tmp_path / "a")]), "the steady state of 'base+EI=1e-300' at rest overflows")
    assert "--theta-dot" not in line


@pytest.mark.parametrize("settings, needle", [
    (["reference.duration=2"], "reference.duration = 2 is not read: only a 'minimum_jerk' profile reads it, "
                               "and every axis's profile is 'step'"),
    (["reference.profile_r=trapezoid", "reference.v_max_theta=2"],
     "reference.v_max_theta = 2 is not read: only a 'trapezoid' or 'scurve' profile reads it, and the theta "
     "axis's profile is 'step'"),
    (["reference.profile=trapezoid", "reference.j_max_r=50"], "only a 'scurve' profile reads it"),
])
def test_a_reference_field_no_profile_reads_is_said(settings, needle):
    """``--set reference.duration=2`` with the step profile ran the step: the duration was ignored without a
    word. Said as a run warning (kind unread_reference), not refused: a field kept for another profile is
    legitimate (the sweep below)."""
    from flexarm.runner import build_controller, build_plant, config_warnings
    from flexarm.scenarios import load_scenario

    config = load_scenario("base", settings)
    said = [w for w in config_warnings(config, build_controller(config, build_plant(config)))]
    assert [w.kind for w in said] == ["unread_reference"] and needle in said[0].text


def test_a_reference_field_its_profile_reads_is_taken_and_a_sweep_may_cross_them(tmp_path, capsys):
    """With the profile that reads it, the field is taken without a word; a grid crossing reference.profile with
    reference.duration (the step points do not read it) is a valid sweep; a run shows the warning line."""
    from flexarm.runner import build_controller, build_plant, config_warnings
    from flexarm.scenarios import load_scenario

    config = load_scenario("base", ["reference.profile=minimum_jerk", "reference.duration=2"])
    assert config.reference.duration == 2.0
    assert config_warnings(config, build_controller(config, build_plant(config))) == []
    assert main(["sweep", "rigid", "--grid", "reference.profile=step,minimum_jerk", "--grid",
                 "reference.duration=1,2", "--dry-run", "--out", str(tmp_path / "sweep")]) == 0
    capsys.readouterr()
    assert main(["run", "rigid", "--set", "reference.duration=2", "--set", "solver.t_end=0.1", "--set",
                 "solver.output_step=0.05", "--no-figures", "--out",
                 str(tmp_path / "run")]) == 0
    assert "warning: reference.duration = 2 is not read" in capsys.readouterr().out


@pytest.mark.parametrize("command, needle", [
    (["reproduce", "--only", "base", "--t-end", "0.001"], "--t-end 0.001 is out of range: must be >= 0.002 and <="),
    (["analyze", "tradeoff", "--scales", "1", "--t-end", "0.001"],
     "--t-end 0.001 is out of range: must be >= 0.005 and < 5000 (horizon of every run, s: at least the runs' output "
     "step"),
    # (was "solver.output_step = 0.005 is out of range: ... must be >= 1e+294 s", an option nobody gave)
    (["analyze", "tradeoff", "--scales", "1", "--t-end", "1e300"],
     "--t-end 1e+300 is out of range: must be >= 0.005 and < 5000 (horizon of every run, s: at least the runs' "
     "output step, 0.005 s, and fewer than 1,000,000 of them)"),
])
def test_a_horizon_shorter_than_one_output_step_names_the_option(tmp_path, capsys, monkeypatch, command, needle):
    """A --t-end below the study's output step was refused as 'solver.output_step = 0.002 is out of range: must
    be <= solver.t_end = 0.001', an option nobody gave (the tradeoff's inside its sweep's set)."""
    monkeypatch.chdir(tmp_path)
    one_line_error(capsys, main(command), needle)
    assert list(tmp_path.iterdir()) == []


def test_a_zip_option_is_named_as_given_not_as_grid(tmp_path, capsys):
    # parse_grid_option reads both --grid and --zip: its messages said "--grid" of a --zip
    line = one_line_error(capsys, main(["sweep", "base", "--zip", "arm.EI", "--out", str(tmp_path / "s")]),
                          "--zip 'arm.EI' is invalid: must be KEY=v1,v2,...")
    assert "--grid" not in line


def test_a_run_record_given_as_the_scenario_is_told_what_it_is(tmp_path, capsys):
    # `flexarm run results/base/run.json` (the record of a run, not a scenario) was "invalid TOML"
    record = tmp_path / "base" / "run.json"
    record.parent.mkdir()
    record.write_text(json.dumps({"flexarm_run": 1, "status": "completed"}), encoding="utf-8")
    one_line_error(capsys, main(["run", str(record), "--out", str(tmp_path / "again")]),
                   f"{record}: a JSON file is not a scenario", "a TOML file (flexarm init NAME writes one)",
                   "flexarm.load_run(folder)")
    assert not (tmp_path / "again").exists()


def test_a_ctrl_c_swallowed_during_a_derivation_ends_it_before_anything_is_cached(tmp_path, monkeypatch):
    """A Ctrl-C whose KeyboardInterrupt something swallows while equations are derived (a finaliser: Python drops
    what it raises) is still pending when the derivation returns: flexarm.generated raises it there, so nothing is
    cached and the command prints nothing more (seen on Python 3.10: the whole config JSON, then "interrupted")."""
    import signal

    from flexarm import interrupts
    from flexarm.generated import load_generated_module

    monkeypatch.setenv("FLEXARM_CACHE", str(tmp_path))
    before = signal.signal(signal.SIGINT, signal.default_int_handler)  # (install() sets its handler over this only)
    previous = interrupts.install()
    assert previous is not None

    def derivation_that_swallows_a_ctrl_c() -> str:
        try:
            signal.raise_signal(signal.SIGINT)  # flexarm's handler marks it pending and raises KeyboardInterrupt
        except KeyboardInterrupt:
            pass  # ... which is lost
        return "X = 1\n"

    try:
        with pytest.raises(KeyboardInterrupt):
            load_generated_module("eom_swallowed_ctrl_c", derivation_that_swallows_a_ctrl_c, "a probe")
    finally:
        interrupts.handled()
        interrupts.restore(previous)
        signal.signal(signal.SIGINT, before)
    assert not list(tmp_path.rglob("eom_swallowed_ctrl_c*"))


def test_a_ctrl_c_swallowed_early_in_a_derivation_ends_it_at_its_next_step(tmp_path, monkeypatch):
    """The same Ctrl-C swallowed at the start of a real derivation (the kinetic energy's first velocity, before any
    integral): the derivation's steps check for it (flexarm.interrupts.check), so it ends there, before Lagrange's
    equations or any common-subexpression pass run, instead of deriving to the end first (minutes for n = 8)."""
    import signal

    from flexarm import interrupts
    from flexarm.derivation import codegen, model
    from flexarm.generated import load_generated_module

    monkeypatch.setenv("FLEXARM_CACHE", str(tmp_path))
    real_velocity = model.body_velocity_squared
    later = []  # the later steps reached

    def velocity_that_swallows_a_ctrl_c(*args):
        try:
            signal.raise_signal(signal.SIGINT)  # flexarm's handler marks it pending and raises KeyboardInterrupt
        except KeyboardInterrupt:
            pass  # ... which is lost
        return real_velocity(*args)

    def counted(name, real):
        def step(*args, **kwargs):
            later.append(name)
            return real(*args, **kwargs)
        return step

    monkeypatch.setattr(model, "body_velocity_squared", velocity_that_swallows_a_ctrl_c)
    monkeypatch.setattr(model, "lagrange", counted("lagrange", model.lagrange))
    monkeypatch.setattr(codegen, "_cse_block", counted("cse", codegen._cse_block))
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    previous = interrupts.install()
    assert previous is not None
    try:
        with pytest.raises(KeyboardInterrupt):
            load_generated_module("eom_swallowed_early_n1", lambda: codegen.generate_source(1), "a probe")
    finally:
        interrupts.handled()
        interrupts.restore(previous)
        signal.signal(signal.SIGINT, before)
    assert later == []  # (without the steps' checks: lagrange, then four cse passes, then the interrupt)
    assert not list(tmp_path.rglob("eom_swallowed_early*"))
