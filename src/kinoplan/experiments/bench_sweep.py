"""``kinoplan bench sweep``: throughput and dispatch overhead of the sweep executors.

Figures per executor, printed and written to ``bench_sweep.json`` (never asserted):

* **throughput** [episodes/s] of real episodes (the paper's crossing among 8 robots) on
  one worker and on two, and **two/one**, their ratio (issue 12's target for two local
  Dask workers: ≥ 1.8);
* **utilisation**: the share of the workers' wall time spent inside episodes, the sum
  of the episodes' wall times over ``workers × wall time``. It is what the executor
  itself loses (dispatch, a worker idle while another finishes the last tasks); unlike
  throughput it does not move when other programs take the cores;
* **CPU per episode**: of the worker processes [s] and of the driver process [ms],
  which also hosts a ``LocalCluster``'s scheduler and nannies;
* **dispatch overhead** [ms per task]: the wall time per task of a trivial task that
  returns a row-sized dict, on one worker. It is everything an executor adds per episode
  (pickling, queues, the scheduler, the round trip), since the task itself takes ~µs.

A fair comparison. Every executor (local processes and Dask, one worker and two) is
started and warmed before any clock starts: kernels compiled by the initializer on every
worker, and a short episode run by every worker, so process start-up, imports and Numba's
cache loading fall outside every timed window, for every executor alike. Then the same
episodes run on each executor in turn, round after round, the order reversed every round,
so that drift in a shared machine's load reaches all of them alike. Figures are medians
over rounds with their min–max; ratios are taken within a round (paired), then their
median.

Local processes are always measured; Dask when ``dask[distributed]`` is installed, on
``LocalCluster`` s of one and two single-threaded worker processes (:func:`local_cluster`),
or on the cluster at ``scheduler`` (its own worker count; no ratio then).
"""

from __future__ import annotations

import json
import logging
import os
import statistics
import time
import warnings
from pathlib import Path
from typing import Any

from .executors import LEAN_DASK_CONFIG, DaskExecutor, LocalExecutor
from .sweep import _warm, run_one

__all__ = ["local_cluster", "run"]


def _trivial(settings: dict, seed: int) -> dict:
    """What a sweep task returns, at no cost: a dict of ~30 fields."""
    return {"key": f"{seed}", "seed": seed, **settings, **{f"metric_{i}": float(i) for i in range(28)}}


def _cpu_seconds(pids) -> float:
    """User + system CPU time of the processes ``pids`` so far [s] (0 for one that is gone)."""
    # Lazy import: psutil comes with the optional dask extra (distributed depends on it).
    import psutil  # type: ignore[import-untyped]

    total = 0.0
    for pid in pids:
        try:
            t = psutil.Process(pid).cpu_times()
        except psutil.Error:
            continue
        total += t.user + t.system
    return total


def local_cluster(n: int):
    """A ``LocalCluster`` of ``n`` single-threaded worker processes, quiet and lean.

    One thread per worker process (episodes hold the GIL in their Python glue), no
    dashboard, a free scheduler port, logs at ERROR only, and
    :data:`~kinoplan.experiments.executors.LEAN_DASK_CONFIG`: no statistical profiler,
    a 1 s loop-health tick, slower system and memory polling, CPU that two workers on
    two cores would otherwise take from the episodes.
    """
    # Lazy import: optional extra (dask).
    import dask
    from distributed import LocalCluster

    # The nannies hand this configuration to the worker processes they start. Without a
    # dashboard the scheduler still serves its small HTTP API, on port 8787 or, when a
    # cluster holds that port already, on a free one: a warning that is no news here.
    with dask.config.set(LEAN_DASK_CONFIG), warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Port 8787 is already in use", category=UserWarning)
        return LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            scheduler_port=0,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )


class _Run:
    """One executor under test and the figures of its timed runs."""

    def __init__(self, label: str, executor, cluster=None):
        self.label, self.executor, self.cluster = label, executor, cluster
        self.pids: list[int] = []
        self.runs: list[dict] = []

    @property
    def workers(self) -> int:
        return self.executor.workers

    def warm(self, warm_tasks: list) -> None:
        """Run short episodes until every worker has run one; note the worker pids."""
        names: set[str] = set()
        for _ in range(5):
            names |= {row["worker"] for _, row in self.executor.map_unordered(run_one, warm_tasks)}
            if len(names) >= self.workers:
                break
        if len(names) < self.workers:
            print(f"{self.label}: only {len(names)} of {self.workers} workers ran a warm-up episode")
        if hasattr(self.executor, "pids"):
            self.pids = self.executor.pids()
        else:
            self.pids = list(self.executor.client.run(os.getpid).values())

    def timed(self, fn, tasks) -> tuple[float, list]:
        start = time.perf_counter()
        values = [value for _, value in self.executor.map_unordered(fn, tasks)]
        dt = time.perf_counter() - start
        assert len(values) == len(tasks)
        return dt, values

    def episodes(self, tasks) -> dict:
        me = [os.getpid()]
        cpu_w, cpu_d = _cpu_seconds(self.pids), _cpu_seconds(me)
        wall, rows = self.timed(run_one, tasks)
        cpu_w, cpu_d = _cpu_seconds(self.pids) - cpu_w, _cpu_seconds(me) - cpu_d
        n = len(tasks)
        fig = {
            "episodes_per_s": n / wall,
            "wall_s": wall,
            "utilisation": sum(r["elapsed_s"] for r in rows) / (self.workers * wall),
            "worker_cpu_s_per_episode": cpu_w / n,
            "driver_cpu_ms_per_episode": cpu_d / n * 1e3,
            "workers_used": len({r["worker"] for r in rows}),
        }
        self.runs.append(fig)
        return fig

    def close(self) -> None:
        self.executor.close()
        if self.cluster is not None:
            self.cluster.close()


def _med(values) -> dict:
    values = list(values)
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def _fmt(stat: dict, digits: int = 2, unit: str = "") -> str:
    d = digits
    return f"{stat['median']:.{d}f}{unit} [{stat['min']:.{d}f}-{stat['max']:.{d}f}]"


def run(
    out_dir: str | Path,
    *,
    episodes: int = 16,
    rounds: int = 3,
    trivial: int = 1000,
    scheduler: str | None = None,
) -> dict:
    """Measure local processes and Dask (``LocalCluster`` s, or ``scheduler``); write ``bench_sweep.json``.

    ``episodes`` per timed run, ``rounds`` timed runs per executor (interleaved, see the
    module docstring), ``trivial`` tasks for the dispatch overhead.
    """
    runs: list[_Run] = []
    # The LocalClusters' scheduler and nannies live in this process; their INFO lines
    # (workers starting and closing) would bury the figures.
    quiet = logging.getLogger("distributed")
    level = quiet.level
    quiet.setLevel(logging.ERROR)
    try:
        for n in (1, 2):
            runs.append(_Run("local", LocalExecutor(n, initializer=_warm)))
        if scheduler:
            runs.append(_Run(f"dask {scheduler}", DaskExecutor(scheduler, initializer=_warm)))
        else:
            try:
                # Lazy import: optional extra (dask).
                import distributed  # noqa: F401
            except ImportError:
                print('dask: not installed (pip install "kinoplan[dask]"), skipped')
            else:
                for n in (1, 2):
                    cluster = local_cluster(n)
                    runs.append(_Run("dask", DaskExecutor(cluster.scheduler_address, initializer=_warm), cluster))
        warm = [({"planner": "kinoplan", "online.max_time": 1.0}, s) for s in range(4)]
        for r in runs:
            r.warm(warm)
        results: dict[str, Any] = {
            "episodes": episodes,
            "rounds": rounds,
            "trivial_tasks": trivial,
            "cpu_count": os.cpu_count(),
        }
        dispatch = {}
        for r in runs:
            if r.workers == 1 or (scheduler and r.label != "local"):
                tasks = [({"planner": "kinoplan"}, s) for s in range(trivial)]
                dispatch[r.label] = r.timed(_trivial, tasks)[0] / trivial * 1e3
        tasks = [({"planner": "kinoplan"}, s) for s in range(episodes)]
        for k in range(rounds):
            for r in runs if k % 2 == 0 else runs[::-1]:
                fig = r.episodes(tasks)
                print(
                    f"round {k + 1}/{rounds}: {r.label}, {r.workers} worker(s): {fig['episodes_per_s']:.3f} episodes/s "
                    f"({fig['wall_s']:.1f} s for {episodes}), utilisation {fig['utilisation']:.3f}",
                    flush=True,
                )
        results.update(_summarise(runs, dispatch))
    finally:
        for r in runs:
            r.close()
        quiet.setLevel(level)
    _print(results, episodes=episodes, rounds=rounds, trivial=trivial)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_sweep.json").write_text(json.dumps(results, indent=2))
    return results


def _summarise(runs: list[_Run], dispatch: dict) -> dict:
    out: dict = {}
    for label in dict.fromkeys(r.label for r in runs):
        mine = {r.workers: r for r in runs if r.label == label}
        entry: dict = {"dispatch_ms_per_task": dispatch.get(label)}
        for n, r in mine.items():
            entry[f"{n}_workers"] = {
                key: _med(fig[key] for fig in r.runs)
                for key in ("episodes_per_s", "utilisation", "worker_cpu_s_per_episode", "driver_cpu_ms_per_episode")
            }
            entry[f"{n}_workers"]["runs"] = r.runs
        if 1 in mine and 2 in mine:
            pairs = zip(mine[1].runs, mine[2].runs, strict=True)
            entry["two_over_one"] = _med(b["episodes_per_s"] / a["episodes_per_s"] for a, b in pairs)
        out[label] = entry
    two = {r.label: r for r in runs if r.workers == 2}
    if "local" in two and "dask" in two:
        pairs = zip(two["local"].runs, two["dask"].runs, strict=True)
        out["dask_over_local_2_workers"] = _med(b["episodes_per_s"] / a["episodes_per_s"] for a, b in pairs)
    return out


def _print(results: dict, *, episodes: int, rounds: int, trivial: int) -> None:
    print(
        f"bench sweep: {episodes} episodes a run, {rounds} rounds, {results['cpu_count']} cores; "
        "median [min-max] over rounds"
    )
    for label, entry in results.items():
        if not isinstance(entry, dict) or "dispatch_ms_per_task" not in entry:
            continue
        for n in (1, 2):
            fig = entry.get(f"{n}_workers")
            if fig is None:
                continue
            line = (
                f"  {label}, {n} worker(s): {_fmt(fig['episodes_per_s'], 3)} episodes/s, "
                f"utilisation {_fmt(fig['utilisation'], 3)}, CPU per episode {_fmt(fig['worker_cpu_s_per_episode'])} s "
                f"in workers + {_fmt(fig['driver_cpu_ms_per_episode'], 1)} ms in the driver"
            )
            print(line)
        if "two_over_one" in entry:
            print(f"  {label}: two workers / one = {_fmt(entry['two_over_one'], unit='x')}")
        if entry["dispatch_ms_per_task"] is not None:
            ms = entry["dispatch_ms_per_task"]
            print(f"  {label}: dispatch overhead {ms:.3f} ms per task ({trivial} trivial tasks)")
    if "dask_over_local_2_workers" in results:
        print(f"  dask / local, two workers: {_fmt(results['dask_over_local_2_workers'], unit='x')}")
