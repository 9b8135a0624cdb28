"""Re-run the symbolic derivation and regenerate the shipped equations of motion.

    python -m flexarm.derivation            # regenerate every shipped module (case 2: eom_n{0..4}.py; case 1:
                                            # eom_c1_n{n1}_{n2}.py) in flexarm/generated/
    python -m flexarm.derivation --n 6      # one case-2 mode count (not shipped: into the cache, where runs load it)
    python -m flexarm.derivation --case 1   # only case 1 (--case 2: only case 2)
    python -m flexarm.derivation --check    # exit 1 if a shipped file differs from a fresh derivation

Each mode count writes (or checks) both the equations (eom_*) and their exact Jacobians (lin_*).  The shipped
modules are regenerated in a source checkout only (src/flexarm/generated beside pyproject.toml, which an editable
install points to): in an installed package that would change the installation, and is refused.  A mode count
that is not shipped goes into the cache ($FLEXARM_CACHE/v<version>/), where a run looks for it.
"""

import argparse
import sys
import time
from pathlib import Path

from ..errors import ParameterError
from ..fileio import atomic_write_text, writable_folder
from ..provenance import version_folder
from .codegen import GENERATED_DIR, SHIPPED_MODE_COUNTS, generate_source, module_path
from .linear_codegen import generate_linear_source, linear_module_path
from .model import derive


def output_folder(n: int) -> Path:
    """Where the derivation of ``n`` case-2 modes writes: the package's generated code for a shipped count, the
    cache's version folder otherwise (:func:`flexarm.generated.load_generated_module` loads it from there)."""
    return GENERATED_DIR if n in SHIPPED_MODE_COUNTS else version_folder()


def source_checkout(folder: Path = GENERATED_DIR) -> bool:
    """Whether the package's generated folder ``folder`` lies in a source checkout (``src/flexarm/generated``
    beside ``pyproject.toml``; an editable install imports from it), not in an installed package."""
    folder = Path(folder).resolve()
    return folder.parents[1].name == "src" and (folder.parents[2] / "pyproject.toml").is_file()


def check_destinations(cases, counts) -> None:
    """Refuse, before any derivation, to write where the outputs of ``cases`` and ``counts`` cannot or must not
    go: the shipped code of an installed package, or a folder that cannot be written.

    Raises
    ------
    flexarm.errors.ParameterError
        One line naming the folder and what to do instead.
    """
    folders = {output_folder(n) for n in counts} if 2 in cases else set()
    if 1 in cases:
        folders.add(GENERATED_DIR)
    for folder in sorted(folders):
        if folder == GENERATED_DIR and not source_checkout(folder):
            raise ParameterError(
                f"the shipped equations (n = {', '.join(map(str, SHIPPED_MODE_COUNTS))}, case 1) are part of the "
                f"installed package ({folder}), not of a source checkout: regenerating them would change the "
                "installation; compare them with --check, or regenerate them in a checkout of flexarm (mode counts "
                "that are not shipped are derived into the cache: --n 5)")
        if not writable_folder(folder):
            where = ("set FLEXARM_CACHE to a folder you can write" if folder != GENERATED_DIR
                     else "regenerate them in a checkout you can write")
            raise ParameterError(f"the derived equations would be written to {folder}, which cannot be written: {where}")


def _jobs(cases, counts):
    """(label, derive(), [(path, make(model))]) for every module to write or check."""
    if 2 in cases:
        for n in counts:
            folder = output_folder(n)
            yield (f"n={n}", lambda n=n: derive(n),
                   [(module_path(n, folder), lambda m, n=n: generate_source(n, m)),
                    (linear_module_path(n, folder), lambda m, n=n: generate_linear_source(n, m))])
    if 1 in cases:
        from ..models.case1 import codegen as c1
        from ..models.case1.derivation import derive as derive_case1

        for n1, n2 in c1.SHIPPED_MODE_COUNTS:
            yield (f"case 1, n1={n1}, n2={n2}", lambda n1=n1, n2=n2: derive_case1(n1, n2),
                   [(c1.module_path("eom", n1, n2), lambda m, n1=n1, n2=n2: c1.generate_source(n1, n2, m)),
                    (c1.module_path("lin", n1, n2), lambda m, n1=n1, n2=n2: c1.generate_linear_source(n1, n2, m))])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m flexarm.derivation", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, action="append", help="case-2 mode count (repeatable); default: the shipped "
                    "ones (with --n, only case 2)")
    ap.add_argument("--case", type=int, choices=(1, 2), action="append",
                    help="model (repeatable): 2 = the report's case 2, 1 = both beams flexible; default both")
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    args = ap.parse_args(argv)
    cases = set(args.case or ((2,) if args.n else (1, 2)))
    counts = args.n or list(SHIPPED_MODE_COUNTS)
    if not args.check:
        check_destinations(cases, counts)
    status = 0
    for label, make_model, outputs in _jobs(cases, counts):
        t0 = time.perf_counter()
        model = make_model()
        for path, make in outputs:
            fresh = make(model)
            if args.check:
                same = path.exists() and path.read_text(encoding="utf-8") == fresh
                print(f"{label}: {'identical' if same else 'DIFFERS'} ({time.perf_counter() - t0:.1f} s) {path}")
                status |= 0 if same else 1
            else:
                atomic_write_text(path, fresh)
                print(f"{label}: wrote {path} ({time.perf_counter() - t0:.1f} s)")
    return status


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ParameterError as exc:
        print(f"python -m flexarm.derivation: error: {exc}", file=sys.stderr)
        sys.exit(2)
