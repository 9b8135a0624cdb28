"""Fuzzing the command line: every documented parameter and TOML text, whatever the value, every controller design,
every reference table and every special file in the place of a file the command line reads, ends in exit 0, 2 or 3 (130
for Ctrl-C, 141 for a closed pipe) with no traceback.

The six kinds of traceback the fuzz found are explicit examples (``@example``) of the tests that draw their kind of
input, so they are tried on every run whatever hypothesis draws: an integer literal beyond a float (10^400, and
beyond Python's 4300-digit conversion), a reference table that is not UTF-8, a table as ``model.preset``, a table
whose rates overflow a float (pchip), an LQR on a prescribed axis, an LQG with intensities spanning 1e18.

Bounded in examples (hypothesis, derandomized so CI sees the same cases) and in time: runs use a tiny
horizon and go through a worker process that is killed if one case takes longer than CASE_TIMEOUT seconds.
Parsing and validation see the full range of values (huge, tiny, NaN, wrong types) through ``flexarm
config``; simulations see values up to ±1e4 on the default (compiled) path, which end within the horizon (a run
whose gains are ~1e300, or a stiff one on the reference path, needs the engine's wall-time limit,
solver.max_wall_time, to end), with mode counts 0-2 (n = 5…8 derive their equations for a minute first).
"""

import json
import math
import os
import select
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import flexarm
from flexarm.cli import main
from flexarm.parameters import PARAMETER_DOCS
from flexarm.parameters.config import _SPECS
from flexarm.parameters.toml_file import toml_string

SRC = str(Path(flexarm.__file__).parents[1])
CASE_TIMEOUT = 60.0
ALLOWED = {0, 2, 3}
NAMES = sorted(PARAMETER_DOCS)
#: A tiny horizon, coarse sampling, and the engine's wall-time limit where it exists (solver.max_wall_time).  5 s of the
#: integration's wall clock: a case that ends takes 0.02-0.06 s of it (0.02 s of horizon; measured for every design
#: case, the first one's 1.9 s in the worker being its imports), and a case that would not end stops there with
#: exit 3, which every test of these allows.  (At 20 s, the sixth kind's example below, an LQG whose intensities
#: span 1e18, which the design refuses on most CPUs, ran on this AVX-512 machine until the limit: 20.1 s of the
#: design test's 22 s of CPU, one worker waiting for it.)
BOUNDED = ["--set", "solver.t_end=0.02", "--set", "solver.output_step=0.01", "--no-figures", "--quiet"]
if "solver.max_wall_time" in PARAMETER_DOCS:  # pragma: no cover - lands with the engine's wall-time limit
    BOUNDED += ["--set", "solver.max_wall_time=5"]
SETTINGS = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow,
                                                                          HealthCheck.function_scoped_fixture])

WORKER = r"""
import contextlib, io, json, sys, traceback
from flexarm.cli import main


class ClosedPipe(io.TextIOBase):
    def write(self, text):
        raise BrokenPipeError(32, "Broken pipe")


for line in sys.stdin:
    case = json.loads(line)
    argv, stdout = (case, None) if isinstance(case, list) else (case["argv"], case.get("stdout"))
    out = {"full": lambda: open("/dev/full", "w"), "closed": ClosedPipe}.get(stdout, io.StringIO)()
    err = io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
        result = {"code": code, "err": err.getvalue()[-2000:]}
    except BaseException as exc:
        result = {"code": None, "err": err.getvalue()[-1000:] + traceback.format_exc()[-3000:]}
    if stdout == "full":
        try:
            out.close()
        except OSError:
            pass
    sys.stdout.write(json.dumps(result) + "\n")
    sys.stdout.flush()
"""


class Worker:
    """A flexarm process that runs one command line at a time in-process; killed when a case hangs."""

    def __init__(self):
        self.proc = None

    def _start(self):
        self.proc = subprocess.Popen([sys.executable, "-c", WORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, env={**os.environ, "PYTHONPATH": SRC})

    def run(self, argv, stdout: str | None = None) -> dict:
        """``flexarm ARGV`` in the worker; ``stdout`` "full" (/dev/full) or "closed" (a pipe whose reader left)."""
        if self.proc is None or self.proc.poll() is not None:
            self._start()
        argv = [str(a) for a in argv]
        self.proc.stdin.write(json.dumps(argv if stdout is None else {"argv": argv, "stdout": stdout}) + "\n")
        self.proc.stdin.flush()
        ready, _, _ = select.select([self.proc.stdout], [], [], CASE_TIMEOUT)
        if not ready:
            self.close()
            pytest.fail(f"flexarm {' '.join(map(str, argv))} still running after {CASE_TIMEOUT:g} s")
        return json.loads(self.proc.stdout.readline())

    def close(self):
        if self.proc is not None:
            self.proc.kill()
            self.proc.wait()
            self.proc = None


#: Short runs that load (or build, once, under the kernel cache's lock) the compiled kernels the cases run on:
#: n = 0 (rigid), n = 2 (base, base-g0), and n = 1 (the spin-ups, which also draw n = 2).
WARM_RUNS = [("rigid", []), ("base", []), ("spin-up n=1", ["modes.n=1"])]


def _warm_the_kernels(folder):
    """Build the kernels in this process before any case is timed: a cold build (15-21 s of CPU each) inside a
    case's CASE_TIMEOUT failed the first case under load (the build outlived 60 s of wall on the shared machine,
    the worker was killed mid-build and Hypothesis's replays started it again). A build is paid once in either
    process; the worker then loads it from the suite's cache."""
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    spin = folder / "spin.toml"
    spin.write_text(spin_up_toml({"n": 2, "EI": 2000.0, "g": 0.0, "r": 6.0, "rate": 3.0, "duration": 1.0,
                                  "step": 0.002, "validity": "warn", "soft": 0.5, "hard": 1.0}), encoding="utf-8")
    for name, extra in WARM_RUNS:
        scenario = str(spin) if name.startswith("spin-up") else name
        run(load_scenario(scenario, ["solver.t_end=0.002", "solver.output_step=0.001", *extra]))


@pytest.fixture(scope="module")
def worker(tmp_path_factory):
    _warm_the_kernels(tmp_path_factory.mktemp("warm"))
    w = Worker()
    yield w
    w.close()


def check(result, argv, allowed=ALLOWED):
    assert "Traceback" not in result["err"], (argv, result["err"])
    assert result["code"] in allowed, (argv, result)


# --------------------------------------------------------------------------- values

finite = st.floats(allow_nan=False, allow_infinity=False)
#: Integer literals beyond the largest float (~1.8e308): TOML reads them as Python ints (they raised OverflowError).
huge_ints = st.integers(min_value=2**1024, max_value=10**400) | st.integers(min_value=-(10**400), max_value=-(2**1024))
extreme = st.one_of(finite, huge_ints, st.sampled_from([0.0, -0.0, 1e300, -1e300, 5e-324, 1e-300, math.inf,
                                                        -math.inf, math.nan, 2.0**63, 1e-12]))
#: Override texts no parameter means: beyond Python's int/str conversion limit, tables and arrays of tables.
HOSTILE_LITERALS = ["1" + "0" * 400, "-1" + "0" * 400, "1" + "0" * 5000, "{a=1}", "[{}]", "{profile={}}", "[[]]"]
moderate = st.one_of(st.floats(-1e4, 1e4, allow_nan=False), st.integers(-100, 100), st.sampled_from([0, 1, 2, 0.5]))


def toml_literal(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value == math.inf else "-inf" if value == -math.inf
                                                  else repr(value))
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_literal(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml_literal(v)}" for k, v in value.items()) + "}"
    return str(value)


def values(numbers):
    scalar = st.one_of(numbers, st.booleans(), st.text(max_size=12),
                       st.sampled_from(["auto", "lumped", "prescribed", "breakaway", "DOP853", "reference", "two-mass",
                                        "error", "free", "inf"]))
    return st.one_of(scalar, st.lists(numbers, max_size=4),
                     st.fixed_dictionaries({"profile": st.sampled_from(["ramp", "sine", "spinup", "constant", "x"])},
                                           optional={"rate": numbers, "start": numbers, "amplitude": numbers,
                                                     "duration": numbers, "final_rate": numbers, "value": numbers}))


def typed(name, numbers):
    """Values of the parameter's own kind (mostly accepted, so runs get simulated), and out of range."""
    spec = _SPECS[name]
    if spec.kind == "real":
        return numbers
    if spec.kind == "int":
        # modes.n: the shipped equations and out of range (n = 5..8 would derive for a minute)
        return st.one_of(st.integers(-2, 2), st.sampled_from([9, 100])) if name == "modes.n" else st.integers(-5, 60)
    # mostly a choice, sometimes a table or a list in its place (they raised TypeError: unhashable)
    if spec.kind == "choice":
        return st.one_of(st.sampled_from(spec.choices), st.sampled_from(spec.choices),
                         st.sampled_from([{"a": 1}, {}, [1], ["report"]]))
    if spec.kind == "bool":
        return st.booleans()
    if spec.kind == "reals":
        return st.lists(numbers, max_size=3)
    if spec.kind == "str":
        return st.text(max_size=30)
    return values(numbers)


def overrides(numbers):
    item = st.tuples(st.sampled_from(NAMES), values(numbers)).map(lambda kv: f"{kv[0]}={toml_literal(kv[1])}")
    raw = st.tuples(st.sampled_from(NAMES), st.text(max_size=20) | st.sampled_from(HOSTILE_LITERALS)).map(
        lambda kv: f"{kv[0]}={kv[1]}")
    kind = st.sampled_from(NAMES).flatmap(lambda n: typed(n, numbers).map(lambda v: f"{n}={toml_literal(v)}"))
    return st.lists(st.one_of(kind, kind, item, raw), min_size=1, max_size=3)


# --------------------------------------------------------------------------- parameters

@settings(max_examples=150, **SETTINGS)
@given(sets=overrides(extreme), scenario=st.sampled_from(["base", "rigid", "two-mass", "fast"]))
@example(sets=["arm.EI=1" + "0" * 400], scenario="base")      # an int beyond the largest float: OverflowError
@example(sets=["arm.EI=1" + "0" * 5000], scenario="base")     # beyond Python's int/str conversion limit
@example(sets=["model.preset={a=1}"], scenario="base")        # a table for a choice: unhashable dict
def test_config_with_any_documented_parameter_is_0_or_2(sets, scenario, capsys):
    argv = ["config", scenario, *sum((["--set", s] for s in sets), []), "--toml"]
    code = main(argv)
    err = capsys.readouterr().err
    assert code in (0, 2), (argv, err)
    assert "Traceback" not in err


@settings(max_examples=40, **SETTINGS)
@given(sets=overrides(moderate), scenario=st.sampled_from(["base", "rigid", "two-mass", "base-g0"]))
def test_run_with_any_documented_parameter_is_0_2_or_3(sets, scenario, worker, tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    argv = ["run", scenario, *sum((["--set", s] for s in sets), []), *BOUNDED, "--out", out]
    check(worker.run(argv), argv)


# --------------------------------------------------------------------------- TOML text

def toml_documents():
    section = st.sampled_from(["arm", "modes", "model", "initial", "reference", "servo", "solver", "report",
                               "two_mass", "axes", "axes.phi", "axes.phi.motion", "nosuch"])

    def keys_for(sec):
        known = [n.rpartition(".")[2] for n in NAMES if n.rpartition(".")[0] == sec]
        return st.sampled_from(known + ["EII", "x", "profile"])

    table = section.flatmap(lambda sec: st.dictionaries(keys_for(sec), values(extreme), max_size=4).map(
        lambda d: f"[{sec}]\n" + "".join(f"{k} = {toml_literal(v)}\n" for k, v in d.items())))
    top = st.dictionaries(st.sampled_from(["name", "description", "plant", "oops"]), values(extreme), max_size=2).map(
        lambda d: "".join(f"{k} = {toml_literal(v)}\n" for k, v in d.items()))
    structured = st.tuples(top, st.lists(table, max_size=4)).map(lambda tp: tp[0] + "\n".join(tp[1]))
    return st.one_of(structured, st.text(max_size=200), st.binary(max_size=200).map(lambda b: b.decode("latin-1")))


@settings(max_examples=120, **SETTINGS)
@given(doc=toml_documents(), raw=st.booleans())
@example(doc="[arm]\nEI = 1" + "0" * 400 + "\n", raw=False)   # an int beyond the largest float, in a file
@example(doc="[arm]\nEI = 1" + "0" * 5000 + "\n", raw=False)
@example(doc='[model]\npreset = {a = 1}\n', raw=False)
def test_config_of_any_toml_text_is_0_or_2(doc, raw, tmp_path_factory, capsys):
    path = tmp_path_factory.mktemp("toml") / "fuzz.toml"
    path.write_bytes(doc.encode("latin-1", "replace") if raw else doc.encode("utf-8", "surrogatepass"))
    code = main(["config", str(path)])
    err = capsys.readouterr().err
    assert code in (0, 2) and "Traceback" not in err, (doc, err)


@settings(max_examples=25, **SETTINGS)
@given(doc=toml_documents())
def test_run_of_any_toml_text_is_0_2_or_3(doc, worker, tmp_path_factory):
    folder = tmp_path_factory.mktemp("tomlrun")
    path = folder / "fuzz.toml"
    path.write_text(doc, encoding="utf-8", errors="surrogateescape")
    argv = ["run", path, *BOUNDED, "--out", folder / "out"]
    check(worker.run(argv), argv)


# --------------------------------------------------------------------------- runs that diverge

def spin_up_toml(case) -> str:
    """A user's file (physical preset) of a beam spun up without axial stiffening: it runs away once the spin
    passes its softened first frequency (compiled path: every axis prescribed, so no end-stop events)."""
    hard = "inf" if math.isinf(case["hard"]) else repr(case["soft"] * case["hard"])
    return (f'name = "diverging"\n[model]\naxial_stiffening = false\n[modes]\nn = {case["n"]}\n'
            f'[arm]\nL2 = 10.0\nEI = {case["EI"]!r}\nrho = {1.2 / 0.000173!r}\ng = {case["g"]!r}\n'
            f'[initial]\nr = {case["r"]!r}\n[axes.r]\ndrive = "prescribed"\n[axes.theta]\ndrive = "prescribed"\n'
            f'[axes.phi]\ndrive = "prescribed"\n'
            f'motion = {{profile = "spinup", final_rate = {case["rate"]!r}, duration = {case["duration"]!r}}}\n'
            f'[solver]\nt_end = 12.0\noutput_step = {case["step"]!r}\nvalidity = "{case["validity"]}"\n'
            f'max_relative_deflection = {case["soft"]!r}\ndiverged_relative_deflection = {hard}\n')


spin_ups = st.fixed_dictionaries({
    "n": st.sampled_from([1, 2]), "EI": st.floats(2e3, 2e4), "g": st.sampled_from([0.0, 9.81]),
    "r": st.floats(6.0, 10.0), "rate": st.floats(3.0, 12.0), "duration": st.floats(0.2, 10.0),
    "step": st.sampled_from([0.002, 0.05, 0.5]), "validity": st.sampled_from(["strict", "warn"]),
    "soft": st.floats(0.01, 0.6), "hard": st.sampled_from([1.0, 1.5, 4.0, math.inf])})


@settings(max_examples=20, **SETTINGS)
@given(case=spin_ups)
def test_a_run_that_diverges_on_the_compiled_path_ends_0_or_3_with_its_outputs(case, worker, tmp_path_factory):
    """Not bad input but a model that runs away: whatever the limits, the sampling and the validity
    mode, the compiled run ends in exit 0 or 3 with its run folder written, the status the exit says, and the
    samples ending where the run stopped (the last event of a stopped run)."""
    folder = tmp_path_factory.mktemp("diverging")
    path = folder / "spin.toml"
    path.write_text(spin_up_toml(case), encoding="utf-8")
    argv = ["run", path, "--no-figures", "--quiet", "--out", folder / "out"]
    result = worker.run(argv)
    check(result, argv)
    assert result["code"] in (0, 3), (case, result)
    record = json.loads((folder / "out" / "run.json").read_text())
    assert record["solver"]["backend"] == "compiled", record["solver"].get("fallback_reason")
    assert (record["status"] == "completed") == (result["code"] == 0), (case, record["status"])
    assert record["status"] in ("completed", "failed", "diverged")
    header = (folder / "out" / "timeseries.csv").read_text().splitlines()
    t_last = float(header[-1].split(",")[0])
    if record["status"] != "completed":
        assert record["events"] and abs(record["events"][-1]["time"] - t_last) <= case["step"] + 1e-9, (case, record)
        assert all(ev["time"] <= t_last + case["step"] for ev in record["events"]), case
    if record["status"] == "diverged":
        assert record["message"].startswith("diverged"), record["message"]


# --------------------------------------------------------------------------- controller designs

DESIGN_SCENARIOS = ["soft", "base-g0", "fast", "base"]


def designs():
    """Model-based controllers on arms they may not be able to control: a prescribed or free axis, weights and
    noise intensities over many decades, sampled or continuous."""
    drive = st.sampled_from(["leadscrew", "prescribed", "free"])
    decade = st.sampled_from([1e-12, 1e-6, 1.0, 1e6, 1e12])
    choice = st.fixed_dictionaries(
        {"controller.type": st.sampled_from(["lqr", "lqg"])},
        optional={"axes.r.drive": drive, "axes.theta.drive": drive, "axes.phi.drive": drive,
                  "lqg.disturbance_F_c": decade, "lqg.modal_disturbance": decade, "lqg.strain_intensity": decade,
                  "lqr.tip_scale": st.sampled_from([1e-9, 1.0, math.inf]), "lqr.effort_scale_F_c": decade,
                  "controller.sample_time": st.sampled_from([0.002, 0.01]), "lqg.sensors": st.just("encoders"),
                  "sensors.encoder_noise_r": st.just(1e-5)})
    return choice.map(lambda d: [f"{k}={toml_literal(v)}" for k, v in d.items()])


@settings(max_examples=8, **SETTINGS)
@given(sets=designs(), scenario=st.sampled_from(DESIGN_SCENARIOS))
@example(sets=["controller.type='lqr'", "axes.phi.drive='prescribed'"], scenario="soft")   # kind 5: LinAlgError
@example(sets=["controller.type='lqg'", "lqg.disturbance_F_c=1e12"], scenario="base-g0")  # kind 6: reordering
@example(sets=["controller.type='lqg'", "controller.sample_time=0.002", "sensors.encoder_noise_r=1e-5"],
         scenario="base-g0")  # sampled LQG with noise: was refused as if continuous
def test_run_of_any_controller_design_is_0_2_or_3(sets, scenario, worker, tmp_path_factory):
    out = tmp_path_factory.mktemp("design")
    argv = ["run", scenario, *sum((["--set", s] for s in sets), []), *BOUNDED, "--out", out]
    result = worker.run(argv)
    check(result, argv)
    if "sample_time=0.002" in " ".join(sets) and "encoder_noise_r" in " ".join(sets) and len(sets) == 3:
        assert result["code"] == 0, result


# --------------------------------------------------------------------------- reference tables

#: A line of a foreign file; no message may quote it (/etc/shadow's first line appeared in one).
SECRET = "root:$6$s3cr3tSALT$hash:19000:0:99999:7:::"


def table_bytes():
    """A reference table as bytes: a header (the right names, typos, a foreign line), rows of numbers from tiny
    to 1e300 (rates that overflow), rows of the wrong length, foreign cells, bytes that are not UTF-8."""
    name = st.sampled_from(["t", "theta", "r", "phi", "thta", "T", SECRET, ""])
    header = st.lists(name, min_size=1, max_size=4).map(lambda h: ",".join(h))
    number = st.one_of(st.floats(-10, 10), st.sampled_from([0.0, 0.5, 1e300, -1e300, 1e-9, 2e-9, math.inf, math.nan]))
    cell = st.one_of(number.map(repr), number.map(repr), st.sampled_from([SECRET, "x", ""]))
    row = st.lists(cell, min_size=1, max_size=4).map(lambda r: ",".join(r))
    text = st.tuples(header, st.lists(row, max_size=6)).map(lambda hr: "\n".join([hr[0], *hr[1]]) + "\n")
    return st.one_of(text.map(lambda t: t.encode()), st.binary(max_size=120),
                     text.map(lambda t: t.encode().replace(b"0", b"\xe9", 1)))


@settings(max_examples=25, **SETTINGS)
@given(data=table_bytes(), interpolation=st.sampled_from(["linear", "pchip", "cubic"]),
       axis=st.sampled_from(["theta", "r"]))
@example(data=b"t,theta\n0,0\n0.5,\xe9\n1,0.5\n", interpolation="linear", axis="theta")            # kind 2
@example(data=b"t,theta\n0,0\n1e-9,1e300\n2e-9,-1e300\n1,0.5\n", interpolation="pchip", axis="theta")  # kind 4
@example(data=(SECRET + "\n").encode(), interpolation="linear", axis="theta")                     # a foreign file
def test_run_with_any_reference_table_is_0_2_or_3(data, interpolation, axis, worker, tmp_path_factory):
    folder = tmp_path_factory.mktemp("table")
    (folder / "table.csv").write_bytes(data)
    argv = ["run", "base", "--set", f"reference.profile_{axis}=table",
            "--set", f"reference.table={folder / 'table.csv'}",
            "--set", f"reference.table_interpolation={interpolation}", *BOUNDED, "--out", folder / "out"]
    result = worker.run(argv)
    check(result, argv)
    assert "s3cr3t" not in result["err"] and "19000" not in result["err"], (data, result["err"])
    if result["code"] == 2:
        assert "flexarm: running" not in result["err"], result["err"]  # refused before any work


# --------------------------------------------------------------------------- special files

def make_special(folder: Path, kind: str) -> Path:
    """A special file named ``<kind>.toml`` in ``folder`` (the suffix makes a scenario argument a file)."""
    path = folder / f"{kind}.toml"
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "zero":
        path.symlink_to("/dev/zero")
    elif kind == "folder":
        path.mkdir()
    elif kind == "loop":
        path.symlink_to(folder / "loop2.toml")
        (folder / "loop2.toml").symlink_to(path)
    return path


SPECIAL_WORDS = {"fifo": "named pipe", "zero": "character device", "folder": "folder", "loop": "symbolic link loop"}
SHORT = ["--set", "solver.t_end=0.02", "--set", "solver.output_step=0.01", "--no-figures", "--quiet"]
#: Every place the command line reads a file a user names: {what: argv with SPECIAL (and OUT) in it}.
FILE_INPUTS = {
    "run SCENARIO": ["run", "SPECIAL", *SHORT, "--out", "OUT"],
    "config SCENARIO": ["config", "SPECIAL"],
    "init --from SCENARIO": ["init", "OUT.toml", "--from", "SPECIAL"],
    "design SCENARIO": ["design", "SPECIAL"],
    "compare SCENARIO": ["compare", "SPECIAL", "--controllers", "servo", "--out", "OUT"],
    "analyze frequencies SCENARIO": ["analyze", "frequencies", "SPECIAL", "--out", "OUT"],
    "reference.table": ["run", "base", "--set", "reference.profile_theta=table", "--set", "reference.table=SPECIAL",
                        *SHORT, "--out", "OUT"],
    "sweep SPEC": ["sweep", "SPECIAL", "--dry-run"],
    "sweep spec's scenario": ["sweep", "SPEC", "--dry-run"],
    "view RUN_DIR": ["view", "SPECIAL", "--out", "OUT.html"],
    "animate RUN_DIR": ["animate", "SPECIAL", "--out", "OUT.gif"],
    "view RUN_DIR/run.json": ["view", "RECORD", "--out", "OUT.html"],
    "view RUN_DIR/timeseries.csv": ["view", "SAMPLES", "--out", "OUT.html"],
}


@pytest.fixture(scope="module")
def good_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("good") / "run"
    assert main(["run", "rigid", *SHORT, "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("what", sorted(FILE_INPUTS))
@pytest.mark.parametrize("kind", sorted(SPECIAL_WORDS))
def test_a_special_file_as_any_file_valued_input_is_refused_at_once(kind, what, worker, good_run, tmp_path):
    special = make_special(tmp_path, kind)
    spec = tmp_path / "spec.toml"
    spec.write_text(f'[sweep]\nscenario = "{special}"\n[sweep.grid]\n"arm.EI" = [500.0, 1000.0]\n')
    record, samples = tmp_path / "record", tmp_path / "samples"
    record.mkdir()
    (record / "run.json").symlink_to(special)  # a run folder whose run.json is the special file
    samples.mkdir()
    (samples / "run.json").write_bytes((good_run / "run.json").read_bytes())
    (samples / "timeseries.csv").symlink_to(special)  # ... or whose samples are
    places = {"SPECIAL": special, "SPEC": spec, "RECORD": record, "SAMPLES": samples, "OUT": tmp_path / "out"}
    argv = [places[a] if a in places else a.replace("SPECIAL", str(special)).replace("OUT", str(tmp_path / "out"))
            for a in FILE_INPUTS[what]]
    result = worker.run(argv)
    check(result, argv, allowed={2})
    assert SPECIAL_WORDS[kind] in result["err"], (argv, result["err"])


# --------------------------------------------------------------------------- a full or closed standard output

@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (Linux)")
@settings(max_examples=6, **SETTINGS)
@given(argv=st.sampled_from([["config", "base", "--toml"], ["modes", "--json"], ["list"], ["--version"],
                             ["config", "fast"], ["run", "rigid", *SHORT, "--table"]]),
       stdout=st.sampled_from(["full", "closed"]))
def test_a_full_or_closed_standard_output_ends_cleanly(argv, stdout, worker, tmp_path_factory):
    if argv[0] == "run":
        argv = [*argv, "--out", tmp_path_factory.mktemp("stdout") / "o"]
    result = worker.run(argv, stdout=stdout)
    check(result, argv, allowed={3} if stdout == "full" else {141})
    if stdout == "full":
        assert "cannot write to standard output" in result["err"], result
