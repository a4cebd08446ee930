"""``kinoplan bench ros``: the ROS node's control-tick lateness against a bare ticker.

A real ``rosmaster`` on loopback, ``kinoplan ros-sim`` (the paper's scenario, wall-clock
stamps) and ``kinoplan ros`` (the product-default Navigator, planner in its own process)
as separate processes, one episode per seed, corner to corner among 8 robots. While they
run, this process ticks a bare 60 Hz loop with the node's own schedule, so both see the
same machine in the same seconds; the node's figures are the ones it prints when it
shuts down (``NavigatorNode.stats``). Needs ROS 1 (see the README's "with ROS").
"""

from __future__ import annotations

import ast
import json
import tempfile
from pathlib import Path

import numpy as np

from ..ros.master import KinoplanProcess, local_master
from ..ros.node import bare_ticker_lateness

__all__ = ["run"]


def _episode(seed: int, env: dict, max_time: float) -> dict:
    ns = f"__ns:=/bench{seed}"
    node = KinoplanProcess(["ros", "--seed", str(seed), ns], env)
    sim = KinoplanProcess(["ros-sim", "--seed", str(seed), "--stop-at-goal", "--max-time", str(max_time), ns], env)
    bare = []
    try:
        while sim.proc.poll() is None:
            bare.append(bare_ticker_lateness(seconds=1.0))
    finally:
        sim.stop(timeout=20.0)
        node.stop(timeout=20.0)
    node_out, sim_out = node.lines, sim.lines
    stats = [ln for ln in node_out if ln.startswith("kinoplan ros: {")]
    if not stats:
        raise RuntimeError(f"kinoplan ros printed no statistics; its last lines: {node_out[-10:]}")
    node_stats = ast.literal_eval(stats[-1].split(": ", 1)[1])
    final = json.loads(sim_out[-1]) if sim_out and sim_out[-1].startswith("{") else {}
    late = np.concatenate(bare) if bare else np.zeros(0)
    return {
        "seed": seed,
        "node": node_stats,
        "bare_lateness_ms": {
            "median": float(np.median(late)),
            "p99": float(np.percentile(late, 99)),
            "max": float(late.max()),
        },
        "sim": final,
    }


def run(out_dir: str | Path, *, seeds=(1, 2, 3), max_time: float = 30.0) -> dict:
    """One ROS episode per seed; print node and bare-ticker lateness and their p99 gap."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="kinoplan-ros-") as home, local_master(home) as env:
        for seed in seeds:
            rows.append(_episode(seed, env, max_time))
    print(
        f"{'ROS node at 60 Hz (wall clock)':32s} {'ticks':>6s} {'median':>8s} {'p99':>8s} {'max':>8s}   "
        f"{'bare p99':>8s} {'p99 gap':>8s}  {'tick p99':>8s}  reached, contacts"
    )
    for r in rows:
        lat, bare, tick = r["node"]["lateness_ms"], r["bare_lateness_ms"], r["node"]["tick_ms"]
        r["p99_above_bare_ms"] = lat["p99"] - bare["p99"]
        print(
            f"{'seed ' + str(r['seed']):32s} {r['node']['ticks']:6d} {lat['median']:8.3f} {lat['p99']:8.3f} "
            f"{lat['max']:8.2f}   {bare['p99']:8.3f} {r['p99_above_bare_ms']:+8.3f}  {tick['p99']:8.3f}  "
            f"{r['sim'].get('reached_at')}, {r['sim'].get('contacts_at_arrival')}"
        )
    out = {"episodes": rows, "worst_p99_above_bare_ms": max(r["p99_above_bare_ms"] for r in rows)}
    print(
        f"worst p99 lateness above the bare ticker: {out['worst_p99_above_bare_ms']:+.3f} ms over {len(rows)} episodes"
    )
    path = Path(out_dir)
    path.mkdir(parents=True, exist_ok=True)
    (path / "bench_ros.json").write_text(json.dumps(out, indent=2))
    return out
