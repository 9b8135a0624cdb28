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


def _listed(name: str, names) -> bool:
    """Whether the dotted field ``name`` is one of ``names`` or in one of them (a section, ``axes.r``)."""
    return any(name == n or name.startswith(n + ".") for n in names)


def unread_settings_warnings(config: RunConfig, unread: tuple[str, ...] = (), reader: str = "") -> list[RunWarning]:
    """The warning (kind ``unread_settings``) of the values ``config`` gives that its plant does not read, and of
    those in ``unread``, which what runs the plant does not read (a stepped arm driven by the caller's efforts:
    the controller's sections).

    Parameters
    ----------
    config : RunConfig
        The run's configuration.
    unread : tuple of str, optional
        Sections (``"shaper"``) or dotted fields (``"limits.anti_windup"``) not read besides what the plant does
        not read.  Default none: the plant's alone (``flexarm run``).
    reader : str, optional
        Who does not read ``unread``, the start of its sentence (``"a stepped arm driven by the caller's efforts
        (inputs = 'efforts')"``); needed with ``unread``.

    Returns
    -------
    list of flexarm.run_warnings.RunWarning
        Empty when nothing unread is given (the arm reads every section: only ``unread`` then); else one warning
        naming each such value (the quantities: the numeric ones, SI, by their dotted names).
    """
    reads = config.plant_settings.reads
    if reads is None and not unread:
        return []
    baseline = config_from_dict({"plant": config.plant, "model": {"preset": config.model.preset}})
    by_plant, by_reader = [], []
    for section in _SECTIONS:
        if reads is not None and section in reads and not _listed(section, unread) and not any(
                u.startswith(section + ".") for u in unread):
            continue
        for name, value in _given(getattr(config, section), getattr(baseline, section), section):
            if reads is not None and section not in reads and name not in reads:
                by_plant.append((name, value))
            elif _listed(name, unread):
                by_reader.append((name, value))
    if not (by_plant or by_reader):
        return []

    def shown(given):
        return ", ".join(f"{n} = {format_value(v)}" for n, v in given)

    parts = []
    if by_plant:
        readers = ", ".join(r if "." in r else f"[{r}]" for r in reads or () if r != "model.preset")
        parts.append(f"the {config.plant} model does not read {shown(by_plant)} (it reads {readers})")
    if by_reader:
        parts.append(f"{reader} does not read {shown(by_reader)}")
    given = by_plant + by_reader
    numbers = {n: float(v) for n, v in given if isinstance(v, (int, float)) and not isinstance(v, bool)}
    return [RunWarning("unread_settings", "; ".join(parts) + ": the run ignores them", numbers)]
