"""The RoboCup MSL pitch, drawn into any 2-D matplotlib axes."""

from __future__ import annotations

import math

import numpy as np

from ..world.field import Field
from . import style

__all__ = ["MSL_MARKINGS", "draw_field", "field_outline"]

#: Line markings [m] after the MSL rule book's field drawing (letters C..L there), for the
#: 18 x 12 m area of play. Only the drawing uses them; the planner sees the rectangle.
MSL_MARKINGS = {
    "penalty_area_width": 6.5,  # C
    "goal_area_width": 3.5,  # D
    "penalty_area_depth": 2.25,  # E
    "goal_area_depth": 0.75,  # F
    "corner_radius": 0.75,  # G
    "centre_circle_radius": 2.0,  # H / 2
    "penalty_mark_distance": 3.6,  # I
    "line_width": 0.125,  # K
    "goal_width": 2.0,  # inner width between the posts
    "goal_depth": 0.6,
}


def _arc(cx: float, cy: float, r: float, a0: float, a1: float, n: int = 64) -> np.ndarray:
    a = np.linspace(a0, a1, n)
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])


def field_outline(field: Field | None = None) -> list[np.ndarray]:
    """The pitch's line markings as polylines (each an (n, 2) array [m]).

    Shared by the 2-D drawing and the time-space view (which lifts them to a z level).

    Parameters
    ----------
    field : Field, optional
        Defaults to :meth:`Field.msl`. Markings are scaled down with the area of play
        when it is smaller than 18 x 12 m.

    Returns
    -------
    list of ndarray
        Area-of-play boundary, halfway line, centre circle, penalty and goal areas,
        corner arcs and both goals.

    Examples
    --------
    >>> lines = field_outline()
    >>> lines[0].shape
    (5, 2)
    """
    field = Field.msl() if field is None else field
    x0, x1, y0, y1 = field.play_bounds
    hx, hy = x1, y1
    play_length, play_width = x1 - x0, y1 - y0
    scale = min(1.0, play_length / 18.0, play_width / 12.0)
    m = {k: v * scale for k, v in MSL_MARKINGS.items()}
    lines = [
        np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]),
        np.array([[0.0, y0], [0.0, y1]]),
        _arc(0.0, 0.0, m["centre_circle_radius"], 0.0, 2.0 * math.pi, 128),
    ]
    for side in (-1.0, 1.0):
        line = side * hx
        for width, depth in (
            (m["penalty_area_width"], m["penalty_area_depth"]),
            (m["goal_area_width"], m["goal_area_depth"]),
        ):
            w = 0.5 * min(width, play_width)
            inner = line - side * depth
            lines.append(np.array([[line, -w], [inner, -w], [inner, w], [line, w]]))
        gw, gd = 0.5 * m["goal_width"], m["goal_depth"]
        lines.append(np.array([[line, -gw], [line + side * gd, -gw], [line + side * gd, gw], [line, gw]]))
        for corner_y in (-hy, hy):
            # quarter circle about the corner, opening towards the inside of the area of play
            towards = math.atan2(-math.copysign(1.0, corner_y), -side)
            lines.append(_arc(line, corner_y, m["corner_radius"], towards - math.pi / 4, towards + math.pi / 4, 24))
    return lines


def draw_field(ax, field: Field | None = None, *, margin: float = 0.0, lw: float = 1.0, zorder: float = 0.0):
    """Draw an MSL pitch into 2-D axes ``ax``: run-off, green area of play, white lines, goals.

    Sets equal aspect and the limits to the whole floor (plus ``margin``), hides the grid
    and labels the axes in metres.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    field : Field, optional
        Defaults to :meth:`Field.msl` (22 x 14 m floor, 18 x 12 m area of play).
    margin : float, default 0.0
        Extra space around the floor [m].
    lw : float, default 1.0
        Width of the white lines [pt].
    zorder : float, default 0.0
        Base z-order; lines are drawn just above it, so robots (z-order >= 2) sit on top.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.

    Examples
    --------
    >>> from kinoplan.viz import style
    >>> plt = style.pyplot()
    >>> fig, ax = plt.subplots()
    >>> _ = draw_field(ax)
    >>> [float(v) for v in ax.get_xlim()], ax.get_aspect()
    ([-11.0, 11.0], 1.0)
    >>> plt.close(fig)
    """
    # Lazy import: plotting libraries load only when a figure is drawn.
    from matplotlib.patches import Rectangle

    field = Field.msl() if field is None else field
    fx0, fx1, fy0, fy1 = field.bounds
    px0, px1, py0, py1 = field.play_bounds
    ax.add_patch(
        Rectangle((fx0, fy0), fx1 - fx0, fy1 - fy0, facecolor=style.RUNOFF_COLOR, edgecolor="none", zorder=zorder)
    )
    ax.add_patch(
        Rectangle((px0, py0), px1 - px0, py1 - py0, facecolor=style.FIELD_COLOR, edgecolor="none", zorder=zorder + 0.1)
    )
    for line in field_outline(field):
        ax.plot(line[:, 0], line[:, 1], color=style.LINE_COLOR, lw=lw, solid_capstyle="butt", zorder=zorder + 0.2)
    for dot in (
        (0.0, 0.0),
        (px0 + MSL_MARKINGS["penalty_mark_distance"], 0.0),
        (px1 - MSL_MARKINGS["penalty_mark_distance"], 0.0),
    ):
        ax.plot(*dot, "o", color=style.LINE_COLOR, ms=2.0, zorder=zorder + 0.2)
    ax.set_xlim(fx0 - margin, fx1 + margin)
    ax.set_ylim(fy0 - margin, fy1 + margin)
    ax.set_aspect("equal")
    ax.grid(False)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax
