"""``kinoplan demo``: the paper's dynamic experiment, with figures and an animation.

The controlled robot crosses the field from one corner to the other among 8 moving
robots, tracking at 60 Hz, on the deterministic simulated clock: with the product
settings (limits by construction, 10 Hz and event replanning) or, with
``--preset paper``, the paper's (3 Hz, 75 nodes, r = 0.5; its Table "Experiment
Settings"). Writes into DIR:

* ``metrics.json``, ``episode.npz`` — the episode's numbers;
* ``tracking.png`` — planned against realised pose and velocity (paper Fig. "Planned and
  Realized Trajectory");
* ``snapshots.png`` — the field every 1.4 s (paper Fig. "Snapshots ... on Gazebo");
* ``timespace.png`` — the tree and the plan in time-space (paper Fig. "... on RViz");
* ``episode.gif`` — an animation of the whole episode;
* with ``sim="mujoco"`` and ``frames=True``, ``frame_<t>s.png`` — MuJoCo's rendered view
  every 1.4 s (needs an OpenGL context: ``MUJOCO_GL=egl`` headless).
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

from ..errors import InvalidInputError
from ..online.config import OnlineConfig
from ..sim import paper_config
from .episode import (
    _Progress,
    closing_on_error,
    episode,
    episode_goal,
    record_outputs,
    start_live,
    summary_line,
    write_outputs,
)
from .simulators import rendered_frames

__all__ = ["run"]


def run(
    out_dir: str | Path = "out/demo",
    *,
    seed: int = 1,
    animation: bool = True,
    max_time: float | None = None,
    clock: str = "sim",
    preset: str = "product",
    sim: str = "kinematic",
    frames: bool = False,
    recording: dict | None = None,
) -> dict:
    # Lazy import: plotting libraries load only when a figure is drawn.
    from .. import viz

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    if preset not in ("product", "paper"):
        raise InvalidInputError(f"preset: expected 'product' or 'paper', got {preset!r}")
    if frames and sim != "mujoco":
        raise InvalidInputError(f"frames: rendered frames need sim='mujoco', got sim={sim!r}")
    online = OnlineConfig.paper() if preset == "paper" else OnlineConfig()
    sections = {"online": online if max_time is None else replace(online, max_time=max_time)}
    print(
        f"kinoplan demo: corner-to-corner crossing among 8 moving robots "
        f"(seed {seed}, {clock} clock, {preset} settings, {sim})"
    )
    bar = _Progress(40.0 if max_time is None else max_time, "episode")

    live = start_live(recording, clock=clock, robot_radius=paper_config().robot_radius, goal=episode_goal())
    tick = time.perf_counter()
    try:
        with closing_on_error(live):
            result = episode(
                seed=seed,
                planner="kinoplan",
                clock=clock,
                sections=sections,
                keep_tree=True,
                progress=bar,
                simulator=sim,
                on_tick=live,
            )
    finally:
        bar.close()
    wall = time.perf_counter() - tick
    print(f"episode simulated in {wall:.1f} s wall time")
    print(summary_line(result.metrics))
    files = [write_outputs(result, out)]
    if recording:  # --record / --live (Foxglove)
        files.extend(record_outputs(result, recording, wall, live))
    steps = [
        ("tracking.png", viz.plot_tracking),
        ("snapshots.png", viz.plot_snapshots),
        ("timespace.png", viz.plot_timespace),
    ]
    if animation:
        steps.append(("episode.gif", viz.animate))
    for name, fn in steps:
        tick = time.perf_counter()
        fn(result, out / name)
        files.append(out / name)
        print(f"  {name:<14} {time.perf_counter() - tick:5.1f} s")
    if frames:
        tick = time.perf_counter()

        files += rendered_frames(result, out)
        print(f"  frame_*.png    {time.perf_counter() - tick:5.1f} s")
    print(f"outputs -> {out}")
    return {"metrics": result.metrics, "files": [str(f) for f in files]}
