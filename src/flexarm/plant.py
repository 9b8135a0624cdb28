"""The arm as a dynamical system: M(q) q̈ = f(q, q̇, u), with the axis drives of the report.

Coordinates (SI; angles in radians), in this order::

    r [m], theta [rad], phi [rad], q1_1..q1_n [m], q2_1..q2_n [m]

and the three control inputs ``u = (F_c [N], T_c_theta [N·m], T_c_phi [N·m])`` act on r, θ and φ.

Each rigid axis has a drive (:mod:`flexarm.drives`, chosen by ``axes.<axis>.drive``) that gives the axis'
equation at each instant: driven (its acceleration given, e.g. the report's self-locking ``leadscrew``:
(m2 + mp) r̈ = F_c or D(r) θ̈ = T_c_theta while it turns, held while it is locked (``lock_threshold``);
``prescribed``: a motion profile) or free (its full Lagrange equation, coupled to all others, with the drive's force, e.g.
``free``: u itself).  Force elements (:attr:`FlexibleArm.force_elements`) add further generalized forces.

The free coordinates (always including the flexible ones) solve M_FF q̈_F = f_F − M_FC q̈_C, where C
are the driven coordinates with their accelerations already known.  The structural model (which parts bend;
:mod:`flexarm.models`) supplies the generated equations.
"""

from __future__ import annotations

import functools
from typing import Any, ClassVar, Sequence

import numpy as np

from . import kinematics
from .elements.base import summed_force
from .failures import NonFiniteModelError, SingularMassMatrixError, failure_messages

#: Rigid axes in coordinate order.
RIGID_AXES = ("r", "theta", "phi")
INPUT_NAMES = ("F_c", "T_c_theta", "T_c_phi")
INPUT_UNITS = ("N", "N*m", "N*m")
#: Smallest ratio of Cholesky pivots of the free mass-matrix block accepted as non-singular (cond <= 1e14).
SINGULAR_PIVOT_RATIO = 1e-7


@functools.cache
def _potrf():
    """LAPACK's Cholesky factorization of a float64 matrix (``scipy.linalg.lapack.dpotrf``), imported on first
    use (a run on the compiled path never needs it), once."""
    from scipy.linalg.lapack import dpotrf

    return dpotrf


def condition_number(M) -> float:
    """1-norm condition number ‖M‖₁‖M⁻¹‖₁ of a symmetric matrix (M⁻¹ from its Cholesky factor, as the compiled
    path computes it); inf if it is not positive definite."""
    if M.shape[0] == 0:
        return 1.0
    with np.errstate(all="ignore"):
        try:
            L_inv = np.linalg.inv(np.linalg.cholesky(M))
        except np.linalg.LinAlgError:
            return np.inf
        kappa = float(np.linalg.norm(M, 1) * np.linalg.norm(L_inv.T @ L_inv, 1))
    return kappa if np.isfinite(kappa) else np.inf


class FlexibleArm:
    """The report's spherical-coordinate arm with a flexible telescoping link.

    Parameters
    ----------
    arm : flexarm.parameters.ArmParameters
        Masses (kg), lengths (m), density (kg/m³), area (m²), EI (N·m²) and g (m/s²).
    modes : flexarm.parameters.ModeSettings
        Number of assumed modes per transverse direction and quadrature points.
    options : flexarm.parameters.ModelOptions
        Which of the report's extra terms are included.
    axes : flexarm.parameters.AxesSettings
        Drive of each rigid axis (see :mod:`flexarm.drives`).
    motions : dict, optional
        Prescribed motion (:mod:`flexarm.motion`) per axis name, overriding the one in ``axes``.
    model : optional
        The structural model (:mod:`flexarm.models`; default: case 2 with ``modes.n`` modes): the generated
        equations, their constant vector, the coordinate names and the tip deflection.

    Attributes
    ----------
    model : object
        The structural model (:class:`flexarm.models.Case2Model` for the report's runs).
    eom : module
        The model's generated equations (:func:`flexarm.generated.load_equations` for case 2).
    p, param_values : ndarray, tuple of float
        The constant vector of the generated code (order ``eom.PARAMETERS``), as an array and as floats.
    force_weights : ndarray
        Weight (0 or 1) of each row of ``eom.generalized_forces`` (``eom.FORCE_TERMS``), from the options.
    drives, drive_kinds, motions : tuple
        Per rigid axis r, θ, φ: its :class:`~flexarm.parameters.AxisDrive` settings, the drive name, the
        prescribed motion (or None).
    axis_drives : tuple of flexarm.drives.Drive
        The drive objects that give each axis' equation (:meth:`flexarm.drives.Drive.equation`).
    force_elements : list of flexarm.elements.base.ForceElement
        Extra generalized forces, added to f after the drives: each element's ``generalized_force(t, q, qd)`` →
        (dof,), ``jacobians(t, q, qd)`` → (∂Q/∂q, ∂Q/∂q̇), each dof × dof, the element's own linear model, which
        the linearization (:func:`flexarm.linear.linearize.plant_jacobians`) adds to the plant's (abstract: a
        missing one would leave the element out of every linear design), ``energy(q, qd)`` → J of its potential
        (0 for a dissipative one), ``energy_series(Q, Qd)``, the energies of many samples, rows of Q and Qd (by
        default ``energy`` per sample), ``events()`` (none by default) and ``name``.
    event_sources : list of flexarm.elements.base.EventSource
        Objects whose state events join the plant's (the end stops' contacts): ``events()``, ``finish(t, x,
        context)`` (records closing what is still on at the end of a run), ``discrete_modes``.
    free_coordinates, driven_coordinates : ndarray of int
        Indices of q whose Lagrange equation is solved, and of the axes whose accelerations their drives give,
        for drives whose partition is fixed (``Drive.always_driven`` or free); the analyses and the compiled
        path read these.
    coordinate_labels : list of str
        Result names of the coordinates (r, theta, phi, q11, …).
    coordinate_units, rate_units : tuple of str
        Units of q (m for r and the modal coordinates, rad for θ and φ) and of q̇ (m/s, rad/s).

    It implements the :class:`flexarm.plant_protocol.Plant` protocol (``config.plant = "arm"``).
    """

    kind: ClassVar[str] = "arm"
    #: q[0] is the telescoping length r, kept in (0, L2]: the geometry events and the validity record apply.
    checks_telescoping_geometry = True
    #: Its controllers follow ``[reference]`` (profiles, tables) and ``[shaper]``.
    follows_reference: ClassVar[bool] = True
    #: Its equations are flexarm.generated's (derived on first use for a mode count not shipped).
    generated_equations: ClassVar[bool] = True
    #: Whether the compiled kernel may compile this class's generated equations (:attr:`kernel_equations`).
    #: Not inherited: a subclass may change the equations in Python (``mass_matrix``, ``forces``; a test's
    #: plant that fails on purpose), which the kernel would not see, so a subclass is offered the kernel only
    #: if its own class body sets it True (:meth:`__init_subclass__`).
    kernel_compiles_equations: ClassVar[bool] = True
    input_names: Sequence[str] = INPUT_NAMES  # (typed as the protocol's: FlexibleArm is an ArmPlant to mypy)
    input_units: Sequence[str] = INPUT_UNITS

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.kernel_compiles_equations = bool(cls.__dict__.get("kernel_compiles_equations", False))

    def __init__(self, arm, modes, options, axes, motions=None, model=None):
        from .drives import make_drive
        from .models import Case2Model

        self.arm = arm
        self.options = options
        self.axes = axes
        self.model = model if model is not None else Case2Model(int(modes.n), modes.quadrature_points)
        self.n = self.model.n
        self.modes = self.model.modes
        self.eom = self.model.eom
        self.dof = self.eom.DOF
        self.coordinates = tuple(self.eom.COORDINATES)
        self.coordinate_labels: Sequence[str] = list(self.model.coordinate_labels)
        self.coordinate_units: Sequence[str] = ("m", "rad", "rad") + ("m",) * (self.dof - 3)
        self.rate_units: Sequence[str] = ("m/s", "rad/s", "rad/s") + ("m/s",) * (self.dof - 3)
        self.p = self.model.constant_vector(arm)
        # Python floats: the generated straight-line code runs ~3x faster on them than on numpy scalars.
        self.param_values = tuple(self.p.tolist())
        self.force_weights = self._weights()
        self.drives = tuple(getattr(axes, name) for name in RIGID_AXES)
        self.drive_kinds = tuple(d.drive for d in self.drives)
        # Prescribed motions (m or rad against s); a prescribed axis without one is held still.
        motions = motions or {}
        self.motions = tuple(motions.get(name, d.motion) for name, d in zip(RIGID_AXES, self.drives))
        self.axis_drives = tuple(make_drive(name, k, d, arm, m)
                                 for k, (name, d, m) in enumerate(zip(RIGID_AXES, self.drives, self.motions)))
        self.force_elements: list = []
        #: Event sources (:class:`flexarm.elements.base.EventSource`: state events, :mod:`flexarm.events`, beyond
        #: the drives' and force elements'), e.g. the contacts of the end stops (:mod:`flexarm.elements.contact`).
        self.event_sources: list = []
        self._partitions: dict = {}
        for drive in self.axis_drives:  # for a drive that needs the plant (a holding force, a response)
            drive.attach(self)
        fixed = tuple(d.always_driven for d in self.axis_drives)
        F, C, self._ix_ff, self._ix_fc = self._partition(fixed)
        self.free_coordinates, self.driven_coordinates = F, C

    def events(self) -> list:
        """The plant's state events (:mod:`flexarm.events`).

        Returns
        -------
        list
            The events of its drives (e.g. a friction screw's stick and slip), its force elements and its event
            sources (the end stops' contacts), in that order.
        """
        out = []
        for source in (*self.axis_drives, *self.force_elements, *self.event_sources):
            out.extend(source.events())
        return out

    def shared_parts(self) -> tuple:
        """The parts a copy of the discrete state shares (:meth:`flexarm.plant_protocol.Plant.shared_parts`).

        Returns
        -------
        tuple
            The structural model, its shape functions, the arm's parameters, the equations' module, the options
            and the axes' settings.
        """
        return (self.model, self.modes, self.arm, self.eom, self.options, self.axes)

    @property
    def discrete_modes(self) -> dict:
        """The discrete modes of the drives and stops that have them.

        Returns
        -------
        dict
            Mode name -> its current mode, e.g. ``{"r_drive": "stuck", "r_stop": "free"}``; empty when no drive or
            stop has one.
        """
        modes = {}
        for drive in self.axis_drives:
            if drive.mode is not None:
                modes[f"{drive.axis}_drive"] = drive.mode
        for source in self.event_sources:
            modes.update(source.discrete_modes)
        return modes

    @classmethod
    def from_config(cls, config) -> FlexibleArm:
        """Build the plant of a configuration, with its end stops and structural damping.

        Parameters
        ----------
        config : flexarm.parameters.RunConfig
            The run's configuration.

        Returns
        -------
        FlexibleArm
            The arm of ``config.arm``, ``config.modes``, ``config.model`` and ``config.axes`` (prescribed motions
            included), with the force elements the configuration asks for installed.
        """
        from .models import model_for

        from .elements import install

        motions = {a: config.motion_for(a) for a in RIGID_AXES if getattr(config.axes, a).prescribed}
        plant = cls(config.arm, config.modes, config.model, config.axes, motions, model=model_for(config))
        install(plant, config)  # end stops and damping, if the configuration asks for them
        return plant

    @property
    def kernel_equations(self):
        """The generated equations the compiled kernel may compile for this plant.

        Offered only by a class that says its equations are the generated ones unchanged
        (:attr:`kernel_compiles_equations`: the arm itself, not a subclass that does not say so).

        Returns
        -------
        module or None
            ``eom``, or None (the kernel then runs the equations through Python or is not used).
        """
        return self.eom if self.kernel_compiles_equations else None

    # ------------------------------------------------------------------ a run of this plant (Plant protocol)
    def initial_state(self, config) -> tuple[np.ndarray, np.ndarray]:
        """The initial state of a run.

        A prescribed axis starts where its motion is at t = 0.

        Parameters
        ----------
        config : flexarm.parameters.RunConfig
            The run's configuration.

        Returns
        -------
        q0 : ndarray, shape (dof,)
            Initial coordinates from ``config.initial`` (m, rad; modal coordinates m).
        qd0 : ndarray, shape (dof,)
            Initial rates (m/s, rad/s).
        """
        ini, n = config.initial, self.n
        q0 = np.zeros(self.dof)
        qd0 = np.zeros(self.dof)
        q0[:3] = (ini.r, ini.theta, ini.phi)
        qd0[:3] = (ini.r_dot, ini.theta_dot, ini.phi_dot)
        for values, target, offset in ((ini.q1, q0, 3), (ini.q2, q0, 3 + n), (ini.q1_dot, qd0, 3),
                                       (ini.q2_dot, qd0, 3 + n)):
            if len(values):
                target[offset : offset + n] = values
        for k, name in enumerate(RIGID_AXES):
            if getattr(config.axes, name).prescribed:
                motion = config.motion_for(name)
                q0[k] = motion.position(0.0)
                qd0[k] = motion.velocity(0.0)
        return q0, qd0

    def controller_type(self, config) -> str:
        """The controller a run of this plant uses.

        Parameters
        ----------
        config : flexarm.parameters.RunConfig
            The run's configuration.

        Returns
        -------
        str
            ``config.controller.type``: the arm runs any registered controller plug-in.
        """
        return config.controller.type

    def goal(self, config) -> tuple:
        """The arm's own goal: none, it follows ``[reference]``, whose profile holds it.

        :meth:`Plant.goal <flexarm.plant_protocol.Plant.goal>` is asked only of a plant that follows no reference.

        Parameters
        ----------
        config : flexarm.parameters.RunConfig
            A validated configuration (not read).

        Returns
        -------
        tuple
            ``()``.
        """
        return ()

    def finish(self, result, config, controller, loop, evaluated_events: bool | frozenset[str]) -> None:
        """Complete a finished run's result: the validity record and the tip columns.

        Parameters
        ----------
        result : flexarm.results.SimulationResult
            The run, completed in place (:func:`flexarm.validity.record.finalize`, then the tip columns of
            :mod:`flexarm.tip` against the reference's goal).
        config : flexarm.parameters.RunConfig
            The run's configuration.
        controller : flexarm.controllers.Controller
            The controller that ran.
        loop : object
            The closed loop that was integrated (its validity bookkeeping is read).
        evaluated_events : bool or frozenset of str
            Whether the integration evaluated the validity events (True all, False none), or the kinds of the
            deflection checks it evaluated: :func:`flexarm.validity.record.finalize` makes the others on the
            output samples.
        """
        from .validity.record import finalize
        from .tip import add_tip_columns

        finalize(result, config, self, controller, evaluated_events=evaluated_events, loop=loop)
        ref = config.reference
        add_tip_columns(result, self, goal=(ref.r, ref.theta, ref.phi))

    def _partition(self, driven: tuple):
        """(free indices, driven indices, ix_ff, ix_fc) for the rigid axes' driven flags (cached)."""
        if driven not in self._partitions:
            mask = np.zeros(self.dof, dtype=bool)
            mask[:3] = driven
            F, C = np.flatnonzero(~mask), np.flatnonzero(mask)
            self._partitions[driven] = (F, C, np.ix_(F, F), np.ix_(F, C))
        return self._partitions[driven]

    # ------------------------------------------------------------------ constants
    def _weights(self) -> np.ndarray:
        o = self.options
        w = {
            "gravity_distributed": 1.0 if o.gravity_on_beam == "distributed" else 0.0,
            "gravity_lumped": 1.0 if o.gravity_on_beam == "lumped" else 0.0,
            "elastic": 1.0,
            "axial_centripetal": 1.0 if o.axial_stiffening else 0.0,
            # The report's eq. 31 counts the gravity part of the axial force as tension when the arm is
            # raised; the physical sign is compression (the outer part hangs on the inner part).
            "axial_gravity": (1.0 if o.axial_gravity_sign == "report" else -1.0) if o.axial_stiffening else 0.0,
            "distributed_load": 1.0 if o.distributed_load else 0.0,
        }
        return np.array([w[t] for t in self.eom.FORCE_TERMS])

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """Generalized mass matrix M(q) of the arm.

        Parameters
        ----------
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).

        Returns
        -------
        ndarray, shape (dof, dof)
            M(q), symmetric positive definite where the model is valid (kg for r and the modal coordinates, kg·m
            for their couplings with the angles, kg·m² for θ and φ).
        """
        return self.eom.mass_matrix(_floats(q), self.param_values)

    def force_terms(self, q, qd) -> dict:
        """Each generalized-force contribution by name, before the model options' weights.

        Parameters
        ----------
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).
        qd : array_like, shape (dof,)
            Their rates (m/s, rad/s).

        Returns
        -------
        dict
            Term name (``eom.FORCE_TERMS``: gravity, elastic, axial, distributed load, …, and ``"inertial"``, the
            velocity terms) -> ndarray of shape (dof,), N for r and the modal coordinates, N·m for θ and φ.
        """
        q, qd = _floats(q), _floats(qd)
        F = self.eom.generalized_forces(q, qd, self.param_values)
        out = {name: F[i] for i, name in enumerate(self.eom.FORCE_TERMS)}
        out["inertial"] = self.eom.inertial_forces(q, qd, self.param_values)
        return out

    def _model_forces(self, q, qd) -> np.ndarray:
        q, qd = _floats(q), _floats(qd)
        return (self.eom.inertial_forces(q, qd, self.param_values)
                + self.force_weights @ self.eom.generalized_forces(q, qd, self.param_values))

    def forces(self, q, qd, u=None) -> np.ndarray:
        """Right-hand side f(q, q̇, u) of M q̈ = f for the full (unconstrained) equations.

        u acts on r, θ and φ as generalized forces; the drives' equations and the force elements are not included.

        Parameters
        ----------
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).
        qd : array_like, shape (dof,)
            Their rates (m/s, rad/s).
        u : array_like, shape (3,), optional
            Inputs (F_c N, T_c_theta N·m, T_c_phi N·m); none: no input.

        Returns
        -------
        ndarray, shape (dof,)
            The forces f, N for r and the modal coordinates, N·m for θ and φ.
        """
        f = self._model_forces(q, qd)
        if u is not None:
            f[:3] += u
        return f

    def rigid_inertia_theta(self, r: float) -> float:
        """Rigid moment of inertia D(r) of the arm about the pivot (the report's eq. 42).

        Parameters
        ----------
        r : float
            Telescoping length, m.

        Returns
        -------
        float
            D(r), kg·m².
        """
        return self.arm.pivot_inertia(r)

    def axis_locked(self, u) -> np.ndarray:
        """Whether each rigid axis' screw would hold it at rest with the input u.

        The report's u = 0 at lock threshold 0, ``|u| < threshold`` above it
        (:meth:`flexarm.drives.LeadscrewDrive.holds`); an axis whose drive cannot lock is never locked.

        Parameters
        ----------
        u : array_like, shape (3,)
            Inputs (F_c N, T_c_theta N·m, T_c_phi N·m) on r, θ and φ.

        Returns
        -------
        ndarray of bool, shape (3,)
            Per axis r, θ, φ.
        """
        return np.array([drive.can_lock and drive.holds(u[k]) for k, drive in enumerate(self.axis_drives)])

    def held_stops(self, qd, u) -> tuple:
        """The rigid axes stopped where the input jumps to ``u``, held over an interval.

        A moving axis whose leadscrew locks (:meth:`flexarm.drives.Drive.stops_held`): its rate drops to zero there.

        Parameters
        ----------
        qd : array_like
            The rates at the jump (m/s, rad/s, ...).
        u : array_like, shape (3,)
            The held inputs (F_c N, T_c_theta N·m, T_c_phi N·m).

        Returns
        -------
        tuple of int
            The axes' coordinate indices (0 r, 1 θ, 2 φ); empty for none.
        """
        return tuple(k for k, drive in enumerate(self.axis_drives) if drive.stops_held(float(qd[k]), float(u[k])))

    def axis_equations(self, t: float, q, qd, u) -> tuple:
        """Each rigid axis' equation at (t, q, q̇, u), from its drive.

        Keeps ``u`` as ``last_inputs`` for a drive whose equation needs the other axes' inputs.

        Parameters
        ----------
        t : float
            Time, s.
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).
        qd : array_like, shape (dof,)
            Their rates (m/s, rad/s).
        u : array_like, shape (3,)
            Inputs (F_c N, T_c_theta N·m, T_c_phi N·m) on r, θ and φ.

        Returns
        -------
        tuple of flexarm.drives.AxisEquation
            One per axis r, θ, φ: driven (its acceleration given, held or not) or free (with the drive's force
            and added inertia).
        """
        self.last_inputs = u
        return tuple(d.equation(t, q, qd, u[k]) for k, d in enumerate(self.axis_drives))

    def state_derivative(self, t: float, q, qd, u):
        """The state derivative (q̇, q̈) of the arm with its axis drives and force elements.

        Parameters
        ----------
        t : float
            Time, s.
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).
        qd : array_like, shape (dof,)
            Their rates (m/s, rad/s).
        u : array_like, shape (3,)
            Inputs (F_c N, T_c_theta N·m, T_c_phi N·m) on r, θ and φ.

        Returns
        -------
        q_rate : ndarray, shape (dof,)
            The rates dq/dt (m/s, rad/s): q̇, with 0 for an axis its screw holds.
        qdd : ndarray, shape (dof,)
            The accelerations q̈ (m/s², rad/s²).

        Raises
        ------
        SingularMassMatrixError
            If the free block of the mass matrix is not positive definite.
        NonFiniteModelError
            If M or f is not finite.
        """
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        q_rate, qdd, _, _ = self.solve(t, q, qd, self.axis_equations(t, q, qd, u))
        return q_rate, qdd

    def solve(self, t: float, q, qd, equations):
        """Solve the arm's equations with given rigid-axis equations.

        M carries the drives' added inertias and f the drive forces and the force elements, so that the reaction on
        a driven axis k is (M q̈ − f)_k.

        Parameters
        ----------
        t : float
            Time, s.
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).
        qd : array_like, shape (dof,)
            Their rates (m/s, rad/s).
        equations : sequence of flexarm.drives.AxisEquation
            One per rigid axis r, θ, φ (:meth:`axis_equations`).

        Returns
        -------
        q_rate : ndarray, shape (dof,)
            The rates dq/dt (m/s, rad/s), 0 for a held axis.
        qdd : ndarray, shape (dof,)
            The accelerations q̈ (m/s², rad/s²).
        M : ndarray, shape (dof, dof)
            The mass matrix with the drives' added inertias (kg, kg·m, kg·m²).
        f : ndarray, shape (dof,)
            The right-hand side with the drive forces and the force elements (N, N·m).

        Raises
        ------
        SingularMassMatrixError
            If the free block of the arm's mass matrix is not positive definite.
        NonFiniteModelError
            If M or f is not finite.
        """
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        q_rate = qd.copy()
        qdd = np.zeros(self.dof)
        # Checks in the simulator's documented order (flexarm.simulator): M finite, f finite, then the
        # positive-definiteness test.  The generated code runs on Python floats, whose ** raises
        # OverflowError where NumPy would give inf: both are the same non-finite model.
        try:
            M = self.mass_matrix(q)
        except OverflowError:
            M = None
        try:
            f = self._model_forces(q, qd)
        except OverflowError:
            f = None
        negative = False  # a drive adding a negative inertia (a back-driven self-locking screw)
        for k, eq in enumerate(equations):
            if eq.driven:
                qdd[k] = eq.acceleration
                if eq.held:
                    q_rate[k] = 0.0  # e.g. self-locking: the screw does not turn without input
            else:
                if f is not None:
                    f[k] += eq.force
                if eq.added_inertia and M is not None:
                    negative = negative or eq.added_inertia < 0
                    M[k, k] += eq.added_inertia
        if M is None or not np.isfinite(M).all():
            raise NonFiniteModelError(failure_messages.non_finite_mass(t, q[0]))
        if f is None:
            raise NonFiniteModelError(failure_messages.non_finite_forces(t))
        if self.force_elements:
            applied = summed_force(self.force_elements, t, q, qd, self.dof)
            f += applied
            for k, eq in enumerate(equations):
                if eq.driven and eq.mobility and not eq.held:
                    qdd[k] += eq.mobility * applied[k]
        if not np.isfinite(f).all():
            raise NonFiniteModelError(failure_messages.non_finite_forces(t))
        F, C, ix_ff, ix_fc = self._partition(tuple(eq.driven for eq in equations))
        rhs = f[F] - M[ix_fc] @ qdd[C]
        M_ff = M[ix_ff]
        if negative:  # the arm's own block decides the S flag; the drive's equation may make the sum indefinite
            arm_ff = M_ff.copy()
            for i, k in enumerate(F):
                if k < len(equations) and not equations[k].driven:
                    arm_ff[i, i] -= equations[k].added_inertia
            self._check_positive_definite(arm_ff, t, q)
            qdd[F] = np.linalg.solve(M_ff, rhs)
            return q_rate, qdd, M, f
        self._check_positive_definite(M_ff, t, q)
        qdd[F] = np.linalg.solve(M_ff, rhs)
        return q_rate, qdd, M, f

    @staticmethod
    def _check_positive_definite(M_ff, t, q) -> None:
        # Cholesky only as the positive-definiteness test (the report's S flag): it is cheap at this size, and
        # cond(M_ff) >= (max/min of its diagonal)²; beyond 1e14 a solve would be noise.  LAPACK's potrf is called
        # directly (info > 0: a leading minor not positive, where np.linalg.cholesky raises): ~1 µs instead of
        # np.linalg.cholesky's ~5 µs of argument checks and copies, ~6 % of a reference-path derivative of the
        # n = 2 arm; the factor itself is not used (the solve is np.linalg.solve's, as before).
        singular = False
        if M_ff.size:
            factor, info = _potrf()(M_ff, lower=1, clean=0)
            diag = np.abs(factor.diagonal())
            singular = info != 0 or diag.min() <= SINGULAR_PIVOT_RATIO * diag.max()
        if singular:
            kappa = condition_number(M_ff)
            raise SingularMassMatrixError(failure_messages.singular_mass(kappa, t, (("r", q[0], "m"),
                                                                                  ("theta", q[1], "rad"))), kappa)

    def free_mass_block(self, t: float, q, qd, u) -> np.ndarray:
        """The block of M that :meth:`state_derivative` solves at (t, q, q̇, u).

        The rows and columns of the free coordinates (as the drives' equations partition them), with the drives'
        positive added inertias.

        Parameters
        ----------
        t : float
            Time, s.
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).
        qd : array_like, shape (dof,)
            Their rates (m/s, rad/s).
        u : array_like, shape (3,)
            Inputs (F_c N, T_c_theta N·m, T_c_phi N·m) on r, θ and φ.

        Returns
        -------
        ndarray, shape (n_free, n_free)
            M_FF (kg, kg·m, kg·m² entries).
        """
        equations = self.axis_equations(t, q, qd, u)
        M = self.mass_matrix(q)
        for k, eq in enumerate(equations):
            # a negative added inertia (a back-driven self-locking screw) is left out: as in solve(), the
            # arm's own block decides whether the mass matrix is singular
            if not eq.driven and eq.added_inertia > 0:
                M[k, k] += eq.added_inertia
        return M[self._partition(tuple(eq.driven for eq in equations))[2]]

    def free_block_condition(self, t: float, q, qd, u) -> float:
        """The 1-norm condition number of :meth:`free_mass_block`.

        The simulator stops a run when it passes ``solver.max_condition`` (the report's singular-matrix flag).

        Parameters
        ----------
        t : float
            Time, s.
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).
        qd : array_like, shape (dof,)
            Their rates (m/s, rad/s).
        u : array_like, shape (3,)
            Inputs (F_c N, T_c_theta N·m, T_c_phi N·m) on r, θ and φ.

        Returns
        -------
        float
            ‖M_FF‖₁ ‖M_FF⁻¹‖₁ (dimensionless); inf when M_FF is not positive definite, NaN when M is not finite
            (which the simulator names as such before it asks for the condition).
        """
        try:
            M_ff = self.free_mass_block(t, q, qd, u)
        except OverflowError:
            return np.nan
        if not np.isfinite(M_ff).all():
            return np.nan
        return condition_number(M_ff)

    def reactions(self, t: float, q, qd, u) -> np.ndarray:
        """The generalized force each driven rigid axis' drive applies to produce its motion.

        E.g. the holding force of a locked screw, including what the force elements (an end stop) push on it.

        Parameters
        ----------
        t : float
            Time, s.
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).
        qd : array_like, shape (dof,)
            Their rates (m/s, rad/s).
        u : array_like, shape (3,)
            Inputs (F_c N, T_c_theta N·m, T_c_phi N·m) on r, θ and φ.

        Returns
        -------
        ndarray, shape (3,)
            (M q̈ − f)_k per axis r (N), θ and φ (N·m); NaN for a free axis.
        """
        equations = self.axis_equations(t, q, qd, u)
        _, qdd, M, f = self.solve(t, q, qd, equations)
        out = (M @ qdd - f)[: len(RIGID_AXES)]
        out[[not eq.driven for eq in equations]] = np.nan
        return out

    def axis_response(self, t: float, q, qd, u, k: int, equations=None) -> tuple[float, float]:
        """How rigid axis k would respond if set free with no drive force on it.

        The other axes move as their drives say. For a generalized force F on the axis, q̈_k = a0 + c·F: the
        holding force of the axis at rest is −a0/c; an impulse P along it changes q̇_k by c·P.

        Parameters
        ----------
        t : float
            Time, s.
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).
        qd : array_like, shape (dof,)
            Their rates (m/s, rad/s).
        u : array_like, shape (3,)
            Inputs (F_c N, T_c_theta N·m, T_c_phi N·m) on r, θ and φ.
        k : int
            The axis (0: r, 1: θ, 2: φ).
        equations : sequence of flexarm.drives.AxisEquation, optional
            The axes' equations (default :meth:`axis_equations` at this state).

        Returns
        -------
        a0 : float
            The acceleration q̈_k with no force on the axis, m/s² or rad/s².
        c : float
            (M_FF⁻¹)_kk, 1/kg or 1/(kg·m²).
        """
        from .drives import AxisEquation

        equations = list(self.axis_equations(t, q, qd, u) if equations is None else equations)
        equations[k] = AxisEquation(driven=False)
        _, qdd, M, f = self.solve(t, q, qd, equations)
        F, _, ix_ff, _ = self._partition(tuple(eq.driven for eq in equations))
        unit = (F == k).astype(float)
        c = float(np.linalg.solve(M[ix_ff], unit) @ unit)
        return float(qdd[k]), c
    # ------------------------------------------------------------------ invariants
    def energies(self, q, qd) -> dict:
        """The arm's energies at a state, J.

        ``axial`` is ½ qᵀ K_g q of the axial-force stiffening with the current tension; it is a potential only
        when the rigid motion is steady (e.g. axes locked), as used by the energy tests.

        Parameters
        ----------
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).
        qd : array_like, shape (dof,)
            Their rates (m/s, rad/s).

        Returns
        -------
        dict
            ``kinetic``, ``gravity`` (the selected gravity model), ``strain``, ``axial``, one entry per force element
            with a potential (its ``name``), and ``total``, J.
        """
        out = self.combine_energies(self.eom.energies(_floats(q), _floats(qd), self.param_values))
        for element in self.force_elements:
            e = float(element.energy(q, qd))
            out[element.name] = e
            out["total"] += e
        return out

    def combine_energies(self, terms) -> dict:
        """The energies of :meth:`energies` from the generated terms, combined as the model options select.

        Parameters
        ----------
        terms : sequence
            The generated energy terms in ``eom.ENERGY_TERMS`` order: floats, or arrays over time with the terms
            along the first axis.

        Returns
        -------
        dict
            ``kinetic``, ``gravity``, ``strain``, ``axial`` and ``total``, J (floats or arrays, as ``terms``).
        """
        e = dict(zip(self.eom.ENERGY_TERMS, terms))
        w = dict(zip(self.eom.FORCE_TERMS, self.force_weights))
        gravity = e["gravity_distributed"] if self.options.gravity_on_beam == "distributed" else e["gravity_lumped"]
        axial = w["axial_centripetal"] * e["axial_centripetal"] + w["axial_gravity"] * e["axial_gravity"]
        out = {"kinetic": e["kinetic"], "gravity": gravity, "strain": e["strain"], "axial": axial}
        out["total"] = out["kinetic"] + gravity + out["strain"] + axial
        return out

    def angular_momentum_vertical(self, q, qd) -> float:
        """Angular momentum about the vertical axis through the pivot O, ∂T/∂φ̇.

        Parameters
        ----------
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).
        qd : array_like, shape (dof,)
            Their rates (m/s, rad/s).

        Returns
        -------
        float
            The angular momentum, kg·m²/s.
        """
        return float(self.mass_matrix(q)[2] @ np.asarray(qd, dtype=float))

    def tip_deflection(self, q) -> tuple[float, float]:
        """Tip deflections of beam 2 at the payload.

        Parameters
        ----------
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).

        Returns
        -------
        V : float
            Deflection along the arm's body axis j, m (case 2: Σ Φ_i(1) q1_i).
        W : float
            Deflection along k, m (case 2: Σ Φ_i(1) q2_i).
        """
        return self.model.tip_deflection(q)

    def tip_position(self, q) -> np.ndarray:
        """Payload position in the inertial frame (:mod:`flexarm.kinematics`).

        Parameters
        ----------
        q : array_like, shape (dof,)
            Generalized coordinates (r m, θ rad, φ rad, then the modal coordinates q1·, q2· in m).

        Returns
        -------
        ndarray, shape (3,)
            (x, y, z) along I (horizontal), J (vertical up) and K, from the pivot, m.
        """
        return kinematics.body_point(q, self.arm.L1 + q[0], *self.tip_deflection(q))


def _floats(v):
    """A sequence of Python floats (the generated code is fastest on them)."""
    return v.tolist() if isinstance(v, np.ndarray) else [float(x) for x in v]
