"""How far the fitted model's truncation biases the estimates: an order-convergence study of the fit.

A residual at the noise is not proof that the model is right, and a model that misses part of the arm (fewer
assumed modes than the arm has) biases the estimates by the same amount in every noise seed: that is not noise,
and no covariance of the noise, Gauss–Newton or sandwich, can cover it.  What measures it is the model itself
made richer, as in a convergence study of a discretisation: the experiments fitted again with ``modes.n + 1``,
``modes.n + 2``, … assumed modes per direction (the per-mode lists extended: a new mode's damping ratio that of
the highest one, its initial coordinates zero), each order from the previous order's estimate, by Gauss–Newton
steps with the fit's own Jacobian (the sensitivities of an n-mode and a richer model to EI, the payload, ζ
differ by second-order terms; a step that does not lower χ² is halved, at most twice, and where even that does
not go downhill the richer model's own Jacobian is taken, once): a run of the richer model per experiment and
step, at most :data:`MAX_STEPS` steps per order, not a new fit.  The study goes ``fit.model_error_orders`` orders beyond n at most (default 2)
and stops earlier once an order moves no estimate by more than its noise standard error from the order before
(from the second order on: assumed modes converge unevenly, and one order that does not move proves nothing).

The decision is the data's.  The data show a model error when a richer model explains them better (a drop of
χ² above the 99 % point of χ²(p), p the fitted parameters: a likelihood-ratio test of the two models) or when
a channel's residual is not the noise (not white, or off its level: :func:`~flexarm.identification.noise.
residual_check`).  Then each estimate of the fitted model is taken to be biased by up to the largest shift
d = max_k |x_{n+k} − x_n| over the orders studied (the a-posteriori estimate of a truncation's error; the
largest, not the last, because the estimates need not converge monotonically — on the suite's short ring-down
with n = 4 in the data n = 3 overshoots n = 4 — and not the first, because one order may go only part of the
way — on the 10 s base move n = 3 moves EI about half as far as n = 4), and d enters each standard error as a
model uncertainty added in quadrature (GUM, a type B component): SE = √(SE_noise² + d²), interval x ± t · SE.
Otherwise (a white residual at the noise, and no better fit with more modes) the shifts are reported and left
out.  Each test alone misses cases: a richer model need not fit better at once (on the base move with n = 4 in
the data, n = 3 fits a little worse than n = 2), and a residual can look white.  The report says which
applied, with the numbers, and whether the study converged (when it did not, d may fall short of the bias).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .noise import NOISE_BAND
from .runs import RunFailed

__all__ = ["richer_overrides", "model_order_check", "model_error_record", "MAX_STEPS", "LEVEL"]

#: Gauss–Newton steps of a richer model's refit at most (per order).
MAX_STEPS = 3
#: Level of the test that a richer model explains the data better: Δχ² above the χ²(p) quantile at this level.
LEVEL = 0.99


def richer_overrides(config, extra: int = 1) -> list[str]:
    """``--set`` overrides that give ``config`` ``extra`` assumed modes more per direction (its per-mode lists
    extended: the highest mode's damping ratio, zero initial modal coordinates).

    Raises
    ------
    ParameterError
        If that is more modes than flexarm allows.
    """
    from ..parameters.model import MAX_MODES

    n = int(config.modes.n)
    if n + extra > MAX_MODES:
        raise ParameterError(f"modes.n = {n} + {extra} is more than flexarm allows ({MAX_MODES}): no richer model "
                             "to compare")
    out = [f"modes.n={n + extra}"]
    zeta = config.arm.damping_ratio
    if isinstance(zeta, (tuple, list)):
        items = [float(z) for z in zeta]
        items.extend([items[-1]] * extra)
        out.append(f"arm.damping_ratio=[{', '.join(repr(z) for z in items)}]")
    for name in ("q1", "q2", "q1_dot", "q2_dot"):
        value = getattr(config.initial, name)
        if value:
            out.append(f"initial.{name}=[{', '.join(repr(float(v)) for v in list(value) + [0.0] * extra)}]")
    return out


def _richer(config, extra: int):
    from ..parameters import apply_overrides

    return apply_overrides(config, richer_overrides(config, extra))


def _refit(problem, J, start, extra: int):
    """Gauss–Newton steps of the model with ``extra`` modes more from ``start``: (estimate, residuals per
    experiment, weighted residual vector, steps, whether the richer model's own Jacobian was needed)."""

    def evaluate(values):
        configs = [_richer(e.config(values), extra) for e in problem.experiments]
        results = problem.runs.run(configs, parallel=len(configs) > 1,
                                   labels=[f"experiment {e.name!r} with {extra} mode(s) more"
                                           for e in problem.experiments])
        residuals = [e.residuals(r, c) for e, r, c in zip(problem.experiments, results, configs)]
        return residuals, np.concatenate([e.weighted(res) for e, res in zip(problem.experiments, residuals)])

    def own_jacobian(x, w):
        """The richer model's Jacobian at ``x`` (forward differences, the fit's steps), or None."""
        h = problem.steps(x)
        configs, labels = [], []
        for j in range(x.size):
            xj = x.copy()
            xj[j] += h[j]
            configs += [_richer(e.config(xj), extra) for e in problem.experiments]
            labels += [f"experiment {e.name!r} with {extra} mode(s) more, {problem.names[j]} perturbed"
                       for e in problem.experiments]
        results = problem.runs.run(configs, parallel=problem.parallel_jacobian, labels=labels, strict=False)
        if any(r is None for r in results):
            return None
        ne = len(problem.experiments)
        out = np.empty((w.size, x.size))
        for j in range(x.size):
            chunk, cfgs = results[j * ne:(j + 1) * ne], configs[j * ne:(j + 1) * ne]
            wj = np.concatenate([e.weighted(e.residuals(r, c)) for e, r, c in zip(problem.experiments, chunk, cfgs)])
            out[:, j] = (wj - w) / h[j]
        return out

    best_res, best_w = evaluate(start)
    best_x, steps, jac, refreshed = np.asarray(start, dtype=float), 0, J, False
    while steps < MAX_STEPS:
        step, *_ = np.linalg.lstsq(jac, -best_w, rcond=1e-12)
        # a step that does not lower χ² is halved, at most twice
        for fraction in (1.0, 0.5, 0.25):
            trial = np.clip(best_x + fraction * step, problem.lower, problem.upper)
            try:
                res_t, w_t = evaluate(trial)
            except (ParameterError, RunFailed):
                continue
            gain = float(best_w @ best_w) - float(w_t @ w_t)
            if gain > 0:
                break
        else:
            # the fitted model's Jacobian does not point downhill for the richer model (on the 10 s base move the
            # n = 4 model's from n = 3's estimate, in 4 of 20 seeds): once, the richer model's own Jacobian
            if refreshed:
                break
            refreshed = True
            try:
                jac = own_jacobian(best_x, best_w)
            except (ParameterError, RunFailed):
                jac = None
            if jac is None:
                break
            continue
        steps += 1
        best_x, best_res, best_w = trial, res_t, w_t
        if gain < 0.01:  # converged: a hundredth of a unit of χ², far below the test's threshold
            break
    return best_x, best_res, best_w, steps, refreshed


def model_order_check(problem, x, J, v, se_noise=None, orders: int = 2) -> dict:
    """The order-convergence study of the fit of ``problem``: the fit repeated with 1, 2, … ``orders`` assumed
    modes more, each from the previous order's estimate (the first from the estimate ``x``; residual vector
    ``v``, Jacobian ``J``), stopping once an order (the second or later) moves no estimate by more than its
    noise standard error ``se_noise`` from the order before.

    Returns
    -------
    dict
        ``done`` (False with ``reason`` when not even the first richer model could be run), ``modes`` (fitted,
        and the richer orders studied), ``orders`` (per order: ``modes``, ``values``, ``shift`` from the fitted
        estimate, ``step`` from the order before and ``step_over_se`` (its largest ratio to the noise standard
        error), ``chi2``, ``delta_chi2`` (fitted − this order), ``richer_fits_better``, ``steps``, ``runs``),
        ``values`` and ``shift`` (the last order's), ``largest_shift`` (per parameter, the shift of largest size
        over the orders, signed), ``converged`` (whether the last order stopped moving), ``stopped`` (why the
        study ended), ``chi2`` and ``chi2_richer`` (the last order's), ``delta_chi2`` (the largest drop),
        ``threshold``, ``richer_fits_better`` (any order), ``best_modes`` (the order of lowest χ²), ``steps``,
        ``runs``, and ``channels`` (per experiment/channel, the last order's rms residual over the noise).
    """
    from scipy import stats

    x = np.asarray(x, dtype=float)
    p = x.size
    se = np.full(p, np.inf) if se_noise is None else np.asarray(se_noise, dtype=float)
    modes = [int(e.base.modes.n) for e in problem.experiments]
    threshold = float(stats.chi2.ppf(LEVEL, p))
    out: dict = {"done": False, "modes": {"fitted": modes, "richer": []}, "threshold": threshold, "level": LEVEL,
                 "orders": [], "max_orders": int(orders)}
    runs_before = problem.runs.runs
    chi2 = float(v @ v)
    previous, last_res, converged = x, None, False
    stopped = f"fit.model_error_orders = {orders} orders studied"
    for extra in range(1, int(orders) + 1):
        runs_order = problem.runs.runs
        try:
            best_x, best_res, best_w, steps, refreshed = _refit(problem, J, previous, extra)
        except (ParameterError, RunFailed) as exc:
            if extra == 1:
                out["reason"] = f"the richer model could not be run: {exc}"
                return out
            stopped = f"modes.n + {extra} could not be run: {exc}"
            break
        step = best_x - previous
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(se > 0, np.abs(step) / se, np.inf)
        chi2_k = float(best_w @ best_w)
        out["orders"].append({"modes": [n + extra for n in modes], "values": [float(a) for a in best_x],
                              "shift": [float(a) for a in best_x - x], "step": [float(a) for a in step],
                              "step_over_se": float(np.max(ratio)), "chi2": chi2_k, "delta_chi2": chi2 - chi2_k,
                              "richer_fits_better": bool(chi2 - chi2_k > threshold), "steps": steps,
                              "own_jacobian": refreshed, "runs": problem.runs.runs - runs_order})
        out["modes"]["richer"].append(modes[0] + extra)
        previous, last_res = best_x, best_res
        if extra >= 2 and bool(np.all(np.abs(step) <= se)):
            converged = True
            stopped = (f"modes.n = {modes[0] + extra} moved no estimate by more than its noise standard error from "
                       f"modes.n = {modes[0] + extra - 1}")
            break
    shifts = np.array([o["shift"] for o in out["orders"]])
    largest = shifts[np.argmax(np.abs(shifts), axis=0), np.arange(p)]
    last = out["orders"][-1]
    best = min(out["orders"], key=lambda o: o["chi2"])
    channels = []
    assert last_res is not None  # the first order ran (else returned above)
    for e, res in zip(problem.experiments, last_res):
        for name in e.channel_names:
            rms = float(np.sqrt(np.mean(res[name] ** 2)))
            channels.append({"experiment": e.name, "channel": name, "rms_over_noise": rms / e.sigma[name]})
    out.update(done=True, values=last["values"], shift=last["shift"], largest_shift=[float(a) for a in largest],
               converged=converged, stopped=stopped, chi2=chi2, chi2_richer=last["chi2"],
               delta_chi2=max(o["delta_chi2"] for o in out["orders"]),
               richer_fits_better=any(o["richer_fits_better"] for o in out["orders"]),
               best_modes=best["modes"], steps=sum(o["steps"] for o in out["orders"]),
               runs=problem.runs.runs - runs_before, channels=channels)
    return out


def model_error_record(check: dict, names, x, se_noise, t_factor: float, channels) -> dict:
    """What the report says of the model error: ``check`` (:func:`model_order_check`) turned into each
    parameter's model error (the largest shift over the orders where the data show a model error, else 0), the
    combined standard errors and 95 % intervals, and a ``statement`` in words; ``channels`` are the fit's
    residual checks (:func:`~flexarm.identification.noise.residual_check` per channel)."""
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
        shift = np.asarray(check["largest_shift"], dtype=float)
        better = bool(check["richer_fits_better"])
        shows = better or bool(misfit)
        included = np.full(x.shape, shows)
        n = check["modes"]["fitted"][0]
        richer = check["modes"]["richer"]
        orders = " and ".join(", ".join(str(k) for k in richer).rsplit(", ", 1))
        moves = []
        for k, name in enumerate(names):
            s = se_noise[k]
            parts = [f"{o['shift'][k]:+.3g}" + (f" ({abs(o['shift'][k]) / s:.2g} noise standard errors)"
                                                 if s > 0 and np.isfinite(s) else "") for o in check["orders"]]
            moves.append(f"{name} by {', '.join(parts)}")
        moves_words = "; ".join(moves)
        chis = ", ".join(f"{o['chi2']:.6g}" for o in check["orders"])
        chi = f"χ² {check['chi2']:.6g} → {chis}"
        best_n = check["best_modes"][0]
        # "better" is the best order's (the lowest χ²): with several orders one of them may fit worse (on the base
        # move n = 3 fits the n = 4 arm's data a little worse than n = 2), so the sentence names the order
        by = f" by modes.n = {best_n}" if len(richer) > 1 else ""
        fits = (f"the data are explained better{by} ({chi}: a drop above {check['threshold']:.3g}, the "
                f"{100 * check['level']:.0f} % point of χ²({x.size}))" if better else
                f"the data are explained no better ({chi}; a drop above {check['threshold']:.3g} would say so)")
        if check["converged"]:
            conv = f" The study converged: {check['stopped']}."
        elif len(richer) > 1:
            last = check["orders"][-1]
            conv = (f" The study did not converge within {len(richer)} orders (modes.n = {richer[-1]} still moved an "
                    f"estimate by {last['step_over_se']:.2g} of its noise standard errors from modes.n = "
                    f"{richer[-2]}): the model error may be larger; raise fit.model_error_orders.")
        else:
            conv = " One order was studied: the model error may be larger; raise fit.model_error_orders."
        if shows:
            still = [f"{c['channel']} {c['rms_over_noise']:.2f}" for c in check["channels"]
                     if c["rms_over_noise"] > NOISE_BAND[1]]
            advice = (f" Consider modes.n = {best_n} or more for this arm." if better else
                      " If the misfit is not the model's truncation (friction, a sensor's model, the stated noise), "
                      "the intervals may still be too narrow for it.")
            if still:
                advice += (f" With modes.n = {richer[-1]} the residual is still above the noise ({', '.join(still)} "
                           f"× the noise): try modes.n = {richer[-1] + 1} as well.")
            out["statement"] = (f"The noise alone gives the intervals marked 'noise only'; {residual_words}. "
                                f"Fitted with modes.n = {orders} {fits}, and the estimates move: {moves_words}. So "
                                f"the {n}-mode estimates carry a model error (the truncation's bias, not noise) of "
                                f"up to about the largest of these shifts: each standard error and 95 % interval "
                                f"includes it (added in quadrature).{conv}{advice}")
        else:
            out["statement"] = (f"The intervals reflect the noise; {residual_words}, and fitted with modes.n = "
                                f"{orders} {fits}: no sign of a model error in the {n}-mode estimates (with more "
                                f"modes they would move: {moves_words}).")
    model = np.where(included, np.abs(shift), 0.0)
    se = np.sqrt(se_noise**2 + model**2)
    out["model_error"] = [float(m) for m in model]
    out["included"] = [bool(i) for i in included]
    out["standard_errors"] = se
    out["intervals"] = np.column_stack([x - t_factor * se, x + t_factor * se])
    return out
