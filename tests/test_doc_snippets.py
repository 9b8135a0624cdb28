"""The docs' code runs as a reader would run it: every ```python block of README.md and docs/*.md, docs/*/*.md
(the example notebooks in docs/examples are executed by the docs build instead) runs, unless it is listed in
SKIPPED below with the reason, and every flexarm command and option the docs show exists in the command line's
parser, so that a renamed function, module or option breaks this test, not the reader."""

from __future__ import annotations

import argparse
import re
import shlex
from pathlib import Path

import pytest
from doc_blocks import command_lines, fenced_blocks, flexarm_commands

from flexarm.cli import _parser

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")),
        *sorted(p for p in (ROOT / "docs").glob("*/*.md") if p.parent.name != "examples")]

#: Python blocks not run, each with the reason: (document, the block's first line) -> why.  A block that is a
#: fragment (it uses names the reader supplies) or needs what the suite does not install or cannot afford.
SKIPPED = {
    ("docs/fmu.md", "from fmpy import simulate_fmu"):
        "needs FMPy and servo_arm.fmu, an FMU compiled by `flexarm export fmu` (tests/test_fmu_export.py does both)",
    ("docs/identification.md", "from flexarm.identification import identify, ringdown_study"):
        "a whole fit, ~15 s CPU, of data examples/identify/make_data.py writes (tests/test_identification_*.py)",
    ("docs/model.md", "from flexarm.events import EventAction, LinearEvent"):
        "a fragment: plant, controller, q0, qd0, n_states and simulate are the reader's",
    ("docs/sweeps.md", "from dask_jobqueue import SLURMCluster"): "needs dask_jobqueue and a SLURM cluster",
    ("docs/sweeps.md", "from flexarm.sweep import run_configs"):
        "a fragment: names and make_config are the reader's",
}

#: What a block needs before it, run first: names its prose says are the reader's own, or the output of a command
#: block above it (run here through the API the command calls).
READERS_OWN = {
    ("docs/stepping.md", "import numpy as np"): "def my_controller(sensors):\n    return (0.0, 0.0, 0.0)\n",
    ("docs/sweeps.md", "import flexarm"):  # `flexarm sweep examples/sweep_ei_servo.toml --out results/sweep_ei_servo`
        "from flexarm.sweep import load_spec, run_sweep\n"
        f"run_sweep(load_spec({str(ROOT / 'examples' / 'sweep_ei_servo.toml')!r}), 'results/sweep_ei_servo', jobs=1)\n",
}

def _python_blocks():
    blocks = []
    for path in DOCS:
        name = path.relative_to(ROOT).as_posix()
        for start, language, code in fenced_blocks(path.read_text(encoding="utf-8")):
            if language == "python":
                first = next(line for line in code.splitlines() if line.strip()).strip()
                blocks.append(pytest.param(name, first, code, id=f"{name}:{start}"))
    return blocks


PYTHON_BLOCKS = _python_blocks()


def test_every_skipped_block_exists():
    """SKIPPED and READERS_OWN name blocks that are in the docs (an entry left behind by an edit fails here)."""
    keys = [(p.values[0], p.values[1]) for p in PYTHON_BLOCKS]
    present = set(keys)
    assert len(present) == len(keys), "two blocks of one document open with the same line: a key names both"
    assert set(SKIPPED) | set(READERS_OWN) <= present, (set(SKIPPED) | set(READERS_OWN)) - present
    assert len(PYTHON_BLOCKS) - len(SKIPPED) >= 6  # most blocks run


@pytest.fixture(scope="module")
def reader_folder(tmp_path_factory):
    """A folder as the README's first screen leaves it: results/base, the base run (here over 1 s: the blocks
    read it back, they do not check its numbers)."""
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    folder = tmp_path_factory.mktemp("reader")
    run(load_scenario("base", ["solver.t_end=1"])).save(str(folder / "results" / "base"))
    return folder


@pytest.mark.parametrize("doc, first, code", PYTHON_BLOCKS)
def test_python_block_runs(doc, first, code, reader_folder, monkeypatch):
    if (doc, first) in SKIPPED:
        pytest.skip(SKIPPED[doc, first])
    monkeypatch.chdir(reader_folder)
    source = READERS_OWN.get((doc, first), "") + code
    exec(compile(source, f"{doc} ({first})", "exec"), {"__name__": "__doc_snippet__"})


def _subparsers(parser):
    return next((a.choices for a in parser._actions if isinstance(a, argparse._SubParsersAction)), {})


def _command(parser, words):
    """The parser of the command ``words`` names and the words after its name."""
    while words and words[0] in _subparsers(parser):
        parser, words = _subparsers(parser)[words[0]], words[1:]
    return parser, words


def _options(parser):
    return {s for a in parser._actions for s in a.option_strings}


def test_every_command_the_docs_show_parses():
    """Each command line of the docs' command blocks is one the parser accepts (its command, options and
    their values' forms); running them is the docs walk's, not the suite's."""
    parser = _parser()
    failures = []
    for path in DOCS:
        for words in command_lines(path.read_text(encoding="utf-8")):
            try:
                parser.parse_args(words)
            except SystemExit:
                failures.append(f"{path.relative_to(ROOT)}: flexarm {shlex.join(words)}")
    assert not failures, "commands the parser rejects:\n" + "\n".join(failures)


def test_every_command_and_option_the_prose_names_exists():
    """Every `flexarm COMMAND ...` code span of the prose names a command, and each --option in it is one of that
    command's options (``--prune/--clear`` names two)."""
    parser = _parser()
    failures, seen = [], 0
    for path in DOCS:
        for span in re.findall(r"`flexarm ([^`]+)`", path.read_text(encoding="utf-8")):
            words = span.replace("[", " ").replace("]", " ").split()
            command, rest = _command(parser, words)
            if command is parser and not (words[0] in ("--help", "--version") or words[0].isupper()):  # COMMAND
                failures.append(f"{path.relative_to(ROOT)}: `flexarm {span}`: no command {words[0]!r}")
                continue
            known = _options(command)
            for word in rest:
                for option in re.findall(r"--[a-z][a-z0-9-]*", word) if word.startswith("--") else []:
                    seen += 1
                    if option not in known:
                        failures.append(f"{path.relative_to(ROOT)}: `flexarm {span}`: no option {option}")
    assert not failures, "\n".join(failures)
    assert seen > 10


#: Options the docs name in code spans that are other programs' (the benchmarks', pytest's, Dask's, Docker's), not
#: flexarm's: a span naming a script (``bench_x.py --repeat``) is recognised as such without being listed here.
OTHER_PROGRAMS_OPTIONS = {
    "--baseline", "--build-arg", "--cache-clear", "--full", "--no-dask", "--nthreads", "--record",
    "--repeat", "--rhs-tree", "--sections", "--split", "--study", "--suite", "--write-doc",
}


def test_every_option_a_code_span_names_is_flexarms():
    """An option named alone in the prose (`--no-dashboard`) is one of some flexarm command's options, unless it is
    another program's (OTHER_PROGRAMS_OPTIONS, or the span names a script or ``python3 -m``)."""
    options = set()

    def collect(parser):
        options.update(_options(parser))
        for child in _subparsers(parser).values():
            collect(child)

    collect(_parser())
    unknown = []
    for path in DOCS:
        for span in re.findall(r"`([^`\n]+)`", path.read_text(encoding="utf-8")):
            if ".py" in span or "python3 -m" in span or "pytest" in span:
                continue
            for option in re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", span):
                if option not in options | OTHER_PROGRAMS_OPTIONS:
                    unknown.append(f"{path.relative_to(ROOT)}: `{span}`: {option}")
    assert not unknown, "options no flexarm command has:\n" + "\n".join(unknown)


def test_the_doc_reader_reads_a_command_line_as_a_shell_does():
    """tests/doc_blocks.py, which this file and tests/test_readme.py read the docs with: continuation lines joined,
    the prompt and comments gone, a line's commands split at its operators, a redirection left to the shell."""
    code = ("$ flexarm run base \\\n    --set g=0  # no gravity | not a pipe\n"
            "python3 make_data.py x && flexarm identify 'a b.toml' | head > out.txt\n"
            "flexarm config base --toml > my_arm.toml; flexarm list\n")
    assert flexarm_commands(code) == [["run", "base", "--set", "g=0"], ["identify", "a b.toml"],
                                      ["config", "base", "--toml"], ["list"]]
    text = f"Text.\n\n```bash\n{code}```\n\n    flexarm modes --n 4 \\\n        --json\n\n```python\nflexarm = 1\n```\n"
    assert [block.language for block in fenced_blocks(text)] == ["bash", "python"]
    assert command_lines(text) == [*flexarm_commands(code), ["modes", "--n", "4", "--json"]]
