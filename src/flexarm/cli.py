"""The ``flexarm`` command: a thin layer over the API (every command is a few library calls).

    flexarm run base --out results/base          # the report's base run: data + figures
    flexarm run rigid --out results/rigid        # rigid-body model (Appendix III)
    flexarm run my_arm.toml --set g=0 --table    # a user's scenario file, with overrides
    flexarm modes --n 4 --json                   # eigenvalues, mode constants and modal integrals
    flexarm scenarios                            # the bundled scenarios
    flexarm config base --set EI=17.04           # the resolved configuration as JSON
    flexarm derive [--check]                     # re-run the symbolic derivation
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .errors import ParameterError


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="flexarm", description="Simulate the report's flexible robot arm and servo.",
                                 epilog=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="store_true", help="print the version and exit")
    sub = ap.add_subparsers(dest="command")

    run = sub.add_parser("run", help="simulate a scenario and write data and figures")
    run.add_argument("scenario", help="bundled scenario name (see `flexarm scenarios`) or a TOML file")
    run.add_argument("--out", type=Path, help="output folder (default: results/<scenario name>)")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                     help="override a parameter, e.g. --set g=0 --set servo.omega_phi=40 (repeatable)")
    run.add_argument("--table", action="store_true", help="print the report-style table of t and coordinates")
    run.add_argument("--no-figures", action="store_true", help="write data only")

    modes = sub.add_parser("modes", help="print clamped-free mode constants and modal integrals")
    modes.add_argument("--n", type=int, default=2, help="number of modes (default 2)")
    modes.add_argument("--quadrature-points", type=int, default=40, help="Gauss points (default 40, as the report)")
    modes.add_argument("--json", action="store_true", help="machine-readable output")

    sub.add_parser("scenarios", help="list the bundled scenarios")

    cfg = sub.add_parser("config", help="print the resolved configuration of a scenario as JSON")
    cfg.add_argument("scenario")
    cfg.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")

    der = sub.add_parser("derive", help="re-run the SymPy derivation and regenerate the shipped code")
    der.add_argument("--n", type=int, action="append", help="mode count (repeatable)")
    der.add_argument("--check", action="store_true", help="only compare with the shipped files")
    return ap


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if args.version:
        from . import __version__

        print(f"flexarm {__version__}")
        return 0
    try:
        if args.command == "run":
            return _run(args)
        if args.command == "modes":
            return _modes(args)
        if args.command == "scenarios":
            from .scenarios import list_scenarios, load_scenario

            for name in list_scenarios():
                print(f"{name:14s} {load_scenario(name).description}")
            return 0
        if args.command == "config":
            from .scenarios import load_scenario

            print(json.dumps(load_scenario(args.scenario, args.overrides).to_dict(), indent=2))
            return 0
        if args.command == "derive":
            from .derivation.__main__ import main as derive_main

            return derive_main((["--check"] if args.check else []) + sum((["--n", str(n)] for n in args.n or []), []))
    except ParameterError as exc:
        print(f"flexarm: error: {exc}", file=sys.stderr)
        return 2
    _parser().print_help()
    return 1


def _modes(args) -> int:
    from .generated import equation_integrals, equations_available
    from .modes import ClampedFreeModes, format_summary

    try:
        summary = ClampedFreeModes(args.n, args.quadrature_points).summary()
    except ValueError as exc:
        print(f"flexarm: error: {exc}", file=sys.stderr)
        return 2
    # the integrals exactly as the generated equations of motion use them (only when those equations exist:
    # printing constants must not start a symbolic derivation)
    if equations_available(args.n):
        summary["equation_integrals"] = equation_integrals(args.n, args.quadrature_points)
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(format_summary({k: v for k, v in summary.items() if k != "equation_integrals"}))
    if "equation_integrals" not in summary:
        print(f"\n(the equations for n = {args.n} are derived on their first run; their integrals are listed after)")
        return 0
    print(f"\nintegrals in the generated equations of motion (names as in eom_n{args.n}.py):")
    for name, item in summary["equation_integrals"].items():
        print(f"  {name:16s} {item['definition']:28s} {item['value']: .10f}")
    return 0


def _run(args) -> int:
    from .reporting.summary import summary_text, write_run_outputs
    from .runner import run
    from .scenarios import load_scenario

    config = load_scenario(args.scenario, args.overrides)
    out = args.out or Path("results") / config.name
    print(f"flexarm: running '{config.name}' ({config.description}) -> {out}", file=sys.stderr)
    result = run(config)
    paths = write_run_outputs(result, config, out, figures=not args.no_figures)
    if args.table:
        print(result.table())
    print(summary_text(result, paths))
    return 0 if result.ok else 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
