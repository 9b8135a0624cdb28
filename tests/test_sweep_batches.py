"""How the executor cuts a sweep into batches (flexarm.sweep.execution.batch_size): few tasks where a task is
dear (a Dask task costs ~11 ms of CPU), and workers that still finish together.

No engine is started: the batches are replayed against two simulated workers that take the next batch when they
are free, with runs whose cost varies threefold across the sweep (as a stiffer beam or a faster servo does)."""

import math

import pytest

from flexarm.sweep.execution import MAX_BATCH, TASK_COST_SHARE, batch_size

RUN_S = 0.055  # CPU s of one 10-s base run (the speed target's 100-run sweep)
DASK = dict(task_seconds=1.0, task_cost_s=0.011)  # DaskEngine's task_seconds and task_cost_s
POOL = dict(task_seconds=0.25, task_cost_s=0.0)


def batches(n: int, workers: int, probes: int, **engine) -> list[int]:
    """Batch sizes of an n-run sweep: ``probes`` one-run batches while a run's cost is unknown, then batch_size."""
    sizes, left = [1] * probes, n - probes
    while left:
        sizes.append(batch_size(RUN_S, left, workers, **engine))
        left -= sizes[-1]
    return sizes


def makespan(sizes: list[int], costs: list[float], workers: int) -> tuple[float, float]:
    """(time the last worker finishes, the ideal total / workers) when each free worker takes the next batch."""
    free, k = [0.0] * workers, 0
    for size in sizes:
        w = free.index(min(free))
        free[w] += sum(costs[k:k + size])
        k += size
    assert k == len(costs)
    return max(free), sum(costs) / workers


def test_a_dear_task_gets_few_batches_and_the_workers_finish_together():
    sizes = batches(100, 2, probes=2, **DASK)
    smallest = math.ceil(DASK["task_cost_s"] / (TASK_COST_SHARE * RUN_S))
    assert sum(sizes) == 100 and len(sizes) <= 12, sizes  # 22 before factoring
    assert min(sizes[2:]) >= smallest, sizes  # no batch whose task costs more than its share
    assert sizes[2:-1] == sorted(sizes[2:-1], reverse=True), sizes  # shrinking (the last takes what is left)
    for costs in ([RUN_S * (1 + 2 * i / 99) for i in range(100)], [RUN_S * (3 - 2 * i / 99) for i in range(100)]):
        end, ideal = makespan(sizes, costs, 2)
        assert end - ideal <= smallest * 3 * RUN_S, (end, ideal)  # within one smallest batch of the dearest runs


@pytest.mark.parametrize("n", [7, 100, 10_000])
def test_a_cheap_task_keeps_small_last_batches_and_no_batch_exceeds_the_limit(n):
    sizes = batches(n, 2, probes=2, **POOL)
    assert sum(sizes) == n and max(sizes) <= min(MAX_BATCH, round(POOL["task_seconds"] / RUN_S))
    assert sizes[-1] == 1  # the pool's task costs nothing: the last batches are single runs
    # very short runs on Dask: the smallest worthwhile batch is large, yet no batch exceeds MAX_BATCH
    assert batch_size(1e-5, 10_000, 2, **DASK) == MAX_BATCH
