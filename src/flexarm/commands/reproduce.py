"""``flexarm reproduce``: run the report's whole study and write one self-contained HTML report."""

from __future__ import annotations

import sys
from pathlib import Path

NAME = "reproduce"
HELP = "run every report scenario, measure the report's findings, write DIR/report.html"


def add_arguments(parser) -> None:
    parser.add_argument("--out", type=Path, default=Path("results") / "reproduce",
                        help="study folder (default results/reproduce); each run goes to DIR/<scenario>/")
    parser.add_argument("--force", action="store_true", help="rerun every scenario even if a cached run matches")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these scenarios")
    parser.add_argument("--t-end", type=float, metavar="T",
                        help="shortened horizon in s for a quick look (the report says it was shortened)")
    parser.add_argument("--quiet", action="store_true", help="one line per run instead of the live progress")


def interrupted(args) -> str:
    from ..reporting.reproduce import report_changes

    text = (f"the finished runs and analyses are kept in {args.out}; run the same command again to resume "
            "(they are reused, only the rest is computed)")
    changed = report_changes(args.out)  # (the earlier report.html stays: it shows the earlier study)
    if changed:
        shown = ", ".join(changed[:3]) + (f" and {len(changed) - 3} more" if len(changed) > 3 else "")
        text += (f"; report.html there is still the earlier study's and does not show what changed since "
                 f"({shown}): it is rewritten when the study completes")
    return text


def execute(args) -> int:
    from ..fileio import folder_lock
    from ..reporting.reproduce import check_arguments, reproduce
    from . import output_folder

    check_arguments(args.only, args.t_end, names=("--only", "--t-end"))  # (reproduce() words them as its keywords)
    output_folder(args.out, marks=("report.html", ".cache/sections", "*/run.json"),
                  writer="flexarm reproduce")
    from ..fileio import check_set_files
    from ..reporting.reproduce import REPORT_FILES, REPORT_RECORD

    check_set_files(args.out, REPORT_RECORD, REPORT_FILES, what="--out")  # a report.html of the user's: said before any run
    with folder_lock(args.out, what="--out"):
        summary = reproduce(args.out, force=args.force, only=args.only, t_end=args.t_end,
                            show_progress=not args.quiet, out_name="--out", force_name="--force")
    counts = {}
    for o in summary.study.outcomes:
        counts[o.verdict] = counts.get(o.verdict, 0) + 1
    print(f"report: {summary.report}")
    shortened = ""
    if args.t_end is not None and counts.get("not comparable"):  # (the bare count read as a failed reproduction)
        shortened = (f" (every run shortened to --t-end {args.t_end:g} s: a finding about a longer stretch of a run "
                     "is not comparable; findings.json says which and why)")
    print("findings: " + (", ".join(f"{v} {k}" for k, v in counts.items()) or "none measured (no findings section)")
          + shortened)
    for run in summary.study.runs.values():
        print(f"  {run.name:10s} {run.result.status:9s} {run.cache_note}")
    if summary.status:
        print("flexarm: some runs or report sections failed (see the report's Warnings)", file=sys.stderr)
    return summary.status
