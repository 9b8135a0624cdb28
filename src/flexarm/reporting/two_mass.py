"""The reproduce report's section on the two-mass model (the report's Figures 19–21)."""

from __future__ import annotations

import numpy as np

from ..design.two_mass_servo import two_mass_servo
from ..labels import frequency_text
from ..models.two_mass import TwoMassSystem
from ..presentation.section import Section

__all__ = ["two_mass_section"]


def two_mass_section(config=None, out_dir=".", result=None, figure_paths=None) -> "Section":
    """Report section: the two-mass model (Figure 19), its chosen numbers, and Figures 20–21 from a run.

    Parameters
    ----------
    config : RunConfig, optional
        Default: the bundled scenario "two-mass".
    out_dir : path-like
        Where the run's figures (``fig20_x1.png``, ``fig21_x2.png``) are written.
    result, figure_paths : SimulationResult, list of Path, optional
        A run of ``config`` already made, and its figure files (e.g. ``flexarm reproduce``'s): used instead of
        running and plotting again.
    """
    from pathlib import Path

    from ..presentation.figures import coordinate_figures
    from ..presentation.section import Figure, Table
    from ..runner import run

    if config is None:
        from ..scenarios import load_scenario

        config = load_scenario("two-mass")
    plant = TwoMassSystem.from_config(config)
    servo = two_mass_servo(config)
    p = config.two_mass
    if result is None:
        result = run(config)
        figure_paths = coordinate_figures(result, Path(out_dir), config.report.figures,
                                          config.report.caption or config.name)
    paths = [Path(p) for p in figure_paths or [] if Path(p).name.startswith("fig")]
    eig = np.linalg.eigvals(plant.state_matrix(servo))
    slowest = float(-np.max(eig.real))
    x2 = np.abs(result["x2"])
    t = result.t
    late = t >= t[-1] - 1.0
    sec = Section(title="Two-mass model of the rigid-body motion with one flexible mode (Figures 19–21)")
    sec.paragraphs.append(
        "The report's model ẍ1 + ω_n1²(x1 − x2) = F1/m1, ẍ2 + ω_n2²(x2 − x1) = 0: x1 is the rigid-body "
        "coordinate driven by the servo, x2 the flexible one (F2 = 0). The report gives no numbers; flexarm "
        f"chooses m1 = {p.m_rigid:g} kg, m2 = {p.m_flexible:g} kg, k = {p.stiffness:g} N/m "
        f"(ω_n1 = {frequency_text(plant.omega_n1)}, ω_n2 = {frequency_text(plant.omega_n2)}, free vibration "
        f"Ω = {frequency_text(plant.natural_frequency)}), damping {p.damping:g} N·s/m, and the φ servo's design "
        f"ω = {frequency_text(p.omega)}, ζ = {p.zeta:g} on the rigid-body mass m1 + m2 with the breakaway integral gain "
        f"K^I = {servo.ki[0]:.4g} N/(m·s)."
    )
    sec.paragraphs.append(
        f"Starting from x2 = {p.x2:g} m, x1 = 0, the spring pulls x1 away; the servo's damping on x1 drains the "
        f"vibration energy, although x2 has no damping of its own, and brings x1 back to {p.reference_x1:g} m. "
        f"All closed-loop eigenvalues have negative real parts; the slowest decays at {slowest:.3g} 1/s. "
        f"|x2| falls from {x2[0]:.3g} m to at most {x2[late].max():.3g} m in the last second of the run."
    )
    rows = [[f"{e.real:.4g}", f"{abs(e.imag):.4g}"] for e in sorted(eig, key=lambda e: (e.real, -e.imag))
            if e.imag >= 0]
    sec.tables.append(Table(caption="Closed-loop eigenvalues (x1, x2, ẋ1, ẋ2, integrator), one of each pair",
                            header=["real part [1/s]", "imaginary part [rad/s]"], rows=rows))
    captions = {"x1": "Rigid body displacement x1(t)", "x2": "Flexible motion x2(t)"}
    for path in paths:
        name = path.stem.split("_", 1)[1]
        sec.figures.append(Figure(path=path, number=str(config.report.figures.get(name, "")),
                                  caption=captions.get(name, name)))
    return sec
