"""Soak benchmark: many plans in one process, resident memory sampled as they run.

A robot replans at 3 Hz for a whole match (~3 000 plans per half) in one process, so
any per-plan leak (a cache that grows, trees kept alive by a reference) would show as a
rising resident set size (RSS). This suite runs ``plans`` paper-sized plans (75 nodes,
8 moving robots, a fresh random start and goal each, the previous plan reused as a seed
as online) and prints RSS every tenth of the way. It measures; it never passes or fails.
Reported by the reliability probe: 10 000 plans, RSS 145 -> 147 MB.

Run: ``kinoplan bench soak [--quick]`` (``--quick``: 1 000 plans).
"""

from __future__ import annotations

import json
import resource
import sys
import time
from pathlib import Path

import numpy as np

import kinoplan as kp

__all__ = ["rss_mb", "run"]


def rss_mb() -> float:
    """Current resident set size [MB] (``/proc/self/statm``; peak RSS where there is no /proc)."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
        return pages * resource.getpagesize() / 1e6
    except (OSError, ValueError, IndexError):  # pragma: no cover - not Linux
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak / 1e6 if sys.platform == "darwin" else peak / 1e3


def run(out_dir, *, plans: int = 10_000, seed: int = 0, progress: bool = True) -> dict:
    """Run ``plans`` plans and write ``bench_soak.json`` (RSS samples [MB] and plan times)."""
    rng = np.random.default_rng(seed)
    field = kp.Field.msl()
    config = kp.PlannerConfig(tree_size=75, goal_bias=0.1, r=0.5)

    def world():
        obstacles = [
            kp.MovingCircle(rng.uniform((-9.0, -6.0), (9.0, 6.0)), rng.uniform(-1.5, 1.5, 2), 0.25) for _ in range(8)
        ]
        return kp.World(obstacles=obstacles, field=field, robot_radius=0.25)

    kp.plan(world(), [-8.0, -5.0, 0.0, 0.0], [8.0, 5.0, 0.0, 0.0], config=config, rng=0)  # compile first
    samples = [(0, rss_mb())]
    every = max(1, plans // 10)
    statuses: dict[str, int] = {}
    times = np.empty(plans)
    previous = None
    tick = time.perf_counter()
    for i in range(plans):
        start = np.concatenate([rng.uniform((-9.0, -6.0), (9.0, 6.0)), rng.uniform(-1.0, 1.0, 2)])
        goal = np.concatenate([rng.uniform((-9.0, -6.0), (9.0, 6.0)), [0.0, 0.0]])
        t = time.perf_counter()
        res = kp.plan(world(), start, goal, config=config, rng=int(rng.integers(2**31)), previous=previous)
        times[i] = time.perf_counter() - t
        statuses[res.status.name] = statuses.get(res.status.name, 0) + 1
        previous = res if res else None
        if (i + 1) % every == 0 or i + 1 == plans:
            samples.append((i + 1, rss_mb()))
            if progress:
                print(f"  soak: {i + 1:6d} plans, RSS {samples[-1][1]:7.1f} MB", flush=True)
    wall = time.perf_counter() - tick
    result = {
        "plans": plans,
        "rss_mb": [{"plans": n, "rss_mb": round(m, 2)} for n, m in samples],
        "rss_growth_mb": round(samples[-1][1] - samples[1][1], 2) if len(samples) > 2 else 0.0,
        "plan_ms_median": float(np.median(times)) * 1e3,
        "plan_ms_p99": float(np.percentile(times, 99)) * 1e3,
        "statuses": statuses,
        "wall_s": wall,
    }
    print(
        f"soak: {plans} plans in {wall:.1f} s, RSS {samples[0][1]:.1f} -> {samples[-1][1]:.1f} MB "
        f"(growth after the first tenth {result['rss_growth_mb']:+.1f} MB), plan median "
        f"{result['plan_ms_median']:.2f} ms, p99 {result['plan_ms_p99']:.2f} ms"
    )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_soak.json").write_text(json.dumps(result, indent=2))
    return result
