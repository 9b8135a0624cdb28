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

numba's index of a cached function (``<module>.<function>-<line>.py311.nbi``, numba.core.caching.IndexDataCacheFile)
maps each compiled overload's key (signature, the host's CPU name and features, the function's bytecode hash) to its
data file ``...<k>.nbc``.  numba loads only what the index lists: a key missing from it is compiled again and added
(``load`` returns None, then ``save`` rewrites the index), and an index of another numba release, or of another
source text (its stamp, the SHA-256 of the module's source in numba 0.68), lists nothing.  So an index that exists
on both sides is merged, not skipped (merge_indexes): a suite run on another CPU (CI runners differ) or calling a
function with other types adds keys that the kept index would otherwise never learn, and every later run would
compile them again beside their kept, unlisted data file.  The lanes' modules are named by the digest of their
text, so both sides' indexes have the same stamp; one with another stamp or release is left as it is.
"""

from __future__ import annotations

import os
import pickle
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
        shutil.copy2(source / relative, tmp)  # the modification time too (older numba stamped its index with it)
        os.replace(tmp, dest)
        copied += 1
    return copied


def _read_index(path: Path):
    """(numba release, stamp, {key: data file name}) of numba's index ``path``, or None if it cannot be read."""
    try:
        with open(path, "rb") as fh:
            version = pickle.load(fh)
            stamp, overloads = pickle.loads(fh.read())
    except Exception:  # not an index numba wrote (or numba's types cannot be imported): leave it as it is
        return None
    return (version, stamp, overloads) if isinstance(overloads, dict) else None


def merge_indexes(source: Path, target: Path) -> int:
    """Add to each numba index of ``target`` the entries that the same index of ``source`` has and it lacks, their
    data files copied under free numbers (data first, then the index, atomically), or the target's file of the same
    name where copy_missing has just copied it; returns how many entries were added."""
    if not source.is_dir() or not target.is_dir():
        return 0
    added = 0
    for relative in _files(source):
        if relative.suffix != ".nbi" or not (target / relative).is_file():
            continue
        theirs, ours = _read_index(source / relative), _read_index(target / relative)
        if theirs is None or ours is None or theirs[:2] != ours[:2]:
            continue  # another numba release or source text: numba reads neither's entries for the other's
        version, stamp, overloads = ours
        missing = {key: name for key, name in theirs[2].items() if key not in overloads}
        if not missing:
            continue
        folder, base = (target / relative).parent, relative.name[: -len(".nbi")]
        taken = set(overloads.values()) | {p.name for p in folder.iterdir()}
        for key, name in missing.items():
            data = (source / relative).parent / name
            if not data.is_file():
                continue
            same = folder / name  # copied by copy_missing just now (the target had no file of that name)
            if name not in overloads.values() and same.is_file() and same.read_bytes() == data.read_bytes():
                overloads[key] = name
                added += 1
                continue
            k = 1
            while f"{base}.{k}.nbc" in taken:
                k += 1
            dest = folder / f"{base}.{k}.nbc"
            tmp = dest.with_name(f".{dest.name}.{os.getpid()}.tmp")
            shutil.copy2(data, tmp)
            os.replace(tmp, dest)
            taken.add(dest.name)
            overloads[key] = dest.name
            added += 1
        from numba.core.serialize import dumps  # (numba's own pickler, as its _save_index)

        index = target / relative
        tmp = index.with_name(f".{index.name}.{os.getpid()}.tmp")
        with open(tmp, "wb") as fh:
            pickle.dump(version, fh, protocol=-1)
            fh.write(dumps((stamp, overloads)))
        os.replace(tmp, index)
    return added


def main(argv: list[str]) -> int:
    if len(argv) != 3 or argv[0] not in ("restore", "save"):
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    keep, suite = Path(argv[1]), Path(argv[2])
    source, target = (keep, suite) if argv[0] == "restore" else (suite, keep)
    n = copy_missing(source, target)
    merged = merge_indexes(source, target)
    print(f"keep_kernels: {argv[0]}d {n} files ({source} -> {target})"
          + (f", and {merged} overloads into numba's indexes there" if merged else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
