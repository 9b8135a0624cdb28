"""The controller registry: ``controller.type`` names -> plug-ins that build a controller from a configuration.

A plug-in is a function ``build(config, plant, reference) -> Controller``: ``config`` the whole
:class:`~flexarm.parameters.RunConfig`, ``plant`` the simulated arm (what the sensors read), ``reference``
the (possibly profiled and shaped) :class:`~flexarm.references.ReferenceSignal`.  Model-based plug-ins
design on :func:`flexarm.design.model.design_plant` (``[design]``), never on the simulated arm.
:func:`flexarm.design.configured.build_controller` adds what every controller shares: the reference profile
(``[reference]``) and input shaping (``[shaper]``).  The simulator never changes for a new controller::

    from flexarm.design.registry import register
    register("my-ctrl", "mypackage.module:build")      # or a callable; then controller.type = "my-ctrl"
"""

from __future__ import annotations

import importlib
from typing import Callable

from ..errors import ParameterError, choice_hint

__all__ = ["register", "get", "names"]

#: Built-in plug-ins, by module path (imported when first used).
_BUILTIN: dict[str, str] = {
    "servo": "flexarm.design.servo:build",
    "servo+strain": "flexarm.design.strain_feedback:build",
    "lqr": "flexarm.design.lqr:build",
    "lqg": "flexarm.design.lqg:build",
    "open-loop": "flexarm.design.feedforward:build_open_loop",
}
_REGISTRY: dict[str, Callable | str] = dict(_BUILTIN)
#: Plug-ins that a plant selects for itself (:meth:`flexarm.plant_protocol.Plant.controller_type`), not offered
#: as a ``controller.type``: the two-mass model's servo.
_PLANT_CONTROLLERS: dict[str, Callable | str] = {"two-mass-servo": "flexarm.design.two_mass_servo:build"}


def register(name: str, factory: Callable | str) -> None:
    """Register a controller plug-in under ``name`` (then ``controller.type = name`` selects it).

    ``factory`` is ``build(config, plant, reference) -> Controller`` or its ``"module:function"`` path.
    """
    from ..parameters.controller import CONTROLLER_TYPES

    _REGISTRY[str(name)] = factory
    if name not in CONTROLLER_TYPES:
        CONTROLLER_TYPES.append(str(name))


def names() -> list[str]:
    """Registered controller names."""
    return list(_REGISTRY)


def get(name: str) -> Callable:
    """The plug-in registered as ``name``."""
    table = _REGISTRY if name in _REGISTRY else _PLANT_CONTROLLERS
    if name not in table:
        raise ParameterError(f"controller.type = {name!r} is out of range: must be one of "
                             f"{', '.join(repr(n) for n in _REGISTRY)}" + choice_hint(name, _REGISTRY))
    factory = table[name]
    if isinstance(factory, str):
        module, _, attr = factory.partition(":")
        factory = getattr(importlib.import_module(module), attr)
        table[name] = factory
    return factory
