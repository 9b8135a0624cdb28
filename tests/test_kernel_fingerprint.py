"""The compiled kernel keeps its answers: every restructuring or speed-up of flexarm.compiled reproduces the
results the kernel gave before it was restructured (tests/data/kernel_fingerprint.npz, written by
tests/data/make_kernel_fingerprint.py from the old kernel) to 1e-12 of each column's peak, with the same steps,
right-hand-side evaluations and events.  The floating-point operations of the equations, the solve, the drive
logic, the servo and DOP853 are meant to be the same ones in the same order, so in practice the match is exact.
"""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")

DATA = Path(__file__).with_name("data")
sys.path.insert(0, str(DATA))
from make_kernel_fingerprint import PATH, RUNS, compute, summary

FINGERPRINT = np.load(PATH)
META = json.loads(str(FINGERPRINT["meta"]))


@pytest.mark.parametrize("name", sorted(RUNS))
def test_compiled_results_equal_the_stored_fingerprint(name):
    res = compute(name)
    want = META[name]
    got = summary(res)
    for key in ("status", "steps", "rhs_evaluations", "rejected_steps"):
        assert got[key] == want[key], key
    missing = [c for c in want["columns"] if c not in got["columns"]]
    assert not missing, missing  # (columns added since, e.g. the tip position, are not the kernel's answers)
    assert got["final_time"] == pytest.approx(want["final_time"], rel=1e-12, abs=0)
    assert [k for k, _ in got["events"]] == [k for k, _ in want["events"]]
    for (_, a), (_, b) in zip(got["events"], want["events"]):
        assert a == pytest.approx(b, rel=1e-12, abs=1e-12)
    worst = {}
    for column in want["columns"]:
        ref = FINGERPRINT[f"{name}/{column}"]
        value = np.asarray(res[column], dtype=float)
        assert value.shape == ref.shape, column
        scale = max(float(np.max(np.abs(ref))), 1e-300)
        worst[column] = float(np.max(np.abs(value - ref))) / scale if ref.size else 0.0
    column = max(worst, key=worst.get)
    assert worst[column] <= 1e-12, (column, worst[column])
