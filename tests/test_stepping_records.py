"""The dated records docs/stepping.md shows are what their scripts wrote: the training example's run (a block of
docs/stepping.md) and the stepping benchmark's report (benchmarks/records/bench_stepping.md).  Each record keeps
its measurements beside its text; the text must be what the script renders of them, so no figure in it can be
edited by hand or left over from another run.  Nothing is rerun here (the training takes ~30 s CPU, the
benchmark minutes): the records are dated, machine-dependent measurements, not numbers the docs regenerate."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _script(path: Path):
    spec = importlib.util.spec_from_file_location(f"_record_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_the_recorded_training_run_is_the_examples_output():
    example = _script(ROOT / "examples" / "train_settle_cem.py")
    text = (ROOT / "docs" / "stepping.md").read_text(encoding="utf-8")
    rendered, data = example.recorded_block(text)
    assert rendered == example.render_record(data)
    assert {k: data[k] for k in example.DEFAULTS} == example.DEFAULTS  # a run of the example's own budget
    assert data["damped"]["residual_rms_tip"] < data["servo"]["residual_rms_tip"]  # what the docs say it shows


def test_the_speed_record_is_the_benchmarks_report():
    pytest.importorskip("gymnasium")
    bench = _script(ROOT / "benchmarks" / "bench_stepping.py")
    report, data = bench.read_record(bench.RECORD.read_text(encoding="utf-8"))
    assert report == bench.render(data)
    assert data["date"] in bench.RECORD.read_text(encoding="utf-8").split("```text", 1)[0]  # dated in its heading
    # what docs/stepping.md says of the record ("The environments' accuracy", "Fixed steps"): at the environments'
    # default tolerance the tip within 1e-7 m of the tight reference over whole episodes, the fixed steps not; batching
    # far from the goal of 10x
    default = f"rtol={data['env_tolerance'][0]:.0e}, atol={data['env_tolerance'][1]:.0e}"
    accuracy = data["accuracy"]
    assert all(case[default]["error"] < 1e-7 for case in accuracy.values()), accuracy
    assert max(case["fixed_substeps=1"]["error"] for case in accuracy.values()) > 1e-6  # nothing checks it
    assert all(data["env"][f"{mode}: uniform random"][0] / data["vector"][mode][0] < 10 for mode in data["vector"])
