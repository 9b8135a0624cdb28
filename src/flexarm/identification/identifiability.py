"""Which parameters the data cannot separate, why, and what experiment would.

Two parameters whose estimates correlate beyond the threshold (|ρ| > 0.95 by default) move together along a
valley of the cost: the data fix a combination of them, not each.  In logarithms (for positive parameters)
the combination is a product of powers, x_i · x_j^b, read from the pair's information matrix: its stiffest
direction is what the data pin down, with its own standard error; e.g. a ring-down fixes the frequency
ω ∝ √(EI/ρ) and therefore EI/ρ (b = −1), not EI and ρ apart.  A near-singular information matrix (condition
number of its scaled form above 1e10) names the parameters of its weakest direction; a parameter the data do
not depend on at all is named alone.

What separates them is physics: :data:`ADVICE` says, for pairs of kinds of parameters (stiffness, beam mass,
payload, damping, sensor gain, offset, delay, …), which experiment makes them act differently.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["diagnose", "combination", "kind_of", "advice", "ADVICE", "CONDITION_LIMIT"]

#: Condition number of the scaled information matrix beyond which it is treated as singular.
CONDITION_LIMIT = 1e10

_KINDS = {
    "arm.EI": "stiffness", "arm.EI1": "stiffness",
    "arm.rho": "beam mass", "arm.m2": "beam mass", "arm.A2": "beam mass",
    "arm.mp": "payload", "arm.m1": "inner link mass",
    "arm.damping_ratio": "damping",
    "arm.g": "gravity", "arm.L1": "geometry", "arm.L2": "geometry",
    "sensors.strain_gain": "gain", "sensors.accelerometer_gain": "gain", "sensors.strain_half_depth": "gain",
    "feedforward.start": "delay",
}


def kind_of(name: str) -> str:
    """What kind of parameter ``name`` is (``stiffness``, ``beam mass``, ``payload``, ``damping``, ``gain``,
    ``offset``, ``delay``, ``initial state``, ``drive``, …; ``other``)."""
    key = name.split("[", 1)[0]
    if key in _KINDS:
        return _KINDS[key]
    if key.startswith("sensors.") and "offset" in key:
        return "offset"
    if key.startswith("initial."):
        return "initial state"
    if key.startswith("axes."):
        return "drive"
    if key.startswith("servo.") or key.startswith("controller."):
        return "controller"
    return "other"


#: frozenset of two kinds -> the experiment that separates them.
ADVICE = {
    frozenset({"stiffness", "beam mass"}):
        "a telescoping move of r with F_c logged: (m2 + mp) r̈ = F_c weighs the beam (arm.rho) whatever its "
        "stiffness (ring-downs at other extensions do not: the combination each fixes changes too little with r)",
    frozenset({"stiffness", "payload"}):
        "ring-downs at two or more extensions r (the payload's share of the modal mass changes with r, the beam's "
        "stiffness does not), or a move of r with F_c logged, which weighs m2 + mp",
    frozenset({"beam mass", "payload"}):
        "an elevation move with T_c_theta logged at two extensions r: the pivot inertia D(r) weighs the beam and "
        "the payload with different arms (eq. 42), which a move of r alone (m2 + mp) cannot",
    frozenset({"stiffness", "inner link mass"}):
        "an elevation move with T_c_theta logged: beam 1's mass enters the rigid inertia D(r), not the bending",
    frozenset({"stiffness", "gain"}):
        "a static calibration of the sensor (a known load or tip deflection), or the encoders' rigid motion in the "
        "same experiment: the gain scales the gauge's reading, the stiffness its frequency and the deflection",
    frozenset({"payload", "gain"}):
        "a static calibration of the sensor with a known load: a heavier payload and a larger gain both raise the "
        "gauge's reading",
    frozenset({"damping", "gain"}):
        "a longer ring-down: the decay fixes ζ whatever the sensor's gain",
    frozenset({"stiffness", "gravity"}):
        "ring-downs at two elevations θ: gravity's sag and axial force change with θ, the stiffness does not",
    frozenset({"delay", "stiffness"}):
        "efforts with a sharp edge (a step or a short pulse) whose response's timing fixes the delay",
    frozenset({"delay", "payload"}):
        "efforts with a sharp edge (a step or a short pulse): the delay shifts the response, a mass scales it",
}
_BY_KIND = {
    "damping": "a longer ring-down of free vibration after the move: the decay fixes ζ",
    "offset": "a known position at some instant of the record (the arm homed or at an end stop at the start, "
              "initial = 'scenario'): the offset is the reading there minus that position",
    "delay": "efforts with a sharp edge (a step or a short pulse) whose response's timing fixes the delay",
    "initial state": "a record that starts at rest (known initial state), or a longer one in which the initial "
                     "transient is a small part",
    "gain": "a static calibration of the sensor with a known load",
}
_DEFAULT = ("an experiment in which they act differently: another extension r, another axis moved, or another "
            "sensor that sees one of them and not the other")


def advice(a: str, b: str) -> str:
    """The experiment that separates parameters ``a`` and ``b`` (dotted names)."""
    ka, kb = kind_of(a), kind_of(b)
    pair = ADVICE.get(frozenset({ka, kb}))
    if pair:
        return pair
    for k in sorted((ka, kb), key=lambda k: k != "offset"):  # an offset's remedy first: it is the usual culprit
        if k in _BY_KIND:
            return _BY_KIND[k]
    return _DEFAULT


def combination(i, j, x, cov) -> dict | None:
    """The product x_i · x_j^b the data fix best (the stiffest direction of the pair's information in
    logarithms) and its relative standard error: ``{"exponent": b, "relative_error": σ}``; None unless both are
    positive and their covariance finite."""
    xi, xj = float(x[i]), float(x[j])
    if not (xi > 0 and xj > 0):
        return None
    c = cov[np.ix_([i, j], [i, j])] / np.outer([xi, xj], [xi, xj])  # covariance of the logarithms
    if not np.all(np.isfinite(c)):
        return None
    w, V = np.linalg.eigh(c)
    strong = V[:, 0]  # the direction of least variance: what the data pin
    if abs(strong[0]) < 1e-12:
        return None
    return {"exponent": float(strong[1] / strong[0]), "relative_error": math.sqrt(max(w[0], 0.0)) / abs(strong[0])}


def _combination_text(names, i, j, combo) -> str:
    if combo is None:
        return "the data fix a combination of the two, not each"
    b, sd = combo["exponent"], combo["relative_error"]
    if abs(b + 1) < 0.1:
        expr = f"{names[i]}/{names[j]}"
    elif abs(b - 1) < 0.1:
        expr = f"{names[i]}·{names[j]}"
    elif b < 0:
        expr = f"{names[i]}/{names[j]}^{-b:.2g}"
    else:
        expr = f"{names[i]}·{names[j]}^{b:.2g}"
    return f"the data fix {expr} (to ±{100 * sd:.2g} %), not each"


def diagnose(names, x, uncertainty, threshold: float = 0.95, bounds=None) -> list[dict]:
    """The parameters the data cannot separate.

    Parameters
    ----------
    names : sequence of str
        The fitted parameters' dotted names.
    x : array_like
        Their estimates (SI units).
    uncertainty : Uncertainty
        The fit's uncertainty (sensitivity, covariance, correlation, 95 % intervals, condition number).
    threshold : float
        |correlation| beyond which a pair is reported as not separable.
    bounds : sequence of (float, float), optional
        Each parameter's bounds (SI units): a parameter whose 95 % interval is at least as wide as its bounds is
        reported as undetermined (the data say less about it than the bounds the user gave).

    Returns
    -------
    list of dict
        One entry per problem: ``parameters`` (names), ``kind`` ("correlated", "near-singular",
        "insensitive", "undetermined"), ``correlation`` and ``combination`` (for a pair: the exponent b of
        x_i · x_j^b the data fix, and its relative standard error), ``reason`` and ``separating_experiment``,
        in words.
    """
    names = list(names)
    out = []
    flagged = set()
    sens = uncertainty.sensitivity
    top = float(np.max(sens)) if sens.size else 0.0
    for k, s in enumerate(sens):
        if s == 0 or (top > 0 and s < 1e-9 * top):
            out.append({"parameters": [names[k]], "kind": "insensitive",
                        "reason": f"the data do not depend on {names[k]}: no channel changes when it changes",
                        "separating_experiment": _BY_KIND.get(kind_of(names[k]), "a channel that it affects")})
            flagged.add(k)
    corr = uncertainty.correlation
    cov = uncertainty.covariance
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            c = corr[i, j]
            if i in flagged or j in flagged or not np.isfinite(c) or abs(c) <= threshold:
                continue
            combo = combination(i, j, x, cov)
            entry = {"parameters": [names[i], names[j]], "kind": "correlated", "correlation": float(c),
                     "reason": f"their estimates correlate {c:+.4f} (|ρ| > {threshold:g}): "
                               + _combination_text(names, i, j, combo),
                     "separating_experiment": advice(names[i], names[j])}
            if combo is not None:
                entry["combination"] = {"of": [names[i], names[j]], **combo}
            out.append(entry)
    if uncertainty.condition > CONDITION_LIMIT:
        w, V = uncertainty.eigen
        weak = [names[k] for k in np.argsort(-np.abs(V[:, 0])) if abs(V[k, 0]) > 0.2]
        if not any(set(weak) <= set(e["parameters"]) for e in out):
            out.append({"parameters": weak, "kind": "near-singular", "condition": uncertainty.condition,
                        "reason": f"the information matrix is near singular (condition number "
                                  f"{uncertainty.condition:.3g}): one combination of these is not determined",
                        "separating_experiment": advice(weak[0], weak[1]) if len(weak) > 1 else _DEFAULT})
    # A parameter the data barely depend on (an encoder offset when the start is read from that encoder: it moves
    # the start and the reading alike, only gravity's change with the pose tells them apart) can escape both tests
    # above: its correlation with the others then follows the last bits of the data (|rho| 0.994 with one NumPy,
    # 0.797 with another, on the same record), but its interval, far wider than the range it may take, does not.
    if bounds is not None:
        intervals = np.asarray(uncertainty.intervals, dtype=float)
        named = {n for e in out for n in e["parameters"]}
        for k, (lo, hi) in enumerate(bounds):
            width = float(intervals[k, 1] - intervals[k, 0])
            if names[k] in named or not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
                continue
            if not width < hi - lo:  # (a NaN width too)
                out.append({"parameters": [names[k]], "kind": "undetermined",
                            "reason": f"the data leave {names[k]} undetermined: its 95 % interval "
                                      f"[{intervals[k, 0]:.4g}, {intervals[k, 1]:.4g}] is wider than its bounds "
                                      f"[{lo:.4g}, {hi:.4g}] (the data depend on it too little)",
                            "separating_experiment": _BY_KIND.get(kind_of(names[k]), "a channel that it affects")})
    return out
