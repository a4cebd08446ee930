"""Executors: every task's result exactly once, on local processes and on a real Dask cluster,
with workers that die mid-task."""

import math
import operator
import os
from pathlib import Path

import numpy as np
import pytest

from kinoplan import InvalidInputError
from kinoplan.experiments.executors import (
    MAX_CHUNK,
    DaskExecutor,
    LocalExecutor,
    TaskError,
    WorkerLostError,
    guided_chunks,
    make_executor,
)


def _die_once(marker: str, x: int) -> int:
    """Kill this worker process the first time it sees ``marker`` missing, else square x."""
    path = Path(marker)
    if not path.exists():
        path.write_text(str(os.getpid()))
        os._exit(17)
    return x * x


def _always_die(x: int) -> int:
    os._exit(3)


def _fail(x: int) -> int:
    raise ArithmeticError(f"no result for {x}")


def _pid(x: int) -> tuple[int, int]:
    return x, os.getpid()


@pytest.mark.parametrize("workers", [1, 2])
def test_local_yields_every_task_once(workers):
    tasks = [(i, 3) for i in range(7)]
    with LocalExecutor(workers) as ex:
        out = list(ex.map_unordered(operator.pow, tasks))
    assert sorted(i for i, _ in out) == list(range(7))
    assert dict(out) == {i: i**3 for i in range(7)}


def test_local_uses_all_its_workers():
    with LocalExecutor(2) as ex:
        pids = {pid for _, (_, pid) in ex.map_unordered(_pid, [(i,) for i in range(8)])}
        assert len(pids) == 2 and pids == set(ex.pids())
    assert ex.pids() == []  # closed


def test_local_retries_the_task_of_a_worker_that_died(tmp_path):
    marker = tmp_path / "died"
    with LocalExecutor(2) as ex:
        out = dict(ex.map_unordered(_die_once, [(str(marker), x) for x in range(6)]))
        assert ex.restarts == 1
    assert marker.exists()  # a worker really died mid-task
    assert out == {x: x * x for x in range(6)}


def test_local_gives_up_on_a_task_that_kills_every_worker():
    with LocalExecutor(1, max_attempts=2) as ex, pytest.raises(WorkerLostError, match="died 2 times"):
        list(ex.map_unordered(_always_die, [(1,)]))


def test_local_raises_a_task_exception_in_the_caller():
    with LocalExecutor(1) as ex, pytest.raises(TaskError, match="ArithmeticError: no result for 4"):
        list(ex.map_unordered(_fail, [(4,)]))


def test_local_refuses_a_bad_worker_count():
    with pytest.raises(InvalidInputError, match="workers: expected an integer >= 1, got 0"):
        LocalExecutor(0)
    assert isinstance(make_executor(None, workers=1), LocalExecutor)


@pytest.mark.parametrize(("n", "workers"), [(1, 1), (9, 2), (16, 2), (48, 2), (1000, 2), (1000, 7)])
def test_guided_chunks_cover_every_task_and_end_in_single_tasks(n, workers):
    sizes = guided_chunks(n, workers)
    assert sum(sizes) == n and all(1 <= s <= MAX_CHUNK for s in sizes)
    assert sizes == sorted(sizes, reverse=True)  # large first, small last
    # The tail: once 4 tasks per worker or fewer remain, chunks are single tasks, so no
    # worker is left running a long chunk while the others have nothing.
    remaining = n - np.cumsum([0, *sizes[:-1]])
    assert all(s == 1 for s, r in zip(sizes, remaining, strict=True) if r <= 4 * workers)
    assert sum(s == 1 for s in sizes) >= min(n, 4 * workers - 1)
    assert len(sizes) < n / MAX_CHUNK + 4 * workers * (1 + math.log(MAX_CHUNK)) + 1  # few tasks for large maps


def test_guided_chunks_replace_fixed_chunks_that_leave_a_long_tail():
    assert guided_chunks(16, 2) == [2, 2, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1]
    assert guided_chunks(48, 2)[0] == 6 and guided_chunks(1000, 2)[0] == MAX_CHUNK


def test_dask_address_is_checked():
    with pytest.raises(InvalidInputError, match="scheduler: expected an address like 'tcp://HOST:PORT'"):
        DaskExecutor("localhost:8786")


def test_dask_unreachable_scheduler_is_an_input_error(dask_installed):
    with pytest.raises(InvalidInputError, match="reachable Dask scheduler"):
        DaskExecutor("tcp://127.0.0.1:9", timeout=1.0)


def test_dask_yields_every_task_once(dask_cluster):
    with make_executor(dask_cluster.address) as ex:
        assert isinstance(ex, DaskExecutor) and ex.workers == 2
        assert ex.chunk_sizes(9) == guided_chunks(9, 2) and ex.chunk_sizes(80)[0] == MAX_CHUNK
        out = list(ex.map_unordered(operator.pow, [(i, 2) for i in range(9)]))
        with pytest.raises(TaskError, match="ZeroDivisionError"):
            list(ex.map_unordered(operator.truediv, [(1, 0)]))
    assert sorted(i for i, _ in out) == list(range(9))
    assert dict(out) == {i: i * i for i in range(9)}
    with DaskExecutor(dask_cluster.address, chunk_size=4) as ex:
        assert ex.chunk_sizes(10) == [4, 4, 2]
        chunked = list(ex.map_unordered(operator.pow, [(i, 3) for i in range(10)]))
        with pytest.raises(TaskError, match=r"tasks 4..7 .*ZeroDivisionError"):
            list(ex.map_unordered(operator.truediv, [(1, 1)] * 5 + [(1, 0)] + [(1, 1)] * 2))
    assert sorted(i for i, _ in chunked) == list(range(10))
    assert dict(chunked) == {i: i**3 for i in range(10)}
    with pytest.raises(InvalidInputError, match="chunk_size: expected an integer >= 1 or None, got 0"):
        DaskExecutor(dask_cluster.address, chunk_size=0)
