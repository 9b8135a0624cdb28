"""The plant as the planner sees it: its equations of motion as one implicit CasADi residual R(q, q̇, q̈, u) = 0.

The residual is assembled exactly as :meth:`flexarm.plant.FlexibleArm.solve` assembles the simulator's
equations, from the same parts: the derivation's M(q), h(q, q̇) and generalized-force rows
(:func:`flexarm.derivation.casadi_model.arm_equations`, weighted by the plant's ``force_weights``), the
plant's constant vector ``p``, and each rigid axis' drive (:meth:`flexarm.drives.Drive.smooth_equation`):

    driven axis k (e.g. the leadscrew)   R_k = q̈_k − a_k(q, u_k)                     (a_k = u_k / inertia_k(r))
    every other coordinate i             R_i = (M q̈)_i − f_i(q, q̇) − F_i(u) − m_i q̈_i  (F, m: a free drive's force
                                                                                       and added inertia)

The implicit form keeps M unfactored (collocation solves the rows with the other constraints), so the
planner and the simulator integrate the same equations and differ only in their discretisation.  The two-mass
model of Figure 19 takes the same form with its derived Lagrangian (:func:`~flexarm.derivation.casadi_model.
two_mass_equations`), F1 actuated and F2 = 0.

What the planner cannot model is refused with a message naming the setting: structural damping
(``arm.damping_ratio``), drives without a smooth equation (prescribed motions, friction screws), case 1.
End stops never act inside the stroke, which the planner keeps r in.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError

__all__ = ["PlanningModel", "planning_model"]


@dataclass
class PlanningModel:
    """A plant's equations for the planner.

    Attributes
    ----------
    kind : {"arm", "two-mass"}
    coordinates : tuple of str
        Result names of q (r, theta, phi, q11, … or x1, x2).
    units : tuple of str
        Units of q.
    inputs : tuple of str
        Names of the plant inputs u (F_c, T_c_theta, T_c_phi or F1, F2).
    actuated : tuple of int
        Indices of the inputs the planner chooses (the others stay 0, e.g. the two-mass F2).
    controlled : tuple of int
        Indices of the coordinates whose goal is given (the rigid joints; the two-mass x1).
    driven : tuple of bool
        Per controlled coordinate: its drive gives its acceleration (locked at rest after the move).
    residual : casadi.Function
        (q, q̇, q̈, u) -> R (dof,): the equations of motion R = 0 (u: every input, actuated or not).
    inertia : casadi.Function
        q -> the inertia each controlled coordinate's input sees (its drive's, or M_kk for a free axis).
    tip : ndarray or None
        Rows mapping q to the payload's deflection (V, W), m; None for a model without one.
    dof : int
    q0, qd0 : ndarray
        The initial state of the configuration (SI).
    stroke : tuple of float or None
        (r_min, r_max) the planner keeps r in, m.
    notes : list of str
        What the planner's model leaves out and why that is exact (e.g. end stops inside the stroke).
    """

    kind: str
    coordinates: tuple
    units: tuple
    inputs: tuple
    actuated: tuple
    controlled: tuple
    driven: tuple
    residual: object
    inertia: object
    tip: np.ndarray | None
    dof: int
    q0: np.ndarray
    qd0: np.ndarray
    stroke: tuple | None = None
    notes: list = field(default_factory=list)
    rigid_bound: tuple | None = None  # per controlled coordinate: whether inertia() bounds its rest-to-rest time
    feedback_replay: bool = True  # whether a run replays the planned reference (a feedback controller on top)
    referenced: tuple = ()  # indices of the coordinates a replay's reference table gives (the arm's joints)

    def bounds_time(self, k: int) -> bool:
        """Whether controlled coordinate k's rest-to-rest time is bounded below by its input's limit and
        :attr:`inertia` (bang-bang): a driven axis (its drive gives its acceleration), or a coordinate every mass
        follows at rest (the two-mass x1: m1 + m2 move by the same distance)."""
        return bool(self.rigid_bound[k]) if self.rigid_bound is not None else bool(self.driven[k])

    @property
    def flexible(self) -> tuple:
        """Indices of the coordinates that are not controlled (the flexible ones)."""
        return tuple(i for i in range(self.dof) if i not in self.controlled)

    def equilibrium(self, q_controlled, u_guess=None) -> tuple[np.ndarray, np.ndarray]:
        """(q, u) at rest with the controlled coordinates at ``q_controlled``: the flexible coordinates and the
        actuated inputs that make R(q, 0, 0, u) = 0 (Newton's method on the exact Jacobian; a static
        deflection under gravity, zero without it)."""
        import casadi as ca

        nf, na = len(self.flexible), len(self.actuated)
        z = ca.SX.sym("z", nf + na)
        q = ca.SX.zeros(self.dof)
        for k, i in enumerate(self.controlled):
            q[i] = float(q_controlled[k])
        for k, i in enumerate(self.flexible):
            q[i] = z[k]
        u = ca.SX.zeros(len(self.inputs))
        for k, i in enumerate(self.actuated):
            u[i] = z[nf + k]
        zeros = ca.SX.zeros(self.dof)
        R = self.residual(q, zeros, zeros, u)
        solver = ca.rootfinder("rest", "newton", ca.Function("rest", [z], [R]), {"abstol": 1e-12})
        z0 = np.zeros(nf + na) if u_guess is None else np.concatenate([np.zeros(nf), u_guess])
        sol = np.asarray(solver(z0)).ravel()
        q_out = np.zeros(self.dof)
        q_out[list(self.controlled)] = np.asarray(q_controlled, dtype=float)
        q_out[list(self.flexible)] = sol[:nf]
        u_out = np.zeros(len(self.inputs))
        u_out[list(self.actuated)] = sol[nf:]
        return q_out, u_out

    def highest_frequency(self, q) -> float:
        """The fastest mode of the linearized arm at rest at ``q`` with the driven coordinates held and the free
        ones free (the free φ of the report's arm couples to the out-of-plane bending), rad/s."""
        from scipy.linalg import eig

        S = [i for i in range(self.dof) if i not in self.controlled
             or not self.driven[self.controlled.index(i)]]
        if not S:
            return 0.0
        K, M = (np.asarray(m) for m in self._linearized()(np.asarray(q, dtype=float), np.zeros(self.dof)))
        w2 = eig(K[np.ix_(S, S)], M[np.ix_(S, S)], right=False)
        return float(np.sqrt(np.abs(w2.real)).max())

    def _linearized(self):
        """casadi.Function (q, q̈) -> (∂R/∂q, ∂R/∂q̈) at q̇ = 0, u = 0: stiffness and mass matrix at rest."""
        if getattr(self, "_linear", None) is None:
            import casadi as ca

            qs = ca.SX.sym("q", self.dof)
            a = ca.SX.sym("a", self.dof)
            R = self.residual(qs, ca.SX.zeros(self.dof), a, ca.SX.zeros(len(self.inputs)))
            self._linear = ca.Function("linearized", [qs, a], [ca.jacobian(R, qs), ca.jacobian(R, a)])
        return self._linear

    def tip_compliance(self, q) -> float | None:
        """λ_max(C Φ Ω⁻² Φᵀ Cᵀ) of the linearized free vibration at rest at ``q`` with the driven coordinates held
        and the free ones free (Φ the mass-normalised elastic modes, Ω their frequencies, C the tip rows), m²/J:
        a vibration of energy E moves the tip by at most √(2 E ·) this.  A free joint (the report's φ) is a rigid
        mode of zero frequency that moves no tip (left out: the plan ends with its momentum zero).  None without
        a tip or flexible coordinates."""
        from scipy.linalg import eigh

        if self.tip is None or not self.flexible:
            return None
        S = [i for i in range(self.dof) if i not in self.controlled
             or not self.driven[self.controlled.index(i)]]
        K, M = (np.asarray(m) for m in self._linearized()(np.asarray(q, dtype=float), np.zeros(self.dof)))
        K, M = K[np.ix_(S, S)], M[np.ix_(S, S)]
        w2, modes = eigh(0.5 * (K + K.T), 0.5 * (M + M.T))
        elastic = w2 > 1e-9 * max(w2.max(), 1e-300)
        C = np.asarray(self.tip)[:, S] @ modes[:, elastic]
        return float(np.linalg.eigvalsh((C / w2[elastic]) @ C.T).max())

    def flexible_matrices(self, q) -> tuple[np.ndarray, np.ndarray]:
        """(M_FF, K_FF) of the flexible coordinates at rest at ``q``: the mass block and the stiffness
        ∂R_F/∂q_F of the linearized free vibration with the controlled coordinates held."""

        F = list(self.flexible)
        Kq, Ma = (np.asarray(m) for m in self._linearized()(np.asarray(q, dtype=float), np.zeros(self.dof)))
        return Ma[np.ix_(F, F)], Kq[np.ix_(F, F)]


def planning_model(config) -> PlanningModel:
    """The :class:`PlanningModel` of a configuration (the arm, or ``plant = "two-mass"``).

    Raises
    ------
    ParameterError
        For what the planner cannot model (the message names the setting and what to change).
    MissingExtraError
        Without CasADi (the ``plan`` extra).
    """
    from ..derivation.casadi_model import casadi_module

    from ..plants import plant_class

    casadi_module()  # the one-line message naming the extra, before any work
    kind = plant_class(config).kind
    if kind not in _BUILDERS:
        raise ParameterError(f"plant = {kind!r} cannot be planned: the planner knows {', '.join(_BUILDERS)}")
    return _BUILDERS[kind](config)


def _arm(config) -> PlanningModel:
    import casadi as ca

    from ..derivation.casadi_model import arm_equations
    from ..plant import INPUT_NAMES, RIGID_AXES, FlexibleArm

    if config.model.case != 2:
        raise ParameterError("model.case = 1 cannot be planned yet: the planner takes the derivation of case 2 "
                             "(model.case = 2, the report's model)")
    if config.arm.damped:
        raise ParameterError(f"arm.damping_ratio = {config.arm.damping_ratio!r}: the planner's model has no "
                             "structural damping yet; plan with arm.damping_ratio = 0 (a plan for the undamped "
                             "arm leaves less residual vibration on a damped one)")
    plant = FlexibleArm.from_config(config)  # a fresh plant: its drives are asked for their smooth equations
    notes = []
    # a force element or event source is left out only where it says it does nothing (clear_stroke: end stops
    # inside their stroke, where the planner keeps r); anything else is not in the planner's model
    for part in (*plant.force_elements, *plant.event_sources):
        stroke = part.clear_stroke()  # ForceElement / EventSource: None unless it names a clear stroke
        name = part.name
        if stroke is None:
            raise ParameterError(f"{name} is not in the planner's model (it acts inside the stroke): plan without "
                                 "it")
        notes.append(f"{name}: no force inside the stroke [{stroke[0]:g}, {stroke[1]:g}] m, where the planner "
                     "keeps r")
    eq = arm_equations(plant.n)
    if tuple(eq.parameters) != tuple(plant.eom.PARAMETERS) or tuple(eq.force_terms) != tuple(plant.eom.FORCE_TERMS):
        raise RuntimeError("the derivation's CasADi functions and the generated equations disagree on p or the "
                           "force terms: re-run flexarm derive")  # pragma: no cover - a stale generated module
    dof = plant.dof
    p = np.asarray(plant.p, dtype=float)
    w = np.asarray(plant.force_weights, dtype=float)
    q = ca.SX.sym("q", dof)
    qd = ca.SX.sym("qd", dof)
    a = ca.SX.sym("a", dof)
    u = ca.SX.sym("u", 3)
    M = eq.mass_matrix(q, p)
    f = eq.inertial_forces(q, qd, p) + ca.mtimes(eq.generalized_forces(q, qd, p).T, ca.DM(w))
    R = ca.mtimes(M, a) - f
    rows = [R[i] for i in range(dof)]
    inertias = []
    driven = []
    for k, drive in enumerate(plant.axis_drives):
        qlist = [q[i] for i in range(dof)]
        qdlist = [qd[i] for i in range(dof)]
        equation = drive.smooth_equation(qlist, qdlist, u[k])
        if equation is None:
            raise ParameterError(f"axes.{RIGID_AXES[k]}.drive = {drive.kind!r} cannot be planned: the planner "
                                 "needs a drive whose equation is smooth in its input ('leadscrew' or 'free')")
        if equation.driven:
            rows[k] = a[k] - equation.acceleration
            gain = ca.jacobian(equation.acceleration, u[k])  # ∂q̈_k/∂u_k = 1/inertia (the leadscrew: 1/(m2 + mp), 1/D(r))
            if ca.depends_on(gain, u[k]) or not ca.depends_on(equation.acceleration, u[k]):
                raise ParameterError(f"axes.{RIGID_AXES[k]}.drive = {drive.kind!r} cannot be planned: its "
                                     "acceleration is not proportional to its input")
            inertias.append(1.0 / gain)
            driven.append(True)
        else:
            rows[k] = rows[k] - equation.force - equation.added_inertia * a[k]
            inertias.append(M[k, k] + equation.added_inertia)
            driven.append(False)
    residual = ca.Function("residual", [q, qd, a, u], [ca.vertcat(*rows)], ["q", "qd", "q_ddot", "u"], ["R"],
                           {"cse": True})
    inertia = ca.Function("inertia", [q], [ca.vertcat(*inertias)], ["q"], ["inertia"])
    q0, qd0 = plant.initial_state(config)  # the plant says where a run starts (the Plant protocol)
    stroke = config.stroke() if (config.axes.r.stroke is not None or config.end_stops_active) else (
        _default_stroke(config))
    return PlanningModel(kind="arm", coordinates=tuple(plant.coordinate_labels), units=_arm_units(plant.dof),
                         inputs=INPUT_NAMES, actuated=(0, 1, 2), controlled=(0, 1, 2), driven=tuple(driven),
                         residual=residual, inertia=inertia, tip=np.asarray(plant.model.tip_deflection_matrix()),
                         dof=dof, q0=q0, qd0=qd0, stroke=stroke, notes=list(dict.fromkeys(notes)),
                         referenced=(0, 1, 2))


def _arm_units(dof: int) -> tuple:
    return ("m", "rad", "rad") + ("m",) * (dof - 3)


def _default_stroke(config) -> tuple:
    """The stroke the planner keeps r in when the configuration sets none: (0, L2] as the report's arm, bounded
    away from the beam model's singular r = 0 by the 'auto' stroke's lower end."""
    from ..parameters.config import AUTO_STROKE_MIN_FRACTION

    return (AUTO_STROKE_MIN_FRACTION * config.arm.L2, config.arm.L2)


def _two_mass(config) -> PlanningModel:
    import casadi as ca

    from ..derivation.casadi_model import two_mass_equations
    from ..models.two_mass import TwoMassSystem

    plant = TwoMassSystem.from_config(config)
    q0, qd0 = (np.asarray(v, dtype=float) for v in plant.initial_state(config))
    eq = two_mass_equations()
    p = np.array([plant.m1, plant.m2, plant.k, plant.c])
    q = ca.SX.sym("q", 2)
    qd = ca.SX.sym("qd", 2)
    a = ca.SX.sym("a", 2)
    u = ca.SX.sym("u", 2)
    f = eq.inertial_forces(q, qd, p) + ca.mtimes(eq.generalized_forces(q, qd, p).T, ca.DM.ones(2))
    R = ca.mtimes(eq.mass_matrix(q, p), a) - f - u
    residual = ca.Function("residual", [q, qd, a, u], [R], ["q", "qd", "q_ddot", "u"], ["R"])
    # the input F1 moves both masses: the rigid-body inertia m1 + m2 (what the report's servo design uses)
    inertia = ca.Function("inertia", [q], [ca.DM([plant.m1 + plant.m2])], ["q"], ["inertia"])
    return PlanningModel(kind="two-mass", coordinates=tuple(plant.coordinate_labels), units=("m", "m"),
                         inputs=tuple(plant.input_names), actuated=(0,), controlled=(0,), driven=(False,), rigid_bound=(True,),
                         residual=residual, inertia=inertia, tip=np.array([[-1.0, 1.0]]), dof=2,
                         q0=q0, qd0=qd0, stroke=None)


#: The planning model of each plant kind (flexarm.plants' names): the arm's derivation, the two-mass Lagrangian.
_BUILDERS = {"arm": _arm, "two-mass": _two_mass}
