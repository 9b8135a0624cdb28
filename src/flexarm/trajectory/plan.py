"""Plan a rest-to-rest move of a configuration: :func:`plan_motion` -> :class:`Plan`.

    from flexarm.scenarios import load_scenario
    from flexarm.trajectory import PlanRequest, plan_motion
    plan = plan_motion(load_scenario("fast"), PlanRequest(residual=1e-4, limits={"F_c": 20, "T_c_theta": 15,
                                                                                "T_c_phi": 15}))
    plan.T, plan.status, plan.peak_efforts          # s, IPOPT's verdict, N and N·m
    plan.write("results/plan_fast")                 # reference.csv, efforts.csv, plan.json, plan.toml

The request is checked against the configuration before any solving (a goal outside the stroke or the
keep-out bounds, an effort limit that cannot make the move in the requested duration: a ParameterError naming
it, exit 2 on the command line); the solver's verdict is reported as it is (``status``; an infeasible or
unfinished problem names the constraint group that is violated most and the limits that are active).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ParameterError, check_real
from ..plants import require_config
from ..results import jsonable
from .request import PlanRequest

__all__ = ["Plan", "plan_motion", "PlanningFailed", "minimum_rigid_time"]

#: Default collocation intervals per model kind.  The arm's 40 (degree 5): the fast case (n = 2) replayed by
#: flexarm leaves 0.080 mm with the 0.1 mm bound (60 intervals: 0.067 mm, T 0.23 % shorter) and plans in 35 s CPU
#: instead of 128 s (IPOPT's linear algebra grows with the grid, and the larger problem needed 359 iterations
#: instead of 159); a plan the simulation does not confirm is planned again on twice the grid (plan_and_verify).
DEFAULT_INTERVALS = {"arm": 40, "two-mass": 40}
#: The weight of the squared effort changes of a plan with ramps (PlanRequest.smoothing 'auto').
RAMP_SMOOTHING = 1e-2
#: Intervals of the coarse plan that starts a fine one (:func:`plan_motion`).
COARSE_INTERVALS = 20
#: With efforts 'auto' on a grid that does not resolve the fastest mode: the shortest time an effort may take to
#: swing from -u_max to +u_max, as a fraction of the rigid bang-bang bound (an automatic effort-rate limit).
SWING_FRACTION = 0.1
#: The share of a requested residual bound that the plan's end state may use (the rest: the discretisation).
RESIDUAL_MARGIN = 0.8
#: IPOPT statuses that count as a solved plan.
SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


class PlanningFailed(RuntimeError):
    """The solver found no plan: infeasible limits, or no convergence (the message says which constraint).
    ``plan`` holds what it returned (written by the command, marked as failed)."""

    def __init__(self, message: str, plan: "Plan"):
        super().__init__(message)
        self.plan = plan


@dataclass
class Plan:
    """A planned move.

    Attributes
    ----------
    config : RunConfig
        The configuration it was planned for.
    request : PlanRequest
    model : PlanningModel
    solution : flexarm.trajectory.collocation.Solution
    limits, rate_limits : dict
        The effort limits used per actuated input (N, N·m; N/s, N·m/s).
    goal : dict
        Goal per controlled coordinate (m, rad).
    lower_bound_s : float
        The shortest duration the rigid axes alone allow (bang-bang at the limits), s.
    warm_start_s : float
        Duration of the ZVD-shaped S-curve the solver started from, s.
    shaped_frequency : float
        The lowest flexible frequency at the goal (what the warm start shapes), rad/s.
    residual_bound : float or None
        The requested residual tip vibration, m (None: exact rest).
    """

    config: object
    request: PlanRequest
    model: object
    solution: object
    limits: dict
    rate_limits: dict
    goal: dict
    lower_bound_s: float
    warm_start_s: float
    shaped_frequency: float
    residual_bound: float | None = None
    tip_gain: float | None = None
    highest_frequency: float = 0.0
    notes: list = field(default_factory=list)
    degree: int = 3
    rest_state: np.ndarray | None = None  # q at rest at the goal (the flexible coordinates' static equilibrium)

    @property
    def T(self) -> float:
        """Duration of the move, s."""
        return self.solution.T

    @property
    def success(self) -> bool:
        return self.solution.status in SOLVED

    @property
    def status(self) -> str:
        """'optimal', 'acceptable', 'infeasible' or 'not converged' (IPOPT's own status in :attr:`solver_status`)."""
        s = self.solution.status
        if s == "Solve_Succeeded":
            return "optimal"
        if s == "Solved_To_Acceptable_Level":
            return "acceptable"
        if "Infeasible" in s or "Restoration" in s or "Feasible_Point" in s:
            return "infeasible"
        return "not converged"

    @property
    def solver_status(self) -> str:
        return self.solution.status

    @property
    def peak_efforts(self) -> dict:
        """Largest |effort| per actuated input over the move, N or N·m."""
        u = np.abs(self.solution.u)
        return {self.model.inputs[a]: float(u[:, j].max()) for j, a in enumerate(self.model.actuated)}

    @property
    def predicted_residual(self) -> float | None:
        """The bound on the tip's residual vibration after the move that the plan's end state gives, m
        (√(2 E λ_max(C K⁻¹ Cᵀ)), E the flexible coordinates' vibration energy about the goal); None without a tip."""
        if self.solution.energy is None or self.tip_gain is None:
            return None
        return math.sqrt(max(self.solution.energy, 0.0) * 2.0 * self.tip_gain)

    def failure_message(self) -> str:
        """Why the solver did not return a plan: the constraint group violated most and the active limits."""
        sol = self.solution
        worst = max(sol.violations.items(), key=lambda kv: kv[1]["largest"]) if sol.violations else None
        parts = [f"the planner found no {self.request.objective}-optimal plan: IPOPT says {sol.status} after "
                 f"{sol.iterations} iterations"]
        if worst is not None and worst[1]["largest"] > 1e-6:
            parts.append(f"{worst[1]['what']} are violated most (scaled violation {worst[1]['largest']:.3g})")
        active = [f"{name} = ±{self.limits[name]:g} (at the limit on {100 * share:.0f} % of the move)"
                  for name, share in sol.active.items() if share > 0.5]
        if active:
            parts.append("the effort limits " + ", ".join(active) + " bind")
        if self.request.duration is not None and sol.T >= 0.999 * self.request.duration:
            parts.append(f"the move takes all of {self.request.given('duration', f'{self.request.duration:g} s')}")
        return "; ".join(parts)

    # ---------------------------------------------------------------- tables
    def reference_table(self) -> dict:
        """The planned motion of the controlled coordinates at every grid and collocation time: ``t`` (s) and one
        column per controlled coordinate (m, rad)."""
        sol = self.solution
        out = {"t": sol.t_points}
        for c in self.model.controlled:
            out[self.model.coordinates[c]] = sol.q[:, c]
        return out

    def effort_table(self) -> dict:
        """The planned efforts as a feed-forward table (:mod:`flexarm.references.efforts`): ``t`` (s) and one
        column per input (N, N·m); piecewise constant ('previous': one row per interval and the holding efforts
        from T on) or linear between the grid times."""
        sol = self.solution
        nu = len(self.model.inputs)
        if sol.continuous_efforts:
            t = sol.t_nodes
            rows = np.zeros((t.size, nu))
            rows[:, list(self.model.actuated)] = sol.u
        else:
            t = sol.t_nodes
            rows = np.zeros((t.size, nu))
            rows[:-1, list(self.model.actuated)] = sol.u
            rows[-1, list(self.model.actuated)] = sol.u_hold
        return {"t": t, **{name: rows[:, k] for k, name in enumerate(self.model.inputs)}}

    def state_table(self) -> dict | None:
        """The planned motion of the coordinates the reference table does not give (the arm's flexible ones, m;
        both masses of the two-mass model): ``t`` (s) and one column per coordinate at every grid and collocation
        time, the last row (T) the goal's static equilibrium (where the plan ends, within its residual bound):
        what a controller takes its error about for those coordinates (``feedforward.states``: the LQR's
        bending, the two-mass servo's x1).  None when the reference gives every coordinate."""
        rows = [i for i in range(self.model.dof) if i not in self.model.referenced]
        if not rows or not self.model.feedback_replay:
            return None
        sol = self.solution
        q = np.array(sol.q[:, rows], dtype=float)
        if self.rest_state is not None:
            q[-1] = np.asarray(self.rest_state, dtype=float)[rows]
        return {"t": sol.t_points, **{self.model.coordinates[i]: q[:, k] for k, i in enumerate(rows)}}

    @property
    def effort_interpolation(self) -> str:
        return "linear" if self.solution.continuous_efforts else "previous"

    def replay_overrides(self, folder) -> list[str]:
        """``--set`` overrides (``key=value``, TOML values) of :meth:`replay_values`."""
        return [f"{key}={_toml_value(value)}" for key, value in self.replay_values(folder).items()]

    def replay_values(self, folder) -> dict:
        """Parameter values that make a run replay this plan from the tables in ``folder``: the planned motion
        as the reference (``reference.profile = "table"``), the planned efforts as feed-forward, the limits it
        was planned for, no feedback (``controller.type = "open-loop"``; put a controller on top with
        ``controller.type = ...``), and the feedback of the shipped controllers acting on the tracking error
        (servo and LQR proportional and rate terms on x − ref, no LQR feed-forward of its own; the LQR's flexible
        coordinates about the planned bending, ``feedforward.states``)."""
        folder = Path(folder).resolve()
        out = {}
        if self.model.kind == "arm":
            out.update({"reference.profile": "table", "reference.table": str(folder / "reference.csv"),
                        "reference.table_interpolation": "cubic", "reference.start": 0.0, "shaper.type": "none"})
            out.update({f"reference.{name}": float(value) for name, value in self.goal.items()})
            for axis in ("r", "theta", "phi"):
                out.update({f"servo.proportional_on_{axis}": "error", f"servo.rate_on_{axis}": "error",
                            f"lqr.proportional_on_{axis}": "error"})
            out["lqr.feedforward"] = False
        else:
            out["two_mass.reference_x1"] = float(self.goal["x1"])
        if self.state_table() is not None:
            out["feedforward.states"] = str(folder / "states.csv")
        out.update({"feedforward.table": str(folder / "efforts.csv"),
                    "feedforward.interpolation": self.effort_interpolation, "feedforward.start": 0.0,
                    "controller.type": "open-loop"})
        if self.model.kind == "arm":
            out.update({f"limits.{name}": float(value) for name, value in self.limits.items()})
        t_end = self.config.solver.t_end
        if t_end < self.T + 1.0:
            out["solver.t_end"] = float(self.T + 1.0)
        return out

    def to_dict(self) -> dict:
        """The plan report (plan.json): request, result, solver, model notes; SI units."""
        sol = self.solution
        return {
            "scenario": self.config.name, "model": self.model.kind, "status": self.status,
            "solver_status": sol.status, "success": self.success,
            "message": "" if self.success else self.failure_message(),
            "request": self.request.to_dict(), "goal": self.goal,
            "limits": self.limits, "rate_limits": self.rate_limits,
            "duration_s": sol.T, "rigid_lower_bound_s": self.lower_bound_s,
            "warm_start_duration_s": self.warm_start_s,
            "shaped_frequency_rad_s": self.shaped_frequency,
            "shaped_frequency_hz": self.shaped_frequency / (2 * math.pi),
            "highest_frequency_rad_s": self.highest_frequency,
            "efforts": "ramps" if self.solution.continuous_efforts else "steps",
            "peak_efforts": self.peak_efforts, "holding_efforts": dict(zip(
                [self.model.inputs[a] for a in self.model.actuated], sol.u_hold.tolist())),
            "residual_bound_m": self.residual_bound, "predicted_residual_m": self.predicted_residual,
            "effort_interpolation": self.effort_interpolation,
            "intervals": int(sol.t_nodes.size - 1), "degree": self.degree,
            "iterations": sol.iterations, "cpu_time_s": sol.cpu_time_s, "wall_time_s": sol.wall_time_s,
            "objective": sol.objective, "violations": sol.violations, "limit_active_share": sol.active,
            "stages": sol.stages,
            "notes": list(self.notes) + list(self.model.notes),
            "units": {"duration_s": "s", "limits": "N or N·m", "rate_limits": "N/s or N·m/s", "goal": "m or rad",
                      "peak_efforts": "N or N·m", "residual_bound_m": "m", "predicted_residual_m": "m"},
        }

    def summary_lines(self) -> list[str]:
        """What a user reads first."""
        lines = [f"plan for '{self.config.name}' ({self.request.objective}): {self.status} "
                 f"(IPOPT {self.solution.status}, {self.solution.iterations} iterations, "
                 f"{self.solution.cpu_time_s:.1f} s CPU)"]
        units = dict(zip(self.model.coordinates, self.model.units))  # the goal in SI units: r m, θ and φ rad
        goal = ", ".join(f"{k} = {v:g} {units[k]}" for k, v in self.goal.items())
        lines.append(f"  move to {goal} in T = {self.T:.4f} s (rigid bang-bang bound {self.lower_bound_s:.4f} s; "
                     f"warm start: ZVD-shaped S-curve {self.warm_start_s:.4f} s)")
        peaks = ", ".join(f"{k} {v:.4g} of ±{self.limits[k]:g}" for k, v in self.peak_efforts.items())
        lines.append(f"  peak efforts: {peaks} (N, N·m)")
        if self.residual_bound is not None:
            predicted = self.predicted_residual
            lines.append(f"  residual tip vibration: bound {1e3 * self.residual_bound:.4g} mm, the plan's end state "
                         f"{1e3 * predicted:.4g} mm (planned to {RESIDUAL_MARGIN:g} of the bound)"
                         if predicted is not None else "")
        elif self.predicted_residual is not None:
            lines.append(f"  exact rest at T: residual tip vibration of the plan's end state "
                         f"{1e3 * self.predicted_residual:.3g} mm")
        if not self.success:
            lines.append("  " + self.failure_message())
        return [line for line in lines if line]

    def write(self, folder) -> dict:
        """Write reference.csv, efforts.csv, states.csv (the flexible coordinates' planned motion, when the
        reference does not give them), plan.json and plan.toml (a run configuration that replays the plan open
        loop; not for a failed plan) into ``folder`` as one set (:func:`flexarm.fileio.written_together`, record
        :data:`PLAN_RECORD`); returns the paths.

        The files land together when the last is written: a Ctrl-C or a failure in between leaves the earlier
        plan's files, all of them.  An earlier plan's file this plan does not write (a failed plan's plan.toml,
        which would replay this plan's tables with the earlier goal and T; a flexible arm's states.csv beside a
        rigid plan) is removed if it is still as flexarm wrote it; a file of the user's of an output's name is
        refused (ParameterError) and nothing lands."""
        from ..fileio import atomic_write_text, written_together
        from ..parameters.config import NAME_LENGTH
        from ..parameters.loading import apply_overrides
        from ..parameters.toml_file import config_toml
        from ..references.efforts import write_effort_table

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        paths = {"reference": folder / "reference.csv", "efforts": folder / "efforts.csv",
                 "json": folder / "plan.json", "toml": folder / "plan.toml"}
        with written_together(folder, record=PLAN_RECORD):
            ref = self.reference_table()
            names = [k for k in ref if k != "t"]
            write_effort_table(paths["reference"], ref["t"], ref, names)
            states = self.state_table()
            if states is not None:
                paths["states"] = folder / "states.csv"
                write_effort_table(paths["states"], states["t"], states, [k for k in states if k != "t"])
            eff = self.effort_table()
            write_effort_table(paths["efforts"], eff["t"], eff, list(self.model.inputs))
            atomic_write_text(paths["json"], json.dumps(jsonable(self.to_dict()), indent=2) + "\n")
            if self.success:
                # a name of its own: the scenario's name would send `flexarm run plan.toml` to results/<scenario>,
                # the folder of the scenario's own run, which it then refuses to replace (exit 2)
                name = f"{self.config.name}-plan"
                renamed = [f"name={_toml_value(name)}"] if len(name) <= NAME_LENGTH else []
                # and a description of its own: the scenario's (its servo, its step) does not describe the replay
                renamed.append("description=" + _toml_value(
                    f"the move flexarm plan planned for '{self.config.name}' ({self.request.objective}, "
                    f"T = {self.T:.4f} s), replayed open loop; set controller.type for feedback on top"[:1000]))
                replay = apply_overrides(self.config, self.replay_overrides(folder) + renamed)
                # (read by whoever opens the file, from flexarm plan or Plan.write: the parameter, then both ways to
                # set it, not only the command's --set)
                header = (f"flexarm plan of '{self.config.name}': the planned move replayed open loop "
                          f"(T = {self.T:.4f} s). Put your controller on top by setting controller.type = "
                          "\"servo\" (or \"lqr\", ...) in the [controller] table below, or with --set "
                          "controller.type=servo on flexarm run: its feedback then acts on the tracking error.")
                atomic_write_text(paths["toml"], config_toml(replay, header=header))
            else:  # (not written: the earlier plan's replay goes with the rest of its set)
                paths.pop("toml")
        return {k: str(v) for k, v in paths.items()}


#: The record of the files :meth:`Plan.write` writes into its folder as one set
#: (:func:`flexarm.fileio.written_together`).
PLAN_RECORD = ".flexarm-plan.json"

#: Every file :meth:`Plan.write` may write (states.csv: a plan whose reference does not give every coordinate),
#: checked before the planning (:func:`flexarm.fileio.check_set_files`).
PLAN_FILES = ("reference.csv", "efforts.csv", "states.csv", "plan.json", "plan.toml")


def _toml_value(value) -> str:
    """A value as a --set value (TOML: strings quoted, booleans lower case, floats exact)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(float(value))

# ------------------------------------------------------------------------------------------------ planning
def minimum_rigid_time(distance: float, inertia: float, u_max: float, v_max: float = math.inf) -> float:
    """The shortest rest-to-rest time of a double integrator I ẍ = u with |u| ≤ u_max (and |ẋ| ≤ v_max): bang-bang
    2√(I d/u_max), or accelerate-cruise-decelerate d/v + v I/u_max once v_max is reached, s."""
    d = abs(float(distance))
    if d == 0.0:
        return 0.0
    a = u_max / inertia
    if math.isfinite(v_max) and d > v_max**2 / a:
        return d / v_max + v_max / a
    return 2.0 * math.sqrt(d / a)


def planned_goal(config) -> dict:
    """The coordinates a plan of ``config`` moves -> their goals by default (the scenario's reference): r (m), θ and
    φ (rad) of the arm, x1 (m) of the two masses.  Read from the configuration alone (no planning model, so no
    CasADi): a goal naming another coordinate is refused before the planner is imported."""
    if config.plant_settings.reads_arm:
        return {"r": config.reference.r, "theta": config.reference.theta, "phi": config.reference.phi}
    return {"x1": config.two_mass.reference_x1}


def check_goal(config, request: PlanRequest) -> dict:
    """:func:`planned_goal` of ``config``, once the coordinates ``request.goal`` names are found among them.

    Raises
    ------
    ParameterError
        Naming the goal's coordinates ``config``'s plant has not (as the caller gave them: ``goal['q']``,
        ``flexarm plan``'s ``--to q``), and those it has.
    """
    default_goal = planned_goal(config)
    unknown = [k for k in request.goal if k not in default_goal]
    if unknown:
        raise ParameterError(f"{request.entries('goal', unknown)}: no such coordinate to move (the goals are of "
                             f"{', '.join(default_goal)})")
    # the efforts planned (planning_model's actuated inputs): a misspelt one was refused only after the command
    # said it was planning (and once CasADi was imported)
    from ..plants import plant_class

    names = tuple(plant_class(config).input_names)
    inputs = names if config.plant_settings.reads_arm else names[:1]  # (the two masses: F1 alone is planned)
    for key in ("limits", "rate_limits"):
        bad = [k for k in getattr(request, key) if k not in inputs]
        if bad:
            raise ParameterError(f"{request.entries(key, bad)}: no such input (the planned inputs are "
                                 f"{', '.join(inputs)})")
    return default_goal


def plan_motion(config, request: PlanRequest | None = None, verbose: bool = False, warm: "Plan | None" = None) -> Plan:
    """Plan the move ``request`` asks for on the arm (or two-mass model) of ``config``.

    ``warm``: a plan of the same move (e.g. on a coarser grid, which the simulation did not confirm) to start
    from instead of the ZVD-shaped S-curve: its states, accelerations and efforts interpolated onto the new grid.

    Raises
    ------
    TypeError
        If ``config`` is not a RunConfig or ``request`` not a PlanRequest (or None).
    ParameterError
        For a request the configuration cannot meet before any solving: an unknown coordinate or input, a goal
        outside the stroke or the bounds, an infinite effort limit on a time-optimal move, a duration shorter
        than the limits allow (checked on the rigid axes), what the planner cannot model.
    PlanningFailed
        When IPOPT returns no plan (infeasible, or not converged); its ``plan`` holds what it returned.
    """
    from .collocation import Setup, solve
    from .model import planning_model
    from .warm_start import warm_start

    # (a scenario's name as config was AttributeError: 'str' object has no attribute 'plant', a dict as the
    # request "'dict' object has no attribute 'goal'", an empty dict the default request, silently)
    require_config(config, "plan_motion(config, request)")
    if request is not None and not isinstance(request, PlanRequest):
        hint = ": PlanRequest(**request) makes one of a dict" if isinstance(request, dict) else ""
        raise TypeError(f"plan_motion(config, request): request must be a PlanRequest (e.g. PlanRequest(residual=1e-4))"
                        f" or None, not {type(request).__name__} {request!r:.60}{hint}")
    request = request or PlanRequest()
    default_goal = check_goal(config, request)  # (before the planning model, which imports CasADi)
    model = planning_model(config)
    dof = model.dof
    ctrl = list(model.controlled)
    names = model.coordinates
    goal = {k: float(request.goal.get(k, v)) for k, v in default_goal.items()}
    goal_vec = np.array([goal[names[c]] for c in ctrl])
    # ---------------------------------------------------------------- bounds
    q_low = np.full(dof, -np.inf)
    q_high = np.full(dof, np.inf)
    if model.stroke is not None:
        q_low[0], q_high[0] = model.stroke
    for name, (lo, hi) in request.bounds.items():
        if name not in names[: max(ctrl) + 1] or names.index(name) not in ctrl:
            raise ParameterError(f"{request.named('bounds', name)}: no such coordinate (bounds apply to "
                                 f"{', '.join(default_goal)})")
        i = names.index(name)
        q_low[i], q_high[i] = max(q_low[i], lo), min(q_high[i], hi)
        if not q_low[i] < q_high[i]:
            raise ParameterError(f"{request.given('bounds', request.bound_text(name), name)} leaves nothing of the "
                                 f"stroke [{model.stroke[0]:g}, {model.stroke[1]:g}] m")
    for k, c in enumerate(ctrl):
        where = "the stroke of r" if (c == 0 and model.kind == "arm" and names[c] not in request.bounds) else \
            request.named("bounds", names[c])
        for value, what in ((goal_vec[k], "goal"), (model.q0[c], "initial value")):
            if not q_low[c] <= value <= q_high[c]:
                given = request.given("goal", f"{value:g}", names[c]) if what == "goal" else \
                    f"initial.{names[c]} = {value:g}"
                if what == "goal" and names[c] not in request.goal:  # (the scenario's, named "--to r=2", not given)
                    key = f"reference.{names[c]}" if model.kind == "arm" else f"two_mass.reference_{names[c]}"
                    given = f"the scenario's goal {key} = {value:g} (no {request.named('goal', names[c])} given)"
                raise ParameterError(f"{given} is unreachable: the {what} lies outside {where} "
                                     f"[{q_low[c]:g}, {q_high[c]:g}] {model.units[c]}")
    # ---------------------------------------------------------------- limits
    act = list(model.actuated)
    config_limits = dict(zip(("F_c", "T_c_theta", "T_c_phi"), config.limits.u_max())) if model.kind == "arm" else {}
    for key, given in (("limits", request.limits), ("rate_limits", request.rate_limits)):
        bad = [k for k in given if k not in model.inputs or model.inputs.index(k) not in act]
        if bad:
            raise ParameterError(f"{request.entries(key, bad)}: no such input (the planned inputs are "
                                 f"{', '.join(model.inputs[a] for a in act)})")
    limits, rates = {}, {}
    for a in act:
        name = model.inputs[a]
        value = float(request.limits.get(name, config_limits.get(name, math.inf)))
        if not math.isfinite(value):
            source = f"limits.{name}" if name in config_limits else request.named("limits", name)
            fix = f"{request.named('limits')} {name}=VALUE or --set limits.{name}=VALUE" if request.option("limits") \
                else f"limits={{{name!r}: VALUE}} or the configuration's limits.{name}"
            raise ParameterError(f"{source} = inf: the planner needs a finite limit on every effort it plans (the "
                                 f"time-optimal move with an unlimited {name} takes no time); give {fix} (N or N·m)")
        limits[name] = value
        rates[name] = float(request.rate_limits.get(name, math.inf))
    u_max = np.array([limits[model.inputs[a]] for a in act])
    rate = np.array([rates[model.inputs[a]] for a in act])
    v_max = np.full(dof, np.inf)
    for name, value in request.velocity_limits.items():
        if name not in default_goal:
            raise ParameterError(f"{request.named('velocity_limits', name)}: no such coordinate (of "
                                 f"{', '.join(default_goal)})")
        v_max[names.index(name)] = value
    # ---------------------------------------------------------------- rest states, frequencies
    q_goal, u_goal = model.equilibrium(goal_vec)
    q_start_eq, u_pre = model.equilibrium(model.q0[ctrl])
    if np.any(np.abs(u_goal[act]) > u_max):
        raise ParameterError(f"holding the goal needs efforts {u_goal[act].tolist()} beyond the limits "
                             f"{u_max.tolist()}: raise the limits (N, N·m)")
    omega, omega_max, M_ff, K_ff = 0.0, 0.0, None, None
    if model.flexible:
        M_ff, K_ff = model.flexible_matrices(q_goal)
        from scipy.linalg import eigh

        w2 = eigh(K_ff, M_ff, eigvals_only=True)
        omega = float(math.sqrt(max(w2.min(), 0.0)))
        omega_max = max(model.highest_frequency(q) for q in (q_start_eq, q_goal))
    # ---------------------------------------------------------------- lower bound and the duration
    inertia_samples = np.array([np.asarray(model.inertia(q)).ravel() for q in _stroke_samples(model, q_low, q_high)])
    lower = 0.0
    for k, c in enumerate(ctrl):
        if model.bounds_time(k):
            smallest = float(inertia_samples[:, k].min())
            lower = max(lower, minimum_rigid_time(goal_vec[k] - model.q0[c], smallest, u_max[k], v_max[c]))
    # the plan is replayed by a run of horizon T + 1 s (plan.toml), which holds at most MAX_OUTPUT_SAMPLES output
    # samples: a longer move has no replay (--limit F_c=1e-300, a move of ~1e150 s, was a ZeroDivisionError from
    # the warm start's underflowing jerk; --duration 1e300 ran IPOPT for half a minute before it failed)
    from ..parameters.solver import MAX_OUTPUT_SAMPLES

    step = float(config.solver.output_step)
    longest = step * MAX_OUTPUT_SAMPLES - 1.0
    replay = (f"the longest move a run replays at solver.output_step = {step:g} s ({MAX_OUTPUT_SAMPLES:,} output "
              f"samples, less 1 s at rest)")
    if request.duration is not None and not request.duration <= longest:
        raise ParameterError(f"{request.given('duration', f'{request.duration:g}')} is out of range: must be > 0 and "
                             f"<= {longest:g} s, {replay}")
    if not lower <= longest:
        k = max(range(len(ctrl)), key=lambda k: minimum_rigid_time(
            goal_vec[k] - model.q0[ctrl[k]], float(inertia_samples[:, k].min()), u_max[k], v_max[ctrl[k]])
            if model.bounds_time(k) else 0.0)
        name, c = model.inputs[act[k]], ctrl[k]
        given = request.given("limits", f"{u_max[k]:g}", name) if name in request.limits else \
            f"limits.{name} = {u_max[k]:g}"
        if minimum_rigid_time(goal_vec[k] - model.q0[c], float(inertia_samples[:, k].min()), u_max[k],
                              math.inf) <= longest:  # the effort makes it in time: the rate limit does not
            given = request.given("velocity_limits", f"{v_max[c]:g}", names[c])
        raise ParameterError(f"{given} is out of range: within it the move of {names[ctrl[k]]} by "
                             f"{abs(goal_vec[k] - model.q0[ctrl[k]]):g} {model.units[ctrl[k]]} needs at least "
                             f"{lower:.4g} s (at the limits), more than {longest:g} s, {replay}: raise it")
    # a rate limit the move cannot be made within before a replay's end (--rate-limit F_c=1e-300: IPOPT ran 10 min
    # to its iteration limit): the jerk of an axis I ẍ = u is at most rate/I, and a rest-to-rest move of d under a
    # jerk limit J takes (32 d/J)^(1/3) at least (four jerk arcs of ±J)
    for k, c in enumerate(ctrl):
        d = abs(goal_vec[k] - model.q0[c])
        if model.bounds_time(k) and math.isfinite(rate[k]) and d > 0:
            jerk_time = (32.0 * d * float(inertia_samples[:, k].min()) / rate[k]) ** (1.0 / 3.0)
            if not jerk_time <= longest:
                name = model.inputs[act[k]]
                raise ParameterError(f"{request.given('rate_limits', f'{rate[k]:g}', name)} is out of range: within "
                                     f"it the move of {names[c]} by {d:g} {model.units[c]} needs at least "
                                     f"{jerk_time:.4g} s (the effort's rate at its limit), more than {longest:g} s, "
                                     f"{replay}: raise it")
    if request.duration is not None and request.duration < lower * (1 - 1e-9):
        k = max(range(len(ctrl)), key=lambda k: minimum_rigid_time(
            goal_vec[k] - model.q0[ctrl[k]], float(inertia_samples[:, k].min()), u_max[k], v_max[ctrl[k]])
            if model.bounds_time(k) else 0.0)
        name = model.inputs[act[k]]
        raise ParameterError(f"{request.given('duration', f'{request.duration:g} s')} is infeasible: with {name} "
                             f"within ±{u_max[k]:g} the move of {names[ctrl[k]]} by "
                             f"{abs(goal_vec[k] - model.q0[ctrl[k]]):g} {model.units[ctrl[k]]} needs at least "
                             f"{lower:.4g} s (bang-bang at the limit); give a longer {request.named('duration')} or a "
                             f"larger {request.named('limits', name)}")
    # ---------------------------------------------------------------- residual bound
    energy_bound, tip_gain = None, None
    flex = list(model.flexible)
    if model.tip is not None and flex:
        tip_gain = model.tip_compliance(q_goal)
    if request.residual is not None:
        free_controlled = [c for k, c in enumerate(ctrl) if not model.driven[k]]
        if model.tip is None or np.any(np.asarray(model.tip)[:, free_controlled] != 0):
            exact = f"no {request.named('residual')}" if request.option("residual") else "residual=None"
            raise ParameterError(f"{request.named('residual')} bounds the deflection's free vibration after the move; "
                                 f"the {model.kind} model's deflection moves with a coordinate no drive holds: plan "
                                 f"exact rest ({exact})")
        if tip_gain is None:
            raise ParameterError(f"{request.named('residual')} needs a flexible model with a tip (modes.n >= 1)")
        # the plan's end state leaves RESIDUAL_MARGIN of the bound: the rest is for the discretisation's error,
        # which only the simulation sees (the fast case at the full bound: 0.99999 of it simulated)
        # (--residual 1e300: the squared bound overflowed, an OverflowError traceback) at most the bound whose energy
        # is the largest double, rounded down to 3 digits
        # (--residual 1e-300: the squared bound underflowed to an energy bound of 0, IPOPT's Invalid_Number_Detected
        # at its first iteration, exit 3) at least the bound whose energy is the smallest normal double, rounded up
        largest = math.sqrt(2.0 * tip_gain) * math.sqrt(np.finfo(float).max) / RESIDUAL_MARGIN
        digits = 10.0 ** math.floor(math.log10(largest) - 2)
        smallest = math.sqrt(2.0 * tip_gain) * math.sqrt(np.finfo(float).tiny) / RESIDUAL_MARGIN
        small_digits = 10.0 ** math.floor(math.log10(smallest) - 2)
        check_real(request.named("residual"), request.residual, lo=math.ceil(smallest / small_digits) * small_digits,
                   hi=math.floor(largest / digits) * digits,
                   what="residual tip vibration after the move, m: its vibration energy must be a finite, normal "
                        "double")
        energy_bound = (RESIDUAL_MARGIN * request.residual) ** 2 / (2.0 * tip_gain)
    # ---------------------------------------------------------------- warm start and scales
    u_start = u_pre[act] if _at_rest(model) else np.zeros(len(act))
    guess = warm_start(model, model.q0, q_goal, u_start, u_goal[act], u_max, v_max, omega)
    T0 = guess.T
    if request.objective == "time":
        T_bounds = (max(0.5 * lower, 0.02 * T0), request.duration or max(20.0 * T0, 2.0 * lower))
    else:
        T_bounds = (request.duration, request.duration)
        T0 = request.duration
    scales = _scales(model, goal_vec, u_max, max(T0, lower, 1e-3), omega, M_ff, K_ff)
    N = request.intervals or DEFAULT_INTERVALS[model.kind]
    degree = request.degree or (5 if (model.kind == "arm" and model.flexible) else 3)
    # the grid's step at the shortest duration the limits allow, against the fastest flexible mode of the move
    resolves = omega_max * max(lower, 0.02 * T0) / N <= 1.0
    ramps = request.efforts == "ramps" or (request.efforts == "auto" and not resolves)
    mesh = graded_mesh(model, guess, N) if (model.flexible and not resolves) else None
    auto_rates = []
    if ramps and request.efforts == "auto":
        # efforts the grid can represent: a full swing -u_max -> +u_max takes SWING_FRACTION of the rigid bound
        # at least (whatever the grid).  A faster change excites the bending modes the grid does not resolve (the
        # discretisation damps them, the arm does not): the simulated residual of the fast case was 6x the bound
        # with one-interval swings (docs/planning.md)
        swing = SWING_FRACTION * max(lower, 0.02 * T0)
        for j, a in enumerate(act):
            if not np.isfinite(rate[j]):
                rate[j] = 2.0 * u_max[j] / swing
                rates[model.inputs[a]] = float(rate[j])
                auto_rates.append(model.inputs[a])
    setup = Setup(objective=request.objective, intervals=N, degree=degree, q0=model.q0, qd0=model.qd0,
                  goal=goal_vec, u_max=u_max, rate=rate, v_max=v_max, q_low=q_low, q_high=q_high, T_bounds=T_bounds,
                  regularization=request.regularization, max_iterations=request.max_iterations, guess=guess,
                  scales=scales, energy_bound=energy_bound, q_rest=q_goal, M_ff=M_ff, K_ff=K_ff,
                  u_pre=u_start, verbose=verbose, smoothing=(request.smoothing if request.smoothing is not None else (RAMP_SMOOTHING if ramps else 0.0)),
                  ramps=ramps, mesh=mesh)
    warm_s = guess.T
    if request.objective != "time":
        guess.stretch_to(request.duration)

    coarse = None
    if request.coarse and N >= 2 * COARSE_INTERVALS:
        # a coarse plan first (a few seconds): the fine one then starts near its solution and needs a fraction
        # of the iterations it needs from the S-curve
        from dataclasses import replace

        coarse_mesh = graded_mesh(model, guess, COARSE_INTERVALS) if mesh is not None else None
        coarse = solve(model, replace(setup, intervals=COARSE_INTERVALS, degree=3, mesh=coarse_mesh))
        if coarse.status in SOLVED:
            setup = _started_from(setup, coarse)
    if warm is not None and coarse is None:
        setup = _started_from(setup, warm.solution)
    solution = solve(model, setup)
    if coarse is not None:
        solution.cpu_time_s += coarse.cpu_time_s
        solution.wall_time_s += coarse.wall_time_s
        solution.stages = [{"intervals": COARSE_INTERVALS, "degree": 3, "status": coarse.status,
                            "iterations": coarse.iterations, "cpu_time_s": coarse.cpu_time_s, "duration_s": coarse.T},
                           {"intervals": N, "degree": degree, "status": solution.status,
                            "iterations": solution.iterations, "cpu_time_s": solution.cpu_time_s - coarse.cpu_time_s,
                            "duration_s": solution.T}]
    plan = Plan(config=config, request=request, model=model, solution=solution, limits=limits, rate_limits=rates,
                goal=goal, lower_bound_s=lower, warm_start_s=float(warm_s),
                shaped_frequency=omega, residual_bound=request.residual, tip_gain=tip_gain, highest_frequency=omega_max, degree=degree,
                rest_state=q_goal,
                notes=[f"effort rate limits of {', '.join(auto_rates)} set automatically (a full swing over "
                       f"{SWING_FRACTION:g} of the rigid bound): the grid does not resolve the fastest flexible mode "
                       f"({omega_max:.4g} rad/s)"] if auto_rates else [])
    if not plan.success:
        raise PlanningFailed(plan.failure_message(), plan)
    return plan


def _started_from(setup, solution):
    """``setup`` started from a solved plan of the same move (another grid) instead of the S-curve."""
    from dataclasses import replace

    from .warm_start import SolutionGuess

    # near a solution: a small barrier parameter keeps IPOPT from pushing the start away from the bounds
    return replace(setup, guess=SolutionGuess(solution), options={
        **setup.options, "ipopt.mu_init": 1e-5, "ipopt.bound_push": 1e-6, "ipopt.bound_frac": 1e-6})


def graded_mesh(model, guess, intervals: int, floor: float = 0.3, samples: int = 41) -> np.ndarray:
    """Shares of T of the intervals (sum 1), shorter where the arm's fastest flexible mode is faster along the
    warm start's path (the bending frequencies grow as 1/r² as the beam retracts): each interval spans the same
    ∫ ω dt, ω floored at ``floor`` times its largest value."""
    t = np.linspace(0.0, guess.T, samples)
    q = guess.state(t)[:, : model.dof]
    w = np.array([model.highest_frequency(qk) for qk in q])
    w = np.maximum(w, floor * w.max()) if w.max() > 0 else np.ones_like(w)
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
    nodes = np.interp(np.linspace(0.0, cumulative[-1], intervals + 1), cumulative, t) / guess.T
    nodes[0], nodes[-1] = 0.0, 1.0
    return np.diff(nodes)


def _at_rest(model) -> bool:
    return bool(np.all(model.qd0 == 0.0))


def _stroke_samples(model, q_low, q_high, n: int = 21):
    """Configurations over the controlled coordinates' reachable box (where the smallest inertia is taken)."""
    out = []
    for s in np.linspace(0.0, 1.0, n):
        q = np.array(model.q0, dtype=float)
        for c in model.controlled:
            lo = q_low[c] if math.isfinite(q_low[c]) else q[c] - 1.0
            hi = q_high[c] if math.isfinite(q_high[c]) else q[c] + 1.0
            q[c] = lo + s * (hi - lo)
        out.append(q)
    return out


def _scales(model, goal_vec, u_max, T, omega, M_ff, K_ff) -> dict:
    """Variable scales: the controlled coordinates' moves, the quasi-static deflection the largest
    accelerations cause in the flexible ones, and their frequencies; the residual rows in force units."""
    dof = model.dof
    ctrl, flex = list(model.controlled), list(model.flexible)
    q = np.ones(dof)
    qd = np.ones(dof)
    qdd = np.ones(dof)
    move = np.abs(goal_vec - model.q0[ctrl])
    q[ctrl] = np.maximum(move, 0.05)
    qd[ctrl] = 2.0 * q[ctrl] / T
    qdd[ctrl] = 4.0 * q[ctrl] / T**2
    if flex:
        import casadi as ca

        qs = ca.SX.sym("q", dof)
        a = ca.SX.sym("a", dof)
        R = model.residual(qs, ca.SX.zeros(dof), a, ca.SX.zeros(len(model.inputs)))
        Ma = np.asarray(ca.Function("m", [qs, a], [ca.jacobian(R, a)])(model.q0, np.zeros(dof)))
        coupling = np.abs(Ma[np.ix_(flex, ctrl)]) @ qdd[ctrl]
        static = np.abs(np.linalg.solve(K_ff, coupling)) if K_ff is not None else coupling
        w = np.sqrt(np.maximum(np.diag(K_ff) / np.diag(M_ff), 1e-12)) if K_ff is not None else np.ones(len(flex))
        q[flex] = np.maximum(static, 1e-6)
        qd[flex] = q[flex] * np.maximum(w, 2.0 / T)
        qdd[flex] = q[flex] * np.maximum(w, 2.0 / T) ** 2
    inertia = np.abs(np.diag(_mass_diagonal(model)))
    residual = np.where([i in ctrl and model.driven[ctrl.index(i)] for i in range(dof)], qdd, inertia * qdd)
    return {"q": q, "qd": qd, "qdd": qdd, "T": T, "residual": np.maximum(residual, 1e-12)}


def _mass_diagonal(model):
    import casadi as ca

    dof = model.dof
    a = ca.SX.sym("a", dof)
    R = model.residual(ca.DM(model.q0), ca.DM.zeros(dof), a, ca.DM.zeros(len(model.inputs)))
    return np.asarray(ca.Function("m", [a], [ca.jacobian(R, a)])(np.zeros(dof)))
