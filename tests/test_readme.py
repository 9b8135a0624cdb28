"""The README's command blocks run top to bottom: every run folder or file a command reads was made by a
command above it (the first screen's set-up command included)."""

from pathlib import Path

from doc_blocks import fenced_blocks, flexarm_commands

README = Path(__file__).resolve().parent.parent / "README.md"
#: Commands that read run folders (positional arguments) or a file of their own making.
READERS = {"view", "animate"}


def _bash_blocks(text):
    """The code of the ```bash blocks of ``text``, in order."""
    return [block.code for block in fenced_blocks(text) if block.language == "bash"]


def _option(args, name):
    return args[args.index(name) + 1] if name in args else None


def _made_and_read(args):
    """(paths the command makes, paths it needs) for one flexarm command."""
    command, rest = args[0], args[1:]
    positional = [a for k, a in enumerate(rest) if not a.startswith("-") and (k == 0 or not rest[k - 1].startswith("-"))]
    made, read = set(), set()
    out = _option(rest, "--out")
    if out:
        made.add(out.rstrip("/"))
    if command == "run":
        target = positional[0]
        if target.endswith(".toml"):
            read.add(target)
            if not out and "--set" not in rest:
                made.add(f"results/{Path(target).stem}")
        elif not out and "--set" not in rest:
            made.add(f"results/{target}")
    elif command == "init":
        made.add(positional[0] if positional[0].endswith(".toml") else positional[0] + ".toml")
    elif command in READERS:
        read |= {p.rstrip("/") for p in positional}
    return made, read


def test_the_using_it_block_runs_top_to_bottom():
    text = README.read_text(encoding="utf-8")
    head, tail = text.split("## Using it", 1)
    setup, using = (flexarm_commands(_bash_blocks(part)[0]) for part in (head, tail))
    made = set()
    for args in setup:
        made |= _made_and_read(args)[0]
    assert "results/base" in made  # the first screen's base run
    missing = []
    for args in using:
        new, needed = _made_and_read(args)
        missing += [f"`flexarm {' '.join(args)}` reads {p}, which nothing above makes" for p in needed - made]
        made |= new
    assert not missing, "\n".join(missing)
