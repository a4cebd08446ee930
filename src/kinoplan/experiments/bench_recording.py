"""``kinoplan bench recording``: what Foxglove recording costs an episode.

The paper's scenario (``kinoplan simulate``'s episode, trees kept as ``--record`` keeps
them), per seed, measured two ways:

* **after the run** (``--record FILE.mcap``): the episode's wall time, then
  :func:`~kinoplan.recording.record_episode`'s own time (all ticks encoded at once, the
  plan cycles between them, the file finished);
* **tick by tick** (``--live --record``): the episode with a
  :class:`~kinoplan.recording.TickStream` on ``on_tick`` (ticks logged every 0.1 s of
  episode time, its default), to a file and a live server on loopback (no client), and the
  recorder's time inside that episode.

On the simulated clock an episode runs as fast as it computes, so the recorder's share
is largest there; on the wall clock an episode takes its own duration, and the tick-by-tick
row also gives the control ticks' lateness p99 with and without the stream. The share is
recorder time over episode wall time; ``CPU %`` the process's CPU time in the recorder's
calls over the episode's own CPU time (simulated clock) or duration (wall clock), which
other processes on the same cores do not inflate; ``us/tick`` and ``CPU us`` divide the
recorder's time by the ticks, and ``update ms`` is the median ``Navigator.update()`` (what
a tick costs besides). Numbers are printed, never asserted.
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

import numpy as np

from .bench_online import _warm
from .episode import episode, episode_goal

__all__ = ["run"]


def _one(seed: int, clock: str, mode: str, path: Path) -> dict:
    # Lazy import: optional extra (foxglove), imported when a recording starts.
    from ..recording import Recorder, TickStream, record_episode

    stream = None
    if mode == "tick":
        stream = TickStream(Recorder(mcap=path, live=True, port=0), goal=episode_goal())
    start, start_cpu = time.perf_counter(), time.process_time()
    try:
        result = episode(seed=seed, clock=clock, keep_tree=True, on_tick=stream)
    finally:
        if stream is not None:
            stream.close()
    wall, cpu = time.perf_counter() - start, time.process_time() - start_cpu
    if stream is None:
        summary = record_episode(result, path)
        cost, cost_cpu, messages = summary.wall_s, summary.cpu_s, summary.messages
    else:
        rec = stream.recorder
        cost, cost_cpu, messages = rec.busy_s, rec.busy_cpu_s, rec.messages
    ticks = len(result.t)
    # CPU share: of the episode's own CPU time on the simulated clock (it computes without
    # waiting), of its duration on the wall clock (it waits between ticks).
    base_cpu = cpu if clock == "sim" else wall
    return {
        "seed": seed,
        "clock": clock,
        "mode": mode,
        "ticks": ticks,
        "messages": messages,
        "episode_s": wall,
        "recording_ms": cost * 1e3,
        "share_pct": 100.0 * cost / wall,
        "episode_cpu_s": cpu,
        "recording_cpu_ms": cost_cpu * 1e3,
        "share_cpu_pct": 100.0 * cost_cpu / base_cpu,
        "cpu_us_per_tick": cost_cpu / max(ticks, 1) * 1e6,
        "us_per_tick": cost / max(ticks, 1) * 1e6,
        "update_median_ms": result.metrics["update_ms"]["median"],
        "lateness_p99_ms": result.metrics["control_lateness_ms"]["p99"],
        "mcap_bytes": path.stat().st_size,
    }


def run(out_dir: str | Path, *, seeds=(0, 1, 2, 3, 4), wall_seeds=(0, 1)) -> dict:
    """Measure every (clock, mode) over ``seeds`` (sim clock) and ``wall_seeds`` (wall clock)."""
    # Lazy import: optional extra (foxglove), imported when a recording starts.
    from ..recording import Recorder

    _warm()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mcap"
        Recorder(mcap=path).close()  # imports foxglove-sdk once, before anything is timed
        for clock, clock_seeds in (("sim", seeds), ("wall", wall_seeds)):
            for seed in clock_seeds:
                for mode in ("after", "tick"):  # interleaved: both modes meet the same machine load
                    rows.append(_one(int(seed), clock, mode, path))
    summary = {}
    label = {"after": "after the run (--record)", "tick": "tick by tick (--live)"}
    print(
        f"{'recording cost (medians)':38s} {'eps':>4s} {'episode s':>9s} {'rec ms':>7s} {'share %':>8s} {'max %':>6s} "
        f"{'CPU %':>6s} {'us/tick':>8s} {'CPU us':>7s} {'update ms':>9s} {'late p99':>8s}"
    )
    for clock in ("sim", "wall"):
        for mode in ("after", "tick"):
            part = [r for r in rows if r["clock"] == clock and r["mode"] == mode]
            if not part:
                continue

            def med(key, part=part):
                values = [r[key] for r in part if r[key] is not None]
                return float(np.median(values)) if values else None

            keys = ("episode_s", "recording_ms", "share_pct", "share_cpu_pct", "us_per_tick", "cpu_us_per_tick")
            s = {k: med(k) for k in (*keys, "update_median_ms", "recording_cpu_ms")}
            s["share_max_pct"] = max(r["share_pct"] for r in part)
            s["episodes"] = len(part)
            s["lateness_p99_ms"] = med("lateness_p99_ms") if clock == "wall" else None
            summary[f"{clock} clock, {label[mode]}"] = s
            late = "" if s["lateness_p99_ms"] is None else f"{s['lateness_p99_ms']:8.2f}"
            print(
                f"{clock + ' clock, ' + label[mode]:38s} {len(part):4d} {s['episode_s']:9.2f} {s['recording_ms']:7.1f} "
                f"{s['share_pct']:8.2f} {s['share_max_pct']:6.2f} {s['share_cpu_pct']:6.2f} {s['us_per_tick']:8.1f} "
                f"{s['cpu_us_per_tick']:7.1f} "
                f"{s['update_median_ms']:9.3f} {late}"
            )
    (out / "bench_recording.json").write_text(json.dumps({"summary": summary, "episodes": rows}, indent=2))
    return summary
