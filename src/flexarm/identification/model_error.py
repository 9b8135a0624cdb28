"""How far the fitted model's truncation biases the estimates: the same fit with one assumed mode more.

A residual at the noise is not proof that the model is right, and a model that misses part of the arm (fewer
assumed modes than the arm has) biases the estimates by the same amount in every noise seed: that is not noise,
and no covariance of the noise, Gauss–Newton or sandwich, can cover it.  What measures it is the model itself
made richer: the experiments fitted again with ``modes.n + 1`` assumed modes per direction (the per-mode lists
extended: a new mode's damping ratio that of the highest one, its initial coordinates zero).  The refit starts
at the estimate and takes Gauss–Newton steps with the fit's own Jacobian (the sensitivities of an n-mode and an
(n+1)-mode model to EI, the payload, ζ differ by second-order terms): a run of the richer model per experiment
and step, at most :data:`MAX_STEPS` steps, not a new fit.

The decision is the data's.  The data show a model error when the richer model explains them better (a drop of
χ² above the 99 % point of χ²(p), p the fitted parameters: a likelihood-ratio test of the two models) or when
a channel's residual is not the noise (not white, or off its level: :func:`~flexarm.identification.noise.
residual_check`).  Then the estimate of the fitted model is taken to be biased by up to about the shift
d = x_{n+1} − x_n (the change with one mode more is the a-posteriori estimate of a truncation's error, as in a
convergence study), and d enters each standard error as a model uncertainty added in quadrature (GUM, a type
B component): SE = √(SE_noise² + d²), interval x ± t · SE.  Otherwise (a white residual at the noise, and no
better fit with one mode more) the shift is reported and left out.  Each test alone misses cases: a richer
model need not fit better at once (assumed modes converge unevenly: on the base move with n = 4 in the data,
n = 3 fits a little worse than n = 2, yet moves EI towards the truth), and a residual can look white.  The
report says which applied, with the numbers.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .noise import NOISE_BAND
from .runs import RunFailed

__all__ = ["richer_overrides", "model_order_check", "model_error_record", "MAX_STEPS", "LEVEL"]

#: Gauss–Newton steps of the richer model's refit at most.
MAX_STEPS = 3
#: Level of the test that the richer model explains the data better: Δχ² above the χ²(p) quantile at this level.
LEVEL = 0.99


def richer_overrides(config) -> list[str]:
    """``--set`` overrides that give ``config`` one assumed mode more per direction (its per-mode lists
    extended: the highest mode's damping ratio, zero initial modal coordinates).

    Raises
    ------
    ParameterError
        If the model has the most modes flexarm allows.
    """
    from ..parameters.model import MAX_MODES

    n = int(config.modes.n)
    if n >= MAX_MODES:
        raise ParameterError(f"modes.n = {n} is the most flexarm allows ({MAX_MODES}): no richer model to compare")
    out = [f"modes.n={n + 1}"]
    zeta = config.arm.damping_ratio
    if isinstance(zeta, (tuple, list)):
        items = [float(z) for z in zeta]
        items.append(items[-1])
        out.append(f"arm.damping_ratio=[{', '.join(repr(z) for z in items)}]")
    for name in ("q1", "q2", "q1_dot", "q2_dot"):
        value = getattr(config.initial, name)
        if value:
            out.append(f"initial.{name}=[{', '.join(repr(float(v)) for v in value)}, 0.0]")
    return out


def _richer(config):
    from ..parameters import apply_overrides

    return apply_overrides(config, richer_overrides(config))


def model_order_check(problem, x, J, v) -> dict:
    """The fit of ``problem`` repeated with one assumed mode more, from its estimate ``x`` (residual vector
    ``v``, Jacobian ``J``): the richer model's estimate, the shift, the χ² of both, and whether the richer
    model explains the data better (then the shift is a model error of the estimate).

    Returns
    -------
    dict
        ``done`` (False with ``reason`` when it could not be made), ``modes`` (fitted, richer), ``values``
        (the richer model's estimate), ``shift`` (richer − fitted, per parameter), ``chi2`` and
        ``chi2_richer``, ``delta_chi2`` (fitted − richer), ``threshold``, ``richer_fits_better``, ``steps``,
        ``runs``, and ``channels`` (per experiment/channel, the richer model's rms residual over the noise).
    """
    from scipy import stats

    x = np.asarray(x, dtype=float)
    p = x.size
    modes = [int(e.base.modes.n) for e in problem.experiments]
    threshold = float(stats.chi2.ppf(LEVEL, p))
    out: dict = {"done": False, "modes": {"fitted": modes, "richer": [n + 1 for n in modes]},
                 "threshold": threshold, "level": LEVEL}
    runs_before = problem.runs.runs

    def evaluate(values):
        configs = [_richer(e.config(values)) for e in problem.experiments]
        results = problem.runs.run(configs, parallel=len(configs) > 1,
                                   labels=[f"experiment {e.name!r} with one mode more" for e in problem.experiments])
        residuals = [e.residuals(r, c) for e, r, c in zip(problem.experiments, results, configs)]
        return residuals, np.concatenate([e.weighted(res) for e, res in zip(problem.experiments, residuals)])

    try:
        residuals, w = evaluate(x)
    except (ParameterError, RunFailed) as exc:
        out["reason"] = f"the richer model could not be run: {exc}"
        return out
    chi2 = float(v @ v)
    best_x, best_res, best_w = x, residuals, w
    steps = 0
    for _ in range(MAX_STEPS):
        step, *_ = np.linalg.lstsq(J, -best_w, rcond=1e-12)
        trial = np.clip(best_x + step, problem.lower, problem.upper)
        try:
            res_t, w_t = evaluate(trial)
        except (ParameterError, RunFailed):
            break
        gain = float(best_w @ best_w) - float(w_t @ w_t)
        if gain <= 0:
            break
        steps += 1
        best_x, best_res, best_w = trial, res_t, w_t
        if gain < 0.01:  # converged: a hundredth of a unit of χ², far below the test's threshold
            break
    chi2_richer = float(best_w @ best_w)
    delta = chi2 - chi2_richer
    channels = []
    for e, res in zip(problem.experiments, best_res):
        for name in e.channel_names:
            rms = float(np.sqrt(np.mean(res[name] ** 2)))
            channels.append({"experiment": e.name, "channel": name, "rms_over_noise": rms / e.sigma[name]})
    out.update(done=True, values=[float(a) for a in best_x], shift=[float(a) for a in best_x - x],
               chi2=chi2, chi2_richer=chi2_richer, delta_chi2=delta,
               richer_fits_better=bool(delta > threshold), steps=steps,
               runs=problem.runs.runs - runs_before, channels=channels)
    return out


def model_error_record(check: dict, names, x, se_noise, t_factor: float, channels) -> dict:
    """What the report says of the model error: ``check`` (:func:`model_order_check`) turned into each
    parameter's model error (the shift where the richer model explains the data better, else 0), the combined
    standard errors and 95 % intervals, and a ``statement`` in words; ``channels`` are the fit's residual checks
    (:func:`~flexarm.identification.noise.residual_check` per channel)."""
    x = np.asarray(x, dtype=float)
    se_noise = np.asarray(se_noise, dtype=float)
    misfit = [f"{c['channel']} (rms {c['rms_over_noise']:.2f} × the noise{'' if c['white'] else ', not white'})"
              for c in channels if not (c["white"] and c["at_noise_level"])]
    residual_words = ("the residual shows a misfit: " + ", ".join(misfit) if misfit else
                      "the residual looks like the noise (at its level, white)")
    out = dict(check)
    if not check.get("done"):
        included = np.zeros_like(x, dtype=bool)
        shift = np.zeros_like(x)
        out["statement"] = (f"The intervals reflect the noise only; {residual_words}. The model's truncation was "
                            f"not checked ({check.get('reason', 'not asked')}).")
    else:
        shift = np.asarray(check["shift"], dtype=float)
        better = bool(check["richer_fits_better"])
        shows = better or bool(misfit)
        included = np.full(x.shape, shows)
        n, n1 = check["modes"]["fitted"][0], check["modes"]["richer"][0]
        moves = ", ".join(f"{name} by {d:+.3g} ({abs(d) / s:.2g} noise standard errors)" if s > 0 and np.isfinite(s)
                          else f"{name} by {d:+.3g}" for name, d, s in zip(names, shift, se_noise))
        chi = f"χ² {check['chi2']:.6g} → {check['chi2_richer']:.6g}"
        fits = (f"the data are explained better ({chi}, a drop above {check['threshold']:.3g}, the "
                f"{100 * check['level']:.0f} % point of χ²({x.size}))" if better else
                f"the data are explained no better ({chi}; a drop above {check['threshold']:.3g} would say so)")
        if shows:
            still = [f"{c['channel']} {c['rms_over_noise']:.2f}" for c in check["channels"]
                     if c["rms_over_noise"] > NOISE_BAND[1]]
            advice = (f" Consider modes.n = {n1} or more for this arm." if better else
                      " If the misfit is not the model's truncation (friction, a sensor's model, the stated noise), "
                      "the intervals may still be too narrow for it.")
            if still:
                advice += (f" With modes.n = {n1} the residual is still above the noise ({', '.join(still)} × the "
                           f"noise): try modes.n = {n1 + 1} as well.")
            out["statement"] = (f"The noise alone gives the intervals marked 'noise only'; {residual_words}. "
                                f"Fitted with modes.n = {n1} {fits}, and the estimates move: {moves}. So the "
                                f"{n}-mode estimates carry a model error (the truncation's bias, not noise) of up "
                                f"to about that much: each standard error and 95 % interval includes it (added in "
                                f"quadrature).{advice}")
        else:
            out["statement"] = (f"The intervals reflect the noise; {residual_words}, and fitted with modes.n = {n1} "
                                f"{fits}: no sign of a model error in the {n}-mode estimates (with one mode more "
                                f"they would move: {moves}).")
    model = np.where(included, np.abs(shift), 0.0)
    se = np.sqrt(se_noise**2 + model**2)
    out["model_error"] = [float(m) for m in model]
    out["included"] = [bool(i) for i in included]
    out["standard_errors"] = se
    out["intervals"] = np.column_stack([x - t_factor * se, x + t_factor * se])
    return out
