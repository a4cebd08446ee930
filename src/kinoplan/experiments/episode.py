"""One online episode from the command line: ``kinoplan simulate``.

Builds the paper's scenario (corner to corner among moving robots), runs the online loop
with the chosen planner and clock, and writes ``DIR/metrics.json`` (its keys:
:class:`kinoplan.online.loop.EpisodeResult`) plus a compact ``DIR/episode.npz`` log.
Settings can come from a TOML file with the sections ``[planner]``, ``[tracker]``,
``[sim]`` and ``[online]``; each maps onto the dataclass of the same name, and unknown
keys are refused.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..online.config import OnlineConfig
from ..online.loop import EpisodeResult, run_episode
from ..sim import PAPER_GOAL, paper_config
from . import settings
from .simulators import make_simulator, simulator_metrics

if TYPE_CHECKING:
    from ..recording import TickStream

__all__ = [
    "closing_on_error",
    "episode",
    "episode_goal",
    "load_config",
    "record_outputs",
    "run_cli",
    "start_live",
    "write_outputs",
]


def load_config(path: str | Path | None) -> dict:
    """Read a TOML file into resolved ``{"planner": PlannerConfig, "tracker": ..., "sim": ...,
    "online": ...}`` (see :mod:`kinoplan.experiments.settings`); ``{}`` for no file."""
    if path is None:
        return {}
    return settings.load(path).sections()


def episode_goal(goal_heading: float = math.pi / 2) -> np.ndarray:
    """The paper's goal pose ``[x, y, θ]``: the far corner, arriving facing ``goal_heading``."""
    return np.array([PAPER_GOAL[0], PAPER_GOAL[1], goal_heading])


def episode(
    *,
    seed: int = 0,
    planner: str = "kinoplan",
    n_obstacles: int | None = None,
    obstacle_speed: float | None = None,
    tree_size: int | None = None,
    clock: str | None = None,
    sections: dict | None = None,
    keep_tree: bool = False,
    goal_heading: float = math.pi / 2,
    progress=None,
    simulator: str = "kinematic",
    on_tick=None,
) -> EpisodeResult:
    """Run the paper's scenario once and return the :class:`EpisodeResult`.

    The robot starts facing +x and should arrive facing +y (``goal_heading``), so the
    heading profile, synchronised with the translation, is exercised too. ``sections``
    holds config dataclasses as resolved by :mod:`kinoplan.experiments.settings` (a given
    ``sim`` is used as is; absent ones are the paper's); ``n_obstacles``,
    ``obstacle_speed``, ``tree_size`` and ``clock`` override them only when not ``None``.
    ``simulator`` is ``"kinematic"`` or ``"mujoco"``
    (:func:`~kinoplan.experiments.simulators.make_simulator`); the metrics then also say
    which, with the simulator's own extra metrics. ``on_tick`` is passed to
    :func:`~kinoplan.online.loop.run_episode` (e.g. :func:`start_live`'s stream).
    """
    sections = dict(sections or {})
    online = sections.get("online", OnlineConfig())
    planner_cfg = sections.get("planner", online.planner)
    if tree_size is not None:
        planner_cfg = dataclasses.replace(planner_cfg, tree_size=tree_size)
    online = dataclasses.replace(online, planner=planner_cfg, tracker=sections.get("tracker", online.tracker))
    if clock is not None:
        online = dataclasses.replace(online, clock=clock)
    sim_cfg = sections.get("sim") or paper_config()
    flags = {"n_obstacles": n_obstacles, "obstacle_max_speed": obstacle_speed}
    if any(v is not None for v in flags.values()):
        sim_cfg = dataclasses.replace(sim_cfg, **{k: v for k, v in flags.items() if v is not None})
    # Independent streams: the obstacles' placement and motion depend on the seed alone,
    # so every planner meets the same episode for the same seed.
    sim_seed, planner_seed = np.random.SeedSequence(seed).spawn(2)
    sim = make_simulator(simulator, np.random.default_rng(sim_seed), sim_cfg)
    goal_pose = episode_goal(goal_heading)
    result = run_episode(
        sim,
        goal_pose,
        planner,
        online,
        rng=np.random.default_rng(planner_seed),
        keep_tree=keep_tree,
        progress=progress,
        on_tick=on_tick,
    )
    result.metrics.update(simulator_metrics(sim))
    return result


def write_outputs(result: EpisodeResult, out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / "metrics.json"
    path.write_text(json.dumps(result.metrics, indent=2))
    np.savez_compressed(
        out / "episode.npz",
        t=result.t,
        pose=result.pose,
        velocity=result.velocity,
        ref_pose=result.ref_pose,
        ref_velocity=result.ref_velocity,
        command=result.command,
        lateness_ms=result.lateness_ms,
    )
    return path


def start_live(recording: dict | None, *, clock: str, robot_radius: float = 0.25, goal=None):
    """``--live``: a :class:`~kinoplan.recording.TickStream` for ``episode(on_tick=...)``,
    serving ``ws://host:port`` (and writing ``--record``'s file too) tick by tick while
    the episode runs; ``None`` without ``--live``.

    On the simulated clock the stream holds each tick until its time has come, so the
    episode plays at its own speed for the viewer (its results do not change).
    """
    if not recording or not recording.get("live"):
        return None
    # Lazy import: the recorder (foxglove extra) loads only when recording.
    from ..recording import Recorder, TickStream

    rec = Recorder(
        mcap=recording.get("path"),
        live=True,
        host=recording["host"],
        port=recording["port"],
        robot_radius=robot_radius,
    )
    print(f"Foxglove live: open connection ws://{recording['host']}:{rec.port}", flush=True)
    return TickStream(rec, goal=goal, realtime=clock == "sim")


def closing_on_error(live: TickStream | None) -> contextlib.AbstractContextManager:
    """``with closing_on_error(live): episode(..., on_tick=live)``: when the episode fails
    or is interrupted, :func:`start_live`'s stream is closed (file finished, server
    stopped) before the error propagates (:meth:`~kinoplan.recording.TickStream.closing_on_error`);
    without ``--live`` (``live`` is ``None``) nothing is done."""
    return contextlib.nullcontext() if live is None else live.closing_on_error()


def record_outputs(result: EpisodeResult, recording: dict, episode_wall_s: float, live=None) -> list[Path]:
    """``--record FILE.mcap`` / ``--live``: report what recording cost against the
    episode's wall time, and return the file written.

    Without ``live`` the finished episode is written now, all ticks at once (the episode
    itself was not slowed). With ``live`` (:func:`start_live`'s stream, already fed tick
    by tick) the server stays up until Enter on a terminal, so a viewer can still scrub
    the last frame, then the file is finished. The share excludes the stream's waits.
    """
    path = recording.get("path")
    if live is None:
        # Lazy import: the recorder (foxglove extra) loads only when recording.
        from ..recording import record_episode

        summary = record_episode(result, path, start_ns=None)
        messages, cost, own, how = summary.messages, summary.wall_s, episode_wall_s, "after the run"
    else:
        rec = live.recorder
        try:
            live.flush()  # the last ticks, before the viewer is left with the final frame
            if sys.stdin is not None and sys.stdin.isatty():
                input("episode streamed; press Enter to stop the Foxglove server ")
        finally:
            rec.close()
        messages, cost, own, how = rec.messages, rec.busy_s, episode_wall_s - live.slept_s, "tick by tick"
    share = 100.0 * cost / own if own > 0 else float("nan")
    print(
        f"recording -> {path or 'live only'} ({messages} messages, {cost * 1e3:.0f} ms {how}, "
        f"{share:.1f} % of the episode's {own:.2f} s wall time)"
    )
    return [] if path is None else [Path(path)]


class _Progress:
    """A one-line terminal progress bar over simulated time (tqdm when available).

    It counts whole tenths of a second, so float rounding can never carry it past its total.
    """

    def __init__(self, total: float, label: str):
        self._total = max(1, round(total * 10))
        self._done = 0
        try:
            # Lazy import: optional extra (plots): progress bars.
            from tqdm import tqdm
        except ImportError:  # pragma: no cover - tqdm comes with the plots extra
            self._bar = None
        else:
            self._bar = tqdm(
                total=self._total,
                desc=label,
                leave=False,
                file=sys.stderr,
                bar_format=f"{{desc}} |{{bar}}| {{percentage:3.0f}}% of {total:g} sim-s, {{elapsed}}",
            )

    def __call__(self, t: float) -> None:
        now = min(int(t * 10), self._total)
        if self._bar is not None and now > self._done:
            self._bar.update(now - self._done)
            self._done = now

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def summary_line(m: dict) -> str:
    """One line of the episode's headline metrics; a metric that is ``None`` (e.g. no plan
    finished in a short wall-clock episode) reads ``n/a``."""

    def num(value, fmt: str, unit: str = "") -> str:
        return "n/a" if value is None else f"{value:{fmt}}{unit}"

    pt, cl = m["plan_time_ms"], m["control_lateness_ms"]
    return (
        f"reached_goal={m['reached_goal']} time_to_goal={num(m['time_to_goal'], '.2f', ' s')} "
        f"collisions={m['collisions']} min_clearance={num(m['min_clearance'], '.3f', ' m')} replans={m['replans']} "
        f"plan_time_ms median={num(pt['median'], '.2f')} p99={num(pt['p99'], '.2f')} "
        f"control_lateness_ms median={num(cl['median'], '.2f')} p99={num(cl['p99'], '.2f')}"
    )


def run_cli(args, resolved: settings.Settings | None = None) -> dict:
    """``kinoplan simulate``: one episode with ``resolved`` settings (from the command line's
    ``--config`` and flags when not given), then ``args.out``."""
    if resolved is None:
        resolved = settings.load(
            args.config,
            tree_size=args.tree_size,
            n_obstacles=args.obstacles,
            obstacle_speed=args.obstacle_speed,
            clock=args.clock,
        )
    online = resolved.online
    sim = getattr(args, "sim", "kinematic")
    bar = _Progress(online.max_time, f"simulate ({args.planner}, {online.clock} clock, {sim})")
    recording = None
    if getattr(args, "record", None) is not None or getattr(args, "live", False):
        recording = {"path": args.record, "live": args.live, "host": args.host, "port": args.port}
    sections = resolved.sections()
    radius = (sections.get("sim") or paper_config()).robot_radius
    live = start_live(recording, clock=online.clock, robot_radius=radius, goal=episode_goal())
    tick = time.perf_counter()
    try:
        with closing_on_error(live):
            result = episode(
                seed=args.seed,
                planner=args.planner,
                sections=sections,
                progress=bar,
                keep_tree=recording is not None,
                simulator=sim,
                on_tick=live,
            )
    finally:
        bar.close()
    wall = time.perf_counter() - tick
    path = write_outputs(result, args.out)
    print(summary_line(result.metrics))
    if recording:
        record_outputs(result, recording, wall, live)
    print(f"metrics -> {path}")
    return result.metrics
