"""Case 1 against independent references: a finite-element model of the stepped, overlapping two-tube
cantilever and the closed-form static deflection of a stepped cantilever (docs/validation.md, "Case 1").

With the rigid axes clamped at (r, θ = 0, φ = 0) the arm is a cantilever from the pivot:

=============================  ======================  ===========================
segment                        flexural rigidity       mass per length
=============================  ======================  ===========================
beam 1 alone, 0 … x_ov         EI1                     m1/L1
overlap, x_ov … L1             EI1 + EI2               m1/L1 + ρA2
protruding part, L1 … L1 + r   EI2                     ρA2
=============================  ======================  ===========================

(x_ov = max(0, L1 − L2 + r)) with the payload at the tip; beam 2's tail behind the pivot is held by the
clamp.  :func:`arm_fem` builds it from Hermite elements (:class:`flexarm.validation.fem.SteppedCantileverFEM`,
no shape functions, no SymPy, no generated code); :func:`model_frequencies` takes the stiffness and mass of
the flexible coordinates from the case-1 generated equations, the model users run.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

from .case1_ritz import arm_segments
from .fem import SteppedCantileverFEM, stepped_cantilever_tip_deflection


def arm_fem(arm, r: float, elements_per_metre: float = 40.0) -> SteppedCantileverFEM:
    """The finite-element model of the clamped case-1 arm at ``r`` (m), payload at the tip."""
    return SteppedCantileverFEM(arm_segments(arm, r), elements_per_metre=elements_per_metre, tip_mass=arm.mp,
                                min_elements=4)


def fem_frequencies(arm, r: float, count: int = 4, elements_per_metre: float = 40.0) -> np.ndarray:
    """Lowest ``count`` natural frequencies (rad/s) of the clamped arm by finite elements."""
    return arm_fem(arm, r, elements_per_metre).natural_frequencies(count)


def model_matrices(plant, r: float):
    """(M, K) of the flexible coordinates of the case-1 plant clamped horizontal at ``r`` (m), at rest,
    undeflected, from its generated equations (K column by column: the forces are affine at rest)."""
    q = np.zeros(plant.dof)
    q[0] = r
    zero = np.zeros(plant.dof)
    flex = np.arange(3, plant.dof)
    M = plant.mass_matrix(q)[np.ix_(flex, flex)]
    f0 = plant.forces(q, zero)[flex]
    K = np.empty((flex.size, flex.size))
    for col, k in enumerate(flex):
        dq = q.copy()
        dq[k] = 1.0
        K[:, col] = f0 - plant.forces(dq, zero)[flex]
    return M, 0.5 * (K + K.T)


def model_frequencies(plant, r: float) -> dict:
    """Natural frequencies (rad/s) of the case-1 plant clamped at ``r``, per bending direction.

    Returns ``{"V": …, "W": …, "coupling": largest |K_VW|/|K_VV|}``; V and W are uncoupled at rest with
    θ = 0 and no spin.  The plant should have gravity off (its sag would add second-order terms).
    """
    M, K = model_matrices(plant, r)
    groups = plant.model.flexible_groups
    out = {}
    idx = {name: np.array(g) - 3 for name, g in groups.items()}
    v, w = idx["V"], idx["W"]
    out["coupling"] = float(np.max(np.abs(K[np.ix_(v, w)])) / np.max(np.abs(K[np.ix_(v, v)]))) if v.size else 0.0
    for name, s in idx.items():
        w2 = linalg.eigh(K[np.ix_(s, s)], M[np.ix_(s, s)], eigvals_only=True)
        out[name] = np.sqrt(np.clip(w2, 0.0, None))
    return out


def closed_form_tip_deflection(arm, r: float, theta: float = 0.0) -> float:
    """Static tip deflection (m, downwards positive) of the clamped arm under gravity, closed form.

    The stepped cantilever of :func:`arm_segments` with the weights of its segments (g cosθ per unit mass)
    and of the payload, by :func:`flexarm.validation.fem.stepped_cantilever_tip_deflection`.
    """
    segs = arm_segments(arm, r)
    gc = arm.g * np.cos(theta)
    return stepped_cantilever_tip_deflection(segs, [mu * gc for _, _, mu in segs], arm.mp * gc)


def _clamped_config(r: float, n1: int, n2: int, gravity: float = 0.0, **arm):
    from ..parameters import config_from_dict

    def locked(value):
        return {"drive": "prescribed", "motion": {"profile": "constant", "value": value}}

    return config_from_dict({
        "modes": {"n": n2, "n1": n1}, "arm": {"g": gravity, **arm},
        "model": {"case": 1, "gravity_on_beam": "distributed", "axial_stiffening": False, "distributed_load": False},
        "axes": {"r": locked(r), "theta": locked(0.0), "phi": locked(0.0)}, "initial": {"r": r},
    })


#: Protruding lengths r (m) of the case-1 study: beam 2's inner end behind the pivot for r < 1.639 m, inside beam 1
#: above.
R_VALUES = (0.5, 1.0, 1.5, 1.8, 2.0)
#: Mode counts (n1, n2) of the generated equations checked against the FEM.
PLANT_COUNTS = ((1, 2), (2, 2))


def clamped_frequencies(r_values=R_VALUES, elements_per_metre: float = 60.0) -> dict:
    """The clamped arm's frequencies (rad/s) by the FEM (``"fem"``, the lowest four) and by the generated equations
    for each of :data:`PLANT_COUNTS` (``"plant"``, V direction), keyed by ``f"{r:g}"``: the first table of
    docs/validation.md's case-1 section (:func:`flexarm.validation.report.case1_frequency_table`)."""
    from ..plant import FlexibleArm

    arm = _clamped_config(1.0, 2, 2).arm
    out: dict = {"r": list(r_values), "elements_per_metre": elements_per_metre, "fem": {}, "plant": {}}
    for r in r_values:
        key = f"{r:g}"
        out["fem"][key] = fem_frequencies(arm, r, 4, elements_per_metre).tolist()
        out["plant"][key] = {
            f"{n1},{n2}": model_frequencies(FlexibleArm.from_config(_clamped_config(r, n1, n2)), r)["V"].tolist()
            for n1, n2 in PLANT_COUNTS}
    return out


def summary(r_values=R_VALUES, elements_per_metre: float = 60.0) -> dict:
    """Every number of docs/validation.md's case-1 section (the clamped arm against the FEM and the closed
    form, the convergence in the mode counts and the two beam-1 shape families), JSON-ready."""
    import dataclasses

    from ..analysis.static import static_deflection
    from ..plant import FlexibleArm
    from .case1_ritz import clamped_arm_frequencies

    arm = _clamped_config(1.0, 2, 2).arm
    clamped = clamped_frequencies(r_values, elements_per_metre)
    out = {"r": list(r_values), "fem": clamped["fem"], "plant": clamped["plant"], "ritz": {}, "families": {},
           "static": {}}
    for r in r_values:
        key = f"{r:g}"
        fem = np.asarray(out["fem"][key])
        out["ritz"][key] = {f"{n1},{n2}": clamped_arm_frequencies(arm, r, n1, n2).tolist()
                            for n1, n2 in ((1, 2), (2, 2), (2, 4), (3, 4), (4, 6))}
        out["families"][key] = {fam: [float(clamped_arm_frequencies(arm, r, n1, 4, fam)[0] / fem[0] - 1)
                                      for n1 in (1, 2, 3, 4)] for fam in ("polynomial", "clamped-free")}
        cfg = _clamped_config(r, 2, 2, gravity=9.81)
        plant = FlexibleArm.from_config(cfg)
        V = plant.tip_deflection(static_deflection(plant, (r, 0.0, 0.0)))[0]
        lumped = FlexibleArm.from_config(
            dataclasses.replace(cfg, model=dataclasses.replace(cfg.model, gravity_on_beam="lumped")))
        Vl = lumped.tip_deflection(static_deflection(lumped, (r, 0.0, 0.0)))[0]
        out["static"][key] = {"closed_form": closed_form_tip_deflection(cfg.arm, r), "model": -V, "lumped": -Vl,
                              "fem": -arm_fem(cfg.arm, r, elements_per_metre).tip_deflection(9.81)}
    return out
