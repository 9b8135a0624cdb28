"""docs/performance.md's "Case 1's step" shows the numbers flexarm.analysis.step_size computes now: the fastest
modes of the linearised case-1 closed loop, DOP853's stability limit for them, the steps DOP853 takes and the
energy of the fastest modes over the run (`python3 -m flexarm.analysis.step_size base-case1` prints them)."""

import math
import re
from pathlib import Path

import numpy as np

from flexarm.analysis.step_size import dop853_stability_function, dop853_stability_radius, markdown, step_study

DOC = Path(__file__).resolve().parent.parent / "docs" / "performance.md"


def test_dop853_stability_region_matches_the_method():
    # R(z) is exp(z) to 8th order near 0 (so the tableau is the 8th-order method) ...
    z = np.array([0.05, -0.05, 0.05j, 0.03 + 0.02j])
    assert np.allclose(dop853_stability_function(z), np.exp(z), rtol=0, atol=1e-14)
    # ... and the boundary found is where |R| crosses 1 on the ray
    for angle in (math.pi / 2, math.pi):
        rho = dop853_stability_radius(angle)
        e = np.exp(1j * angle)
        assert abs(dop853_stability_function(0.999 * rho * e)) <= 1.0 + 1e-12 < abs(dop853_stability_function(1.01 * rho * e))


#: How closely another machine's arithmetic reproduces a column of the steps table (relative).  The steps
#: SciPy's DOP853 takes follow its error estimate: a last-bit difference flips an accept/reject decision near
#: err = 1 now and then, and the step sequences part from there, so a window's count and its median step agree
#: to a fraction of a percent between machines (measured: AVX-512, AVX2, a generic kernel without FMA: counts
#: within 0.3 %, median h within 1 µs of ~150), its largest step (one step of the sequence) to a few percent
#: (up to 6 % measured).  About three times that; a change of the method (a tolerance ten times tighter: h × 10^-1/8,
#: 25 %) is beyond them.
STEP_TABLE_TOLERANCE = {"DOP853 steps": 0.01, "median h [µs]": 0.02, "largest h [µs]": 0.15,
                        "median h·\\|λ₁(start)\\|": 0.02, "median h·\\|λ₁(goal)\\|": 0.02}
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _agree(doc_cell: str, cell: str, rel: float) -> bool:
    """Whether a cell of the doc shows the number computed here: the same text, each number within ``rel`` of
    it or one unit of its last printed digit (a rounding that last bits tip)."""
    if NUMBER.sub("#", doc_cell) != NUMBER.sub("#", cell):
        return False
    for a, b in zip(NUMBER.findall(doc_cell), NUMBER.findall(cell)):
        mantissa = a.lower().split("e")[0]
        unit = 10.0 ** (-len(mantissa.split(".")[1]) if "." in mantissa else 0)
        unit *= 10.0 ** int(a.lower().split("e")[1]) if "e" in a.lower() else 1.0
        if abs(float(a) - float(b)) > max(rel * abs(float(b)), unit * (1 + 1e-9)):
            return False
    return True


def test_case1_step_tables_in_docs_are_current():
    text = DOC.read_text(encoding="utf-8")
    section = text[text.index("### Case 1's step"):]
    section = section[: section.index("\n#", 1)]
    quoted = [line for line in section.splitlines() if line.startswith(("|", "DOP853"))]
    lines = [line for line in markdown(step_study("base-case1")).splitlines() if line.startswith(("|", "DOP853"))]
    assert len(quoted) == len(lines), ("docs/performance.md's tables have another shape (rerun `python3 -m "
                                       "flexarm.analysis.step_size base-case1` and paste its tables):\n"
                                       + "\n".join(lines))
    stale, tolerance = [], {}
    for i, (doc_line, line) in enumerate(zip(quoted, lines)):
        if line.startswith("|---") or (i + 1 < len(lines) and lines[i + 1].startswith("|---")):  # a header
            if not line.startswith("|---"):
                tolerance = {k: STEP_TABLE_TOLERANCE.get(h.strip("| "), 0.0) for k, h in enumerate(line.split(" | "))}
            if doc_line != line:
                stale.append(line)
            continue
        cells, doc_cells = line.split(" | "), doc_line.split(" | ")
        if len(doc_cells) != len(cells) or not all(_agree(d, c, tolerance.get(k, 0.0))
                                                   for k, (d, c) in enumerate(zip(doc_cells, cells))):
            stale.append(f"{line}   (docs: {doc_line})")
    assert not stale, ("docs/performance.md is stale (rerun `python3 -m flexarm.analysis.step_size base-case1` "
                       "and paste its tables):\n" + "\n".join(stale))


def test_the_step_tables_check_catches_a_real_change():
    # the comparison above: a rounding the last bits tip passes, a count 2 % off or a changed label does not
    assert _agree("3410", "3404", 0.01) and _agree("0.67", "0.68", 0.0) and _agree("2.43e-05", "2.44e-05", 0.0)
    assert not _agree("3410", "3340", 0.01) and not _agree("0.67", "0.69", 0.0)
    assert not _agree("q11, v11, v12", "q21, w11, w12", 0.0) and not _agree("1.59e-03", "2.43e-05", 0.02)
