"""Reading configurations: dicts, TOML files and ``--set`` overrides, with suggestions for unknown keys."""

from __future__ import annotations

import copy
import os
import re
import sys
from collections.abc import Callable, Iterable, Mapping
from typing import Any

from ..errors import (ParameterError, closeness, closest_dotted, closest_name, did_you_mean, format_value,
                      read_float)
from ..input_files import read_text
from ._spec import AXES, _coerce
from .axes import AxesSettings, AxisDrive, _axis_specs
from .presets import FILE_DEFAULT_PRESET, apply_preset, given_preset
from .config import (
    _ALL_NAMES,
    _SECTION_CLASSES,
    _SECTION_SPECS,
    _SECTIONS,
    _TOP_SPECS,
    RunConfig,
    default_config,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib


def unknown_key_message(name: str, names: Iterable[str] | None = None, *, noun: str = "parameter",
                        keys_of: str = "valid keys of", top_level: bool = True) -> str:
    """The message for a name that is none of ``names``, with the closest of them: what every unknown parameter
    name of a file, a table, ``--set`` or a sweep's variables is told.

    A dotted name is matched by its last part within its section (:func:`flexarm.errors.closest_dotted`; a
    difference of case only is matched first: ``arm.ei`` -> ``arm.EI``).  A bare name, as ``--set`` resolves one,
    is read both ways it can mean and the closer reading wins (:func:`flexarm.errors.closeness`): as a last part
    (``omega_ph`` -> ``servo.omega_phi``; a last part several names share offers them all, ``drve`` -> the three
    axes' ``drive``) and, when it starts with a section or table and ``_``, as that table's
    (``servo_frequency_scal`` -> ``servo.frequency_scale``, ``axes_r_drve`` -> ``axes.r.drive``).  A name
    that is one of ``names`` with its dots written as ``_`` is that name (``axes_r`` -> ``axes.r``: was
    ``'axes'``, or ``'shaper.axes'`` for a sweep).  A section is no bare name's last part (``servo_scal`` was
    "did you mean 'servo'?"), only a whole word's, the closer of the two (``srvo`` -> ``servo``, not
    ``axes.r.stroke``).  Without a close name, the keys of the name's section are listed, else (``top_level``)
    the top-level ones.  Closeness is :func:`flexarm.errors.closest_name`'s.

    Parameters
    ----------
    name : str
        The name as the user gave it (``"omega_ph"``, ``"axes.r.drve"``).
    names : iterable of str, optional
        The dotted names that would have been accepted; default every key of a configuration (the parameters,
        their sections and the axis tables).  A sweep passes its variables (the derived ones included).
    noun : str
        What a name is, for the message: ``unknown <noun> 'name'``.
    keys_of : str
        The words before a section's keys when they are listed (``valid keys of [servo]: ...``).
    top_level : bool
        Whether a name without a section and without a close one lists the top-level names.

    Returns
    -------
    str
        E.g. ``unknown parameter 'omega_ph'; did you mean 'servo.omega_phi'?``, or ``unknown parameter
        'solver.qqqqq'; valid keys of [solver]: method, rtol, ...``.
    """
    names = [str(n) for n in (_ALL_NAMES if names is None else names)]
    best: list[str] = []
    reading = name  # the name as it is matched: a bare name read as <table>_<rest> is <table>.<rest>
    if "." in name:
        lowered = [n for n in names if n.lower() == name.lower()]
        close = lowered[0] if lowered else closest_dotted(name, names)
        best = [close] if close is not None else []
    else:
        best, reading = _closest_to_bare(name, names)
    best = [b for b in best if b != name]  # (a name is never its own suggestion: the caller refused it otherwise)
    text = f"unknown {noun} '{name}'" + did_you_mean(best)
    if best:
        return text
    section = reading.rpartition(".")[0]
    own = [n.rpartition(".")[2] for n in names if n.rpartition(".")[0] == section]
    if section and own:
        return f"{text}; {keys_of} [{section}]: {', '.join(own)}"
    top = [n for n in names if "." not in n]
    return f"{text}; valid top-level keys: {', '.join(top)}" if top_level and not section and top else text


def _closest_to_bare(name: str, names: list[str]) -> tuple[list[str], str]:
    """The names closest to the bare ``name`` (:func:`unknown_key_message`), and the dotted reading of ``name``
    that was matched (``name`` itself when it starts with no table's name)."""
    sections = {n.partition(".")[0] for n in names if "." in n}
    leaves: dict[str, list[str]] = {}  # last part -> the names that end with it (no section: no bare value)
    for n in names:
        if "." in n or n not in sections:
            leaves.setdefault(n.rpartition(".")[2], []).append(n)
    same = [n for leaf, ns in leaves.items() if leaf.lower() == name.lower() for n in ns]
    if same:  # a difference of case only (ei -> arm.EI)
        return same, name
    spelled = [n for n in names if n.replace(".", "_").lower() == name.lower()]
    if spelled:  # the dots written as _ (axes_r -> axes.r, servo_omega_phi -> servo.omega_phi)
        return spelled, name
    leaf = closest_name(name, leaves)
    heads = {".".join(n.split(".")[:k]) for n in names for k in range(1, n.count(".") + 1)}
    head = max((h for h in heads if name.lower().startswith(h.replace(".", "_").lower() + "_")), key=len,
               default=None)
    if head is None:  # a last part, or a whole name (a misspelt section: srvo -> servo, not axes.r.stroke)
        whole = closest_name(name, [n for n in names if "." not in n])  # (a dotted one by its last part)
        if leaf is not None and (whole is None or closeness(name, leaf) >= closeness(name, whole)):
            return leaves[leaf], name
        return ([whole] if whole is not None else []), name
    reading = f"{head}.{name[len(head) + 1:]}"
    read = closest_dotted(reading, names)
    if leaf is not None and (read is None or closeness(name, leaf) > closeness(reading.rpartition(".")[2],
                                                                               read.rpartition(".")[2])):
        return leaves[leaf], reading
    return ([read] if read is not None else []), reading


def flatten_dotted(table: Mapping, prefix: str = "", keep: Callable[[str, Any], bool] | None = None, *,
                   twice: Callable[[str, str], Exception]) -> dict:
    """Nested tables as dotted name -> value: TOML reads a bare ``arm.EI = ...`` as ``{"arm": {"EI": ...}}`` and a
    quoted ``"arm.EI" = ...`` as one key; both name ``arm.EI``.  A table for which ``keep(name, table)`` is true
    (a parameter whose value is a table, a distribution, a fit's ``{bounds = ...}``) is a value, not flattened.

    One name given both ways (``"arm.EI" = ...`` beside ``[arm] EI = ...``) is refused with ``twice(name,
    prefix)``, the caller's error (``prefix``: the dotted name of the table where the two met, with its dot):
    one of the two would otherwise be dropped without a word.  The one flattening of a sweep file's tables
    (:mod:`flexarm.sweep.spec`) and of an identification spec's ``[parameters]``.

    Parameters
    ----------
    table : mapping
        The tables, as read from TOML.
    prefix : str
        The dotted name of ``table`` with a trailing dot; ``""`` at the top.
    keep : callable, optional
        ``keep(dotted_name, table)``: whether a table value is kept whole; default: every table is flattened.
    twice : callable
        ``twice(dotted_name, prefix)``: the exception raised for a name given twice.

    Returns
    -------
    dict
        Dotted name -> value, in the order of ``table``.
    """
    out: dict = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and not (keep is not None and keep(name, value)):
            items = flatten_dotted(value, name + ".", keep, twice=twice)
        else:
            items = {name: value}
        for dotted, item in items.items():
            if dotted in out:
                raise twice(dotted, prefix)
            out[dotted] = item
    return out


#: How deep a configuration's keys go: section, axis, field, a motion's field (below: values, never looked into,
#: so a dict that holds itself is no endless recursion).
_KEY_DEPTH = 4


def _has_dotted_key(table: Mapping, depth: int = _KEY_DEPTH) -> bool:
    """Whether a key of ``table`` or of a table within it holds a dot (a quoted dotted key: ``"r.drive"``)."""
    return depth > 0 and any((isinstance(k, str) and "." in k) or (isinstance(v, Mapping) and
                                                                    _has_dotted_key(v, depth - 1))
                             for k, v in table.items())


def nest_dotted_keys(table: Mapping, prefix: str = "") -> dict:
    """``table`` with every quoted dotted key made the tables it names: ``{"axes": {"r.drive": "free"}}`` is
    ``{"axes": {"r": {"drive": "free"}}}``, ``{"arm.EI": 900.0}`` is ``{"arm": {"EI": 900.0}}``.

    TOML reads ``"r.drive" = "free"`` as one key named ``r.drive``; no key of a configuration holds a dot, so it can
    only mean the dotted name, as it does in a sweep file's ``[sweep.grid]`` (``"arm.EI" = [...]``) and an
    identification spec's ``[parameters]``, where the quoted dotted names are how parameters are written.  (It was
    "unknown parameter 'axes.r.drive'; did you mean 'axes.r.drive'?".)

    Parameters
    ----------
    table : mapping
        A configuration's tables as read from TOML (or given as a dict), nested.
    prefix : str
        The dotted name of ``table`` with a trailing dot (``"axes."``), for the message; ``""`` for a whole
        configuration.

    Returns
    -------
    dict
        A new nested dict (the values that are no tables are the same objects); ``table`` is not changed.

    Raises
    ------
    ParameterError
        When a parameter is given twice, by a quoted dotted key and by its table (``"r.drive" = "free"`` and
        ``[axes.r] drive = "locked"``).
    """
    out: dict = {}
    quoted: dict[str, str] = {}  # the dotted name of each value a quoted key gave -> that key
    for key, value in table.items():
        parts = key.split(".") if isinstance(key, str) and "." in key and all(key.split(".")) else [key]
        if isinstance(value, Mapping) and prefix.count(".") + len(parts) < _KEY_DEPTH:
            value = nest_dotted_keys(value, f"{prefix}{key}.")
        if len(parts) > 1:
            quoted[prefix + key] = key
        _place(out, parts, value, prefix, quoted)
    return out


def _place(node: dict, parts: list, value: Any, prefix: str, quoted: dict[str, str]) -> None:
    """Put ``value`` at ``parts`` below ``node`` (the table named ``prefix``), merged with the tables there; an axis
    given as its drive (``r = "free"``) is the table ``{"drive": "free"}``."""
    *heads, last = parts
    path = prefix
    for part in heads:
        child = node.get(part)
        if isinstance(child, str) and _is_axis(path + str(part)):
            child = node[part] = {"drive": child}
        elif child is None:
            child = node[part] = {}
        elif not isinstance(child, dict):
            raise _given_twice(path + str(part), quoted)
        node, path = child, f"{path}{part}."
    name = f"{path}{last}"
    if last not in node:
        node[last] = value
        return
    old = node[last]
    if _is_axis(name):
        old = node[last] = {"drive": old} if isinstance(old, str) else old
        value = {"drive": value} if isinstance(value, str) else value
    if not (isinstance(old, dict) and isinstance(value, Mapping)):
        raise _given_twice(name, quoted)
    for sub, subvalue in value.items():  # two tables of one name: merged key by key
        _place(old, [sub], subvalue, name + ".", quoted)


def _is_axis(name: str) -> bool:
    return name.startswith("axes.") and name.count(".") == 1


def _given_twice(name: str, quoted: dict[str, str]) -> ParameterError:
    """The error for ``name`` given by a quoted dotted key and by its table too."""
    key = next((q for d, q in quoted.items() if name == d or name.startswith(d + ".") or d.startswith(name + ".")),
               None)
    also = f": by the quoted key \"{key}\" and in its table; give it once" if key is not None else ""
    return ParameterError(f"{name} is given twice{also}")


def _check_keys(data: Any) -> dict[str, Any]:
    """Reject unknown keys and non-table sections; return a normalised deep copy.

    Axis tables given as a bare drive string (``r = "free"``) become
    ``{"drive": "free"}``; a quoted dotted key (``"r.drive"``) is the tables it names (:func:`nest_dotted_keys`).
    """
    if not isinstance(data, Mapping):
        raise ParameterError(f"configuration = {format_value(data)} is invalid: must be a table (dict)")
    if _has_dotted_key(data):
        data = nest_dotted_keys(data)
    out: dict[str, Any] = {}
    for key, value in data.items():
        key = str(key)
        if key in _TOP_SPECS:
            out[key] = value
            continue
        if key not in _SECTIONS:
            raise ParameterError(unknown_key_message(key))
        if not isinstance(value, Mapping):
            raise ParameterError(f"{key} = {format_value(value)} is invalid: must be a table of parameters")
        section: dict[str, Any] = {}
        for sub, subvalue in value.items():
            sub = str(sub)
            if key == "axes":
                if sub not in AXES:
                    raise ParameterError(unknown_key_message(f"axes.{sub}"))
                if isinstance(subvalue, str):
                    subvalue = {"drive": subvalue}
                if not isinstance(subvalue, Mapping):
                    raise ParameterError(
                        f"axes.{sub} = {format_value(subvalue)} is invalid: must be a table or a drive name "
                        f"({_axis_specs(sub)['drive'].range_text})"
                    )
                for k in subvalue:
                    if str(k) not in _axis_specs(sub):
                        raise ParameterError(unknown_key_message(f"axes.{sub}.{k}"))
                section[sub] = copy.deepcopy(dict(subvalue))
            else:
                if sub not in _SECTION_SPECS[key]:
                    raise ParameterError(unknown_key_message(f"{key}.{sub}"))
                section[sub] = copy.deepcopy(subvalue)
        out[key] = section
    return out


def check_axis_key(dotted: str) -> None:
    """Refuse an ``axes.<axis>.<field>…`` override key whose axis or field no axis table has.

    The message is the one loading a configuration gives; a field's own nested keys (``axes.phi.motion.duration``)
    depend on its value and are checked with it.

    Parameters
    ----------
    dotted : str
        The override key; keys outside ``axes`` pass.

    Raises
    ------
    ParameterError
        ``unknown parameter 'axes.r.led'; did you mean 'axes.r.lead'?`` (or the valid axes for an unknown axis).
    """
    parts = dotted.split(".")
    if parts[0] != "axes" or len(parts) < 2:
        return
    if parts[1] not in AXES:
        raise ParameterError(unknown_key_message(f"axes.{parts[1]}"))
    if len(parts) >= 3 and parts[2] not in _axis_specs(parts[1]):
        raise ParameterError(unknown_key_message(".".join(parts[:3])))


def _identical(a: Any, b: Any) -> bool:
    """``a == b`` with equal types throughout (``2.0`` is not ``2``, ``True`` not ``1``: a value of another type
    must still be validated); for the plain trees of :meth:`RunConfig.to_dict`."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_identical(v, b[k]) for k, v in a.items())
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_identical(x, y) for x, y in zip(a, b))
    return a == b


def _merge_axis(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    merged = dict(base)
    for key, value in over.items():
        old = merged.get("motion")
        if key == "motion" and isinstance(value, Mapping) and isinstance(old, Mapping):
            # A new profile kind replaces the old table (its fields would be
            # unknown to the new kind); the same kind is updated field by field
            # so that "axes.phi.motion.final_rate=8" keeps the duration.
            if "profile" in value and value["profile"] != old.get("profile"):
                merged["motion"] = dict(value)
            else:
                merged["motion"] = {**old, **value}
        else:
            merged[key] = value
    return merged


def _rederived_arm(arm_given: Mapping[str, Any], changed: Any) -> dict[str, None]:
    """Which of beam 2's mass m2 and density rho a merged ``[arm]`` table derives again (each set to None): rho
    when m2 is given alone; m2 when it is not given and the table changed (``changed()``: an arm that comes out
    unchanged is kept as it is)."""
    if "m2" in arm_given and "rho" not in arm_given:
        return {"rho": None}
    if "m2" not in arm_given and changed():
        return {"m2": None}
    return {}


def config_from_dict(data: Mapping[str, Any], base: RunConfig | None = None) -> RunConfig:
    """Build a validated configuration from a (partial) nested dict.

    Parameters
    ----------
    data : mapping
        Nested tables as read from TOML: ``{"arm": {"EI": 17.04}, ...}``, values
        in SI units. Keys absent here keep the value of ``base``. An axis may
        be a bare drive string. For beam 2's mass: ``m2`` alone derives
        ``rho = m2/(A2·L2)``; ``rho`` alone, or neither (e.g. only ``A2`` or
        ``L2`` changed), derives ``m2 = rho·A2·L2``; both must agree to
        relative 1e-3.
    base : RunConfig, optional
        Configuration to merge over; default :func:`default_config`.

    Returns
    -------
    RunConfig
        The validated configuration.

    Raises
    ------
    ParameterError
        On an unknown key (with a suggestion), a missing or invalid value, or
        a violated cross-field rule.
    """
    given = _check_keys(data)
    _require_base(base, "config_from_dict(data, base): base")
    base = default_config() if base is None else base
    # Only the sections the input touches are taken apart and validated again (a preset may touch any); the
    # others are the base's own, already validated, objects, and so is a touched section that comes out
    # unchanged.  A sweep resolves thousands of configurations that differ in one or two sections: converting
    # and validating every field of every section dominated its set-up.
    touched = set(_SECTIONS) if given_preset(given) is not None else {k for k in given if k in _SECTIONS}
    merged: dict[str, Any] = {"name": base.name, "description": base.description, "plant": base.plant}
    merged.update({section: base.section_dict(section) for section in _SECTIONS if section in touched})
    # what the base had, two levels deep (the merge below replaces values, it never edits one in place)
    pristine = {key: ({a: dict(t) for a, t in merged[key].items()} if key == "axes" else dict(merged[key]))
                for key in touched}
    for key, value in given.items():
        if key == "axes":
            for axis, table in value.items():
                merged["axes"][axis] = _merge_axis(merged["axes"][axis], table)
        elif key in _TOP_SPECS:
            merged[key] = value
        else:
            merged[key].update(value)

    apply_preset(merged, given)

    if "arm" in touched:
        merged["arm"].update(_rederived_arm(given.get("arm", {}),
                                            lambda: not _identical(merged["arm"], pristine["arm"])))
    for axis, table in given.get("axes", {}).items():
        # As m2 and rho: a new lead or pitch diameter re-derives the lead angle, a new lead angle replaces them.
        if ("lead" in table or "pitch_diameter" in table) and "lead_angle" not in table:
            merged["axes"][axis]["lead_angle"] = None
        elif "lead_angle" in table and "lead" not in table and "pitch_diameter" not in table:
            merged["axes"][axis]["lead"] = merged["axes"][axis]["pitch_diameter"] = None

    sections: dict[str, Any] = {}
    for section in _SECTIONS:
        if section not in touched or _identical(merged[section], pristine[section]):
            sections[section] = getattr(base, section)
        elif section == "axes":
            drives = {}
            for axis in AXES:
                table = merged["axes"][axis]
                specs = _axis_specs(axis)
                # Checked here with the full name ("axes.phi.motion.duration");
                # AxisDrive itself only knows it is "an axis".
                values = {k: _coerce(f"axes.{axis}.{k}", specs[k], v) for k, v in table.items()}
                try:
                    drives[axis] = AxisDrive(**values)
                except ParameterError as exc:  # a cross-field rule of the table: name the axis
                    text = str(exc)
                    raise ParameterError(f"axes.{axis}.{text[5:]}" if text.startswith("axis ") else text) from None
            sections["axes"] = AxesSettings(**drives)
        else:
            sections[section] = _SECTION_CLASSES[section](**merged[section])
    return RunConfig(name=merged["name"], description=merged["description"], plant=merged["plant"], **sections)


#: Limits on a configuration text, checked before it is parsed: a configuration is a few kilobytes, and
#: TOML parsers are slow (quadratic or recursive) on some huge or deep inputs.
MAX_TOML_BYTES = 1 << 20
MAX_TOML_DEPTH = 32
MAX_TOML_STRING = 10_000
MAX_KEY_PARTS = 32
#: What is wrong with a TOML integer that Python will not convert (more than ``sys.get_int_max_str_digits()``).
TOO_MANY_DIGITS = "an integer literal has more digits than any parameter takes (at most 4300)"

_TOML_TOKEN = re.compile(r"""("{3}|'{3}|"|'|#|[\[\]{}=,.\n])""")


def check_toml_text(text: str, source: str) -> None:
    """Refuse a TOML text that is too large, too deep, has too long a string or dotted key, before parsing.

    Raises
    ------
    ParameterError
        Naming ``source`` (a file or an override) and the limit.
    """
    if len(text) > MAX_TOML_BYTES:
        raise ParameterError(f"{source}: {len(text):,} characters is too large for a configuration (at most "
                             f"{MAX_TOML_BYTES:,})")
    depth = parts = 0
    pos, end = 0, len(text)
    while True:
        m = _TOML_TOKEN.search(text, pos)
        if m is None:
            return
        tok, pos = m.group(1), m.end()
        if tok in ('"', "'", '"""', "'''"):
            close = text.find(tok, pos) if tok != '"' else _basic_string_end(text, pos)
            close = end if close < 0 else close
            if close - pos > MAX_TOML_STRING:
                raise ParameterError(f"{source}: a string of {close - pos:,} characters is too long (at most "
                                     f"{MAX_TOML_STRING:,})")
            pos = close + len(tok)
        elif tok == "#":
            nl = text.find("\n", pos)
            pos = end if nl < 0 else nl
        elif tok in "[{":
            depth += 1
            parts = 0
            if depth > MAX_TOML_DEPTH:
                raise ParameterError(f"{source}: arrays or tables nested more than {MAX_TOML_DEPTH} deep")
        elif tok in "]}":
            depth = max(depth - 1, 0)
        elif tok == ".":
            k = m.start()
            if not (0 < k < end - 1 and text[k - 1].isdigit() and text[k + 1].isdigit()):  # not a decimal point
                parts += 1
                if parts > MAX_KEY_PARTS:
                    raise ParameterError(f"{source}: a dotted key of more than {MAX_KEY_PARTS} parts")
        else:  # = , newline end a key
            parts = 0


def _basic_string_end(text: str, pos: int) -> int:
    """Index of the closing quote of a basic string starting at ``pos`` (escapes skipped), or -1."""
    while True:
        k = text.find('"', pos)
        if k < 0:
            return -1
        backslashes = 0
        while text[k - 1 - backslashes] == "\\":
            backslashes += 1
        if backslashes % 2 == 0:
            return k
        pos = k + 1


def _read_toml(path: Any) -> dict[str, Any]:
    if isinstance(path, (str, os.PathLike)):  # a user's file: a regular file, bounded (flexarm.input_files)
        text = read_text(path, "configuration file", MAX_TOML_BYTES, kind="a TOML file")
    else:  # a bundled scenario (importlib.resources: possibly inside a zip)
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise ParameterError(f"{path}: cannot read configuration file: {exc.strerror or exc}") from exc
        if len(data) > MAX_TOML_BYTES:
            raise ParameterError(f"{path}: too large for a configuration (at most {MAX_TOML_BYTES:,} bytes)")
        text = data.decode("utf-8")
    check_toml_text(text, str(path))
    try:
        return tomllib.loads(text, parse_float=read_float)  # (1e309 kept as typed: refused by its check)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: invalid TOML: {exc}") from None
    except ValueError:  # tomllib's int() of a literal beyond Python's int/str conversion limit
        raise ParameterError(f"{path}: invalid TOML: {TOO_MANY_DIGITS}") from None
    except RecursionError:  # pragma: no cover - the depth limit comes first
        raise ParameterError(f"{path}: invalid TOML: nested too deeply") from None


def load_config(path: Any, base: RunConfig | None = None, overrides: Iterable[str] = ()) -> RunConfig:
    """Load a (partial) configuration from a TOML file, merged over ``base``.

    A file that names no ``model.preset`` and is not merged over a ``base`` gets the preset
    :data:`~flexarm.parameters.presets.FILE_DEFAULT_PRESET` (``"physical"``; docs/model.md).

    Parameters
    ----------
    path : str, os.PathLike or importlib.resources.abc.Traversable
        The TOML file.
    base : RunConfig, optional
        Configuration to merge over; default :func:`default_config`.
    overrides : iterable of str
        ``--set`` style overrides (see :func:`apply_overrides`), taken together with the file's values: both
        count as given explicitly, so both win over a preset either of them names.

    Returns
    -------
    RunConfig
        The validated configuration.

    Raises
    ------
    ParameterError
        If the file cannot be read or parsed, or holds an invalid value or
        key; the message starts with the file name.
    """
    data = _read_toml(path)
    if _has_dotted_key(data):  # (before the preset is looked for: "model.preset" = "report" names one)
        try:
            data = nest_dotted_keys(data)
        except ParameterError as exc:
            raise ParameterError(f"{path}: {exc}") from None
    if base is None and given_preset(data) is None and isinstance(data.get("model", {}), Mapping):
        data.setdefault("model", {})["preset"] = FILE_DEFAULT_PRESET
    try:
        config = config_from_dict(data, base)
    except ParameterError as exc:
        raise ParameterError(f"{path}: {exc}") from exc
    overrides = list(overrides)
    if overrides:
        combined = copy.deepcopy(data)
        _merge_override_items(combined, overrides)
        config = config_from_dict(combined, base)
    return config


#: A TOML decimal integer or float without underscores (``2``, ``-0.5``, ``1e-08``, ``3.2e4``: what a sweep's
#: points and most ``--set`` values are), which Python's int()/float() read exactly as TOML does (tomllib: float()
#: of the same text), ~20 times faster than a TOML document per value.  Anything else goes to tomllib.
_PLAIN_NUMBER = re.compile(r"[+-]?(?:0|[1-9][0-9]*)(?P<fraction>(?:\.[0-9]+)?(?:[eE][+-]?[0-9]+)?)")


def _parse_override_value(text: str) -> Any:
    """Parse ``text`` as a TOML value (0, 1e-3, true, "x", [1, 2], {a = 1}); else a bare string."""
    number = _PLAIN_NUMBER.fullmatch(text) if len(text) <= 64 else None
    if number is not None:
        return read_float(text) if number.group("fraction") else int(text)
    check_toml_text(text, f"override value {text[:40]!r}")
    try:
        return tomllib.loads(f"v = {text}", parse_float=read_float)["v"]
    except ValueError:  # not TOML (TOMLDecodeError), or an integer of too many digits: the bare string
        return text


def _resolve_override_key(key: str) -> list[str]:
    """Dotted path of an override key, resolving a unique bare field name."""
    if "." in key or key in _TOP_SPECS or key in _SECTIONS:
        return key.split(".")
    candidates = [n for n in _ALL_NAMES if n.rpartition(".")[2] == key]
    if len(candidates) == 1:
        return candidates[0].split(".")
    if len(candidates) > 1:
        raise ParameterError(
            f"ambiguous parameter '{key}': could be {', '.join(candidates)}; give the full dotted name"
        )
    raise ParameterError(unknown_key_message(key))


def _deep_set(tree: dict[str, Any], path: list[str], value: Any) -> None:
    node = tree
    for i, part in enumerate(path[:-1]):
        child = node.get(part)
        if isinstance(child, str) and path[0] == "axes" and i == 1:
            child = {"drive": child}  # "axes.phi=prescribed" then "axes.phi.motion=..."
        if not isinstance(child, dict):
            child = {}
        node[part] = child
        node = child
    last = path[-1]
    old = node.get(last)
    if isinstance(value, str) and path[0] == "axes" and len(path) == 2:
        value = {"drive": value}
    if isinstance(old, dict) and isinstance(value, Mapping):
        merged = dict(old)
        for k, v in value.items():
            _deep_set(merged, [k], v)
        value = merged
    node[last] = value


def apply_overrides(config: RunConfig, overrides: Iterable[str]) -> RunConfig:
    """Apply ``--set`` style overrides to a configuration.

    Parameters
    ----------
    config : RunConfig
        Configuration to start from.
    overrides : iterable of str
        Each ``"dotted.key=value"`` (e.g. ``"arm.g=0"``,
        ``"axes.phi.drive=prescribed"``, ``"initial.q1=[0.01,0]"``,
        ``"model.axial_stiffening=false"``), values in SI units. The value is
        parsed as a TOML value, else taken as a bare string. A bare field name
        is accepted when unique across sections (``"g=0"`` is ``arm.g``).
        Later overrides of the same key win. ``m2`` alone re-derives ``rho``;
        ``rho``, ``A2`` or ``L2`` alone re-derive ``m2``.

    Returns
    -------
    RunConfig
        The new, validated configuration (``config`` is unchanged).

    Raises
    ------
    ParameterError
        On a malformed override, an unknown or ambiguous key, or an invalid
        value; the message quotes the override.
    """
    _require_base(config, "apply_overrides(config, overrides): config")  # (before an empty list returns it)
    check_override_list(overrides)
    data: dict[str, Any] = {}
    _merge_override_items(data, overrides)
    if not data:
        return config
    return config_from_dict(data, base=config)


def _require_base(base: Any, what: str) -> None:
    """Refuse (TypeError saying what to pass) a configuration to merge over that is not a RunConfig or None: a
    scenario's name or a dict was "AttributeError: 'str' object has no attribute 'name'"."""
    if base is not None and not isinstance(base, RunConfig):
        raise TypeError(f"{what} must be a RunConfig (flexarm.load_scenario(name) makes one), not "
                        f"{type(base).__name__} {format_value(base)}")


def check_override_list(overrides: Any, name: str = "overrides") -> None:
    """Refuse ``overrides`` that is not a list (an iterable) of ``"key=value"`` texts but one text or a dict,
    which iterating would read letter by letter (``override 'a' is not of the form key=value``) or by its keys.

    Parameters
    ----------
    overrides : object
        What the caller gave as the overrides.
    name : str
        How the caller gave it, for the message (the keyword).

    Raises
    ------
    ParameterError
        ``overrides`` a str, bytes, a mapping or not iterable.
    """
    if isinstance(overrides, (str, bytes, Mapping)) or not isinstance(overrides, Iterable):
        hint = " (of a dict: [f'{k}={v}' for k, v in overrides.items()])" if isinstance(overrides, Mapping) else ""
        raise ParameterError(f"{name} = {format_value(overrides)} is invalid: must be a list of 'key=value' strings, "
                             f"e.g. ['arm.g=0']{hint}")


def _merge_override_items(data: dict[str, Any], overrides: Iterable[str]) -> None:
    """Set each ``"dotted.key=value"`` of ``overrides`` in the nested dict ``data`` (in place)."""
    for item in overrides:
        if not isinstance(item, str) or "=" not in item:
            raise ParameterError(f"override {item!r} is not of the form key=value (e.g. arm.g=0)")
        key, _, raw = item.partition("=")
        key = key.strip()
        if not key:
            raise ParameterError(f"override {item!r} has no key: expected key=value (e.g. arm.g=0)")
        path = _resolve_override_key(key)
        _deep_set(data, path, _parse_override_value(raw.strip()))

