"""``flexarm modes``: clamped-free mode constants and the modal integrals of the equations."""

from __future__ import annotations

import json
import sys

NAME = "modes"
HELP = "print clamped-free mode constants and modal integrals"


def add_arguments(parser) -> None:
    parser.add_argument("--n", type=int, default=2, help="number of modes (default 2)")
    parser.add_argument("--quadrature-points", type=int, default=40, help="Gauss points (default 40, as the report)")
    parser.add_argument("--json", action="store_true", help="machine-readable output")


def execute(args) -> int:
    from ..errors import check_real
    from ..generated import equation_integrals, equations_available
    from ..modes import ClampedFreeModes, format_summary
    from ..parameters.model import MAX_MODES, MAX_QUADRATURE_POINTS

    # the bounds of modes.n and modes.quadrature_points (--n 100000 computed O(n²) integrals for hours)
    check_real("--n", args.n, lo=0, hi=MAX_MODES, integer=True, what="number of modes, as modes.n")
    check_real("--quadrature-points", args.quadrature_points, lo=2, hi=MAX_QUADRATURE_POINTS, integer=True,
               what="Gauss points, as modes.quadrature_points")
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
