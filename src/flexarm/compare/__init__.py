"""Compare controllers at the tip, on the nonlinear arm, nominal and perturbed: ``flexarm compare``.

    from flexarm.compare import run_compare
    summary = run_compare("fast", "servo,servo+zvd,servo+strain,lqr,lqg",
                          perturb=[("arm.mp", [0, 0.07, 0.2]), ("arm.EI", [900, 1121.9, 1300])],
                          out="results/compare_fast")

Every (controller, arm) pair is one run of the scenario, run through the sweep engine
(:func:`flexarm.sweep.run_sweep`: worker processes, a resumable record per run): ``DIR/nominal`` holds the
nominal arm's runs with their time series (for the tip paths), ``DIR/perturbed`` the perturbed arms' metrics.
Re-running the same command reuses every finished run.  The measures (:mod:`flexarm.analysis.metrics`) are
those a robotics engineer judges by: tip settling time (2 % of the tip's move, and 1 mm, about the goal),
residual tip vibration and offset after the move, peak tip deflection, joint overshoot, peak efforts; the
report (:mod:`.report`) writes ``compare.csv``, ``compare.json``, figures and a self-contained
``compare.html`` with the tip paths overlaid, and names the winner of each measure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ParameterError, as_given, override_given
from .spec import (DEFAULT_CONTROLLERS, ArmVariant, ControllerChoice, arm_variants, nominal_value, parse_controllers,
                   parse_perturbation)

__all__ = ["run_compare", "check_comparison", "CompareResult", "DEFAULT_CONTROLLERS", "COMPARE_OUTPUT_STEP", "parse_controllers",
           "parse_perturbation", "arm_variants", "nominal_value", "ControllerChoice", "ArmVariant"]

#: Output grid of the comparison's runs, s (the beam's vibration needs a fine grid; 0.05 s would alias it).
COMPARE_OUTPUT_STEP = 0.002


@dataclass
class CompareResult:
    """What :func:`run_compare` computed.

    Attributes
    ----------
    rows : list of dict
        One per (controller, arm): ``controller``, ``arm``, ``status``, ``error`` and the metrics.
    controllers : list of ControllerChoice
    arms : list of ArmVariant
    nominal_runs : dict
        Controller label -> folder with the nominal run's time series.
    paths : dict
        Written files (csv, json, html, figures).
    verdicts : list of dict
        Per measure: the winner on the nominal arm and across the arms.
    failed : int
        Runs that failed (recorded; the comparison still completes).
    """

    scenario: str
    rows: list = field(default_factory=list)
    controllers: list = field(default_factory=list)
    arms: list = field(default_factory=list)
    nominal_runs: dict = field(default_factory=dict)
    paths: dict = field(default_factory=dict)
    verdicts: list = field(default_factory=list)
    failed: int = 0
    sweeps: dict = field(default_factory=dict)
    plan: dict | None = None


def _sweep_for(scenario, overrides, controllers, arms, planned=None):
    from ..sweep import Sweep

    points = []
    for arm in arms:
        for c in controllers:
            extra = planned if (c.planned and planned) else {}
            points.append({**extra, **c.overrides, **arm.values})
    return Sweep(scenario=str(scenario), points=points, overrides=list(overrides))


def _choices(controllers, name: str = "controllers") -> list[ControllerChoice]:
    """The controllers to compare: from a comma-separated text, a list of its labels (``["lqr", "servo"]`` was
    AttributeError: 'str' object has no attribute 'planned') or of ControllerChoice."""
    if isinstance(controllers, str):
        return parse_controllers(controllers, name)
    items = list(controllers) if isinstance(controllers, (list, tuple)) else None
    if items is not None and all(isinstance(c, str) for c in items):  # ([] is refused as empty)
        return parse_controllers(",".join(items), name)
    if items is None or not all(isinstance(c, ControllerChoice) for c in items):
        raise ParameterError(f"{as_given(name, controllers)} is invalid: must be labels, as text "
                             f"({DEFAULT_CONTROLLERS!r}) or a list of them")
    return items


def _perturbations(perturb, name: str = "perturb") -> list:
    """The perturbations as (key, values) pairs: also from ``KEY=v1,v2`` texts, one or a list of them
    (``"arm.EI=900,1300"`` was a ValueError "not enough values to unpack"), or a dict key -> values."""
    if isinstance(perturb, str):
        return [parse_perturbation(perturb, name)]
    if isinstance(perturb, dict):
        perturb = list(perturb.items())
    return [parse_perturbation(p, name) if isinstance(p, str) else p for p in perturb]


def check_comparison(scenario, controllers=DEFAULT_CONTROLLERS, perturb=(), overrides=(),
                     output_step: float = COMPARE_OUTPUT_STEP, *,
                     names: tuple[str, str] = ("controllers", "perturb"),
                     overrides_name: str = "overrides") -> tuple[list, object, list]:
    """The comparison :func:`run_compare` would run, checked without running anything.

    ``flexarm compare`` calls it before it says that it is comparing, so that a bad scenario, override or
    perturbed arm is its one line (it was said after "flexarm: comparing ...").

    Parameters
    ----------
    scenario, controllers, perturb, overrides, output_step, names, overrides_name
        As :func:`run_compare` takes them.

    Returns
    -------
    tuple
        (the controllers as ControllerChoice, the nominal RunConfig, the arms as ArmVariant, nominal first).

    Raises
    ------
    flexarm.errors.ParameterError
        An unknown scenario or controller, a bad override, a plant that is not the arm, or a perturbed value
        the arm cannot take (named as given).
    """
    from ..plants import require_arm
    from ..scenarios import load_scenario

    controllers_name, perturb_name = names
    choices = _choices(controllers, controllers_name)
    config = load_scenario(scenario, [f"solver.output_step={output_step!r}", *overrides])
    require_arm(config, "flexarm compare (the controllers' figures of merit at the tip)")
    planned = [c.label for c in choices if c.planned]
    unlimited = [k for k, v in zip(("F_c", "T_c_theta", "T_c_phi"), config.limits.u_max()) if not math.isfinite(v)]
    if planned and unlimited:  # (the planner's refusal came after "comparing ...", in the API's words)
        raise ParameterError(f"{controllers_name}: {planned[0]} plans the move within the efforts' limits, and "
                             f"limits.{unlimited[0]} = inf (the time-optimal move with an unlimited {unlimited[0]} "
                             f"takes no time): give limits.{unlimited[0]} a value "
                             f"({override_given(overrides_name, f'limits.{unlimited[0]}=VALUE')} or the scenario's "
                             "[limits], N or N·m)")
    arms = arm_variants(config, _perturbations(perturb, perturb_name), perturb_name)
    return choices, config, arms


def run_compare(scenario, controllers=DEFAULT_CONTROLLERS, perturb=(), out="results/compare", jobs=None,
                overrides=(), output_step: float = COMPARE_OUTPUT_STEP, progress: bool = True,
                timeout: float | None = None, write: bool = True, plan_request=None, *,
                names: tuple[str, str] = ("controllers", "perturb"), out_name: str = "out",
                overrides_name: str = "overrides") -> CompareResult:
    """Run and report the comparison (see the module docstring); returns a :class:`CompareResult`.

    Parameters
    ----------
    scenario : str
        Bundled scenario or scenario file.
    controllers : str, sequence of str or sequence of ControllerChoice
        Comma-separated labels (:func:`parse_controllers`), or a list of them.
    perturb : sequence of (key, values), dict or str
        Perturbed parameters, one at a time: (key, values) pairs, a dict key -> values, or ``KEY=v1,v2`` texts
        as ``flexarm compare --perturb`` takes them (one, or a list).
    out : path
        Results folder (resumed if it exists).
    jobs : int, optional
        Worker processes (default all cores).
    overrides : sequence of str
        ``key=value`` for every run (e.g. ``solver.t_end=5``).
    output_step : float
        Sampling of the runs, s.
    write : bool
        Write the report (csv, json, figures, html) and the nominal runs' time series; False: the rows and
        verdicts only (the sweeps' records are still kept in ``out``, so a second call resumes).
    plan_request : flexarm.trajectory.PlanRequest, optional
        What the move of the ``plan+<controller>`` choices is planned for (default: the shortest move to the
        scenario's reference within its [limits], ending at rest); planned once on the nominal arm, written to
        ``out/plan`` and simulated by flexarm before the comparison.
    names : tuple of str
        How the caller gave ``controllers`` and ``perturb``, for the messages: the keywords by default
        (``controllers: 'pidd' names no controller``, ``perturb['arm.EII']: unknown parameter``); ``flexarm
        compare`` passes its options ``("--controllers", "--perturb")`` (``--perturb arm.EII: unknown parameter``).
    out_name : str
        How the caller gave ``out``, for the refusals of its sweeps' folders (``… or choose another out``): the
        keyword by default; ``flexarm compare`` passes ``"--out"``.
    overrides_name : str
        How the caller gives ``overrides``, for a remedy that sets a parameter (``'limits.F_c=VALUE' in
        overrides``): the keyword by default; ``flexarm compare`` passes ``"--set"`` (``--set limits.F_c=VALUE``).
    """
    from ..sweep import run_sweep
    from .report import verdicts, write_report

    out = Path(out)
    fixed = [f"solver.output_step={output_step!r}", *overrides]
    choices, config, arms = check_comparison(scenario, controllers, perturb, overrides, output_step, names=names,
                                             overrides_name=overrides_name)
    result = CompareResult(scenario=str(scenario), controllers=choices, arms=arms)
    planned = None
    if any(c.planned for c in choices):
        from ..optimize import plan_and_verify
        from ..trajectory import PlanRequest

        plan, checks, _, _ = plan_and_verify(config, plan_request or PlanRequest(), out / "plan")
        planned = plan.replay_values(out / "plan")
        result.plan = {"duration_s": plan.T, "status": plan.status, "folder": str(out / "plan"),
                       "verification": [c.to_dict() for c in checks]}
    groups = {"nominal": [a for a in arms if a.name == "nominal"], "perturbed": [a for a in arms if a.name != "nominal"]}
    # every point of both groups validated before any run (a perturbed arm out of range was refused only after
    # the nominal runs)
    prepared = []
    for group, members in groups.items():
        if members:
            sweep = _sweep_for(scenario, fixed, choices, members, planned)
            prepared.append((group, members, sweep, sweep.resolve()))
    for group, members, sweep, points in prepared:
        outcome = run_sweep(sweep, out / group, jobs=jobs, save_timeseries=write and group == "nominal",
                            progress=progress, timeout=timeout, figures=write, directory_name=out_name)
        result.sweeps[group] = outcome.summary()
        k = 0
        for arm in members:
            for c in choices:
                p = points[k]
                k += 1
                rec = outcome.records.get(p.run_id, {})
                row = {"controller": c.label, "arm": arm.name, "run_id": p.run_id,
                       "status": rec.get("status", "missing"), "error": rec.get("error", "")}
                row.update(rec.get("metrics", {}))
                row["status"] = rec.get("status", "missing")
                result.rows.append(row)
                if group == "nominal":
                    result.nominal_runs[c.label] = out / group / "runs" / p.run_id
    result.failed = sum(1 for r in result.rows if r["status"] != "completed")
    if write:
        write_report(result, out, config)
    else:
        result.verdicts = verdicts(result)
    return result


def finite(x) -> bool:
    """Whether ``x`` is a finite number."""
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False
