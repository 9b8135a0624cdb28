"""``flexarm config``: the resolved configuration of a scenario: JSON, or a complete TOML file to run.

    flexarm config base --set servo.ki_rule=breakaway          # JSON: the configuration and what it resolves to
    flexarm config base --set arm.EI=17.04 --toml > soft.toml   # a commented TOML file; flexarm run soft.toml

The TOML holds every parameter with its unit, range and meaning; `flexarm run FILE` reads it back and
makes the same run.  Values the run computes from the parameters (the servo gains of eq. 46, breakaway
integral gains, beam mass, output samples, which path runs) are shown too: under "resolved" in the JSON,
as comments in the TOML.
"""

from __future__ import annotations

import json
import math

from . import add_overrides

NAME = "config"
HELP = "print the resolved configuration of a scenario (JSON, or --toml: a file that flexarm run reads)"


def add_arguments(parser) -> None:
    parser.add_argument("scenario", help="bundled scenario name (see `flexarm list`) or a TOML file")
    add_overrides(parser)
    parser.add_argument("--toml", action="store_true",
                        help="print a complete, commented TOML file that `flexarm run FILE` accepts")


#: The SI units of the servo's resolved gains (eq. 46) on a linear axis (r, the two-mass x1) and on a rotary one
#: (θ, φ): u = −kp·x − kd·ẋ + ki·z, u a force (N) or a torque (N·m).
_GAIN_UNITS = {"linear": {"nominal_inertia": "kg", "kp": "N/m", "kd": "N·s/m", "ki": "N/(m·s)"},
               "rotary": {"nominal_inertia": "kg·m²", "kp": "N·m/rad", "kd": "N·m·s/rad", "ki": "N·m/(rad·s)"}}


def resolved(config) -> dict:
    """What the run computes from ``config`` before it starts: servo gains, masses, samples, equations, path."""
    from ..generated import equations_available
    from ..parameters.model import SHIPPED_MODES
    from ..runner import build_controller, build_plant

    plant = build_plant(config)
    controller = build_controller(config, plant)
    servo = controller.describe()
    s = config.solver
    out = {"output_samples": int(s.t_end / s.output_step + 1e-9) + 1}
    if all(k in servo for k in ("axes", "nominal_inertia", "kp", "kd", "ki")):  # the report's servo
        out["servo_gains"] = {a: {"nominal_inertia": servo["nominal_inertia"][k], "kp": servo["kp"][k],
                                  "kd": servo["kd"][k], "ki": servo["ki"][k]} for k, a in enumerate(servo["axes"])}
        out["integral_gains_from"] = config.plant_settings.integral_gain_rule(config)
        out["servo_gain_units"] = {a: _GAIN_UNITS["rotary" if a in ("theta", "phi") else "linear"]
                                   for a in servo["axes"]}
    else:  # another controller: what it says about itself
        out["controller"] = servo
    if config.plant_settings.reads_arm:
        n = config.modes.n
        out["arm"] = {"m2": config.arm.m2, "rho": config.arm.rho, "mass_per_length": config.arm.mass_per_length,
                      "pivot_inertia_at_linearization_r": config.arm.pivot_inertia(config.servo.linearization_r)}
        out["arm_units"] = {"m2": "kg", "rho": "kg/m³", "mass_per_length": "kg/m",
                            "pivot_inertia_at_linearization_r": "kg·m²"}
        out["equations"] = ("shipped" if n in SHIPPED_MODES else
                            "derived (cached)" if equations_available(n) else "derived on first use (tens of seconds)")
        out["path"] = _path(config, plant, controller)
    return out


def _path(config, plant, controller) -> str:
    """The path a run of ``config`` takes and why (:func:`flexarm.compiled.support.run_path` decides)."""
    from ..compiled.support import run_path

    backend, reason = run_path(config.solver.backend, config.solver.method, plant, controller)
    if backend == "reference":
        return f"reference ({reason or 'solver.backend = ' + repr(config.solver.backend)})"
    auto = config.solver.method == "auto"  # (the rule of flexarm.compiled.method_choice chooses on the kernel only)
    if backend == "compiled-rhs":
        return f"compiled right-hand side, SciPy {'DOP853' if auto else config.solver.method}"
    return "compiled (solver.method = 'auto': Radau or DOP853, chosen when the run starts)" if auto else "compiled"


def _notes(config, res) -> dict:
    """Comments for the TOML lines whose value the run replaces or derives."""
    notes = {}
    units = {"r": "N/(m·s)", "theta": "N·m/(rad·s)", "phi": "N·m/(rad·s)"}
    settings = config.plant_settings
    if settings.reads_arm and "servo_gains" in res:
        for a, g in res["servo_gains"].items():
            if settings.integral_gain_rule(config) == "breakaway":
                notes[f"servo.ki_{a}"] = f"; NOT USED: ki_rule = 'breakaway' gives {g['ki']:.6g} {units[a]}"
        notes["servo.linearization_r"] = ("; the servo's kp, kd (eq. 46): " + ", ".join(
            f"{a} {g['kp']:.4g}, {g['kd']:.4g}" for a, g in res["servo_gains"].items()))
        notes["modes.n"] = f"; equations {res['equations']}, {res['path']} path"
    elif settings.reads_arm:
        notes["modes.n"] = f"; equations {res['equations']}, {res['path']} path"
    elif settings.integral_gain_rule(config) == "breakaway" and "servo_gains" in res:
        notes["two_mass.ki"] = f"; NOT USED: gain_rule = 'breakaway' gives {res['servo_gains']['x1']['ki']:.6g}"
    notes["solver.output_step"] = f"; {res['output_samples']} samples"
    return notes


def readable(value):
    """``value`` (JSON-ready) with every float at 15 significant digits: a value the run computes (rho·A2·L2,
    the servo's kp) shows as 0.936622, not as its rounding artefact 0.9366220000000001; a value a user typed
    (at most 15 digits) is unchanged."""
    if isinstance(value, float):
        return float(f"{value:.15g}") if math.isfinite(value) else value
    if isinstance(value, dict):
        return {k: readable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [readable(v) for v in value]
    return value


def execute(args) -> int:
    from ..parameters.toml_file import config_toml
    from ..json_values import jsonable
    from . import load_variant

    variant = load_variant(args)
    config = variant.config
    res = resolved(config)
    if args.toml:
        header = f"{config.name}: from scenario {variant.scenario!r}" + (
            f" with --set {' --set '.join(variant.overrides)}" if variant.overrides else "")
        print(config_toml(config, notes=_notes(config, res), header=header), end="")
        return 0
    print(json.dumps(readable({"config": config.to_dict(), "resolved": jsonable(res)}), indent=2, ensure_ascii=False))
    return 0
