"""``flexarm validate``: check the model against independent references (FEM, exact, published table).

Prints every check with its measured value, its tolerance and PASS or FAIL, writes the figures and
validation.json (the numbers and the checks) into --out (default results/validation); with --json prints
the numbers.  --quick keeps the base-run mode study short (n = 1..3, 2 s).  Exit status 3 when a check
fails (the outputs are written).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

NAME = "validate"
HELP = "check the model against a FEM, the exact frequency equation and a published rotating-beam table"


def add_arguments(parser) -> None:
    parser.add_argument("--out", type=Path, default=Path("results") / "validation",
                        help="output folder (default results/validation)")
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON")
    parser.add_argument("--quick", action="store_true",
                        help="short base-run study: n = 1..3 over 2 s (default n = 1..6 over 10 s, many minutes)")
    parser.add_argument("--max-n", type=int, default=None,
                        help="largest mode count of the base-run study (default 6, or 3 with --quick)")


def execute(args) -> int:
    from ..errors import ParameterError
    from ..fileio import check_set_files
    from ..validation.report import OUTPUT_FILES, OUTPUT_RECORD, checks, checks_text, compute, numbers, write_outputs

    from ..parameters.model import MAX_MODES
    from . import output_folder

    if args.max_n is not None and not 1 <= args.max_n <= MAX_MODES:
        raise ParameterError(f"--max-n {args.max_n} is out of range: must be an integer >= 1 and <= {MAX_MODES}")
    output_folder(args.out, marks=("validation.json", "fem_convergence.png", OUTPUT_RECORD), writer="flexarm validate")
    check_set_files(args.out, OUTPUT_RECORD, OUTPUT_FILES, what="--out")  # a file of the user's of an output's name: said first
    results = compute(quick=args.quick, max_n=args.max_n, log=lambda s: print(f"flexarm: {s}", file=sys.stderr))
    paths, path = write_outputs(results, args.out)
    verdicts = checks(results)
    if args.json:
        print(json.dumps(numbers(results), indent=2))
    else:
        print(_summary(results))
        print("checks (docs/validation.md, Summary of checks):")
        print(checks_text(verdicts))
        for p in list(paths.values()) + [path]:
            print(f"  wrote {p}")
    failed = [c for c in verdicts if not c["passed"]]
    if failed:
        print(f"flexarm: {len(failed)} validation check(s) failed: " + "; ".join(c["check"] for c in failed),
              file=sys.stderr)
        return 3
    return 0


def _summary(results) -> str:
    freq = results["frequencies"]["lengths"]
    lines = ["assumed modes vs exact (first frequency, relative error):"]
    for r, d in freq.items():
        errs = ", ".join(f"n={n}: {e[0]:.1e}" for n, e in d["assumed_modes_error"].items())
        lines.append(f"  r = {float(r):g} m: {errs}")
    cmp_ = results["rotating"]["comparison"]
    top = max(cmp_["flexarm"])
    lines.append(f"rotating cantilever, first flapwise λ1 vs published (flexarm n = {top}, FEM):")
    for s, p, fe, e in zip(cmp_["speed"], cmp_["published"], cmp_["fem_error"], cmp_["flexarm_error"][top]):
        lines.append(f"  Ω̄ = {s:g}: published {p:.4f}, FEM {fe:+.1e}, flexarm {e:+.1e}")
    conv = results["base_run"]
    lines.append(f"base run ({conv['t_end']:g} s), largest change of the tip deflection V when a mode is added:")
    for n, d in zip(conv["n"][1:], conv["successive"]["tip_V"][1:]):
        lines.append(f"  n = {n}: {d:.3g} m")
    return "\n".join(lines)
