"""The plant registry: ``config.plant`` -> the class that implements :class:`flexarm.plant_protocol.Plant`.

The one place that tells the plants apart by name; everything else asks the plant itself (its attributes and
methods of the protocol).  The arm's structural model (``model.case``: case 2 or case 1) is chosen inside it
by :func:`flexarm.models.model_for`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .errors import ParameterError
from .models.two_mass import TwoMassSystem
from .plant import FlexibleArm

if TYPE_CHECKING:
    from .parameters import RunConfig
    from .plant_protocol import Plant

__all__ = ["PLANTS", "plant_class", "build_plant", "require_arm", "require_config"]

#: ``config.plant`` -> plant class.
PLANTS: dict[str, type[Plant]] = {"arm": FlexibleArm, "two-mass": TwoMassSystem}


def require_config(config, call: str) -> None:
    """Refuse, with a TypeError saying what to pass, a ``config`` that is not a RunConfig (a scenario's name, a
    dict of sections), given to the public function ``call``: one line instead of an AttributeError deep inside.

    Parameters
    ----------
    config : object
        What the caller passed as the configuration.
    call : str
        The call, for the message (e.g. ``"build_plant(config)"``).

    Raises
    ------
    TypeError
        If ``config`` is not a :class:`flexarm.parameters.RunConfig`.
    """
    from .parameters import RunConfig  # (here: `import flexarm.plants` does not load the configuration package)

    if not isinstance(config, RunConfig):
        raise TypeError(f"{call}: config must be a RunConfig (flexarm.load_scenario(name, overrides) makes one), "
                        f"not {type(config).__name__} {config!r:.60}")


def plant_class(config: RunConfig) -> type[Plant]:
    """The class of the plant ``config`` asks for (``config.plant``)."""
    return PLANTS[config.plant]


def build_plant(config: RunConfig) -> Plant:
    """The plant of ``config``: the arm, or (``plant = "two-mass"``) the two-mass model of Figure 19.

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        A validated configuration (``load_scenario``).

    Returns
    -------
    Plant
        The plant (:class:`flexarm.plant.FlexibleArm` or the two-mass model): its parameters in SI units,
        its equations of motion and the drives of its axes.

    Raises
    ------
    TypeError
        If ``config`` is not a RunConfig (e.g. a scenario's name: ``load_scenario(name)`` makes one).
    """
    require_config(config, "build_plant(config)")
    return plant_class(config).from_config(config)


def require_arm(config: RunConfig, what: str) -> None:
    """Refuse a configuration whose plant is not the telescoping arm, for a study of the arm's beam or tip.

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        A validated configuration.
    what : str
        What needs the arm, for the message (e.g. ``"flexarm compare (the tip's figures of merit)"``).

    Raises
    ------
    flexarm.errors.ParameterError
        Naming ``config.plant`` and what needs the arm, before anything runs.
    """
    if not plant_class(config).checks_telescoping_geometry:
        raise ParameterError(f"plant = {config.plant!r} is not the arm: {what} needs the telescoping arm's "
                             "coordinates (r, θ, φ and the beam's modes); use plant = 'arm' (e.g. scenario base)")
