"""``flexarm shaper``: the input shaper of a scenario — its impulses per axis and the modes they target.

    flexarm shaper fast --set shaper.type=zvd              # auto: the modes each axis excites at the goal
    flexarm shaper fast --type ei --json
    flexarm shaper base --set shaper.type=zv --set shaper.frequencies=[6.0] --set shaper.frequency_unit=Hz
    flexarm shaper fast --type zvd --out results/shaper    # + sensitivity.png (residual vibration vs ω error)

The modes come from flexarm's exact closed-loop linearization at the goal (design arm, the scenario's
controller; see flexarm.design.shaping).  Frequencies in rad/s with Hz beside them.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from . import add_overrides

NAME = "shaper"
HELP = "the input shaper of a scenario: impulses per axis and the modes they target (+ sensitivity figure)"
#: The record of the files the command writes into --out as one set (:func:`flexarm.fileio.written_together`).
RECORD = ".flexarm-shaper.json"


def add_arguments(parser) -> None:
    parser.add_argument("scenario", help="bundled scenario name or a TOML file")
    parser.add_argument("--type", choices=("zv", "zvd", "zvdd", "ei"), default=None,
                        help="shaper type (default: the scenario's shaper.type, or zvd if it has none)")
    add_overrides(parser)
    parser.add_argument("--out", type=Path, default=None, help="folder for sensitivity.png (and shaper.json)")
    parser.add_argument("--json", action="store_true", help="print the design as JSON")


def shaper_design(config) -> dict:
    """The design of ``config.shaper`` as a JSON-ready dict (impulses per axis, modes per axis)."""
    from ..design.shaping import AXES, axis_shapers

    shapers, modes = axis_shapers(config)
    s = config.shaper
    out = {"scenario": config.name, "controller": config.controller.type, "type": s.type,
           "frequencies": "auto" if s.frequencies is None else {"values": list(s.frequencies),
                                                                  "unit": s.frequency_unit},
           "axes": {}}
    for k, axis in enumerate(AXES):
        entry = {"impulses": [{"t_s": float(t), "amplitude": float(a)} for t, a in zip(shapers[k].times,
                                                                                  shapers[k].amplitudes)],
                 "duration_s": shapers[k].duration,
                 "targeted": [{"omega_rad_s": m["omega"], "hz": m["omega"] / (2 * 3.141592653589793),
                               "zeta": max(m["zeta"], 0.0)} for m in shapers[k].modes]}
        if modes is not None:
            entry["excited_modes"] = [{"omega_rad_s": m["omega"], "hz": m["hz"], "zeta": m["zeta"] + 0.0 if abs(m["zeta"]) > 1e-12 else 0.0,
                                       "residual_tip_amplitude_m_per_unit_step": m["amplitude"],
                                       "share": m["share"], "dominant_state": m["dominant_state"],
                                       "shaped": m["shaped"], "not_shaped_because": m["not_shaped_because"]}
                                      for m in modes[k]]
        if len(entry["impulses"]) == 1:
            entry["not_shaped_because"] = _axis_reason(axis, entry.get("excited_modes"), s)
        out["axes"][axis] = entry
    return out


def _axis_reason(axis: str, excited, shaper) -> str:
    """Why ``axis`` gets no shaper: the reason of its strongest excited mode (given frequencies: shaper.axes)."""
    from ..design.shaping import NOT_EXCITED

    chosen = shaper.axis_list()
    if excited is None or (chosen is not None and axis not in chosen):
        return f"{axis} is not in shaper.axes = {shaper.axes!r}"
    if not excited:
        return "it excites no flexible mode"
    top = excited[0]  # the largest residual vibration first
    if top["not_shaped_because"] == NOT_EXCITED:
        return NOT_EXCITED
    return (f"its strongest mode, {top['omega_rad_s']:#.4g} rad/s ({top['hz']:#.4g} Hz): "
            f"{top['not_shaped_because']}")


def _text(design: dict) -> str:
    freq = design["frequencies"]
    given = "auto" if freq == "auto" else ", ".join(f"{v:g}" for v in freq["values"]) + f" {freq['unit']}"
    lines = [f"shaper {design['type'].upper()} for '{design['scenario']}' (controller {design['controller']}; "
             f"frequencies {given})"]
    if any(entry.get("excited_modes") for entry in design["axes"].values()):
        lines.append("  excites: a closed-loop flexible mode (ω, ζ), the state it moves most, the residual tip "
                     "vibration after a unit step of the axis's reference (mm per m of r, per rad of θ or φ) and "
                     "its share of the axis's largest")
    for axis, entry in design["axes"].items():
        if len(entry["impulses"]) == 1:
            lines.append(f"  {axis}: not shaped ({entry['not_shaped_because']})")
        else:
            imp = ", ".join(f"{i['amplitude']:.4f} @ {1e3 * i['t_s']:.2f} ms" for i in entry["impulses"])
            lines.append(f"  {axis}: {len(entry['impulses'])} impulses ({imp}); adds {1e3 * entry['duration_s']:.1f} ms")
            for m in entry["targeted"]:
                lines.append(f"      targets {m['omega_rad_s']:#.4g} rad/s ({m['hz']:#.4g} Hz), zeta {m['zeta']:.3g}")
        # the residual tip vibration per unit step of this axis's reference: per m of r, per rad of θ and φ
        step_unit = "m" if axis == "r" else "rad"
        for m in entry.get("excited_modes", [])[:4]:
            lines.append(f"      excites {m['omega_rad_s']:#9.4g} rad/s ({m['hz']:#7.4g} Hz) zeta {m['zeta']:6.3f} "
                         f"{m['dominant_state']:8s} {1e3 * m['residual_tip_amplitude_m_per_unit_step']:9.4g} "
                         f"mm/{step_unit:3s} "
                         f"share {m['share']:.3f}{'  <- shaped' if m['shaped'] else ''}")
    return "\n".join(lines)


def execute(args) -> int:
    from ..scenarios import load_scenario
    from . import output_folder

    if args.out is not None:
        from ..fileio import check_set_files

        output_folder(args.out, marks=("shaper.json", "sensitivity.png", RECORD), writer="flexarm shaper")
        check_set_files(args.out, RECORD, ("sensitivity.png", "shaper.json"), what="--out")  # a file of the user's: said first
    config = load_scenario(args.scenario, args.overrides)
    from ..errors import ParameterError
    from ..plants import plant_class

    if not plant_class(config).follows_reference:  # (two-mass printed the arm's axes and modes, which it has not)
        raise ParameterError(f"plant = {config.plant!r} takes no input shaper: its servo follows its own step, not "
                             "[reference] and [shaper]; flexarm shaper designs the arm's (plant = 'arm', e.g. "
                             "scenario base)")
    if args.type is not None or config.shaper.type == "none":
        config = load_scenario(args.scenario, list(args.overrides) + [f"shaper.type={args.type or 'zvd'}"])
    design = shaper_design(config)
    if args.out is not None:
        from ..fileio import atomic_write_text, written_together
        from ..reporting.shaping_figures import sensitivity_figure

        args.out.mkdir(parents=True, exist_ok=True)
        # the figure and shaper.json land as one set (a Ctrl-C or a failure: the earlier set; its sensitivity.png goes,
        # as recorded, when no mode is targeted now)
        with written_together(args.out, record=RECORD):
            targeted = [m for e in design["axes"].values() for m in e["targeted"]]
            if targeted:
                m = targeted[0]
                path = sensitivity_figure(args.out / "sensitivity.png", m["omega_rad_s"], max(m["zeta"], 0.0),
                                          chosen=design["type"], v_tol=config.shaper.ei_vtol)
                design["figure"] = str(path)
            atomic_write_text(args.out / "shaper.json", json.dumps(design, indent=2) + "\n")
    if args.json:
        print(json.dumps(design, indent=2))
    else:
        print(_text(design))
        if "figure" in design:
            print(f"sensitivity curve: {design['figure']}", file=sys.stderr)
    return 0
