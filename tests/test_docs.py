"""The documentation states what the code does."""

from pathlib import Path

import pytest

from flexarm.parameters import parameter_table_markdown

DOCS = Path(__file__).resolve().parent.parent / "docs"


def test_parameter_table_in_docs_is_current():
    text = (DOCS / "parameters.md").read_text(encoding="utf-8")
    assert parameter_table_markdown().strip() in text, (
        "docs/parameters.md is stale: paste the output of "
        "`python -c 'from flexarm.parameters import parameter_table_markdown as t; print(t())'`"
    )


def test_example_in_parameter_docs_loads(tmp_path):
    from flexarm.scenarios import load_scenario

    text = (DOCS / "parameters.md").read_text(encoding="utf-8")
    example = text.split("```toml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "my_arm.toml"
    path.write_text(example)
    config = load_scenario(str(path))
    assert config.arm.EI == 2500.0 and config.axes.phi.drive == "prescribed"
    # the physical model it says it gets, with its r goal inside the end stops' stroke (the report's r = L2 is
    # not: a copy of the example used to hit the upper stop at 0.8 m/s and wind its integrator up against it)
    low, high = config.stroke()
    assert config.model.preset == "physical" and config.axes.r.end_stop == "elastic"
    assert low < config.reference.r < high


def test_every_doc_ships_with_the_package_for_the_report():
    """report.html embeds the docs it cites (flexarm.presentation.documents): each docs/*.md is known and shipped."""
    from flexarm.presentation.documents import DOCUMENTS, document_text

    names = {p.stem for p in DOCS.glob("*.md")}
    assert names <= set(DOCUMENTS), names - set(DOCUMENTS)
    for name in names:
        assert document_text(name) == (DOCS / f"{name}.md").read_text(encoding="utf-8")
        link = Path(__file__).resolve().parent.parent / "src" / "flexarm" / "reporting" / "docs" / f"{name}.md"
        assert link.is_file(), link


def test_every_example_notebook_is_listed_and_checks_what_its_prose_says():
    """docs/examples/*.md are MyST text notebooks executed at every build: each is in the examples' toctree,
    and each has a hidden cell (``remove-cell``) that asserts what its text claims, so that the prose cannot
    drift from what the code does (a notebook whose numbers changed fails the docs build, not just looks
    wrong).  The four capabilities that came last (identification, stepping, FMU, planning) have theirs."""
    import re

    examples = DOCS / "examples"
    toctree = (examples / "index.md").read_text(encoding="utf-8").split("```{toctree}", 1)[1].split("```", 1)[0]
    listed = {line.strip() for line in toctree.splitlines() if line.strip() and not line.startswith(":")}
    notebooks = {p.stem for p in examples.glob("*.md") if p.stem != "index"}
    assert notebooks == listed, notebooks ^ listed
    assert {"identification", "stepping", "fmu", "planning"} <= notebooks
    for name in sorted(notebooks):
        text = (examples / f"{name}.md").read_text(encoding="utf-8")
        assert text.startswith("---\njupytext:") and "format_name: myst" in text, name
        hidden = re.findall(r"```\{code-cell\} ipython3\n:tags: \[remove-cell\]\n(.*?)```", text, re.S)
        assert any("assert " in cell for cell in hidden), f"{name}: no hidden cell asserts its prose"


def test_doc_numbers_refuses_the_docs_of_another_checkout(tmp_path, monkeypatch, capsys):
    """`python3 -m flexarm.reporting.doc_numbers --write` rewrites the docs of the checkout flexarm is imported
    from: run from another checkout (flexarm installed from a second clone), it says so in one line and exits 2
    instead of silently rewriting that other tree; from this checkout, or from outside any, it runs."""
    from flexarm.reporting import doc_numbers

    root = Path(__file__).resolve().parent.parent
    assert doc_numbers.checkout_mismatch(root) == "" and doc_numbers.checkout_mismatch(root / "docs") == ""
    assert doc_numbers.checkout_mismatch(tmp_path) == ""  # not in any checkout: the imported one is meant
    assert doc_numbers.main(["--check", "--only", "no-such-block"]) == 2  # a misspelt name checks nothing: refused
    assert "no-such-block: no such generated block" in capsys.readouterr().err
    other = tmp_path / "clone"
    (other / "src" / "flexarm").mkdir(parents=True)
    (other / "src" / "flexarm" / "__init__.py").write_text("")
    (other / "pyproject.toml").write_text("")
    (other / "docs").mkdir()
    message = doc_numbers.checkout_mismatch(other / "docs")
    assert str(other) in message and str(root) in message and "PYTHONPATH=src" in message
    monkeypatch.chdir(other)
    before = {p: p.read_text(encoding="utf-8") for p in (root / d for d in doc_numbers.DOCUMENTS)}
    assert doc_numbers.main(["--write", "--only", "no-such-block"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "not from this checkout" in err
    from flexarm.reporting import planning_numbers  # docs/planning.md's generator: the same refusal, before any plan

    assert planning_numbers.main(["--write"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "python3 -m flexarm.reporting.planning_numbers" in err
    assert {p: p.read_text(encoding="utf-8") for p in before} == before


def test_case1_frequency_table_in_validation_docs_is_current():
    """docs/validation.md's table of the clamped case-1 arm (FEM frequencies with Hz beside them, the generated
    equations' errors) is what flexarm.validation.report.case1_frequency_table makes of the code's numbers now
    (FEM to ~1e-12 relative on any CPU: the printed digits are stable)."""
    from flexarm.validation.case1 import clamped_frequencies
    from flexarm.validation.report import _markdown_lines, case1_frequency_table

    caption, _, *block = _markdown_lines(case1_frequency_table(clamped_frequencies()))
    lines = (DOCS / "validation.md").read_text(encoding="utf-8").splitlines()
    assert caption in lines, "docs/validation.md: the case-1 frequency table's caption changed or is missing"
    at = lines.index(caption) + 2
    assert lines[at:at + len(block)] == block, (
        "docs/validation.md's case-1 frequency table is stale; paste:\n" + "\n".join([caption, ""] + block))


def test_the_parameter_table_gives_hz_beside_every_servo_frequency():
    """The frequencies people read (the servo's ω_n, rad/s) show f = ω/2π in Hz beside the default."""
    import math
    import re

    from flexarm.parameters import default_config

    config = default_config()
    text = (DOCS / "parameters.md").read_text(encoding="utf-8")
    for name in ("servo.omega_r", "servo.omega_theta", "servo.omega_phi", "two_mass.omega"):
        section, key = name.split(".")
        omega = getattr(getattr(config, section), key)
        row = re.search(rf"^\| `{re.escape(name)}` \| ([0-9.]+) \(([0-9.]+) Hz\) \| rad/s \|", text, re.M)
        assert row, name
        assert float(row[1]) == omega and float(row[2]) == pytest.approx(omega / (2 * math.pi), rel=1e-3)


def test_the_readme_names_exactly_the_commands_that_take_quiet():
    """README: '--quiet turns it off (on the commands that show progress: …)' lists what the parser has."""
    import argparse
    import re

    from flexarm.cli import _parser

    def commands_with_quiet(parser, words=()):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    if sub.prog.split()[-1] == name:  # (an alias's parser is its command's)
                        yield from commands_with_quiet(sub, (*words, name))
        if any("--quiet" in a.option_strings for a in parser._actions):
            yield " ".join(words)

    readme = (DOCS.parent / "README.md").read_text(encoding="utf-8")
    listed = re.search(r"`--quiet` turns it off \(on the commands that\s+show progress: ([^)]*)\)", readme)
    assert listed, "README no longer says which commands take --quiet"
    words = re.sub(r"\s+", " ", listed.group(1)).replace(" and analyze's stability and tradeoff",
                                                          ", analyze stability, analyze tradeoff")
    assert sorted(w.strip() for w in words.split(",")) == sorted(set(commands_with_quiet(_parser())))
