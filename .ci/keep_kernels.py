"""Keep the suite's compiled kernels between CI runs (an addition to .ci/run; the suite must pass and is timed cold too).

    python3 .ci/keep_kernels.py restore KEEP SUITE   # before the docs and the tests
    python3 .ci/keep_kernels.py save KEEP SUITE      # after them (also after a failure)

KEEP is a folder outside the clone; SUITE the suite's kernel folder (``.pytest_cache/d/flexarm/v<version>/compiled``,
the folder tests/conftest.py gives flexarm.provenance.compiled_folder during the suite).  Only the compiled
artefacts are kept (every file of SUITE: the models' ``closed_loop_<eom>_<digest>.*``, the kernel every model shares
``closed_loop_kernel_<digest>.*``, the parts ``...+<part>.*``, the lanes' modules), never the controller designs or
anything else of the cache: every artefact's name carries the digest of what determines its machine code (the
equations, the templates and emitters, numba, llvmlite, NumPy and Python versions and the CPU;
flexarm.compiled.build, flexarm.compiled.modules), so a changed source or machine
asks for a file of another name and builds it; a kept file is never used in place of a fresh build of something
else.  A file is copied only where the target has none of that name, through a temporary name and a rename, the
data before the record that marks an artefact complete (a kernel's ``.json``, numba's ``.nbi`` index), so a
concurrent run or a copy cut short leaves complete artefacts or none.  Lock files and temporary files are skipped.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

#: Files that mark an artefact complete: copied after the artefact's other files.
RECORDS = (".json", ".nbi")


def _files(root: Path) -> list[Path]:
    out = []
    for path in sorted(root.rglob("*")):
        if path.is_symlink() or not path.is_file():
            continue
        name = path.name
        if name.startswith(".") or name.endswith((".tmp", ".lock")):
            continue  # build locks and half-written files of a build in progress
        out.append(path.relative_to(root))
    return sorted(out, key=lambda p: (p.suffix in RECORDS, str(p)))


def copy_missing(source: Path, target: Path) -> int:
    """Copy the artefacts of ``source`` that ``target`` lacks; returns how many files were copied."""
    if not source.is_dir():
        return 0
    copied = 0
    for relative in _files(source):
        dest = target / relative
        if dest.exists():
            continue
        dest.parent.mkdir(parents=True, exist_ok=True)
        tmp = dest.with_name(f".{dest.name}.{os.getpid()}.tmp")
        shutil.copy2(source / relative, tmp)  # the modification time too: numba's index checks its source's
        os.replace(tmp, dest)
        copied += 1
    return copied


def main(argv: list[str]) -> int:
    if len(argv) != 3 or argv[0] not in ("restore", "save"):
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    keep, suite = Path(argv[1]), Path(argv[2])
    source, target = (keep, suite) if argv[0] == "restore" else (suite, keep)
    n = copy_missing(source, target)
    print(f"keep_kernels: {argv[0]}d {n} files ({source} -> {target})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
