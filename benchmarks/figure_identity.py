"""Whether two source trees draw the same run figures, pixel for pixel: a record of each, and the comparison.

    # record the figures of a source tree (default: this checkout's src/) into a folder
    python3 benchmarks/figure_identity.py record /tmp/figs-before --src /path/to/old/src
    python3 benchmarks/figure_identity.py record /tmp/figs-after
    # compare: exit status 0 when every figure decodes to the same pixels, 1 otherwise
    python3 benchmarks/figure_identity.py compare /tmp/figs-before /tmp/figs-after

A record holds, for each run of RUNS, the folder that ``flexarm run`` writes with its figures (a fresh process
with ``PYTHONPATH=<src>``).  ``compare`` decodes every PNG of both records (Pillow: the image mode, size,
every channel of every pixel, alpha included, and the metadata: resolution and text) and says for each
whether they are equal and whether the files are byte-identical too: a change of the PNG encoder (filter,
zlib level) changes the bytes, not the image.  A figure missing on one side is a difference.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: run folder -> flexarm run arguments: the README's base run, a rigid one (3 coordinates, odd panel count),
#: the two-mass plant, case 1 (both beams flexible: 11 coordinates) on a short horizon, an unstable one, and a
#: run that stops early (status diverged: its red dashed line at the last instant)
RUNS = {
    "base": ["base"],
    "rigid": ["rigid"],
    "two-mass": ["two-mass"],
    "base-case1": ["base-case1", "--set", "solver.t_end=1.0"],
    "soft": ["soft"],
    "fast": ["fast"],
    "diverged": ["base", "--set", "solver.max_relative_deflection=0.0005",
                 "--set", "solver.diverged_relative_deflection=0.001"],
}


def record(out: Path, src: Path, runs=RUNS) -> None:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = str(src)
    out.mkdir(parents=True, exist_ok=True)
    for name, args in runs.items():
        cmd = [sys.executable, "-m", "flexarm", "run", *args, "--out", str(out / name), "--quiet"]
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
        if proc.returncode not in (0, 3):  # 3: the run stopped early (what it computed is written)
            raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr[-800:]}")
        print(f"{name}: {len(list((out / name).glob('*.png')))} figures (exit {proc.returncode})")


def pixels(path: Path):
    """(mode, size, pixel bytes, metadata) of a PNG, decoded."""
    from PIL import Image

    with Image.open(path) as im:
        im.load()
        return im.mode, im.size, im.tobytes(), im.info


def compare(a: Path, b: Path) -> int:
    """Print one line per figure; 0 when every figure of both records decodes to the same pixels."""
    names = sorted({p.relative_to(a) for p in a.glob("*/*.png")} | {p.relative_to(b) for p in b.glob("*/*.png")})
    differ = same_bytes = 0
    for rel in names:
        pa, pb = a / rel, b / rel
        if not (pa.exists() and pb.exists()):
            print(f"{rel}: only in {'A' if pa.exists() else 'B'}")
            differ += 1
            continue
        ia, ib = pixels(pa), pixels(pb)
        if ia[:2] != ib[:2]:
            print(f"{rel}: DIFFERENT image ({ia[0]} {ia[1]} against {ib[0]} {ib[1]})")
            differ += 1
        elif ia[2] != ib[2]:
            count = sum(x != y for x, y in zip(ia[2], ib[2]))
            print(f"{rel}: DIFFERENT pixels ({count} of {len(ia[2])} channel values)")
            differ += 1
        elif ia[3] != ib[3]:
            print(f"{rel}: same pixels, DIFFERENT metadata ({ia[3]} against {ib[3]})")
            differ += 1
        else:
            identical = pa.read_bytes() == pb.read_bytes()
            same_bytes += identical
            print(f"{rel}: same pixels ({ia[0]} {ia[1][0]}x{ia[1][1]}), "
                  + ("byte-identical" if identical else f"bytes differ ({pa.stat().st_size} -> {pb.stat().st_size} B)"))
    print(f"{len(names) - differ} of {len(names)} figures pixel-identical ({same_bytes} byte-identical), "
          f"{differ} different")
    return 1 if differ or not names else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    rec = sub.add_parser("record", help="draw the run figures of a source tree into a folder")
    rec.add_argument("out", type=Path)
    rec.add_argument("--src", type=Path, default=ROOT / "src", help="source tree (its src/ folder)")
    cmp_ = sub.add_parser("compare", help="compare two records pixel by pixel")
    cmp_.add_argument("a", type=Path)
    cmp_.add_argument("b", type=Path)
    args = ap.parse_args(argv)
    if args.cmd == "record":
        record(args.out, args.src.resolve())
        return 0
    return compare(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
