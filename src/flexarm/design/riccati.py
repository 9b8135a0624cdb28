"""Riccati designs (LQR and the Kalman filter) that say why they have no solution.

A stabilising solution of the LQR's algebraic Riccati equation (continuous: ``lqr``; sampled: ``dlqr``) exists
exactly when (Hautus, e.g. Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, Thm 13.7)

- every mode that does not decay by itself (Re λ ≥ 0; sampled |z| ≥ 1) can be moved by the inputs:
  (A, B) is *stabilisable*, rank [A − λI, B] = n at each such λ, and
- no mode on the stability boundary (Re λ = 0; sampled |z| = 1) is invisible to the weights:
  rank [A − λI; Q^½] = n there.

The Kalman filter is the dual problem (Aᵀ, Cᵀ, W, RN): every mode that does not decay must be seen by the
measurements, and none on the boundary may be free of process noise.  :func:`solve_regulator` and
:func:`solve_estimator` solve with python-control; when the solver fails (SciPy's ``LinAlgError``) or returns
gains that are not finite or a loop that grows, they test these conditions by the rank of those matrices (the
smallest singular value against the largest, A balanced) and raise a :class:`~flexarm.errors.DesignError`
naming the mode (its frequency, and the coordinates it lives in) and the condition it fails.  A solve that
fails although the conditions hold is ill-conditioned weighting (weights spanning many decades): the error
names the weights' spread.  Before either, a refused design whose time scales span more than double precision
resolves (:data:`MAX_FREQUENCY_SPREAD`; the caller measures them, e.g. the beam's modes beside the rigid axes'
poles) says that instead: its rank tests suffer the same rounding, and no weight fixes it.  A design that solves
is kept as it is.
"""

from __future__ import annotations

import math
import warnings

import control
import numpy as np
from scipy import linalg

from ..errors import DesignError
from ..labels import frequency_text
from .design_cache import cached_solution

__all__ = ["solve_regulator", "solve_estimator", "uncontrollable_modes", "unobservable_modes", "riccati_residual",
           "time_scale_spread",
           "RANK_TOL", "BOUNDARY_TOL", "RESIDUAL_TOL", "MAX_FREQUENCY_SPREAD"]

#: Smallest singular value of [A − λI, B] (or [A − λI; Q^½]), A balanced and B's columns of unit norm, relative to
#: the largest, below which the rank counts as deficient.  On the bundled arms (n = 0…4 modes, each axis
#: prescribed in turn) a structurally uncontrollable mode gives < 1e-15 and the most weakly controllable real
#: mode > 1e-9 (the in-plane modes behind a prescribed θ, reached through F_c by the sag): the bound sits between.
RANK_TOL = 1e-11
#: A mode with Re λ > −BOUNDARY_TOL·max(1, |λ|) (sampled: |z| > 1 − BOUNDARY_TOL) does not decay by itself.
BOUNDARY_TOL = 1e-9
#: Largest relative residual of the Riccati equation a solution may leave (the residual's Frobenius norm over the
#: sum of its terms' norms, :func:`riccati_residual`). A backward-stable solver leaves about cond·eps: the shipped
#: designs (base, fast, soft, soft-gear, base-physical, base-case1; lqr and lqg, continuous and sampled at 2 ms)
#: leave 9e-15 to 2.5e-10, measured 2026-12-24; a Kalman filter whose intensities span 1e20, which SciPy returned
#: as "solved", left 1 (a solution of nothing). The bound sits four decades above the first and far below the last.
RESIDUAL_TOL = 1e-6
#: Widest span (fastest / slowest) of a design's time scales that its Riccati solve resolves in double precision.
#: The solvers (and the rank tests above, on eig(A)) work on a backward-stable Schur form of the Hamiltonian, whose
#: eigenvalues (± the closed-loop poles) they find to about eps × its norm, i.e. eps × the fastest mode: relative to
#: the slowest pole that is eps × span.  A kept solution may leave a relative residual of RESIDUAL_TOL; beyond a span
#: of RESIDUAL_TOL / eps (4.5e9) the rounding at the fast modes' scale alone exceeds it at the slow poles, and which
#: of those poles are stable, controllable or seen is a verdict of the round-off.  The bundled scenarios' LQRs span
#: 4 (rigid) to 88 (base: the beam's modes at 37.8 to 438 rad/s, the axes' poles at 4.9 to 85) and 2.8e3 (base-case1,
#: beam 1's modes to 1.4e4 rad/s), measured 2026-12-25 (flexarm.design.lqr._time_scales); an arm of EI = 1e300 N·m²
#: spans 1e150.  A refused design whose span exceeds this says so (:func:`solve_regulator`'s ``scaling``) instead of
#: blaming a mode.
MAX_FREQUENCY_SPREAD = RESIDUAL_TOL / float(np.finfo(float).eps)


def _range_text(omegas) -> str:
    lo, hi = float(np.min(omegas)), float(np.max(omegas))
    return frequency_text(lo) if hi <= lo * (1 + 1e-9) else f"{frequency_text(lo)} to {frequency_text(hi)}"


def time_scale_spread(groups: dict, culprits: str = "") -> str | None:
    """What to say of a design whose time scales span more than :data:`MAX_FREQUENCY_SPREAD`, or None.

    Parameters
    ----------
    groups : dict
        What the frequencies are (e.g. ``"the beam's modal frequencies"``) -> their angular frequencies, rad/s
        (zeros are left out: a rigid-body motion has no time scale; an infinite or NaN one counts as beyond any
        span).
    culprits : str
        The parameters behind the span, appended (``"; arm.EI = 1e+300 N·m² ..."``).

    Returns
    -------
    str or None
        The groups' ranges, rad/s and Hz, and their span as a power of ten, or None when the span is within
        :data:`MAX_FREQUENCY_SPREAD`.
    """
    ranges = {k: np.abs(np.asarray(v, dtype=float).ravel()) for k, v in groups.items()}
    ranges = {k: v[v > 0] for k, v in ranges.items()}
    ranges = {k: v for k, v in ranges.items() if v.size}
    if len(ranges) < 2:
        return None
    every = np.concatenate(list(ranges.values()))
    if np.all(np.isfinite(every)):
        span = float(np.max(every) / np.min(every))
        if not span > MAX_FREQUENCY_SPREAD:
            return None
        differ = f"differ by 10^{math.log10(span):.0f}"
    else:
        differ = "are not all finite"
    parts = [f"{k} ({_range_text(v[np.isfinite(v)]) if np.isfinite(v).any() else 'not finite'})"
             for k, v in ranges.items()]
    return (f"{' and '.join(parts)} {differ}, beyond the {MAX_FREQUENCY_SPREAD:.1e} that a Riccati solve in double "
            f"precision resolves (no weight fixes that){culprits}")


def _not_decaying(lam: complex, discrete: bool) -> bool:
    if discrete:
        return abs(lam) > 1.0 - BOUNDARY_TOL
    return lam.real > -BOUNDARY_TOL * max(1.0, abs(lam))


def _on_boundary(lam: complex, discrete: bool) -> bool:
    if discrete:
        return abs(abs(lam) - 1.0) < BOUNDARY_TOL ** 0.5
    return abs(lam.real) < BOUNDARY_TOL ** 0.5 * max(1.0, abs(lam))


def _frequency(lam: complex, sample_time: float | None) -> tuple[float, float]:
    """(|s| rad/s, Re s 1/s) of a mode; a sampled one through s = ln z / T."""
    s = complex(lam)
    if sample_time is not None:
        s = np.log(s) / sample_time if s != 0 else complex(-np.inf)
    return float(abs(s)), float(s.real)


def _states_of(vector: np.ndarray, names) -> list[str]:
    """The coordinates that carry a (null) vector: those with at least a third of its largest entry, a rate
    counted with its coordinate (``q21`` for q21 and q21_dot)."""
    weight: dict[str, float] = {}
    for name, w in zip(names, np.abs(vector)):
        base = name[:-4] if name.endswith("_dot") else name
        weight[base] = max(weight.get(base, 0.0), float(w))
    top = max(weight.values(), default=0.0)
    return [k for k, w in weight.items() if w >= top / 3.0] if top > 0 else []


def _rank_deficient_modes(A, other, stack: str, discrete: bool, boundary_only: bool, names, sample_time):
    """Modes λ of A (one per conjugate pair, repeated ones once) where [A − λI, other] (``stack`` "columns":
    controllability) or [A − λI; other] ("rows": observability) loses rank.

    A is balanced first (a diagonal similarity, :func:`scipy.linalg.matrix_balance`): the arm's states span
    many decades (positions, rates, stiff modes), and the rank is judged in coordinates where A's rows and
    columns have comparable norms, and each column of B (row of C) is scaled to unit norm.  ``boundary_only``:
    only modes on the stability boundary, else every mode that does not decay."""
    _, (scale, _) = linalg.matrix_balance(A, permute=False, separate=True)
    Ab = A * (1.0 / scale)[:, None] * scale[None, :]
    other = other / scale[:, None] if stack == "columns" else other * scale[None, :]
    # each input (measurement) counted by its direction only: its size (a weight) cannot make a mode reachable
    axis = 0 if stack == "columns" else 1
    size = np.linalg.norm(other, axis=axis, keepdims=True)
    other = np.divide(other, size, out=np.zeros_like(other), where=size > 0)
    n = A.shape[0]
    found, seen = [], []
    for value in linalg.eigvals(A):
        if value.imag < 0:
            continue  # its conjugate stands for the pair
        if not (_on_boundary(value, discrete) if boundary_only else _not_decaying(value, discrete)):
            continue
        if any(abs(value - s) <= 1e-6 * max(1.0, abs(s)) for s in seen):
            continue  # a repeated eigenvalue: tested once
        seen.append(value)
        shifted = Ab - value * np.eye(n)
        M = np.hstack([shifted, other]) if stack == "columns" else np.vstack([shifted, other])
        U, sv, Vh = linalg.svd(M)
        if sv[n - 1] <= RANK_TOL * max(float(sv[0]), 1e-300):
            null = U[:, n - 1] if stack == "columns" else Vh[n - 1].conj()
            omega, real = _frequency(value, sample_time)
            found.append({"omega": omega, "hz": omega / (2 * np.pi), "real": real,
                          "states": _states_of(null, names)})
    return sorted(found, key=lambda m: m["omega"])


def uncontrollable_modes(A, B, names, discrete: bool = False, boundary_only: bool = False,
                         sample_time: float | None = None) -> list[dict]:
    """The modes of A that the inputs B cannot move and that do not decay (``boundary_only``: on the stability
    boundary only); each ``{"omega" rad/s, "hz", "real" 1/s, "states"}``."""
    return _rank_deficient_modes(np.asarray(A, float), np.asarray(B, float), "columns", discrete, boundary_only,
                                 names, sample_time)


def unobservable_modes(A, C, names, discrete: bool = False, boundary_only: bool = False,
                       sample_time: float | None = None) -> list[dict]:
    """The modes of A that y = C x does not see and that do not decay (``boundary_only``: on the boundary)."""
    return _rank_deficient_modes(np.asarray(A, float), np.asarray(C, float), "rows", discrete, boundary_only,
                                 names, sample_time)


def _psd_root(M) -> np.ndarray:
    """A square root R of a symmetric positive semi-definite M (Rᵀ R = M)."""
    d, U = linalg.eigh(0.5 * (M + M.T))
    return (U * np.sqrt(np.clip(d, 0.0, None))).T


def _listed(modes) -> str:
    parts = []
    for m in modes:
        where = (f"{m['omega']:.4g} rad/s ({m['hz']:.4g} Hz)" if m["omega"] > 0
                 else "0 rad/s (a rigid-body motion or an integrator)")
        parts.append(f"{where} in {', '.join(m['states']) or 'the states'}")
    return "; ".join(parts)


def _spread(weights: dict) -> str:
    positive = {k: v for k, v in weights.items() if np.isfinite(v) and v > 0}
    if len(positive) < 2:
        return ""
    hi = max(positive, key=positive.get)
    lo = min(positive, key=positive.get)
    return (f"; the weights span {positive[hi] / positive[lo]:.1e} (the largest {hi} = {positive[hi]:.4g}, the "
            f"smallest {lo} = {positive[lo]:.4g}): narrow that spread")


def _bad_poles(gain, poles, discrete: bool) -> str:
    """"growing" or "not finite" for an unusable solution, "boundary" when some closed-loop pole sits on the
    stability boundary (acceptable only for a mode the weights leave alone), "" when it stabilises."""
    gain, poles = np.asarray(gain), np.asarray(poles)
    if not (np.all(np.isfinite(gain)) and np.all(np.isfinite(poles))):
        return "not finite"
    if any(_not_decaying(p, discrete) and not _on_boundary(p, discrete) for p in poles):
        return "growing"
    return "boundary" if any(_on_boundary(p, discrete) for p in poles) else ""


def _solver_message(exc: Exception) -> str:
    text = str(exc)
    return "the problem is very ill-conditioned" if "ill-conditioned" in text else text.split(";")[0][:200]


def _same_mode(m, others) -> bool:
    return any(abs(m["omega"] - o["omega"]) <= 1e-6 * max(1.0, o["omega"]) for o in others)


def _obstacle(stuck, unseen, solved: bool, stuck_text: str, unseen_text: str) -> str | None:
    """The reason a design has no stabilising solution, from its modes that cannot be moved (``stuck``) and its
    undamped modes that the cost does not see (``unseen``).  A stuck mode that the cost does not see either is
    no obstacle (the design leaves it alone: it costs nothing); an unseen one is one only when the solver
    failed (``solved`` False)."""
    stuck_seen = [m for m in stuck if not _same_mode(m, unseen)]
    if stuck_seen:
        return f"{stuck_text}: {_listed(stuck_seen)}"
    if unseen and not solved:
        return f"{unseen_text}: {_listed(unseen)}"
    return None


def _regulator_obstacle(A, B, Q, names, discrete, sample_time, hint, solved: bool) -> str | None:
    """Why (A, B, Q) has no stabilising LQR solution, if a mode is to blame (the module docstring's conditions)."""
    stuck = uncontrollable_modes(A, B, names, discrete=discrete, sample_time=sample_time)
    unseen = unobservable_modes(A, _psd_root(Q), names, discrete=discrete, boundary_only=True, sample_time=sample_time)
    why = _obstacle(stuck, unseen, solved,
                    f"modes that no input moves and that do not decay by themselves (uncontrollable, "
                    f"{'|z| >= 1' if discrete else 'Re s >= 0'})",
                    "undamped modes that the weights do not penalize (Q does not see them)")
    if why is None:
        return None
    if why.startswith("undamped"):
        return why + "; give a finite scale to a state they move (lqr.*_scale)"
    return why + hint


def _estimator_obstacle(A, C, F, names, discrete, sample_time, solved: bool) -> str | None:
    """Why the Kalman filter of (A, C, W = F Fᵀ) has no stabilising solution, if a mode is to blame."""
    blind = unobservable_modes(A, C, names, discrete=discrete, sample_time=sample_time)
    quiet = uncontrollable_modes(A, F, names, discrete=discrete, boundary_only=True, sample_time=sample_time)
    return _obstacle(blind, quiet, solved, "modes that the measurements do not see and that do not decay by "
                     "themselves", "undamped modes that no process disturbance excites (the filter would never "
                     "correct them)")


def riccati_residual(kind: str, matrices: dict, X) -> float:
    """Relative residual of the algebraic Riccati equation that ``X`` solves: ‖residual‖ / Σ ‖term‖ (Frobenius).

    ``kind`` is the design: ``"lqr"`` (AᵀX + XA − XBR⁻¹BᵀX + Q = 0), ``"lqe"`` (AX + XAᵀ − XCᵀRN⁻¹CX + W = 0),
    ``"dlqr"`` (AᵀXA − X − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q = 0) or ``"dlqe"`` (its dual in A, C, W, RN); ``matrices``
    holds A, B, Q, R (regulator) or A, C, W, RN (estimator). 0 for an exact solution; 1 for one of nothing.
    """
    A, X = np.asarray(matrices["A"], dtype=float), np.asarray(X, dtype=float)
    regulator = kind in ("lqr", "dlqr")
    At, Bt = (A.T, np.asarray(matrices["B"], dtype=float)) if regulator else (A, np.asarray(matrices["C"], float).T)
    Q = np.asarray(matrices["Q" if regulator else "W"], dtype=float)
    R = np.asarray(matrices["R" if regulator else "RN"], dtype=float)
    if kind in ("lqr", "lqe"):
        terms = [At @ X, X @ At.T, X @ Bt @ np.linalg.solve(R, Bt.T @ X), Q]
        residual = terms[0] + terms[1] - terms[2] + terms[3]
    else:
        G = At @ X @ Bt
        terms = [At @ X @ At.T, X, G @ np.linalg.solve(R + Bt.T @ X @ Bt, G.T), Q]
        residual = terms[0] - terms[1] - terms[2] + terms[3]
    scale = sum(float(np.linalg.norm(t)) for t in terms)
    return float(np.linalg.norm(residual)) / scale if scale > 0 else 0.0


def _solve(what, kind, matrices, compute, discrete, diagnose, weights, equation: str, scaling=None) -> tuple:
    """``compute()`` through the design cache; a failed or unusable solution diagnosed (``diagnose(solved)``:
    the reason as text, or None) and refused with a :class:`DesignError`. ``equation`` is the Riccati equation's
    kind for :func:`riccati_residual` (the cache's ``kind`` may name a variant); ``scaling()``, asked only of a
    refused design, says (as text, or None) that its time scales span more than double precision resolves.

    The warnings of the solve and of the diagnosis are held back: a solution that is kept shows them as they
    came; a refused one drops the numerical ones (RuntimeWarning, SciPy's LinAlgWarning: "QZ iteration failed",
    "overflow encountered" on an arm of EI = 1e300), which said in library terms what the refusal says."""
    held: list = []
    try:
        with warnings.catch_warnings(record=True) as held:
            warnings.simplefilter("always")
            solution = _solved(what, kind, matrices, compute, discrete, diagnose, weights, equation, scaling)
    except DesignError:
        _show([w for w in held if not issubclass(w.category, RuntimeWarning)])
        raise
    except BaseException:
        _show(held)
        raise
    _show(held)
    return solution


def _show(held) -> None:
    """Issue the warnings caught by ``warnings.catch_warnings(record=True)`` again, as they came."""
    for w in held:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno, source=w.source)


def _solved(what, kind, matrices, compute, discrete, diagnose, weights, equation: str, scaling=None) -> tuple:
    """:func:`_solve` without its handling of the warnings."""
    message = "SciPy: the solution is not finite or does not stabilise"
    try:
        gain, X, poles = cached_solution(kind, matrices, compute)
    except (np.linalg.LinAlgError, ValueError) as exc:  # the Riccati solver's own failure, diagnosed below
        solved, message = False, f"SciPy: {_solver_message(exc)}"
    else:
        verdict = _bad_poles(gain, poles, discrete)
        residual = riccati_residual(equation, matrices, X) if not verdict or verdict == "boundary" else 0.0
        if not residual <= RESIDUAL_TOL:  # a "solution" that does not solve the equation (ill-conditioned weights)
            verdict, message = "unsolved", (f"its solution leaves a relative residual of {residual:.1e} "
                                            f"(at most {RESIDUAL_TOL:g} for a solution)")
        if not verdict:
            return gain, X, poles
        solved = verdict == "boundary"
        if solved and diagnose(True) is None:  # the poles on the boundary are modes the cost leaves alone
            return gain, X, poles
    # a problem whose time scales span beyond double precision: no mode is to blame (their tests suffer the same
    # rounding) and no weight fixes it, so the scales are named, not a mode or the weights
    badly_scaled = scaling() if scaling is not None else None
    if badly_scaled:
        raise DesignError(f"{what} cannot be solved in double precision: {badly_scaled}")
    obstacle = diagnose(solved)
    if obstacle:
        raise DesignError(f"{what} has no stabilising solution: {obstacle}")
    raise DesignError(f"{what}: the Riccati equation could not be solved to working precision ({message})"
                      f"{_spread(weights or {})}")


def solve_regulator(what: str, A, B, Q, R, names, *, sample_time: float | None = None, weights: dict | None = None,
                    hint: str = "", cache_kind: str | None = None, scaling=None) -> tuple:
    """(K, S, closed-loop poles) of the LQR u = −K x for (A, B, Q, R): python-control ``lqr`` (``dlqr`` for a
    sample time), cached on the matrices (:func:`~flexarm.design.design_cache.cached_solution`).

    The conditions are tested when the solver fails or returns an unusable solution (a closed-loop pole on the
    stability boundary is accepted for a mode the weights do not see: the design leaves it where it is, as
    asked).

    Parameters
    ----------
    what : str
        The design, as the message names it (``"controller.type = 'lqr': the LQR"``).
    names : list of str
        State names (x's entries), to name a mode.
    weights : dict, optional
        Parameter name -> value of the weights behind Q and R, named when the solve is ill-conditioned.
    hint : str
        What to change, appended to a message about an uncontrollable mode (e.g. an input that moves nothing).
    scaling : callable, optional
        ``scaling()`` -> str or None, asked only when the design is refused: the text that says the problem's time
        scales span more than :data:`MAX_FREQUENCY_SPREAD` (and the parameters behind them), which replaces the
        modes' diagnosis; None when they do not (e.g. :func:`time_scale_spread`).

    Raises
    ------
    DesignError
        When no stabilising solution exists (the mode and the condition named) or the solve fails.
    """
    discrete = sample_time is not None
    solver = control.dlqr if discrete else control.lqr
    return _solve(what, cache_kind or ("dlqr" if discrete else "lqr"), {"A": A, "B": B, "Q": Q, "R": R},
                  lambda: solver(A, B, Q, R), discrete,
                  lambda solved: _regulator_obstacle(A, B, Q, names, discrete, sample_time, hint, solved), weights,
                  "dlqr" if discrete else "lqr", scaling)


def solve_estimator(what: str, A, C, W, RN, names, *, sample_time: float | None = None, weights: dict | None = None,
                    disturbance_input=None, cache_kind: str | None = None, scaling=None) -> tuple:
    """(L, P, estimator poles) of the steady-state Kalman filter for x' = A x + w, y = C x + v with
    E[w wᵀ] = W, E[v vᵀ] = RN: python-control ``lqe`` (``dlqe`` for a sample time), cached on the matrices.

    ``disturbance_input`` F (W = F Fᵀ, e.g. G QN^½) is where the process disturbances enter, for the test that
    each undamped mode is excited (default: a square root of W, which loses the small disturbances beside
    large ones).  As for :func:`solve_regulator`, the conditions are tested when the solve fails, and
    ``scaling()`` (optional, asked only of a refused design) says that the problem's time scales span more than
    :data:`MAX_FREQUENCY_SPREAD`, which then replaces the modes' diagnosis.

    Raises
    ------
    DesignError
        When no stabilising solution exists or the solve fails (see the module docstring).
    """
    discrete = sample_time is not None
    n = np.asarray(A).shape[0]
    solver = control.dlqe if discrete else control.lqe
    F = _psd_root(W).T if disturbance_input is None else np.asarray(disturbance_input, float)
    return _solve(what, cache_kind or ("dlqe" if discrete else "lqe"), {"A": A, "C": C, "W": W, "RN": RN},
                  lambda: solver(A, np.eye(n), C, W, RN), discrete,
                  lambda solved: _estimator_obstacle(A, C, F, names, discrete, sample_time, solved), weights,
                  "dlqe" if discrete else "lqe", scaling)
