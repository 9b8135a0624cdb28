"""The report's base run beside the same run on the physical model (``base`` and ``base-physical``): what the
physical preset changes, measured (the section of flexarm reproduce that sets them side by side, docs/model.md).

The two runs differ only by ``model.preset`` (docs/model.md): gravity distributed along the beam instead of
lumped at its midpoint, no eq. 37 load, the axial gravity force as compression, elastic end stops at the stroke
[0.2, 1.9] m and a strict validity monitor. :func:`compare_base_runs` measures the rigid motion (the overshoot
the stop removes, where r ends), the servo (the r integrator that winds up against the stop), the beam (the
static sag and the vibration) and the model's validity (|tip|/r, time beyond L2); :func:`static_sag_breakdown`
separates the sag's two causes, the shorter beam and the gravity model, with the static equilibrium of each
model (:func:`flexarm.analysis.static.static_deflection`).
"""

from __future__ import annotations

import numpy as np

from ..analysis.signals import mean
from ..validity.record import largest_stop_force


def _time_above(t, x, level) -> float:
    """Time (s) during which the sampled x exceeds ``level`` (linear between samples)."""
    t, x = np.asarray(t, float), np.asarray(x, float) - level
    total = 0.0
    for i in range(len(t) - 1):
        a, b, dt = x[i], x[i + 1], t[i + 1] - t[i]
        if a > 0 and b > 0:
            total += dt
        elif a > 0 or b > 0:
            total += dt * max(a, b) / (abs(a) + abs(b))
    return total


def compare_base_runs(base, physical, base_config, physical_config) -> list[dict]:
    """Rows ``{"quantity", "unit", "report", "physical"}`` measuring the two runs (results and configs)."""
    L2 = base_config.arm.L2
    r_min, r_max = physical_config.stroke()
    rows = []

    def add(quantity, unit, a, b):
        rows.append({"quantity": quantity, "unit": unit, "report": float(a), "physical": float(b)})

    tail = max(0.0, min(base.t[-1], physical.t[-1]) - 1.0)
    for res in (base, physical):
        if not len(res.t):
            raise ValueError(f"run {res.metadata.get('name')} has no samples")
    add("peak r", "m", base["r"].max(), physical["r"].max())
    add("time of the peak of r", "s", base.t[np.argmax(base["r"])], physical.t[np.argmax(physical["r"])])
    add(f"time with r beyond L2 = {L2:g} m", "s", _time_above(base.t, base["r"], L2),
        _time_above(physical.t, physical["r"], L2))
    add(f"time with r beyond r_max = {r_max:g} m (on the stop)", "s", _time_above(base.t, base["r"], r_max),
        _time_above(physical.t, physical["r"], r_max))
    # the true peak, as the run summary says it: located by the contacts' force-peak events (the output
    # samples straddle a 10 ms contact and miss its peak by a few per cent)
    stops = physical.metadata.get("validity", {}).get("end_stops", {})
    add("peak end-stop force (largest contact peak, located by events)", "N", 0.0, largest_stop_force(stops))
    add("final r", "m", base["r"][-1], physical["r"][-1])
    add("final F_c (r servo effort)", "N", base["F_c"][-1], physical["F_c"][-1])
    if "z_r" in base.data and "z_r" in physical.data:
        add("final r integrator state z_r (windup)", "m·s", base["z_r"][-1], physical["z_r"][-1])
    add("final theta", "rad", base["theta"][-1], physical["theta"][-1])
    add("final phi", "rad", base["phi"][-1], physical["phi"][-1])
    add("mean tip deflection V over the last second (static sag)", "m", mean(base.t, base["tip_V"], tail),
        mean(physical.t, physical["tip_V"], tail))
    add("peak |tip V|", "m", np.max(np.abs(base["tip_V"])), np.max(np.abs(physical["tip_V"])))
    add("peak |tip W|", "m", np.max(np.abs(base["tip_W"])), np.max(np.abs(physical["tip_W"])))
    ratio = [np.max(np.hypot(res["tip_V"], res["tip_W"]) / res["r"]) for res in (base, physical)]
    add("largest |tip deflection| / r (validity: <= 0.1)", "", *ratio)
    return rows


def static_sag_breakdown(base_config, physical_config, r_report: float, r_physical: float, theta: float):
    """Static tip deflection V (m) of each model at rest: the report's model at ``r_report`` and at
    ``r_physical``, the physical model at ``r_physical``, all at elevation ``theta`` (rad). The first step is the
    shorter beam, the second the gravity model (distributed gravity, physical axial sign, no eq. 37 load)."""
    from ..plant import FlexibleArm
    from .static import static_deflection

    report_plant = FlexibleArm.from_config(base_config)
    physical_plant = FlexibleArm.from_config(physical_config)
    out = []
    for label, plant, r in (("report model, r as the base run ends", report_plant, r_report),
                            ("report model, r at the physical run's end", report_plant, r_physical),
                            ("physical model, r at the physical run's end", physical_plant, r_physical)):
        q = static_deflection(plant, (r, theta, 0.0))
        out.append({"model": label, "r": float(r), "tip_V": float(plant.tip_deflection(q)[0])})
    return out
