"""kinoplan.viz: figures and animations of episodes (a front end; matplotlib lives here only).

Every function takes an :class:`~kinoplan.online.loop.EpisodeResult`, writes one file,
closes its figure and returns the file's :class:`~pathlib.Path`. Figures use the Agg
backend (:func:`kinoplan.viz.style.pyplot`), so they never open a window.

* :func:`draw_field` — the MSL pitch into any axes (used by every field plot).
* :func:`plot_tracking` — planned vs realised pose and velocity (paper Fig. "Planned and
  Realized Trajectory").
* :func:`plot_snapshots` — the pitch every 1.4 s (paper Fig. "Snapshots of Online Motion
  Planning Experiment").
* :func:`plot_timespace`, :func:`plot_timespace_grid` — tree, plan and obstacles in
  time-space (paper Fig. "Snapshots of Kinodynamic-RRT* Visualization on RViz").
* :func:`animate` — a GIF of the episode.
* :func:`plot_episode_summary` — clearance, speed, tracking error, plan cycles.

Importing this package does not import matplotlib; the functions do on first call.
"""

from .animation import animate
from .field import draw_field
from .snapshots import plot_snapshots, snapshot_times
from .timespace import plot_timespace, plot_timespace_grid
from .tracking import plot_episode_summary, plot_tracking

__all__ = [
    "animate",
    "draw_field",
    "plot_episode_summary",
    "plot_snapshots",
    "plot_timespace",
    "plot_timespace_grid",
    "plot_tracking",
    "snapshot_times",
]
