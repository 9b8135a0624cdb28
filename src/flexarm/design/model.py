"""The design model of the model-based controllers: the arm they are designed on and its linearization at the
goal configuration.

Every design in :mod:`flexarm.controllers` (servo gains, shaper frequencies, strain-feedback gains, LQR,
Kalman filter) uses :func:`design_plant`: the arm of the configuration with ``[design]``'s values (nominal
payload, stiffness, …) instead of the simulated ones, so that a controller designed on the nominal arm can be
evaluated on a different one.  The operating point is the goal (the references) held at rest, the flexible
coordinates at their static equilibrium there (:func:`flexarm.linear.operating_point.steady_equilibrium`), the
leadscrews driven (``leadscrew="driven"``, as the closed-loop analyses do).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..plant import FlexibleArm, RIGID_AXES
from ..plant_protocol import ArmPlant

__all__ = ["design_config", "design_plant", "GoalLinearization", "goal_linearization", "goal_of", "initial_of",
           "axis_inertias"]


def design_config(config):
    """``config`` with the arm replaced by the design arm (``[design]``); ``config`` itself if nothing differs."""
    arm = config.design.arm(config.arm)
    return config if arm is config.arm else dataclasses.replace(config, arm=arm)


def design_plant(config) -> FlexibleArm:
    """The arm the controllers of ``config`` are designed on."""
    return FlexibleArm.from_config(design_config(config))


def goal_of(config) -> np.ndarray:
    """The joint goals (r m, θ rad, φ rad) of ``config.reference``."""
    ref = config.reference
    return np.array([ref.r, ref.theta, ref.phi], dtype=float)


def initial_of(config) -> np.ndarray:
    """The initial joint values (r m, θ rad, φ rad) of ``config.initial``."""
    ini = config.initial
    return np.array([ini.r, ini.theta, ini.phi], dtype=float)


@dataclass
class GoalLinearization:
    """δẋ = A δx + B δu of the design plant about the goal held at rest (x = (q, q̇), SI units).

    Attributes
    ----------
    plant : FlexibleArm
    q : ndarray, shape (dof,)
        The operating point: joints at the goal, flexible coordinates at their static equilibrium.
    A, B : ndarray
        (2·dof, 2·dof), (2·dof, 3).
    G_modal : ndarray, shape (2·dof, 2n)
        δẋ per unit generalized force on each modal coordinate (process noise of the Kalman filter).
    u_hold : ndarray, shape (3,)
        Inputs that hold the goal (zero for leadscrews; the static force of a free axis).
    state_names : list of str
    """

    plant: ArmPlant
    q: np.ndarray
    A: np.ndarray
    B: np.ndarray
    G_modal: np.ndarray
    u_hold: np.ndarray
    state_names: list


def goal_linearization(plant: ArmPlant, goal) -> GoalLinearization:
    """The exact linearization of ``plant`` at ``goal`` (r, θ, φ) held at rest (see the module docstring)."""
    from ..linear.linearize import plant_jacobians
    from ..linear.operating_point import holding_input, steady_equilibrium

    goal = np.asarray(goal, dtype=float)
    try:  # (Python floats of the generated Jacobians overflow: reference.r = 1e300 was an OverflowError traceback)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            q = steady_equilibrium(plant, goal)
            qd = np.zeros(plant.dof)
            u_hold = holding_input(plant, q, qd)
            lin = plant_jacobians(plant, q, qd, u_hold, leadscrew="driven")
            finite = bool(np.isfinite(lin.A).all() and np.isfinite(lin.B).all())
    except (OverflowError, ZeroDivisionError):  # (r = 0: a path point of reference.r = 1e-300 from r = 1)
        finite = False
    if not finite:
        raise ParameterError(f"the arm held at its goal r = {goal[0]:g} m, θ = {goal[1]:g}, φ = {goal[2]:g} rad "
                             "(reference.r, reference.theta, reference.phi) has no finite linear model in double "
                             "precision, which the design needs: the goal or the arm's parameters are "
                             "out of any physical range (flexarm config shows them)")
    dof = plant.dof
    F = plant.free_coordinates
    M = plant.mass_matrix(q)
    Minv = np.zeros((dof, dof))
    Minv[np.ix_(F, F)] = np.linalg.inv(M[np.ix_(F, F)])
    G = np.zeros((2 * dof, dof - 3))
    G[dof:, :] = Minv[:, 3:]
    return GoalLinearization(plant=plant, q=q, A=lin.A, B=lin.B, G_modal=G, u_hold=u_hold,
                             state_names=lin.state_names)


def design_linearization(config) -> GoalLinearization:
    """The design arm of ``config`` (:func:`design_plant` of :func:`design_config`) linearized at its goal: what
    the LQR and the Kalman filter are designed on."""
    config = design_config(config)
    return goal_linearization(design_plant(config), goal_of(config))


def axis_inertias(plant: FlexibleArm, q) -> np.ndarray:
    """Inertia each input sees at q: (m2 + mp) kg for r, D(r) kg·m² for a leadscrew θ, M_kk otherwise."""
    M = plant.mass_matrix(q)
    out = np.empty(3)
    for k, drive in enumerate(plant.axis_drives):
        out[k] = drive.input_inertia(q, M[k, k])
    return out


RIGID = RIGID_AXES
