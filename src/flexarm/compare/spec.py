"""What a comparison runs: controller labels and the perturbed arms, as sweep points.

A controller label is a registered controller name (``servo``, ``servo+strain``, ``lqr``, ``lqg``, or a
plug-in), optionally followed by ``+<shaper>`` (``zv``, ``zvd``, ``zvdd``, ``ei``): ``servo+zvd`` is the
report's servo on a ZVD-shaped reference, ``lqr+ei`` the LQR on an EI-shaped one.  Each becomes the overrides
``controller.type=…`` and ``shaper.type=…``.  ``plan+<controller>`` (``plan+servo``, ``plan+lqr``) is that
controller's feedback on top of a planned move (``flexarm plan``, planned once on the nominal arm: the planned
reference and its feed-forward efforts, the feedback acting on the error about the plan — the joints', and the
planned bending's for ``lqr``, ``lqg`` and ``servo+strain``; docs/planning.md).

The arms: the scenario's own (``nominal``) and, for every ``--perturb KEY=v1,v2,…``, one arm per value with
only KEY changed (one parameter at a time).  For the arm parameters of ``[design]`` (``arm.m1``, ``arm.mp``,
``arm.rho``, ``arm.EI``, ``arm.g``) the design model is pinned at the nominal value
(``design.arm_<name>``): every controller is designed on the nominal arm and evaluated on the perturbed one.
Another parameter changes the design too (the comparison says so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import ParameterError, as_given, entry_name, format_value

__all__ = ["ControllerChoice", "ArmVariant", "parse_controllers", "parse_perturbation", "arm_variants", "nominal_value",
           "DEFAULT_CONTROLLERS", "PINNED"]

DEFAULT_CONTROLLERS = "servo,servo+zvd,servo+strain,lqr,lqg"
#: Arm parameters whose design value is pinned at the nominal one when they are perturbed.
PINNED = ("m1", "mp", "rho", "EI", "g")


@dataclass(frozen=True)
class ControllerChoice:
    """One controller of a comparison: its label and the overrides that select it."""

    label: str
    controller: str
    shaper: str
    planned: bool = False

    @property
    def overrides(self) -> dict:
        return {"controller.type": self.controller, "shaper.type": self.shaper}


@dataclass(frozen=True)
class ArmVariant:
    """One arm of a comparison: ``name`` (``nominal`` or ``KEY=value``), the parameter, its value and the point
    values (parameter and, if pinned, its design value)."""

    name: str
    parameter: str = ""
    value: float = math.nan
    values: dict = field(default_factory=dict)
    design_pinned: bool = True


def parse_controllers(text: str, name: str = "controllers") -> list[ControllerChoice]:
    """The controllers of a comma-separated label list (see the module docstring).

    ``name``: how the caller gave ``text``, for the messages: the keyword (``controllers: 'pidd' names no
    controller``) by default; ``flexarm compare`` passes its option ``"--controllers"``.

    Raises
    ------
    ParameterError
        For an unknown controller or shaper, a repeated label or an empty list.
    """
    from ..design.registry import names
    from ..references.shaping import SHAPER_TYPES

    known = names()
    out, seen = [], set()
    for raw in str(text).split(","):
        label = raw.strip()
        if not label:
            continue
        if label in seen:
            raise ParameterError(f"{name}: {label!r} is given twice")
        seen.add(label)
        tokens = label.split("+")
        planned = tokens[0] == "plan" and "plan" not in known
        if planned:
            tokens = tokens[1:]
            if not tokens:
                raise ParameterError(f"{name}: {label!r}: give the feedback on top of the plan, e.g. plan+servo "
                                     "(or plan+open-loop for the planned efforts alone)")
        # the longest prefix that is a registered controller (servo+strain is one name)
        for cut in range(len(tokens), 0, -1):
            controller = "+".join(tokens[:cut])
            if controller in known:
                break
        else:
            raise ParameterError(f"{name}: {label!r} names no controller; registered: {', '.join(known)} "
                                 f"(optionally +{'/+'.join(SHAPER_TYPES)})")
        rest = tokens[cut:]
        if planned and rest:
            raise ParameterError(f"{name}: {label!r}: a planned move is not shaped again (+{rest[0]})")
        if len(rest) > 1 or (rest and rest[0] not in SHAPER_TYPES):
            raise ParameterError(f"{name}: {label!r}: after {controller!r} only one shaper may follow "
                                 f"(+{', +'.join(SHAPER_TYPES)}), not {'+'.join(rest)!r}")
        out.append(ControllerChoice(label, controller, rest[0] if rest else "none", planned=planned))
    if not out:
        raise ParameterError(f"{as_given(name, text)} is empty: give e.g. {DEFAULT_CONTROLLERS}")
    return out


def parse_perturbation(text: str, name: str = "perturb") -> tuple[str, list[float]]:
    """``KEY=v1,v2,…`` -> (KEY, values); values must be finite numbers.

    ``name``: how the caller gave ``text``, for the messages: the keyword (``perturb['arm.EI']: 'x' is not a
    number``) by default; ``flexarm compare`` passes its option ``"--perturb"`` (``--perturb arm.EI: 'x'``)."""
    key, sep, values = str(text).partition("=")
    if not sep or not key.strip() or not values.strip():
        raise ParameterError(f"{as_given(name, text)} is invalid: give KEY=v1,v2,... (e.g. arm.mp=0,0.07,0.2)")
    out = []
    for v in values.split(","):
        try:
            # an integer literal stays an integer: modes.n=1,3 read as 1.0 was refused as "must be an integer"
            x = int(v) if v.strip().lstrip("+-").isdigit() else float(v)
        except ValueError:
            raise ParameterError(f"{entry_name(name, key.strip())}: {v.strip()!r} is not a number") from None
        if not math.isfinite(x):
            raise ParameterError(f"{entry_name(name, key.strip())}: {v.strip()!r} is out of range: must be finite")
        out.append(x)
    return key.strip(), out


def nominal_value(config, dotted: str):
    """The value of the parameter ``dotted`` in ``config``, each component of its name an attribute
    (``arm.EI``, ``axes.r.friction``, ``controller.sample_time``: None when unset).

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        The configuration.
    dotted : str
        The full dotted name of the parameter.

    Returns
    -------
    object
        Its value, in its SI unit.
    """
    value = config
    for part in dotted.split("."):
        value = getattr(value, part)
    return value


def arm_variants(config, perturbations, name: str = "perturb") -> list[ArmVariant]:
    """The nominal arm and one arm per perturbed value (module docstring); values equal to the nominal one
    are the nominal arm.  ``name``: how the caller gave the perturbations, for the messages (the keyword;
    ``flexarm compare`` passes ``"--perturb"``).  Each perturbed arm is checked here, named as given
    (``--perturb arm.mp=-1: arm.mp = -1.0 is out of range ...``): the sweep refused it later, once per
    controller, naming its points."""
    from ..parameters import PARAMETER_DOCS
    from ..parameters.loading import _resolve_override_key, apply_overrides, unknown_key_message

    variants = [ArmVariant("nominal")]
    for key, values in perturbations:
        try:
            dotted = ".".join(_resolve_override_key(key))
        except ParameterError as exc:  # (a bare unknown name: "unknown parameter 'nosuch'", its option unnamed)
            raise ParameterError(f"{entry_name(name, key)}: {exc}") from None
        if dotted not in PARAMETER_DOCS:
            raise ParameterError(f"{entry_name(name, key)}: {unknown_key_message(dotted)}")  # (with the closest)
        section, _, leaf = dotted.partition(".")
        nominal = nominal_value(config, dotted)  # (axes.r.friction: getattr(config.axes, 'r.friction') failed)
        pinned = section == "arm" and leaf in PINNED
        for v in values:
            if isinstance(nominal, (int, float)) and float(nominal) == v:
                continue
            point = {dotted: v}
            if pinned:
                point[f"design.arm_{leaf}"] = float(nominal)
            try:
                apply_overrides(config, [f"{k}={value!r}" for k, value in point.items()])
            except ParameterError as exc:
                shown = f"{v:g}" if isinstance(v, float) else format_value(v)  # (an integer as typed, not 1.11111e+30)
                raise ParameterError(f"{as_given(entry_name(name, key), v, shown=shown)}: {exc}") from None
            variants.append(ArmVariant(f"{dotted}={v:g}", dotted, v, point, pinned))
    return variants
