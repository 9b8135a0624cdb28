"""Physical elements of the arm beyond the report's model: end stops on r and structural damping.

:func:`install` adds to a :class:`~flexarm.plant.FlexibleArm` what its configuration asks for, through the
plant's seams only (force elements, drive wrappers, events), so that the report's runs, which ask for none,
are unchanged:

=====================  ====================================  ==============================================
setting                element                               kind
=====================  ====================================  ==============================================
``arm.damping_ratio``  :class:`.damping.ModalDamping`        force element (dissipative)
``axes.r.end_stop``    :class:`.end_stop.ElasticEndStops`    force element (potential ½ k δ²) + contact events
 = "elastic"
``axes.r.end_stop``    :mod:`.contact` (rigid stops)         events: impacts (velocity jumps), resting contact
 = "impact"
=====================  ====================================  ==============================================
"""

from __future__ import annotations

from .contact import ElasticContactEvents, ImpactEndStops
from .damping import ModalDamping
from .end_stop import ElasticEndStops

__all__ = ["ElasticContactEvents", "ElasticEndStops", "ImpactEndStops", "ModalDamping", "install"]


def install(plant, config) -> None:
    """Add the damping, end stops and their events that ``config`` (a :class:`~flexarm.parameters.RunConfig`)
    asks for to ``plant`` (in place)."""
    if config.arm.damped and plant.dof > 3:
        plant.force_elements.append(ModalDamping(plant, config.arm.damping_ratios(modes_per_direction(config))))
    if config.end_stops_active:
        r_min, r_max = config.stroke()
        r_axis = config.axes.r
        if r_axis.end_stop == "elastic":
            stops = ElasticEndStops(plant.dof, r_min, r_max, r_axis.stop_stiffness, r_axis.stop_damping)
            plant.force_elements.append(stops)
            plant.event_sources.append(ElasticContactEvents(stops))  # the contact records
        elif r_axis.end_stop == "impact":
            plant.event_sources.append(ImpactEndStops(plant, r_min, r_max, r_axis.restitution))


def modes_per_direction(config) -> int:
    """Flexible modes per bending direction of the configured model: n (case 2), n1 + n (case 1)."""
    n = config.modes.n
    return n + config.modes.n1 if config.model.case == 1 else n
