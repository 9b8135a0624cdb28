"""``flexarm list``: the bundled scenarios, one line each, and where their TOML files are."""

from __future__ import annotations

NAME = "list"
HELP = "list the bundled scenarios and where their files are (alias: scenarios)"
ALIASES = ["scenarios"]


def add_arguments(parser) -> None:
    parser.add_argument("--paths", action="store_true", help="print only the file of each scenario")


def execute(args) -> int:
    from ..scenarios import list_scenarios, load_scenario, scenario_path

    names = list_scenarios()
    if args.paths:
        for name in names:
            print(scenario_path(name))
        return 0
    width = max(len(name) for name in names)  # the longest name sets the column (base-physical)
    for name in names:
        print(f"{name:{width}s} {load_scenario(name).description}")
        print(f"{'':{width}s} {scenario_path(name)}")
    print("\ncopy one to start your own arm, or: flexarm init my_arm [--from NAME] (a complete, commented file)")
    return 0
