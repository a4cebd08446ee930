"""A GIF of an episode: the pitch, the robots moving, the active plan ahead and the trail."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..world.field import Field
from . import style
from ._episode import EpisodeView, metrics_title, output_path
from .scene import Scene

__all__ = ["animate", "frame_times"]

#: How long the GIF rests on its last frame before looping [s].
HOLD_LAST = 1.5


def frame_times(t_end: float, fps: float = 15.0, *, speed: float = 1.0, max_frames: int = 450) -> np.ndarray:
    """Episode times [s] of the animation's frames.

    One frame every ``speed / fps`` seconds of episode time (``speed = 1``: real time),
    the last instant included; when that exceeds ``max_frames``, the frames are spread
    evenly instead, so the playback runs faster than ``speed``.

    Examples
    --------
    >>> frame_times(2.0, fps=2).tolist()
    [0.0, 0.5, 1.0, 1.5, 2.0]
    >>> frame_times(100.0, fps=15, max_frames=10).size
    10
    """
    step = speed / fps
    n = math.floor(t_end / step + 1e-9) + 1
    times = step * np.arange(n)
    if times[-1] < t_end - 1e-9:
        times = np.append(times, t_end)
    if times.size > max_frames:
        times = np.linspace(0.0, t_end, max_frames)
    return times


def _writer_class():
    # Lazy import: plotting libraries load only when a figure is drawn.
    from matplotlib.animation import PillowWriter
    from PIL import Image

    class PaletteGifWriter(PillowWriter):
        """:class:`PillowWriter` that stores each frame as a ``colors``-entry palette image
        (a tenth of the memory of RGB, and the GIF it writes anyway) and holds the last
        frame for :data:`HOLD_LAST` seconds."""

        def __init__(self, *args, colors: int = 128, **kwargs):
            super().__init__(*args, **kwargs)
            self.colors = colors

        # PillowWriter keeps its frames in ``_frames`` (a list of PIL images), which its
        # type stubs do not declare.
        _frames: list[Any]

        def grab_frame(self, **savefig_kwargs):
            super().grab_frame(**savefig_kwargs)
            frame = self._frames[-1].convert("RGB")
            self._frames[-1] = frame.quantize(self.colors, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)

        def finish(self):
            # GIF delays are whole centiseconds: round the frame *start* times, so 15 fps
            # alternates 60 and 70 ms frames and keeps the right pace on average.
            starts = np.round(np.arange(len(self._frames) + 1) * 100.0 / self.fps) * 10
            durations = [int(d) for d in np.diff(starts)]
            durations[-1] = max(durations[-1], int(1000 * HOLD_LAST))
            self._frames[0].save(
                self.outfile,
                save_all=True,
                append_images=self._frames[1:],
                duration=durations,
                loop=0,
                optimize=False,
                disposal=1,
            )

    return PaletteGifWriter


def animate(
    result,
    path,
    fps: float = 15,
    *,
    speed: float = 1.0,
    max_frames: int = 450,
    dpi: int = 80,
    colors: int = 128,
    field: Field | None = None,
    robot_radius: float | None = None,
    progress: Callable[[int, int], None] | None = None,
):
    """Write a GIF of the episode (matplotlib's Pillow writer; no ffmpeg needed).

    Each frame shows the pitch, the controlled robot with its heading, the other robots
    with velocity arrows and short trails, the plan active at that instant (blue, from
    the robot on), the realised path, the goal, and a clock line with the robot's speed,
    its clearance and the plan cycle in force. The title carries the episode's metrics.

    Parameters
    ----------
    result : EpisodeResult
    path : str or os.PathLike
        GIF file to write.
    fps : float, default 15
        Frames per second of playback.
    speed : float, default 1.0
        Episode seconds per playback second (see :func:`frame_times`).
    max_frames : int, default 450
        Cap on frames; longer episodes play faster. 450 frames at ``dpi = 80`` make a GIF
        of a few MB rendered in well under a minute.
    dpi : int, default 80
        Frame resolution (the figure is 8 x 5.6 in: 640 x 448 px at 80).
    colors : int, default 128
        Palette size per frame.
    field : Field, optional
        Defaults to :meth:`Field.msl`.
    robot_radius : float, optional
        Defaults to the simulator's.
    progress : callable, optional
        Called as ``progress(frames_done, frames_total)`` after each frame.

    Returns
    -------
    pathlib.Path
    """
    if not fps > 0 or not speed > 0 or int(max_frames) < 2:
        raise InvalidInputError(
            f"fps, speed, max_frames: expected fps > 0, speed > 0 and max_frames >= 2, got "
            f"{fps!r}, {speed!r}, {max_frames!r}"
        )
    plt = style.pyplot()
    out = output_path(path)
    view = EpisodeView.of(result, robot_radius)
    times = frame_times(view.t_end, fps, speed=speed, max_frames=int(max_frames))
    fig, ax = plt.subplots(figsize=(8.0, 5.6))
    try:
        scene = Scene(ax, view, result.goal, field)
        handles, labels = scene.legend_handles()
        fig.legend(handles, labels, loc="lower center", ncol=3, frameon=False, fontsize=7)
        fig.suptitle(metrics_title(result.metrics), fontsize=8)
        clock = ax.set_title("", fontsize=9, family="monospace", loc="left")
        fig.subplots_adjust(left=0.07, right=0.99, bottom=0.17, top=0.90)
        writer = _writer_class()(fps=fps, colors=colors)
        with writer.saving(fig, str(out), dpi):
            for k, t in enumerate(times):
                scene.update(float(t))
                clock.set_text(_clock_text(view, result, float(t)))
                writer.grab_frame()
                if progress is not None:
                    progress(k + 1, times.size)
    finally:
        plt.close(fig)
    return out


def _clock_text(view: EpisodeView, result, t: float) -> str:
    i = view.index(t)
    speed = math.hypot(view.robot_velocity[i, 0], view.robot_velocity[i, 1])
    parts = [f"t = {view.t[i]:5.2f} s", f"speed {speed:4.2f} m/s"]
    if view.clearance is not None and math.isfinite(view.clearance[i]):
        parts.append(f"clearance {view.clearance[i]:5.2f} m")
    record = view.plan_at(view.t[i], computed=True)
    if record is not None:
        if record.tree is None:
            tree = ""
        elif len(record.tree) == 2 and record.tree.goal_index == 1:
            tree = ", direct edge"
        else:
            tree = f", tree {record.tree.n_nodes}"
        parts.append(f"plan {view.plan_number(record)}/{len(view.adopted)} ({record.action}{tree})")
    t_goal = result.metrics.get("time_to_goal")
    if t_goal is not None and view.t[i] >= t_goal:
        parts.append("goal reached")
    return "  ".join(parts)
