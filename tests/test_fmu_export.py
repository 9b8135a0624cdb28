"""The arm as an FMU (flexarm export fmu), checked in a real FMI importer (FMPy).

Each FMU is exported once for this file (its C compile kept between runs: the fixture compile_once).  The plant's
right-hand side in the FMU is the compiled kernel's own code translated to C, and the bundled controller and the
embedded DOP853 follow the kernel's operations, so the FMU's right-hand side equals the kernel's to the last bits
(checked to a few ulps) and a co-simulation with the controller bundled takes flexarm's steps: its columns agree
with `flexarm run` far inside the export's target of 1e-6 of each column's peak, which is what is asserted.  Where two
integrations with different steps are compared (open loop: FMPy's communication grid and CVode), the gap is the
integrators' own error.
"""

from __future__ import annotations

import ctypes
import hashlib
import inspect
import json
import os
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from flexarm.cli import main  # noqa: E402
import flexarm.export.fmu as fmu_module  # noqa: E402
from flexarm.export.fmu import export_fmu  # noqa: E402
from flexarm.runner import build_controller, build_plant, run  # noqa: E402
from flexarm.scenarios import load_scenario  # noqa: E402

pytestmark = pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                                reason="no C compiler to build the FMU")

SAMPLE = 1e-3  # the sampled servo whose held efforts feed the open-loop FMU (exactly representable as input)
HORIZON = 1.0  # s: the transient of the base run (r reaches L2 at 0.85 s)
SAMPLED = [f"solver.t_end={HORIZON}", f"solver.output_step={SAMPLE}", f"controller.sample_time={SAMPLE}"]
EFFORTS = ("F_c", "T_c_theta", "T_c_phi")
SHORT = ["solver.t_end=2.0"]  # s: the step's transient and the first second of the modes' ringing
#: The configurations exported with their controller bundled: key -> (scenario, overrides, FMI version, kinds).
BUNDLED = {
    "base2": ("base", [], 2, ("cs", "me")),
    "damped2": ("base", SHORT + ["arm.damping_ratio=0.03"], 2, ("cs", "me")),
    "prescribed3": ("base", SHORT + ["axes.theta.drive='prescribed'",
                                      "axes.theta.motion={profile='sine', offset=0.1, amplitude=0.2, frequency=3.0}"],
                    3, ("cs", "me")),
    "sampled3": ("base", SAMPLED, 3, ("cs", "me")),
    # elastic end stops (r reaches the upper one at 0.72 s), at tolerances under which the integrators' own
    # error is far below 1e-6 (see test_bundled_controller_reproduces_flexarm_run)
    "physical2": ("base-physical", ["solver.t_end=1.2", "solver.rtol=1e-10", "solver.atol=1e-13"], 2, ("cs", "me")),
    # the two bundled controllers that agreed only to integration error before the leadscrew inertia was the
    # kernel's to the last bit (docs/fmu.md "How it is checked"), in one FMU
    "strain_zvd2": ("base", SHORT + ["controller.type='servo+strain'", "shaper.type='zvd'"], 2, ("cs",)),
}


def _compiler_identity(compiler) -> bytes:
    """What names the C compiler's output besides the sources: the command's resolved path and its ``--version``."""
    found = shutil.which(compiler[0]) or compiler[0]
    version = subprocess.run([found, *compiler[1:], "--version"], capture_output=True, text=True, timeout=60,
                             check=False).stdout
    return repr((list(compiler), os.path.realpath(found), version)).encode()


@pytest.fixture(scope="module")
def compile_once(request):
    """The FMU export's C compile (``flexarm.export.fmu._compile``) kept in the suite's cache folder
    (``.pytest_cache/d/flexarm-fmu``), each binary named by the digest of everything the compiler is given: every
    file in the sources folder (the generated model header, kernel, equations and variables, the runtime, the FMI
    wrapper and headers), the list compiled, the binary's file name, the compiler (path and ``--version``) and the
    source of the module that holds the flags.  An export whose sources match a kept binary gets a copy of it
    instead of the same ~1.3 s compile again; anything else compiles, as a fresh checkout does for all nine.  The
    rest of the export (model description, sources, zip) runs as in a user's export, and every test checks its own
    FMU's behaviour in FMPy as before.  Saved: the nine compiles, ~10 s of CPU, on every run after the first
    (.ci/run keeps this folder between CI runs beside the kernels)."""
    cache = getattr(request.config, "cache", None)
    if cache is None:  # -p no:cacheprovider: compile every FMU
        yield
        return
    store = cache.mkdir("flexarm-fmu")
    real = fmu_module._compile
    flags = inspect.getsource(fmu_module).encode()
    identities: dict = {}

    def compile_or_copy(compiler, folder, sources, target):
        key = tuple(compiler)
        if key not in identities:
            identities[key] = _compiler_identity(compiler)
        digest = hashlib.sha256(identities[key] + flags + repr((list(sources), target.name)).encode())
        for path in sorted(folder.iterdir()):
            digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
        kept = store / f"{digest.hexdigest()}{target.suffix}"
        record = kept.with_suffix(".command.json")
        if kept.is_file() and record.is_file():
            shutil.copyfile(kept, target)
            return [str(target) if part == "{target}" else part.replace("{folder}", str(folder))
                    for part in json.loads(record.read_text())]
        command = real(compiler, folder, sources, target)
        part = store / f".{kept.name}.{os.getpid()}.tmp"
        shutil.copyfile(target, part)
        # the command with this export's temporary folder as a placeholder, written before the binary that marks
        # the entry complete
        written = store / f".{record.name}.{os.getpid()}.tmp"
        written.write_text(json.dumps(["{target}" if p == str(target) else p.replace(str(folder), "{folder}")
                                       for p in command]))
        os.replace(written, record)
        os.replace(part, kept)
        return command

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(fmu_module, "_compile", compile_or_copy)
        yield


@pytest.fixture(scope="module")
def fmus(tmp_path_factory, compile_once):
    folder = tmp_path_factory.mktemp("fmu")
    out = {}
    for key, (scenario, overrides, version, kinds) in BUNDLED.items():
        out[key] = export_fmu(load_scenario(scenario, overrides), folder / f"{key}.fmu", fmi_version=version,
                              kinds=kinds, with_controller=True)
    for key, scenario, overrides, version in (("open2", "base", SAMPLED, 2), ("open3", "base", SAMPLED, 3)):
        out[key] = export_fmu(load_scenario(scenario, overrides), folder / f"{key}.fmu", fmi_version=version,
                              kinds=("cs", "me"), with_controller=False)
    # the fast servo's FMU through the command line (FMI 3, co-simulation only)
    path = folder / "fast3.fmu"
    assert main(["export", "fmu", "fast", "--out", str(path), "--fmi", "3", "--kind", "cs", "--with-controller"]) == 0
    out["fast3"] = path
    return out


def peak_error(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300))


def coordinate_names(result, dof):
    return result.columns[1 : 1 + 2 * dof]


@pytest.mark.parametrize("key", ["base2", "fast3", "open2", "open3", "physical2", "damped2", "prescribed3",
                                 "sampled3"])
def test_model_description_validates(fmus, key):
    assert validate_fmu(str(getattr(fmus[key], "path", fmus[key]))) == []


def test_fmu_holds_sources_and_build_description(fmus):
    for key, binary in (("base2", fmus["base2"].binary), ("open3", fmus["open3"].binary)):
        names = zipfile.ZipFile(fmus[key].path).namelist()
        assert {"sources/flexarm_runtime.c", "sources/flexarm_equations.c", "sources/flexarm_model.h"} <= set(names)
        assert binary in names
    assert "sources/buildDescription.xml" in zipfile.ZipFile(fmus["open3"].path).namelist()
    md = read_model_description(str(fmus["base2"].path))
    units = {v.name: v.unit for v in md.modelVariables}
    assert (units["r"], units["theta"], units["arm.EI"], units["F_c"]) == ("m", "rad", "N.m2", "N")
    assert {v.name for v in md.modelVariables if v.variability == "tunable"} == {"arm.EI", "arm.mp", "arm.g"}


@pytest.mark.parametrize("key", ["base2", "fast3", "damped2", "prescribed3", "sampled3", "strain_zvd2",
                                 "physical2"])
def test_bundled_controller_reproduces_flexarm_run(fmus, key):
    """CS with the controller inside, FMPy's output interval = the run's output step: every column (coordinates,
    rates, controller states, tip, efforts) within 1e-6 of its peak.  base (FMI 2) and fast (FMI 3, from the
    command line): the report's servo; structural damping; θ following a prescribed sine (the servo on r and
    φ); the servo sampled at 1 ms (its update inside doStep); servo+strain feedback on a ZVD-shaped reference:
    the compiled loop's steps, so the columns agree to rounding.  Elastic end stops: flexarm's compiled loop
    restarts at each contact and release (their witnesses are the kernel's), and so does the FMU; the
    steps that straddle a contact are rejected and shortened on errors that differ at rounding level (C and
    numba round differently), so at the default tolerances the two integrations differ by about their own error (as much as
    flexarm's run differs from a tight one): compared at tolerances where that is far below 1e-6."""
    scenario, overrides = ("fast", []) if key == "fast3" else BUNDLED[key][:2]
    config = load_scenario(scenario, overrides)
    ref = run(config)
    assert ref.status == "completed"
    assert ref.solver_stats["backend"] == "compiled"
    path = str(getattr(fmus[key], "path", fmus[key]))
    md = read_model_description(path)
    names = [v.name for v in md.modelVariables if v.causality == "output" and v.name in ref.columns]
    assert len(names) >= 25  # 14 coordinates and rates, the controller's states, 5 tip columns, 3 efforts
    logged = []
    res = simulate_fmu(path, fmi_type="CoSimulation", stop_time=config.solver.t_end,
                       output_interval=config.solver.output_step, output=names, debug_logging=True,
                       logger=lambda *args: logged.append(args[-1].decode() if isinstance(args[-1], bytes) else
                                                          str(args[-1])))
    assert len(res) == len(ref.t)
    worst = max(peak_error(res[n], ref[n]) for n in names)
    assert worst <= 1e-6, worst
    # the run's warning where r passes L2 (base, fast: r overshoots its goal L2), logged by the FMU in its words
    # at the crossing the run locates (printed to 9 digits)
    exits = [e["time"] for e in ref.events if e["kind"] == "geometry_exit"]
    said = [m for m in logged if m.startswith(f"flexarm: protruding length r exceeded L2 = {config.arm.L2:g} m at "
                                              "t = ") and m.endswith("(the inside part of beam 2 would have negative "
                                                                     "length)")]
    assert len(said) == len(exits), (said, exits)
    for text, t in zip(said, exits):
        assert abs(float(text.split("at t = ")[1].split(" s")[0]) - t) <= 1e-8 * t, (text, t)


def test_tunable_parameters_match_a_flexarm_run_with_the_same_values(fmus):
    """The servo inside the FMU is the exported one (designed for the nominal arm), as a real controller would be:
    flexarm runs the changed arm with that same servo."""
    changes = {"arm.EI": 500.0, "arm.mp": 0.2, "arm.g": 5.0}
    nominal = load_scenario("base", ["solver.t_end=2"])
    config = load_scenario("base", ["solver.t_end=2"] + [f"{k}={v}" for k, v in changes.items()])
    ref = run(config, controller=build_controller(nominal, build_plant(nominal)))
    names = coordinate_names(ref, 7)
    res = simulate_fmu(str(fmus["base2"].path), fmi_type="CoSimulation", stop_time=2.0, output_interval=0.05,
                       start_values=changes, output=list(names))
    assert max(peak_error(res[n], ref[n]) for n in names) <= 1e-6


def test_damping_ratio_and_stiffness_are_tunable(fmus):
    """arm.damping_ratio and arm.EI changed in the damped FMU: a flexarm run of the arm with those values and the
    exported servo (designed for the nominal arm).  The modal damping's stiffness scales with EI (its rounding
    differs from flexarm's EI ε⁴ by an ulp: agreement to the integrators' sensitivity, not bit for bit)."""
    changes = {"arm.damping_ratio": 0.08, "arm.EI": 600.0}
    scenario, overrides = BUNDLED["damped2"][:2]
    nominal = load_scenario(scenario, overrides)
    config = load_scenario(scenario, overrides + [f"{k}={v}" for k, v in changes.items()])
    ref = run(config, controller=build_controller(nominal, build_plant(nominal)))
    names = coordinate_names(ref, 7)
    res = simulate_fmu(str(fmus["damped2"].path), fmi_type="CoSimulation", stop_time=config.solver.t_end,
                       output_interval=config.solver.output_step, start_values=changes, output=list(names))
    assert max(peak_error(res[n], ref[n]) for n in names) <= 1e-6
    # the damping acts: the undamped FMU's second-mode rates differ by far more than that
    undamped = simulate_fmu(str(fmus["damped2"].path), fmi_type="CoSimulation", stop_time=config.solver.t_end,
                            output_interval=config.solver.output_step, start_values={"arm.damping_ratio": 0.0,
                                                                                      "arm.EI": 600.0},
                            output=list(names))
    assert peak_error(undamped["q12_dot"], ref["q12_dot"]) > 1e-2


@pytest.mark.parametrize("key, changes, said", [
    ("damped2", {"arm.EI": -1.0}, "arm.EI = -1 is out of range: must be > 0 (flexural rigidity of beam 2, N·m²)"),
    ("damped2", {"arm.mp": -0.5}, "arm.mp = -0.5 is out of range: must be >= 0 (payload point mass"),
    ("damped2", {"arm.g": float("nan")}, "arm.g = nan is out of range: must be >= 0 (gravitational acceleration"),
    ("damped2", {"arm.damping_ratio": 1.0}, "arm.damping_ratio = 1 is out of range: must be >= 0 and < 1"),
    ("damped2", {"solver.rtol": 0.0}, "solver.rtol = 0 is out of range: must be >= 1e-13 and < 1"),
    ("sampled3", {"arm.EI": 0.0}, "arm.EI = 0 is out of range: must be > 0"),
])
def test_a_parameter_out_of_its_range_is_refused_naming_it(fmus, key, changes, said):
    """fmiSetReal / fmi3SetFloat64 of a parameter outside flexarm's range: an error naming the parameter, its
    value and the range, and the value not set.  arm.EI = -1 and 0, solver.rtol = 0 were taken without a word (a
    beam of negative stiffness simulated); arm.mp = -0.5 was refused later as "the mass matrix of the free
    coordinates is singular", arm.g = nan as "the generalized forces are not finite"."""
    logged = []

    def logger(*args):  # (FMI 2: component, instance, status, category, message; FMI 3 without the instance)
        message = args[-1]
        logged.append(message.decode() if isinstance(message, bytes) else str(message))

    with pytest.raises(Exception, match="SetReal failed|SetFloat64 failed"):
        simulate_fmu(str(fmus[key].path), stop_time=0.01, output_interval=0.005, start_values=changes,
                     logger=logger)
    assert any(message.startswith(f"flexarm: {said}") and message.endswith("; it was not set")
               for message in logged), logged


@pytest.mark.parametrize("key, tolerance, call", [
    ("damped2", 1e-16, "SetupExperiment"), ("damped2", 1.5, "SetupExperiment"),
    ("sampled3", 1e-14, "EnterInitializationMode"),
])
def test_a_co_simulation_tolerance_outside_solver_rtols_range_is_refused(fmus, key, tolerance, call):
    """The importer's relative tolerance of a co-simulation becomes the FMU's solver.rtol: 1e-16 was taken without
    a floor (digits a double does not hold; flexarm run refuses solver.rtol below 1e-13, the floor above SciPy's
    100 machine epsilons), 1.5 ignored without a word; now either is an error (fmi2SetupExperiment,
    fmi3EnterInitializationMode) logged with solver.rtol's range, as flexarm's own message of solver.rtol."""
    from flexarm.parameters.solver import RTOL_FLOOR

    logged = []
    with pytest.raises(Exception, match=f"{call} failed"):
        simulate_fmu(str(fmus[key].path), stop_time=0.01, output_interval=0.005, fmi_type="CoSimulation",
                     relative_tolerance=tolerance, logger=lambda *args: logged.append(
                         args[-1].decode() if isinstance(args[-1], bytes) else str(args[-1])))
    said = f"must be >= {RTOL_FLOOR:g} and < 1 (relative tolerance of the integrator"
    assert any(m.startswith(f"flexarm: the experiment's tolerance = {tolerance!r}") and said in m
               and m.endswith("the experiment was not set up") for m in logged), logged


def test_a_controller_left_out_of_the_fmu_is_said(fmus):
    """An FMU exported without its controller (the arm alone, its inputs the efforts) said nothing of the sampled
    controller (controller.sample_time) its configuration asks for; one bundled says no such thing."""
    said = [n for n in fmus["open2"].notes if "is not exported: the FMU is the arm alone" in n]
    assert said and said[0].startswith("controller.type = 'servo', controller.sample_time = ")
    # the same configuration is bundled in sampled3: the note points there
    assert said[0].endswith("(bundle the controller: with_controller=True)")
    # flexarm export fmu says the option that sets it
    from flexarm.commands.export_fmu import _as_options

    assert _as_options(said[0]).endswith("(bundle the controller: --with-controller)")
    assert not any("the FMU is the arm alone" in n for n in fmus["sampled3"].notes)


def _feedforward_csv(folder):
    """A feed-forward table (feedforward.table) of efforts held at the base run's start (N, N·m)."""
    path = folder / "efforts.csv"
    path.write_text("t,F_c,T_c_theta,T_c_phi\n0.0,16.0,0.0,0.0\n1.0,16.0,0.0,0.0\n")
    return path


def test_an_open_loop_replay_left_out_of_the_fmu_says_to_feed_its_efforts(tmp_path, compile_once):
    """The configuration `flexarm identify` writes (controller.type = 'open-loop': the efforts of feedforward.table
    replayed) exported alone was told to bundle its controller with --with-controller, which is then refused: the
    note says instead that the FMU's inputs take the table's efforts, and why the controller is not bundled."""
    table = _feedforward_csv(tmp_path)
    config = load_scenario("base", SAMPLED + ["controller.type='open-loop'", f"feedforward.table='{table}'"])
    done = export_fmu(config, tmp_path / "replay.fmu", kinds=("cs", "me"), with_controller=False)
    said = [n for n in done.notes if n.startswith("controller.type = 'open-loop'") and "is not exported" in n]
    assert len(said) == 1, done.notes
    assert "the FMU is the arm alone, its inputs the efforts F_c, T_c_theta, T_c_phi" in said[0]
    assert f"give them the efforts of feedforward.table = '{table}'" in said[0]
    assert "it computes no feed-forward table" in said[0] and "--with-controller" not in said[0]


@pytest.mark.parametrize("controller, words", [
    ("open-loop", ["applies the efforts of feedforward.table = '{table}' alone",
                   "ff_F_c, ff_T_c_theta, ff_T_c_phi", "export the arm alone instead (without --with-controller)"]),
    ("servo", ["adds the efforts of feedforward.table = '{table}'", "to its feedback",
               "with feedforward.table = '' its feedback is bundled"]),
])
def test_a_bundled_controller_with_a_feedforward_table_is_refused_naming_it(tmp_path, capsys, controller, words):
    """--with-controller on a controller that applies feedforward.table's efforts was refused as "the controller's
    bus has channels the FMU does not compute": the refusal names the table and its channels, and what to export
    instead (the arm alone, or the feedback without the table)."""
    table = _feedforward_csv(tmp_path)
    out = tmp_path / "arm.fmu"
    assert main(["export", "fmu", "base", "--out", str(out), "--with-controller", "--set",
                 f"controller.type='{controller}'", "--set", f"feedforward.table='{table}'"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("flexarm: error: cannot export this configuration: the controller ") and err.count("\n") == 1
    assert all(w.format(table=table) in err for w in words), err
    assert "Traceback" not in err and not out.exists()


def test_the_librarys_refusal_names_its_parameter_not_the_options(tmp_path):
    """export_fmu's refusal of a bundled open-loop replay named the command line's option (--with-controller) to a
    Python caller; it names the parameter, and `flexarm export fmu` says the option (the test above)."""
    from flexarm.export.fmu import ExportRefused

    config = load_scenario("base", ["controller.type='open-loop'",
                                    f"feedforward.table='{_feedforward_csv(tmp_path)}'"])
    with pytest.raises(ExportRefused) as refused:
        export_fmu(config, tmp_path / "arm.fmu", with_controller=True)
    assert "export the arm alone instead (with_controller=False)" in str(refused.value), refused.value
    assert "--" not in str(refused.value) and not (tmp_path / "arm.fmu").exists()


def test_a_co_simulation_tolerance_at_the_floor_is_taken(fmus):
    """solver.rtol's floor itself is allowed, as flexarm run allows it (a short co-simulation completes)."""
    from flexarm.parameters.solver import RTOL_FLOOR

    result = simulate_fmu(str(fmus["damped2"].path), stop_time=0.002, output_interval=0.001,
                          fmi_type="CoSimulation", relative_tolerance=RTOL_FLOOR)
    assert len(result) == 3


@pytest.mark.parametrize("key, r", [("damped2", 2.5), ("damped2", 0.0), ("sampled3", -1.0)])
def test_a_start_value_of_r_outside_the_beam_is_refused_at_initialization(fmus, key, r):
    """r beyond arm.L2 = 2 m was refused as "the mass matrix of the free coordinates is singular" (or simulated),
    r = 0 as the beam model's singularity: the start value is named with its range, as flexarm's initial.r."""
    logged = []
    with pytest.raises(Exception, match="ExitInitializationMode failed"):
        simulate_fmu(str(fmus[key].path), stop_time=0.01, output_interval=0.005, start_values={"r": r},
                     logger=lambda *args: logged.append(args[-1].decode() if isinstance(args[-1], bytes) else
                                                        str(args[-1])))
    assert any(m.startswith("flexarm: the start value of r is out of range: must be > 0 and <= arm.L2 = 2 m")
               and m.endswith(f"(r = {r:g} m)") for m in logged), logged


def test_damping_ratio_per_mode_is_one_parameter_per_mode():
    from flexarm.export.fmu import describe

    fm = describe(load_scenario("base", ["arm.damping_ratio=[0.02, 0.05]"]))
    tunable = {p[0]: p[3] for p in fm.parameters if p[4] == "tunable"}
    assert tunable["arm.damping_ratio[1]"] == 0.02 and tunable["arm.damping_ratio[2]"] == 0.05
    assert "arm.damping_ratio" not in tunable


def test_sampled_controller_reads_a_setpoint_set_at_its_sample_instant(fmus):
    """A master with doSteps of half the sample time moves r_ref by 0.1 m either between two sample instants
    (t = 0.4995 s) or at the instant t = 0.5 s itself, after the step that ended there (the FMU had updated the
    servo at 0.5 s with the old setpoint, and updates it again when the input is set): the servo reads the new
    setpoint at 0.5 s in both, so the runs are the same, and differ from a run without the change."""
    from fmpy.fmi3 import FMU3Slave

    path = str(fmus["sampled3"].path)
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    folder = extract(path)
    goal = fmus["sampled3"].model.inputs[0][3]
    H = SAMPLE / 2
    runs = {}
    try:
        for when in (0.4995, 0.5, None):
            fmu = FMU3Slave(guid=md.guid, unzipDirectory=folder,
                            modelIdentifier=md.coSimulation.modelIdentifier, instanceName="arm")
            fmu.instantiate()
            fmu.enterInitializationMode(startTime=0.0, stopTime=0.6)
            fmu.exitInitializationMode()
            out = []
            for k in range(int(round(0.6 / H))):
                t = k * H
                if when is not None and abs(t - when) < 1e-12:
                    fmu.setFloat64([vr["r_ref"]], [goal + 0.1])
                out.append(fmu.getFloat64([vr["r"], vr["r_dot"], vr["u_held_F_c"]]))
                fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
            fmu.terminate()
            fmu.freeInstance()
            runs[when] = np.array(out)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    assert np.array_equal(runs[0.4995], runs[0.5])
    assert np.array_equal(runs[0.5][:999], runs[None][:999])
    assert abs(runs[0.5][1000, 2] - runs[None][1000, 2]) > 1.0  # N: the servo pushes r towards the new setpoint


@pytest.mark.parametrize("interval", [2.5e-3, 7e-4])
def test_sampled_controller_is_independent_of_the_communication_grid(fmus, sampled_run, interval):
    """doSteps that are not multiples of the sample time (2.5 ms: several instants in one step; 0.7 ms: steps that
    end between instants): the samples at the common times equal the sampled flexarm run's."""
    ref = sampled_run
    names = coordinate_names(ref, 7)
    res = simulate_fmu(str(fmus["sampled3"].path), fmi_type="CoSimulation", stop_time=HORIZON,
                       output_interval=interval, output=list(names))
    index = np.round(res["time"] / SAMPLE).astype(int)
    common = np.abs(res["time"] - index * SAMPLE) < 1e-9
    assert common.sum() >= 60
    assert max(peak_error(res[n][common], ref[n][index[common]]) for n in names) <= 1e-6


def test_sampled_controller_in_model_exchange(fmus, sampled_run):
    """FMPy's CVode on the sampled FMU's model exchange: the FMU reports each sample instant as a time event and
    updates the servo in event mode (its held efforts jump there); the coordinates and the held efforts of the
    sampled run to 1e-6 of peak over the first 0.3 s (CVode at rtol 1e-10: its own error is below that)."""
    ref = sampled_run
    names = list(coordinate_names(ref, 7)[:7]) + [f"u_held_{e}" for e in EFFORTS]
    res = simulate_fmu(str(fmus["sampled3"].path), fmi_type="ModelExchange", stop_time=0.3, output_interval=SAMPLE,
                       output=names, relative_tolerance=1e-10, record_events=False)
    n = len(res)
    assert n == 301
    assert max(peak_error(res[k], ref[k][:n]) for k in names) <= 1e-6


@pytest.fixture(scope="module")
def sampled_run():
    return run(load_scenario("base", SAMPLED))


def efforts_table(ref, events=False):
    """The recorded (held) efforts as FMPy input; ``events``: each sample a jump (duplicate time stamps)."""
    t = ref.t
    if events:
        t = np.repeat(t, 2)[1:]
    table = np.zeros(len(t), dtype=[("time", float)] + [(n, float) for n in EFFORTS])
    table["time"] = t
    for n in EFFORTS:
        table[n] = np.repeat(ref[n], 2)[:-1] if events else ref[n]
    return table


def test_open_loop_co_simulation_reproduces_the_coordinates(fmus, sampled_run):
    ref = sampled_run
    names = coordinate_names(ref, 7)
    res = simulate_fmu(str(fmus["open2"].path), fmi_type="CoSimulation", stop_time=HORIZON, output_interval=SAMPLE,
                       input=efforts_table(ref), output=list(names))
    errors = {n: peak_error(res[n], ref[n]) for n in names}
    assert max(errors.values()) <= 1e-6, errors


@pytest.mark.parametrize("key", ["open2", "open3"])
def test_open_loop_model_exchange_reproduces_the_coordinates(fmus, sampled_run, key):
    """FMPy's CVode on the model-exchange interface; the held efforts as input events."""
    ref = sampled_run
    names = coordinate_names(ref, 7)
    res = simulate_fmu(str(fmus[key].path), fmi_type="ModelExchange", stop_time=HORIZON, output_interval=SAMPLE,
                       input=efforts_table(ref, events=True), output=list(names), relative_tolerance=1e-10,
                       record_events=False)
    index = np.round(res["time"] / SAMPLE).astype(int)
    errors = {n: peak_error(res[n], ref[n][index]) for n in names[:7]}  # the coordinates r .. q22
    assert max(errors.values()) <= 1e-6, errors


PUSH_IN = -50.0  # N: F_c held open loop, which drives r into solver.r_min at ~0.19 s (from r = 1 m)


@pytest.fixture(scope="module")
def r_min_run(tmp_path_factory):
    """``flexarm run`` of the open-loop FMUs' arm with F_c = PUSH_IN held (a feed-forward table of that constant
    effort, θ and φ efforts 0): it stops where r reaches solver.r_min (status failed), its ``r_min`` event."""
    table = tmp_path_factory.mktemp("push") / "push.csv"
    table.write_text(f"t,F_c,T_c_theta,T_c_phi\n0.0,{PUSH_IN},0.0,0.0\n{HORIZON},{PUSH_IN},0.0,0.0\n")
    config = load_scenario("base", SAMPLED[:2] + ["controller.type='open-loop'", f"feedforward.table='{table}'"])
    result = run(config)
    assert result.status == "failed" and [e["kind"] for e in result.events] == ["r_min"], result.message
    return config, result.events[0]


def _stop_tolerance(config, event, rtol):
    """The stop time's agreement expected of two integrations with relative tolerance ``rtol``, s: ten times the
    error that tolerance allows in r at the crossing, over the rate ṙ there, plus the crossing's own CROSSING_XTOL."""
    from flexarm.events import CROSSING_XTOL

    r, r_dot = event["state"][0], event["state"][len(event["state"]) // 2]  # (q, q̇: no controller state)
    return 10.0 * (rtol * abs(r) + config.solver.atol) / abs(r_dot) + CROSSING_XTOL


@pytest.mark.parametrize("key, status", [("open2", "-> DISCARD"), ("open3", "terminateSimulation=True")])
def test_co_simulation_ends_where_r_reaches_r_min_as_flexarm_run(fmus, r_min_run, key, status):
    """Driven open loop into short r, the co-simulation FMU integrated below solver.r_min with ever shorter steps
    towards r = 0 (a doStep of minutes); now its step ends at the crossing, located as flexarm's run locates its
    r_min event, with FMI 2's fmi2Discard and fmi2Terminated (FMI 3: terminateSimulation), logged in the run's
    words, the outputs the state there: the time and state of the run's stop, as the FMU takes the run's steps."""
    import time as clock

    config, event = r_min_run
    r_min = config.reference_r_range()[0]
    logged, calls = [], []
    cpu = clock.process_time()
    res = simulate_fmu(str(fmus[key].path), fmi_type="CoSimulation", stop_time=HORIZON, output_interval=0.05,
                       start_values={"F_c": PUSH_IN}, output=["r", "r_dot", "q11", "q21"], fmi_call_logger=calls.append,
                       logger=lambda *args: logged.append(args[-1].decode() if isinstance(args[-1], bytes) else
                                                          str(args[-1])))
    cpu = clock.process_time() - cpu
    assert cpu < 5.0, cpu  # (was minutes: steps shrinking towards r = 0)
    step = [c for c in calls if "DoStep(" in c][-1]
    assert status in step, step
    said = [m for m in logged if m.startswith(f"flexarm: protruding length r reached solver.r_min = {r_min:.6g} m "
                                              "at t = ")]
    assert len(said) == 1 and said[0].endswith("m); r -> 0 is outside the beam model"), logged
    t_said = float(said[0].split("at t = ")[1].split(" s")[0])
    assert abs(t_said - event["time"]) <= 1e-8 * event["time"] + _stop_tolerance(config, event, config.solver.rtol)
    if key == "open2":  # FMI 2: fmi2LastSuccessfulTime is the crossing (FMI 3 without an early return: the point)
        assert abs(res["time"][-1] - event["time"]) <= _stop_tolerance(config, event, config.solver.rtol)
    assert abs(res["r"][-1] - r_min) <= 1e-9 * r_min
    for k, name in ((7, "r_dot"), (3, "q11"), (5, "q21")):
        assert abs(res[name][-1] - event["state"][k]) <= 1e-6 * max(abs(v) for v in res[name]), name


@pytest.mark.parametrize("key", ["open2", "open3"])
def test_model_exchange_terminates_where_r_reaches_r_min(fmus, r_min_run, key):
    """Model exchange: the event indicator r − solver.r_min, and terminateSimulation at its event (logged in the
    run's words): FMPy's CVode stops there, at the run's stop time to CVode's tolerance."""
    config, event = r_min_run
    r_min = config.reference_r_range()[0]
    md = read_model_description(str(fmus[key].path))
    # the base arm switches nothing: its indicators are the validity events' (r_min, L2, the two |tip|/r limits)
    assert [v.description.split(" ")[0] for v in md.modelVariables if v.name.startswith("event_indicator_")] == [
        "r", "arm.L2", "solver.max_relative_deflection", "solver.diverged_relative_deflection"]
    logged = []
    rtol = 1e-6  # (at 1e-8 CVode stops on its 500 steps per output interval: the short arm's modes are fast)
    res = simulate_fmu(str(fmus[key].path), fmi_type="ModelExchange", stop_time=HORIZON, output_interval=SAMPLE,
                       start_values={"F_c": PUSH_IN}, output=["r"], relative_tolerance=rtol,
                       logger=lambda *args: logged.append(args[-1].decode() if isinstance(args[-1], bytes) else
                                                          str(args[-1])))
    assert any(m.startswith(f"flexarm: protruding length r reached solver.r_min = {r_min:.6g} m at t = ")
               for m in logged), logged
    assert abs(res["time"][-1] - event["time"]) <= _stop_tolerance(config, event, rtol)
    assert abs(res["r"][-1] - r_min) <= 10.0 * rtol * r_min


TWIST = 5000.0  # N·m: T_c_theta held open loop, which bends beam 2 until |tip|/r reaches 1 at ~0.016 s


@pytest.fixture(scope="module")
def diverging_runs(tmp_path_factory):
    """``flexarm run`` of the open-loop FMUs' arm with T_c_theta = TWIST held (a feed-forward table): the tip
    deflection runs away, past solver.max_relative_deflection (a warning) to solver.diverged_relative_deflection
    (status diverged).  On both paths (``solver.backend = 'reference'`` and the default compiled one, whose kernel
    has the tip's witness) the two are the run's located events (flexarm.validity.checks: SmallDeflection,
    Divergence).  Returns (config, reference run, compiled run)."""
    table = tmp_path_factory.mktemp("twist") / "twist.csv"
    table.write_text(f"t,F_c,T_c_theta,T_c_phi\n0.0,0.0,{TWIST},0.0\n{HORIZON},0.0,{TWIST},0.0\n")
    overrides = SAMPLED[:2] + ["controller.type='open-loop'", f"feedforward.table='{table}'"]
    config = load_scenario("base", overrides)
    reference = run(load_scenario("base", overrides + ["solver.backend='reference'"]))
    compiled = run(config)
    for result in (reference, compiled):
        assert result.status == "diverged", result.message
        assert [e["kind"] for e in result.events] == ["small_deflection", "diverged"], result.events
    return config, reference, compiled


def _ratio_rate(config, state):
    """d(|tip deflection|/r)/dt at a state (q, q̇) of the arm, 1/s (the tip's deflections linear in q)."""
    plant = build_plant(config)
    d = plant.dof
    q, qd = np.asarray(state[:d]), np.asarray(state[d : 2 * d])
    rows = np.asarray(plant.model.tip_deflection_matrix(), dtype=float)
    (V, W), (Vd, Wd) = rows @ q, rows @ qd
    tip = np.hypot(V, W)
    return (V * Vd + W * Wd) / (tip * q[0]) - tip * qd[0] / q[0] ** 2


def _crossing_tolerance(config, event, rtol):
    """The agreement expected of two integrations with relative tolerance ``rtol`` at a crossing of |tip|/r, s: ten
    times the error that tolerance allows in the ratio there, over the ratio's rate, plus CROSSING_XTOL."""
    from flexarm.events import CROSSING_XTOL
    from flexarm.validity.checks import relative_deflection

    plant = build_plant(config)
    q = np.asarray(event["state"][: plant.dof])
    ratio = float(relative_deflection(*plant.tip_deflection(q), q[0]))
    return 10.0 * rtol * ratio / abs(_ratio_rate(config, event["state"])) + CROSSING_XTOL


def _said_time(text):
    return float(text.split("at t = ")[1].split(" s")[0])


def _small_deflection_said(logged):
    return [m for m in logged if m.startswith("flexarm: |tip deflection|/r exceeded solver.max_relative_deflection = "
                                              "0.1 at t = ") and m.endswith("the small-deflection beam model is no "
                                                                            "longer accurate")]


def _diverged_said(logged):
    return [m for m in logged if m.startswith("flexarm: diverged: |tip deflection|/r reached "
                                              "solver.diverged_relative_deflection = 1 at t = ")
            and m.endswith("the result no longer describes the arm")]


@pytest.mark.parametrize("key, status", [("open2", "-> DISCARD"), ("open3", "terminateSimulation=True")])
def test_co_simulation_ends_where_the_run_diverges(fmus, diverging_runs, key, status):
    """Twisted open loop until the tip deflection runs away, the co-simulation FMU stops where |tip deflection|/r
    reaches solver.diverged_relative_deflection, as flexarm's run stops as diverged: located on the step's dense
    output as the reference path locates its diverged event (its time and state), FMI 2's fmi2Discard with
    fmi2Terminated, FMI 3's terminateSimulation, logged in the run's words; before that, with debug logging,
    it warns once where the ratio passes solver.max_relative_deflection, at the run's located time, on the
    reference path and on the default (compiled) one alike."""
    config, reference, compiled = diverging_runs
    dt = config.solver.output_step
    logged, calls = [], []
    names = ["r", "theta", "q11", "q21", "tip_V", "tip_W", "theta_dot", "q11_dot"]
    res = simulate_fmu(str(fmus[key].path), fmi_type="CoSimulation", stop_time=HORIZON, output_interval=dt,
                       start_values={"T_c_theta": TWIST}, output=names, fmi_call_logger=calls.append,
                       debug_logging=True, logger=lambda *args: logged.append(args[-1].decode() if isinstance(
                           args[-1], bytes) else str(args[-1])))
    step = [c for c in calls if "DoStep(" in c][-1]
    assert status in step, step
    for said, kind in ((_small_deflection_said(logged), "small_deflection"), (_diverged_said(logged), "diverged")):
        assert len(said) == 1, logged
        event = next(e for e in reference.events if e["kind"] == kind)
        seen = next(e["time"] for e in compiled.events if e["kind"] == kind)
        t = _said_time(said[0])
        assert abs(t - event["time"]) <= _crossing_tolerance(config, event, config.solver.rtol), (said, event)
        assert abs(t - seen) <= _crossing_tolerance(config, event, config.solver.rtol), (said, seen)
    stop = reference.events[-1]
    if key == "open2":  # FMI 2: fmi2LastSuccessfulTime is the crossing (FMI 3 without an early return: the point)
        assert abs(res["time"][-1] - stop["time"]) <= _crossing_tolerance(config, stop, config.solver.rtol)
    assert abs(np.hypot(res["tip_V"][-1], res["tip_W"][-1]) / res["r"][-1] - 1.0) <= 1e-9
    for k, name in ((0, "r"), (1, "theta"), (3, "q11"), (5, "q21"), (8, "theta_dot"), (10, "q11_dot")):
        assert abs(res[name][-1] - stop["state"][k]) <= 1e-6 * max(abs(v) for v in res[name]), name


@pytest.mark.parametrize("key", ["open2", "open3"])
def test_model_exchange_terminates_where_the_run_diverges(fmus, diverging_runs, key):
    """Model exchange: the event indicators solver.max_relative_deflection − |tip|/r (a warning at its event, with
    debug logging) and solver.diverged_relative_deflection − |tip|/r (terminateSimulation at its event, logged in
    the run's words): FMPy's CVode stops where the reference path's run diverges, to CVode's tolerance."""
    config, reference, _ = diverging_runs
    logged = []
    rtol = 1e-8
    res = simulate_fmu(str(fmus[key].path), fmi_type="ModelExchange", stop_time=HORIZON, output_interval=SAMPLE,
                       start_values={"T_c_theta": TWIST}, output=["r", "tip_V", "tip_W"], relative_tolerance=rtol,
                       debug_logging=True, logger=lambda *args: logged.append(args[-1].decode() if isinstance(
                           args[-1], bytes) else str(args[-1])))
    for said, kind in ((_small_deflection_said(logged), "small_deflection"), (_diverged_said(logged), "diverged")):
        assert len(said) == 1, logged
        event = next(e for e in reference.events if e["kind"] == kind)
        assert abs(_said_time(said[0]) - event["time"]) <= _crossing_tolerance(config, event, rtol), (said, event)
    stop = reference.events[-1]
    assert abs(res["time"][-1] - stop["time"]) <= _crossing_tolerance(config, stop, rtol)
    assert abs(np.hypot(res["tip_V"][-1], res["tip_W"][-1]) / res["r"][-1] - 1.0) <= 10.0 * rtol


def test_an_fmu_started_beyond_the_divergence_limit_ends_at_its_start(fmus):
    """A start with |tip deflection|/r beyond solver.diverged_relative_deflection (q11 = 1.5 m: the tip 3 m off at
    r = 1 m), where flexarm's run stops at t = 0 as diverged: the co-simulation ends at once, model exchange at its
    initial event, both said in the run's words."""
    from flexarm.validity.checks import relative_deflection

    config = load_scenario("base", SAMPLED[:2] + ["initial.q1=[1.5, 0.0]"])
    plant = build_plant(config)
    ref = run(config)
    assert ref.status == "diverged" and ref.events[-1]["time"] == 0.0, ref.message
    q = np.asarray(ref.events[-1]["state"][: plant.dof])
    assert relative_deflection(*plant.tip_deflection(q), q[0]) >= config.solver.diverged_relative_deflection
    for kind in ("CoSimulation", "ModelExchange"):
        logged = []

        def simulate():
            return simulate_fmu(str(fmus["open2"].path), fmi_type=kind, stop_time=HORIZON, output_interval=SAMPLE,
                                start_values={"q11": 1.5}, output=["r"], logger=lambda *args: logged.append(
                                    args[-1].decode() if isinstance(args[-1], bytes) else str(args[-1])))

        if kind == "CoSimulation":
            assert simulate()["time"][-1] == 0.0
        else:
            with pytest.raises(Exception, match="termination during initial event update"):
                simulate()
        said = _diverged_said([m.removesuffix(" (the simulation ends at its start)") for m in logged])
        assert len(said) == 1 and _said_time(said[0]) == 0.0, logged


@pytest.mark.parametrize("key", ["base2", "sampled3"])
def test_model_exchange_warns_where_r_passes_l2_as_flexarm_run(fmus, key):
    """Model exchange: the event indicator arm.L2 − r; at its event, with debug logging, the run's warning in its
    words, as often as the run warns (the base run's r overshoots its goal L2 once), at the run's located time
    to CVode's tolerance; the simulation goes on, as the run does.  FMI 3 too, whose importer calls no
    CompletedIntegratorStep (needsCompletedIntegratorStep = false): CVode hands the event back with r = L2
    exactly, where a test r > L2 said nothing (FMI 2 warned a step late, FMI 3 never); r = L2 is beyond, as the
    indicator's own domain (arm.L2 − r not > 0) says."""
    scenario, overrides = BUNDLED[key][:2]
    config = load_scenario(scenario, overrides)
    ref = run(config)
    exits = [e for e in ref.events if e["kind"] == "geometry_exit"]
    assert exits and exits[-1]["time"] < HORIZON
    logged = []
    rtol = 1e-6  # (at 1e-8 CVode stops on its 500 steps per output interval)
    res = simulate_fmu(str(fmus[key].path), fmi_type="ModelExchange", stop_time=HORIZON,
                       output_interval=config.solver.output_step, output=["r"], relative_tolerance=rtol,
                       debug_logging=True, logger=lambda *args: logged.append(args[-1].decode() if isinstance(
                           args[-1], bytes) else str(args[-1])))
    assert res["time"][-1] == HORIZON and res["r"].max() > config.arm.L2
    said = [m for m in logged if m.startswith(f"flexarm: protruding length r exceeded L2 = {config.arm.L2:g} m at "
                                              "t = ") and m.endswith("(the inside part of beam 2 would have negative "
                                                                     "length)")]
    assert len(said) == len(exits), (said, exits)
    dof = 7
    for text, event in zip(said, exits):
        r, r_dot = event["state"][0], event["state"][dof]
        assert abs(_said_time(text) - event["time"]) <= 10.0 * (rtol * r + config.solver.atol) / abs(r_dot), text


def test_python_servo_co_simulation_agrees_with_sampled_run(fmus, sampled_run):
    """A co-simulation master in Python: flexarm's sampled servo reads the FMU's outputs, sets its efforts."""
    from fmpy.fmi2 import FMU2Slave

    config = load_scenario("base", SAMPLED)
    plant = build_plant(config)
    servo = build_controller(config, plant)
    path = str(fmus["open2"].path)
    md = read_model_description(path)
    folder = extract(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="arm")
    dof = plant.dof
    names = coordinate_names(sampled_run, dof)
    try:
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0, stopTime=HORIZON)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        states, efforts = [vr[n] for n in names], [vr[n] for n in EFFORTS]
        z = servo.initial_state()
        x = np.array(fmu.getReal(states))
        out = [x]
        for k in range(int(round(HORIZON / SAMPLE))):
            t = k * SAMPLE
            z = servo.update(t, x[:dof], x[dof:], z)
            fmu.setReal(efforts, list(servo.output(t, x[:dof], x[dof:], z)))
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=SAMPLE)
            x = np.array(fmu.getReal(states))
            out.append(x)
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(folder, ignore_errors=True)
    out = np.array(out)
    errors = {n: peak_error(out[:, i], sampled_run[n]) for i, n in enumerate(names)}
    assert max(errors.values()) <= 1e-6, errors


# ---------------------------------------------------------------------------- the leadscrews' held-zero lock
#: 1 ms communication steps of the open-loop FMU's held-zero tests, and the torque that turns θ there (N·m)
LOCK_STEP, LOCK_TORQUE = 1e-3, 0.01
#: The θ efforts of each step: (a) θ moving under T, then T_c_theta = 0 held for 5 steps (the screw locks at
#: 5 ms), then T from rest; (b) zero from the start (the run that starts moving with zero input locks at t = 0).
LOCK_PLANS = {"zero_later": [LOCK_TORQUE] * 5 + [0.0] * 5 + [LOCK_TORQUE] * 5,
              "zero_at_start": [0.0] * 3 + [LOCK_TORQUE] * 4}


def _zero_effort_start(config):
    """(θ(0), θ̇(0)) at which the sampled servo's θ effort is exactly 0 with θ moving: its row of D has the two
    entries D_θ, D_θ̇ (feedback on θ − 0 and θ̇ − 0; the integrator's z(0) = 0), and θ = −D_θ̇/16, θ̇ = D_θ/16 make
    D_θ θ + D_θ̇ θ̇ the difference of two roundings of the same product (scaled by a power of two): 0 to the bit."""
    lin = build_controller(config, build_plant(config)).linear_form()
    row = np.flatnonzero(lin.D[1])
    assert row.size == 2 and [lin.channels[lin.input_channel[j]] for j in row] == ["theta", "theta_dot"]
    assert all(lin.setpoint_channel[j] < 0 and lin.setpoint_value[j] == 0.0 for j in row)
    d_theta, d_rate = lin.D[1, row]
    theta, rate = float(-d_rate / 16), float(d_theta / 16)
    assert d_theta * theta + d_rate * rate == 0.0 and rate != 0.0
    return theta, rate


def test_a_sampled_servo_holding_zero_stops_a_moving_screw_axis_as_flexarm(fmus):
    """The FMU's own sampled servo started where its θ effort is exactly 0 with θ moving: the update at t = 0 holds
    u_θ = 0, the θ leadscrew locks and θ̇ drops to 0 (flexarm's sampled run records screw_locks at 0), and the servo
    turns θ again from rest at the next instant.  Co-simulation and model exchange (the update at the initial
    event) reproduce the run to 1e-6 of each column's peak; the stale rate the FMU used to keep (−0.58 rad/s,
    back at 1 ms) moves θ by ~10 mrad in these 20 ms, against the run's ~0.1 mrad."""
    config = load_scenario("base", SAMPLED)
    theta0, rate0 = _zero_effort_start(config)
    ref = run(load_scenario("base", SAMPLED + [f"initial.theta={theta0!r}", f"initial.theta_dot={rate0!r}",
                                                "solver.t_end=0.02"]))
    assert [(e["time"], e["axis"]) for e in ref.events if e["kind"] == "screw_locks"] == [(0.0, "theta")]
    names = list(coordinate_names(ref, 7)) + ["u_held_T_c_theta"]
    for kind, tolerance in (("CoSimulation", None), ("ModelExchange", 1e-10)):
        res = simulate_fmu(str(fmus["sampled3"].path), fmi_type=kind, stop_time=0.02, output_interval=SAMPLE,
                           start_values={"theta": theta0, "theta_dot": rate0}, output=names,
                           relative_tolerance=tolerance, record_events=False)
        assert len(res) == len(ref.t) == 21
        assert res["u_held_T_c_theta"][0] == 0.0 and res["theta_dot"][0] == res["theta_dot"][1] == 0.0
        # (model exchange: FMPy takes the time event at its stop time, where flexarm's run ends without an update)
        last = len(res) - (kind == "ModelExchange")
        errors = {n: peak_error(res[n][:last], ref[n][:last]) for n in names}
        assert max(errors.values()) <= 1e-6, (kind, errors)


def _stepped_efforts(plan):
    """flexarm's stepped arm (inputs = "efforts", the open-loop FMU's configuration, θ̇(0) = 1 rad/s) under the
    plan's θ efforts held over 1 ms steps: its state after each step."""
    from flexarm.parameters import apply_overrides
    from flexarm.stepping import SimulatedArm

    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (controller.sample_time is not read without a controller inside)
        arm = SimulatedArm(apply_overrides(load_scenario("base", SAMPLED), ["initial.theta_dot=1.0"]),
                           inputs="efforts")
    out = []
    for torque in plan:
        arm.step(np.array([0.0, torque, 0.0]), LOCK_STEP)
        out.append(np.array(arm.x[: 2 * arm.dof]))
    return arm, np.array(out)


@pytest.mark.parametrize("plan", sorted(LOCK_PLANS))
def test_an_effort_held_at_zero_stops_a_moving_screw_axis_as_flexarms_stepped_arm(fmus, plan):
    """Open loop, θ̇(0) = 1 rad/s, a co-simulation master that holds each effort over a 1 ms doStep: where
    T_c_theta is 0 on moving θ the FMU's leadscrew locks at the doStep's start (θ̇ = 0 over the stretch; from
    the start for the run that starts moving with zero input) and T turns it from rest, as flexarm's stepped arm
    does at its steps' starts: every state after every step to 1e-6 of the column's peak (the two integrations
    restart with their own first steps; θ̇ is 0 to the bit where locked).  An effort that passes through 0
    (FMI 2's input derivative set) locks nothing, as flexarm's continuous efforts."""
    from fmpy.fmi2 import FMU2Slave

    efforts = LOCK_PLANS[plan]
    arm, ref = _stepped_efforts(efforts)
    path = str(fmus["open2"].path)
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    names = list(arm.plant.coordinate_labels) + [f"{c}_dot" for c in arm.plant.coordinate_labels]
    folder = extract(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="arm")
    try:
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.setReal([vr["theta_dot"]], [1.0])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        out = []
        for k, torque in enumerate(efforts + [0.0]):
            fmu.setReal([vr[n] for n in EFFORTS], [0.0, torque, 0.0])
            if k == len(efforts):  # through 0 at 1 N·m/s: not held
                fmu.setRealInputDerivatives([vr["T_c_theta"]], [1], [1.0])
            fmu.doStep(currentCommunicationPoint=k * LOCK_STEP, communicationStepSize=LOCK_STEP)
            out.append(fmu.getReal([vr[n] for n in names]))
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(folder, ignore_errors=True)
    out = np.array(out)
    zeros = [k for k, torque in enumerate(efforts) if torque == 0.0]
    assert (out[zeros, names.index("theta_dot")] == 0.0).all()
    errors = {n: peak_error(out[: len(efforts), i], ref[:, i]) for i, n in enumerate(names)}
    assert max(errors.values()) <= 1e-6, errors
    rate = out[:, names.index("theta_dot")]
    assert rate[-1] > rate[-2] > 0.0  # the ramp through 0 did not stop θ: it turned it on


@pytest.mark.parametrize("plan", sorted(LOCK_PLANS))
def test_an_effort_set_to_zero_in_event_mode_stops_a_moving_screw_axis(fmus, plan):
    """Model exchange (FMI 3, FMPy's CVode): the efforts' jumps are input events (two rows at each), the FMU stops
    θ in event mode where T_c_theta becomes 0 (at the initial event for the plan that starts at 0): the
    coordinates of flexarm's stepped arm to 1e-6 of peak, θ̇ = 0 inside each zero stretch."""
    efforts = LOCK_PLANS[plan]
    arm, ref = _stepped_efforts(efforts)
    n = len(efforts)
    t = np.arange(n + 1) * LOCK_STEP
    rows = [(t[0], efforts[0])]
    for k in range(1, n):
        if efforts[k] != efforts[k - 1]:
            rows.append((t[k], efforts[k - 1]))
        rows.append((t[k], efforts[k]))
    rows.append((t[n], efforts[-1]))
    table = np.zeros(len(rows), dtype=[("time", float)] + [(e, float) for e in EFFORTS])
    table["time"], table["T_c_theta"] = [r[0] for r in rows], [r[1] for r in rows]
    dof = arm.dof
    names = list(arm.plant.coordinate_labels)
    res = simulate_fmu(str(fmus["open3"].path), fmi_type="ModelExchange", stop_time=t[n], output_interval=LOCK_STEP,
                       start_values={"theta_dot": 1.0}, input=table, output=names + ["theta_dot"],
                       relative_tolerance=1e-10, record_events=False)
    assert len(res) == n + 1
    errors = {c: peak_error(res[c][1:], ref[:, i]) for i, c in enumerate(names[:dof])}
    assert max(errors.values()) <= 1e-6, errors
    inside = [k for k in range(1, n) if efforts[k - 1] == efforts[k] == 0.0]  # samples strictly inside a stretch
    # The FMU sets θ̇ = 0 in event mode.  Since the FMU has an event indicator (r − solver.r_min), FMPy's CVode
    # locates roots, and after the event FMPy sets the input's left value at the event time (the effort before
    # the jump) for CVode's evaluations there (its call log shows it): θ̇ moves by ~1e-11 rad/s, which the locked
    # screw then keeps (θ̇' = 0 while u = 0).  Unlocked, θ̇ would stay near its 1 rad/s.
    assert inside and (abs(res["theta_dot"][inside]) <= 1e-9).all(), res["theta_dot"][inside]


class _ModelExchange:
    """An FMU's model-exchange interface in continuous-time mode (FMI 2 or 3): derivatives at (t, x, u)."""

    def __init__(self, info):
        from fmpy.fmi2 import FMU2Model
        from fmpy.fmi3 import FMU3Model

        path = str(info.path)
        md = read_model_description(path)
        self.folder = extract(path)
        self.v3 = info.fmi_version == 3
        cls = FMU3Model if self.v3 else FMU2Model
        self.fmu = cls(guid=md.guid, unzipDirectory=self.folder, modelIdentifier=md.modelExchange.modelIdentifier,
                       instanceName="rhs")
        self.fmu.instantiate()
        if not self.v3:
            self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.fmu.enterContinuousTimeMode()
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.nx = info.model.nx

    def derivative(self, t, x, u=None):
        if u is not None:
            self.set(EFFORTS, u)
        self.fmu.setTime(t)
        self.fmu.setContinuousStates((ctypes.c_double * self.nx)(*x), self.nx)
        dx = (ctypes.c_double * self.nx)()
        if self.v3:
            self.fmu.getContinuousStateDerivatives(dx, self.nx)
        else:
            self.fmu.getDerivatives(dx, self.nx)
        return np.array(dx)

    def set(self, names, values):
        vrs = [self.vr[n] for n in names]
        (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)(vrs, list(values))

    def get(self, names):
        vrs = [self.vr[n] for n in names]
        return list(self.fmu.getFloat64(vrs) if self.v3 else self.fmu.getReal(vrs))

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.folder, ignore_errors=True)


def _states(plant, nx, rng):
    """States across the stroke (the end stops of the physical model compressed at 0.15 and 1.95 m), random
    angles, small deflections, rates and controller states, and a time inside the base run."""
    dof = plant.dof
    for r in (0.15, 0.5, 1.0, 1.5, 1.95, 2.0):
        x = np.zeros(nx)
        x[0], x[1], x[2] = r, rng.uniform(-0.6, 0.6), rng.uniform(-1, 1)
        x[3:dof] = rng.normal(scale=1e-3, size=dof - 3)
        x[dof : 2 * dof] = rng.normal(scale=0.3, size=dof)
        x[2 * dof :] = rng.normal(scale=0.1, size=nx - 2 * dof)
        yield float(rng.uniform(0, 5)), x


def _config(key):
    return load_scenario(*BUNDLED[key][:2])


@pytest.mark.parametrize("key", ["base2", "physical2", "damped2", "prescribed3"])
def test_c_right_hand_side_equals_the_python_reference(fmus, key):
    """The FMU's C (drives, end stops, damping, prescribed motion, controller, solve) against FlexibleArm and the
    Python controller, at states across the stroke (end stops compressed included), with tip, strain and
    acceleration outputs."""
    from flexarm.sensors import RootStrainGauges, TipAccelerometer

    config = _config(key)
    plant = build_plant(config)
    controller = build_controller(config, plant)
    info = fmus[key]
    me = _ModelExchange(info)
    dof = plant.dof
    rng = np.random.default_rng(26)
    gauges = RootStrainGauges(plant.modes, config.sensors.strain_half_depth)
    accelerometer = TipAccelerometer(plant)
    try:
        for t, x in _states(plant, info.model.nx, rng):
            q, qd, z = x[:dof], x[dof : 2 * dof], x[2 * dof :]
            if info.model.with_controller:
                u = controller.output(t, q, qd, z)
                zd = controller.state_derivative(t, q, qd, z)
                dx = me.derivative(t, x)
            else:
                u = rng.normal(scale=[5.0, 1.0, 1.0])
                zd = np.zeros(0)
                dx = me.derivative(t, x, u)
            q_rate, qdd = plant.state_derivative(t, q, qd, u)
            expected = np.concatenate([q_rate, qdd, zd])
            assert np.allclose(dx, expected, rtol=1e-11, atol=1e-11 * np.max(np.abs(expected))), (t, dx - expected)
            got = dict(zip(("tip_x", "tip_y", "tip_z", "strain_V", "strain_W", "tip_ax", "tip_ay", "tip_az"),
                           me.get(("tip_x", "tip_y", "tip_z", "strain_V", "strain_W", "tip_ax", "tip_ay", "tip_az"))))
            tip = [got["tip_x"], got["tip_y"], got["tip_z"]]
            assert np.allclose(tip, plant.tip_position(q), rtol=1e-13, atol=1e-14)
            assert np.allclose([got["strain_V"], got["strain_W"]], gauges.measure(t, q, qd), rtol=1e-12, atol=1e-18)
            assert np.allclose([got["tip_ax"], got["tip_ay"], got["tip_az"]],
                               accelerometer.tip_acceleration(q, qd, qdd), rtol=1e-6, atol=1e-6)
    finally:
        me.close()


@pytest.mark.parametrize("key", ["base2", "physical2", "damped2", "prescribed3"])
def test_c_right_hand_side_is_the_compiled_kernels(fmus, key):
    """The same operations in the same order as flexarm's compiled kernel (CompiledLoop.evaluate): equal to a few
    units in the last place (0 on this project's machines), so the co-simulation takes flexarm's steps."""
    from flexarm.compiled.loop import CompiledLoop

    config = _config(key)
    plant = build_plant(config)
    loop = CompiledLoop(plant, build_controller(config, plant), purpose="rhs")
    me = _ModelExchange(fmus[key])
    try:
        for t, x in _states(plant, fmus[key].model.nx, np.random.default_rng(1)):
            code, expected = loop.evaluate(t, x)
            assert code == 0
            assert np.all(np.abs(me.derivative(t, x) - expected) <= 4 * np.spacing(np.abs(expected))), t
    finally:
        me.close()


def test_binary_has_no_python_and_loads_without_flexarm(fmus, tmp_path):
    info = fmus["base2"]
    folder = extract(str(info.path))
    try:
        binary = os.path.join(folder, info.binary)
        if shutil.which("ldd"):
            libraries = subprocess.run(["ldd", binary], capture_output=True, text=True, check=True).stdout
            assert "libpython" not in libraries and "libm" in libraries
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    # a process in which flexarm cannot be imported at all: only FMPy and the FMU
    script = tmp_path / "load.py"
    script.write_text(
        "import sys\n"
        "class NoFlexarm:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] == 'flexarm':\n"
        "            raise ImportError('flexarm is not available in this process')\n"
        "sys.meta_path.insert(0, NoFlexarm())\n"
        "from fmpy import simulate_fmu\n"
        f"res = simulate_fmu({str(info.path)!r}, fmi_type='CoSimulation', stop_time=1.0, output_interval=0.5, "
        "output=['r', 'theta'])\n"
        "assert not any(m.split('.')[0] == 'flexarm' for m in sys.modules)\n"
        "print(repr(float(res['r'][-1])))\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run([sys.executable, "-I", str(script)], capture_output=True, text=True, env=env, cwd=tmp_path,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    ref = run(load_scenario("base", ["solver.t_end=1.0", "solver.output_step=0.5"]))
    assert abs(float(done.stdout.strip()) - ref["r"][-1]) <= 1e-6 * np.max(np.abs(ref["r"]))


@pytest.mark.parametrize("overrides,flag,words", [
    (["model.case=1"], [], "model.case = 1"),
    # named as the user set it, not by the sensor's class ("sensor JointEncoders has ... (sensors.*_noise)")
    (["controller.sample_time=0.001", "sensors.encoder_noise_r=1e-5"], ["--with-controller", "--kind", "cs"],
     "the sensor of channels r, theta, phi has measurement noise (sensors.encoder_noise_r = 1e-05): "),
    (["controller.type=lqg", "lqg.sensors=encoders+strain", "controller.sample_time=0.001", "sensors.strain_noise=1e-7"],
     ["--with-controller", "--kind", "cs"], "the sensor of channels strain_V, strain_W has measurement noise "
     "(sensors.strain_noise = 1e-07): "),
    (["axes.r.end_stop='impact'"], [], "end_stop = 'impact'"),
    (["axes.r.drive='leadscrew_friction'"], [], "stick–slip"),
    (["axes.r.lock_threshold=10"], [], "sticks and slips"),
    (["plant='two-mass'"], [], "only the flexible arm"),
])
def test_refused_configurations_say_why(tmp_path, capsys, overrides, flag, words):
    args = ["export", "fmu", "base", "--out", str(tmp_path / "arm.fmu"), *flag]
    for o in overrides:
        args += ["--set", o]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "cannot export" in err and words in err and "Traceback" not in err
    assert not (tmp_path / "arm.fmu").exists()


def test_a_sensor_not_made_from_a_configuration_names_its_noise_by_channel():
    """The refusal's words for a sensor without configuration keys (one a caller built): the channel, σ, unit."""
    from flexarm.sensors import JointEncoders

    assert JointEncoders(noise_std=(0.0, 1e-5, 0.0)).noise_text() == "noise 1e-05 rad on channel theta"
    assert JointEncoders(noise_std=(0.0, 1e-5, 0.0)).with_noise_keys(
        ("a.r", "a.theta", "a.phi")).noise_text() == "a.theta = 1e-05"
    assert JointEncoders().noise_text() == ""


KERNEL_LIKE = """
def f(n, x, W, CF, CI):
    acc = 0.0
    k = (n * 7) // 7 + (-n) % 1
    for i in range(k - 1, -1, -1):
        if i == 2:
            continue
        a, b = CI[i], CF[i] * x
        acc += (a / 2 if a > 1 else b ** 2) - min(i, 1) * max(0.5, a)
        if not (0 < acc <= 1e9):
            break
    W[0] = acc
    W[1] = abs(-k) + abs(-x) + _math.sqrt(abs(acc)) + (x if k >= 2 and x < 3.0 else -1.0) ** 3
    return k + 1
"""


@pytest.mark.skipif(shutil.which("cc") is None, reason="no cc")
def test_kernel_translation_keeps_numbas_types_and_order(tmp_path):
    """The translator on a function in the kernel's language: int / int is true division, x ** 2 repeated
    squaring, min/max of mixed types, ranges counting down, continue/break, tuple assignment; the C, compiled,
    computes what Python computes."""
    import math

    from flexarm.export.fmu import ccode, kernel_c

    src = kernel_c.KernelSource(KERNEL_LIKE, {})
    types = {"n": kernel_c.INT, "x": kernel_c.FLOAT, **kernel_c.ARRAYS}
    text, _ = kernel_c.translate_function(src, "f", "f_c", types, {})
    (tmp_path / "f.c").write_text("#include <math.h>\n#include <stdint.h>\n#include <stdlib.h>\n"
                                  + ccode.NUMBA_HELPERS + text)
    subprocess.run(["cc", "-shared", "-fPIC", "-O2", "-std=c99", "-ffp-contract=off", str(tmp_path / "f.c"),
                    "-o", str(tmp_path / "f.so"), "-lm"], check=True)
    lib = ctypes.CDLL(str(tmp_path / "f.so"))
    lib.f_c.restype = ctypes.c_int64
    lib.f_c.argtypes = [ctypes.c_int64, ctypes.c_double, ctypes.POINTER(ctypes.c_double),
                        ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int64)]
    namespace = {"_math": math}
    exec(KERNEL_LIKE, namespace)
    for n, x in ((5, 0.7), (4, 2.5), (1, -3.0)):
        CF = [0.25 * j - 0.3 for j in range(6)]
        CI = [3 - j for j in range(6)]
        W_py, W_c = [0.0, 0.0], (ctypes.c_double * 2)()
        k_py = namespace["f"](n, x, W_py, CF, CI)
        k_c = lib.f_c(n, x, W_c, (ctypes.c_double * 6)(*CF), (ctypes.c_int64 * 6)(*CI))
        assert (k_c, list(W_c)) == (k_py, W_py)


def test_kernel_translation_refuses_what_it_does_not_know():
    from flexarm.export.fmu import kernel_c

    types = {"a": kernel_c.INT, **kernel_c.ARRAYS}
    loop_else = "    while a > 0:\n        a = a - 1\n    else:\n        a = 0\n    return a\n"
    for body, words in ((loop_else, "while ... else"),
                        ("    return _np.sort(a)\n", "call of _np.sort"),
                        ("    b = [a]\n    return a\n", "expression")):
        src = kernel_c.KernelSource("def f(a, W, CF, CI):\n" + body, {})
        with pytest.raises(kernel_c.UnsupportedKernelCode, match=words.replace(".", "[.]")):
            kernel_c.translate_function(src, "f", "f_c", types, {})


def test_no_compiler_is_a_clear_error(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    assert main(["export", "fmu", "base", "--out", str(tmp_path / "arm.fmu")]) == 2
    assert "needs a C compiler" in capsys.readouterr().err


def test_a_cc_that_names_no_program_is_refused_not_replaced(tmp_path, capsys, monkeypatch):
    """CC asks for one compiler (a cross compiler for Simulink on Windows, say): a CC that is not on the PATH is an
    error naming it, not a silent build with cc for this platform (it used to build with cc)."""
    monkeypatch.setenv("CC", "no-such-cc -O1")
    assert main(["export", "fmu", "base", "--out", str(tmp_path / "arm.fmu")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "CC = 'no-such-cc -O1' names no program on the PATH" in err, err
    assert err.startswith("flexarm: error: flexarm export fmu needs a C compiler"), err
    assert not (tmp_path / "arm.fmu").exists()


@pytest.mark.parametrize("name", ["arm", "arm.zip", "arm.FMU.txt"])
def test_an_out_that_is_not_an_fmu_file_name_is_refused_before_the_build(tmp_path, capsys, name):
    """--out arm (no .fmu) wrote a file "arm": the FMI standard names an FMU NAME.fmu (FMPy reads any zip, tools
    that pick files by their suffix do not); refused in one line before anything is compiled."""
    out = tmp_path / name
    assert main(["export", "fmu", "rigid", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"flexarm: error: --out {str(out)!r} is invalid: an FMU's file "
                                                   "name ends in .fmu"), err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_an_empty_out_is_refused_in_one_line(tmp_path, capsys, monkeypatch):
    """--out '' is the path '.': it has no name, and the message's example (with_suffix) was a ValueError traceback."""
    monkeypatch.chdir(tmp_path)
    assert main(["export", "fmu", "rigid", "--out", ""]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out '.' is invalid: an FMU's file name ends in .fmu" in err, err
    assert "e.g. 'rigid.fmu'" in err and list(tmp_path.iterdir()) == []


def test_command_writes_the_fmu(fmus):
    md = read_model_description(str(fmus["fast3"]))
    assert md.fmiVersion == "3.0" and md.coSimulation is not None and md.modelExchange is None
    assert [v.name for v in md.modelVariables if v.causality == "input"] == ["r_ref", "theta_ref", "phi_ref"]


@pytest.mark.parametrize("kind, noted", [("cs", True), ("me", False)])
def test_a_method_the_co_simulation_does_not_carry_is_said(tmp_path, capsys, monkeypatch, kind, noted):
    """solver.method = "Radau" is not the co-simulation FMU's method (its embedded DOP853): the export says so on
    stderr; a model-exchange FMU leaves the method to the importer and says nothing. (The C compile is not what
    this checks: it is replaced by writing the binary's file.)"""
    import flexarm.export.fmu as fmu

    monkeypatch.setattr(fmu, "_compile", lambda compiler, folder, sources, target: target.write_bytes(b"") or ["cc"])
    out = tmp_path / "arm.fmu"
    assert main(["export", "fmu", "base", "--out", str(out), "--kind", kind, "--set", 'solver.method="Radau"']) == 0
    err = capsys.readouterr().err
    assert ("solver.method = 'Radau' is not exported" in err) == noted
    assert zipfile.is_zipfile(out)


def test_a_bundled_loop_too_stiff_for_the_co_simulation_is_said(tmp_path, capsys, monkeypatch):
    """A bundled servo with ζ = 1e6 (a pole at ~2ζω): the co-simulation's explicit DOP853 would crawl, where
    flexarm run stops at t = 0 as stiff; the export says so with the same eigenvalue, and nothing for the servo as
    designed."""
    import flexarm.export.fmu as fmu

    monkeypatch.setattr(fmu, "_compile", lambda compiler, folder, sources, target: target.write_bytes(b"") or ["cc"])
    out = tmp_path / "arm.fmu"
    stiff = ["--set", "servo.zeta_theta=1e6"]
    assert main(["export", "fmu", "fast", "--out", str(out), "--kind", "cs", "--with-controller", *stiff]) == 0
    err = capsys.readouterr().err
    assert "the bundled closed loop is stiff" in err and "model-exchange FMU into an implicit solver" in err
    whole = run(load_scenario("fast", ["servo.zeta_theta=1e6"]))
    (event,) = [e for e in whole.events if e["kind"] == "stiff"]
    assert f"ρ = {event['fastest_rad_s']:.3g} rad/s" in err
    assert main(["export", "fmu", "fast", "--out", str(out), "--kind", "cs", "--with-controller"]) == 0
    assert "stiff" not in capsys.readouterr().err
