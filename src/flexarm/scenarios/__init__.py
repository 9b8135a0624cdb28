"""The report's simulation runs as data: TOML files merged over the default configuration.

Each ``<name>.toml`` in this package is a *partial* configuration: only the
values that differ from :func:`flexarm.parameters.default_config` (the
report's standard set), plus ``name`` and ``description``. Comments in each
file cite the report section and figures it reproduces.

================  ==========================================================
scenario          run
================  ==========================================================
``base``          base run, Section 5, Figures 12-18 (all defaults)
``rigid``         rigid-body model, Appendix III, Figures 9-11 (modes.n = 0)
``base-g0``       arm.g = 0, Figures 22-23
``soft``          arm.g = 0, arm.EI = 17.04 N·m², Figures 24-28 (unstable)
``fast``          arm.g = 0, faster servo and its gains, Figures 29-35
``two-mass``      plant = "two-mass": the two-mass model of Figure 19, Figures 20-21
``soft-gear``     the soft run integrated as the report did (errata C15)
``base-physical`` the base run on the physical model (``model.preset = "physical"``)
``base-case1``    the base run with both beams flexible (model.case = 1; the report derives case 1, runs none)
================  ==========================================================

Every file names its ``model.preset``: a file without one gets ``"physical"`` (docs/model.md), so the
report's runs pin ``"report"``.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from importlib.resources import files
from pathlib import Path
from typing import Any

try:
    from importlib.resources.abc import Traversable
except ImportError:  # pragma: no cover - Python 3.10 keeps it in importlib.abc
    from importlib.abc import Traversable

from ..errors import ParameterError, closest_name, did_you_mean, format_value
from ..input_files import read_text
from ..parameters import REPORT_FIGURE_COORDINATES, RunConfig, check_override_list, load_config, tomllib
from ..parameters.config import DESCRIPTION_LENGTH, NAME_LENGTH, NAME_PATTERN
from ..parameters.report import CAPTION_LENGTH
from ..parameters.loading import MAX_TOML_BYTES, _resolve_override_key

__all__ = ["list_scenarios", "scenario_path", "load_scenario", "load_variant", "Variant", "config_changes",
           "describe_changes"]

_SUFFIX = ".toml"


def list_scenarios() -> list[str]:
    """Names of the bundled scenarios, sorted.

    Returns
    -------
    list of str
        E.g. ``["base", "base-g0", "fast", "rigid", "soft"]``.
    """
    return sorted(
        entry.name[: -len(_SUFFIX)]
        for entry in files(__name__).iterdir()
        if entry.name.endswith(_SUFFIX) and entry.is_file()
    )


def _unknown(name: str) -> ParameterError:
    known = list_scenarios()
    hint = did_you_mean(closest_name(name, known))
    return ParameterError(f"unknown scenario {name!r}{hint} (known scenarios: {', '.join(known)})")


def scenario_path(name: str) -> Traversable:
    """Location of a bundled scenario's TOML file.

    Parameters
    ----------
    name : str
        Scenario name, as listed by :func:`list_scenarios`.

    Returns
    -------
    importlib.resources.abc.Traversable
        The file (read it with ``.read_text()``; it may live inside a zip).

    Raises
    ------
    ParameterError
        If there is no such scenario; the message lists the known ones and
        the closest match.
    """
    if name not in list_scenarios():
        raise _unknown(name)
    return files(__name__) / f"{name}{_SUFFIX}"


def _looks_like_path(name_or_path: str | os.PathLike[str]) -> bool:
    # Anything with a directory part or a .toml suffix is a file the user
    # means; a bare word is a scenario name. This keeps "base" from silently
    # picking up a stray ./base file.
    if not isinstance(name_or_path, str):
        return True
    return name_or_path.endswith(_SUFFIX) or os.sep in name_or_path or "/" in name_or_path


def load_scenario(name_or_path: str | os.PathLike[str], overrides: Iterable[str] = ()) -> RunConfig:
    """Load a bundled scenario or a user TOML file, then apply overrides.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A scenario name (see :func:`list_scenarios`), or the path of a TOML
        file holding a partial configuration (SI units) to merge over the
        defaults. A string is taken as a path if it ends in ``.toml`` or
        contains a directory separator. A file without ``name`` is named
        after the file (``my_arm.toml`` -> ``my_arm``) when that is a valid name.
    overrides : iterable of str
        ``--set`` style ``"dotted.key=value"`` overrides (see
        :func:`flexarm.parameters.apply_overrides`), taken together with the
        file's values: both count as given explicitly, so both win over a
        ``model.preset`` either of them names.

    Returns
    -------
    RunConfig
        The validated configuration.

    Raises
    ------
    ParameterError
        For an unknown scenario (listing the known ones), a missing or
        invalid file (the message names the file), or a bad override.
    """
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise ParameterError(f"scenario = {format_value(name_or_path)} is invalid: must be a scenario name "
                             f"({', '.join(list_scenarios())}) or the path of a TOML file")
    check_override_list(overrides)
    if _looks_like_path(name_or_path):
        path = Path(name_or_path)
        if path.suffix.lower() == ".json":  # a run's record (run.json), a fit's, a sweep's: read as TOML it is
            raise ParameterError(                # "invalid TOML", which says nothing of the mistake
                f"{path}: a JSON file is not a scenario: give a bundled scenario ({', '.join(list_scenarios())}) "
                "or a TOML file (flexarm init NAME writes one); a run folder's run.json records a run (its "
                "configuration is in it: flexarm.load_run(folder).metadata['config']), and flexarm view or "
                "animate read the folder")
        if not path.is_file() and not os.path.lexists(path):  # (a pipe, device, folder or link loop: the reader
            raise ParameterError(                               # says which)
                f"{path}: scenario file not found (bundled scenarios: {', '.join(list_scenarios())})"
            )
        # the overrides count as given together with the file's values (both win over a preset either names)
        config = load_config(path, overrides=list(overrides))
        if config.name == "custom" and re.fullmatch(NAME_PATTERN, path.stem) and len(path.stem) <= NAME_LENGTH:
            config = replace(config, name=path.stem) if not _names_itself(path) else config
        return config
    return load_config(scenario_path(str(name_or_path)), overrides=list(overrides))


def _names_itself(path: Path) -> bool:
    """Whether the TOML file sets ``name`` itself (then "custom" is the user's choice)."""
    try:  # read once more, as load_config did (a regular file within the limit, or refused there)
        return "name" in tomllib.loads(read_text(path, "configuration file", MAX_TOML_BYTES))
    except (OSError, ValueError):  # ParameterError is a ValueError
        return False


# --------------------------------------------------------------------------- variants


#: Parameters whose change does not make a different run: names, captions, figure numbers, the sampling.
PRESENTATION_KEYS = ("name", "description", "report.", "solver.output_step")


def _flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in tree.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping) and not dotted.endswith(".motion"):
            out.update(_flatten(value, dotted + "."))
        else:
            out[dotted] = value
    return out


def config_changes(base: RunConfig, config: RunConfig) -> dict[str, tuple[Any, Any]]:
    """The parameters in which ``config`` differs from ``base``: dotted name -> (base value, new value).

    Values are in their TOML form (:meth:`RunConfig.to_dict`); :data:`PRESENTATION_KEYS` are left out, and
    ``arm.m2``/``arm.rho`` count once (the one that was not derived from the other).
    """
    a, b = _flatten(base.to_dict()), _flatten(config.to_dict())
    out = {}
    for key in list(dict.fromkeys([*a, *b])):
        if key.startswith(PRESENTATION_KEYS) or key in PRESENTATION_KEYS:
            continue
        if a.get(key) != b.get(key):
            out[key] = (a.get(key), b.get(key))
    if "arm.m2" in out and any(k in out for k in ("arm.rho", "arm.A2", "arm.L2")):
        del out["arm.m2"]  # derived from the others
    return out


def short_name(dotted: str) -> str:
    """The shortest unambiguous spelling of a parameter (``arm.g`` -> ``g``, ``servo.zeta_r`` -> ``zeta_r``)."""
    from ..parameters import PARAMETER_DOCS

    leaf = dotted.rpartition(".")[2]
    same = [k for k in PARAMETER_DOCS if k.rpartition(".")[2] == leaf]
    return leaf if same == [dotted] else dotted


def _value_text(value: Any) -> str:
    """A changed value as the description shows it: a float as the shortest text that reads back as the same
    number (``8.000000001``, ``0.3``; ``format(x, "g")`` rounded it to 6 digits, so two runs that differ showed one
    text), a whole one without ``.0`` (``8``)."""
    if isinstance(value, float):
        return f"{value:.0f}" if value.is_integer() and abs(value) < 1e16 else repr(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, dict)):
        return json.dumps(value, separators=(",", ":"))
    return str(value)


def describe_changes(changes: Mapping[str, tuple[Any, Any]]) -> str:
    """``"g = 0, EI = 17.04"``: the changed parameters as people write them."""
    return ", ".join(f"{short_name(k)} = {_value_text(new)}" for k, (_, new) in changes.items())


def variant_name(base_name: str, overrides: Iterable[str]) -> tuple[str, str]:
    """The name of a run of scenario ``base_name`` with ``overrides`` (``--set`` texts), and why it is a digest.

    The rule, the same for every parameter: the scenario's name, then ``+<parameter>=<value>`` for each
    override in the order given, the parameter as :func:`short_name` spells it and the value as written
    (``base`` with ``--set arm.g=0 --set EI=17.04`` -> ``base+g=0+EI=17.04``).  When that name would be longer
    than :data:`~flexarm.parameters.config.NAME_LENGTH` characters or hold a character a name may not
    (``/``, ``[``, ``"``, …), the overrides are replaced by the first 8 hex digits of their SHA-256
    (``base+1f3a9c0d``), and the second item says so (for the run to print); otherwise it is ``""``.
    """
    parts = []
    for text in overrides:
        key, _, value = str(text).partition("=")
        parts.append(f"{short_name('.'.join(_resolve_override_key(key.strip())))}={value.strip()}")
    name = "+".join([base_name, *parts])
    if len(name) <= NAME_LENGTH and re.fullmatch(NAME_PATTERN, name):
        return name, ""
    digest = hashlib.sha256("\n".join(parts).encode("utf-8")).hexdigest()[:8]
    short = f"{base_name[: NAME_LENGTH - 9]}+{digest}"
    why = (f"be {len(name)} characters, more than {NAME_LENGTH}" if len(name) > NAME_LENGTH
           else "hold characters a folder name may not")
    shown = name if len(name) <= 80 else name[:79] + "…"
    return short, f"the digest of its overrides: {shown!r} would {why}"


def _shorten(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[: limit - 1].rstrip() + "…"


@dataclass(frozen=True)
class Variant:
    """A configuration and what it changes from the scenario it was loaded from.

    Attributes
    ----------
    config : RunConfig
        The configuration to run; with changes, named, described and captioned as a variant of the
        scenario (report figure numbers dropped: the figures no longer show the report's run).
    scenario : str
        The scenario name or file given.
    overrides : tuple of str
        The ``--set`` overrides given.
    changes : dict
        Dotted parameter -> (scenario value, value used), :func:`config_changes`.
    name_note : str
        Why the name is a digest of the overrides (:func:`variant_name`), or "".
    """

    config: RunConfig
    scenario: str
    overrides: tuple
    changes: dict
    name_note: str = ""

    @property
    def file(self) -> str | None:
        """The absolute path of the scenario's TOML file, or None for a bundled scenario."""
        return str(Path(self.scenario).resolve()) if _looks_like_path(self.scenario) else None

    def record(self) -> dict:
        """What ``run.json`` records about where the configuration came from (``file``: the TOML file's
        absolute path, for a scenario file)."""
        where = {"file": self.file} if self.file else {}
        return {"scenario": {"source": self.scenario, **where, "overrides": list(self.overrides),
                             "changes": {k: {"scenario": old, "used": new} for k, (old, new) in self.changes.items()}}}


def load_variant(name_or_path: str | os.PathLike[str], overrides: Iterable[str] = ()) -> Variant:
    """Load a scenario with overrides, as the commands do: a changed run says what it is.

    Without overrides the configuration is the scenario's.  With overrides, unless they set ``name``
    themselves, ``name`` becomes :func:`variant_name` (every override, so the default folder
    ``results/<name>`` never replaces the unmodified run's, nor that of other overrides).  With changes
    (any but :data:`PRESENTATION_KEYS`), unless the overrides set them themselves, the description and the
    figure caption say "with g = 0, EI = 17.04", and the report figure numbers are dropped.
    """
    overrides = list(overrides) if not isinstance(overrides, (str, bytes)) else overrides
    config = load_scenario(name_or_path, overrides)
    if not overrides:
        return Variant(config, str(name_or_path), (), {})
    base = load_scenario(name_or_path)
    given = [".".join(_resolve_override_key(o.partition("=")[0].strip())) for o in overrides]
    name, note = (config.name, "") if "name" in given else variant_name(base.name, overrides)
    changes = config_changes(base, config)
    if not changes:
        return Variant(replace(config, name=name), str(name_or_path), tuple(overrides), {}, note)
    order = {key: k for k, key in enumerate(given)}  # the user's order of the overrides
    changes = dict(sorted(changes.items(), key=lambda item: order.get(item[0], len(order))))
    text = describe_changes(changes)
    description = config.description if "description" in given else (
        f"{base.description} — changed: {text}" if base.description else f"{base.name} with {text}")
    report = config.report
    if "report.caption" not in given:
        report = replace(report, caption=_shorten(f"{base.report.caption or base.name} with {text}", CAPTION_LENGTH))
    if not any(g.startswith("report.fig_") for g in given):
        report = replace(report, **{f"fig_{c}": 0 for c in REPORT_FIGURE_COORDINATES})
    config = replace(config, name=name, description=_shorten(description, DESCRIPTION_LENGTH), report=report)
    return Variant(config, str(name_or_path), tuple(overrides), changes, note)
