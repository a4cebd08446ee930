"""The pitch at regular instants (paper Fig. "Snapshots of Online Motion Planning Experiment")."""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidInputError
from ..world.field import Field
from . import style
from ._episode import EpisodeView, metrics_title, output_path
from .scene import Scene

__all__ = ["grid_shape", "plot_snapshots", "snapshot_times"]


def snapshot_times(result, interval: float = 1.4, *, max_panels: int | None = None) -> np.ndarray:
    """Instants ``0, interval, 2·interval, …`` up to the end of ``result``'s episode [s].

    Parameters
    ----------
    result : EpisodeResult
    interval : float, default 1.4
        The paper's spacing of its snapshots [s].
    max_panels : int, optional
        Keep at most this many (the first ones).

    Returns
    -------
    ndarray (n,)

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> snapshot_times(SimpleNamespace(history=None, t=np.arange(0, 4.0, 1 / 60))).round(1).tolist()
    [0.0, 1.4, 2.8]
    """
    if not interval > 0.0:
        raise InvalidInputError(f"interval: expected a time > 0 s, got {interval!r}")
    history = result.history
    if callable(history):
        history = history()
    t = np.asarray(history.t if history is not None else result.t, dtype=np.float64)
    t_end = float(t[-1]) if t.size else 0.0
    times = interval * np.arange(math.floor(t_end / interval + 1e-9) + 1)
    return times if max_panels is None else times[: max(int(max_panels), 1)]


def grid_shape(n: int, max_cols: int = 5) -> tuple[int, int]:
    """``(rows, cols)`` of the snapshot grid for ``n`` panels: rows of at most ``max_cols``,
    balanced (10 panels -> 2 x 5, 7 -> 2 x 4, 3 -> 1 x 3)."""
    n = max(int(n), 1)
    rows = math.ceil(n / max_cols)
    return rows, math.ceil(n / rows)


def plot_snapshots(
    result,
    path,
    interval: float = 1.4,
    *,
    max_panels: int | None = None,
    max_cols: int = 5,
    field: Field | None = None,
    robot_radius: float | None = None,
    dpi: int = 110,
):
    """A grid of pitch views every ``interval`` seconds of the episode.

    Each panel shows the controlled robot (yellow disc, red heading line), the other robots
    (dark discs; orange arrows = their velocity over 1 s, faint lines = their last 1.4 s),
    the active plan from that instant on (blue, dots 1 s apart), the realised path so far
    (pale yellow) and the goal (red star).

    Parameters
    ----------
    result : EpisodeResult
    path : str or os.PathLike
        PNG file to write.
    interval : float, default 1.4
        Time between panels [s] (the paper's 1.4 s).
    max_panels : int, optional
        Draw at most this many panels (the first ones).
    max_cols : int, default 5
        Panels per row.
    field : Field, optional
        Defaults to :meth:`Field.msl`.
    robot_radius : float, optional
        Defaults to the simulator's.
    dpi : int, default 110

    Returns
    -------
    pathlib.Path
    """
    plt = style.pyplot()
    out = output_path(path)
    view = EpisodeView.of(result, robot_radius)
    times = snapshot_times(result, interval, max_panels=max_panels)
    rows, cols = grid_shape(times.size, max_cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(3.3 * cols, 2.35 * rows + 0.9), squeeze=False, sharex=True, sharey=True
    )
    try:
        scene = None
        for k, ax in enumerate(axes.flat):
            if k >= times.size:
                ax.set_visible(False)
                continue
            scene = Scene(ax, view, result.goal, field, lw=0.7)
            scene.update(float(times[k]))
            ax.set_title(f"t = {times[k]:.1f} s", fontsize=8, pad=2)
            ax.tick_params(labelsize=6, length=2, pad=1)
            bottom = k + cols >= times.size  # no panel below this one
            if bottom:
                ax.xaxis.set_tick_params(labelbottom=True)
            ax.set_xlabel("x [m]" if bottom else "", fontsize=7, labelpad=1)
            ax.set_ylabel("y [m]" if k % cols == 0 else "", fontsize=7, labelpad=1)
        if scene is not None:
            handles, labels = scene.legend_handles()
            fig.legend(handles, labels, loc="lower center", ncol=len(labels), frameon=False, fontsize=7)
        fig.suptitle(f"Snapshots every {interval:g} s — " + metrics_title(result.metrics), fontsize=9)
        fig.tight_layout(rect=(0, 0.05 if rows > 1 else 0.08, 1, 1), h_pad=0.6, w_pad=0.4)
        fig.savefig(out, dpi=dpi)
    finally:
        plt.close(fig)
    return out
