"""Generated blocks of docs/identification.md: checked by the tests that compute them, and written by them on
request (``FLEXARM_WRITE_DOCS=1 python3 -m pytest -n 0 tests/test_identification_base_arm.py``, and
``FLEXARM_COVERAGE=full FLEXARM_WRITE_DOCS=1 python3 -m pytest -n 0 tests/test_identification_coverage.py``, which
fits every seed and rewrites the coverage record too), so that no number on the page is copied by hand."""

from __future__ import annotations

import os
import re
from pathlib import Path

DOC = Path(__file__).resolve().parent.parent / "docs" / "identification.md"


NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _last_digit(number: str) -> float:
    """One unit of the last digit ``number`` prints ("1049.5": 0.1, "2.4e-05": 1e-06)."""
    mantissa, _, exponent = number.lower().partition("e")
    unit = 10.0 ** -len(mantissa.partition(".")[2])
    return unit * 10.0 ** int(exponent or 0)


def rounded_alike(quoted: str, text: str) -> bool:
    """Whether ``quoted`` is ``text`` up to a rounding that another machine's last bits tip: the same words and
    layout, and each number within one unit of its last printed digit.  For a block that prints only what the
    method determines (an estimate to its standard error's first digit), so that the bits below that digit,
    which differ between CPUs, can change a printed digit by at most one."""
    if NUMBER.sub("#", quoted) != NUMBER.sub("#", text):
        return False
    return all(abs(float(a) - float(b)) <= _last_digit(a) * (1 + 1e-9)
               for a, b in zip(NUMBER.findall(quoted), NUMBER.findall(text)))


def check_or_write(name: str, text: str, agree=None) -> None:
    """The page's block ``name`` (between ``<!-- begin generated NAME -->`` and ``<!-- end generated NAME -->``)
    is ``text`` (or, with ``agree``, ``agree(quoted, text)`` holds, e.g. :func:`rounded_alike`); with
    FLEXARM_WRITE_DOCS=1 it is made so."""
    from flexarm.fileio import atomic_write_text

    doc = DOC.read_text(encoding="utf-8")
    begin, end = f"<!-- begin generated {name} -->\n", f"<!-- end generated {name} -->"
    assert begin in doc and end in doc, f"docs/identification.md has no generated block {name!r}"
    i, j = doc.index(begin) + len(begin), doc.index(end)
    body = text.strip("\n") + "\n"
    if os.environ.get("FLEXARM_WRITE_DOCS") == "1":
        atomic_write_text(DOC, doc[:i] + body + doc[j:])
        return
    assert (doc[i:j] == body if agree is None else agree(doc[i:j], body)), (f"docs/identification.md's block {name!r} is stale: FLEXARM_WRITE_DOCS=1 python3 -m "
                              f"pytest -n 0 {os.environ.get('PYTEST_CURRENT_TEST', '').split('::')[0]} writes\n"
                              + body)
