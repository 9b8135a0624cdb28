"""The compiled kernel's force elements compute what the elements' own ``generalized_force`` computes, applied as
FlexibleArm.solve applies them (f += applied; a leadscrew r moves by 1/(m2 + mp) × the stop force), and a run of
the physical arm takes the reference path's steps and answers on the compiled path.

n = 2 and 3 arms (kernels the rest of the suite builds too); short runs.
"""

import numpy as np
import pytest

pytest.importorskip("numba")

from flexarm import compiled  # noqa: E402
from flexarm.compiled.support import elements_unsupported_reason  # noqa: E402
from flexarm.elements.base import ForceElement  # noqa: E402
from flexarm.plant import FlexibleArm  # noqa: E402
from flexarm.runner import build_controller, initial_state, run  # noqa: E402
from flexarm.scenarios import load_scenario  # noqa: E402
from flexarm.simulator import ClosedLoop, simulate  # noqa: E402


def _loops(overrides, scenario="base-physical"):
    config = load_scenario(scenario, overrides)
    plant = FlexibleArm.from_config(config)
    plant.event_sources.clear()  # the contact records: events, not forces (the RHS is the same without them)
    controller = build_controller(config, plant)
    assert compiled.unsupported_reason(plant, controller) is None
    return plant, ClosedLoop(plant, controller), compiled.CompiledLoop(plant, controller, purpose="rhs")


def _state(rng, plant, r, rate):
    nf = plant.dof - 3
    return np.concatenate([[r, rng.uniform(-0.5, 0.8), rng.uniform(-1, 1)], rng.normal(0, 3e-3, nf),
                           [rate], rng.normal(0, 0.5, 2), rng.normal(0, 0.3, nf), rng.normal(0, 1e-3, 3)])


def _element_effect(loop, t, x):
    """The derivative with the plant's force elements minus the one without them."""
    elements = loop.plant.force_elements
    with_them = loop.derivative(t, x)
    saved = list(elements)
    elements.clear()
    try:
        return with_them, with_them - ClosedLoop(loop.plant, loop.controller).derivative(t, x)
    finally:
        elements.extend(saved)


# The case-1 tests first: in the whole suite this file starts beside the reproduce study (tests/conftest.py,
# COSTLIEST_FIRST), whose case-1 run would otherwise wait for this file to reach them and build the case-1
# kernel (~26 s of CPU) after its n = 2 and 3 kernels; built first, it is ready when the study gets there.
def test_case1_modal_damping_gives_the_reference_rhs(rng):
    """Case 1 has no closed form of its bending stiffness: the kernel probes the generated elastic force for it,
    as ModalDamping.stiffness does (both beams' modes in each direction, the overlap's coupling included)."""
    plant, reference, fast = _loops(["arm.damping_ratio=[0.3, 0.05, 0.12, 0.08]"], scenario="base-case1")
    assert [e.name for e in plant.force_elements] == ["structural_damping"]
    assert len(plant.force_elements[0].groups[0]) == 4  # n1 + n2 modes bend together in each direction
    for r in (0.4, 1.0, 1.6, 1.95):
        x = _state(rng, plant, r, rng.normal(0, 0.3))
        t = rng.uniform(0.0, 2.0)
        want, effect = _element_effect(reference, t, x)
        got = fast.derivative(t, x)
        # the kernel solves each direction's eigenproblem by Jacobi, the reference by LAPACK's eigh: with four
        # coupled modes per direction (both beams) they agree to ~1e-9 of the damping force (measured 4e-11 to
        # 1.2e-9 over the stroke), ~1e-11 of the derivative; the undamped case-1 kernel to ~6e-13
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10 * np.max(np.abs(want)))
        flexible = slice(plant.dof + 3, 2 * plant.dof)
        assert np.max(np.abs(got - want)[flexible]) <= 1e-8 * np.max(np.abs(effect[flexible]))
        assert np.max(np.abs(effect[flexible])) > 1e-5 * np.max(np.abs(want[flexible]))


def test_a_damped_case1_arm_runs_compiled_and_agrees_with_the_reference_path():
    # 10 ms: the reference path takes ~100 s of CPU per simulated second here (what the kernel part saves)
    overrides = ["solver.t_end=0.01", "solver.output_step=0.0005", "arm.damping_ratio=0.05"]
    res = run(load_scenario("base-case1", overrides))
    assert res.solver_stats["backend"] == "compiled" and "fallback_reason" not in res.solver_stats
    ref = run(load_scenario("base-case1", [*overrides, "solver.backend=reference"]))
    for c in ("r", "theta", "F_c", *[c for c in res.data if c.startswith("q") and not c.endswith("_dot")][:4]):
        assert np.max(np.abs(res[c] - ref[c])) <= 1e-6 * np.max(np.abs(ref[c])), c


@pytest.mark.parametrize("drive", ["leadscrew", "free"])
def test_end_stops_give_the_reference_rhs_in_and_out_of_contact(drive, rng):
    """r inside the stroke [0.2, 1.9] m, pressed into the upper stop, into the lower one, moving in and out
    (the damper's max(0, ·) cut), on the report's leadscrew (the stop acts through its mobility) and on a free r
    (through its Lagrange row)."""
    plant, reference, fast = _loops([f"axes.r.drive={drive}"])
    stops = plant.force_elements[0]
    cases = [(1.0, 0.3), (1.0, -0.3), (1.903, 0.2), (1.903, -0.2), (1.9001, -0.5), (0.197, -0.2), (0.197, 0.3),
             (0.1999, 0.4)]
    pushed = 0
    for r, rate in cases:
        for _ in range(3):
            x = _state(rng, plant, r, rate)
            t = rng.uniform(0.0, 2.0)
            want, effect = _element_effect(reference, t, x)
            got = fast.derivative(t, x)
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))
            force = stops.stop_force(x[: plant.dof], x[plant.dof : 2 * plant.dof])
            if force != 0.0:  # the stop changes r̈ far beyond the tolerance of the comparison
                pushed += 1
                assert abs(got[plant.dof] - want[plant.dof]) <= 1e-10 * abs(effect[plant.dof])
            else:
                assert not np.any(effect)
    assert pushed >= 12


@pytest.mark.parametrize("n", [2, 3])
def test_modal_damping_gives_the_reference_rhs(n, rng):
    """Per-mode ζ (different for each mode: the kernel's eigenvalue order must be eigh's, ascending) at r across
    the stroke; the damping part of the derivative itself agrees, not only the sum."""
    zeta = ",".join(str(z) for z in (0.3, 0.05, 0.12)[:n])
    plant, reference, fast = _loops([f"modes.n={n}", f"arm.damping_ratio=[{zeta}]"])
    assert [e.name for e in plant.force_elements] == ["structural_damping", "end_stop"]
    for r in (0.25, 0.7, 1.3, 1.85, 1.95):
        x = _state(rng, plant, r, rng.normal(0, 0.3))
        t = rng.uniform(0.0, 2.0)
        want, effect = _element_effect(reference, t, x)
        got = fast.derivative(t, x)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))
        flexible = slice(plant.dof + 3, 2 * plant.dof)  # q̈ of the modes: where the damping acts
        assert np.max(np.abs(got - want)[flexible]) <= 1e-10 * np.max(np.abs(effect[flexible]))
        assert np.max(np.abs(effect[flexible])) > 1e-5 * np.max(np.abs(want[flexible]))  # far above 1e-12


def test_physical_run_takes_the_reference_steps_on_the_compiled_path():
    """base-physical into the upper stop (contact at t ≈ 0.73 s): with SciPy's step rule the compiled DOP853
    takes the reference's steps up to the contact (agreement to rounding propagation: 1e-8 relative in q12); the contact is a kink of the right-hand
    side (the damper's force jumps to c·ṙ), where rounding decides steps and the runs agree to the tolerance.
    The contact records are events (flexarm.elements.contact) the kernel does not evaluate: left out of both runs."""
    t_end = 0.8
    config = load_scenario("base-physical", [f"solver.t_end={t_end}", "solver.method=DOP853"])
    plant = FlexibleArm.from_config(config)
    plant.event_sources.clear()
    controller = build_controller(config, plant)
    q0, qd0 = initial_state(config, plant)
    kwargs = dict(t_end=t_end, output_step=0.01, rtol=config.solver.rtol, atol=config.solver.atol)
    ref = simulate(plant, controller, q0, qd0, method="DOP853", **kwargs)
    res = compiled.simulate(plant, controller, q0, qd0, step_control="scipy", **kwargs)
    assert res.solver_stats["backend"] == "compiled" and res.ok and ref.ok
    assert abs(res.solver_stats["steps"] - ref.solver_stats["steps"]) <= 5
    upper = plant.force_elements[0].r_max
    assert np.max(ref["r"]) > upper + 5e-4  # pressed into the stop
    before = ref["r"] < upper - 1e-3
    before[np.argmin(before):] = False
    assert before.sum() > 60
    for c in list(res.metadata["coordinates"]) + ["F_c", "T_c_theta", "T_c_phi", "energy_total"]:
        scale = np.max(np.abs(ref[c]))
        assert np.max(np.abs(res[c][before] - ref[c][before])) / scale < 1e-7, c  # rounding propagation
        assert np.max(np.abs(res[c] - ref[c])) / scale < 1e-5, c
    # the stop's ½ k δ² is in the compiled energy total (compared above), and large enough to be seen there
    stop = max(plant.force_elements[0].energy([r], None) for r in ref["r"])
    assert stop > 1e-3 * np.max(np.abs(ref["energy_total"]))


def test_a_damped_arm_runs_compiled_from_the_runner():
    config = load_scenario("base", ["solver.t_end=0.2", "arm.damping_ratio=0.05"])
    res = run(config)
    assert res.solver_stats["backend"] == "compiled" and "fallback_reason" not in res.solver_stats
    ref = run(load_scenario("base", ["solver.t_end=0.2", "arm.damping_ratio=0.05", "solver.backend=reference"]))
    for c in ("r", "theta", "q11", "q21", "F_c"):
        assert np.max(np.abs(res[c] - ref[c])) <= 1e-6 * np.max(np.abs(ref[c])), c


def test_what_the_kernel_cannot_evaluate_keeps_the_reference_path_with_a_reason():
    # the elastic stops' force and their contact events are the kernel's (tests/test_compiled_events.py)
    config = load_scenario("base-physical", ["solver.t_end=0.1"])
    plant = FlexibleArm.from_config(config)
    assert compiled.unsupported_reason(plant, build_controller(config, plant)) is None
    assert elements_unsupported_reason(plant) is None
    # a force element without a kernel kind
    class Spring(ForceElement):
        name = "user_spring"

        def generalized_force(self, t, q, qd):
            return -10.0 * np.asarray(q)

        def jacobians(self, t, q, qd):
            return -10.0 * np.eye(len(q)), np.zeros((len(q), len(q)))

        def energy(self, q, qd):
            return 0.0

    plant.force_elements.append(Spring())
    reason = compiled.unsupported_reason(plant, build_controller(config, plant))
    assert "user_spring" in reason and "end_stop" not in reason
    assert "user_spring" in elements_unsupported_reason(plant)


def test_base_physical_runs_on_the_compiled_loop_with_the_reference_contacts():
    """The elastic stops' contact records are witnesses of the compiled loop: at the default tolerances
    the same contacts and releases (times within 1e-6 s) and the same motion as the reference path."""
    over = ["solver.t_end=1.0", "solver.output_step=0.01"]
    fast = run(load_scenario("base-physical", over))
    ref = run(load_scenario("base-physical", over + ["solver.backend=reference"]))
    assert fast.solver_stats["backend"] == "compiled" and ref.solver_stats["backend"] == "reference"
    contacts = [[(e["kind"], e["time"]) for e in res.events if e["kind"].startswith("end_stop")]
                for res in (fast, ref)]
    assert len(contacts[1]) >= 2 and [k for k, _ in contacts[0]] == [k for k, _ in contacts[1]]
    assert max(abs(a[1] - b[1]) for a, b in zip(*contacts)) <= 1e-6
    for c in ("r", "theta", "q11", "q21"):
        assert np.max(np.abs(fast[c] - ref[c])) <= 1e-5 * np.max(np.abs(ref[c])), c
