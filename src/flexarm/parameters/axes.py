"""``[axes]``: how each joint is driven."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import ParameterError, format_value
from ..motion import MotionProfile
from ._spec import (
    _AXIS_FORCE_UNIT,
    _AXIS_POS_UNIT,
    _AXIS_WORDS,
    _NONNEG,
    AXES,
    _coerce,
    _normalise_fields,
    _real,
    _Spec,
)


def _axis_specs(axis: str | None) -> dict[str, _Spec]:
    """Specs of one ``[axes.<axis>]`` table; ``axis=None`` gives generic units."""
    force = _AXIS_FORCE_UNIT[axis] if axis else "N or N·m"
    pos = _AXIS_POS_UNIT[axis] if axis else "m or rad"
    word = f"the {_AXIS_WORDS[axis]} axis" if axis else "the axis"
    return {
        "drive": _Spec("choice", "", f"how {word} is actuated", choices=("leadscrew", "free", "prescribed")),
        "lock_threshold": _real(
            force, f"leadscrew of {word} locks when |u| <= this (0: the report's sgn|u| test)", **_NONNEG
        ),
        "motion": _Spec("motion", pos, f"prescribed motion of {word} (drive = 'prescribed'; absent: hold the initial value)"),
    }



@dataclass(frozen=True)
class AxisDrive:
    """How one joint is actuated (TOML table ``[axes.<axis>]``, or a bare drive string).

    Parameters
    ----------
    drive : {"leadscrew", "free", "prescribed"}
        ``"leadscrew"``: driven by the servo through a self-locking leadscrew;
        ``"free"``: driven by the servo with no locking; ``"prescribed"``:
        follows ``motion`` exactly.
    lock_threshold : float
        Leadscrew only: the axis is locked when ``|u| <= lock_threshold``,
        N (r axis) or N·m (θ, φ); >= 0. The default 0 reproduces the report's
        test on sgn|u|.
    motion : MotionProfile or mapping or None
        Prescribed motion, m or rad against s (used only when
        ``drive = "prescribed"``). ``None`` holds the axis at its initial
        value (see :meth:`RunConfig.motion_for`).
    """

    drive: str = "leadscrew"
    lock_threshold: float = 0.0
    motion: MotionProfile | None = None

    def __post_init__(self) -> None:
        _normalise_fields(self, _axis_specs(None), "axis")


@dataclass(frozen=True)
class AxesSettings:
    """Drives of the three joints (TOML table ``[axes]``).

    Parameters
    ----------
    r : AxisDrive
        Radial (telescoping, prismatic) joint, positions in m. Default leadscrew.
    theta : AxisDrive
        Elevation θ (revolute), positions in rad. Default leadscrew.
    phi : AxisDrive
        Azimuth φ (revolute), positions in rad. Default free.
    """

    r: AxisDrive = field(default_factory=lambda: AxisDrive("leadscrew"))
    theta: AxisDrive = field(default_factory=lambda: AxisDrive("leadscrew"))
    phi: AxisDrive = field(default_factory=lambda: AxisDrive("free"))

    def __post_init__(self) -> None:
        for axis in AXES:
            value = getattr(self, axis)
            if isinstance(value, str):
                value = AxisDrive(drive=_coerce(f"axes.{axis}.drive", _axis_specs(axis)["drive"], value))
                object.__setattr__(self, axis, value)
            elif not isinstance(value, AxisDrive):
                raise ParameterError(
                    f"axes.{axis} = {format_value(value)} is invalid: must be an AxisDrive or a drive name"
                )

    def __getitem__(self, axis: str) -> AxisDrive:
        """Drive of ``axis`` (``"r"``, ``"theta"`` or ``"phi"``)."""
        if axis not in AXES:
            raise KeyError(axis)
        return getattr(self, axis)

