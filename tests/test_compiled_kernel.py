"""The generic compiled kernel (flexarm.compiled): its DOP853 coefficients, its equations, its linear controller,
its imports, and that Ctrl-C and time limits act within a fraction of a second without changing the steps.

Every test runs the n = 2 arm (the kernel the rest of the suite builds too) except the equation emitter's,
which compares with numba-compiled generated code for n = 0 (cheap to compile).
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")

from flexarm import compiled
from flexarm.compiled import _dop853
from flexarm.controllers import LinearController
from flexarm.plant import FlexibleArm
from flexarm.references import ReferenceSignal
from flexarm.runner import build_controller, run
from flexarm.scenarios import load_scenario
from flexarm.sensors import CoordinateSensor, Sensor
from flexarm.simulator import ClosedLoop

SRC = str(Path(compiled.__file__).resolve().parents[2])


def _env():
    return dict(os.environ, PYTHONPATH=SRC)


def test_dop853_coefficients_are_scipys():
    from scipy.integrate._ivp import dop853_coefficients as scipy_dop

    for name in ("A", "C", "E3", "E5", "D"):
        assert np.array_equal(np.array(getattr(_dop853, name)), getattr(scipy_dop, name)), name
    assert (_dop853.N_STAGES, _dop853.N_STAGES_EXTENDED, _dop853.INTERPOLATOR_POWER) == (
        scipy_dop.N_STAGES, scipy_dop.N_STAGES_EXTENDED, scipy_dop.INTERPOLATOR_POWER)


def test_importing_the_compiled_package_imports_neither_numba_nor_scipy_integrate():
    code = ("import sys, flexarm.compiled; "
            "print([m for m in ('numba', 'scipy.integrate', 'scipy') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_a_generic_cpu_build_has_its_own_artefacts(monkeypatch):
    """NUMBA_CPU_NAME=generic (CI's portability run) compiles with no optional CPU feature, as numba resolves it:
    the artefacts' digest says so and differs from the host build's, so the two builds never share a file."""
    from flexarm.compiled import build

    text = "DOF = 1\n"
    monkeypatch.delenv("NUMBA_CPU_NAME", raising=False)
    monkeypatch.delenv("NUMBA_CPU_FEATURES", raising=False)
    host, host_digest = build.target_cpu(), build.assemble(text, "test")[1]
    assert host.split("|")[1], host  # the host's features
    monkeypatch.setenv("NUMBA_CPU_NAME", "generic")
    assert build.target_cpu() == "generic|"
    generic_digest = build.assemble(text, "test")[1]
    monkeypatch.setenv("NUMBA_CPU_FEATURES", "+sse2")
    assert build.target_cpu() == "generic|+sse2"
    assert len({host_digest, generic_digest, build.assemble(text, "test")[1]}) == 3


def test_two_models_share_one_kernel_artefact():
    """The kernel (DOP853, events, dense output, MODE_DERIVED) is one artefact for every model: a second model
    loads or compiles only its own equations (rhs, energies), and both call the same machine code of the kernel.
    n = 0 and n = 1: models the rest of the suite builds too."""
    import ctypes

    from flexarm.compiled import build

    build.forget_loaded()  # (the kernels already loaded stay valid; these are loaded once more)
    before = build.kernel_stats()
    k0 = build.kernel_module(0)
    middle = build.kernel_stats()
    k1 = build.kernel_module(1)
    after = build.kernel_stats()
    # artefacts loaded or built: n = 0 its own and the shared kernel's; n = 1 its own only
    assert sum(middle.values()) - sum(before.values()) == 2
    assert sum(after.values()) - sum(middle.values()) == 1
    assert k0.kernel_path == k1.kernel_path and k0.path != k1.path
    assert k0.kernel_path.name.startswith("closed_loop_kernel_") and k1.path.name.startswith("closed_loop_eom_n1_")
    address = ctypes.cast(k0.kernel, ctypes.c_void_p).value
    assert address == ctypes.cast(k1.kernel, ctypes.c_void_p).value and k0.rhs_address != k1.rhs_address
    assert set(k0.kernel_record["symbols"]) == {"kernel"}
    assert set(k0.record["symbols"]) == set(k1.record["symbols"]) == {"rhs", "energies"}
    assert "kernel" not in k1.record["build_split_cpu_s"]  # its build compiled only its equations
    names = {f[0] for f in build.artefact_files()}  # what a sweep ships to its workers: both artefacts
    assert {f"{k0.kernel_path.stem}.kernel.o", f"{k1.path.stem}.rhs.o", f"{k1.path.stem}.energies.o"} <= names


def test_the_shared_kernels_digest_is_of_its_templates_and_toolchain_not_of_a_model(tmp_path, monkeypatch):
    """A changed kernel or Radau template gives a new kernel artefact; the kernel's text has no equations, and a
    model's artefact does not change with the Radau template (which it does not contain)."""
    from flexarm.compiled import build

    eom = "DOF = 2\nFORCE_TERMS = ('elastic',)\n"
    kernel, digest = build.assemble_kernel()
    model_digest = build.assemble(eom, "x")[1]
    assert "EOM_SOURCE = None" in kernel and "\nDOF =" not in kernel and build.assemble_kernel(())[1] != digest
    changed = tmp_path / "_kernel_template.py"
    changed.write_text(build.TEMPLATE.read_text(encoding="utf-8") + "\n# a changed template\n", encoding="utf-8")
    monkeypatch.setattr(build, "TEMPLATE", changed)
    assert build.assemble_kernel()[1] != digest and build.assemble(eom, "x")[1] != model_digest
    monkeypatch.undo()
    radau = tmp_path / "_radau_template.py"
    radau.write_text(build.APPENDED[0].read_text(encoding="utf-8") + "\n# a changed Radau\n", encoding="utf-8")
    monkeypatch.setattr(build, "APPENDED", (radau,))
    assert build.assemble_kernel()[1] != digest and build.assemble(eom, "x")[1] == model_digest


def test_emitted_equations_equal_numba_compiled_generated_code(rng):
    """The in-place LLVM IR of the generated equations computes the very bits numba computes for the generated
    functions themselves (n = 0: cheap to compile)."""
    import numba

    from flexarm.compiled._intrinsics import equation_intrinsic
    from flexarm.generated import load_equations

    eom = load_equations(0)
    text = Path(eom.__file__).read_text(encoding="utf-8")
    names = ("mass_matrix", "energies")  # between them: powers, sin and cos, divisions, folded constants
    blocks = equation_intrinsic(text, names)
    dof, npar = eom.DOF, len(eom.PARAMETERS)
    sizes = [dof * dof, len(eom.ENERGY_TERMS)]
    offsets = tuple(int(o) for o in np.cumsum([0] + sizes[:-1]))

    @numba.njit(error_model="numpy")
    def emitted(x, p, out):
        blocks(x, 0, p, 0, out, offsets)

    reference = {name: numba.njit(error_model="numpy")(getattr(eom, name)) for name in names}
    for _ in range(5):
        x = rng.normal(size=2 * dof)
        x[0] = rng.uniform(0.5, 2.0)
        p = rng.uniform(0.1, 3.0, size=npar)
        out = np.zeros(sum(sizes))
        emitted(x, p, out)
        want = [reference["mass_matrix"](x[:dof].copy(), p), reference["energies"](x[:dof].copy(), x[dof:].copy(), p)]
        assert np.array_equal(out, np.concatenate([np.ravel(w) for w in want]))


_OVERLAP_SOURCE = '''
import numpy
def f(q, p):
    """The constructs of case 1's overlap terms (the protruding beam passing beam 1's end)."""
    (r, s) = q
    (L1, L2) = p
    x_ov = min(max(L1 - L2 + r, 0.0), L1)
    dx_ov = 1.0 if 0.0 < L1 - L2 + r < L1 else 0.0
    beyond = 1.0 if L1 - L2 + r > L1 else 0.0
    out = numpy.empty(4)
    out[0] = x_ov
    out[1] = dx_ov*s + 2*r*s*r*s
    out[2] = beyond + x_ov**3 - (1/3)*L1
    out[3] = max(s, r, 0.5) - min(r, s) + (2 if r <= s else 3)*r
    return out
'''


def test_emitted_min_max_and_conditions_equal_numba_compiled_code(rng):
    import numba

    from flexarm.compiled._intrinsics import equation_intrinsic

    namespace = {}
    exec(compile(_OVERLAP_SOURCE, "overlap", "exec"), namespace)
    reference = numba.njit(error_model="numpy")(namespace["f"])
    block = equation_intrinsic(_OVERLAP_SOURCE, ("f",))

    @numba.njit(error_model="numpy")
    def emitted(x, p, out):
        block(x, 0, p, 0, out, (0,))

    for k in range(300):
        x, p = 2.0 * rng.normal(size=2), np.abs(rng.normal(size=2)) + 0.1
        if k % 30 == 0:
            x[k % 2] = np.nan  # Python's min/max and comparisons with a NaN, as numba implements them
        out = np.zeros(4)
        emitted(x, p, out)
        assert np.array_equal(out, reference(x.copy(), p), equal_nan=True), (x, p)


# ---------------------------------------------------------------------------------------------- controllers
class _PPolyReference(ReferenceSignal):
    """A smooth move of every axis given as PPolys (so both paths evaluate the same polynomials)."""

    def __init__(self, start, end, duration):
        from scipy.interpolate import CubicHermiteSpline, PPoly

        self.pps = []
        for a, b in zip(start, end):
            s = CubicHermiteSpline([0.0, duration], [a, b], [0.0, 0.0])
            c = np.hstack([np.array([[0.0], [0.0], [0.0], [a]]), s.c, np.array([[0.0], [0.0], [0.0], [b]])])
            self.pps.append(PPoly(c, np.array([-1.0, 0.0, duration, duration + 1.0]), extrapolate=True))
        self.n_axes = len(self.pps)

    def position(self, t):
        return np.array([float(pp(t)) for pp in self.pps])

    def velocity(self, t):
        return np.array([float(pp(t, 1)) for pp in self.pps])

    def acceleration(self, t):
        return np.array([float(pp(t, 2)) for pp in self.pps])

    def to_ppoly(self):
        return list(self.pps)


def _linear_controller(servo, u_max=(20.0, 8.0, 30.0)):
    """A LinearController that uses every part of the block: reference position and velocity feedforward, a
    modal-coordinate sensor, integrators with leakage (A), saturation and back-calculation anti-windup."""
    ref = _PPolyReference([1.2, 0.0, 0.0], [1.8, 0.4, 0.3], 0.4)
    sensors = [CoordinateSensor([0, 1, 2], ["r", "theta", "phi"], ["m", "rad", "rad"]),
               CoordinateSensor([0, 1, 2], ["r", "theta", "phi"], ["m", "rad", "rad"], rates=True),
               CoordinateSensor([3], ["q11"], ["m"])]
    axes = ("r", "theta", "phi")
    inputs = ([(a, f"ref_{a}") for a in axes] + [(f"{a}_dot", f"ref_{a}_dot") for a in axes]
              + [("q11", 0.0)] + [(a, f"ref_{a}") for a in axes])
    kp, kd, ki = servo.kp, servo.kd, servo.ki
    D = np.zeros((3, 10))
    D[range(3), range(3)] = -kp
    D[range(3), range(3, 6)] = -kd
    D[2, 6] = 50.0  # modal feedback into φ
    C = np.diag(ki)
    A = -0.1 * np.eye(3)
    B = np.hstack([np.zeros((3, 7)), -np.eye(3)])
    K_aw = np.diag(1.0 / ki) * 0.5
    return LinearController(ref, sensors, inputs, A, B, C, D, u_max=u_max, K_aw=K_aw,
                            state_names=("z_r", "z_theta", "z_phi"), state_units=("m*s", "rad*s", "rad*s"))


def test_linear_controller_rhs_equals_the_reference_rhs(rng):
    config = load_scenario("base", [])
    plant = FlexibleArm.from_config(config)
    controller = _linear_controller(build_controller(config))
    assert compiled.unsupported_reason(plant, controller) is None
    reference = ClosedLoop(plant, controller)
    fast = compiled.CompiledLoop(plant, controller, purpose="rhs")
    saturated = 0
    for _ in range(20):
        x = np.concatenate([[rng.uniform(0.8, 2.0), rng.uniform(-0.5, 0.8), rng.uniform(-1, 1)],
                            rng.normal(0, 3e-3, 2 * plant.n), rng.normal(0, 0.5, plant.dof), rng.normal(0, 0.1, 3)])
        t = rng.uniform(-0.2, 0.7)
        want = reference.derivative(t, x)
        np.testing.assert_allclose(fast.derivative(t, x), want, rtol=1e-10, atol=1e-10 * np.max(np.abs(want)))
        u = reference.inputs(t, x)
        saturated += int(np.any(np.abs(u) >= controller.u_max))
    assert saturated > 0, "the states should saturate some inputs (anti-windup path)"


def test_linear_controller_runs_compiled_within_its_limits():
    config = load_scenario("base", ["solver.t_end=0.6", "solver.method=DOP853"])
    controller = _linear_controller(build_controller(config), u_max=(8.0, 3.0, 3.0))  # unlimited peaks 11, 4.4, 4.6
    res = run(config, controller=controller)
    assert res.solver_stats["backend"] == "compiled" and res.ok
    for name, limit in zip(("F_c", "T_c_theta", "T_c_phi"), controller.u_max):
        assert np.max(np.abs(res[name])) == limit, name  # reached, never exceeded


def test_the_servo_as_a_linear_block_gives_the_servos_compiled_run():
    config = load_scenario("base", ["solver.t_end=0.4"])
    servo = build_controller(config)
    a = run(config, controller=servo)
    b = run(config, controller=servo.to_linear())
    assert a.solver_stats["backend"] == b.solver_stats["backend"] == "compiled"
    for name in a.data:
        assert np.array_equal(a[name], b[name]), name


class _StrainGauge(Sensor):
    channels = ("strain",)
    units = ("",)

    def measure(self, t, q, qd, qdd=None):
        return np.array([q[3]])


def test_unsupported_controllers_fall_back_with_a_reason():
    config = load_scenario("base", [])
    plant = FlexibleArm.from_config(config)
    servo = build_controller(config)
    lin = servo.to_linear()
    sampled = LinearController(lin.reference, lin.sensors, lin.inputs, lin.A, lin.B, lin.C, lin.D,
                               sample_time=0.01, state_names=lin.state_names[:3])
    assert compiled.unsupported_reason(plant, sampled) is None  # runs compiled now (tests/test_compiled_stops.py)
    gauge = LinearController(lin.reference, [_StrainGauge()], [("strain", 0.0)], np.zeros((0, 0)),
                             np.zeros((0, 1)), np.zeros((3, 0)), np.ones((3, 1)))
    assert "_StrainGauge" in compiled.unsupported_reason(plant, gauge)


# ---------------------------------------------------------------------------------------------- interrupts
def test_returning_to_python_does_not_change_the_steps():
    """The kernel returns to Python after a budget of evaluations (for Ctrl-C and time limits); one step per
    call, the adaptive budget and no return at all give the same run, bit for bit."""
    config = load_scenario("base", ["solver.t_end=1.0"])
    plant = FlexibleArm.from_config(config)
    controller = build_controller(config)
    from flexarm.runner import initial_state

    q0, qd0 = initial_state(config, plant)
    s = config.solver
    kwargs = dict(t_end=s.t_end, output_step=s.output_step, rtol=s.rtol, atol=s.atol)
    runs = [compiled.simulate(plant, controller, q0, qd0, call_budget=b, **kwargs) for b in (1, None, 10**12)]
    for other in runs[1:]:
        assert other.solver_stats["steps"] == runs[0].solver_stats["steps"]
        assert other.solver_stats["rhs_evaluations"] == runs[0].solver_stats["rhs_evaluations"]
        for name in runs[0].data:
            assert np.array_equal(other[name], runs[0][name]), name
    assert [e["kind"] for e in runs[0].events] == [e["kind"] for e in runs[-1].events]


class _Deadline(Exception):
    pass


def test_a_progress_callback_that_raises_stops_a_long_compiled_run_promptly():
    """What `flexarm sweep --timeout` relies on: the compiled loop calls progress often enough in wall time."""
    config = load_scenario("base", ["solver.t_end=3000", "solver.output_step=1"])
    started = []

    def watchdog(t, t_end):
        now = time.perf_counter()
        if not started:
            started.append(now)
        if now - started[0] > 0.2:
            raise _Deadline(t)

    with pytest.raises(_Deadline) as info:
        run(config, progress=watchdog)
    stopped = time.perf_counter()
    assert stopped - started[0] < 0.2 + 0.5
    assert 0.0 < info.value.args[0] < 3000.0


_SIGINT_SCRIPT = """
import sys, time
from flexarm.runner import run
from flexarm.scenarios import load_scenario
run(load_scenario("base", ["solver.t_end=0.1"]))  # load the kernel first
print("ready", flush=True)
try:
    res = run(load_scenario("base", ["solver.t_end=3000", "solver.output_step=1"]))
except KeyboardInterrupt:
    print(time.perf_counter(), flush=True)  # CLOCK_MONOTONIC: comparable with the parent's clock on Linux
    sys.exit(130)
print("finished", res.solver_stats["backend"], flush=True)
"""


def test_ctrl_c_stops_a_compiled_run_within_a_second():
    proc = subprocess.Popen([sys.executable, "-c", _SIGINT_SCRIPT], env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(0.3)  # well inside the long run's integration (~10 s)
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        line = proc.stdout.readline().strip()
        code = proc.wait(timeout=10)
        exited = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert code == 130, (code, line, proc.stderr.read()[-2000:])
    assert float(line) - sent < 1.0  # KeyboardInterrupt raised in the run (typically 0.01 s after the signal)
    assert exited < 3.0  # and the process ended (interpreter teardown takes 0.3-0.7 s on the shared machine)
