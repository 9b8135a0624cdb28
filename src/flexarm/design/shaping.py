"""Input shaping of any controller's reference, designed from flexarm's own closed-loop linearization.

``shaper.frequencies = "auto"``: the closed loop (design arm + the controller with its unshaped reference,
continuous) is linearized exactly at the goal held at rest (:func:`flexarm.linear.linearize.
closed_loop_jacobians`).  Its flexible modes are the oscillatory eigenvalues λ_i whose largest participation
is a modal coordinate (the servo's own rigid-body poles are its design, not a vibration to cancel).  For each
axis k, a step of its reference excites mode i with the tip-deflection response

    y_i(t) = 2 Re[ C_tip v_i (w_iᴴ b_k) (e^{λ_i t} − 1)/λ_i ],

(v_i, w_i right and left eigenvectors, b_k the input column of ref_k, C_tip the tip deflections V and W, m);
its residual amplitude a_ik = 2 |C_tip v_i w_iᴴ b_k / λ_i| (m per unit step).  Axis k's shaper targets the
modes with a_ik ≥ ``shaper.min_share`` · max_i a_ik and ζ_i ≤ ``shaper.max_damping``, one shaper per mode
(frequency |λ_i|, damping −Re λ_i/|λ_i|) convolved.  So an axis that excites no vibration (r,
without gravity) is not shaped and not delayed.

Given frequencies (``shaper.frequencies`` in ``shaper.frequency_unit``, dampings ``shaper.dampings``) shape
every axis of ``shaper.axes`` (all by default).

A step reference is shaped from the initial joint values (``[initial]``): the shaped command starts at the
arm's position at t = 0 and reaches the goal at the last impulse, Σ A_i = 1.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import ParameterError
from ..references.base import StepReference
from ..references.shaping import ShapedReference, Shaper, design_shaper
from .model import design_config, design_plant, goal_linearization, goal_of, initial_of

__all__ = ["excited_modes", "axis_shapers", "shaped_reference"]

AXES = ("r", "theta", "phi")


def _continuous(config):
    """``config`` with a continuous, unlimited controller and no shaper (the design's linear closed loop)."""
    return dataclasses.replace(config, controller=dataclasses.replace(config.controller, sample_time=None, delay=0),
                               shaper=dataclasses.replace(config.shaper, type="none"),
                               limits=dataclasses.replace(config.limits, F_c=float("inf"), T_c_theta=float("inf"),
                                                          T_c_phi=float("inf")),
                               sensors=type(config.sensors)(strain_half_depth=config.sensors.strain_half_depth))


def excited_modes(config, factory=None) -> list[list[dict]]:
    """Per axis (r, θ, φ), the closed-loop modes its reference step excites at the tip (module docstring).

    Each mode: ``omega`` (rad/s), ``hz``, ``zeta``, ``amplitude`` (m of residual tip vibration per unit step),
    ``share`` (of the axis's largest), ``dominant_state`` and ``shaped`` (whether it passes the thresholds).
    """
    from ..linear.linearize import closed_loop_jacobians, tip_output_matrix
    from ..linear.operating_point import holding_controller_state
    from ..references.profiles import reference_from_config
    from .registry import get

    cfg = _continuous(config)
    factory = factory or get(cfg.controller.type)
    plant = design_plant(cfg)
    goal = goal_of(cfg)
    controller = factory(design_config(cfg), plant, reference_from_config(cfg))
    gl = goal_linearization(plant, goal)
    z = holding_controller_state(controller, plant, gl.q, gl.u_hold)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # (a loop that overflows is refused below)
        lin = closed_loop_jacobians(plant, controller, gl.q, np.zeros(plant.dof), z, reference=goal)
    A, B = lin.A, lin.B[:, :3]
    n = A.shape[0]
    C = np.zeros((2, n))
    C[:, : 2 * plant.dof] = tip_output_matrix(plant, gl.q)
    from scipy import linalg

    if not np.isfinite(A).all():  # (arm.A2 = 1e300: scipy's "array must not contain infs or NaNs" traceback)
        raise ParameterError(f"the closed loop of {cfg.controller.type!r} held at its goal r = {goal[0]:g} m, "
                             f"θ = {goal[1]:g}, φ = {goal[2]:g} rad has no finite linear model in double precision, "
                             "which the shaper's design needs: the arm's or the controller's parameters are out of "
                             "any physical range (flexarm config shows them)")
    lam, vl, vr = linalg.eig(A, left=True, right=True)
    s = config.shaper
    out = []
    for k in range(3):
        modes = []
        for i, l in enumerate(lam):
            if l.imag <= 1e-9 * max(1.0, abs(l)):
                continue
            w = vl[:, i] / (vl[:, i].conj() @ vr[:, i])  # normalised left eigenvector: wᴴ v = 1
            amp = 2 * np.linalg.norm(C @ vr[:, i] * (w.conj() @ B[:, k]) / l)
            part = np.abs(vl[:, i].conj() * vr[:, i])
            dominant = str(lin.state_names[int(np.argmax(part))])
            if not dominant.startswith(("q1", "q2")):
                continue  # a rigid-body (servo) mode: the controller's own design, not a vibration to cancel
            modes.append({"omega": float(abs(l)), "hz": float(abs(l) / (2 * np.pi)), "zeta": float(-l.real / abs(l)),
                          "amplitude": float(amp), "dominant_state": dominant})
        out.append(modes)
    # an axis whose largest response is below 1e-6 of the largest of any axis excites nothing (rounding only)
    floor = 1e-6 * max([m["amplitude"] for modes in out for m in modes] + [0.0])
    for modes in out:
        top = max([m["amplitude"] for m in modes] + [0.0])
        for m in modes:
            m["share"] = m["amplitude"] / top if top > floor else 0.0
            m["shaped"] = bool(top > floor and m["share"] >= s.min_share and m["zeta"] <= s.max_damping)
            m["not_shaped_because"] = "" if m["shaped"] else _why_not(m, top > floor, s)
        modes.sort(key=lambda m: -m["amplitude"])
    return out


#: Why no mode of an axis is shaped when its step excites no vibration (rounding only).
NOT_EXCITED = "the axis excites no vibration (its tip response is below 1e-6 of the largest of any axis)"


def _why_not(mode: dict, excited: bool, s) -> str:
    """Why ``mode`` is not shaped, in words (the thresholds of ``shaper`` it fails)."""
    if not excited:
        return NOT_EXCITED
    why = []
    if mode["share"] < s.min_share:
        why.append(f"share {mode['share']:.3g} < shaper.min_share = {s.min_share:g}")
    if mode["zeta"] > s.max_damping:
        why.append(f"damping ratio ζ {mode['zeta']:.3g} > shaper.max_damping = {s.max_damping:g}")
    return "; ".join(why)


def axis_shapers(config, factory=None) -> tuple[list[Shaper], list]:
    """(one shaper per axis, the excited modes per axis or None for given frequencies) for ``config.shaper``."""
    s = config.shaper
    axes = s.axis_list()
    if s.frequencies is None:
        modes = excited_modes(config, factory)
        shapers = []
        for k, axis in enumerate(AXES):
            # |ζ| ~ 1e-16 of an undamped mode is rounding: design for ζ = 0
            chosen = [(m["omega"], max(m["zeta"], 0.0)) for m in modes[k] if m["shaped"]]
            if axes is not None and axis not in axes:
                chosen = []
                for m in modes[k]:
                    if m["shaped"]:
                        m["shaped"], m["not_shaped_because"] = False, f"{axis} is not in shaper.axes"
            shapers.append(design_shaper(s.type, chosen, s.ei_vtol))
        return shapers, modes
    dampings = s.dampings or (0.0,) * len(s.frequencies)
    given = list(zip(s.omegas(), dampings))
    shaped = axes if axes is not None else AXES
    return [design_shaper(s.type, given, s.ei_vtol) if a in shaped else Shaper.identity() for a in AXES], None


def shaped_reference(config, reference, factory=None, shapers=None) -> ShapedReference:
    """``reference`` shaped per axis as ``config.shaper`` says (a step is shaped from the initial values).

    ``shapers`` (one :class:`Shaper` per axis, e.g. those a run recorded) replace the design from
    ``config.shaper``.
    """
    set_point = reference.set_point()
    if set_point is not None:
        reference = StepReference(set_point[0], initial=initial_of(config), start=set_point[1])
    if reference.n_axes != 3:
        raise ParameterError("input shaping needs the arm's three reference axes")
    if shapers is None:
        shapers, _ = axis_shapers(config, factory)
    return ShapedReference(reference, shapers)
