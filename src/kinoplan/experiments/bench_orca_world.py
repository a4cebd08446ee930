"""``kinoplan bench orca-world``: kinoplan against ORCA in a world kinoplan did not write.

The world (:mod:`kinoplan.experiments.orca_world`): 8 robots moved by RVO2 among
themselves, an acceleration-limited base (3 m/s, 3 m/s²), contact checked by the world
itself between ticks. The same seeds for both controllers.
"""

from __future__ import annotations

import json
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import kinoplan as kp

from ..online.orca import OrcaController
from .orca_world import run as run_world
from .stats import bootstrap_median_ci, wilson

__all__ = ["run"]


def _controller(name: str):
    limits = kp.RobotLimits(max_speed=3.0, max_accel=3.0)
    if name == "orca":
        return OrcaController(limits=limits)
    if name == "paper":
        return kp.Navigator(limits=limits, config=kp.OnlineConfig.paper(), rng=0)
    return kp.Navigator(limits=limits, rng=0)


def _one(args) -> dict:
    name, seed = args
    res = run_world(lambda: _controller(name), seed)
    return {**res, "controller": name}


def run(out_dir, *, episodes: int = 120, seed: int = 0, controllers=("kinoplan", "orca"), workers=None) -> list[dict]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(c, seed + i) for i in range(episodes) for c in controllers]
    try:
        # Lazy import: optional extra (plots): progress bars.
        from tqdm import tqdm
    except ImportError:  # pragma: no cover
        tqdm = None
    results = []
    with ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
        it = pool.map(_one, jobs)
        if tqdm is not None:
            it = tqdm(it, total=len(jobs), desc="bench orca-world", unit="episode", file=sys.stderr)
        results = list(it)
    rows = []
    lines = [
        "| controller | episodes | episodes with contact (95 % CI) | reached | median time to goal [s] (95 % CI) |",
        "|---|---|---|---|---|",
    ]
    for c in controllers:
        eps = [r for r in results if r["controller"] == c]
        n = len(eps)
        k = sum(r["collisions"] > 0 for r in eps)
        ttg = [r["time_to_goal"] for r in eps if r["time_to_goal"] is not None]
        med = float(np.median(ttg)) if ttg else None
        ci = bootstrap_median_ci(ttg)
        lo, hi = wilson(k, n)
        row = {
            "controller": c,
            "episodes": n,
            "seeds": [seed, seed + episodes - 1],
            "contact_episodes": k,
            "collision_rate": k / n,
            "collision_rate_ci95": (lo, hi),
            "reached": sum(r["reached_goal"] for r in eps),
            "time_to_goal_median": med,
            "time_to_goal_median_ci95": ci,
        }
        rows.append(row)
        t = "–" if med is None else f"{med:.2f} ({ci[0]:.2f}–{ci[1]:.2f})"
        lines.append(
            f"| {c} | {n} | {k} = {100 * k / n:.1f} % ({100 * lo:.1f}–{100 * hi:.1f}) | {row['reached']} | {t} |"
        )
    md = "\n".join(lines) + "\n"
    (out / "orca_world.json").write_text(json.dumps({"rows": rows, "episodes": results}, indent=2))
    (out / "orca_world.md").write_text(md)
    print(md)
    return rows
