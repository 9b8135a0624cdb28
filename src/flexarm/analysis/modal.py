"""Modal analysis: natural frequencies and mode shapes of the flexible arm, and closed-loop eigenvalues.

**Flexible modes.**  The rigid coordinates are held on a steady motion — configuration (r, θ, φ) and
constant rates (ṙ, θ̇, φ̇), e.g. a spin φ̇ — and the flexible coordinates q_f sit at their (steady)
equilibrium.  To first order their perturbations obey

    M_ff δq̈_f + G δq̇_f + K δq_f = 0,   K = −[∂f/∂q − ∂(M a)/∂q]_ff,   G = −[∂f/∂q̇]_ff,

with the exact Jacobians of :mod:`flexarm.linear.linearize`: K holds the bending stiffness, the
axial-force (centrifugal) stiffening of the selected model options, the spin softening of the kinetic
energy and the force elements' stiffness; G the gyroscopic and sliding (ṙ) terms.  These are the undamped
modes: the structural damping (``arm.damping_ratio``) is left out of G
(:func:`flexarm.linear.operating_point.flexible_matrices` with ``element_damping=False``); with it, mode i
decays as exp(−ζ_i ω_i t) at the same natural frequency ω_i.  The eigenvalues λ = σ ± iω of the first-order form give
the natural frequencies ω (rad/s) and, for a non-conservative or buckled case, a growth rate σ (1/s).
The mode shapes are the transverse deflections V(ξ) (in the plane of θ, vertical for a horizontal arm)
and W(ξ) (horizontal) along the protruding length, ξ = y/r.

**Closed-loop eigenvalues.**  :func:`closed_loop_modes` gives the eigenvalues of the linearized closed
loop (plant + servo) with their natural frequency |λ|, damping ratio ζ = −Re λ/|λ| and the state that
participates most.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from scipy import linalg

from ..errors import ParameterError
from ..parameters import apply_overrides
from ..plant import FlexibleArm
from ..linear.linearize import closed_loop_jacobians
from ..linear.operating_point import flexible_matrices, steady_equilibrium


@dataclass
class ModalAnalysis:
    """Flexible modes of the arm about one steady motion.

    Attributes
    ----------
    configuration : dict
        ``r`` (m), ``theta``, ``phi`` (rad) and the rates ``r_dot`` (m/s), ``theta_dot``, ``phi_dot``
        (rad/s) the modes belong to.
    frequencies : ndarray
        Natural frequencies ω (rad/s), ascending.
    growth_rates : ndarray
        Re λ (1/s) of each mode: 0 for a conservative stable mode, > 0 for a divergent one.
    directions : list of str
        ``"V"`` (in the plane of θ), ``"W"`` (normal to it) or ``"VW"`` (mixed), by modal kinetic energy.
    V_share : ndarray
        Fraction of each mode's kinetic energy in the V coordinates.
    xi : ndarray
        Positions where the shapes are sampled: ξ = y/r along the protruding part of beam 2 (case 2), or
        x/(L1 + r) along the whole arm from the pivot (case 1; ``plant.model.shape_coordinate`` says which).
    V_shapes, W_shapes : ndarray, shape (modes, len(xi))
        Deflections (m) of each mode, scaled to a largest |deflection| of 1.
    vectors : ndarray, shape (flexible coordinates, modes)
        Modal-coordinate vectors (q11.., q21.., and for case 1 v11.., w11..), real part after phase alignment.
    """

    configuration: dict
    frequencies: np.ndarray
    growth_rates: np.ndarray
    directions: list
    V_share: np.ndarray
    xi: np.ndarray
    V_shapes: np.ndarray
    W_shapes: np.ndarray
    vectors: np.ndarray
    labels: list = field(default_factory=list)
    #: (symbol, axis label) of the positions ``xi``: ξ = y/r for case 2, x/(L1 + r) for case 1.
    shape_axis: tuple = ("ξ", "ξ = y / r [–]")

    def to_dict(self) -> dict:
        """JSON-ready: frequencies in rad/s with the configuration they belong to."""
        return {
            "configuration": dict(self.configuration),
            "frequencies_rad_s": self.frequencies.tolist(),
            "frequencies_hz": (self.frequencies / (2 * np.pi)).tolist(),
            "growth_rates_per_s": self.growth_rates.tolist(),
            "directions": list(self.directions),
            "V_share": self.V_share.tolist(),
            "modal_vectors": {name: self.vectors[i].tolist() for i, name in enumerate(self.labels)},
        }


def _modes(M, G, K, gyroscopic):
    """(ω, σ, vectors) of M v̈ + G v̇ + K v = 0: one eigenvalue per conjugate pair."""
    nf = M.shape[0]
    if gyroscopic:
        Minv = np.linalg.inv(M)
        S = np.block([[np.zeros((nf, nf)), np.eye(nf)], [-Minv @ K, -Minv @ G]])
        lam, vec = linalg.eig(S)
        vec = vec[:nf]
        tol = 1e-9 * max(1.0, np.abs(lam).max())
        keep = [i for i in np.argsort(-lam.imag) if lam[i].imag > tol]
        if len(keep) < nf:  # real eigenvalues: divergent (buckled) or overdamped modes, largest real part first
            real = [i for i in np.argsort(-lam.real) if abs(lam[i].imag) <= tol]
            keep += real[: nf - len(keep)]
        lam, vec = lam[keep], vec[:, keep]
        return np.abs(lam.imag), lam.real, vec
    w2, vec = linalg.eigh(K, M)
    return np.sqrt(np.clip(w2, 0.0, None)), np.sqrt(np.clip(-w2, 0.0, None)), vec.astype(complex)


def _flexible_model(plant, rigid, rates):
    """(M_ff, G, K) of the undamped modes about the steady motion (rigid, rates), or None where they are not
    computable in double precision (a Python float that overflows in the generated Jacobians, a matrix that is not
    finite, a flexible mass matrix singular to working precision)."""
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            q = steady_equilibrium(plant, rigid, rates)
            qd = np.zeros(plant.dof)
            qd[:3] = rates
            # the undamped modes: the force elements' stiffness is in K, their damping (arm.damping_ratio) not in
            # G; each damped mode decays at its configured ζ about the same ω (the damping is per mode)
            M, G, K = flexible_matrices(plant, q, qd, element_damping=False)
            if not all(np.isfinite(X).all() for X in (M, G, K)):
                return None
            if not np.linalg.cond(M) < 1.0 / np.finfo(float).eps:
                return None
    except (OverflowError, np.linalg.LinAlgError):
        return None
    return M, G, K


def _not_computable(plant, rigid, rates) -> Exception:
    """The error of a pose whose linear model :func:`_flexible_model` cannot compute, blaming what does: the
    extension r (the model is computable at rest at the arm's full length L2), else an OverflowError the caller
    words (the rates' loads, or parameters out of any physical range: ``flexarm analyze frequencies``)."""
    if np.any(rates) and _flexible_model(plant, rigid, np.zeros(3)) is not None:
        return OverflowError("the steady state's loads (the rates squared) overflow a double")
    length = float(plant.arm.L2)
    if _flexible_model(plant, (length, rigid[1], rigid[2]), np.zeros(3)) is None:
        return OverflowError("the arm's steady state at rest overflows a double at every extension")
    return ParameterError(f"r = {float(rigid[0]):g} m is out of range: the arm's linear model at this extension is not "
                          "computable in double precision (its stiffness grows as EI/r³, its flexible mass as ρr): must "
                          f"be > 0 and <= arm.L2 = {length:g} m, and long enough for a finite model")


def modal_analysis(plant, rigid, rigid_rates=(0.0, 0.0, 0.0), gyroscopic: bool = True,
                   shape_points: int = 41) -> ModalAnalysis:
    """Natural frequencies and mode shapes of the flexible arm on a steady rigid motion.

    Parameters
    ----------
    plant : flexarm.plant.FlexibleArm
    rigid : sequence of 3 floats
        r (m), θ (rad), φ (rad).
    rigid_rates : sequence of 3 floats
        Steady rates ṙ (m/s), θ̇ (rad/s), φ̇ (rad/s); the axial-force stiffening of the model options and
        the spin softening follow from them.
    gyroscopic : bool
        Keep G (Coriolis and sliding terms); without it the undamped problem K v = ω² M v is solved.
    shape_points : int
        Samples of ξ ∈ [0, 1] for the mode shapes.
    """
    if not plant.checks_telescoping_geometry:  # q is not (r, θ, φ, modes): e.g. the two masses
        raise ParameterError(f"plant = {plant.kind!r} is not the arm: the modal analysis is of the beam's modes at a "
                             "pose (r, θ, φ); use plant = 'arm' (a scenario of the arm, e.g. base)")
    if plant.dof == 3:
        raise ParameterError("modes.n = 0: the rigid-body model has no flexible modes (use modes.n >= 1)")
    rigid = np.asarray(rigid, dtype=float)
    if not rigid[0] > 0:
        raise ParameterError(f"r = {rigid[0]!r} m is out of range: must be > 0")
    rates = np.asarray(rigid_rates, dtype=float)
    model = _flexible_model(plant, rigid, rates)
    if model is None:
        raise _not_computable(plant, rigid, rates)
    M, G, K = model
    nf = M.shape[0]
    groups = plant.model.flexible_groups
    V, W = np.array(groups["V"]) - 3, np.array(groups["W"]) - 3  # indices among the flexible coordinates
    coupled = any(np.abs(X[np.ix_(V, W)]).max() > 1e-12 * max(np.abs(X).max(), 1e-300) for X in (M, G, K))
    # Uncoupled directions (e.g. at rest, where the V and W frequencies coincide) are solved separately, so
    # that each mode is purely V or purely W instead of an arbitrary mix of a degenerate pair.
    blocks = [np.arange(nf)] if coupled else [V, W]
    omega_l, sigma_l, vec_l = [], [], []
    for b in blocks:
        ix = np.ix_(b, b)
        o, sg, v = _modes(M[ix], G[ix], K[ix], gyroscopic)
        full = np.zeros((nf, v.shape[1]), dtype=complex)
        full[b] = v
        omega_l.append(o), sigma_l.append(sg), vec_l.append(full)
    omega, sigma, vec = np.concatenate(omega_l), np.concatenate(sigma_l), np.hstack(vec_l)
    order = np.lexsort((-sigma, omega))
    omega, sigma, vec = omega[order], sigma[order], vec[:, order]
    # align phases so the largest component is real, then keep the real part
    big = vec[np.argmax(np.abs(vec), axis=0), np.arange(vec.shape[1])]
    vec = (vec * (np.abs(big) / big)).real
    Vv, Wv = vec[V], vec[W]
    ke = np.einsum("im,ij,jm->m", vec, M, vec)
    keV = np.einsum("im,ij,jm->m", Vv, M[np.ix_(V, V)], Vv)
    share = np.clip(keV / np.where(ke > 0, ke, 1.0), 0.0, 1.0)
    directions = ["V" if s > 0.99 else "W" if s < 0.01 else "VW" for s in share]
    xi = np.linspace(0.0, 1.0, int(shape_points))
    Phi = plant.model.deflection_basis(float(rigid[0]), xi)
    Vs, Ws = Vv.T @ Phi, Wv.T @ Phi
    peak = np.maximum(np.abs(Vs).max(axis=1), np.abs(Ws).max(axis=1))
    peak = np.where(peak > 0, peak, 1.0)
    labels = list(plant.coordinate_labels)[3:]
    return ModalAnalysis(
        configuration={"r": float(rigid[0]), "theta": float(rigid[1]), "phi": float(rigid[2]),
                       "r_dot": float(rates[0]), "theta_dot": float(rates[1]), "phi_dot": float(rates[2])},
        frequencies=omega, growth_rates=sigma, directions=directions, V_share=share, xi=xi,
        V_shapes=Vs / peak[:, None], W_shapes=Ws / peak[:, None], vectors=vec / peak, labels=labels,
        shape_axis=tuple(plant.model.shape_axis),
    )


def configured(config, parameter: str, value: float):
    """``config`` with one parameter changed.

    ``parameter`` is a dotted configuration key (``arm.EI``, ``arm.mp``, ``servo.omega_phi``, …; short
    ``EI``, ``mp`` are accepted) or ``servo_scale``: every servo natural frequency multiplied by ``value``
    and every integral gain by ``value³``, which scales all three loops' design poles by ``value`` (the
    characteristic polynomial m s³ + 2ζωm s² + ω²m s + K^I of eq. 4-17 keeps its shape).
    """
    if parameter == "servo_scale":
        if not value > 0:
            raise ParameterError(f"servo_scale = {value!r} is out of range: must be > 0")
        s = config.servo
        changes = {}
        for axis in ("r", "theta", "phi"):
            changes[f"omega_{axis}"] = getattr(s, f"omega_{axis}") * value
            try:
                with np.errstate(over="ignore"):
                    changes[f"ki_{axis}"] = getattr(s, f"ki_{axis}") * value**3
            except OverflowError:  # (a Python float's cube: a mark's scale of 1e300 was a traceback)
                changes[f"ki_{axis}"] = float("inf")
            if not (np.isfinite(changes[f"omega_{axis}"]) and np.isfinite(changes[f"ki_{axis}"])):
                raise ParameterError(f"servo_scale = {float(value):g} is out of range: the servo it makes overflows a "
                                     f"double (servo.omega_{axis} × scale = {float(changes[f'omega_{axis}']):g} rad/s, "
                                     f"servo.ki_{axis} × scale³ = {float(changes[f'ki_{axis}']):g}): must keep them "
                                     "finite")
        return dataclasses.replace(config, servo=dataclasses.replace(s, **changes))
    key = {"EI": "arm.EI", "mp": "arm.mp", "payload": "arm.mp"}.get(parameter, parameter)
    try:
        return apply_overrides(config, [f"{key}={float(value)!r}"])
    except ParameterError as exc:
        if str(exc).startswith(f"{key} = "):
            raise
        # another parameter refused with this value (arm.L2 = 0.5 below initial.r = 1): said with the value that did it
        raise ParameterError(f"{key} = {float(value):g}: {exc}") from None


def frequency_sweep(config, r_values, rates=(0.0, 0.0, 0.0), theta: float = 0.0, phi: float = 0.0,
                    parameter: str | None = None, values=None) -> dict:
    """Flexible natural frequencies (rad/s) against the protruding length r, optionally for several values
    of one parameter (e.g. ``"arm.mp"``, ``"arm.EI"``; see :func:`configured`).

    Returns a JSON-ready dict: ``r`` (m), ``theta``, ``phi`` (rad), ``rates``, and ``curves``: one entry per
    parameter value with ``frequencies_rad_s`` (len(r) × 2n), the same as ``frequencies_hz`` (f = ω/2π) and
    ``directions``.
    """
    r_values = np.asarray(r_values, dtype=float)
    cases = [(None, config)] if parameter is None else [(v, configured(config, parameter, v)) for v in values]
    curves = []
    for value, cfg in cases:
        plant = FlexibleArm.from_config(cfg)
        freqs, dirs = [], []
        for r in r_values:
            m = modal_analysis(plant, (r, theta, phi), rates, shape_points=2)
            freqs.append(m.frequencies.tolist())
            dirs.append(m.directions)
        curves.append({"parameter": parameter, "value": value, "frequencies_rad_s": freqs,
                       "frequencies_hz": (np.asarray(freqs) / (2 * np.pi)).tolist(), "directions": dirs})
    return {"r": r_values.tolist(), "theta": theta, "phi": phi, "rates": list(map(float, rates)), "curves": curves}


def eigen_summary(A: np.ndarray, names) -> list[dict]:
    """Eigenvalues of A with natural frequency |λ| (rad/s), damping ratio ζ = −Re λ/|λ| and the state of
    largest participation factor |v_i w_i| (v, w right and left eigenvectors); one entry per conjugate
    pair (Im λ >= 0), sorted by |λ|."""
    lam, vl, vr = linalg.eig(A, left=True, right=True)
    out = []
    for k in np.argsort(np.abs(lam)):
        l = lam[k]
        if l.imag < -1e-12 * max(1.0, abs(l)):
            continue
        part = np.abs(vl[:, k].conj() * vr[:, k])
        mag = abs(l)
        out.append({
            "real": float(l.real), "imag": float(l.imag), "omega_n": float(mag),
            "zeta": float(-l.real / mag) if mag > 0 else 1.0,
            "dominant_state": str(names[int(np.argmax(part))]),
        })
    return out


def closed_loop_modes(plant, controller, q, qd, z=None, t: float = 0.0, reference=None,
                      leadscrew: str = "driven") -> list[dict]:
    """Closed-loop eigenvalues at an operating point with ω_n (rad/s), ζ and dominant state."""
    lin = closed_loop_jacobians(plant, controller, q, qd, z, t, reference, leadscrew)
    return eigen_summary(lin.A, lin.state_names)


def closed_loop_sweep(config, r_values, theta: float = 0.0, phi: float = 0.0, parameter: str | None = None,
                      values=None) -> dict:
    """Closed-loop eigenvalues (ω_n in rad/s, ζ) of ``config``'s arm and servo held at rest at (r, θ, φ) for
    each r, optionally for several values of one parameter (see :func:`configured`).

    Each entry has the configuration, ``max_real`` (largest Re λ, 1/s), ``min_zeta`` (smallest damping ratio
    of the oscillatory eigenvalues) and ``eigenvalues`` (see :func:`eigen_summary`).
    """
    from ..runner import build_controller
    from ..linear.operating_point import holding_state

    cases = [(None, config)] if parameter is None else [(v, configured(config, parameter, v)) for v in values]
    curves = []
    for value, cfg in cases:
        plant = FlexibleArm.from_config(cfg)
        controller = build_controller(cfg)
        entries = []
        for r in np.asarray(r_values, dtype=float):
            rigid = (float(r), theta, phi)
            q, qd, z = holding_state(plant, controller, rigid)
            eig = closed_loop_modes(plant, controller, q, qd, z, reference=rigid)
            osc = [e["zeta"] for e in eig if e["imag"] > 0]
            entries.append({"r": float(r), "theta": theta, "phi": phi,
                            "max_real": max(e["real"] for e in eig),
                            "min_zeta": min(osc) if osc else None, "eigenvalues": eig})
        curves.append({"parameter": parameter, "value": value, "points": entries})
    return {"curves": curves}
