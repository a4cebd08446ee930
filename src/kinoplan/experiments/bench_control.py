"""``kinoplan bench control``: control-loop lateness on the wall clock.

Lateness is how long after its scheduled instant a 60 Hz control tick starts. It is
measured for the online loop with the planner in its own process (the default) and in a
thread of the control process, and — for reference, on the same machine in the same
minutes — for a bare 60 Hz ticker that does no work at all. Whatever the bare ticker
shows is the operating system's and the (virtual) machine's share, not the loop's.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..online.config import OnlineConfig
from .episode import episode

__all__ = ["bare_ticker", "run"]


def bare_ticker(seconds: float, rate: float = 60.0) -> np.ndarray:
    """Lateness [ms] of an empty loop that sleeps until each tick, like the online loop."""
    late = []
    t0 = time.perf_counter()
    for k in range(int(seconds * rate)):
        due = t0 + k / rate
        while True:
            now = time.perf_counter()
            if now >= due:
                break
            time.sleep(min(due - now, 0.002))
        late.append((time.perf_counter() - due) * 1e3)
    return np.asarray(late)


def _summary(late: np.ndarray) -> dict:
    return {
        "ticks": int(late.size),
        "median_ms": float(np.median(late)),
        "p99_ms": float(np.percentile(late, 99)),
        "max_ms": float(late.max()),
        "late_over_2ms": float(np.mean(late > 2.0)),
    }


def run(out_dir: str | Path, *, seeds=(1, 2), rounds: int = 2) -> dict:
    rows: dict[str, list] = {"bare ticker": [], "loop, planner process": [], "loop, planner thread": []}
    updates: dict[str, list] = {"loop, planner process": [], "loop, planner thread": []}
    for _ in range(rounds):
        for seed in seeds:
            for label, proc in (("loop, planner process", True), ("loop, planner thread", False)):
                res = episode(seed=seed, clock="wall", sections={"online": OnlineConfig(planner_process=proc)})
                rows[label].append(res.lateness_ms)
                updates[label].append(res.update_ms)
                rows["bare ticker"].append(bare_ticker(res.t[-1] if res.t.size else 5.0))
    out = {label: _summary(np.concatenate(parts)) for label, parts in rows.items()}
    for label, parts in updates.items():
        u = np.concatenate(parts)
        out[label]["update_median_ms"] = float(np.median(u))
        out[label]["update_p99_ms"] = float(np.percentile(u, 99))
        out[label]["p99_above_bare_ms"] = out[label]["p99_ms"] - out["bare ticker"]["p99_ms"]
    print(
        f"{'control loop (60 Hz, wall clock)':32s} {'ticks':>6s} {'median':>8s} {'p99':>8s} {'max':>8s} {'>2 ms':>7s}"
    )
    for label, s in out.items():
        print(
            f"{label:32s} {s['ticks']:6d} {s['median_ms']:8.3f} {s['p99_ms']:8.2f} {s['max_ms']:8.1f} "
            f"{100 * s['late_over_2ms']:6.1f}%"
        )
    print(f"{'Navigator.update() on the control thread':42s} {'median':>8s} {'p99':>8s}  p99 lateness above bare")
    for label in updates:
        s = out[label]
        print(f"{label:42s} {s['update_median_ms']:8.3f} {s['update_p99_ms']:8.3f}  {s['p99_above_bare_ms']:+.2f} ms")
    out_path = Path(out_dir)
    out_path.mkdir(parents=True, exist_ok=True)
    (out_path / "bench_control.json").write_text(json.dumps(out, indent=2))
    return out
