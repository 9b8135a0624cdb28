"""A sweep on a real local Dask cluster (``--scheduler local:2``: a scheduler and two worker processes on
127.0.0.1, torn down at the end) serves Dask's dashboard on 127.0.0.1, and its tasks are named after what
they run: the scenario (the key prefix the dashboard groups them by) and the points (asked of the scheduler's
task stream before the cluster closes)."""

import io
import re
import sys
import urllib.request

import pytest

from flexarm.sweep import Sweep, run_sweep
from flexarm.sweep.engine_choice import make_engine

distributed = pytest.importorskip("distributed")
pytest.importorskip("bokeh")  # the dashboard (the dask extra brings it)
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="local worker processes")

# 4 points of the rigid arm, short runs, two per task: two named tasks at least
SWEEP = Sweep(scenario="rigid", overrides=["solver.t_end=0.5"], grid={"arm.mp": [0.1, 0.2, 0.3, 0.4]})


def test_a_local_cluster_serves_the_dashboard_and_names_its_tasks_after_the_scenario_and_points(tmp_path):
    from dask.utils import key_split

    engine = make_engine("local:2")
    assert type(engine).__name__ == "DaskEngine" and engine.dashboard
    engine.connect_timeout = 60.0  # the shared machine may be slow to start two workers
    seen: dict = {}
    start, close = engine.start, engine.close

    def start_and_record_the_task_stream(representatives, runs, context):
        start(representatives, runs, context)
        engine.client.get_task_stream()  # installs the scheduler's task-stream plugin before any task runs

    def ask_the_scheduler_then_close(cancel=False):
        if engine.client is not None and not seen:
            seen["link"] = engine.dashboard_link
            with urllib.request.urlopen(seen["link"], timeout=20) as page:  # 127.0.0.1 only
                seen["status"], seen["page"] = page.status, page.read().decode("utf-8", "replace")
            seen["keys"] = [t["key"] for t in engine.client.get_task_stream()]
            seen["prefixes"] = engine.client.run_on_scheduler(
                lambda dask_scheduler: sorted(dask_scheduler.task_prefixes))
            seen["worker_config"] = engine.client.run(_background_settings)
        close(cancel)

    engine.start, engine.close = start_and_record_the_task_stream, ask_the_scheduler_then_close
    stream = io.StringIO()
    try:
        outcome = run_sweep(SWEEP, tmp_path / "sweep", engine=engine, batch=2, stream=stream)
    finally:
        close(cancel=True)  # torn down even when the sweep failed (a second close is a no-op)
    assert outcome.computed == 4 and outcome.failed == 0
    # the dashboard: on this machine, said on the terminal and in the outcome, and serving its page
    assert re.fullmatch(r"http://127\.0\.0\.1:\d+/status", seen["link"]), seen["link"]
    assert f"flexarm: Dask dashboard: {seen['link']}" in stream.getvalue()
    assert seen["link"] in outcome.engine
    assert seen["status"] == 200 and "Dask" in seen["page"]
    # the tasks: grouped under the scenario, each naming its points with their values
    runs = [k for k in seen["keys"] if "rigid" in str(k)]
    assert len(runs) == 2, seen["keys"]
    assert {key_split(k) for k in runs} == {"run rigid"} and "run rigid" in seen["prefixes"]
    assert sorted(k.split(": ", 1)[1] for k in runs) == ["rigid points 0-1 (2 runs)", "rigid points 2-3 (2 runs)"]
    # the workers run with flexarm's slower background intervals (LOCAL_CLUSTER_CONFIG): no profiler, 1 s ticks
    from flexarm.sweep.dask_engine import LOCAL_CLUSTER_CONFIG

    assert len(seen["worker_config"]) == 2
    for settings in seen["worker_config"].values():
        assert settings == {k: LOCAL_CLUSTER_CONFIG[k] for k in settings}, settings


def _background_settings() -> dict:
    import dask.config

    keys = ("distributed.worker.profile.enabled", "distributed.admin.tick.interval",
            "distributed.worker.memory.monitor-interval")
    return {k: dask.config.get(k) for k in keys}


def test_the_users_dask_settings_win_over_flexarms_background_intervals(monkeypatch):
    import dask.config

    from flexarm.sweep.dask_engine import LOCAL_CLUSTER_CONFIG, local_cluster_config

    for name in [n for n in __import__("os").environ if n.startswith("DASK_")]:
        monkeypatch.delenv(name)
    assert local_cluster_config() == LOCAL_CLUSTER_CONFIG  # Dask's defaults here: all of flexarm's apply
    # the profiler asked for by an environment variable (at Dask's default value), the tick in this process
    monkeypatch.setenv("DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED", "True")
    with dask.config.set({"distributed.admin.tick.interval": "50ms"}):
        left = local_cluster_config()
    assert "distributed.admin.tick.interval" not in left and "distributed.worker.profile.enabled" not in left
    assert left["distributed.worker.memory.monitor-interval"] == "1s"


def test_a_batch_of_one_point_names_its_values():
    from flexarm.sweep.dask_engine import task_key
    from flexarm.sweep.plan import Plan

    plan = Plan.from_sweep(Sweep(scenario="base-g0", grid={"arm.EI": [600.0, 900.0]}))
    name = plan.batch_name(plan.points[1:])
    assert name == "base-g0 point 1 (arm.EI=900.0)"
    key = task_key(name, "0a1b2c3d", 7)
    from dask.utils import key_split

    assert key == "run base_g0-0a1b2c3d-7: base-g0 point 1 (arm.EI=900.0)" and key_split(key) == "run base_g0"
    assert plan.batch_name([plan.points[1], plan.points[0]]) == "base-g0 points 1, 0 (2 runs)"


def test_no_dashboard_starts_the_local_cluster_without_it(tmp_path, capsys):
    """``flexarm sweep --scheduler local:1 --no-dashboard``: a real one-worker LocalCluster, no dashboard said or
    served (the option saves bokeh's import and server, ~0.7 s of CPU)."""
    import json

    from flexarm.cli import main
    from flexarm.sweep.engine_choice import make_engine

    assert make_engine("local:1", dashboard=False).dashboard is False
    out = tmp_path / "nodash"
    assert main(["sweep", "rigid", "--grid", "arm.mp=0.1,0.2", "--set", "solver.t_end=0.5", "--scheduler", "local:1",
                 "--no-dashboard", "--connect-timeout", "60", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "Dask dashboard" not in err, err
    engine = json.loads((out / "sweep.json").read_text())["outcome"]["engine"]
    assert "local Dask cluster" in engine and "dashboard" not in engine, engine
