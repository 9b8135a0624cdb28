"""``flexarm validate``: writes its figures and JSON, prints the numbers with --json.

The studies (``flexarm.validation.report.compute``, ~8 s of CPU) are computed once for the file, with the
arguments the command passes; each test runs the command on them, the tests of its ``--json`` output on one run."""

import contextlib
import copy
import io
import json
from pathlib import Path

import pytest

from flexarm.cli import main
from flexarm.validation import report

# what the figures are is checked here, not their pixels or size (tests/conftest.py: coarse_figures)
pytestmark = pytest.mark.usefixtures("coarse_figures")


ARGS = ["validate", "--quick", "--max-n", "1"]


@pytest.fixture(scope="module")
def computed():
    return report.compute(quick=True, max_n=1)


def _answered_from(computed, monkeypatch) -> list:
    """report.compute as the command calls it, answered from the file's computation (a copy, with the
    rotating-cantilever comparison recomputed: a test may change its reference table); returns its calls."""
    calls = []

    def compute(**kwargs):
        calls.append(kwargs)
        assert kwargs.get("quick") is True and kwargs.get("max_n") == 1, kwargs
        results = copy.deepcopy(computed)
        results["rotating"]["comparison"] = rotating.comparison()
        return results

    from flexarm.validation import rotating

    monkeypatch.setattr(report, "compute", compute)
    return calls


@pytest.fixture
def studies(computed, monkeypatch):
    return _answered_from(computed, monkeypatch)


@pytest.fixture(scope="module")
def json_run(computed, tmp_path_factory):
    """``flexarm validate --quick --max-n 1 --out DIR --json`` run once for the tests that read what it writes and
    prints (its six figures drawn once, not once per test): (DIR, exit status, stdout, report.compute's calls)."""
    out = tmp_path_factory.mktemp("validate") / "val"
    printed = io.StringIO()
    with pytest.MonkeyPatch.context() as patch:
        calls = _answered_from(computed, patch)
        with contextlib.redirect_stdout(printed):
            code = main([*ARGS, "--out", str(out), "--json"])
    return out, code, printed.getvalue(), calls


def test_validate_writes_figures_and_prints_json(json_run):
    out, code, printed, calls = json_run
    assert code == 0
    assert len(calls) == 1
    data = json.loads(printed)
    for name in ("fem_convergence.png", "assumed_modes_error.png", "payload_error.png", "rotating_beam.png",
                 "base_run_vs_n.png", "base_run_change.png", "validation.json"):
        assert (out / name).stat().st_size > 0
    assert json.loads((out / "validation.json").read_text()) == data
    # the numbers are the physics: upper bounds of the exact frequencies, the published table reproduced
    for d in data["frequencies"]["lengths"].values():
        assert all(e > 0 for errs in d["assumed_modes_error"].values() for e in errs)
    assert max(abs(e) for e in data["rotating"]["comparison"]["fem_error"]) < 3e-5
    assert data["base_run"]["n"] == [1]


def test_validate_rejects_a_bad_mode_count(capsys):
    assert main(["validate", "--max-n", "0"]) == 2
    assert "--max-n" in capsys.readouterr().err


def test_validate_prints_each_check_with_tolerance_and_fails_with_exit_3(tmp_path, capsys, monkeypatch, studies):
    """A wrong reference value (the published table's first entry 1 % off) makes its check fail: FAIL with
    the number and the tolerance, every other check PASS, exit status 3, the outputs still written."""
    from flexarm.validation import rotating

    table = dict(rotating.PUBLISHED_FLAPWISE_FIRST)
    first = min(table)
    table[first] *= 1.01
    monkeypatch.setattr(rotating, "PUBLISHED_FLAPWISE_FIRST", table)
    out = tmp_path / "val"
    assert main([*ARGS, "--out", str(out)]) == 3
    captured = capsys.readouterr()
    lines = [line.strip() for line in captured.out.splitlines() if line.strip().startswith(("PASS", "FAIL"))]
    failed = [line for line in lines if line.startswith("FAIL")]
    assert len(failed) == 2 and all("published table" in line for line in failed), lines
    assert "(tolerance <= 3e-05)" in failed[0] and "(tolerance <= 0.001)" in failed[1]
    assert len(lines) >= 10 and all("(tolerance" in line for line in lines)
    assert "validation check(s) failed" in captured.err and "Traceback" not in captured.err
    record = json.loads((out / "validation.json").read_text())
    assert [c["passed"] for c in record["checks"]].count(False) == 2
    # and the figures, as on a pass: every file it says it wrote is there, the figures with validation.json
    wrote = [line.split("wrote ", 1)[1].strip() for line in captured.out.splitlines()
             if line.strip().startswith("wrote ")]
    assert {Path(p).parent for p in wrote} == {out} and all(Path(p).is_file() for p in wrote)
    assert sorted(Path(p).suffix for p in wrote).count(".png") == len(wrote) - 1 >= 4


def test_validation_json_gives_hz_beside_every_frequency_in_rad_s(json_run):
    """Hz beside rad/s where people read frequencies: each rad/s entry has a ``<name>_hz`` sibling equal to
    ω/2π, and ``units`` says which entries are rad/s and which the published table's non-dimensional λ."""
    import math

    _, code, printed, _ = json_run
    assert code == 0
    data = json.loads(printed)

    def same(w, f):
        if isinstance(w, list):
            assert len(w) == len(f) and all(same(a, b) for a, b in zip(w, f))
            return True
        assert (w is None and f is None) or f == pytest.approx(w / (2 * math.pi), rel=1e-15), (w, f)
        return True

    lengths = data["frequencies"]["lengths"]
    assert lengths and all(same(d["exact"], d["exact_hz"]) and same(d["fem"], d["fem_hz"]) for d in lengths.values())
    assert all(same(d["assumed_modes"][n], d["assumed_modes_hz"][n]) for d in lengths.values() for n in d["assumed_modes"])
    rows = data["rotating"]["arm_spinning"]["rows"] + data["gravity"]["rows"]
    names = [k for row in rows for k in row if f"{k}_hz" in row]
    assert {"flexarm_V", "fem_flapwise", "fem_in_plane", "flexarm_report", "fem_compression"} <= set(names)
    assert all(same(row[k], row[f"{k}_hz"]) for row in rows for k in list(row) if f"{k}_hz" in row)
    assert not [k for k in data["rotating"]["comparison"] if k.endswith("_hz")]  # λ, not rad/s: no Hz
    assert any("non-dimensional" in v for v in data["units"].values()) and "tip_V" in data["base_run"]["units"]


def test_a_ctrl_c_between_two_figures_leaves_no_part_of_the_set(tmp_path, monkeypatch, capsys, studies):
    # SIGINT right after the first figure: it stood in the folder without the other five and validation.json (in a
    # folder validated before, beside the earlier validation's figures and numbers); now the folder holds none
    import flexarm.presentation.figures as figures
    from ctrl_c import ctrl_c_after, named

    out = tmp_path / "val"
    ctrl_c_after(monkeypatch, figures, "atomic_write_bytes", named("fem_convergence.png"))
    assert main([*ARGS, "--out", str(out)]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("flexarm: interrupted")
    assert not out.exists() or list(out.iterdir()) == []  # (no figure, no validation.json, no temporary file)


def test_a_figure_of_the_users_in_a_folder_validated_before_is_refused_before_any_work(json_run, tmp_path, capsys,
                                                                                       studies):
    # the folder's record (.flexarm-validate.json) lists each file's SHA-256: a picture of the user's saved as
    # fem_convergence.png is not the one flexarm wrote, so it is never overwritten (the folder's marks alone
    # let it be), and the studies are not computed to be told so
    import shutil

    out = tmp_path / "val"
    shutil.copytree(json_run[0], out)
    (out / "fem_convergence.png").write_bytes(b"the user's picture")
    assert main([*ARGS, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "'fem_convergence.png' there is not a file flexarm can tell it wrote" in err and err.count("\n") == 1
    assert (out / "fem_convergence.png").read_bytes() == b"the user's picture" and studies == []
