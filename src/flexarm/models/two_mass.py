"""The two-degree-of-freedom model of the report's Figure 19: a rigid-body coordinate and one flexible mode.

The report (Section 5, Figures 19–21) explains why the flexible motion of q21, q22 dies out with a model of
the rigid-body motion x1 (with the control force F1) and one flexible coordinate x2 (its control force F2
stays zero: the servo controls the rigid motion only)::

    ẍ1 + ω_n1² (x1 − x2) = F1/m1,        ẍ2 + ω_n2² (x2 − x1) = F2/m2 = 0

i.e. two masses m1, m2 joined by a spring k (ω_n1² = k/m1, ω_n2² = k/m2); flexarm allows a viscous damper c
in parallel (default 0, as the report).  With F1 = 0 the free system has a rigid-body mode and one vibration
at Ω = √(k (1/m1 + 1/m2)).  The report's test: x2(0) ≠ 0, x1(0) = 0; the servo, designed on the rigid-body
model (both masses moving together, mass m1 + m2, as the report's servo uses the rigid arm's inertia), acts
on x1 with integral plus state feedback; x2 is not fed back.

The report gives no numbers: the defaults (:class:`flexarm.parameters.TwoMassParameters`) are flexarm's
choice, m1 = 1 kg, m2 = 0.25 kg, k = 80 N/m (Ω = 20 rad/s), servo ω = 8 rad/s, ζ = 1 (the φ servo).

:class:`TwoMassSystem` has the plant interface of :class:`flexarm.plant.FlexibleArm` that the simulator uses
(``dof``, ``n``, ``mass_matrix``, ``forces``, ``state_derivative``, ``energies``) and declares its own
coordinate names and units and that it has no telescoping geometry to check.  For the compiled kernel it offers
its equations in the generated modules' form (:mod:`flexarm.models.two_mass_equations`, ``kernel_equations``)
with what the kernel reads of a plant: the constant vector ``p``, the force rows' weights, both coordinates
free, no rigid axes with drives, no force elements or events.
"""

from __future__ import annotations

import math

import numpy as np

from . import two_mass_equations


class TwoMassSystem:
    """Two masses joined by a spring (and optional damper); coordinates x1, x2 (m), inputs F1, F2 (N).

    Parameters
    ----------
    m_rigid, m_flexible : float
        m1, m2, kg.
    stiffness : float
        k, N/m.
    damping : float
        c, N·s/m (0: undamped).
    """

    #: Result column names of the coordinates.
    coordinate_labels = ("x1", "x2")
    coordinate_units = ("m", "m")
    rate_units = ("m/s", "m/s")
    input_names = ("F1", "F2")
    input_units = ("N", "N")
    #: No telescoping beam: the simulator's 0 < r <= L2 check, the validity record and the tip columns do not
    #: apply (it is a :class:`flexarm.plant_protocol.Plant`, not an ``ArmPlant``: no tip).
    checks_telescoping_geometry = False
    dof = 2
    n = 0  # no assumed modes of a beam
    kind = "two-mass"
    #: Its servo follows its own step (``two_mass.reference_x1``), not ``[reference]``.
    follows_reference = False
    generated_equations = False
    #: Its equations in the generated modules' form, which the compiled kernel compiles
    #: (flexarm.models.two_mass_equations).
    eom = two_mass_equations
    #: Whether the kernel may compile ``eom`` for this class (as FlexibleArm's: not inherited, a subclass may
    #: change ``forces`` in Python, which the kernel would not see).
    kernel_compiles_equations = True
    #: No rigid axes with drives, force elements or event sources: the kernel's tables of them are empty
    #: (``axis_drives``: the protocol's member, :class:`flexarm.plant_protocol.Plant`, empty for a plant without
    #: driven axes).
    drives: tuple = ()
    axis_drives: tuple = ()

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.kernel_compiles_equations = bool(cls.__dict__.get("kernel_compiles_equations", False))

    def __init__(self, m_rigid: float, m_flexible: float, stiffness: float, damping: float = 0.0):
        self.m1 = float(m_rigid)
        self.m2 = float(m_flexible)
        self.k = float(stiffness)
        self.c = float(damping)
        self.coordinates = self.coordinate_labels
        self._inverse_mass = np.array([1.0 / self.m1, 1.0 / self.m2])
        #: The constant vector of ``eom`` (order ``eom.PARAMETERS``) and the weights of its force rows.
        self.p = np.array([self.m1, self.m2, self.k, self.c])
        self.force_weights = np.ones(len(self.eom.FORCE_TERMS))
        #: Both coordinates follow their equations (no driven axis).
        self.free_coordinates = np.arange(self.dof)
        self.driven_coordinates = np.zeros(0, dtype=int)
        self.force_elements: list = []
        self.event_sources: list = []

    @property
    def kernel_equations(self):
        """The equations the compiled kernel compiles for this plant (``eom``), or None for a subclass that does
        not say its equations are these (:attr:`kernel_compiles_equations`)."""
        return self.eom if self.kernel_compiles_equations else None

    @property
    def discrete_modes(self) -> dict:
        """Nothing switches: no modes, ``{}``."""
        return {}

    def held_stops(self, qd, u) -> tuple:
        """No drive locks: a jump of the input stops nothing, ``()``."""
        return ()

    def shared_parts(self) -> tuple:
        """The parts a copy of the discrete state shares (:meth:`flexarm.plant_protocol.Plant.shared_parts`): its
        equations' module (it has no drives or elements whose state is copied)."""
        return (self.eom,)

    def events(self) -> list:
        """No state events (no drives, force elements or event sources): ``[]``."""
        return []

    @classmethod
    def from_config(cls, config) -> "TwoMassSystem":
        """The two-mass model of ``config.two_mass`` (:class:`flexarm.parameters.TwoMassParameters`)."""
        p = config.two_mass
        return cls(p.m_rigid, p.m_flexible, p.stiffness, p.damping)

    @property
    def omega_n1(self) -> float:
        """ω_n1 = √(k/m1) of the report's equations, rad/s."""
        return math.sqrt(self.k / self.m1)

    @property
    def omega_n2(self) -> float:
        """ω_n2 = √(k/m2), rad/s."""
        return math.sqrt(self.k / self.m2)

    @property
    def natural_frequency(self) -> float:
        """Ω = √(k (1/m1 + 1/m2)) = √(ω_n1² + ω_n2²): the free system's vibration, rad/s."""
        return math.sqrt(self.k * (1.0 / self.m1 + 1.0 / self.m2))

    def mass_matrix(self, q) -> np.ndarray:
        """diag(m1, m2), kg."""
        return np.diag([self.m1, self.m2])

    def forces(self, q, qd, u=None) -> np.ndarray:
        """Spring, damper and input forces on (x1, x2), N."""
        stretch = q[1] - q[0]
        rate = qd[1] - qd[0]
        spring = self.k * stretch + self.c * rate
        f = np.array([spring, -spring])
        if u is not None:
            f += np.asarray(u, dtype=float)[:2]
        return f

    def state_derivative(self, t: float, q, qd, u):
        """(q̇, q̈) for inputs ``u = (F1, F2)`` (N)."""
        return np.asarray(qd, dtype=float).copy(), self.forces(q, qd, u) * self._inverse_mass

    def energies(self, q, qd) -> dict:
        """Kinetic, gravity (0: horizontal motion), strain (spring) and total energy, J."""
        kinetic = 0.5 * (self.m1 * qd[0] ** 2 + self.m2 * qd[1] ** 2)
        strain = 0.5 * self.k * (q[1] - q[0]) ** 2
        return {"kinetic": kinetic, "gravity": 0.0, "strain": strain, "axial": 0.0, "total": kinetic + strain}

    def combine_energies(self, terms) -> dict:
        """The energies of :meth:`energies` from the terms of ``eom.energies`` (``eom.ENERGY_TERMS`` order;
        floats, or arrays over time with the terms along the first axis), J."""
        e = dict(zip(self.eom.ENERGY_TERMS, terms))
        zero = 0.0 * e["kinetic"]
        return {"kinetic": e["kinetic"], "gravity": zero, "strain": e["strain"], "axial": zero,
                "total": e["kinetic"] + e["strain"]}

    def initial_state(self, config) -> tuple[np.ndarray, np.ndarray]:
        """(q0, q̇0) = ((x1, x2), (ẋ1, ẋ2)) of ``config.two_mass``, m and m/s."""
        p = config.two_mass
        return np.array([p.x1, p.x2]), np.array([p.x1_dot, p.x2_dot])

    def controller_type(self, config) -> str:
        """The report's servo on x1 (:mod:`flexarm.design.two_mass_servo`), or ``open-loop`` (no feedback: the
        efforts of ``[feedforward]`` alone, e.g. a planned move) when ``controller.type`` asks for it."""
        return "open-loop" if config.controller.type == "open-loop" else "two-mass-servo"

    def goal(self, config) -> tuple:
        """The goal of the controlled coordinate x1, m (``two_mass.reference_x1``)."""
        return (float(config.two_mass.reference_x1),)

    def finish(self, result, config, controller, loop, evaluated_events: bool | frozenset[str]) -> None:
        """Nothing to add: no telescoping geometry to record, no tip."""

    def state_matrix(self, controller=None) -> np.ndarray:
        """A of ẋ = A x for x = (x1, x2, ẋ1, ẋ2[, z]) with the servo (if given: an object with the gains ``kp``,
        ``kd``, ``ki`` of the report's servo on x1, :func:`flexarm.design.two_mass_servo.two_mass_servo`) on x1,
        reference 0."""
        m1, m2, k, c = self.m1, self.m2, self.k, self.c
        A = np.zeros((5, 5)) if controller is not None else np.zeros((4, 4))
        A[0, 2] = A[1, 3] = 1.0
        A[2, :4] = [-k / m1, k / m1, -c / m1, c / m1]
        A[3, :4] = [k / m2, -k / m2, c / m2, -c / m2]
        if controller is not None:
            kp, kd, ki = controller.kp[0], controller.kd[0], controller.ki[0]
            A[2, 0] -= kp / m1
            A[2, 2] -= kd / m1
            A[2, 4] = ki / m1
            A[4, 0] = -1.0
        return A
