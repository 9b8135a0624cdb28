"""Parameter sweeps: many runs of one scenario (or any list of configurations), in parallel, resumably.

One entry point, :func:`run_sweep`, for a :class:`Sweep` (a grid, zipped lists, explicit points, ranges
or drawn samples over a scenario; TOML ``[sweep]`` table or command-line options), and its sibling
:func:`run_configs` for an arbitrary list of ``(label, RunConfig)`` pairs.  Both run through the same
executor, engines and record, so "parallel, resumable, as a sweep" means the same thing for both::

    from flexarm.sweep import Sweep, run_sweep, load_sweep
    outcome = run_sweep(Sweep("base", grid={"arm.EI": [500.0, 1121.9]}, overrides=["solver.t_end=5"]),
                        "results/ei", jobs=2)                      # or scheduler="tcp://host:8786" / "local:4"
    ds = load_sweep("results/ei")                                  # xarray Dataset, dims ("arm_EI",)

**Running many controllers against perturbed arms** (what ``flexarm compare`` builds on)::

    from flexarm.sweep import run_configs
    pairs = [({"controller": name, "arm": k}, config_for(name, arm_k)) for name in controllers
             for k, arm_k in enumerate(arms)]
    outcome = run_configs(pairs, "results/compare", scheduler=None, jobs=None)   # same options as run_sweep
    outcome.records            # run_id -> record (status, error, metrics)
    # DIR/metrics.csv: point, run_id, controller, arm, status, error, metrics...; DIR/sweep.nc: dimension "case"

A label is a string (a ``label`` column) or a dict of columns.  Each distinct configuration (by its
fingerprint :func:`run_id`) runs once; re-running the same call into the same folder reuses every
finished run, so an interrupted comparison resumes with nothing lost and nothing repeated.  The runs must
take the report's servo or any controller :func:`flexarm.runner.run` builds from the configuration
(``runner.run(config)``); the labels are only names, the configuration is what runs.

The subpackage, one concept per module:

=======================  ==================================================================================
:mod:`.spec`             the spec: grid, zip, points, ranges, samples; validation; run ids; TOML
:mod:`.values`           option and TOML values: ``--grid``, ``--range``, literals
:mod:`.loading`          :func:`~.loading.load_sweep`: a spec file or a results folder
:mod:`.sampling`         random and Latin-hypercube samples from per-parameter distributions
:mod:`.plan`             the resolved points of a spec or of a configuration list, and their shape
:mod:`.record`           the resumable record (``records.jsonl``, ``sweep.json``, the folder lock): the
                         source of truth of a results folder
:mod:`.worker`           what a run is (:func:`~.worker.run_task`), how a worker gets ready (kernel loaded
                         once, dies with its parent)
:mod:`.engine`           the engine interface; in-process engine
:mod:`.engine_choice`    :func:`~.engine_choice.make_engine`: the engine of ``--scheduler`` and ``--jobs``;
                         :func:`~.engine_choice.checked_engine`: a study's engine, the caller's or made, checked
:mod:`.pool`             local worker processes (the default)
:mod:`.dask_engine`      a Dask cluster: ``LocalCluster`` or a running scheduler (``dask`` extra)
:mod:`.execution`        the executor: batches, retries, interrupts, the order of the final writes
:mod:`.tables`           ``metrics.csv`` and ``metrics.json``
:mod:`.dataset`          the N-dimensional :class:`xarray.Dataset`, ``sweep.nc`` (``data`` extra)
:mod:`.summary`          statistics and distribution figure of a sampled study
=======================  ==================================================================================

A results folder::

    DIR/records.jsonl       the record: one line per finished run (the source of truth); with save_timeseries
                            also a line announcing each run folder's save, before it (no run_id)
    DIR/sweep.json          the plan (spec, points, run ids), versions, state ("running", "interrupted",
                            "finished") and counts
    DIR/metrics.csv         one row per point: point, run_id, swept variables, status, error, metrics
    DIR/metrics.json        the columns of metrics.csv with unit and description
    DIR/sweep.nc            the N-dimensional dataset (with the ``data`` extra)
    DIR/summary.csv, summary.json, distributions.png   sampled studies
    DIR/runs/<id>/timeseries.csv, run.json   each run's time series (with save_timeseries=True)

Nothing heavy is imported here: Dask and xarray only when an engine or the dataset needs them.
"""

from __future__ import annotations

from .engine_choice import check_engine_options, checked_engine, default_jobs, make_engine
from .execution import SweepInterrupted, SweepOutcome, check_batch, execute, run_configs, run_sweep
from .plan import Plan
from .record import read_config, read_records, sweep_state
from .sampling import SampleSpec, parse_sample_option
from .spec import (
    DERIVED_VARIABLES,
    Sweep,
    SweepError,
    SweepPoint,
    load_spec,
    run_id,
    tomllib,
)
from .loading import load_sweep
from .values import parse_grid_option, parse_range_option
from .tables import read_metrics_csv, write_tables
from .worker import RunTimeout


def load_dataset(directory):
    """The N-dimensional :class:`xarray.Dataset` of a results folder (:func:`flexarm.sweep.dataset.load_dataset`)."""
    from .dataset import load_dataset as load

    return load(directory)


__all__ = [
    "DERIVED_VARIABLES",
    "Plan",
    "RunTimeout",
    "SampleSpec",
    "Sweep",
    "SweepError",
    "SweepInterrupted",
    "SweepOutcome",
    "SweepPoint",
    "check_batch",
    "check_engine_options",
    "checked_engine",
    "default_jobs",
    "execute",
    "load_dataset",
    "load_spec",
    "load_sweep",
    "make_engine",
    "parse_grid_option",
    "parse_range_option",
    "parse_sample_option",
    "read_config",
    "read_metrics_csv",
    "read_records",
    "run_configs",
    "run_id",
    "run_sweep",
    "sweep_state",
    "tomllib",
    "write_tables",
]
