"""Executors: run many independent tasks (episodes) on local processes or a Dask cluster.

One face, two back ends. :class:`LocalExecutor` uses worker processes of this machine and
needs nothing beyond the standard library; :class:`DaskExecutor` sends the tasks to an
existing Dask distributed cluster (``pip install "kinoplan[dask]"``). Both yield each
task's result exactly once, in completion order, tagged with the task's index:

>>> from kinoplan.experiments.executors import LocalExecutor
>>> with LocalExecutor(workers=2) as ex:                          # doctest: +SKIP
...     sorted(ex.map_unordered(pow, [(2, 3), (3, 2)]))
[(0, 8), (1, 9)]

A task is a tuple of arguments for a module-level function (it is pickled by reference).
Tasks must be pure functions of their arguments, episodes seeded by their arguments
alone, so that where and how often a task ran never changes its result: a task whose
worker died is simply run again elsewhere.

Fault tolerance. A worker that dies mid-task (killed, out of memory, segfault) loses
nothing: its task is queued again and a replacement worker is started (local), or the
scheduler reschedules it (Dask). A task that has killed ``max_attempts`` workers is
reported as :class:`WorkerLostError` instead of being retried for ever. An exception
raised *by* a task is a bug, not a lost worker: it is raised in the caller at once.
"""

from __future__ import annotations

import itertools
import multiprocessing as mp
import os
import signal
import socket
import traceback
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from multiprocessing.connection import wait
from typing import Any, Protocol

from .._validation import describe
from ..errors import InvalidInputError

__all__ = [
    "LEAN_DASK_CONFIG",
    "DaskExecutor",
    "Executor",
    "LocalExecutor",
    "TaskError",
    "WorkerLostError",
    "guided_chunks",
    "make_executor",
    "worker_name",
]

#: Runs of one task that may end in a dead worker before the task is given up. Dask's
#: own default (``distributed.scheduler.allowed-failures``) allows 3 retries, 4 runs.
MAX_ATTEMPTS = 4
#: Largest default chunk of tasks per Dask task (see :class:`DaskExecutor`): at ~1 s an
#: episode, 8 of them spread a few ms of scheduling to well under 1 ms each, while a dead
#: worker loses at most ~10 s of work and the progress bar still moves every few seconds.
MAX_CHUNK = 8


def guided_chunks(n_tasks: int, workers: int, max_chunk: int = MAX_CHUNK) -> list[int]:
    """Chunk sizes that shrink to one task as a map runs out of tasks (guided scheduling).

    Each chunk takes ``ceil(remaining / (4 · workers))`` tasks, clamped to
    [1, ``max_chunk``]: while many tasks remain, chunks are large and the per-task
    scheduling cost is spread; the last ``4 · workers`` or so chunks hold one task each,
    so when the last one starts every other worker is at most one task from idle.
    Fixed chunks of ``n / (4 · workers)`` leave up to a whole chunk on one worker while
    the other waits: with 48 episodes on two workers that is 6 episodes, ~10 % of the run.

    >>> guided_chunks(16, 2)
    [2, 2, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1]
    """
    sizes, remaining = [], n_tasks
    while remaining > 0:
        size = max(1, min(max_chunk, -(-remaining // (4 * workers))))
        sizes.append(size)
        remaining -= size
    return sizes


#: Dask settings for workers that run episodes, beside their defaults in brackets. An
#: idle Dask worker wakes its event loop every 20 ms (the loop-health tick), samples its
#: threads' stacks every 10 ms (the statistical profiler) and polls memory and system
#: use every 0.1-0.5 s; a ``LocalCluster`` does the same in the driver for its scheduler
#: and nannies. Measured on the 2-core machine: an idle worker 4.8 % of a core and the
#: driver 5.2 % with the defaults, 0.5 % and 0.7 % with these. With two workers on two
#: cores every such cycle is taken from an episode. Use them as ``dask.config.set``
#: values, or for ``dask worker`` / ``dask scheduler`` as environment variables
#: (``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False``, ...).
LEAN_DASK_CONFIG = {
    "distributed.worker.profile.enabled": False,  # [True]
    "distributed.admin.tick.interval": "1s",  # [20ms]
    "distributed.admin.system-monitor.interval": "5s",  # [500ms]
    "distributed.worker.memory.monitor-interval": "1s",  # [100ms]
}


class WorkerLostError(RuntimeError):
    """A task's workers died ``max_attempts`` times while running it."""


class TaskError(RuntimeError):
    """A task raised an exception in a worker process; the message carries its traceback."""


def worker_name() -> str:
    """``host:pid`` of the process running the caller: which worker ran a task."""
    return f"{socket.gethostname()}:{os.getpid()}"


class Executor(Protocol):
    """What the sweep and ``bench online`` need of an executor."""

    @property
    def workers(self) -> int:
        """Number of tasks that can run at once (worker processes or Dask threads)."""
        ...

    def map_unordered(self, fn: Callable, tasks: Iterable[tuple]) -> Iterator[tuple[int, Any]]:
        """Run ``fn(*task)`` for every task; yield ``(index, result)`` once per task as each ends."""
        ...

    def close(self) -> None: ...

    def __enter__(self) -> Executor: ...

    def __exit__(self, *exc) -> None: ...


# --------------------------------------------------------------------------- local


def _worker_main(conn, initializer: Callable | None) -> None:
    """A local worker: run the initializer once, then tasks from ``conn`` until ``None``."""
    # Ctrl-C reaches the whole process group; the driver answers it by stopping us.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if initializer is not None:
        initializer()
    while True:
        try:
            msg = conn.recv()
        except EOFError:  # the driver is gone
            return
        if msg is None:
            return
        fn, index, args = msg
        try:
            reply = (index, True, fn(*args))
        except BaseException as exc:  # report every failure to the driver, then carry on
            reply = (index, False, f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}")
        try:
            conn.send(reply)
        except OSError:  # the driver is gone (killed): nobody to tell
            return


class _Worker:
    __slots__ = ("conn", "index", "process")

    def __init__(self, ctx, initializer):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker_main, args=(child, initializer), daemon=True)
        self.process.start()
        child.close()
        self.index: int | None = None  # the task it is running


class LocalExecutor:
    """Worker processes on this machine, one task each at a time (no extra dependency).

    Parameters
    ----------
    workers : int, optional
        Number of worker processes; default ``os.cpu_count()``.
    initializer : callable, optional
        Called once in every worker when it starts (e.g. to compile kernels before any
        task is timed); also in replacement workers.
    start_method : {"spawn", "forkserver", "fork"}, default "spawn"
        ``"spawn"`` starts clean interpreters: safe beside threads (progress bars, Dask
        clients) in the driver, at ~1 s of import per worker, once.
    max_attempts : int, default :data:`MAX_ATTEMPTS`
        Runs of one task that may end in a dead worker before :class:`WorkerLostError`.

    Notes
    -----
    Each worker holds one task at a time, so when a worker dies exactly one task, the one
    it held, is queued again. The price is one pipe round trip per task between tasks
    (~0.1 ms), negligible next to an episode.
    """

    def __init__(
        self,
        workers: int | None = None,
        *,
        initializer: Callable | None = None,
        start_method: str = "spawn",
        max_attempts: int = MAX_ATTEMPTS,
    ):
        n = (os.cpu_count() or 1) if workers is None else workers
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise InvalidInputError(f"workers: expected an integer >= 1, got {describe(workers)}")
        if start_method not in mp.get_all_start_methods():
            raise InvalidInputError(
                f"start_method: expected one of {mp.get_all_start_methods()}, got {describe(start_method)}"
            )
        self._n = n
        self._ctx = mp.get_context(start_method)
        self._initializer = initializer
        self._max_attempts = max_attempts
        self._pool: list[_Worker] = []
        self.restarts = 0  #: workers replaced after dying, over this executor's life

    @property
    def workers(self) -> int:
        return self._n

    def pids(self) -> list[int]:
        """Process ids of the live workers (for monitoring, and for tests that kill one)."""
        return [w.process.pid for w in self._pool if w.process.is_alive()]

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _start(self) -> _Worker:
        w = _Worker(self._ctx, self._initializer)
        self._pool.append(w)
        return w

    def _discard(self, w: _Worker) -> None:
        self._pool.remove(w)
        w.conn.close()
        w.process.join(timeout=5)

    def map_unordered(self, fn: Callable, tasks: Iterable[tuple]) -> Iterator[tuple[int, Any]]:
        tasks = [tuple(t) for t in tasks]
        queue = deque(range(len(tasks)))
        attempts = [0] * len(tasks)
        remaining = len(tasks)
        while len(self._pool) < min(self._n, remaining):
            self._start()

        def feed(w: _Worker) -> None:
            if queue and w.index is None:
                w.index = queue.popleft()
                attempts[w.index] += 1
                w.conn.send((fn, w.index, tasks[w.index]))

        w: _Worker | None
        try:
            for w in self._pool:
                feed(w)
            while remaining:
                by_conn = {w.conn: w for w in self._pool}
                by_sentinel = {w.process.sentinel: w for w in self._pool}
                ready = wait([*by_conn, *by_sentinel])
                # Results first: a worker may have answered just before it died.
                for obj in ready:
                    w = by_conn.get(obj)
                    if w is None:
                        continue
                    try:
                        index, ok, value = w.conn.recv()
                    except (EOFError, OSError):
                        continue  # died mid-message: handled as a death below
                    w.index = None
                    if not ok:
                        raise TaskError(f"task {index} {tasks[index]!r} failed in a worker: {value}")
                    remaining -= 1
                    feed(w)
                    yield index, value
                for obj in ready:
                    w = by_sentinel.get(obj)
                    if w is None or w.process.is_alive() or w not in self._pool:
                        continue
                    lost = w.index
                    self._discard(w)
                    if lost is not None:
                        if attempts[lost] >= self._max_attempts:
                            raise WorkerLostError(
                                f"task {lost} {tasks[lost]!r}: its worker died {attempts[lost]} times "
                                f"(exit code {w.process.exitcode})"
                            )
                        queue.appendleft(lost)
                    if queue:
                        self.restarts += 1
                        feed(self._start())
        except BaseException:
            self.close()  # an abandoned or failed map leaves no worker running a stale task
            raise

    def close(self) -> None:
        """Stop every worker (idle ones finish at once; busy ones are terminated)."""
        for w in self._pool:
            try:
                if w.index is None:
                    w.conn.send(None)
            except OSError:
                pass
        for w in self._pool:
            w.process.join(timeout=2 if w.index is None else 0)
            if w.process.is_alive():
                w.process.terminate()
                w.process.join(timeout=5)
            w.conn.close()
        self._pool.clear()


# --------------------------------------------------------------------------- Dask


def _run_chunk(fn: Callable, chunk: list[tuple]) -> list:
    """One Dask task: ``fn(*args)`` for each task of a chunk, in order."""
    return [fn(*args) for args in chunk]


class DaskExecutor:
    """Tasks on an existing Dask distributed cluster (``pip install "kinoplan[dask]"``).

    Parameters
    ----------
    address : str
        The scheduler, e.g. ``"tcp://10.0.0.5:8786"`` (start one with ``dask scheduler``
        and workers with ``dask worker tcp://10.0.0.5:8786 --nthreads 1``: episodes hold
        the GIL in their Python glue, so one thread per process uses a core fully; with
        :data:`LEAN_DASK_CONFIG` in their environment, so that Dask's own upkeep does
        not take a share of the cores).
    initializer : callable, optional
        Called once on every worker, present and joining later (a Dask worker plugin).
    chunk_size : int, optional
        Tasks per Dask task, fixed. Each Dask task costs about a millisecond of
        scheduling and transfer (more on a loaded machine), a lot next to a short task
        and nothing next to an episode (~1 s). Default: :func:`guided_chunks`, chunks of
        up to :data:`MAX_CHUNK` tasks while many remain, shrinking to one task each at the
        end of the map so that no worker idles while another finishes a long chunk.
    timeout : float
        Seconds to wait for the scheduler to answer [s].

    Notes
    -----
    Every worker must import the same kinoplan. The scheduler reruns a task whose worker
    died (up to ``distributed.scheduler.allowed-failures`` times, then
    :class:`WorkerLostError` here): a chunk's results come back once, together, from
    the one run that finished, and are then released, so no result is lost and none
    arrives twice. A dead worker costs at most the chunk it was running.
    """

    def __init__(
        self,
        address: str,
        *,
        initializer: Callable | None = None,
        chunk_size: int | None = None,
        timeout: float = 30.0,
    ):
        if not isinstance(address, str) or "://" not in address:
            raise InvalidInputError(f"scheduler: expected an address like 'tcp://HOST:PORT', got {describe(address)}")
        if chunk_size is not None and (
            isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1
        ):
            raise InvalidInputError(f"chunk_size: expected an integer >= 1 or None, got {describe(chunk_size)}")
        try:
            # Lazy import: optional extra (dask).
            from distributed import Client
        except ImportError:
            raise InvalidInputError(
                f"scheduler: {address} needs Dask distributed, which is not installed; "
                'install it with pip install "kinoplan[dask]"'
            ) from None
        try:
            self._client = Client(address, timeout=timeout, set_as_default=False)
        except OSError as exc:
            raise InvalidInputError(f"scheduler: expected a reachable Dask scheduler, got {address} ({exc})") from None
        self._chunk_size = chunk_size
        if initializer is not None:
            # Lazy import: optional extra (dask).
            from ._dask import Initializer

            name = f"kinoplan-init-{initializer.__module__}.{initializer.__qualname__}"
            self._client.register_plugin(Initializer(initializer), name=name)

    @property
    def client(self):
        """The ``distributed.Client``."""
        return self._client

    @property
    def workers(self) -> int:
        return max(1, sum(self._client.nthreads().values()))

    def __enter__(self) -> DaskExecutor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def chunk_sizes(self, n_tasks: int) -> list[int]:
        """Tasks per Dask task, in submission order, for a map of ``n_tasks`` tasks."""
        if self._chunk_size is not None:
            full, rest = divmod(n_tasks, self._chunk_size)
            return [self._chunk_size] * full + ([rest] if rest else [])
        return guided_chunks(n_tasks, self.workers)

    def map_unordered(self, fn: Callable, tasks: Iterable[tuple]) -> Iterator[tuple[int, Any]]:
        # Lazy import: optional extra (dask).
        from distributed import as_completed

        tasks = [tuple(t) for t in tasks]
        if not tasks:
            return
        sizes = self.chunk_sizes(len(tasks))
        starts = [0, *itertools.accumulate(sizes[:-1])]
        # The scheduler starts the chunks of one map in submission order, so the small
        # ones run last.
        futures = self._client.map(
            _run_chunk, [fn] * len(sizes), [tasks[i : i + n] for i, n in zip(starts, sizes, strict=True)], pure=False
        )
        first = {f.key: (i, n) for f, i, n in zip(futures, starts, sizes, strict=True)}
        try:
            # Whatever has finished since the last look is gathered in one call: one round
            # trip per batch of chunks rather than one per chunk.
            for batch in as_completed(futures, loop=self._client.loop).batches():
                for f in batch:
                    if f.status != "finished":
                        self._raise(f, *first[f.key], tasks)
                done = [f for f in batch if f.status == "finished"]
                for f, values in zip(done, self._client.gather(done), strict=True):
                    f.release()
                    for k, value in enumerate(values):
                        yield first[f.key][0] + k, value
        finally:
            for f in futures:
                f.release()

    @staticmethod
    def _raise(future, first: int, size: int, tasks: list) -> None:
        # Lazy import: optional extra (dask).
        from distributed.scheduler import KilledWorker

        exc = future.exception()
        where = f"tasks {first}..{min(first + size, len(tasks)) - 1} (from {tasks[first]!r})"
        if isinstance(exc, KilledWorker):
            raise WorkerLostError(f"{where}: {exc}") from None
        raise TaskError(f"{where} failed in a worker: {type(exc).__name__}: {exc}") from exc

    def close(self) -> None:
        """Disconnect from the cluster (the cluster itself keeps running)."""
        self._client.close()


def make_executor(scheduler: str | None = None, *, workers: int | None = None, initializer=None) -> Executor:
    """:class:`DaskExecutor` for ``scheduler`` (``"tcp://HOST:PORT"``), else :class:`LocalExecutor`."""
    if scheduler:
        return DaskExecutor(scheduler, initializer=initializer)
    return LocalExecutor(workers, initializer=initializer)
