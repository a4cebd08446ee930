"""One instant of an episode on the pitch, as updatable artists (shared by the snapshot
grid and the animation)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..world.field import Field
from . import style
from ._episode import EpisodeView
from .field import draw_field

__all__ = ["Scene"]

#: Obstacle velocity arrows are drawn as the displacement over this time [s].
ARROW_TIME = 1.0
#: Past motion of the obstacles shown as a faint trail [s].
OBSTACLE_TRAIL = 1.4


class Scene:
    """Field, goal, robot, obstacles, active plan and trails at one time, in 2-D axes.

    Build once per axes, then call :meth:`update` with a time; only artist data change,
    so an animation redraws cheaply.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    view : EpisodeView
    goal : array_like (2,) or (3,)
        Goal ``(x, y[, θ])``.
    field : Field, optional
        Defaults to :meth:`Field.msl`.
    lw : float, default 1.0
        Scale for line widths (smaller for small panels).
    """

    def __init__(self, ax, view: EpisodeView, goal, field: Field | None = None, *, lw: float = 1.0):
        # Lazy import: plotting libraries load only when a figure is drawn.
        from matplotlib.collections import EllipseCollection, LineCollection
        from matplotlib.lines import Line2D
        from matplotlib.patches import Circle

        self.ax, self.view = ax, view
        goal = np.asarray(goal, dtype=np.float64)
        draw_field(ax, field, lw=0.8 * lw)
        ax.plot(
            goal[0],
            goal[1],
            marker="*",
            ms=11 * lw,
            color=style.GOAL_COLOR,
            mec="white",
            mew=0.6 * lw,
            ls="none",
            zorder=2.0,
            label="goal",
        )
        k = view.obstacle_radii.size
        self.obstacle_trails = LineCollection(
            [], colors=style.OBSTACLE_COLOR, linewidths=0.8 * lw, alpha=0.45, zorder=2.1
        )
        ax.add_collection(self.obstacle_trails)
        (self.trail,) = ax.plot([], [], color=style.TRAIL_COLOR, lw=1.1 * lw, zorder=2.2, label="realised path")
        (self.plan,) = ax.plot(
            [],
            [],
            color=style.PLAN_COLOR,
            lw=1.8 * lw,
            zorder=2.3,
            marker="o",
            ms=2.2 * lw,
            markevery=20,
            label="active plan (dots 1 s apart)",
        )
        diameters = 2.0 * view.obstacle_radii
        self.obstacles = EllipseCollection(
            diameters,
            diameters,
            np.zeros(k),
            units="xy",
            offsets=np.zeros((k, 2)),
            offset_transform=ax.transData,
            facecolors=style.OBSTACLE_COLOR,
            edgecolors="#bdbdbd",
            linewidths=0.6 * lw,
            zorder=3.0,
        )
        ax.add_collection(self.obstacles)
        self.arrows = ax.quiver(
            np.zeros(k),
            np.zeros(k),
            np.zeros(k),
            np.zeros(k),
            angles="xy",
            scale_units="xy",
            scale=1.0 / ARROW_TIME,
            color="#ff7043",
            width=0.004 * lw,
            headwidth=4,
            headlength=4,
            headaxislength=3.5,
            zorder=3.1,
        )
        self.robot = Circle(
            (0.0, 0.0), view.robot_radius, facecolor=style.ROBOT_COLOR, edgecolor="black", lw=0.6 * lw, zorder=4.0
        )
        ax.add_patch(self.robot)
        self.heading = Line2D([], [], color=style.HEADING_COLOR, lw=1.4 * lw, zorder=4.1, solid_capstyle="round")
        ax.add_line(self.heading)

    def legend_handles(self):
        """Proxy artists and labels for a figure legend of this scene."""
        # Lazy import: plotting libraries load only when a figure is drawn.
        from matplotlib.lines import Line2D

        marker: dict[str, Any] = {"ls": "none", "marker": "o", "mec": "black", "mew": 0.6}
        handles = [
            Line2D([], [], ms=9, mfc=style.ROBOT_COLOR, **marker),
            Line2D([], [], ms=9, mfc=style.OBSTACLE_COLOR, **marker),
            Line2D([], [], color="#ff7043", lw=1.5),
            self.plan,
            self.trail,
            Line2D([], [], ls="none", marker="*", ms=11, color=style.GOAL_COLOR, mec="white"),
        ]
        labels = [
            "robot (red: heading)",
            "obstacle robots",
            f"obstacle velocity (× {ARROW_TIME:g} s)",
            self.plan.get_label(),
            self.trail.get_label(),
            "goal",
        ]
        return handles, labels

    def update(self, t: float) -> list:
        """Move every artist to time ``t`` [s]; returns the artists that changed."""
        view = self.view
        i = view.index(t)
        x, y, theta = view.robot_pose[i]
        self.robot.center = (x, y)
        reach = 1.8 * view.robot_radius
        self.heading.set_data([x, x + reach * np.cos(theta)], [y, y + reach * np.sin(theta)])
        self.trail.set_data(view.robot_pose[: i + 1, 0], view.robot_pose[: i + 1, 1])
        ahead = view.plan_ahead(view.t[i])
        self.plan.set_data(ahead[:, 0], ahead[:, 1])
        if view.obstacle_radii.size:
            p, v = view.obstacle_positions[i], view.obstacle_velocities[i]
            self.obstacles.set_offsets(p)
            self.arrows.set_offsets(p)
            self.arrows.set_UVC(v[:, 0], v[:, 1])
            j = view.index(view.t[i] - OBSTACLE_TRAIL)
            self.obstacle_trails.set_segments(list(np.swapaxes(view.obstacle_positions[j : i + 1], 0, 1)))
        return [self.robot, self.heading, self.trail, self.plan, self.obstacles, self.arrows, self.obstacle_trails]
