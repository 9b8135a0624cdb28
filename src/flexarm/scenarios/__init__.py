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

import difflib
import os
from collections.abc import Iterable
from importlib.resources import files
from pathlib import Path

try:
    from importlib.resources.abc import Traversable
except ImportError:  # pragma: no cover - Python 3.10 keeps it in importlib.abc
    from importlib.abc import Traversable

from ..errors import ParameterError
from ..parameters import RunConfig, load_config

__all__ = ["list_scenarios", "scenario_path", "load_scenario"]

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
    close = difflib.get_close_matches(name, known, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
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
        contains a directory separator.
    overrides : iterable of str
        ``--set`` style ``"dotted.key=value"`` overrides, applied last (see
        :func:`flexarm.parameters.apply_overrides`).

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
    if _looks_like_path(name_or_path):
        path = Path(name_or_path)
        if not path.is_file():
            raise ParameterError(
                f"{path}: scenario file not found (bundled scenarios: {', '.join(list_scenarios())})"
            )
        return load_config(path, overrides=list(overrides))
    return load_config(scenario_path(str(name_or_path)), overrides=list(overrides))
