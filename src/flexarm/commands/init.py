"""``flexarm init``: start your own arm: NAME.toml, a complete commented configuration to edit and run.

    flexarm init my_arm                        # my_arm.toml: the starter arm (below)
    flexarm init my_arm --from base            # ... or from the report's base run (the report's model)
    flexarm init my_arm --from fast --set arm.mp=0.2
    flexarm run my_arm.toml --out results/my_arm

The file holds every parameter with its unit, range and meaning (as `flexarm config SCENARIO --toml`
prints it), named NAME; an existing file is never overwritten unless --force is given.

The starter arm (no --from) is the report's base run on the physical model with the r goal inside the
stroke of its end stops (:data:`STARTER`): ``base-physical`` itself asks for r = 2 m = L2, beyond the stroke's
end L2 − min_overlap = 1.9 m, so r runs into the upper stop and its integrator winds up against it.
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import add_overrides

NAME = "init"
HELP = "write NAME.toml, a complete commented configuration to edit (start your own arm)"

#: The starter arm: a scenario and the overrides that make it a run that stays clear of its end stops
#: (r 1 -> 1.5 m, inside the stroke [0.2, 1.9] m; θ and φ 0 -> 0.5 rad as the report's base run).
STARTER = ("base-physical", ("reference.r=1.5",))


def add_arguments(parser) -> None:
    parser.add_argument("name", help="name of the run; the file is NAME.toml (or NAME itself if it ends in .toml)")
    parser.add_argument("--from", dest="scenario", default=None,
                        help="scenario (or TOML file) to start from (default: the starter arm, base-physical (the "
                             "report's base run on the physical model, as one's own arm should be) with its r goal "
                             f"inside the stroke: --set {' --set '.join(STARTER[1])}; base: the report's model)")
    add_overrides(parser)
    parser.add_argument("--force", action="store_true", help="overwrite an existing file")


def execute(args) -> int:
    from dataclasses import replace

    from ..errors import ParameterError
    from ..fileio import atomic_write_text
    from ..parameters.config import NAME_LENGTH, NAME_PATTERN
    from ..parameters.toml_file import config_toml
    from .config import _notes, resolved
    from . import load_variant

    import re

    path = Path(args.name if args.name.endswith(".toml") else args.name + ".toml")
    name = path.stem if args.name else ""  # ("" is the path ".toml", whose stem is ".toml": not what was typed)
    if not (re.fullmatch(NAME_PATTERN, name) and len(name) <= NAME_LENGTH):
        raise ParameterError(f"name {name!r} is invalid: must be a plain folder name (ASCII letters, digits, spaces and "
                             f". _ - + =, starting with a letter or digit, at most {NAME_LENGTH} characters)")
    try:
        if path.is_symlink():  # (a dangling one too, which exists() does not see)
            raise ParameterError(f"{path} is a symbolic link: flexarm init neither writes through nor replaces a "
                                 "link; give the path of the file itself, or another name")
        if path.exists() and not args.force:
            raise ParameterError(f"{path} exists already: edit it, choose another name, or give --force to "
                                 "overwrite")
        if path.parent != Path("") and path.parent.exists() and not path.parent.is_dir():
            raise ParameterError(f"{path}: {path.parent} is a file, not a folder")
    except OSError as exc:  # a name too long, a loop of links
        raise ParameterError(f"{path}: cannot be written: {exc.strerror or exc}") from None
    starter = args.scenario is None
    if starter:  # the user's own --set come after the starter's, so they win
        args.scenario, args.overrides = STARTER[0], list(STARTER[1]) + list(args.overrides)
    variant = load_variant(args)
    config = variant.config
    from ..scenarios import describe_changes

    description = (f"{name}, started from " + ("flexarm's starter arm: " if starter else "") + f"scenario "
                   f"{args.scenario!r}" + (f" with {describe_changes(variant.changes)}" if variant.changes else ""))
    from ..parameters import REPORT_FIGURE_COORDINATES

    # one's own arm reproduces no figure of the report: no report numbers, captions say its name
    report = replace(config.report, caption=name, **{f"fig_{c}": 0 for c in REPORT_FIGURE_COORDINATES})
    config = replace(config, name=name, description=description, report=report)
    header = (f"{name}: started with `flexarm init` from scenario {args.scenario!r}"
              + (f" with --set {' --set '.join(variant.overrides)}" if variant.overrides else "")
              + (" (the starter arm: the r goal inside the stroke of the end stops)" if starter else "")
              + ".\nEdit the values (the comments give unit, range and meaning), then: flexarm run " + str(path))
    try:
        atomic_write_text(path, config_toml(config, notes=_notes(config, resolved(config)), header=header))
    except OSError as exc:
        raise ParameterError(f"{path}: cannot write: {exc.strerror or exc}") from None
    print(f"flexarm: wrote {path}; edit it, then: flexarm run {path}", file=sys.stderr)
    if config.end_stops_active:
        r_min, r_max = config.stroke()
        if not r_min <= config.reference.r <= r_max:
            print(f"flexarm: warning: its r goal reference.r = {config.reference.r:g} m lies outside the stroke "
                  f"[{r_min:g}, {r_max:g}] m: r will run into an end stop and its integrator wind up against it",
                  file=sys.stderr)
    return 0
