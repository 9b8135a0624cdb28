"""Generated blocks of docs/identification.md: checked by the tests that compute them, and written by them on
request (``FLEXARM_WRITE_DOCS=1 python3 -m pytest -n 0 tests/test_identification_base_arm.py
tests/test_identification_coverage.py``), so that no number on the page is copied by hand."""

from __future__ import annotations

import os
from pathlib import Path

DOC = Path(__file__).resolve().parent.parent / "docs" / "identification.md"


def check_or_write(name: str, text: str) -> None:
    """The page's block ``name`` (between ``<!-- begin generated NAME -->`` and ``<!-- end generated NAME -->``)
    is ``text``; with FLEXARM_WRITE_DOCS=1 it is made so."""
    from flexarm.fileio import atomic_write_text

    doc = DOC.read_text(encoding="utf-8")
    begin, end = f"<!-- begin generated {name} -->\n", f"<!-- end generated {name} -->"
    assert begin in doc and end in doc, f"docs/identification.md has no generated block {name!r}"
    i, j = doc.index(begin) + len(begin), doc.index(end)
    body = text.strip("\n") + "\n"
    if os.environ.get("FLEXARM_WRITE_DOCS") == "1":
        atomic_write_text(DOC, doc[:i] + body + doc[j:])
        return
    assert doc[i:j] == body, (f"docs/identification.md's block {name!r} is stale: FLEXARM_WRITE_DOCS=1 python3 -m "
                              f"pytest -n 0 {os.environ.get('PYTEST_CURRENT_TEST', '').split('::')[0]} writes\n"
                              + body)
