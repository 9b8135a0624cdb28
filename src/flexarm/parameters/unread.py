"""Values a configuration gives that its plant does not read: said as one run warning, not refused.

The two-mass model reads ``[two_mass]``, ``[solver]``, ``[report]``, ``[feedforward]`` and
``controller.type`` (:attr:`flexarm.parameters.plant_settings.PlantSettings.reads`); ``flexarm run two-mass --set
shaper.type=zv`` or ``--set controller.sample_time=0.05`` ran the continuous, unshaped servo without a word.
A value counts as given when it differs from what the plant's own configuration with the same preset has (the
bundled ``two-mass`` scenario gives none); the run is unchanged.
"""

from __future__ import annotations

import dataclasses

from ..errors import format_value
from ..run_warnings import RunWarning
from .config import _SECTIONS, RunConfig
from .loading import config_from_dict

__all__ = ["unread_settings_warnings"]


def _given(value, default, name: str):
    """(dotted name, value) of each field of ``value`` that differs from ``default`` (a nested section: its own
    fields, ``axes.r.drive``)."""
    if dataclasses.is_dataclass(value) and dataclasses.is_dataclass(default) and type(value) is type(default):
        for f in dataclasses.fields(value):
            yield from _given(getattr(value, f.name), getattr(default, f.name), f"{name}.{f.name}")
    elif value != default:
        yield name, value


def unread_settings_warnings(config: RunConfig) -> list[RunWarning]:
    """The warning (kind ``unread_settings``) of the values ``config`` gives that its plant does not read.

    Parameters
    ----------
    config : RunConfig
        The run's configuration.

    Returns
    -------
    list of flexarm.run_warnings.RunWarning
        Empty for a plant that reads every section (the arm) or when nothing else is given; else one warning
        naming each such value (the quantities: the numeric ones, SI, by their dotted names).
    """
    reads = config.plant_settings.reads
    if reads is None:
        return []
    baseline = config_from_dict({"plant": config.plant, "model": {"preset": config.model.preset}})
    given = []
    for section in _SECTIONS:
        if section in reads:
            continue
        for name, value in _given(getattr(config, section), getattr(baseline, section), section):
            if name not in reads:
                given.append((name, value))
    if not given:
        return []
    shown = ", ".join(f"{n} = {format_value(v)}" for n, v in given)
    readers = ", ".join(r if "." in r else f"[{r}]" for r in reads if r != "model.preset")
    numbers = {n: float(v) for n, v in given if isinstance(v, (int, float)) and not isinstance(v, bool)}
    return [RunWarning("unread_settings", f"the {config.plant} model does not read {shown} (it reads {readers}): "
                       "the run ignores them", numbers)]
