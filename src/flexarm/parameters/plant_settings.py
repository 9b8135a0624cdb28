"""What each value of ``plant`` reads of a configuration: :class:`PlantSettings`, one per plant, by name.

The configuration's half of the plant registry.  :mod:`flexarm.plants` maps ``config.plant`` to the class that
simulates it; the parameters stand below the plants, so what a configuration check or a command needs to know
of a plant before one is built (which sections it reads, where its integral gain comes from) is stated here,
once, and asked through :attr:`flexarm.parameters.RunConfig.plant_settings`, never by comparing
``config.plant`` with a name.  tests/test_plant_registry.py checks that both registries name the same plants.
"""

from __future__ import annotations

import functools
import operator
from dataclasses import dataclass
from typing import Any

from ._spec import AXES

__all__ = ["PlantSettings", "PLANT_SETTINGS"]


@dataclass(frozen=True)
class PlantSettings:
    """The configuration sections and rules of one plant.

    Attributes
    ----------
    name : str
        Its ``plant`` value.
    reads_arm : bool
        Whether it is the flexible arm: it reads ``[arm]``, ``[model]``, ``[modes]``, ``[axes]``, ``[sensors]``
        and ``[controller]`` (and their checks apply: end stops, sensors' noise, sample instants, case 1's
        beam 1); the two-mass model reads ``[two_mass]`` alone.
    gain_rule : str
        The parameter (dotted name) whose value "breakaway" or "given" says where its servo's integral gain
        comes from.
    breakaway_zetas : tuple of str
        The damping ratios (dotted names) that a breakaway integral gain needs >= √3/2.
    reads : tuple of str or None
        What of a configuration the plant reads, as sections (``"two_mass"``) or single fields
        (``"controller.type"``); None: every section.  A value given elsewhere (other than what the plant's
        preset makes it) is said as a run warning (:func:`flexarm.parameters.unread.unread_settings_warnings`).
    """

    name: str
    reads_arm: bool
    gain_rule: str
    breakaway_zetas: tuple[str, ...]
    reads: tuple[str, ...] | None = None

    def value(self, config: Any, dotted: str) -> Any:
        """The value of the parameter ``dotted`` ("section.field") in ``config``."""
        return _getter(dotted)(config)

    def integral_gain_rule(self, config: Any) -> str:
        """Where the servo's integral gain comes from in ``config``: "breakaway" or "given"."""
        return self.value(config, self.gain_rule)


@functools.lru_cache(maxsize=64)
def _getter(dotted: str) -> Any:
    return operator.attrgetter(dotted)


#: ``plant`` -> its settings (the choices of the ``plant`` parameter, in this order).
PLANT_SETTINGS: dict[str, PlantSettings] = {
    "arm": PlantSettings("arm", reads_arm=True, gain_rule="servo.ki_rule",
                         breakaway_zetas=tuple(f"servo.zeta_{a}" for a in AXES)),
    "two-mass": PlantSettings("two-mass", reads_arm=False, gain_rule="two_mass.gain_rule",
                              breakaway_zetas=("two_mass.zeta",),
                              # its servo is continuous and unlimited (no sample time, no [limits]); open loop
                              # replays [feedforward]'s efforts
                              reads=("two_mass", "solver", "report", "feedforward", "controller.type",
                                     "model.preset")),
}
