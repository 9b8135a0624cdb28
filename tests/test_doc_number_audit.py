"""The standard "numbers the docs quote are generated and checked by a script, never copied by hand" stays kept:
tools/doc_number_audit.py lists every number README.md and docs/**/*.md type outside generated blocks, code and
checked tables, and a result-like one (a measured time, a result's digits) that its reviewed allowlist does not
hold fails here.  A new number goes into a generated block (flexarm.reporting.doc_numbers) or a benchmark record;
a literal one (a parameter with many digits, the report's printed value) is accepted with
``python3 tools/doc_number_audit.py --accept`` and a reason in the commit message."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _audit():
    path = ROOT / "tools" / "doc_number_audit.py"
    spec = importlib.util.spec_from_file_location("_doc_number_audit", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


audit = _audit()


def test_no_doc_types_a_new_result_like_number():
    new = audit.new_numbers(audit.audit(), audit.read_allowlist())
    assert not new, ("numbers typed by hand in the docs (generate them: flexarm.reporting.doc_numbers, or a "
                     "benchmark record; or, if literal, `python3 tools/doc_number_audit.py --accept`):\n"
                     + "\n".join(f"{q.doc}:{q.line}: {q.text} ({q.cls}) in: {q.context[:120]}" for q in new))


def test_the_audit_sees_typed_numbers_and_only_those():
    text = ("# Section 5\n\nThe tip settles in 2.43 s with a peak of 12.5 mm; the run took 0.47 s of CPU.\n\n"
            "Set `solver.rtol = 1e-8` and r = 1 m.\n\n"
            "<!-- begin generated x (python3 -m flexarm.reporting.doc_numbers --write) -->\n"
            "It settles in 3.14 s.\n<!-- end generated x -->\n\n```python\nrun(t_end=10.5)\n```\n")
    quoted = audit.audit_text("docs/x.md", text)
    by_text = {q.text: q.cls for q in quoted}
    assert by_text["5"] == "reference"
    assert by_text["2.43"] == "result" and by_text["12.5"] == "result"
    assert by_text["0.47"] == "measurement"
    assert by_text["1e-8"] == "code" and by_text["1"] == "parameter"
    assert by_text["3.14"] == "generated" and "10.5" not in by_text  # a generated block, a code fence
    # reviewed once, a number passes; the same sentence with another number does not
    allowed = {"docs/x.md": audit.Counter(q.fingerprint for q in quoted)}
    assert audit.new_numbers(quoted, allowed) == []
    changed = audit.audit_text("docs/x.md", text.replace("2.43 s", "2.53 s"))
    assert [q.text for q in audit.new_numbers(changed, allowed)] == ["2.53"]
