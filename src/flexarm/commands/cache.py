"""``flexarm cache``: where flexarm's cache folder is, what it holds, and removing what is no longer used."""

from __future__ import annotations

NAME = "cache"
HELP = "show the cache folder (compiled kernels, designs, generated equations); --prune or --clear it"


def add_arguments(parser) -> None:
    what = parser.add_mutually_exclusive_group()
    what.add_argument("--prune", action="store_true",
                      help="remove what this installation never uses (kernels of other flexarm, numba or CPU "
                           "versions; designs computed by other code; other flexarm versions' caches)")
    what.add_argument("--clear", action="store_true",
                      help="remove everything (rebuilt on demand: the next compiled run compiles again)")


def execute(args) -> int:
    from ..caches import clear, human_size, inventory, prune, root

    if args.clear:
        files, size = clear()
        print(f"flexarm: removed {files} files ({human_size(size)}) from {root()}")
        return 0
    if args.prune:
        files, size = prune()
        print(f"flexarm: removed {files} files ({human_size(size)}) that this installation never uses "
              f"from {root()}")
        return 0
    parts = inventory()
    print(f"cache folder: {root()} (set FLEXARM_CACHE to move it)")
    for part in parts:
        stale = (f"; {part.stale_files} files, {human_size(part.stale_bytes)} never used by this installation"
                 if part.stale_files else "")
        print(f"  {part.name:24s} {part.files:5d} files {human_size(part.size_bytes):>10s}{stale}")
    unused = sum(p.stale_bytes for p in parts)
    if unused:
        print(f"flexarm cache --prune removes the {human_size(unused)} never used; --clear removes everything "
              "(rebuilt on demand)")
    return 0
