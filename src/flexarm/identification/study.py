"""The whole identification: spec and data in, fitted parameters with their uncertainty out.

:func:`identify` reads the spec (:mod:`.spec`), binds each experiment to its data (:mod:`.experiment`),
chooses the start (:mod:`.start`), fits (:mod:`.solver`) with its runs on the sweep engine (:mod:`.runs`),
computes the uncertainty (:mod:`.uncertainty`), names what is not identifiable (:mod:`.identifiability`),
checks each channel's residual against its noise (:mod:`.noise`), and, given a folder, writes the outputs
(:mod:`.report`).  Everything the command ``flexarm identify`` does::

    from flexarm.identification import identify
    fit = identify("my_arm_identify.toml", out="results/identify")
    fit.values["arm.EI"], fit.standard_errors["arm.EI"], fit.intervals["arm.EI"]
    fit.record            # the content of fit.json
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ParameterError, as_given, check_real
from ..interrupts import deferred

__all__ = ["Identification", "identify", "IDENTIFY_FORMAT", "FIT_JSON_KEYS", "fit_json_table_markdown"]

#: Version of the fit.json format.
IDENTIFY_FORMAT = 1
#: How many of the failed runs' messages fit.json keeps (``failures``).
FAILURES_KEPT = 20

#: What fit.json holds: each key of :attr:`Identification.record` and what it is (SI units); the keys of the
#: entries it holds are named in backticks (docs/identification.md's table, :func:`fit_json_table_markdown`).
FIT_JSON_KEYS = {
    "flexarm_identify": "the version of this file's format (an integer)",
    "name": "the spec's `name`",
    "description": "the spec's `description`",
    "parameters": "per fitted parameter (its key, e.g. `arm.EI`): `value` and `unit` (SI), `description` (the "
                  "parameter's, docs/parameters.md), `standard_error` and `interval_95` (the noise's and the model "
                  "error's, added in quadrature), `relative_standard_error`, `standard_error_noise` and "
                  "`interval_95_noise` (the noise's alone), `model_error` (the truncation's bias included in the "
                  "standard error; 0 where the data show none), `value_richer_model` (the estimate with the most "
                  "modes studied; null where the study was not done), `bounds`, `at_bound`, "
                  "`standard_error_white_noise` (Gauss–Newton's, as if the noise were white) and `widening` (the "
                  "noise's standard error over it), `start` and `start_from` (where the start came from), "
                  "`identifiable`",
    "correlation": "`parameters` (the names, in order) and `matrix` (the estimates' correlation)",
    "non_identifiable": "one entry per problem found (empty: none): `parameters`, `kind` (`insensitive`, "
                        "`correlated`, `near-singular` or `undetermined`: its 95 % interval wider than its bounds), "
                        "`correlation` (correlated) or `condition` (near-singular), "
                        "`combination` (correlated: the combination of the two, `of`, that the data fix), `reason`, "
                        "`separating_experiment` (what to measure to tell them apart)",
    "information_condition_number": "the condition number of the information matrix",
    "covariance": "`method` (how the covariance is estimated) and `bandwidth_samples` (each channel's bandwidth of "
                  "the long-run variance, samples)",
    "model_error": "the model-order study, the fit repeated with more assumed modes: `done` (else the `reason`), "
                   "`modes` (`fitted`, `richer`), `threshold` (the drop of χ² that says a richer model fits better, "
                   "at the probability `level`), `orders` (per richer order: `modes`, `values`, `shift`, `step` from "
                   "the order before and `step_over_se`, `chi2`, `delta_chi2`, `richer_fits_better`, `steps`, "
                   "`own_jacobian`, `runs`), `max_orders`, the last order's `values` and `shift`, `largest_shift`, "
                   "`converged` and why the study `stopped`, `chi2` and `chi2_richer`, `delta_chi2`, "
                   "`richer_fits_better`, `best_modes`, `steps`, `runs`, `channels` (the last richer model's rms "
                   "residual over the noise, per experiment and channel), `statement` (in words), `model_error` and "
                   "`included` (per parameter: the bias included in its standard error, and whether it is)",
    "warnings": "what the fit warns of, as printed (e.g. an open-loop replay on a stick–slip axis)",
    "cost": "`final` and `initial` cost, `chi2`, `residuals` (N), `parameters` (p), `dof` (N − p), `chi2_reduced` "
            "(χ²/(N − p)), `covariance_scale`, `t_factor_95` (Student's t of the 95 % intervals)",
    "iterations": "the Jacobian evaluations of all local fits",
    "evaluations": "the cost evaluations",
    "runs": "`total`, `failed`, `on_workers`, `engine` (where they ran), `jacobian` (where a Jacobian's runs ran), "
            "`batches`",
    "jacobian": "`method` (forward differences), `relative_step`, `runs_per_jacobian`, `where`",
    "strategy": "`kind` (`single start` or `multi-start`) and the `reason`, `starts_option` (fit.starts), "
                "`first_fit_noise_ratio` (the first fit's largest rms residual over the noise) and the `threshold` "
                "above which a global stage runs; a multi-start also `global_samples`, `sampled_costs`, `local_fits`, "
                "`best_fit`, `best_noise_ratio`, `note`",
    "local_fits": "per local fit: `start` and `end` (values), `cost`, `evaluations`, `iterations`, `status` and "
                  "`message` (the least-squares solver's)",
    "noise_reestimated": "per channel whose noise the fit estimated (`experiment/channel`): the estimate `before` "
                         "and `after` the refits",
    "channels": "per experiment and channel: `experiment`, `channel`, `unit` (SI), `column`, `samples`, "
                "`highpass_hz`, `weight`, `noise_stated`, `noise_from_data`, `noise_used` and `noise_source`, the "
                "`rms` residual, `noise`, `rms_over_noise`, `lag1_autocorrelation`, Ljung–Box `ljung_box_q` and "
                "`ljung_box_p` over `ljung_box_lags`, `white`, `at_noise_level`, `verdict` (in words)",
    "experiments": "per experiment: `name`, `data` (its source), `scenario`, `set`, `input`, `window_s` (s), "
                   "`samples`, `step_s` (the sample step, s), `interpolation`",
    "history": "per iteration: `iteration`, `cost`, `values`, `runs`",
    "failures": f"the messages of the runs that failed (the first {FAILURES_KEPT})",
    "loss": "`loss` and `f_scale` (fit.loss, fit.f_scale)",
    "timing": "`cpu_s` (CPU of this process and its ended workers, s), `wall_s` (s), `cpu_runs_s` (the runs' own "
              "CPU, wherever they ran, s), `cpu_this_process_s` (s)",
    "files": "`written` (the files written beside it) and `sha256` (each one's digest: what a later identification "
             "proves it wrote)",
}


def fit_json_table_markdown() -> str:
    """The Markdown table of fit.json's keys, as docs/identification.md shows it.

    Returns
    -------
    str
        A table of two columns, key and what it holds, one row per key of :data:`FIT_JSON_KEYS` in its order.
    """
    rows = ["| key | what it holds |", "|---|---|"]
    rows += [f"| `{key}` | {what} |" for key, what in FIT_JSON_KEYS.items()]
    return "\n".join(rows)


@dataclass
class Identification:
    """The result of :func:`identify`.

    Attributes
    ----------
    spec : IdentificationSpec
    values, standard_errors : dict
        Parameter -> estimate and its standard error (SI).
    intervals : dict
        Parameter -> (low, high), the 95 % interval.
    correlation : ndarray
    non_identifiable : list of dict
        :func:`flexarm.identification.identifiability.diagnose`.
    channels : list of dict
        Per experiment and channel: noise (stated, from the data, used), rms residual, whiteness, verdict.
    record : dict
        Everything, as written to ``fit.json``.
    configs : dict
        Experiment -> the run configuration at the estimate (what ``identified.toml`` holds).
    results : dict
        Experiment -> the run at the estimate.
    simulated, measured, residuals : dict
        Experiment -> channel -> samples at the data's times (SI; residual simulated − measured, filtered
        where the channel asks).
    times : dict
        Experiment -> the data's run times in the window (s).
    paths : dict
        The files written (empty without a folder).
    """

    spec: object
    values: dict
    standard_errors: dict
    intervals: dict
    correlation: np.ndarray
    non_identifiable: list
    channels: list
    record: dict
    configs: dict
    results: dict
    simulated: dict
    measured: dict
    residuals: dict
    times: dict
    paths: dict = field(default_factory=dict)

    def summary_lines(self) -> list[str]:
        """A few lines for a terminal: each parameter with its interval, the problems, the channels."""
        from .report import significant_digits

        lines = []
        for name, p in self.record["parameters"].items():
            unit = f" {p['unit']}" if p["unit"] else ""
            flag = "" if p["identifiable"] else "  (not identifiable, see below)"
            d = significant_digits(p["value"], p["standard_error"])
            lines.append(f"{name} = {p['value']:.{d}g}{unit} ± {p['standard_error']:.2g} (95 %: "
                         f"[{p['interval_95'][0]:.{d}g}, {p['interval_95'][1]:.{d}g}]){flag}")
        for issue in self.non_identifiable:
            lines.append(f"not identifiable: {', '.join(issue['parameters'])}: {issue['reason']}; to separate them: "
                         f"{issue['separating_experiment']}")
        for ch in self.channels:
            unit = f" {ch['unit']}" if ch["unit"] else ""  # a strain is dimensionless: no gap before the '='
            lines.append(f"{ch['experiment']}/{ch['channel']}: rms residual {ch['rms']:.3g}{unit} = "
                         f"{ch['rms_over_noise']:.3g} × noise; {ch['verdict']}")
        c = self.record["cost"]
        r = self.record["runs"]
        lines.append(f"cost {c['final']:.6g} (χ²/(N−p) = {c['chi2_reduced']:.3g}), {self.record['iterations']} "
                     f"iterations, {r['total']} runs ({r['engine']}), {self.record['timing']['cpu_s']:.3g} s CPU, "
                     f"{self.record['timing']['wall_s']:.3g} s wall")
        lines.append(f"strategy: {self.record['strategy']['kind']}: {self.record['strategy']['reason']}")
        lines.append(f"model error: {self.record['model_error']['statement']}")
        lines.extend(f"warning: {w}" for w in self.record.get("warnings", []))
        return lines


def _as_spec(spec):
    from .spec import IdentificationSpec, load_spec, spec_from_dict

    if isinstance(spec, IdentificationSpec):
        return spec
    if isinstance(spec, dict):
        return spec_from_dict(spec, ".")
    if not isinstance(spec, (str, os.PathLike)):  # (None, a list of experiments: a TypeError of pathlib's)
        raise TypeError(f"identify(spec): spec must be the path of a spec file (TOML), its parsed content (a dict) "
                        f"or an IdentificationSpec, not {type(spec).__name__} {spec!r:.60}")
    return load_spec(spec)


def _with_options(spec, changes: dict):
    """``spec`` with the ``[fit]`` options ``changes`` (identify's jobs, scheduler, jacobian), checked as the
    spec's own are: jobs = "2" was a TypeError comparing str and int, jobs = 0 or jacobian = "paralel" taken
    for the default."""
    import dataclasses

    from .spec import fit_options

    fit_options(changes)  # ParameterError naming fit.<option>, its value and what is allowed
    return dataclasses.replace(spec, options=dataclasses.replace(spec.options, **changes))


def _mode(options, n_jacobian_runs: int, engine=None) -> str:
    from ..sweep import default_jobs

    if options.jacobian in ("serial", "parallel"):
        return options.jacobian
    if engine is not None:  # the caller made an engine for the runs
        return "parallel" if n_jacobian_runs >= 2 else "serial"
    workers = options.jobs or (2 if options.scheduler else default_jobs())
    return "parallel" if (options.scheduler or workers > 1) and n_jacobian_runs >= 2 else "serial"


def identify(spec, out=None, jobs: int | None = None, scheduler: str | None = None, jacobian: str | None = None,
             progress=None, figures: bool = True, initial: str = "data", connect_timeout: float | None = None, *,
             engine=None,
             engine_names: tuple[str, str, str] = ("scheduler", "jobs", "connect_timeout"),
             out_name: str = "out", initial_name: str = "initial") -> Identification:
    """Fit the parameters of ``spec`` to its experiments' data.

    Parameters
    ----------
    spec : path, dict or IdentificationSpec
        The spec file (TOML), its parsed content, or a spec.
    out : path, optional
        Folder of the outputs (``fit.json``, ``identified.toml``, figures, ``identify.html``); none written
        without it.
    jobs, scheduler, jacobian : optional
        Override the spec's ``[fit]`` options of the same names.
    progress : callable, optional
        Called with a line of text as the fit advances.
    figures : bool
        Draw the figures (and the HTML report) in ``out``.
    initial : {"data", "scenario"}
        Rigid coordinates' initial values from the first encoder samples, or the scenario's.
    connect_timeout : float, optional
        Seconds to wait for a Dask scheduler (its connection, its handshake, its first worker), > 0; overrides
        the spec's ``[fit]`` ``connect_timeout`` (default 10).  A scheduler's address that does not answer within
        it is refused before any run.
    engine : flexarm.sweep.engine.Engine, optional
        Instead of ``jobs``/``scheduler`` (and the spec's), an engine the caller made
        (:func:`flexarm.sweep.make_engine`) and perhaps checked: the Jacobian's runs go to it (``jacobian``
        ``"auto"``: when it has two runs or more); started on the first of them, closed at the end.
    engine_names : tuple of str
        How the caller gave the scheduler, the jobs and ``connect_timeout``, for the engine's messages
        (:func:`flexarm.sweep.make_engine`'s ``names``): the keywords by default (the spec's entries,
        ``fit.scheduler``, for a value the keyword did not give); ``flexarm identify`` passes its options
        (``--connect-timeout``).
    out_name : str
        How the caller gave ``out``, for the output folder's messages: the keyword, ``out``, by default;
        ``flexarm identify`` passes its option, ``--out``.
    initial_name : str
        How the caller gave ``initial``, for the messages: the keyword (``initial = 'data'``, ``initial='scenario'``)
        by default; ``flexarm identify`` passes its option, ``--initial``.

    Returns
    -------
    Identification
        The estimates in SI units with their standard errors, 95 % intervals and correlations, the
        parameters found not identifiable, each channel's noise and residual verdict, and the runs at the
        estimate.

    Raises
    ------
    ParameterError
        For a bad spec, bad data or parameters, or a bad ``jobs``, ``scheduler``, ``jacobian`` or
        ``connect_timeout`` (before any run); a :class:`~flexarm.sweep.SweepError` (a ParameterError) if no Dask
        scheduler answers at the address within ``connect_timeout``.
    TypeError
        If ``spec`` is not a path, a dict or an IdentificationSpec.
    flexarm.identification.solver.FitFailed
        If the fit cannot go on (a run failed where nothing can replace it).
    """
    from .experiment import Experiment
    from .identifiability import diagnose
    from .model_error import model_error_record, model_order_check
    from .noise import residual_check
    from .runs import RunBatches, RunFailed
    from .solver import FitFailed, Problem, fit
    from .start import initial_values
    from .uncertainty import covariance

    t_wall, t_cpu = time.perf_counter(), time.process_time()
    spec = _as_spec(spec)
    changes = {k: v for k, v in (("jobs", jobs), ("scheduler", scheduler), ("jacobian", jacobian)) if v is not None}
    if changes:
        spec = _with_options(spec, changes)
    if initial not in ("data", "scenario"):
        raise ParameterError(f"{as_given(initial_name, initial)} is out of range: must be 'data' or 'scenario'")
    if connect_timeout is not None:
        connect_timeout = check_real(engine_names[2], connect_timeout, lo=0.0, lo_open=True,
                                     what="seconds to wait for the Dask scheduler and its first worker")
    from ..sweep.engine_choice import check_engine_choice

    check_engine_choice(engine, scheduler, jobs, names=engine_names[:2])
    # what the keywords left to the spec is named as its entry (fit.scheduler), unless the caller named it
    scheduler_name, jobs_name, timeout_name = (
        f"fit.{keyword}" if given is None and name == keyword else name
        for name, keyword, given in zip(engine_names, ("scheduler", "jobs", "connect_timeout"),
                                        (scheduler, jobs, connect_timeout)))
    engine_names = (scheduler_name, jobs_name, timeout_name)
    if connect_timeout is not None and engine is None and spec.options.scheduler is None:
        # (it was ignored without a word: the runs go to local worker processes, with nothing to connect to)
        option = timeout_name.startswith("--")  # (flexarm identify's; else the keyword)
        given = as_given(timeout_name, connect_timeout, shown=f"{connect_timeout:g}" if option else None)
        raise ParameterError(f"{given} applies only with a Dask scheduler ({'--' if option else ''}scheduler, or "
                             "the spec's [fit] scheduler: local[:N] or a scheduler's address): without one the runs are local worker processes, with nothing "
                             "to connect to; leave it out")
    if connect_timeout is None:
        connect_timeout = spec.options.connect_timeout
    if out is not None:
        from .report import check_folder

        check_folder(out, out_name)
    say = progress or (lambda text: None)
    workdir: Path | None = None
    try:
        with deferred():  # (a Ctrl-C between the folder's creation and this try left it in the temporary folder)
            workdir = Path(tempfile.mkdtemp(prefix="flexarm-identify-"))
        experiments = [Experiment(e, spec.parameters, workdir, initial=initial, initial_name=initial_name)
                       for e in spec.experiments]
        for e in experiments:
            for w in e.warnings:
                say(f"warning: {w}")
        mode = _mode(spec.options, len(spec.parameters) * len(experiments), engine)
        engine_keys = dict(engine=engine) if engine is not None else dict(jobs=spec.options.jobs,
                                                                          scheduler=spec.options.scheduler)
        with RunBatches(mode, connect_timeout=connect_timeout, names=engine_names, **engine_keys) as runs:
            runs.check()  # a scheduler that does not answer: said before any run
            try:
                x0, origin = initial_values(spec.parameters, experiments, runs)
            except RunFailed as exc:  # the scenario's own run, for the pose of a ring-down
                raise FitFailed(str(exc)) from None
            for e in experiments:
                e.config(x0)  # a start that makes a configuration invalid is bad input, said before the fit
            problem = Problem(experiments, spec.parameters, runs, spec.options, parallel_jacobian=mode == "parallel")
            try:
                outcome = fit(problem, np.asarray(x0, dtype=float), origin, progress=say)
                J = problem.jacobian(outcome.x, record=False)
            except RunFailed as exc:  # a run no other point could replace (a worker lost, the final point failed)
                raise FitFailed(str(exc)) from None
            v = problem.vector(outcome.point)
            # one series per channel and experiment (the lags of the long-run covariance stay within each)
            unc = covariance(J, v, outcome.x, [e.data.t.size for e in experiments for _ in e.channel_names])
            if spec.options.model_error == "order":
                say(f"model error: the fit repeated with up to {spec.options.model_error_orders} assumed mode(s) more")
                order = model_order_check(problem, outcome.x, J, v, unc.standard_errors,
                                          spec.options.model_error_orders)
            else:
                order = {"done": False, "reason": "fit.model_error = 'none'"}
            runs.close()
            stats = runs.describe()
            cpu_total = runs.cpu_seconds
            run_cpu = runs.run_cpu_seconds
        names = problem.names
        issues = diagnose(names, outcome.x, unc, spec.options.correlation_threshold,
                          bounds=[(p.lower, p.upper) for p in spec.parameters])
        not_identifiable = {n for issue in issues for n in issue["parameters"]}
        point = outcome.point
        channels, simulated, measured_, residuals, times, configs, results = [], {}, {}, {}, {}, {}, {}
        from .units import SI_UNITS

        for e, cfg, res, rr in zip(experiments, point.configs, point.results, point.residuals):
            sim = e.simulated(res, cfg)
            simulated[e.name] = {n: e._filtered(n, sim[n]) for n in e.channel_names}
            measured_[e.name] = dict(e.target)
            residuals[e.name] = rr
            times[e.name] = e.data.t
            configs[e.name] = cfg
            results[e.name] = res
            for ch in e.spec.channels:
                check = residual_check(rr[ch.name], e.sigma[ch.name])
                stated = e.data.noise[ch.name]
                channels.append({"experiment": e.name, "channel": ch.name, "unit": SI_UNITS[ch.quantity],
                                 "column": ch.column.column, "samples": int(e.data.t.size),
                                 "highpass_hz": ch.highpass, "weight": ch.weight,
                                 "noise_stated": stated, "noise_from_data": e.noise_estimate[ch.name],
                                 "noise_used": e.sigma[ch.name],
                                 "noise_source": ("stated" if stated is not None
                                                  else "estimated from the fit's residual"),
                                 **check})
        model = model_error_record(order, names, outcome.x, unc.standard_errors, unc.t_factor,
                                   [c for c in channels])
        standard_errors, intervals = model.pop("standard_errors"), model.pop("intervals")
        at_bound = np.isclose(outcome.x, problem.lower, rtol=0, atol=1e-9 * (problem.upper - problem.lower)) | \
            np.isclose(outcome.x, problem.upper, rtol=0, atol=1e-9 * (problem.upper - problem.lower))
        parameters = {}
        for k, p in enumerate(spec.parameters):
            se = float(standard_errors[k])
            parameters[p.name] = {
                "value": float(outcome.x[k]), "unit": p.unit, "description": p.description,
                "standard_error": se, "relative_standard_error": se / abs(outcome.x[k]) if outcome.x[k] else None,
                "interval_95": [float(intervals[k, 0]), float(intervals[k, 1])],
                "standard_error_noise": float(unc.standard_errors[k]),
                "interval_95_noise": [float(unc.intervals[k, 0]), float(unc.intervals[k, 1])],
                "model_error": model["model_error"][k],
                "value_richer_model": model["values"][k] if model.get("done") else None,
                "bounds": [p.lower, p.upper], "at_bound": bool(at_bound[k]),
                "standard_error_white_noise": float(unc.gauss_newton_standard_errors[k]),
                "widening": float(unc.widening[k]),
                "start": float(outcome.start[k]), "start_from": outcome.start_origin[p.name]["from"],
                "identifiable": p.name not in not_identifiable and bool(np.isfinite(se)) and not at_bound[k],
            }
        record = {
            "flexarm_identify": IDENTIFY_FORMAT,
            "name": spec.name, "description": spec.description,
            "parameters": parameters,
            "correlation": {"parameters": names, "matrix": unc.correlation.tolist()},
            "non_identifiable": issues,
            "information_condition_number": unc.condition,
            "covariance": {"method": "sandwich of the scores' long-run variance (Newey-West, Bartlett kernel, "
                                     "Andrews' AR(1) bandwidth per channel), each standard error at least the "
                                     "Gauss-Newton one",
                           "bandwidth_samples": [float(b) for b in unc.bandwidths]},
            "model_error": model,
            "warnings": [w for e in experiments for w in e.warnings],
            "cost": {"final": float(outcome.cost), "initial": problem.history[0]["cost"] if problem.history else None,
                     "chi2": unc.chi2, "residuals": int(v.size), "parameters": len(names), "dof": unc.dof,
                     "chi2_reduced": unc.chi2_reduced, "covariance_scale": unc.scale,
                     "t_factor_95": unc.t_factor},
            "iterations": int(sum(f.iterations for f in outcome.fits)),
            "evaluations": int(problem.evaluations),
            "runs": {"total": stats["runs"], "failed": stats["failed"], "on_workers": stats["runs_on_workers"],
                     "engine": stats["engine"], "jacobian": mode, "batches": stats["batches"]},
            "jacobian": {"method": "forward differences", "relative_step": spec.options.step,
                         "runs_per_jacobian": len(names) * len(experiments), "where": mode},
            "strategy": outcome.strategy,
            "local_fits": [f.to_dict(names) for f in outcome.fits],
            "noise_reestimated": {k: {"before": a, "after": b} for k, (a, b) in outcome.noise_changes.items()},
            "channels": channels,
            "experiments": [{"name": e.name, "data": e.data.source, "scenario": e.spec.scenario,
                             "set": list(e.spec.overrides), "input": e.spec.input,
                             "window_s": list(e.data.window), "samples": int(e.data.t.size),
                             "step_s": e.data.dt, "interpolation": e.spec.interpolation} for e in experiments],
            "history": problem.history,
            "failures": problem.failures[:FAILURES_KEPT],
            "loss": {"loss": spec.options.loss, "f_scale": spec.options.f_scale},
            "timing": {"cpu_s": cpu_total, "wall_s": time.perf_counter() - t_wall,
                       "cpu_runs_s": run_cpu, "cpu_this_process_s": time.process_time() - t_cpu},
        }
        result = Identification(
            spec=spec, values={n: float(x) for n, x in zip(names, outcome.x)},
            standard_errors={n: float(s) for n, s in zip(names, standard_errors)},
            intervals={n: (float(a), float(b)) for n, (a, b) in zip(names, intervals)},
            correlation=unc.correlation, non_identifiable=issues, channels=channels, record=record, configs=configs,
            results=results, simulated=simulated, measured=measured_, residuals=residuals, times=times)
        if out is not None:
            from .report import write_outputs

            say(f"writing {out}")
            result.paths = write_outputs(result, out, experiments, figures=figures, out_name=out_name)
        return result
    finally:
        if workdir is not None:
            shutil.rmtree(workdir, ignore_errors=True)
