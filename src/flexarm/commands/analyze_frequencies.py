"""``flexarm analyze frequencies``: flexible natural frequencies against r with the servo bandwidths."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from . import add_overrides

GROUP = "analyze"
NAME = "frequencies"
HELP = "flexible natural frequencies against r (rad/s and Hz) with the servo frequencies; mode shapes"
MAX_COUNT = 2000
MAX_CURVES = 20


def add_arguments(parser) -> None:
    parser.add_argument("scenario", nargs="?", default="base",
                        help="bundled scenario name or a TOML file (default: base)")
    add_overrides(parser, help="override a parameter, e.g. --set arm.EI=17.04 (repeatable)")
    parser.add_argument("--r-min", type=float, help="smallest protruding length, m (default 0.5, the report's "
                        "range; with end stops that act (the physical preset) the stroke's lower end, axes.r.stroke)")
    parser.add_argument("--r-max", type=float, help="largest protruding length, m (default arm.L2; with end stops "
                        "that act the stroke's upper end, by default L2 − min_overlap)")
    parser.add_argument("--count", type=int, default=31, help="number of r values (default 31)")
    parser.add_argument("--theta", type=float, default=0.0, help="elevation θ of the configuration, rad (default 0)")
    parser.add_argument("--phi", type=float, default=0.0, help="azimuth φ, rad (default 0)")
    parser.add_argument("--theta-dot", type=float, default=0.0, help="steady elevation rate, rad/s (default 0)")
    parser.add_argument("--phi-dot", type=float, default=0.0,
                        help="steady azimuth rate, rad/s (default 0; axial stiffening follows the model options)")
    parser.add_argument("--vary", metavar="PARAMETER", help="one curve per value of this parameter, e.g. arm.mp, arm.EI")
    parser.add_argument("--values", help="comma-separated values for --vary, e.g. 0,0.5,1")
    parser.add_argument("--out", type=Path, help="output folder (default results/analysis/<scenario>)")
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON")


def execute(args) -> int:
    import numpy as np

    from ..errors import ParameterError
    from ..labels import frequency_text, turns_warning
    from ..plants import require_arm
    from ..reporting.analysis_figures import frequency_r_range, frequency_study, reference_stroke_note, stroke_note
    from . import ANALYSIS_MARKS, load_variant, numeric_parameter, number_list, output_folder, refuse_fixed_and_varied

    config = load_variant(args).config
    require_arm(config, "flexarm analyze frequencies (the beam's modes against r)")
    default_min, default_max = frequency_r_range(config)
    r_min = args.r_min if args.r_min is not None else default_min
    r_max = args.r_max if args.r_max is not None else default_max
    if not (0 < r_min < r_max <= config.arm.L2) or not 2 <= args.count <= MAX_COUNT:
        raise ParameterError(f"--r-min {r_min!r}, --r-max {r_max!r}, --count {args.count!r}: "
                             f"need 0 < r-min < r-max <= arm.L2 = {config.arm.L2:g} m and 2 <= count <= {MAX_COUNT}")
    for option, value in (("--theta", args.theta), ("--phi", args.phi), ("--theta-dot", args.theta_dot),
                          ("--phi-dot", args.phi_dot)):
        if not abs(value) < float("inf"):
            raise ParameterError(f"{option} {value!r} is invalid: must be a finite number")
    for option, value in (("--theta", args.theta), ("--phi", args.phi)):
        if warning := turns_warning(option, value):  # (--theta 90, degrees typed: a valid pose, silently drawn)
            print(warning, file=sys.stderr)
    values = None
    if args.vary:
        args.vary = numeric_parameter(args.vary, "--vary", extra=("servo_scale",))
        if not args.values:
            raise ParameterError("--vary needs --values (comma-separated numbers)")
        values = number_list(args.values, "--values", most=MAX_CURVES)
        refuse_fixed_and_varied(args.overrides, {args.vary: "--vary"})
    elif args.values:
        raise ParameterError("--values needs --vary (the parameter the values are of)")
    from ..fileio import check_set_files
    from ..reporting.analysis_figures import FREQUENCIES_RECORD, STABILITY_RECORD, frequency_study_files

    out = output_folder(args.out or Path("results") / "analysis" / config.name,
                        marks=(*ANALYSIS_MARKS, FREQUENCIES_RECORD, STABILITY_RECORD), writer="flexarm analyze")

    check_set_files(out, FREQUENCIES_RECORD, frequency_study_files(config), what="--out")  # a file of the user's of that name
    try:
        data = frequency_study(config, out, np.linspace(r_min, r_max, args.count), (args.theta, args.phi),
                               (0.0, args.theta_dot, args.phi_dot), args.vary, values)
    except OverflowError:  # (the centrifugal terms square the rates: --phi-dot 1e300 was a traceback)
        if args.theta_dot or args.phi_dot:
            raise ParameterError(f"--theta-dot {args.theta_dot!r}, --phi-dot {args.phi_dot!r}: the steady state's "
                                 "loads (the rates squared) overflow a double; give rates of a physical arm, rad/s") \
                from None
        # (at rest the rates are not to blame: arm.EI = 1e-300 was told to give other rates)
        raise ParameterError(f"the steady state of '{config.name}' at rest overflows a double: its parameters are "
                             "out of any physical range (flexarm config shows them)") from None
    if note := stroke_note(config, lower=args.r_min is None, upper=args.r_max is None):
        print(f"flexarm: note: {note}", file=sys.stderr)
    if note := reference_stroke_note(config):
        print(f"flexarm: note: {note}", file=sys.stderr)
    if args.json:
        print(json.dumps(data, indent=1))
    else:
        print(f"flexarm: {config.name}: servo ω " + ", ".join(f"{k} {frequency_text(v)}"
                                                            for k, v in data["servo_omega_rad_s"].items()))
        _print_modes(data["modes"], "  ")
        if args.vary:  # (the varied curves were only in the figure: the scenario's own modes alone were printed)
            from ..reporting.analysis_figures import analysis_parameter_text, varied_modes

            for case in varied_modes(config, args.vary, values, (args.theta, args.phi),
                                     (0.0, args.theta_dot, args.phi_dot)):
                servo = case["servo_omega_rad_s"]
                print(f"  {analysis_parameter_text(args.vary, case['value'])}:"
                      + ("" if servo == data["servo_omega_rad_s"] else
                         " servo ω " + ", ".join(f"{k} {frequency_text(v)}" for k, v in servo.items())))
                _print_modes(case["modes"], "    ")
        for p in data["figures"]:
            print(f"  wrote {p}", file=sys.stderr)
    return 0


def _print_modes(modes: list[dict], indent: str) -> None:
    """One line per configuration: its r, θ, φ̇ and flexible frequencies (rad/s with Hz beside)."""
    from ..labels import frequency_text

    for m in modes:
        c = m["configuration"]
        print(f"{indent}r = {c['r']:g} m, θ = {c['theta']:g} rad, φ̇ = {c['phi_dot']:g} rad/s: ω = "
              + ", ".join(f"{d} {frequency_text(w)}" for w, d in zip(m["frequencies_rad_s"], m["directions"])))
