"""The plug-in interfaces are explicit: every shipped plant, structural model, drive, force element, event source,
sensor and controller has the members its protocol or base class declares, and a minimal third-party plug-in that
implements only the protocol's required part works where flexarm used to probe (``hasattr``) and default: a plant
without a tip, a drive without ``attach`` or events, a force element without ``energy_series``, an event source
without ``finish``, a sensor without a ``jacobian``.

Cheap: plants built from the shipped scenarios, a 1-dof oscillator run, and one compiled loop of a kernel the
suite builds anyway (base-physical, n = 2, tests/test_compiled_force_elements.py).
"""

import copy
import math

import numpy as np
import pytest

from flexarm.controllers import Controller, ZeroInput
from flexarm.drives import DRIVES, AxisEquation, Drive
from flexarm.elements import ElasticContactEvents, ElasticEndStops, ImpactEndStops, ModalDamping
from flexarm.elements.base import EventSource, ForceElement
from flexarm.events import EventAction, StateEvent
from flexarm.linear.linearize import sensor_jacobian
from flexarm.models.case1 import BothBeamsFlexible
from flexarm.models.case2 import Case2Model
from flexarm.models.protocol import StructuralModel
from flexarm.models.two_mass import TwoMassSystem
from flexarm.plant import FlexibleArm
from flexarm.plant_protocol import ArmPlant, Plant
from flexarm.runner import build_controller, initial_state
from flexarm.scenarios import load_scenario
from flexarm.sensors import CoordinateSensor, Sensor
from flexarm.sensors.accelerometer import TipAccelerometer
from flexarm.sensors.encoders import JointEncoders
from flexarm.sensors.strain import RootStrainGauges
from flexarm.simulator import ClosedLoop, simulate

from source_trees import collector_paused, nodes_by_type, tree  # noqa: F401 (collector_paused: a module fixture)
from third_party import RadialSpring

ALL_DRIVES = ["axes.r.drive=leadscrew_friction", "axes.theta.drive=free", "axes.phi.drive=prescribed"]


def _arm(scenario, overrides=()):
    return FlexibleArm.from_config(load_scenario(scenario, list(overrides)))


@pytest.fixture(scope="module")
def plants():
    """One of each shipped plant and structural model, and the arm with every drive and element kind."""
    return {
        "case2": _arm("base"),
        "case1": _arm("base-case1"),
        "two-mass": TwoMassSystem.from_config(load_scenario("two-mass")),
        "elastic": _arm("base-physical", ["modes.n=2", "arm.damping_ratio=[0.3, 0.05]"]),
        "impact": _arm("base-physical", ["modes.n=2", "axes.r.end_stop=impact", *ALL_DRIVES]),
    }


def test_every_shipped_plant_is_a_plant_and_the_arms_are_arm_plants(plants):
    for name, plant in plants.items():
        assert isinstance(plant, Plant), name
        assert len(plant.coordinate_units) == len(plant.rate_units) == len(plant.coordinate_labels) == plant.dof
        assert len(plant.input_names) == len(plant.input_units)
        assert isinstance(plant.events(), list) and isinstance(plant.discrete_modes, dict)
        # the capability flag says which plants are arms, and those have the arm's members
        assert isinstance(plant, ArmPlant) == plant.checks_telescoping_geometry == (name != "two-mass"), name
    arm = plants["case2"]
    assert list(arm.coordinate_units[:3]) == ["m", "rad", "rad"] and set(arm.coordinate_units[3:]) == {"m"}
    assert list(arm.rate_units[:3]) == ["m/s", "rad/s", "rad/s"]
    assert plants["two-mass"].events() == [] and plants["two-mass"].discrete_modes == {}


def test_every_structural_model_gives_its_tip_for_one_sample_and_many(plants, rng):
    for name in ("case2", "case1"):
        model = plants[name].model
        assert isinstance(model, StructuralModel), name
        X = np.column_stack([rng.uniform(0.5, 1.9, 6), rng.uniform(-0.4, 0.4, (6, 2)),
                             rng.normal(0, 2e-3, (6, model.dof - 3))])
        one_by_one = np.array([model.tip_deflection(q) for q in X])
        np.testing.assert_allclose(model.tip_deflections(X), one_by_one, rtol=1e-13, atol=1e-16)
        if model.tip_is_linear:  # the rows of tip_deflection_matrix are the tip itself
            np.testing.assert_allclose(X @ model.tip_deflection_matrix().T, one_by_one, rtol=1e-13, atol=1e-16)
    # case 2: Σ Φ_i(1) q_i with the clamped-free tip values 2 (−1)^(i+1) (∫Φ² = 1)
    q = np.array([1.5, 0.2, 0.1, 1e-3, -2e-4, 5e-4, 1e-4])
    np.testing.assert_allclose(Case2Model(2).tip_deflections(q[None, :]), [[2.4e-3, 0.8e-3]], rtol=1e-12)
    # the bending stiffness: EI ε_i⁴ / r³ in closed form for case 2 (ε_1 = 1.8751…), none for case 1
    arm = load_scenario("base").arm
    K = Case2Model(2).bending_stiffness(arm, 1.5)
    assert K[0, 0] == pytest.approx(arm.EI * 1.875104068711961**4 / 1.5**3, rel=1e-9)
    case1 = plants["case1"].model
    assert isinstance(case1, BothBeamsFlexible) and case1.bending_stiffness(arm, 1.5) is None
    assert case1.flexible_matrices_depend_on_r_only is False


def test_every_shipped_drive_element_and_event_source_has_its_interface(plants):
    assert all(issubclass(cls, Drive) for cls in DRIVES.values())
    impact = plants["impact"]
    drives = [*plants["case2"].axis_drives, impact.axis_drives[0].inner, *impact.axis_drives[1:]]  # r: held on a stop
    assert {type(d) for d in drives} == set(DRIVES.values())  # every drive kind, built by a plant
    for drive in drives:
        assert isinstance(drive, Drive) and isinstance(drive.events(), list)
        assert drive.mode is None  # no mode before a run's first event initialisation
        assert drive.direction == 1.0
    held_r = impact.axis_drives[0]  # the stop's wrapper is the friction screw's interface, events included
    assert [e.kind for e in held_r.events()] == [e.kind for e in held_r.inner.events()] != []
    elastic = plants["elastic"]
    assert [type(e) for e in elastic.force_elements] == [ModalDamping, ElasticEndStops]
    assert [type(e) for e in elastic.event_sources] == [ElasticContactEvents]
    assert [type(e) for e in impact.event_sources] == [ImpactEndStops]
    for element in elastic.force_elements:
        assert isinstance(element, ForceElement) and element.events() == []
    for source in (*elastic.event_sources, *impact.event_sources):
        assert isinstance(source, EventSource) and source.events()
    # the stops name the stroke the planner may leave them out in; the damping acts everywhere
    stroke = load_scenario("base-physical").stroke()
    assert elastic.force_elements[1].clear_stroke() == pytest.approx(stroke)
    assert elastic.force_elements[0].clear_stroke() is None
    # the rigid stops' mode is the plant's r_stop mode (free until r rests on a stop)
    assert impact.discrete_modes["r_stop"] == "free"
    assert elastic.event_sources[0].discrete_modes == {} and "r_stop" not in elastic.discrete_modes


def test_every_shipped_sensor_and_controller_has_its_interface(plants, rng):
    arm = plants["case2"]
    q = np.concatenate([[1.4, 0.2, 0.1], rng.normal(0, 2e-3, arm.dof - 3)])
    qd = rng.normal(0, 0.3, arm.dof)
    sensors = [JointEncoders(), JointEncoders(rates=True), RootStrainGauges(arm.modes, 0.005),
               RootStrainGauges(arm.modes, 0.005, rates=True), TipAccelerometer(arm),
               CoordinateSensor([3, 4], ["q11", "q12"], ["m", "m"])]
    for sensor in sensors:
        assert isinstance(sensor, Sensor)
        exact = sensor.jacobian(0.0, q, qd)
        if sensor.needs_acceleration:
            assert exact is None  # no closed form: the accelerometer is refused by a continuous linearization
            continue
        Jq, Jqd = exact
        assert Jqd.shape == Jq.shape == (len(sensor.channels), arm.dof)
        h = 1e-6
        dq = np.column_stack([(sensor.measure(0.0, q + e, qd) - sensor.measure(0.0, q - e, qd)) / (2 * h)
                              for e in np.eye(arm.dof) * h])
        dqd = np.column_stack([(sensor.measure(0.0, q, qd + e) - sensor.measure(0.0, q, qd - e)) / (2 * h)
                               for e in np.eye(arm.dof) * h])
        scale = max(1.0, np.abs(Jq).max(), np.abs(Jqd).max())
        np.testing.assert_allclose(Jq, dq, rtol=1e-6, atol=1e-8 * scale, err_msg=str(sensor.channels))
        np.testing.assert_allclose(Jqd, dqd, rtol=1e-6, atol=1e-8 * scale, err_msg=str(sensor.channels))
    controller = build_controller(load_scenario("base"), arm)
    assert isinstance(controller, Controller) and controller.events() == [] and ZeroInput().events() == []


# --------------------------------------------------------------------------- minimal third-party plug-ins


class Oscillator:
    """A third-party plant implementing only the Plant protocol: a mass m on a spring k, coordinate x (m), input F
    (N); no telescoping geometry, so no tip, no validity record, no geometry events."""

    kind = "oscillator"
    dof, n = 1, 0
    coordinate_labels, coordinate_units, rate_units = ("x",), ("m",), ("m/s",)
    input_names, input_units = ("F",), ("N",)
    checks_telescoping_geometry = False
    follows_reference = False
    generated_equations = False
    kernel_equations = None  # the kernel compiles no equations of it: it runs in Python
    axis_drives = ()  # no driven axis: its state_derivative is its whole equation

    def __init__(self, m=2.0, k=50.0):
        self.m, self.k = m, k
        self.force_elements: list = []
        self.event_sources: list = []

    discrete_modes: dict = {}

    @classmethod
    def from_config(cls, config):
        return cls()

    def events(self):
        return []

    def mass_matrix(self, q):
        return np.array([[self.m]])

    def forces(self, q, qd, u=None):
        return np.array([-self.k * q[0] + (0.0 if u is None else u[0])])

    def state_derivative(self, t, q, qd, u):
        return np.asarray(qd, dtype=float).copy(), self.forces(q, qd, u) / self.m

    def energies(self, q, qd):
        kinetic, strain = 0.5 * self.m * qd[0] ** 2, 0.5 * self.k * q[0] ** 2
        return {"kinetic": kinetic, "gravity": 0.0, "strain": strain, "total": kinetic + strain}

    def initial_state(self, config):
        return np.array([0.01]), np.array([0.0])

    def controller_type(self, config):
        return "open-loop"

    def goal(self, config):
        return ()  # the protocol's default: no goal of its own (it follows no reference)

    def finish(self, result, config, controller, loop, evaluated_events):
        pass

    def shared_parts(self):
        return ()  # the protocol's default: nothing of it is shared by a copy of a discrete state (it has none)

    def held_stops(self, qd, u):
        return ()  # the protocol's default: nothing of it locks where a held input jumps (it has no drives)


def test_a_third_party_plant_of_the_protocol_alone_runs_with_its_own_units_and_no_tip():
    plant = Oscillator()
    assert isinstance(plant, Plant) and not isinstance(plant, ArmPlant)
    res = simulate(plant, ZeroInput(1), [0.01], [0.0], t_end=1.0, output_step=0.05, method="DOP853", rtol=1e-10,
                   atol=1e-13)
    assert res.ok and res.units["x"] == "m" and res.units["x_dot"] == "m/s" and res.units["F"] == "N"
    assert not any(c.startswith("tip") for c in res.columns)  # no tip: no tip columns, no deflection checks
    omega = math.sqrt(plant.k / plant.m)
    np.testing.assert_allclose(res["x"], 0.01 * np.cos(omega * res.t), atol=1e-9)
    np.testing.assert_allclose(res["energy_total"], 0.5 * plant.k * 0.01**2, rtol=1e-8)


def test_a_third_party_plant_that_follows_no_reference_runs_open_loop(tmp_path):
    """An open-loop run of a plant that follows no reference names the plant's goal (Plant.goal): the oscillator
    got AttributeError: 'Oscillator' object has no attribute 'goal', a member the protocol did not declare.  Its
    goal is the protocol's default () (none: no error measured); under a constant F = 1 N from the feed-forward
    table x = F/k + (x0 − F/k) cos ωt."""
    from flexarm.runner import build_controller

    table = tmp_path / "efforts.csv"
    table.write_text("t,F\n0,1.0\n2,1.0\n")
    config = load_scenario("base", ['controller.type="open-loop"', f"feedforward.table={str(table)!r}"])
    plant = Oscillator()
    assert isinstance(plant, Plant)
    goalless = type("Goalless", (), {k: v for k, v in vars(Oscillator).items() if k != "goal"})
    assert not isinstance(goalless(), Plant)  # goal is the protocol's now: a plant without it is none
    controller = build_controller(config, plant)
    assert controller.reference.n_axes == 0  # no goal: a step of no axes
    res = simulate(plant, controller, [0.01], [0.0], t_end=1.0, output_step=0.05, method="DOP853", rtol=1e-10,
                   atol=1e-13)
    assert res.ok
    omega, static = math.sqrt(plant.k / plant.m), 1.0 / plant.k
    np.testing.assert_allclose(res["F"], 1.0, rtol=0, atol=0)
    np.testing.assert_allclose(res["x"], static + (0.01 - static) * np.cos(omega * res.t), atol=1e-9)
    # the shipped plants' goals: the two masses' own step of x1; () for the arm, which follows [reference]
    assert TwoMassSystem.from_config(load_scenario("two-mass")).goal(load_scenario("two-mass")) == (
        load_scenario("two-mass").two_mass.reference_x1,)
    assert _arm("base").goal(config) == ()


class HeldDrive(Drive):
    """A third-party drive implementing only ``equation``: the axis held still (driven, zero acceleration)."""

    kind = "test-held"
    always_driven = True

    def equation(self, t, q, qd, u):
        return AxisEquation(driven=True, acceleration=0.0, held=True)


class CrossingRecord(EventSource):
    """A third-party event source implementing only ``events``: records the instant r rises through r_mark."""

    name = "r_mark"

    def __init__(self, r_mark):
        self.r_mark = r_mark

    def events(self):
        source = self

        class Crossing(StateEvent):
            kind, direction = "r_mark", +1

            def witness(self, t, x):
                return x[0] - source.r_mark

            def handle(self, t, x, context):
                return EventAction(data={"r": float(x[0])})

        return [Crossing()]


def test_a_third_party_drive_and_event_source_get_the_documented_defaults(make_config, monkeypatch):
    """A drive without ``attach``, ``events`` or a mode, and an event source without ``finish`` or modes: the plant
    builds, runs and finishes with them (free r accelerating from rest under a constant force F: r = r0 + ½(F/m)t²
    while θ and φ are held)."""
    monkeypatch.setitem(DRIVES, "prescribed", HeldDrive)
    config = make_config(axes={"r": "free", "theta": "prescribed", "phi": "prescribed"}, arm={"g": 0.0},
                         modes={"n": 0}, initial={"r": 1.0}, solver={"t_end": 0.4, "output_step": 0.1})
    plant = FlexibleArm.from_config(config)
    assert [type(d) for d in plant.axis_drives[1:]] == [HeldDrive, HeldDrive]
    plant.event_sources.append(CrossingRecord(1.05))
    assert plant.discrete_modes == {} and [e.kind for e in plant.events()] == ["r_mark"]

    class Push(Controller):
        def output(self, t, q, qd, z):
            return np.array([3.0, 0.0, 0.0])

    controller = Push()
    q0, qd0 = initial_state(config, plant)
    res = simulate(plant, controller, q0, qd0, t_end=0.4, output_step=0.1, method="DOP853", rtol=1e-11, atol=1e-13)
    mass = config.arm.m2 + config.arm.mp  # r's inertia with θ, φ held and no modes
    t_mark = math.sqrt(2 * 0.05 * mass / 3.0)
    marks = [e for e in res.events if e["kind"] == "r_mark"]
    assert len(marks) == 1 and marks[0]["time"] == pytest.approx(t_mark, abs=1e-9)
    np.testing.assert_allclose(res["r"], 1.0 + 0.5 * 3.0 / mass * res.t**2, rtol=1e-10)
    before = len(res.events)
    # the validity record closes what every event source still has on: this one's default finish records nothing
    plant.finish(res, config, controller, ClosedLoop(plant, controller), evaluated_events=True)
    assert len(res.events) == before and "validity" in res.metadata


def test_a_force_element_without_energy_series_gets_its_energies_per_sample_on_the_compiled_path(plants, rng):
    """CompiledLoop.energy_columns: the elastic stop and the user's spring (the default energy_series, energy()
    per sample) and the damping (its own zeros) against FlexibleArm.energies sample by sample, and the spring's
    closed form ½ k (r − r0)²."""
    pytest.importorskip("numba")
    from flexarm import compiled

    config = load_scenario("base-physical", ["modes.n=2", "arm.damping_ratio=[0.3, 0.05]"])
    plant = FlexibleArm.from_config(config)
    plant.event_sources.clear()  # the contact records: events, not forces
    loop = compiled.CompiledLoop(plant, build_controller(config, plant), purpose="rhs")
    spring = RadialSpring(plant.dof)
    assert "energy_series" not in vars(RadialSpring)
    plant.force_elements.append(spring)
    r_min, r_max = config.stroke()
    d = plant.dof
    r = np.array([0.5 * (r_min + r_max), r_max + 0.01, r_min - 0.004, r_max + 0.002, 1.0])
    X = np.column_stack([r, rng.uniform(-0.4, 0.4, (5, 2)), rng.normal(0, 2e-3, (5, d - 3)),
                         rng.normal(0, 0.3, (5, d)), rng.normal(0, 1e-3, (5, loop.n_states - 2 * d))])
    _, E, _ = loop.derived(np.zeros(len(X)), X)
    columns = loop.energy_columns(E, X)
    per_sample = [plant.energies(x[:d], x[d : 2 * d]) for x in X]
    for key in ("end_stop", "spring", "structural_damping", "total"):
        want = np.array([e[key] for e in per_sample])
        np.testing.assert_allclose(columns[key], want, rtol=1e-10, atol=1e-12, err_msg=key)
    np.testing.assert_allclose(columns["spring"], 0.5 * spring.k * (r - spring.r0) ** 2, rtol=1e-14)
    assert np.count_nonzero(columns["end_stop"]) == 3  # the three samples in a stop
    assert np.all(columns["structural_damping"] == 0.0)


def test_a_sensor_without_a_jacobian_is_linearized_by_central_differences():
    """``Sensor.jacobian`` is None by default: the linearization differentiates ``measure`` (here y = r², ∂y/∂r = 2r,
    and y = r ṙ for the rate part)."""

    class RSquared(Sensor):
        channels, units = ("r2", "r_rdot"), ("m^2", "m^2/s")

        def measure(self, t, q, qd, qdd=None):
            return np.array([q[0] ** 2, q[0] * qd[0]])

    sensor = RSquared()
    q, qd = np.array([1.3, 0.2, 0.1]), np.array([0.4, 0.0, 0.0])
    Jq, Jqd = sensor_jacobian(sensor, 0.0, q, qd)
    np.testing.assert_allclose(Jq, [[2.6, 0, 0], [0.4, 0, 0]], atol=1e-8)
    np.testing.assert_allclose(Jqd, [[0, 0, 0], [1.3, 0, 0]], atol=1e-8)


def test_the_record_accelerometer_on_case_1_follows_the_tip_sample_by_sample(plants, rng):
    """Case 1's tip is not linear in q (r times beam 1's end slope): the accelerometer's record measurement takes
    the tip positions row by row there (it used case 1's tip_deflection_matrix() at r = 0, centimetres off)."""
    for name in ("case2", "case1"):
        plant = plants[name]
        acc = TipAccelerometer(plant)
        Q = np.column_stack([rng.uniform(0.8, 1.5, 4), rng.uniform(-0.3, 0.3, (4, 2)),
                             rng.normal(0, 1e-2, (4, plant.dof - 3))])
        np.testing.assert_allclose(acc._tips(Q), [plant.tip_position(q) for q in Q], rtol=1e-13, atol=1e-15)


# --------------------------------------------------------------------------- no probes where the interfaces are used

class SignWatcher(Controller):
    """A third-party controller with a mode of its own: ``side`` switches from "positive" to "negative" when the
    oscillator's x falls through 0 (its event); u = 0."""

    def __init__(self):
        self.discrete_modes = {"side": "positive"}

    def output(self, t, q, qd, z):
        return np.zeros(1)

    def events(self):
        class Falls(StateEvent):
            kind, direction = "x_falls", -1

            def witness(self, t, x):
                return x[0]

            def handle(self, t, x, context):
                context.controller.discrete_modes["side"] = "negative"
                return EventAction(restart=True)

        return [Falls()]


def test_a_controller_keeps_modes_of_its_own_and_the_run_records_them():
    """``Controller.discrete_modes`` (empty by default) is recorded beside the plant's at t = 0 and after each event:
    x = 0.01 cos(ωt) first falls through 0 at t = π/(2ω)."""
    assert ZeroInput(1).discrete_modes == {}
    plant = Oscillator()
    res = simulate(plant, SignWatcher(), [0.01], [0.0], t_end=0.5, output_step=0.05, method="DOP853", rtol=1e-10,
                   atol=1e-13)
    omega = math.sqrt(plant.k / plant.m)
    assert res.ok and [e["kind"] for e in res.events] == ["x_falls"]
    modes = res.metadata["modes"]
    assert [m["controller"]["side"] for m in modes] == ["positive", "negative"] and "plant" not in modes[0]
    assert modes[0]["time"] == 0.0 and modes[1]["time"] == pytest.approx(math.pi / (2 * omega), abs=1e-8)
    free = simulate(plant, ZeroInput(1), [0.01], [0.0], t_end=0.1, output_step=0.05)
    assert "modes" not in free.metadata  # nothing switches: no record


def test_a_controller_without_its_own_jacobians_is_linearized_by_central_differences():
    """``Controller.linear_jacobians`` defaults to central differences of u and ż (here u = −a x³ − b ẋ + z,
    ż = x²: ∂u/∂x = −3a x², ∂u/∂ẋ = −b, ∂u/∂z = 1, ∂ż/∂x = 2x), for any number of inputs, and no reference input."""

    class Cubic(Controller):
        state_names, state_units = ("z",), ("N",)
        a, b = 40.0, 3.0

        def output(self, t, q, qd, z):
            return np.array([-self.a * q[0] ** 3 - self.b * qd[0] + z[0]])

        def state_derivative(self, t, q, qd, z):
            return np.array([q[0] ** 2])

    jac = Cubic().linear_jacobians(0.0, np.array([0.3]), np.array([0.1]), np.array([0.2]))
    assert not jac.exact and jac.Kr.shape == (1, 0) and jac.Zr.shape == (1, 0)
    np.testing.assert_allclose(jac.Kx, [[-3 * 40.0 * 0.09, -3.0]], rtol=1e-8)
    np.testing.assert_allclose(jac.Kz, [[1.0]], rtol=1e-8)
    np.testing.assert_allclose(jac.Zx, [[0.6, 0.0]], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(jac.Zz, [[0.0]], atol=1e-10)


def test_the_servos_exact_jacobians_are_its_derivatives(plants, rng):
    """The report's servo and its LinearController form override ``linear_jacobians`` with the exact ones (what
    ``flexarm.linear.linearize.controller_jacobians`` returns): they agree with central differences of their own
    u and ż at a random point (the servo is linear: to the differences' rounding, ~1e-9 of the gains)."""
    from flexarm.linear.linearize import ControllerJacobians, controller_jacobians

    plant = plants["case2"]
    servo = build_controller(load_scenario("base"), plant)
    q, qd, z = rng.normal(0, 0.1, plant.dof) + np.r_[1.0, np.zeros(plant.dof - 1)], rng.normal(0, 0.1, plant.dof), \
        rng.normal(0, 0.01, 3)
    for controller in (servo, servo.to_linear()):
        exact = controller_jacobians(controller, 0.5, q, qd, z)
        assert isinstance(exact, ControllerJacobians) and exact.exact
        numeric = Controller.linear_jacobians(controller, 0.5, q, qd, z)
        for part in ("Kx", "Kz", "Zx", "Zz"):
            a, b = getattr(exact, part), getattr(numeric, part)
            np.testing.assert_allclose(a, b, atol=1e-7 * max(1.0, np.abs(a).max()), err_msg=part)
        np.testing.assert_allclose(exact.Kr, np.diag(np.where(servo.uses_reference, servo.kp, 0.0)))


def test_a_servo_subclass_that_computes_u_otherwise_is_linearized_as_what_it_computes(plants, rng):
    """A subclass of the servo (or of a LinearController) whose ``output`` differs is not known to be linear in
    the servo's gains (``linear_form`` is None): its Jacobians are the central differences of its own u (here
    twice the servo's: ∂u/∂x doubles), not the base class's exact ones."""
    from flexarm.controllers import IntegralStateFeedback, LinearController

    class Doubled(IntegralStateFeedback):
        def output(self, t, q, qd, z):
            return 2.0 * super().output(t, q, qd, z)

    class DoubledBlock(LinearController):
        def output(self, t, q, qd, z):
            return 2.0 * super().output(t, q, qd, z)

    plant = plants["case2"]
    config = load_scenario("base")
    servo = build_controller(config, plant)
    block = servo.to_linear()
    doubled = Doubled.from_config(config)
    doubled_block = copy.copy(block)
    doubled_block.__class__ = DoubledBlock
    q, qd, z = np.r_[1.0, np.zeros(plant.dof - 1)], np.zeros(plant.dof), rng.normal(0, 0.01, 3)
    exact = servo.linear_jacobians(0.0, q, qd, z)
    for controller in (doubled, doubled_block):
        jac = controller.linear_jacobians(0.0, q, qd, z)
        assert not jac.exact and jac.Kr.shape == (3, 0)
        np.testing.assert_allclose(jac.Kx, 2.0 * exact.Kx, atol=1e-7 * np.abs(exact.Kx).max())
        np.testing.assert_allclose(jac.Zx, exact.Zx, atol=1e-9)


#: The probes of an interface member's name the scan below allows: each is of an object that is no plug-in, or a
#: name the scan cannot tell (path relative to src/flexarm -> the calls' source, and why).  Probes of third-party objects (SciPy's solver's optional
#: ``njev``/``nlu``/``h_abs``, ``os.O_NOFOLLOW``, a module's ``__file__``) pass anyway: no interface declares them.
PROBES_OF_OTHER_OBJECTS = {
    # a ModalAnalysis (a result dataclass whose shape_axis always exists; the default is dead code to remove there)
    "reporting/analysis_figures.py": {"getattr(modal, 'shape_axis', ('ξ', 'ξ = y / r [–]'))"},
    # an argparse namespace's option (the action's own dest)
    "commands/__init__.py": {"getattr(namespace, self.dest, None)"},
    # the math module's function an equation names
    "compiled/_intrinsics.py": {"getattr(math, node.func.attr, None)"},
    # a configuration's dotted key (parameters' dataclasses, no plug-ins)
    "optimize/tune.py": {"getattr(obj, part, None)"},
}


def _interface_members() -> set:
    """Every member an interface declares, and every attribute a shipped plug-in class has or sets on ``self``
    (probing for one only some classes have, ``hasattr(reference, "values")`` of the step, is a type switch)."""
    import ast
    import inspect
    import textwrap
    import typing

    members = set()
    for protocol in (Plant, ArmPlant, StructuralModel):
        members |= set(typing._get_protocol_attrs(protocol))  # type: ignore[attr-defined]
    for base in (Drive, ForceElement, EventSource, Sensor, Controller):
        members |= {n for n in dir(base) if not n.startswith("_")} | set(vars(base).get("__annotations__", {}))
    for cls in _plug_in_class_objects():
        members |= {n for n in dir(cls) if not n.startswith("_")}
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
        except (OSError, TypeError):  # (a class made at run time has no source)
            continue
        members |= {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute) and isinstance(n.ctx, ast.Store)
                    and isinstance(n.value, ast.Name) and n.value.id == "self" and not n.attr.startswith("_")}
    return members


def _probed_names(call, parents) -> list | None:
    """The names ``hasattr(x, name)`` / ``getattr(x, name, default)`` may ask for: the constant's, or a loop
    variable's, the constants of the tuple or list its ``for`` (or comprehension) runs over; None when unknown."""
    import ast

    arg = call.args[1]
    if isinstance(arg, ast.Constant):
        return [arg.value]
    if not isinstance(arg, ast.Name):
        return None
    node = parents.get(call)
    while node is not None:
        loops = [node] if isinstance(node, ast.For) else getattr(node, "generators", [])
        for loop in loops:
            if isinstance(loop.target, ast.Name) and loop.target.id == arg.id:
                if isinstance(loop.iter, (ast.Tuple, ast.List, ast.Set)):
                    return [e.value for e in loop.iter.elts if isinstance(e, ast.Constant)]
                return None
        node = parents.get(node)
    return None


def _package_modules():
    """(path relative to src/flexarm, parsed AST) of every module of the package (the generated equations too):
    the trees parsed once per test process for these scans and those of tests/test_layers.py
    (tests/source_trees.py; the files share a worker, tests/conftest.py's SHARED_WORK)."""
    from pathlib import Path

    import flexarm

    root = Path(flexarm.__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        yield path.relative_to(root).as_posix(), tree(path)


def _package_calls():
    """(path relative to src/flexarm, its call nodes in ``ast.walk``'s order) of every module of the package: one
    shared walk per module (tests/source_trees.py's ``nodes_by_type``)."""
    import ast
    from pathlib import Path

    import flexarm

    root = Path(flexarm.__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        yield path.relative_to(root).as_posix(), nodes_by_type(path).get(ast.Call, ())


def test_the_interfaces_users_call_their_members_instead_of_probing_for_them():
    """``hasattr(x, "member")`` or ``getattr(x, "member", default)`` of a member some interface declares or some
    shipped plug-in has is a probe (the interface says whether x has it), the member's name a constant or a loop's
    (``for name in ("model", ...): getattr(plant, name, None)``); a probe of a name the scan cannot tell is one too.
    No module of flexarm has one, but the few of other objects listed."""
    import ast

    members = _interface_members()
    assert {"tip_deflection", "energy_series", "attach", "events", "checks_telescoping_geometry", "discrete_modes",
            "linear_jacobians", "drive_kinds", "shared_parts", "values", "eom", "options"} <= members
    probes = []
    for path, tree in _package_modules():
        parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
        for node in ast.walk(tree):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and len(node.args) >= 2
                    and (node.func.id == "hasattr" or (node.func.id == "getattr" and len(node.args) == 3))):
                continue
            names = _probed_names(node, parents)
            if ((names is None or any(n in members for n in names))
                    and ast.unparse(node) not in PROBES_OF_OTHER_OBJECTS.get(path, ())):
                probes.append(f"{path}:{node.lineno}: {ast.unparse(node)}")
    assert not probes, "\n".join(probes)


def test_the_probe_scan_sees_the_forms_it_looks_for():
    """The scan above on the two probes it once missed (a step's ``values``, a member name from a loop) and on
    what is no probe (a module's constant; a name of no interface)."""
    import ast

    members = _interface_members()

    def probes(source):
        tree = ast.parse(source)
        parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
        calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
                 and n.func.id in ("hasattr", "getattr")]
        return [names is None or any(n in members for n in names)
                for names in (_probed_names(c, parents) for c in calls)]

    assert probes("x = ref.values.tolist() if hasattr(ref, 'values') else ref.describe()") == [True]
    assert probes("for name in ('model', 'modes', 'eom'):\n    v = getattr(plant, name, None)") == [True]
    assert probes("v = getattr(plant, some_name(), None)") == [True]
    assert probes("s = {getattr(errno, n) for n in ('ENOSPC', 'EDQUOT') if hasattr(errno, n)}") == [False, False]


def _plug_in_class_objects() -> set:
    """Every plug-in interface (the plant and structural-model protocols, the drive, force-element, event-source,
    sensor, controller and reference bases, the input shapers) and every shipped class of one."""
    import importlib

    import flexarm.plants  # noqa: F401  (imports every shipped plant, model, drive, element, sensor, controller)
    from flexarm.references.base import ReferenceSignal
    from flexarm.references.shaping import Shaper

    for name in ("controllers", "sensors", "drives", "elements", "references", "models", "design"):
        importlib.import_module(f"flexarm.{name}")

    def below(cls):
        for sub in cls.__subclasses__():
            yield sub
            yield from below(sub)

    classes = {Plant, ArmPlant, StructuralModel, FlexibleArm, TwoMassSystem, Case2Model, BothBeamsFlexible}
    for base in (Drive, ForceElement, EventSource, Sensor, Controller, ReferenceSignal, Shaper):
        classes |= {base, *below(base)}
    return {c for c in classes if c.__module__.startswith("flexarm.")}


def _plug_in_classes() -> dict:
    """Class name -> the module (path relative to src/flexarm) defining it, of :func:`_plug_in_class_objects`."""
    return {c.__name__: c.__module__.removeprefix("flexarm.").replace(".", "/") for c in _plug_in_class_objects()}


def test_no_module_dispatches_on_a_plug_ins_type():
    """``isinstance(x, C)`` / ``issubclass`` of a plug-in class C outside the module that defines C is dispatch on a
    plug-in's type (what the interface's methods are for: ``Controller.linear_jacobians``, ``Sensor.jacobian``,
    ``Controller.linear_form``); no module of flexarm has one."""
    import ast

    classes = _plug_in_classes()
    assert {"LinearController", "IntegralStateFeedback", "CoordinateSensor", "FlexibleArm", "ElasticEndStops",
            "StepReference"} <= set(classes)
    found = []
    for path, calls in _package_calls():
        module = path.removesuffix(".py").removesuffix("/__init__")
        for node in calls:
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id in ("isinstance", "issubclass") and len(node.args) == 2):
                continue
            named = [n.id if isinstance(n, ast.Name) else n.attr for n in ast.walk(node.args[1])
                     if isinstance(n, (ast.Name, ast.Attribute))]
            if any(n in classes and classes[n] != module for n in named):
                found.append(f"{path}:{node.lineno}: {ast.unparse(node)}")
    assert not found, "\n".join(found)


#: Members a plant's user reads that neither :class:`Plant` nor :class:`ArmPlant` declares (module, relative to
#: src/flexarm -> the names), each a member of the shipped plants read by code that holds one of them.  A read of
#: another name, or in another module, fails the scan below: declare the member in the protocol (with its default
#: for a plant without it) or read what the protocol declares.
UNDECLARED_PLANT_READS = {
    # the compiled kernel: the constants, equations, drive settings and energy terms of the plants whose equations
    # it compiles (kernel_equations is not None: the arm and the two masses; a third-party plant runs in Python).
    # (It reads the partition and force weights, ArmPlant's members, of the two masses too, which have them.)
    "compiled/loop.py": {"axis_equations", "combine_energies", "drives", "eom", "p"},
    "compiled/packing.py": {"eom"},
    # the arm's own members, read by the drives and end stops the arm attaches to itself (Drive.attach)
    "drives/friction_events.py": {"_partition", "axis_equations"},
    "drives/leadscrew_friction.py": {"axis_equations", "axis_response", "last_inputs", "reactions"},
    "elements/contact.py": {"_partition", "axis_equations", "axis_response"},
    # the models built of the shipped plants' generated equations (FMU, planning; the two masses' by kind)
    "export/fmu/model.py": {"eom", "motions"},
    "trajectory/model.py": {"c", "eom", "k", "m1", "m2", "p"},
    # the report's two-mass figures, of TwoMassSystem
    "reporting/two_mass.py": {"natural_frequency", "omega_n1", "omega_n2", "state_matrix"},
}


def _undeclared_plant_reads(tree, declared: set) -> list:
    """``(line, name)`` of every ``plant.name`` / ``<x>.plant.name`` read in ``tree`` whose ``name`` is not in
    ``declared``: what code holding a plant asks of it.  (By the receiver's name: a plant held under another name
    is not seen, nor is which of Plant's and ArmPlant's members generic code reads without checking
    ``checks_telescoping_geometry``.)"""
    import ast

    return [(n.lineno, n.attr) for n in ast.walk(tree)
            if isinstance(n, ast.Attribute) and isinstance(n.ctx, ast.Load) and n.attr not in declared
            and ((isinstance(n.value, ast.Name) and n.value.id == "plant")
                 or (isinstance(n.value, ast.Attribute) and n.value.attr == "plant"))]


def test_code_holding_a_plant_reads_what_the_protocol_declares():
    """A stepped arm read ``plant.axis_drives``, which the Plant protocol did not declare (the two masses had it as
    a class attribute, a third-party plant not at all): every member read of a plant is one the protocol
    declares, but the shipped plants' own members listed (UNDECLARED_PLANT_READS, with why)."""
    import ast
    import typing

    declared = set(typing._get_protocol_attrs(Plant)) | set(typing._get_protocol_attrs(ArmPlant))  # type: ignore[attr-defined]
    assert {"axis_drives", "force_elements", "event_sources", "shared_parts", "tip_deflection"} <= declared
    found, read = [], {}
    for path, tree in _package_modules():
        allowed = UNDECLARED_PLANT_READS.get(path, set())
        reads = _undeclared_plant_reads(tree, declared)
        read[path] = {name for _, name in reads}
        found += [f"{path}:{line}: plant.{name}" for line, name in reads if name not in allowed]
    assert not found, "\n".join(found)
    stale = {path: names - read.get(path, set()) for path, names in UNDECLARED_PLANT_READS.items()}
    assert not any(stale.values()), f"listed but no longer read (remove them from the list): {stale}"
    # the scan sees the read it once missed, and what is no read of a plant
    tree = ast.parse("out = [*plant.axis_drives, *self.plant.gears, *plant.force_elements]\nx = planet.gears")
    assert _undeclared_plant_reads(tree, declared) == [(1, "gears")]
    assert _undeclared_plant_reads(tree, declared - {"axis_drives"}) == [(1, "axis_drives"), (1, "gears")]
