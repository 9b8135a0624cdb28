"""``flexarm derive``: re-run the SymPy derivation and regenerate (or check) the shipped code.

The shipped mode counts (and case 1) are regenerated in a source checkout only; in an installed package they are
refused (--check compares them).  A mode count that is not shipped (--n 5 to 8) is derived into the cache
($FLEXARM_CACHE/v<version>/), where runs look for it: a run of that n then starts without deriving.
"""

from __future__ import annotations

NAME = "derive"
HELP = "re-run the SymPy derivation and regenerate the shipped code"


def add_arguments(parser) -> None:
    parser.add_argument("--n", type=int, action="append", help="mode count (repeatable)")
    parser.add_argument("--check", action="store_true", help="only compare with the shipped files")


def execute(args) -> int:
    import sys

    from ..derivation.__main__ import check_destinations, main as derive_main
    from ..derivation.codegen import SHIPPED_MODE_COUNTS
    from ..errors import ParameterError, check_real
    from ..parameters.model import MAX_MODES
    from ..progress import derivation_estimate_s, duration_text

    counts: list[int] = []
    for n in args.n or []:
        # (the derivation itself takes any n >= 0: one beyond MAX_MODES ran for minutes into a file no run reads)
        check_real("--n", n, lo=0, hi=MAX_MODES, integer=True, what="mode count per transverse direction")
        if args.check and n not in SHIPPED_MODE_COUNTS:
            raise ParameterError(f"--n {n} with --check: no shipped file of n = {n} to compare with (shipped: n = "
                                 f"{', '.join(map(str, SHIPPED_MODE_COUNTS))}; runs derive n = "
                                 f"{max(SHIPPED_MODE_COUNTS) + 1}-{MAX_MODES} on first use, into the cache)")
        if n not in counts:
            counts.append(n)
    if not args.check:  # before the estimate and the minutes of SymPy: where the code would go
        check_destinations({2} if counts else {1, 2}, counts or list(SHIPPED_MODE_COUNTS))
    slow = [n for n in counts if n > max(SHIPPED_MODE_COUNTS)]
    if slow:
        print(f"flexarm: deriving n = {', '.join(map(str, slow))} takes about "
              f"{duration_text(sum(derivation_estimate_s(n, jacobians=True) for n in slow))} or more (the equations, "
              "then their Jacobians)", file=sys.stderr)
    return derive_main((["--check"] if args.check else []) + sum((["--n", str(n)] for n in counts), []))
