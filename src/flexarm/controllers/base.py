"""The controller interface: u from time, plant state, controller state and reference.

A controller is a small continuous-time system of its own (state ``z``, possibly empty) that the simulator
wires to the plant; it never sees the plant's internals.  Inputs ``u`` are ordered like
:data:`flexarm.plant.INPUT_NAMES`: (F_c [N], T_c_theta [N·m], T_c_phi [N·m]).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..references import StepReference


#: The report's step reference (kept under its old name; see :mod:`flexarm.references` for the interface).
Reference = StepReference


@dataclass
class ControllerJacobians:
    """Linear part of a controller at a point: u = Kx δx + Kz δz + Kr δref, ż = Zx δx + Zz δz + Zr δref.

    δx = (δq, δq̇) is the plant's state (m, rad; m/s, rad/s), δz the controller's (``state_units``), δref the
    references of the axes the controller follows (m, rad); u in N, N·m.

    Attributes
    ----------
    Kx, Kz, Kr : ndarray
        ∂u/∂x (shape (n_inputs, 2 dof)), ∂u/∂z (n_inputs, n_states), ∂u/∂ref (n_inputs, n_references).
    Zx, Zz, Zr : ndarray
        ∂ż/∂x, ∂ż/∂z, ∂ż/∂ref, shapes (n_states, ·) alike.
    exact : bool
        Whether they are the controller's exact derivatives (False: central differences, and no reference input).
    """

    Kx: np.ndarray
    Kz: np.ndarray
    Kr: np.ndarray
    Zx: np.ndarray
    Zz: np.ndarray
    Zr: np.ndarray
    exact: bool


class Controller(ABC):
    """A controller with state ``z`` (shape ``(n_states,)``), continuous or sampled.

    Continuous (``sample_time`` is None): the simulator integrates ż = :meth:`state_derivative` with the plant
    and applies u = :meth:`output` at every instant.

    Sampled (``sample_time`` = T > 0 s): z is held constant between the sample instants t_k = k·T (its
    derivative is zero); at each t_k, k = 0, 1, …, the simulator stops the integration exactly there, replaces
    z by :meth:`update` (which may read q̈ at t_k, computed with the inputs held until then) and restarts.
    :meth:`output` then returns the held inputs stored in z.  So the result columns of z show what the
    digital controller holds, and a run is a deterministic function of its inputs.
    """

    #: Names of the controller states, used as result column names.
    state_names: tuple = ()
    #: Units of the controller states.
    state_units: tuple = ()
    #: Sample time T of a sampled (digital) controller, s; None for a continuous one.
    sample_time: float | None = None
    #: The fastest closed-loop pole the design placed, ``|s|`` in rad/s (the servo: the largest root of its axes'
    #: characteristic polynomials on the nominal rigid model); None when the design does not state one.  The run
    #: warns of a ``solver.output_step`` or ``controller.sample_time`` too long for it
    #: (:func:`flexarm.validity.sampling.sampling_warnings`).
    loop_frequency: float | None = None
    #: True when the design itself was made in discrete time at ``sample_time`` (dlqr/dlqe: the zero-order hold is
    #: in its model), False for a continuous design run sampled (emulation: the servo's, discretised by zero-order
    #: hold).  Only an emulated design is warned of a sample time long against its fastest pole; the output step's
    #: warning applies to both (:func:`flexarm.validity.sampling.sampling_warnings`).
    sampled_design: bool = False

    @property
    def n_states(self) -> int:
        """The number of controller states, ``len(state_names)``."""
        return len(self.state_names)

    def initial_state(self) -> np.ndarray:
        """Controller state at t = 0 (zeros unless overridden).

        Returns
        -------
        numpy.ndarray, shape (n_states,)
            The state z(0), in ``state_units``.
        """
        return np.zeros(self.n_states)

    @abstractmethod
    def output(self, t: float, q: np.ndarray, qd: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Control inputs u at time ``t``.

        Parameters
        ----------
        t : float
            Time, s.
        q, qd : numpy.ndarray, shape (dof,)
            The plant's coordinates (m, rad) and rates (m/s, rad/s), as the controller's sensors see them.
        z : numpy.ndarray, shape (n_states,)
            The controller's state.

        Returns
        -------
        numpy.ndarray, shape (3,)
            The inputs u = (F_c [N], T_c_theta [N·m], T_c_phi [N·m]).
        """

    def state_derivative(self, t: float, q: np.ndarray, qd: np.ndarray, z: np.ndarray) -> np.ndarray:
        """The controller's state derivative ż (zero for a sampled controller between samples).

        Parameters
        ----------
        t : float
            Time, s.
        q, qd : numpy.ndarray, shape (dof,)
            The plant's coordinates (m, rad) and rates (m/s, rad/s).
        z : numpy.ndarray, shape (n_states,)
            The controller's state.

        Returns
        -------
        numpy.ndarray, shape (n_states,)
            The derivative dz/dt, in ``state_units`` per second.
        """
        return np.zeros(self.n_states)

    def update(self, t: float, q: np.ndarray, qd: np.ndarray, z: np.ndarray,
               qdd: np.ndarray | None = None) -> np.ndarray:
        """Sampled controllers: the state after the sample instant ``t``.

        Continuous controllers are never updated; the default returns z unchanged.

        Parameters
        ----------
        t : float
            The sample instant, s.
        q, qd : numpy.ndarray, shape (dof,)
            The plant's coordinates (m, rad) and rates (m/s, rad/s) at ``t``.
        z : numpy.ndarray, shape (n_states,)
            The state held until ``t``.
        qdd : numpy.ndarray, shape (dof,), optional
            The plant's accelerations at ``t`` with the inputs held until then (for sensors that need it).

        Returns
        -------
        numpy.ndarray, shape (n_states,)
            The state held from ``t`` to the next sample instant.
        """
        return np.asarray(z, dtype=float)

    def describe(self) -> dict:
        """JSON-ready description (gains etc.) recorded in run.json.

        Returns
        -------
        dict
            At least ``"type"`` (the class name); a controller adds its gains and settings (SI units).
        """
        return {"type": type(self).__name__}

    def events(self) -> list:
        """The controller's own state events (:mod:`flexarm.events`), handled after the plant's; none by default.

        A controller whose law switches at a state event (a mode of its own) names the event here.

        Returns
        -------
        list of flexarm.events.StateEvent
            The controller's events; empty (the default) for a controller without any.
        """
        return []

    @property
    def discrete_modes(self) -> dict:
        """The controller's discrete modes, mode name -> current mode; empty (the default) for one without any.

        A controller whose law switches at its own :meth:`events` keeps its modes here (its event handlers set
        them; ``self.discrete_modes = {...}`` in ``__init__`` also works): every run records them at t = 0 and
        after each event beside the plant's (``result.metadata["modes"]``).
        """
        return self.__dict__.setdefault("_discrete_modes", {})

    @discrete_modes.setter
    def discrete_modes(self, modes: dict) -> None:
        self.__dict__["_discrete_modes"] = modes

    def linear_form(self):
        """The :class:`~flexarm.controllers.linear.LinearController` this controller exactly is, or None.

        The compiled path runs a controller in that form (u = sat(C z + D w), ż = A z + B w + K_aw (sat(u) − u)).
        None (the default) means it is not known to be one, and the controller runs as Python code.

        Returns
        -------
        LinearController or None
            The controller's block form (its gains, sensors and reference), or None.
        """
        return None

    def held_zeros(self, inputs: Sequence[int]) -> list[float]:
        """The instants from which a continuous controller holds its output on one of ``inputs`` at exactly zero.

        An output that depends on the plant's state passes through zero at instants only; an output that is a
        function of time alone (feed-forward efforts with no feedback on that input) may become exactly zero and
        stay there over an interval (a zero-order-hold table's row of zeros): a self-locking leadscrew locks
        there and stops its moving axis (:attr:`flexarm.drives.Drive.can_stop_held`), so the run restarts its
        integration at these instants and checks the lock, as at a sampled controller's updates.  An instant 0
        is an output that is zero from the start: a screw axis that starts moving under it stops at t = 0 (the
        lock where the held input "becomes" zero is the first instant).  The default: the held zeros of the
        :class:`~flexarm.controllers.linear.LinearController` this controller exactly is (:meth:`linear_form`),
        none for a controller without one (its output is not known to hold zero over an interval).

        Parameters
        ----------
        inputs : sequence of int
            Indices into u of the inputs asked about (those of the axes whose drive can stop held).

        Returns
        -------
        list of float
            Sorted instants t >= 0 (s) at which such an interval of u = 0 begins (0 for one under way at
            t = 0); empty for a sampled controller (its updates are where its held output jumps).
        """
        form = self.linear_form()
        return [] if form is None or form is self else form.held_zeros(inputs)

    def holding_state(self, q: np.ndarray, qd: np.ndarray, u_hold: np.ndarray) -> np.ndarray:
        """The controller state z at which this controller outputs ``u_hold`` at (q, q̇).

        The reference is at rest at its goal: this is the controller's part of an operating point of the closed
        loop (:func:`flexarm.linear.operating_point.holding_state`). The default is zeros (a controller without
        states, or one that does not know which of its states gives an input); a controller with integrators
        overrides it.

        Parameters
        ----------
        q, qd : numpy.ndarray, shape (dof,)
            The plant's coordinates (m, rad) and rates (m/s, rad/s) at the operating point.
        u_hold : numpy.ndarray, shape (n_inputs,)
            The inputs that hold the plant there (N, N·m), as :func:`~flexarm.linear.operating_point.holding_input`
            gives them.

        Returns
        -------
        numpy.ndarray, shape (n_states,)
            The state z, in ``state_units``.
        """
        return np.zeros(self.n_states)

    def linear_jacobians(self, t: float, q: np.ndarray, qd: np.ndarray, z: np.ndarray) -> ControllerJacobians:
        """The Jacobians of :meth:`output` and :meth:`state_derivative` at (t, q, q̇, z), for the linearization.

        The default takes central differences (step ``1e-6·max(1, |x_j|)``) of both in (q, q̇, z) and has no
        reference input; a controller that knows its exact derivatives (the report's servo, a
        :class:`LinearController`) overrides it (:func:`flexarm.linear.linearize.controller_jacobians`).

        Parameters
        ----------
        t : float
            Time, s.
        q, qd : numpy.ndarray, shape (dof,)
            The plant's coordinates (m, rad) and rates (m/s, rad/s).
        z : numpy.ndarray, shape (n_states,)
            The controller's state.

        Returns
        -------
        ControllerJacobians
            The parts of u = Kx δx + Kz δz + Kr δref and ż = Zx δx + Zz δz + Zr δref; ``exact`` False for the
            default.
        """
        dof = len(q)
        nz = self.n_states
        x = np.concatenate([q, qd, z]).astype(float)

        def both(xx):
            qq, qqd, zz = xx[:dof], xx[dof : 2 * dof], xx[2 * dof :]
            return np.concatenate([self.output(t, qq, qqd, zz), self.state_derivative(t, qq, qqd, zz)])

        nu = both(x).size - nz  # the plant's input count (3 for the arm)
        J = np.empty((nu + nz, x.size))
        for j in range(x.size):
            h = 1e-6 * max(1.0, abs(x[j]))
            e = np.zeros(x.size)
            e[j] = h
            J[:, j] = (both(x + e) - both(x - e)) / (2 * h)
        return ControllerJacobians(J[:nu, : 2 * dof], J[:nu, 2 * dof :], np.zeros((nu, 0)),
                                   J[nu:, : 2 * dof], J[nu:, 2 * dof :], np.zeros((nz, 0)), False)

    def _keeps_dynamics_of(self, cls) -> bool:
        """Whether this object's class computes u, ż and the sample update with ``cls``'s methods (a subclass
        that overrides any of them is not known to be what ``cls`` is)."""
        mine = type(self)
        return all(getattr(mine, m) is getattr(cls, m) for m in ("output", "state_derivative", "update"))


def require_controller(controller, call: str) -> None:
    """Refuse (TypeError) a ``controller`` argument that is not a :class:`Controller`, naming ``call``.

    Input validation of what a caller passed (``run(config, controller=3)``, the plant given by mistake), where
    the interface is defined: a controller is used through its methods, which such an argument lacks deep inside.

    Parameters
    ----------
    controller : object
        What the caller passed.
    call : str
        The call as the caller wrote it, for the message (e.g. ``"run(config, controller)"``).

    Raises
    ------
    TypeError
        Saying what to pass (``flexarm.build_controller(config, plant)`` makes one).
    """
    if not isinstance(controller, Controller):
        raise TypeError(f"{call}: controller must be a Controller (flexarm.build_controller(config, plant) makes "
                        f"one) or None (the configuration's), not {type(controller).__name__} {controller!r:.60}")


class ZeroInput(Controller):
    """No control: u = 0 (for free-response and conservation studies).

    ``n_inputs`` is the length of the plant's input vector (3 for the arm, 2 for the two-mass model).
    """

    def __init__(self, n_inputs: int = 3):
        self.n_inputs = int(n_inputs)

    def output(self, t, q, qd, z):
        return np.zeros(self.n_inputs)

    def held_zeros(self, inputs: Sequence[int]) -> list[float]:
        """The output is exactly zero on every input from t = 0 on: a held zero at 0 (:meth:`Controller.held_zeros`).

        A self-locking leadscrew axis that starts with a nonzero rate under no control stops at t = 0 (its screw
        cannot be back-driven), as under any controller whose held input is zero from the start.

        Parameters
        ----------
        inputs : sequence of int
            Indices into u of the inputs asked about.

        Returns
        -------
        list of float
            [0.0] (s) when one of ``inputs`` is an input of this controller, else empty.
        """
        return [0.0] if any(0 <= int(k) < self.n_inputs for k in inputs) else []
