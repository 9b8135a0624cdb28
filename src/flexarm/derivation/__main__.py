"""Re-run the symbolic derivation and regenerate the shipped equations of motion.

    python -m flexarm.derivation            # regenerate eom_n{0..4}.py in flexarm/generated/
    python -m flexarm.derivation --n 6      # one mode count
    python -m flexarm.derivation --check    # exit 1 if a shipped file differs from a fresh derivation
"""

import argparse
import sys
import time

from .codegen import SHIPPED_MODE_COUNTS, generate_source, module_path, write_module


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m flexarm.derivation", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, action="append", help="mode count (repeatable); default: the shipped ones")
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    args = ap.parse_args(argv)
    counts = args.n or list(SHIPPED_MODE_COUNTS)
    status = 0
    for n in counts:
        t0 = time.perf_counter()
        if args.check:
            path = module_path(n)
            fresh = generate_source(n)
            same = path.exists() and path.read_text(encoding="utf-8") == fresh
            print(f"n={n}: {'identical' if same else 'DIFFERS'} ({time.perf_counter() - t0:.1f} s) {path}")
            status |= 0 if same else 1
        else:
            path = write_module(n)
            print(f"n={n}: wrote {path} ({time.perf_counter() - t0:.1f} s)")
    return status


if __name__ == "__main__":
    sys.exit(main())
