"""What a plant is to the rest of flexarm: the :class:`Plant` protocol.

A plant is the mechanical system a controller acts on, as a set of second-order equations M(q) q̈ = f(q, q̇, u, t)
with its coordinates' names and units. The simulator, the compiled kernel's checks, the controllers' design and the
validity and tip records ask a plant only what this protocol names (the way SciPy's ``solve_ivp`` knows only
``OdeSolver.step``, or Drake's simulator only a ``System``), and the runner composes a run through it
(:meth:`Plant.initial_state`, :meth:`Plant.controller_type`, :meth:`Plant.finish`). A plant whose
``checks_telescoping_geometry`` is True is a telescoping arm and also has the members of :class:`ArmPlant` (its arm
parameters, structural model, tip and the condition of its free mass block), which the geometry events, the validity
record and the tip columns use; nobody probes a plant for a member (``hasattr``), they read the capability the
protocol declares. The shipped plants are :class:`flexarm.plant.FlexibleArm` (the arm; its structural model, case 2
or case 1, is :mod:`flexarm.models`) and :class:`flexarm.models.two_mass.TwoMassSystem` (the report's Figure 19);
:mod:`flexarm.plants` maps ``config.plant`` to the class.

Units are SI throughout: coordinates in m or rad, rates in m/s or rad/s, inputs in N or N·m, energies in J.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar, Protocol, Sequence, runtime_checkable

import numpy as np

if TYPE_CHECKING:  # the types of the arguments only; nothing is imported at run time
    from .modes import ClampedFreeModes
    from .parameters import ArmParameters, RunConfig
    from .results import SimulationResult

__all__ = ["ArmPlant", "Plant"]


@runtime_checkable
class Plant(Protocol):
    """A mechanical system M(q) q̈ = f(q, q̇, u, t) that flexarm can simulate, linearize and control.

    Attributes
    ----------
    kind : str
        Its ``config.plant`` name (``"arm"``, ``"two-mass"``).
    dof : int
        Number of generalized coordinates q.
    n : int
        Assumed modes per bending direction (0 for a plant without a beam).
    coordinate_labels : sequence of str
        Result column names of q (the report's r, theta, phi, q11, …; x1, x2).
    coordinate_units, rate_units : sequence of str
        Units of q and q̇.
    input_names, input_units : sequence of str
        Names and units of the inputs u.
    checks_telescoping_geometry : bool
        Whether q[0] is the telescoping length r that must stay in (0, L2] (the arm): the plant is then an
        :class:`ArmPlant`, and the simulator's geometry events, the validity record, the deflection checks and
        the tip columns apply (only then).
    axis_drives : sequence of flexarm.drives.Drive
        The drive of each rigid axis, in the axes' order (r, θ, φ of the arm): the object that gives the axis'
        equation (:meth:`flexarm.drives.Drive.equation`), its events and its discrete mode, whose state a stepped
        arm saves and restores with the force elements' and event sources'; empty, ``()``, for a plant without
        driven axes (the two masses; a third-party plant whose ``state_derivative`` holds its own constraints).
    force_elements : list of flexarm.elements.base.ForceElement
        Extra generalized forces (empty for a plant without any).
    event_sources : list of flexarm.elements.base.EventSource
        Objects whose state events join the plant's (empty for a plant without any).
    discrete_modes : dict
        Mode name -> current mode of the plant's switching parts (empty for a plant without any).
    follows_reference : bool
        Whether its controller follows the configuration's ``[reference]`` (and ``[shaper]``): the arm's do;
        the two-mass servo follows its own step.
    generated_equations : bool
        Whether its equations are the generated ones of :mod:`flexarm.generated` (derived on first use for a
        mode count that is not shipped).
    kernel_equations : module or None
        The equations, in the generated modules' form, that the compiled kernel compiles for it; None (the
        default, a third-party plant's) when the kernel cannot compile them: the plant then runs in Python.
    """

    kind: ClassVar[str]
    dof: int
    n: int
    coordinate_labels: Sequence[str]
    coordinate_units: Sequence[str]
    rate_units: Sequence[str]
    input_names: Sequence[str]
    input_units: Sequence[str]
    checks_telescoping_geometry: bool
    axis_drives: Sequence[Any]  # (of flexarm.drives.Drive: the drives stand above this protocol's layer)
    force_elements: list
    event_sources: list
    follows_reference: ClassVar[bool]
    generated_equations: ClassVar[bool]

    @property
    def kernel_equations(self) -> Any:
        """The equations the compiled kernel compiles for it, or None.

        See the attributes above; read-only: the arm's is a property, a class attribute does too.
        """
        ...

    @classmethod
    def from_config(cls, config: RunConfig) -> Plant:
        """Build the plant of a validated configuration.

        Parameters
        ----------
        config : flexarm.parameters.RunConfig
            A validated configuration.

        Returns
        -------
        Plant
            The plant ``config.plant`` names, with the configuration's parameters.
        """
        ...

    @property
    def discrete_modes(self) -> dict:
        """Mode name -> current mode (e.g. ``{"r_drive": "stuck"}``); empty when nothing in the plant switches."""
        ...

    def held_stops(self, qd: np.ndarray, u: np.ndarray) -> tuple:
        """The coordinates stopped (rate to zero) where the input jumps to ``u``, held over an interval.

        A moving axis whose screw locks; empty for a plant whose drives never lock.

        Parameters
        ----------
        qd : ndarray
            The rates at the jump.
        u : ndarray
            The held inputs.

        Returns
        -------
        tuple of int
            Indices into q.
        """
        ...

    def events(self) -> list:
        """The plant's state events (:mod:`flexarm.events`): its drives', force elements' and event sources'.

        Returns
        -------
        list of flexarm.events.StateEvent
            Empty for a plant without state events (the two masses).
        """
        ...

    def shared_parts(self) -> tuple:
        """The objects a copy of the plant's discrete state shares rather than copies.

        A stepped arm (:class:`flexarm.stepping.SimulatedArm`) saves and restores the state of the plant's drives,
        force elements and event sources by deep-copying their attributes; the parts of the plant those refer to
        that are no state (its parameters, structural model, shape functions, equations' module, options) must stay
        the plant's own objects, not copies.  The default, for a plant with no such parts, is ``()``: a plant whose
        drives and elements refer to none of its parts returns it (the two masses give their equations' module).

        Returns
        -------
        tuple
            The shared objects (their identities are what counts; a copy keeps references to them).
        """
        ...

    def goal(self, config: RunConfig) -> tuple:
        """The goal of a plant that follows no reference (``follows_reference`` False).

        The final values of the coordinates its own controller moves to, in their units (m or rad), the step an
        open-loop run names as its goal (the metrics' final errors); the two masses: (``two_mass.reference_x1``,).

        Parameters
        ----------
        config : flexarm.parameters.RunConfig
            A validated configuration.

        Returns
        -------
        tuple of float
            One value per coordinate from the first; ``()`` (the default) for a plant that follows the
            configuration's ``[reference]`` (its goal is the reference's: never asked) or has no goal of its own
            (an open-loop run of it then measures no error).
        """
        ...

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Generalized mass matrix M(q).

        Parameters
        ----------
        q : ndarray, shape (dof,)
            Generalized coordinates (m or rad).

        Returns
        -------
        ndarray, shape (dof, dof)
            M(q), symmetric (kg for translations, kg·m² for rotations, kg·m for their couplings).
        """
        ...

    def forces(self, q: np.ndarray, qd: np.ndarray, u: Any = None) -> np.ndarray:
        """Generalized forces f(q, q̇, u): every one but the inertial M q̈.

        Parameters
        ----------
        q : ndarray, shape (dof,)
            Generalized coordinates (m or rad).
        qd : ndarray, shape (dof,)
            Their rates (m/s or rad/s).
        u : array_like, optional
            Inputs (``input_names``, in ``input_units``: N or N·m); none: no input.

        Returns
        -------
        ndarray, shape (dof,)
            The forces f, N for translations and N·m for rotations.
        """
        ...

    def state_derivative(self, t: float, q: np.ndarray, qd: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state derivative with the plant's drives and constraints.

        Parameters
        ----------
        t : float
            Time, s.
        q : ndarray, shape (dof,)
            Generalized coordinates (m or rad).
        qd : ndarray, shape (dof,)
            Their rates (m/s or rad/s).
        u : ndarray
            Inputs (``input_names``, in ``input_units``: N or N·m).

        Returns
        -------
        q_rate : ndarray, shape (dof,)
            The rates dq/dt (m/s or rad/s; 0 where a drive holds an axis).
        qdd : ndarray, shape (dof,)
            The accelerations q̈ (m/s² or rad/s²).
        """
        ...

    def energies(self, q: np.ndarray, qd: np.ndarray) -> dict:
        """The plant's energies at a state.

        Parameters
        ----------
        q : ndarray, shape (dof,)
            Generalized coordinates (m or rad).
        qd : ndarray, shape (dof,)
            Their rates (m/s or rad/s).

        Returns
        -------
        dict
            ``kinetic``, ``gravity``, ``strain`` and ``total``, and any further parts the model has, J.
        """
        ...

    def initial_state(self, config: RunConfig) -> tuple[np.ndarray, np.ndarray]:
        """The initial state of a run of a configuration.

        Parameters
        ----------
        config : flexarm.parameters.RunConfig
            A validated configuration.

        Returns
        -------
        q0 : ndarray, shape (dof,)
            Initial coordinates (m or rad).
        qd0 : ndarray, shape (dof,)
            Initial rates (m/s or rad/s).
        """
        ...

    def controller_type(self, config: RunConfig) -> str:
        """The controller plug-in a run of a configuration on this plant uses.

        Parameters
        ----------
        config : flexarm.parameters.RunConfig
            A validated configuration.

        Returns
        -------
        str
            A name registered in :mod:`flexarm.design.registry`.
        """
        ...

    def finish(self, result: SimulationResult, config: RunConfig, controller: Any, loop: Any,
               evaluated_events: bool | frozenset[str]) -> None:
        """Complete a run's result in place after the integration.

        The validity record, and derived columns such as the tip's.

        Parameters
        ----------
        result : flexarm.results.SimulationResult
            The run, completed in place.
        config : flexarm.parameters.RunConfig
            A validated configuration.
        controller : flexarm.controllers.Controller
            The controller that ran.
        loop : object
            The closed loop of this plant and ``controller`` that was integrated.
        evaluated_events : bool or frozenset of str
            Whether the run's path evaluated the validity events itself (True all, False none), or the kinds of
            the deflection checks it evaluated (``flexarm.validity.record.finalize``: the others are made on the
            output samples).
        """
        ...


@runtime_checkable
class ArmPlant(Plant, Protocol):
    """A telescoping arm: a :class:`Plant` whose ``checks_telescoping_geometry`` is True.

    q = (r m, θ rad, φ rad, modal coordinates m), r the protruding length of beam 2 in (0, L2].

    Attributes
    ----------
    arm : flexarm.parameters.ArmParameters
        Masses (kg), lengths (m: L1, L2, …), EI (N·m²) and g (m/s²).
    model : flexarm.models.protocol.StructuralModel
        Its structural model (case 2 or case 1; typed ``Any`` here: the models stand above this protocol's layer).
    modes : flexarm.modes.ClampedFreeModes
        Beam 2's shape functions (``model.modes``).
    coordinates : tuple of str
        The coordinates' names in the generated equations.
    drive_kinds : tuple of str
        Per rigid axis r, θ, φ: its ``axes.<axis>.drive`` name (``"leadscrew"``, ``"prescribed"``, ``"free"``, …).
    param_values : tuple of float
        The constants of its generated equations and exact Jacobians (``model.eom``, ``model.jacobians()``), in
        their ``PARAMETERS`` order (SI: kg, m, N·m², m/s², …): what the linearization evaluates them with.
    force_weights : ndarray
        The weight (0 or 1) of each row of the generated generalized forces (``eom.FORCE_TERMS``), from the
        options (e.g. the report's gravity on the beam left out).
    free_coordinates, driven_coordinates : ndarray of int
        Indices of q whose Lagrange equations are solved, and of the rigid axes whose drives give their
        accelerations, for drives whose partition is fixed (``Drive.always_driven``, or free): the blocks
        M_FF q̈_F = f_F − M_FC q̈_C of the linearization and the design.

    These, and :meth:`axis_locked`, are the arm's: the linearization (:mod:`flexarm.linear`) and the controller
    designs on it (:mod:`flexarm.design`) take an ArmPlant, not any plant.
    """

    arm: ArmParameters
    model: Any
    modes: ClampedFreeModes
    coordinates: tuple
    drive_kinds: tuple
    param_values: tuple
    force_weights: np.ndarray
    free_coordinates: np.ndarray
    driven_coordinates: np.ndarray

    def axis_locked(self, u: Any) -> np.ndarray:
        """Whether each rigid axis' screw would hold it at rest with the inputs u (F_c N, T_c_theta and T_c_phi
        N·m): bool, shape (3,) per r, θ, φ; an axis whose drive cannot lock is never locked."""
        ...

    def tip_deflection(self, q: np.ndarray) -> tuple[float, float]:
        """The payload's deflections (V along the body axis j, W along k), m, at coordinates q (m, rad)."""
        ...

    def tip_position(self, q: np.ndarray) -> np.ndarray:
        """The payload's position (x, y, z) in the inertial frame at the pivot, m, shape (3,), at q (m, rad)."""
        ...

    def free_block_condition(self, t: float, q: np.ndarray, qd: np.ndarray, u: np.ndarray) -> float:
        """The 1-norm condition number of the block of M the state derivative solves at (t s, q, q̇, u N or N·m);
        inf when it is not positive definite, NaN when M is not finite."""
        ...
