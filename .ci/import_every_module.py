"""Import every module of flexarm in this interpreter (.ci/run's Python 3.10 stage; any Python works).

    python .ci/import_every_module.py      # with flexarm installed, or PYTHONPATH=src

A module's top level runs only when something imports it, and most of the package is imported lazily (by the
command that needs it): a name of a newer standard library (``typing.Self``, ``datetime.UTC``, ``enum.StrEnum``,
...) or an annotation evaluated at import would break only the user who reaches that module. ``compileall`` sees
the syntax; this sees the top levels. Skipped: ``__main__`` modules (running one is running the command) and the
numba templates (``_*_template`` in flexarm.compiled, .stepping and .envs: source text assembled with a header
into the artefact cache and imported from there, never on its own). Prints one line; exit status 1 naming each
module that failed.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys


def main() -> int:
    import flexarm

    failed, count = [], 0
    for info in pkgutil.walk_packages(flexarm.__path__, "flexarm."):
        last = info.name.rsplit(".", 1)[-1]
        if last == "__main__" or (last.startswith("_") and last.endswith("_template")):
            continue
        count += 1
        try:
            importlib.import_module(info.name)
        except Exception as exc:  # (every failure reported, not the first only)
            failed.append(f"{info.name}: {type(exc).__name__}: {exc}")
    version = ".".join(map(str, sys.version_info[:3]))
    if failed:
        print(f"Python {version}: {len(failed)} of {count} flexarm modules failed to import:", *failed, sep="\n  ")
        return 1
    print(f"Python {version}: all {count} flexarm modules import")
    return 0


if __name__ == "__main__":
    sys.exit(main())
