"""``kinoplan bench sweep``: throughput and dispatch overhead of the sweep executors.

Two numbers per executor, printed and written to ``bench_sweep.json`` (never asserted):

* **throughput** [episodes/s] of real episodes (the paper's crossing among 8 robots) on
  one worker and on two, and their ratio (the target for two local Dask workers: ≥ 1.8);
* **dispatch overhead** [ms per task]: the wall time per task of a trivial task that
  returns a row-sized dict, on one worker. It is everything an executor adds per episode
  (pickling, queues, the scheduler, the round trip), since the task itself takes ~µs.

Local processes are always measured; Dask when ``dask[distributed]`` is installed, on a
``LocalCluster`` of one and then two single-threaded worker processes, or on the cluster
at ``scheduler`` (its own worker count; no ratio then). Workers are warmed (kernels
compiled) before the clock starts.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from .executors import DaskExecutor, LocalExecutor
from .sweep import _warm, run_one

__all__ = ["run"]


def _trivial(settings: dict, seed: int) -> dict:
    """What a sweep task returns, at no cost: a dict of ~30 fields."""
    return {"key": f"{seed}", "seed": seed, **settings, **{f"metric_{i}": float(i) for i in range(28)}}


def _timed(executor, fn, tasks) -> float:
    start = time.perf_counter()
    n = sum(1 for _ in executor.map_unordered(fn, tasks))
    assert n == len(tasks)
    return time.perf_counter() - start


def _measure(make, label: str, *, episodes: int, trivial: int, counts=(1, 2)) -> dict:
    out: dict = {"executor": label}
    warm = [({"planner": "kinoplan", "online.max_time": 1.0}, s) for s in range(4)]
    tasks = [({"planner": "kinoplan"}, s) for s in range(episodes)]
    for n in counts:
        with make(n) as ex:
            _timed(ex, run_one, warm)  # every worker has run an episode
            if n == counts[0]:
                dt = _timed(ex, _trivial, [({"planner": "kinoplan"}, s) for s in range(trivial)])
                out["dispatch_ms_per_task"] = dt / trivial * 1e3
            dt = _timed(ex, run_one, tasks)
            out[f"episodes_per_s_{ex.workers}_workers"] = episodes / dt
            print(f"{label}: {ex.workers} worker(s): {episodes / dt:.2f} episodes/s ({dt:.1f} s for {episodes})")
    print(f"{label}: dispatch overhead {out['dispatch_ms_per_task']:.3f} ms per task ({trivial} trivial tasks)")
    one, two = (out.get(f"episodes_per_s_{n}_workers") for n in (1, 2))
    if one is not None and two is not None:
        out["speedup_2_over_1"] = two / one
        print(f"{label}: two workers / one = {out['speedup_2_over_1']:.2f}x")
    return out


def run(out_dir: str | Path, *, episodes: int = 16, trivial: int = 1000, scheduler: str | None = None) -> dict:
    """Measure the local executor and Dask (a LocalCluster, or ``scheduler``); write ``bench_sweep.json``."""
    results: dict[str, Any] = {"episodes": episodes, "trivial_tasks": trivial}
    results["local"] = _measure(
        lambda n: LocalExecutor(n, initializer=_warm), "local", episodes=episodes, trivial=trivial
    )
    if scheduler:
        ex = DaskExecutor(scheduler, initializer=_warm)
        results["dask"] = _measure(lambda n: ex, f"dask {scheduler}", episodes=episodes, trivial=trivial, counts=(0,))
    else:
        try:
            # Lazy import: optional extra (dask).
            from distributed import LocalCluster
        except ImportError:
            print('dask: not installed (pip install "kinoplan[dask]"), skipped')
        else:

            class _OwnCluster(DaskExecutor):
                def __init__(self, n):
                    self._cluster = LocalCluster(
                        n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
                    )
                    super().__init__(self._cluster.scheduler_address, initializer=_warm)

                def close(self):
                    super().close()
                    self._cluster.close()

            results["dask"] = _measure(_OwnCluster, "dask LocalCluster", episodes=episodes, trivial=trivial)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_sweep.json").write_text(json.dumps(results, indent=2))
    return results
