"""Every number the README and docs/*.md quote from a run or a design is generated and current
(flexarm.reporting.doc_numbers): the blocks in the documents equal the regenerated ones, each printed number
within one unit of its last digit of the value the code computes now, and the statements around the numbers
still true."""

from pathlib import Path

import pytest

from flexarm.reporting import doc_numbers as dn

ROOT = Path(__file__).resolve().parent.parent


def test_every_generated_block_in_the_docs_is_current(tmp_path):
    context = dn.Context(tmp_path)  # the comparison's 25 runs, in this process, records in tmp_path
    seen, problems = set(), []
    for doc in dn.DOCUMENTS:
        text = (ROOT / doc).read_text(encoding="utf-8")
        names = [name for name, _, _ in dn.blocks_in(text, dn.COMMAND)]  # (a benchmark's blocks are its own)
        assert names, f"{doc} has no generated block"
        seen |= set(names)
        problems += [f"{doc}: {p}" for p in dn.check_text(text, context)]
    assert not problems, ("stale numbers (regenerate with `python3 -m flexarm.reporting.doc_numbers --write`):\n"
                          + "\n".join(problems))
    assert seen == set(dn.BLOCKS), f"blocks no document shows: {sorted(set(dn.BLOCKS) - seen)}"


def test_a_number_more_than_one_printed_unit_off_or_changed_text_is_stale():
    segments = dn.fill("the tip settles in {t:s3} s (peak {p:.1f} mm, {n} runs)", t=2.4349, p=50.66, n="25")
    assert dn.render(segments) == "the tip settles in 2.43 s (peak 50.7 mm, 25 runs)"
    ok = ["the tip settles in 2.43 s (peak 50.7 mm, 25 runs)",
          "the tip settles in 2.44 s (peak 50.6 mm, 25 runs)",  # a rounding flip on another CPU: one unit
          "the tip settles\nin 2.43 s (peak 50.7 mm,\n25 runs)"]  # wrapped differently
    for text in ok:
        assert dn.compare(segments, text) == [], text
    stale = dn.compare(segments, "the tip settles in 2.63 s (peak 50.7 mm, 25 runs)")
    assert len(stale) == 1 and stale[0].startswith("2.63 is stale")
    assert dn.compare(segments, "the tip settles in 2.43 s (peak 50.7 mm, 26 runs)")  # counts are exact text
    assert dn.compare(segments, "the tip settles first in 2.43 s (peak 50.7 mm, 25 runs)")


def test_a_statement_that_stops_being_true_stops_the_generation():
    with pytest.raises(dn.StaleClaim, match="LQR settles the tip first"):
        dn.claim(False, "LQR settles the tip first")


def test_write_then_check_round_trips(tmp_path):
    text = ("intro\n<!-- begin generated shaper-sensitivity (python3 -m flexarm.reporting.doc_numbers --write) -->\n"
            "old text 9.9 %\n<!-- end generated shaper-sensitivity -->\nend\n")
    context = dn.Context(tmp_path)
    assert dn.check_text(text, context)
    new = dn.write_text(text, context)
    assert new.startswith("intro\n") and new.endswith("<!-- end generated shaper-sensitivity -->\nend\n")
    assert "ZV tolerates ±3.2 %" in new and dn.check_text(new, context) == []


def test_the_generated_blocks_markers_are_not_shown_in_a_report():
    # report.html embeds the docs it cites (flexarm.presentation.documents): the markers are HTML comments, unseen
    from flexarm.presentation.documents import _texts, document_text, markdown_sections

    section = markdown_sections(document_text("controllers"), "docs/controllers.md", "doc-controllers")
    texts = list(_texts(section))
    assert not any("(python3 -m flexarm.reporting.doc_numbers --write) -->" in t for t in texts)
    assert any("LQR has the best worst case" in t for t in texts)


def test_a_block_another_script_writes_is_left_to_it():
    # docs/identification.md holds blocks a benchmark script writes (no command, or its own): not this module's
    text = ("<!-- begin generated coverage -->\nrecorded 1.23\n<!-- end generated coverage -->\n"
            f"<!-- begin generated shaper-sensitivity ({dn.COMMAND}) -->\nold\n<!-- end generated shaper-sensitivity -->\n")
    assert [name for name, _, _ in dn.blocks_in(text, dn.COMMAND)] == ["shaper-sensitivity"]
    assert {name for name, _, _ in dn.blocks_in(text)} == {"coverage", "shaper-sensitivity"}
    new = dn.write_text(text, dn.Context())
    assert "recorded 1.23" in new and "old" not in new  # the other script's block untouched


def test_a_power_of_ten_prints_unpadded_and_is_checked_within_a_unit():
    segments = dn.fill("area {a:E2} m²", a=4.7583e-4)
    assert dn.render(segments) == "area 4.76e-4 m²"
    assert dn.compare(segments, "area 4.75e-4 m²") == []  # within one unit of the last digit
    assert dn.compare(segments, "area 4.86e-4 m²")
