"""``flexarm design``: the report's servo design computed from the arm (Tables 2–3, K_s, Figures 37–39)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from . import add_overrides

NAME = "design"
HELP = "servo design: Table 2, K_s (eq. 46), Table 3, breakaway integral gains, root loci (Figures 37-39)"
#: The record of the files the command writes into --out as one set (:func:`flexarm.fileio.written_together`).
RECORD = ".flexarm-design.json"


def add_arguments(parser) -> None:
    parser.add_argument("scenario", nargs="?", default="base",
                        help="bundled scenario name or TOML file (default: base; 'fast' for the fast servo)")
    add_overrides(parser, help="override a parameter, e.g. --set servo.omega_phi=12 (repeatable)")
    parser.add_argument("--json", action="store_true", help="print the design as JSON")
    parser.add_argument("--out", type=Path, help="also write the root-locus figures and design.json here")


def _text_table(table) -> str:
    rows = [table.header] + table.rows
    widths = [max(len(str(r[k])) for r in rows) for k in range(len(table.header))]
    lines = [("Table " + table.number + ". " if table.number else "") + table.caption]
    for i, row in enumerate(rows):
        lines.append("  " + "  ".join(str(c).rjust(w) for c, w in zip(row, widths)))
        if i == 0:
            lines.append("  " + "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def execute(args) -> int:
    from ..analysis.servo_design import servo_design
    from ..reporting.servo_design import root_locus_figures, root_locus_files, servo_design_section
    from ..fileio import atomic_write_text, check_set_files, written_together
    from . import load_variant, output_folder

    config = load_variant(args).config
    if args.out:
        output_folder(args.out, marks=("design.json", "fig3[789]_root_locus_*.png", RECORD), writer="flexarm design")
        # a file of the user's of an output's name: said first
        check_set_files(args.out, RECORD, [*root_locus_files(config), "design.json"], what="--out")
    design = servo_design(config)
    record = design.to_dict()
    if args.out:
        # the figures and design.json land as one set (a Ctrl-C or a failure: the earlier set; its figures of another
        # scenario go, as recorded)
        with written_together(args.out, record=RECORD):
            figures = root_locus_figures(config, args.out)
            record["figures"] = [p.name for p in figures]
            atomic_write_text(Path(args.out) / "design.json", json.dumps(record, indent=2, allow_nan=False) + "\n")
        print(f"flexarm: wrote {len(figures)} root-locus figures and design.json to {args.out}", file=sys.stderr)
    if args.json:
        print(json.dumps(record, indent=2))
        return 0
    section = servo_design_section(config, None, figures=False)
    print(section.title)
    for paragraph in section.paragraphs:
        print(paragraph)
    for table in section.tables:
        print()
        print(_text_table(table))
    return 0
