"""Axis drives: how each rigid joint (r, θ, φ) is actuated — one module per drive, one registry.

A drive turns the controller's input u_k for its axis into the axis' equation at each instant, as an
:class:`~flexarm.drives.base.AxisEquation`: either the axis is *driven* (its acceleration is given, e.g. by a
self-locking leadscrew or a prescribed motion; optionally held still) or it is *free* (its Lagrange row is
solved with the rest of the arm, with a force and optionally an added inertia from the drive).  The plant
assembles the free coordinates' equations from these, so a new drive is a new module registered in
:data:`DRIVES`, and neither the plant nor the simulator changes.

================  ===============================================  ===========================================
``drive``         module                                           the axis
================  ===============================================  ===========================================
``leadscrew``     :mod:`.leadscrew`                                driven: the report's idealised self-locking screw
``free``          :mod:`.free`                                     free: u acts as a generalized force
``prescribed``    :mod:`.prescribed`                               driven: follows a motion profile exactly
``leadscrew_friction`` :mod:`.leadscrew_friction`                  a power screw with thread friction: stuck
                                                                   (driven, held) or sliding (free), by events
================  ===============================================  ===========================================

A drive that needs the plant (e.g. a holding force) overrides :meth:`~flexarm.drives.base.Drive.attach` (the base
class's keeps nothing); the plant calls it on every drive once built, and asks every drive for its
:meth:`~flexarm.drives.base.Drive.events` (none by default).
"""

from __future__ import annotations

from .base import AxisEquation, Drive
from .free import FreeDrive
from .leadscrew import LeadscrewDrive
from .leadscrew_friction import FrictionLeadscrewDrive
from .prescribed import PrescribedDrive

#: ``axes.<axis>.drive`` name -> Drive class.
DRIVES: dict[str, type[Drive]] = {cls.kind: cls for cls in (LeadscrewDrive, FreeDrive, PrescribedDrive,
                                                            FrictionLeadscrewDrive)}

__all__ = ["DRIVES", "AxisEquation", "Drive", "FreeDrive", "FrictionLeadscrewDrive", "LeadscrewDrive",
           "PrescribedDrive", "make_drive"]


def make_drive(axis: str, index: int, settings, arm, motion=None) -> Drive:
    """The drive of ``axis`` (coordinate ``index``) from its :class:`~flexarm.parameters.AxisDrive` settings."""
    return DRIVES[settings.drive](axis, index, settings, arm, motion)
