"""docs/identification.md quotes the identification benchmark as the benchmark wrote it.

The cost and the full-size coverage cannot be re-measured in the suite (minutes of CPU, a shared machine):
``benchmarks/bench_identification.py --coverage --record`` writes its whole report, dated, into the page's
recorded block.  Checked here: the block is such a report (not a placeholder, not an edited excerpt) — its
header, the fit in this process and on workers with runs, CPU and wall time, the Jacobian, and the coverage
table of the three parameters over 20 seeds; and no placeholder is left on the page.  The estimates
and the suite's coverage the page quotes are checked by the tests that compute them
(test_identification_base_arm.py, test_identification_coverage.py).
"""

from __future__ import annotations

import re
from pathlib import Path

DOC = Path(__file__).resolve().parent.parent / "docs" / "identification.md"
BEGIN = re.compile(r"<!-- begin recorded bench-identification \(PYTHONPATH=src python3 "
                   r"benchmarks/bench_identification.py --coverage --record\) -->\n")
END = "<!-- end recorded bench-identification -->"


def _block() -> str:
    text = DOC.read_text(encoding="utf-8")
    m = BEGIN.search(text)
    assert m, "docs/identification.md has no recorded benchmark block"
    return text[m.end():text.index(END, m.end())]


def _coverage_rows(report: str) -> list:
    """(parameter, stated intervals holding the truth) of the coverage table: its counts column is "noise only /
    n + 1's shift / stated of 20", the median half-widths after it."""
    return re.findall(r"^\| `(arm\.\w+)` \|.*\| \d+ / \d+ / (\d+) of 20 \| [^|]+ \|$", report, flags=re.M)


def test_the_recorded_block_is_the_benchmarks_whole_report():
    block = _block()
    assert block.startswith("```\n") and block.endswith("```\n"), "the block is the report in a code fence"
    lines = block.splitlines()[1:-1]
    assert re.fullmatch(r"flexarm identification benchmark, \d{4}-\d\d-\d\d \d\d:\d\d UTC, .*", lines[0]), lines[0]
    assert lines[1].startswith("load average ")
    report = "\n".join(lines)
    assert "(1) 3-parameter fit to 10 s of base-run data (target <= 30 s CPU on two cores)" in report
    fits = re.findall(r"Jacobian in (.+?)\s*: +(\d+) runs .*?, +([\d.]+) s CPU, +([\d.]+) s wall", report)
    assert {f[0] for f in fits} >= {"this process", "2 local worker processes"}, fits
    assert "(2) one Jacobian (3 perturbed runs of the 10 s experiment)" in report
    assert "(3) full-size coverage: 20 seeds of (1)" in report
    rows = _coverage_rows(report)
    assert [r[0] for r in rows] == ["arm.EI", "arm.mp", "arm.damping_ratio"], rows


def test_the_page_has_no_placeholder_left():
    text = DOC.read_text(encoding="utf-8")
    assert "(not recorded yet)" not in text
    assert not re.findall(r"\b[A-Z]{3,}(?:_[A-Z]+)+\b", text), "a placeholder where a generated number belongs"


def test_the_page_names_the_parameters_whose_recorded_coverage_is_below_90_percent():
    rows = _coverage_rows(_block())
    below = [name for name, count in rows if int(count) < 18]
    text = DOC.read_text(encoding="utf-8")
    m = re.search(r"Below 90 % in the recorded run:\s+(.*?)\.\s", text, flags=re.S)
    if not below:
        assert m is None, "the page names parameters below 90 % that the recorded run does not have"
        return
    assert m, "the recorded coverage has parameters below 90 %: the page must name them"
    assert re.findall(r"`(arm\.\w+)`", m.group(1)) == below


def test_the_friction_replay_table_is_the_scripts_whole_report():
    # benchmarks/friction_replay.py --record writes it (docs/identification.md, "Friction and open-loop replay")
    text = DOC.read_text(encoding="utf-8")
    begin = ("<!-- begin recorded friction-replay (PYTHONPATH=src python3 benchmarks/friction_replay.py --record) "
             "-->\n")
    assert begin in text, "docs/identification.md has no recorded friction-replay block"
    block = text[text.index(begin) + len(begin):text.index("<!-- end recorded friction-replay -->")]
    assert re.match(r"friction replay, \d{4}-\d\d-\d\d \d\d:\d\d UTC \(benchmarks/friction_replay.py\)\n", block)
    rows = re.findall(r"^\| (.+?) \| ([\d.]+) \| ([\d.]+) \| .* \| (\d+) / (\d+) \| .* \| (\d+) \|$", block, flags=re.M)
    assert len(rows) == 20 and {r[2] for r in rows} == {"2", "1", "0.5", "0.2"}, rows
    assert re.search(r"^\(\d+ s CPU\)$", block, flags=re.M)
