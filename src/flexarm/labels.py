"""Symbols, descriptions and display units of the result columns: one source for every label.

The run figures, the overview, the analysis figures, the HTML viewer and the labelled data
(:meth:`flexarm.results.SimulationResult.to_xarray`) all name a column the same way, with the report's
symbols::

    r, θ, φ, q₁₁ … q₂ₙ, v₁₁ … w₁ₙ (case 1's beam 1), ṙ, θ̇, φ̇, q̇₁₁, z_r, z_θ, z_φ, F_c, T_c,θ, T_c,φ, E_kin, …,
    V_tip, W_tip

:func:`tex_symbol` gives the Matplotlib mathtext form (``$T_{c,\\theta}$``), :func:`text_symbol` the plain
Unicode form (``T_c,θ``), :func:`describe` a sentence with the unit for data attributes, and
:func:`display_unit` the unit as people write it (``N·m``, not ``N*m``).  :func:`si_prefixed` picks an SI
prefix (mm, µm, mN·m …) so that an axis needs no separate multiplier ("1e−6") that would collide with the
panel above.  :func:`frequency_text` writes a frequency as people read it, ``135.9 rad/s (21.63 Hz)``: the
model works in rad/s, and Hz stands beside it wherever a user reads a frequency.  Nothing here imports
Matplotlib.
"""

from __future__ import annotations

import math
import re

__all__ = ["result_labels", "tex_symbol", "text_symbol", "describe", "display_unit", "axis_label", "text_label", "si_prefixed",
           "hz", "frequency_text", "udunits", "netcdf_name", "CF_CONVENTIONS", "turns_text", "turns_warning"]

def result_labels(n: int) -> list[str]:
    """Result column names of the coordinates: the report's r, theta, phi, q11, q12, …, q21, q22, …

    For ten or more modes an underscore separates direction and mode (q1_10) to stay unambiguous.
    """
    sep = "_" if n >= 10 else ""
    return ["r", "theta", "phi"] + [f"q1{sep}{i + 1}" for i in range(n)] + [f"q2{sep}{i + 1}" for i in range(n)]


_GREEK_TEX = {"theta": r"\theta", "phi": r"\varphi"}
_GREEK_TEXT = {"theta": "θ", "phi": "φ"}
_SUB_DIGITS = str.maketrans("0123456789,", "₀₁₂₃₄₅₆₇₈₉,")

#: Column name -> (mathtext body, Unicode text, description) for names that are not patterns.
_FIXED = {
    "t": ("t", "t", "time"),
    "r": ("r", "r", "protruding length of beam 2 (telescoping coordinate)"),
    "theta": (r"\theta", "θ", "elevation of the arm about the horizontal axis K"),
    "phi": (r"\varphi", "φ", "azimuth of the arm about the vertical axis J"),
    "F_c": ("F_c", "F_c", "control force of the r leadscrew"),
    "T_c_theta": (r"T_{c,\theta}", "T_c,θ", "control torque of the θ leadscrew"),
    "T_c_phi": (r"T_{c,\varphi}", "T_c,φ", "control torque of the φ axis"),
    "energy_kinetic": (r"E_\mathrm{kin}", "E_kin", "kinetic energy"),
    "energy_gravity": (r"E_\mathrm{grav}", "E_grav", "gravitational potential energy"),
    "energy_strain": (r"E_\mathrm{strain}", "E_strain", "bending strain energy of beam 2"),
    "energy_total": (r"E_\mathrm{total}", "E_total", "total energy: kinetic + gravity + strain + axial-stiffening potential"),
    "tip_V": (r"V_\mathrm{tip}", "V_tip", "tip deflection V in the plane of θ (along j), Σ Φ_i(1) q1_i"),
    "tip_W": (r"W_\mathrm{tip}", "W_tip", "tip deflection W normal to that plane (along k), Σ Φ_i(1) q2_i"),
    "tip_x": (r"x_\mathrm{tip}", "x_tip", "payload position along I (horizontal), deflection included"),
    "tip_y": (r"y_\mathrm{tip}", "y_tip", "payload position along J (vertical, up), deflection included"),
    "tip_z": (r"z_\mathrm{tip}", "z_tip", "payload position along K (horizontal), deflection included"),
    "tip_rigid_x": (r"x_\mathrm{tip,rigid}", "x_tip,rigid", "payload position along I of the rigid arm (no deflection)"),
    "tip_rigid_y": (r"y_\mathrm{tip,rigid}", "y_tip,rigid", "payload position along J of the rigid arm (no deflection)"),
    "tip_rigid_z": (r"z_\mathrm{tip,rigid}", "z_tip,rigid", "payload position along K of the rigid arm (no deflection)"),
    "x1": ("x_1", "x₁", "displacement of the rigid mass (two-mass model)"),
    "x2": ("x_2", "x₂", "displacement of the flexible mass (two-mass model)"),
    "F1": ("F_1", "F₁", "control force on the rigid mass (two-mass model)"),
    "F2": ("F_2", "F₂", "force on the flexible mass (two-mass model)"),
}
_MODAL = re.compile(r"^q([12])_?(\d+)$")
#: Case 1's beam-1 coordinates: v1_k (V, in the plane of θ) and w1_k (W), columns v11, v12, …, w11, …
_BEAM1 = re.compile(r"^([vw])1(_?)(\d+)$")


def _base(name: str) -> tuple[str, str, str]:
    if name in _FIXED:
        return _FIXED[name]
    m = _MODAL.match(name)
    if m:
        d, i = m.group(1), m.group(2)
        sub = f"{d}{i}" if len(i) == 1 and "_" not in name else f"{d},{i}"
        what = "V (in the plane of θ)" if d == "1" else "W (normal to it)"
        return f"q_{{{sub}}}", "q" + sub.translate(_SUB_DIGITS), f"modal coordinate {i} of the deflection {what}"
    m = _BEAM1.match(name)
    if m:
        d, sep, k = m.groups()
        sub = f"1{k}" if len(k) == 1 and not sep else f"1,{k}"
        what = "V (in the plane of θ)" if d == "v" else "W (normal to it)"
        return (f"{d}_{{{sub}}}", d + sub.translate(_SUB_DIGITS),
                f"modal coordinate {k} of beam 1's deflection {what} (case 1)")
    if name.endswith("_dot"):
        tex, text, what = _base(name[: -len("_dot")])
        match = re.match(r"^(\\?[A-Za-z]+)(.*)$", tex)
        assert match is not None  # every symbol starts with a letter or a TeX command
        head, sub = match.groups()  # the dot goes on q, not on q_{11}
        return rf"\dot{{{head}}}{sub}", _dot(text), f"rate of {what}"
    if name.startswith("z_"):
        axis = name[2:]
        return (f"z_{{{_GREEK_TEX.get(axis, axis)}}}", f"z_{_GREEK_TEXT.get(axis, axis)}",
                f"integrator state of the {_GREEK_TEXT.get(axis, axis)} servo (integral of reference − position)")
    escaped = name.replace("_", r"\_")
    return rf"\mathrm{{{escaped}}}", name, name.replace("_", " ")


def _dot(text: str) -> str:
    """``text`` with a combining dot above its first character (θ -> θ̇, q₁₁ -> q̇₁₁)."""
    return text[0] + "\u0307" + text[1:] if text else text


def tex_symbol(name: str) -> str:
    """Matplotlib mathtext symbol of a result column, with the dollars: ``theta`` -> ``$\\theta$``."""
    return f"${_base(name)[0]}$"


def text_symbol(name: str) -> str:
    """Plain Unicode symbol of a result column: ``theta`` -> ``θ``, ``q11`` -> ``q₁₁``, ``T_c_theta`` -> ``T_c,θ``."""
    return _base(name)[1]


def describe(name: str, unit: str = "") -> str:
    """One-line description of a result column (for data attributes and tooltips), with its unit."""
    what = _base(name)[2]
    return f"{what} [{display_unit(unit)}]" if unit else what


def display_unit(unit: str) -> str:
    """The unit as people write it: ``N*m`` -> ``N·m``, ``rad*s`` -> ``rad·s``; empty -> ``–``."""
    return unit.replace("*", "·") if unit else "–"


#: The CF version that flexarm's labelled files (``timeseries.nc``, ``sweep.nc``) follow: their global
#: ``Conventions`` attribute.
CF_CONVENTIONS = "CF-1.11"

_UDUNITS = (("·", "*"), ("^½", "^0.5"), ("²", "^2"), ("³", "^3"))


def udunits(unit: str) -> str:
    """The unit as UDUNITS-2 (and so the CF conventions) parses it: ``N·m²`` -> ``N*m^2``, ``N·s^½`` ->
    ``N*s^0.5``, ``kg/m³`` -> ``kg/m^3``; a dimensionless or empty unit -> ``"1"``.

    flexarm writes units with ``*`` already (``N*m``); the parameter table writes them as people do.  A
    description that is not a unit (``"state units (m, rad, …)"``) is also ``"1"``: the value has no single
    unit, and the description says what it is.
    """
    text = (unit or "").strip()
    for a, b in _UDUNITS:
        text = text.replace(a, b)
    if not text or " " in text or not re.fullmatch(r"[A-Za-z0-9*/^().%-]+", text):
        return "1"
    return text


def netcdf_name(name: str) -> str:
    """``name`` as a netCDF/CF variable, dimension or attribute name: letters, digits and underscores, starting
    with a letter (CF §2.3), so that it also works as a Python attribute (``ds.arm_EI``): ``arm.EI`` ->
    ``arm_EI``, ``axes.r.lead`` -> ``axes_r_lead``.  The dotted parameter name stays in the variable's
    ``parameter`` attribute."""
    text = re.sub(r"[^A-Za-z0-9_]", "_", name)
    return text if text[:1].isalpha() else "v_" + text


def axis_label(name: str, unit: str, prefix: str = "") -> str:
    """Axis label of a result column in mathtext, e.g. ``$q_{11}$ [mm]`` (``prefix`` an SI prefix or '')."""
    return f"{tex_symbol(name)} [{prefix}{display_unit(unit)}]"


def text_label(name: str, unit: str) -> str:
    """Plain-text label of a result column, e.g. ``T_c,θ [N·m]``."""
    return f"{text_symbol(name)} [{display_unit(unit)}]"


_PREFIXES = ((1e3, "k"), (1.0, ""), (1e-3, "m"), (1e-6, "µ"), (1e-9, "n"))


def si_prefixed(peak: float, unit: str) -> tuple[float, str]:
    """(factor, prefix) so that ``values / factor`` shows ``peak`` (the largest magnitude) in [0.1, 1000).

    A dimensionless or empty unit, one that already has a prefix or does not start with a unit symbol
    (``kg``, ``1/s``), a non-finite or zero peak get (1, ""): no prefix.  The prefixes are k, m, µ, n.
    """
    if not unit or not unit[0].isalpha() or unit.startswith("k") or not math.isfinite(peak) or peak <= 0:
        return 1.0, ""
    if 0.1 <= peak < 1000.0:
        return 1.0, ""
    for factor, prefix in _PREFIXES:
        if peak / factor >= 0.1:
            return factor, prefix
    return _PREFIXES[-1]


def hz(omega: float) -> float:
    """The frequency f = ω/2π (Hz) of an angular frequency ``omega`` (rad/s)."""
    return omega / (2 * math.pi)


def frequency_text(omega: float, digits: int = 4, unit: bool = True) -> str:
    """``135.9 rad/s (21.63 Hz)``: an angular frequency ``omega`` (rad/s) with f = ω/2π (Hz) beside it, both to
    ``digits`` significant digits; ``unit=False`` gives ``135.9 (21.63 Hz)`` for a list whose unit is stated once."""
    return f"{omega:.{digits}g}{' rad/s' if unit else ''} ({hz(omega):.{digits}g} Hz)"


def turns_text(given: str, angle: float, *, remedy: str = "") -> str:
    """What is said of an angle beyond one turn, as degrees typed for radians would be; '' within a turn.

    Parameters
    ----------
    given : str
        The angle as the user gave it, without its value, e.g. ``"--theta"`` (or ``"--to theta="``,
        ``"initial.theta ="``, ``"experiment 'move': peak channels.theta (column 'enc' of data.csv) ="``: a
        name ending in ``=`` is joined to the value without a space, one ending in `` =`` with one).
    angle : float
        The angle, rad.
    remedy : str, optional
        What the user would change were the number degrees, e.g. ``"give unit = 'deg'"`` for a data column;
        said after the degrees' reading, and only where it is said (abs(angle) <= 360).  Empty: none.

    Returns
    -------
    str
        ``--theta 90 rad is 14.3 turns; angles are in radians (90° = 1.571 rad)`` when abs(angle) > 2π, else '';
        the degrees' reading (and the remedy, ``...(90° = 1.571 rad); if it is in degrees, give unit = 'deg'``)
        only for abs(angle) <= 360 (a larger number is no angle typed in degrees either).
    """
    if not abs(angle) > 2 * math.pi:
        return ""
    sep = "" if given.endswith("=") and not given.endswith(" =") else " "
    degrees = f" ({angle:g}° = {math.radians(angle):.4g} rad)" if abs(angle) <= 360 else ""
    if degrees and remedy:
        degrees += f"; if it is in degrees, {remedy}"
    return f"{given}{sep}{angle:g} rad is {abs(angle) / (2 * math.pi):.3g} turns; angles are in radians{degrees}"


def turns_warning(given: str, angle: float) -> str:
    """:func:`turns_text` as a command's warning line (``flexarm: warning: ...``); '' within a turn.

    Parameters
    ----------
    given : str
        The angle as the user gave it, without its value (:func:`turns_text`).
    angle : float
        The angle, rad.

    Returns
    -------
    str
        ``flexarm: warning: --theta 90 rad is 14.3 turns; angles are in radians (90° = 1.571 rad)`` when
        abs(angle) > 2π, else ''.
    """
    text = turns_text(given, angle)
    return f"flexarm: warning: {text}" if text else ""
