"""``flexarm cache``: where flexarm's cache folder is, what it holds, and removing what is no longer used."""

from __future__ import annotations

import sys

NAME = "cache"
HELP = "show the cache folder (compiled kernels, designs, generated equations); --prune or --clear it"


def add_arguments(parser) -> None:
    what = parser.add_mutually_exclusive_group()
    what.add_argument("--prune", action="store_true",
                      help="remove what this installation never uses (kernels of other flexarm code, numba or CPU "
                           "versions; designs computed by other code; other flexarm versions' caches); another "
                           "checkout or environment sharing the folder rebuilds what it still needs, once. It says "
                           "what it removes, and whose it is likely to be")
    what.add_argument("--clear", action="store_true",
                      help="remove everything (rebuilt on demand: the next compiled run compiles again)")
    parser.add_argument("--dry-run", action="store_true",
                        help="with --prune or --clear: list the files it would remove, and remove nothing")


def execute(args) -> int:
    from ..cache_inventory import (clear, clear_files, human_size, inventory, prune, prune_report, root,
                                   total_size)
    from ..errors import ParameterError

    if args.dry_run and not (args.clear or args.prune):
        raise ParameterError("--dry-run lists what --prune or --clear would remove: give one of them")
    if args.prune:
        report = prune_report()
        verb = "would remove" if args.dry_run else "removing"
        if report:
            print(f"flexarm: {verb} from {root()} what this installation never loads (an environment sharing the "
                  "folder that still uses some of it builds it once more):")
        for name, files, why in report:
            print(f"  {name}: {len(files)} files ({human_size(total_size(files))}): {why}")
            if args.dry_run:
                for f in files:
                    print(f"    {f}")
        if args.dry_run:
            total = [f for _, files, _ in report for f in files]
            print(f"flexarm: --dry-run: nothing removed ({len(total)} files, {human_size(total_size(total))})")
            return 0
    if args.clear and args.dry_run:
        files = clear_files()
        for f in files:
            print(f"  {f}")
        print(f"flexarm: --dry-run: nothing removed ({len(files)} files, {human_size(total_size(files))} --clear would "
              f"remove from {root()})")
        return 0
    if args.clear or args.prune:
        removal = clear() if args.clear else prune()
        what = "" if args.clear else " that this installation never uses"
        print(f"flexarm: removed {removal.files} files ({human_size(removal.size_bytes)}){what} from {root()}")
        if removal.failed:
            print(f"flexarm: error: {removal.failed} files ({human_size(removal.failed_bytes)}) could not be removed: "
                  f"{removal.reason} (is {root()} read-only?)", file=sys.stderr)
            return 3
        return 0
    parts = inventory()
    print(f"cache folder: {root()} (set FLEXARM_CACHE to move it)")
    if root().exists() and not root().is_dir():  # (it was listed as an empty cache)
        print(f"flexarm: warning: {root()} is a file, not a folder: nothing is cached there (each run compiles "
              "again, into a temporary folder); set FLEXARM_CACHE to a folder", file=sys.stderr)
    for part in parts:
        stale = (f"; {part.stale_files} files, {human_size(part.stale_bytes)} never used by this installation"
                 if part.stale_files else "")
        print(f"  {part.name:24s} {part.files:5d} files {human_size(part.size_bytes):>10s}{stale}")
    unused = sum(p.stale_bytes for p in parts)
    if unused:
        print(f"flexarm cache --prune removes the {human_size(unused)} never used (--prune --dry-run lists it and whose "
              "it is likely to be: another checkout or environment sharing this folder); --clear removes "
              "everything (rebuilt on demand)")
    return 0
