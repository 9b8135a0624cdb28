"""The fit's perturbed runs go through the sweep engine: local worker processes or a real Dask cluster on
127.0.0.1 give the same Jacobian, to the bit, as this process, and the same fit; the workers are gone after.

(The runs are the same compiled kernel on the same machine, so their results are identical wherever they run.)
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from flexarm.identification import identify
from flexarm.identification.experiment import Experiment
from flexarm.identification.runs import RunBatches
from flexarm.identification.solver import Problem
from flexarm.identification.spec import load_spec
from identification_ringdown import HELD, record_ringdown, ringdown_spec

HOLD = HELD + ["initial.q1=[0.001, 0.0]", "arm.damping_ratio=0.01"]
SPEC = ringdown_spec('"arm.EI" = { bounds = [500.0, 2000.0], start = 1100.0 }\n'
                     '"arm.damping_ratio" = { bounds = [0.0, 0.1], start = 0.012 }\n'
                     '"arm.mp" = { bounds = [0.0, 0.3], start = 0.08 }',
                     'strain_V = { column = "strain_V", unit = "1", noise = 1e-6 }', HOLD)
#: The same fit started near the truth (EI 1121.9, ζ 0.01, payload 0.07): the fits compared below are about where
#: the runs go, not about the way from a start, and a start this close needs fewer iterations of each.
NEAR = SPEC.replace("start = 1100.0", "start = 1130.0").replace("start = 0.012", "start = 0.0105") \
    .replace("start = 0.08", "start = 0.071")


def _children() -> set:
    """This process's child processes, less multiprocessing's own helpers (its resource tracker and fork
    server live as long as this process, whatever ran)."""
    me = os.getpid()
    out = set()
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if int((d / "stat").read_text().rsplit(")", 1)[1].split()[1]) != me:
                    continue
                command = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            except (OSError, ValueError, IndexError):
                continue
            if "multiprocessing.resource_tracker" not in command and "multiprocessing.forkserver" not in command:
                out.add(int(d.name))
    return out


@pytest.fixture(scope="module")
def tap(tmp_path_factory):
    folder = tmp_path_factory.mktemp("engines")
    record_ringdown(folder, HOLD, {"strain_V": {"noise": 1e-6}}, seed=5, t_end=1.0)
    (folder / "spec.toml").write_text(SPEC, encoding="utf-8")
    (folder / "near.toml").write_text(NEAR, encoding="utf-8")
    return folder


@pytest.fixture(scope="module")
def serial_jacobian(tap):
    """The Jacobian in this process, the reference of both engines' (computed once for the module)."""
    return _jacobian(tap, "serial")[0]


def _jacobian(folder, mode, **engine):
    spec = load_spec(folder / "spec.toml")
    experiment = Experiment(spec.experiments[0], spec.parameters, folder / f"work-{mode}-{len(engine)}",
                            initial="scenario")
    x = np.array([1100.0, 0.012, 0.08])
    with RunBatches(mode, **engine) as runs:
        problem = Problem([experiment], spec.parameters, runs, spec.options, parallel_jacobian=mode == "parallel")
        problem.scale = np.array([p.typical(v) for p, v in zip(spec.parameters, x)])
        J = problem.jacobian(x)
        described = runs.describe()
    return J, described


@pytest.mark.skipif(not hasattr(os, "fork"), reason="fork start")
def test_local_workers_give_the_jacobian_of_this_process_to_the_bit(tap, serial_jacobian):
    serial = serial_jacobian
    parallel, described = _jacobian(tap, "parallel", jobs=2)
    assert described["runs_on_workers"] == 3 and "local worker processes" in described["engine"]
    assert np.array_equal(serial, parallel)
    assert np.all(np.isfinite(serial)) and np.all(np.abs(serial).max(axis=0) > 0)
    assert not _children()  # the workers ended with the fit


@pytest.mark.skipif(not hasattr(os, "fork"), reason="fork start")
def test_the_callers_engine_gives_the_jacobian_of_this_process_and_is_closed_after(tap, serial_jacobian):
    """RunBatches(engine=...): an engine the caller made (and checked) runs the Jacobian's batch, started on it
    and closed after; identify(engine=...) refuses jobs or a scheduler beside it (which it would ignore)."""
    from flexarm.errors import ParameterError
    from flexarm.sweep import make_engine

    engine = make_engine(jobs=2)
    engine.check()
    given, described = _jacobian(tap, "parallel", engine=engine)
    assert described["runs_on_workers"] == 3 and "2 local worker processes" in described["engine"]
    assert np.array_equal(serial_jacobian, given)
    assert not _children()  # closed with the batches
    with pytest.raises(ParameterError, match=r"^jobs = 2 given with an engine: the engine's workers run the runs; "
                                             "give one or the other$"):
        identify(tap / "near.toml", engine=engine, jobs=2)


def test_a_dask_cluster_gives_the_same_jacobian(tap, serial_jacobian):
    pytest.importorskip("distributed")
    serial = serial_jacobian
    dask, described = _jacobian(tap, "parallel", scheduler="local:2")
    assert "Dask" in described["engine"] and described["runs_on_workers"] == 3
    assert np.array_equal(serial, dask)


def test_the_fit_on_local_workers_is_the_fit_in_this_process(tap):
    serial = identify(tap / "near.toml", jacobian="serial", initial="scenario")
    parallel = identify(tap / "near.toml", jacobian="parallel", jobs=2, initial="scenario")
    assert serial.values == parallel.values and serial.record["iterations"] >= 2  # a fit, not a stop at the start
    assert serial.record["runs"]["total"] == parallel.record["runs"]["total"]
    assert parallel.record["runs"]["on_workers"] > 0 and serial.record["runs"]["on_workers"] == 0
    assert not _children()
    # the report says where they went (it read '68 runs (0 on this process)' of the serial fit)
    from flexarm.identification.report import _where_runs

    assert _where_runs(serial.record["runs"]) == "all in this process"
    assert _where_runs(parallel.record["runs"]).startswith(f"{parallel.record['runs']['on_workers']} on 2 local worker")


def test_the_fits_runs_skip_the_metrics_and_nothing_else():
    """RunBatches' runs compute no metrics (the fit reads the results only): the same run without them is the run
    with them, column for column, to the bit."""
    from flexarm.analysis.metrics import MetricSettings
    from flexarm.scenarios import load_scenario
    from flexarm.sweep.worker import RunContext, run_task

    config = load_scenario("base", ["solver.t_end=0.2", "arm.damping_ratio=0.02"])
    with_metrics = run_task("a", config, RunContext(settings=MetricSettings().to_dict(), save_timeseries=True))
    without = run_task("b", config, RunContext(settings=None, save_timeseries=True))
    assert with_metrics[0]["status"] == without[0]["status"] == "completed"
    assert with_metrics[0]["metrics"] and without[0]["metrics"] == {}
    a, b = with_metrics[1], without[1]
    assert list(a.data) == list(b.data) and all(np.array_equal(a.data[k], b.data[k]) for k in a.data)
    assert RunBatches()._context.settings is None
