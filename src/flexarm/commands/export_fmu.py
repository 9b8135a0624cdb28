"""``flexarm export fmu``: the arm as a Functional Mock-up Unit (FMI 2.0 or 3.0) for other simulation tools.

The FMU holds no Python: C code generated from flexarm's derivation and from its compiled kernel, and a small C
runtime, compiled now with the system C compiler ($CC, else cc, gcc or clang); its C sources are inside (sources/)
so that it can be rebuilt on another platform.  --with-controller bundles the configuration's controller (its
inputs are then the setpoints; a sampled one is updated at its sample instants).
What cannot be exported is refused with the reason (exit 2).  See docs/fmu.md.
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import add_overrides, output_file

GROUP = "export"
NAME = "fmu"
HELP = "write the arm as an FMU (FMI 2 or 3; co-simulation, model exchange or both)"


def add_arguments(parser) -> None:
    parser.add_argument("scenario", help="bundled scenario name (see `flexarm list`) or a TOML file")
    parser.add_argument("--out", type=Path, help="the FMU file to write, NAME.fmu (default: <run name>.fmu here)")
    parser.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version (default 2)")
    parser.add_argument("--kind", choices=("cs", "me", "both"), default="both",
                        help="co-simulation (embedded DOP853), model exchange, or both (default)")
    parser.add_argument("--with-controller", action="store_true",
                        help="bundle the configuration's linear controller (continuous or sampled); inputs are the "
                             "setpoints")
    add_overrides(parser)


#: How the library's messages name export_fmu's parameters, and the options that set them here.
_OPTIONS = (("with_controller=True", "--with-controller"), ("with_controller=False", "without --with-controller"))


def _as_options(text: str) -> str:
    """A message of :func:`flexarm.export.fmu.export_fmu` in this command's words: its parameters as the options."""
    for keyword, option in _OPTIONS:
        text = text.replace(keyword, option)
    return text


def interrupted(args) -> str:
    return "no FMU was written"


def execute(args) -> int:
    from ..export.fmu import ExportRefused, export_fmu, is_flexarm_fmu
    from ..scenarios import load_scenario

    config = load_scenario(args.scenario, args.overrides)
    if args.out is not None and args.out.suffix.lower() != ".fmu":  # (--out arm wrote a file 'arm', no FMU by its name)
        from ..errors import ParameterError

        # (--out '' is the path '.', which has no name to give a suffix: with_suffix raised ValueError)
        example = args.out.with_suffix(".fmu") if args.out.name else args.out / f"{config.name}.fmu"
        raise ParameterError(f"--out {str(args.out)!r} is invalid: an FMU's file name ends in .fmu (the FMI "
                             f"standard's), e.g. {str(example)!r}")
    out = output_file(args.out if args.out is not None else Path(f"{config.name}.fmu"), ours=is_flexarm_fmu,
                      kind="an FMU")
    kinds = ("cs", "me") if args.kind == "both" else (args.kind,)
    try:
        info = export_fmu(config, out, fmi_version=args.fmi, kinds=kinds, with_controller=args.with_controller)
    except ExportRefused as refused:  # (the library names its parameter with_controller; this says the option)
        raise ExportRefused(_as_options(refused.reason), _as_options(refused.instead)) from None
    what = " and ".join({"cs": "co-simulation", "me": "model exchange"}[k] for k in info.kinds)
    print(f"flexarm: wrote {info.path} (FMI {info.fmi_version}.0, {what}, {info.variables} variables"
          f"{', its ' + info.model.controller['name'] + ' controller bundled' if args.with_controller else ''}); binary {info.binary} built with "
          f"{Path(info.compiler[0]).name}")
    for note in info.notes:
        print(f"flexarm: note: {_as_options(note)}", file=sys.stderr)
    return 0
