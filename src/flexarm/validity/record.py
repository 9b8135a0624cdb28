"""The model's validity, monitored (docs/model.md, the section of that name): what a run says, after it ended,
about where it stopped describing the arm, and the summary that says so first.

The checks themselves are state events of every arm run, evaluated while it runs (:mod:`flexarm.validity`:
r_min, the singular-matrix flag with its condition number, r leaving (0, L2] and coming back, the peaks of r
beyond L2, |tip deflection|/r beyond ``solver.max_relative_deflection`` and the divergence limit).  This
module reads what they found:

- :func:`mark_diverged` gives a run that stopped on the ``diverged`` event, or whose model broke down after
  t = 0 (:data:`BREAKDOWNS`) with its tip deflection already running away, the status ``"diverged"`` (exit 3;
  everything computed up to then is kept);
- :func:`finalize` (called by :func:`flexarm.runner.run` on every path) closes the end-stop contacts still on
  at the end (:mod:`flexarm.elements.contact`), applies the deflection limits to the output samples where the
  run took a path that does not evaluate them as events (the compiled kernel for a tip that is not linear in q),
  and writes
  the validity record ``result.metadata["validity"]``: the largest |tip|/r and when, the geometry excursions
  (peak r and its time, total time outside, whether r came back), the end-stop contacts and the friction
  screws' events;
- :func:`validity_lines` is what the run summary prints first, before any final value.
"""

from __future__ import annotations

import math

import numpy as np

from ..run_warnings import RunWarning
from .checks import DIVERGED, MAX_RELATIVE_DEFLECTION, relative_deflection


#: Stops at which the model itself broke down (the run could not go on); after a tip deflection that had
#: already left the small-deflection model, such a stop is the end of a divergence (:func:`mark_diverged`).
BREAKDOWNS = ("non_finite_state", "singular_mass_matrix", "step_collapse", "solver_failure", "model_failure")


def mark_diverged(result, max_relative_deflection: float = MAX_RELATIVE_DEFLECTION, plant=None) -> None:
    """Status ``"diverged"`` (in place) for a run that stopped on the ``diverged`` event, or whose model broke
    down after t = 0 (:data:`BREAKDOWNS`: a state that stopped being finite, a singular mass matrix, a step
    size or solver that collapsed) while its tip deflection was already running away: |tip|/r above
    ``max_relative_deflection`` at the last sample or, with ``plant``, at the stop's state.  The tip deflection
    grew until the model broke down: a divergence, whichever limit the path met first (the reference path
    locates |tip|/r = ``solver.diverged_relative_deflection`` within a step; where the ratio is checked on the
    output samples instead, the compiled path's for a tip not linear in q, the run may meet the singular mass
    matrix first).  A breakdown with the tip
    still within the small-deflection model (an absurd input that overflows the model at once, a geometric
    singularity) keeps the engine's ``failed``."""
    if result.status in ("completed", DIVERGED) or not result.events:
        return
    last = result.events[-1]
    kind = last.get("kind")
    ran_away = kind == DIVERGED
    if kind in BREAKDOWNS and last.get("time", 0.0) > 0.0:
        ratios = _relative_deflection(result)
        sample = float(ratios[-1]) if ratios.size else None
        at_stop = _stop_deflection(last, plant)
        seen = []
        if sample is not None and not sample <= max_relative_deflection:  # NaN: the tip is no longer finite
            seen.append(f"{sample:.3g} at the last sample, t = {result.t[-1]:.6g} s")
        if at_stop is not None and at_stop > max_relative_deflection:
            seen.append(f"{at_stop:.3g} at the stop")
            last["relative_deflection"] = at_stop
        ran_away = bool(seen)
        if ran_away:
            result.message = (f"diverged: the tip deflection grew beyond the small-deflection model (|tip|/r "
                              f"{'; '.join(seen)}; solver.max_relative_deflection = {max_relative_deflection:g}) "
                              f"until the model broke down: {result.message}")
    if ran_away:
        result.status = DIVERGED
        if not result.message.startswith("diverged"):
            result.message = "diverged: " + result.message


def _stop_deflection(event, plant) -> float | None:
    """|tip deflection|/r at a stop event's state (None without a plant or a state)."""
    state = event.get("state")
    # only an arm (flexarm.plant_protocol.ArmPlant) has a tip
    if plant is None or not plant.checks_telescoping_geometry or not state or len(state) < plant.dof:
        return None
    q = np.asarray(state[: plant.dof], dtype=float)
    try:
        with np.errstate(all="ignore"):
            V, W = plant.tip_deflection(q)
            return float(relative_deflection(np.array([V]), np.array([W]), np.array([q[0]]))[0])
    except (OverflowError, FloatingPointError, ValueError, ZeroDivisionError):
        return math.nan


# --------------------------------------------------------------------------- after the run


def _relative_deflection(result) -> np.ndarray:
    if "tip_V" not in result.data or not len(result.t):
        return np.zeros(0)
    with np.errstate(all="ignore"):
        return relative_deflection(result["tip_V"], result["tip_W"], result["r"])


def _truncate(result, count: int) -> None:
    for key in list(result.data):
        result.data[key] = result.data[key][:count]


#: The validity checks :func:`finalize` can apply to the output samples (the kinds of their events).
SAMPLE_CHECKS = frozenset({"small_deflection", DIVERGED})


def _check_samples(result, config, plant, checks=SAMPLE_CHECKS) -> None:
    """The deflection limits ``checks`` (of :data:`SAMPLE_CHECKS`) on the output samples, for a run whose path
    did not evaluate them as events."""
    s = config.solver
    ratio = _relative_deflection(result)
    bad = ~np.isfinite(ratio)
    none = np.zeros(0, dtype=int)
    over_hard = np.flatnonzero(bad | (ratio >= s.diverged_relative_deflection)) if DIVERGED in checks else none
    over_soft = np.flatnonzero(bad | (ratio > s.max_relative_deflection)) if "small_deflection" in checks else none
    labels = [k for k in result.data if k != "t"]
    if over_soft.size:
        i = int(over_soft[0])
        text = (f"|tip deflection|/r exceeded solver.max_relative_deflection = {s.max_relative_deflection:g} by "
                f"t = {result.t[i]:.6g} s (seen on the output samples)")
        result.add_warnings([RunWarning("small_deflection", text,
                                        {"max_relative_deflection": s.max_relative_deflection,
                                         "time": float(result.t[i])})])
        result.events.append({"kind": "small_deflection", "time": float(result.t[i]), "message": text,
                              "state": [float(result[k][i]) for k in labels[: 2 * plant.dof]],
                              "relative_deflection": float(ratio[i]) if np.isfinite(ratio[i]) else None})
        if s.validity == "strict" and result.status == "completed":
            _truncate(result, i + 1)
            result.status, result.message = "failed", text + "; stopped (solver.validity = 'strict')"
            # the strict run ends at that sample: a divergence later in the samples is not part of it
            over_hard = over_hard[over_hard <= i]
            result.events[:] = [e for e in result.events if float(e.get("time", 0.0)) <= result.t[i]]
    if over_hard.size:
        i = int(over_hard[0])
        text = (f"diverged: |tip deflection|/r reached solver.diverged_relative_deflection = "
                f"{s.diverged_relative_deflection:g} by t = {result.t[i]:.6g} s (seen on the output samples)")
        result.events.append({"kind": DIVERGED, "time": float(result.t[i]), "message": text,
                              "state": [float(result[k][i]) for k in labels[: 2 * plant.dof]]})
        _truncate(result, i + 1)
        result.status, result.message = DIVERGED, text
        # what the run found after the samples end is not part of this (truncated) run
        result.events[:] = [e for e in result.events if e is result.events[-1] or e.get("time", 0.0) <= result.t[i]]
    # the findings on the samples join the run's events in time order (a stable sort keeps simultaneous ones)
    result.events.sort(key=lambda e: float(e.get("time", 0.0)))


#: How the end stops' peak force is found: the true peak, not the largest output sample (which misses it by
#: up to a few per cent: a 10 ms contact spans a few samples).
PEAK_FORCE_FROM = ("the contacts' force-peak events (dF/dt = 0 located by the integrator's event search), "
                   "not the output samples")


def largest_stop_force(end_stops: dict) -> float:
    """The largest end-stop force of a run (N) from its validity record's ``end_stops``: the largest peak of
    its contacts (each located by its force-peak event, :mod:`flexarm.elements.contact`); 0 without contacts.
    The run summary, ``run.json`` and the reports all quote this one number."""
    peaks = [float(e["peak_force"]) for e in end_stops.get("releases", ()) if e.get("peak_force") is not None]
    return max(peaks, default=0.0)


def finalize(result, config, plant, controller=None, evaluated_events: bool | frozenset[str] = True,
             loop=None) -> None:
    """Status ``diverged``, contacts still on, the sample checks and the validity record (in place).

    ``evaluated_events``: which of the deflection checks (:data:`SAMPLE_CHECKS`) the run's path evaluated as
    events: True all (the reference path), False none, or the set of their kinds (the compiled path:
    :func:`flexarm.compiled.hybrid.evaluated_checks`, both where the kernel has the tip's witness); the others
    are applied to the output samples.  ``loop``: the closed loop of ``plant`` and
    ``controller`` (:class:`flexarm.simulator.ClosedLoop`) that the event sources still in contact at the end
    see when they close their records; without it (or a controller) they are left open."""
    if not plant.checks_telescoping_geometry:  # not an arm (the two masses): no geometry, tip or contacts to record
        return
    if isinstance(evaluated_events, bool):
        checks = frozenset() if evaluated_events else SAMPLE_CHECKS
    else:
        checks = SAMPLE_CHECKS - frozenset(evaluated_events)
    if checks:
        _check_samples(result, config, plant, checks)
    mark_diverged(result, config.solver.max_relative_deflection, plant)
    if controller is not None and loop is not None and len(result.t):
        _finish_contacts(result, plant, controller, loop)
    note = config.reference_r_note(float(config.reference.r)) if config.plant_settings.reads_arm else ""
    if note:
        result.add_warnings([RunWarning("reference_outside_model", note, {"reference.r": float(config.reference.r)})],
                            first=True)
    if config.end_stops_active:
        r_min, r_max = config.stroke()
        target = float(config.reference.r)
        if not r_min <= target <= r_max:
            end = r_max if target > r_max else r_min
            result.add_warnings([RunWarning(
                "reference_beyond_stroke",
                f"the r reference {target:g} m lies beyond the stroke's end {end:g} m: r stops on the end stop and "
                "the r servo's integrator winds up against it", {"reference.r": target, "stroke_end": end})],
                first=True)
    result.metadata["validity"] = validity_record(result, config, plant)


def _finish_contacts(result, plant, controller, loop) -> None:
    from ..events import EventContext

    sources = plant.event_sources  # each closes what it still has on (EventSource.finish; nothing by default)
    if not sources:
        return
    d = plant.dof
    labels = list(plant.coordinate_labels)
    names = labels + [c + "_dot" for c in labels] + list(controller.state_names)
    x = np.array([result[c][-1] for c in names], dtype=float)
    t = float(result.t[-1])
    context = EventContext(plant=plant, controller=controller, loop=loop, t_end=t)
    for source in sources:
        for record in source.finish(t, x, context):
            result.events.append({**record, "state": [float(v) for v in x[: 2 * d]]})


def _excursions(result, L2: float) -> dict:
    """r beyond L2: first exit, the peak (exact from geometry_peak events when there are any), total time
    outside, whether r came back."""
    events = result.events
    exits = [e["time"] for e in events if e.get("kind") == "geometry_exit" and "exceeded" in e.get("message", "")]
    returns = [e["time"] for e in events if e.get("kind") == "geometry_return"]
    r = np.asarray(result["r"]) if len(result.t) else np.zeros(0)
    last = float(result.t[-1]) if len(result.t) else 0.0
    # a run that stopped after its last sample (a singular mass matrix, say) ends at the stop's located state: it
    # said "0 s outside in total", "peak 2 m" at the exit, and outside_at_end false, of a run stopped at r = 2.51 m
    stop = next((e for e in reversed(events) if "state" in e and float(e["time"]) > last), None)
    r_end = float(stop["state"][0]) if stop is not None else (float(r[-1]) if r.size else 0.0)
    outside_now = bool((r.size or stop is not None) and r_end > L2)
    if not exits and not (r.size and r.max() > L2):
        return {"left": False}
    peaks = [e for e in events if e.get("kind") == "geometry_peak"]
    if peaks:
        best = max(peaks, key=lambda e: e.get("r", e["state"][0]))
        peak, peak_time, exact = float(best.get("r", best["state"][0])), float(best["time"]), True
    else:
        i = int(np.argmax(r))
        peak, peak_time, exact = float(r[i]), float(result.t[i]), False
    crossing = next((e for e in events if e.get("kind") == "geometry_exit" and "exceeded" in e.get("message", "")),
                    None)
    if crossing is not None and peak <= L2 and "state" in crossing:
        # no sample beyond L2: the run stopped at the exit (strict geometry), whose located r is the largest
        peak, peak_time, exact = float(crossing["state"][0]), float(crossing["time"]), True
    if stop is not None and r_end > peak:  # (the stop's located r beyond every peak and sample)
        peak, peak_time, exact = r_end, float(stop["time"]), True
    # time outside: the exit/return intervals, the last one open until the end if r is still outside; the end is
    # the last sample or a located crossing after it (a run stopped at the exit has its samples before it)
    end = max([last, *exits, *returns, *([float(stop["time"])] if stop is not None else [])])
    spans, total = sorted([(t, 1) for t in exits] + [(t, -1) for t in returns]), 0.0
    start = None
    for t, kind in spans:
        if kind == 1 and start is None:
            start = t
        elif kind == -1 and start is not None:
            total, start = total + t - start, None
    if start is not None:
        total += end - start
    if not exits:  # no events (sampled check): from the samples
        dt = np.diff(result.t)
        total = float(np.sum(dt[(r[:-1] > L2) & (r[1:] > L2)]))
    return {"left": True, "first_exit": exits[0] if exits else None, "peak_r": peak, "peak_time": peak_time,
            "peak_exact": exact, "time_outside": total, "came_back": bool(returns) and not outside_now,
            "outside_at_end": outside_now, "returns": len(returns)}


def validity_record(result, config, plant) -> dict:
    """The run's validity in numbers (SI): deflection ratio, geometry excursions, contacts, friction events."""
    ratio = _relative_deflection(result)
    finite = ratio[np.isfinite(ratio)]
    record = {"status": result.status, "max_relative_deflection": config.solver.max_relative_deflection,
              "diverged_relative_deflection": config.solver.diverged_relative_deflection,
              "validity": config.solver.validity, "L2": plant.arm.L2}
    # the largest |tip|/r: on the samples, or at a located crossing (the divergence stop lies between samples)
    peaks = [(float(e["relative_deflection"]), float(e["time"])) for e in result.events
             if isinstance(e.get("relative_deflection"), float) and np.isfinite(e["relative_deflection"])]
    if finite.size:
        i = int(np.nanargmax(np.where(np.isfinite(ratio), ratio, -np.inf)))
        peaks.append((float(ratio[i]), float(result.t[i])))
    if peaks:
        best = max(peaks)
        record["relative_deflection_peak"], record["relative_deflection_peak_time"] = best
    exceeded = [e for e in result.events if e.get("kind") == "small_deflection"]
    if exceeded:
        record["small_deflection"] = {"first_time": float(exceeded[0]["time"]), "count": len(exceeded),
                                      "returns": sum(e.get("kind") == "small_deflection_return"
                                                     for e in result.events)}
    stop = next((e for e in result.events if e.get("kind") == DIVERGED), None)
    if stop is not None:
        record["diverged_time"] = float(stop["time"])
    record["geometry"] = _excursions(result, plant.arm.L2)
    if config.end_stops_active:
        r_min, r_max = config.stroke()
        record["end_stops"] = {"kind": config.axes.r.end_stop, "stroke": [r_min, r_max],
                               "contacts": [e for e in result.events if e.get("kind") == "end_stop_contact"],
                               "impacts": [e for e in result.events if e.get("kind") == "end_stop_impact"],
                               "releases": [e for e in result.events if e.get("kind") == "end_stop_release"]}
        record["end_stops"]["peak_force"] = largest_stop_force(record["end_stops"])
        record["end_stops"]["peak_force_from"] = PEAK_FORCE_FROM
    friction = [e for e in result.events if str(e.get("kind", "")).startswith("friction_")]
    if friction:
        counts: dict[str, int] = {}
        for e in friction:
            counts[e["kind"]] = counts.get(e["kind"], 0) + 1
        record["friction_events"] = counts
    return record


def validity_lines(result) -> list[str]:
    """The summary's validity block: what the run says about the model's validity, before any final value."""
    v = result.metadata.get("validity")
    if not v:
        return []
    lines = ["validity:"]
    if "relative_deflection_peak" in v:
        lines.append(f"  |tip deflection|/r: largest {v['relative_deflection_peak']:.3g} at t = "
                     f"{v['relative_deflection_peak_time']:.4g} s (warn above {v['max_relative_deflection']:g}, "
                     f"diverged at {v['diverged_relative_deflection']:g})")
    if v.get("small_deflection"):
        sd = v["small_deflection"]
        lines.append(f"  beyond the small-deflection model (|tip|/r > {v['max_relative_deflection']:g}) from t = "
                     f"{sd['first_time']:.4g} s" + (f", {sd['count']} times" if sd["count"] > 1 else ""))
    if "diverged_time" in v:
        lines.append(f"  diverged at t = {v['diverged_time']:.6g} s: the run stopped there (outputs kept)")
    g = v.get("geometry", {})
    if g.get("left"):
        how = "" if g.get("peak_exact") else " (on the output samples)"
        back = ("came back" if g.get("came_back") else "still beyond L2 at the end" if g.get("outside_at_end")
                else "run stopped")
        first = f"from t = {g['first_exit']:.4g} s, " if g.get("first_exit") is not None else ""
        peak = f"{g['peak_r']:.6g} m"
        excess = g["peak_r"] - v["L2"]
        if peak == f"{v['L2']:.6g} m" and excess > 0:  # (a run ending at r = L2 crosses it by nanometres: by how much)
            peak = f"{v['L2']:g} m + {excess:.2g} m"
        lines.append(f"  r beyond L2 = {v['L2']:g} m (the inside part of beam 2 would have negative length): {first}"
                     f"peak {peak} at t = {g['peak_time']:.4g} s{how}, {g['time_outside']:.4g} s "
                     f"outside in total, {back}")
    else:
        lines.append(f"  r stayed within (0, L2 = {v['L2']:g} m]")
    stops = v.get("end_stops")
    if stops:
        lo, hi = stops["stroke"]
        releases = stops["releases"]
        lines.append(f"  end stops ({stops['kind']}) at [{lo:g}, {hi:g}] m: {len(stops['contacts'])} contacts, "
                     f"{len(stops['impacts'])} impacts, {len(releases)} releases"
                     + (f"; largest force {largest_stop_force(stops):.4g} N" if releases else ""))
        for e in stops["impacts"][:5]:
            lines.append(f"    {e.get('stop')} stop impact at t = {e['time']:.6g} s at {e['impact_speed']:.3g} m/s, "
                         f"rebound {e.get('rebound_speed', 0.0):.3g} m/s (e = {e.get('restitution', 0.0):g})"
                         + ("; comes to rest" if e.get("rest") else ""))
        if len(stops["impacts"]) > 5:
            lines.append(f"    … {len(stops['impacts']) - 5} more impacts in run.json")
        for e in releases[:5]:
            text = (f"    {e.get('stop')} stop from t = {e.get('start_time', 0.0):.4g} s for {e.get('duration', 0.0):.4g} s"
                    f"{' (still on at the end)' if e.get('ongoing') else ''}")
            if e.get("impact_speed") is not None:
                text += f", impact at {e['impact_speed']:.3g} m/s"
            if e.get("peak_force") is not None:
                text += f", peak force {e['peak_force']:.4g} N"
            if e.get("z_r_start") is not None:
                text += (f"; r servo integrator z_r {e['z_r_start']:.3g} -> {e['z_r_end']:.3g} m·s, F_c "
                         f"{e['F_c_start']:.3g} -> {e['F_c_end']:.3g} N" + (" (winding up against the stop)"
                                                                          if abs(e["z_r_end"]) > abs(e["z_r_start"])
                                                                          else ""))
            lines.append(text)
        if len(releases) > 5:
            lines.append(f"    … {len(releases) - 5} more in run.json")
    if v.get("friction_events"):
        counts = ", ".join(f"{n} {k.removeprefix('friction_')}" for k, n in sorted(v["friction_events"].items()))
        lines.append(f"  friction screws: {counts}")
    return lines
