"""The constant vector of the case-1 generated code, and the default flexural rigidity of beam 1.

The report gives beam 1's mass (m1 = 0.465 kg) and length (L1 = 0.361 m) but no stiffness.
:func:`tube_flexural_rigidity` makes it a plausible tube: beam 2 is aluminium (ρ = 2707 kg/m³ is the
handbook density of aluminium; E = 70 GPa) and its printed A2 = 1.73e-4 m² and EI = 1121.9 N·m² fix its
section as a tube (I/A = (R_o² + R_i²)/4, A = π(R_o² − R_i²)): outer radius 14.59 mm, wall 2.03 mm.  Beam 1
is the sleeve beam 2 slides in: the same aluminium, its bore equal to beam 2's outer radius (a sliding fit),
its area m1/(ρL1) = 4.76e-4 m²: outer radius 19.09 mm, wall 4.50 mm, I1 = 6.87e-8 m⁴, **EI1 = 4806 N·m²**
(4.28 EI2).  E = 69–71 GPa moves it by ±0.5 %.
"""

from __future__ import annotations

import math

import numpy as np

#: Young's modulus assumed for the report's aluminium tubes (Pa).
ALUMINIUM_E = 70e9


def tube_flexural_rigidity(m1: float = 0.465, L1: float = 0.361, rho: float = 2707.0, A2: float = 0.000173,
                           EI2: float = 1121.9, E: float = ALUMINIUM_E) -> dict:
    """Beam 1 as the aluminium sleeve of beam 2: its section and EI1 (N·m²) from m1 (kg), L1 (m).

    Returns ``{"EI1", "I1", "A1", "outer_radius_1", "wall_1", "outer_radius_2", "inner_radius_2"}`` (SI).
    """
    I2 = EI2 / E
    sum2 = 4.0 * I2 / A2  # R_o² + R_i² of beam 2
    diff2 = A2 / math.pi  # R_o² − R_i²
    ro2 = math.sqrt((sum2 + diff2) / 2)
    ri2 = math.sqrt((sum2 - diff2) / 2)
    A1 = m1 / (rho * L1)
    ri1 = ro2
    ro1 = math.sqrt(ri1**2 + A1 / math.pi)
    I1 = A1 * (ro1**2 + ri1**2) / 4
    return {"EI1": E * I1, "I1": I1, "A1": A1, "outer_radius_1": ro1, "wall_1": ro1 - ri1,
            "outer_radius_2": ro2, "inner_radius_2": ri2}


def constant_vector(eom, physical: dict, modes) -> np.ndarray:
    """The ``p`` vector of a generated module (order ``eom.PARAMETERS``).

    Parameters
    ----------
    eom : module
        Generated equations (case 1 or case 2).
    physical : dict
        Values of the physical parameters by name (m1, mp, L1, L2, mu, EI, g and, for case 1, EI1; SI).
    modes : flexarm.modes.ClampedFreeModes
        The clamped–free shapes of beam 2's protruding part (its integrals, tip and midpoint values).
    """
    values = dict(physical)
    tip = modes.tip_values()
    mid = modes.midpoint_values()
    for i in range(modes.n):
        values[f"Pt{i + 1}"] = tip[i]
        values[f"Pm{i + 1}"] = mid[i]
    for name, (power, factors) in eom.INTEGRALS.items():
        values[name] = modes.integral(power, tuple(tuple(f) for f in factors))
    missing = [name for name in eom.PARAMETERS if name not in values]
    if missing:
        raise ValueError(f"no value for the generated code's constants {', '.join(missing)}")
    return np.array([values[name] for name in eom.PARAMETERS], dtype=float)
