"""One plan cycle in time-space (paper Fig. "Snapshots of Kinodynamic-RRT* Visualization on
RViz"): z is the absolute arrival time, green the explored tree, blue the chosen plan,
yellow its projection on the floor, black the obstacles swept along their prediction."""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidInputError
from ..world.field import Field
from . import style
from ._episode import EpisodeView, metrics_title, output_path, trajectory_points
from .field import field_outline
from .snapshots import grid_shape

__all__ = ["default_cycle", "plot_timespace", "plot_timespace_grid", "timespace_cycles", "tree_edge_points"]

#: Samples per tree edge (cubics: 16 points look smooth at figure size).
EDGE_SAMPLES = 16
#: Spacing of the obstacle circles along the time axis [s].
OBSTACLE_CIRCLE_EVERY = 1.0


def _has_tree(record) -> bool:
    tree = getattr(record, "tree", None)
    return tree is not None and len(tree) > 2  # more than root + direct goal edge


def default_cycle(result) -> int:
    """Index into ``result.plans`` of an early cycle worth drawing: the first whose tree is
    more than the direct edge, else the first with a trajectory, else 0."""
    for k, p in enumerate(result.plans):
        if _has_tree(p) and p.trajectory is not None:
            return k
    for k, p in enumerate(result.plans):
        if p.trajectory is not None:
            return k
    return 0


def timespace_cycles(result, n: int = 4) -> list[int]:
    """``n`` cycle indices spread over the episode, preferring cycles that grew a tree."""
    with_plan = [k for k, p in enumerate(result.plans) if p.trajectory is not None] or list(range(len(result.plans)))
    rich = [k for k in with_plan if _has_tree(result.plans[k])]

    def spread(pool: list[int], m: int) -> set[int]:
        if m <= 0 or not pool:
            return set()
        return {pool[i] for i in np.linspace(0, len(pool) - 1, min(m, len(pool))).round().astype(int)}

    if len(rich) >= n:
        return sorted(spread(rich, n))
    others = [k for k in with_plan if k not in set(rich)]
    return sorted(set(rich) | spread(others, n - len(rich)))


def tree_edge_points(tree, t_offset: float = 0.0, samples: int = EDGE_SAMPLES) -> np.ndarray:
    """Every tree edge sampled in time-space: (m - 1, samples, 3) points ``(x, y, t)``.

    ``t`` is ``t_offset`` plus the tree's arrival times (the planner's snapshot frame), so
    ``t_offset = record.t_snapshot`` gives episode time. The root has no edge.
    """
    child = np.flatnonzero(np.asarray(tree.parents) >= 0)
    if child.size == 0:
        return np.zeros((0, samples, 3))
    parent = np.asarray(tree.parents)[child]
    t_start = np.asarray(tree.arrival_times)[parent]
    duration = np.asarray(tree.arrival_times)[child] - t_start
    s = np.linspace(0.0, 1.0, samples)[None, :] * duration[:, None]  # (e, S) local time
    c = np.asarray(tree.edge_coeffs)[child]  # (e, 2, 4)
    sp = s[:, None, :]
    pos = c[:, :, 0:1] + sp * (c[:, :, 1:2] + sp * (c[:, :, 2:3] + sp * c[:, :, 3:4]))  # (e, 2, S)
    z = t_offset + t_start[:, None] + s
    return np.stack([pos[:, 0], pos[:, 1], z], axis=-1)


def _mask_outside(points: np.ndarray, bounds) -> np.ndarray:
    x0, x1, y0, y1 = bounds
    out = points.copy()
    bad = (out[..., 0] < x0) | (out[..., 0] > x1) | (out[..., 1] < y0) | (out[..., 1] > y1)
    out[bad] = np.nan
    return out


def _draw_cycle(ax, result, index: int, view: EpisodeView, field: Field, *, compact: bool = False) -> str:
    """Draw plan cycle ``index`` into 3-D axes ``ax``; returns a one-line caption."""
    # Lazy import: plotting libraries load only when a figure is drawn.
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    record = result.plans[index]
    traj = record.trajectory
    tree = record.tree
    z0 = float(record.t_effect)
    z_top = z0 + 1.0
    if traj is not None:
        z_top = max(z_top, traj.t_end)
    if tree is not None and len(tree):
        z_top = max(z_top, float(np.max(tree.arrival_times)) + record.t_snapshot)
    bounds = field.bounds
    # Draw in a fixed order (floor, obstacles, tree, plan) rather than by depth, so the
    # plan stays visible through the tree as in the paper's RViz view.
    ax.computed_zorder = False

    # Floor: the pitch lines and the floor's edge, lifted to the plan's start time.
    for line in field_outline(field):
        ax.plot(line[:, 0], line[:, 1], z0, color="#9e9e9e", lw=0.6, zorder=1)
    fx0, fx1, fy0, fy1 = bounds
    ax.plot([fx0, fx1, fx1, fx0, fx0], [fy0, fy0, fy1, fy1, fy0], z0, color="#616161", lw=0.8, zorder=1)

    # Obstacles: constant-velocity prediction from the snapshot (what the planner assumed),
    # drawn as circles of obstacle + robot radius (the region the robot's centre must avoid).
    if record.obstacles is not None and len(record.obstacles):
        obs = np.asarray(record.obstacles, dtype=np.float64)
        levels = np.arange(z0, z_top + 1e-9, OBSTACLE_CIRCLE_EVERY)
        a = np.linspace(0.0, 2.0 * math.pi, 33)
        rings, centres = [], []
        z_line = np.linspace(z0, z_top, 24)
        for x, y, vx, vy, rho in obs:
            r = rho + view.robot_radius
            for z in levels:
                dt = z - record.t_snapshot
                cx, cy = x + vx * dt, y + vy * dt
                rings.append(np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a), np.full(a.size, z)]))
            dt = z_line - record.t_snapshot
            centres.append(np.column_stack([x + vx * dt, y + vy * dt, z_line]))
        ring_lines = _mask_outside(np.asarray(rings), bounds)
        centre_lines = _mask_outside(np.asarray(centres), bounds)
        ax.add_collection3d(
            Line3DCollection(list(ring_lines), colors=style.OBSTACLE_COLOR, linewidths=0.7, alpha=0.75, zorder=2)
        )
        ax.add_collection3d(
            Line3DCollection(
                list(centre_lines), colors=style.OBSTACLE_COLOR, linewidths=0.6, alpha=0.5, linestyles="--", zorder=2
            )
        )

    n_nodes = 0
    if tree is not None and len(tree) > 1:
        edges = tree_edge_points(tree, record.t_snapshot)
        ax.add_collection3d(Line3DCollection(list(edges), colors=style.TREE_COLOR, linewidths=0.7, alpha=0.9, zorder=3))
        nodes = np.asarray(tree.states)
        ax.scatter(
            nodes[:, 0],
            nodes[:, 1],
            np.asarray(tree.arrival_times) + record.t_snapshot,
            s=3,
            color=style.TREE_COLOR,
            depthshade=False,
            zorder=3,
        )
        n_nodes = tree.n_nodes

    if traj is not None:
        t_plan = np.append(np.arange(traj.t0, traj.t_end, 0.05), traj.t_end)
        xy = trajectory_points(traj, dt=0.05)
        ax.plot(xy[:, 0], xy[:, 1], np.full(len(xy), z0), color=style.PROJECTION_COLOR, lw=2.0, zorder=4)
        ax.plot(xy[:, 0], xy[:, 1], t_plan[: len(xy)], color=style.PLAN_COLOR, lw=2.4, zorder=5)
        knots = traj.state(traj.knots)
        ax.scatter(knots[:, 0], knots[:, 1], traj.knots, s=14, color=style.PLAN_COLOR, depthshade=False, zorder=5)
        start = traj.start
        ax.scatter(
            [start[0]],
            [start[1]],
            [z0],
            s=40,
            color=style.ROBOT_COLOR,
            edgecolors="black",
            linewidths=0.6,
            depthshade=False,
            zorder=6,
        )
    goal = np.asarray(result.goal, dtype=np.float64)
    ax.plot([goal[0], goal[0]], [goal[1], goal[1]], [z0, z_top], color=style.GOAL_COLOR, lw=0.8, ls=":", zorder=4)
    if traj is not None:
        ax.scatter(
            [goal[0]], [goal[1]], [traj.t_end], s=60, marker="*", color=style.GOAL_COLOR, depthshade=False, zorder=6
        )

    ax.set_xlim(fx0, fx1)
    ax.set_ylim(fy0, fy1)
    ax.set_zlim(z0, z_top)
    ax.set_box_aspect((fx1 - fx0, fy1 - fy0, 0.7 * (fy1 - fy0)), zoom=1.0 if compact else 1.25)
    ax.set_xlabel("x [m]", labelpad=-4 if compact else 0)
    ax.set_ylabel("y [m]", labelpad=-4 if compact else 0)
    ax.set_zlabel("time [s]", labelpad=-2 if compact else 0)
    ax.tick_params(labelsize=6 if compact else 7, pad=-2 if compact else 0)
    arrival = f", arrives {traj.t_end:.2f} s" if traj is not None else ""
    if tree is None:
        tree_txt = "no tree kept"
    elif len(tree) == 2 and tree.goal_index == 1:
        tree_txt = "direct edge free"
    else:
        tree_txt = f"tree {n_nodes} nodes"
    return (
        f"cycle {index + 1}/{len(result.plans)}: snapshot t = {record.t_snapshot:.2f} s, "
        f"{tree_txt}, {getattr(record, 'label', record.status).lower()} ({record.action}), "
        f"{record.compute_ms:.1f} ms{arrival}"
    )


def _legend_handles():
    # Lazy import: plotting libraries load only when a figure is drawn.
    from matplotlib.lines import Line2D

    return (
        [
            Line2D([], [], color=style.PLAN_COLOR, lw=2.4),
            Line2D([], [], color=style.PROJECTION_COLOR, lw=2.0),
            Line2D([], [], color=style.TREE_COLOR, lw=1.0),
            Line2D([], [], color=style.OBSTACLE_COLOR, lw=1.0),
            Line2D([], [], ls="none", marker="o", ms=7, mfc=style.ROBOT_COLOR, mec="black"),
            Line2D([], [], ls="none", marker="*", ms=9, color=style.GOAL_COLOR),
        ],
        [
            "planned trajectory (x, y, t)",
            "its xy projection",
            "explored tree edges",
            "obstacles (+ robot radius), predicted",
            "plan start",
            "goal at arrival",
        ],
    )


def _require_plans(result) -> None:
    if not result.plans:
        raise InvalidInputError("result: expected an episode with at least one plan cycle, got none")


def plot_timespace(
    result,
    path,
    index: int | None = None,
    *,
    field: Field | None = None,
    robot_radius: float | None = None,
    elev: float = 22.0,
    azim: float = -60.0,
    dpi: int = 120,
):
    """A 3-D time-space view of one plan cycle: tree, plan, projection, swept obstacles.

    ``z`` is absolute episode time [s]. Green: every tree edge (the exact cubics the
    planner checked), sampled along its duration. Blue: the plan the cycle produced,
    dots at its knots. Yellow: its projection on the floor at the plan's start time.
    Black: each obstacle's constant-velocity prediction from the snapshot, as circles of
    obstacle + robot radius every 1 s joined by dashed centre lines — the plan has to
    thread between these tubes. The pitch's lines are drawn at the plan's start time.

    Parameters
    ----------
    result : EpisodeResult
        Trees are there only when the planner kept them (``KinoplanPlanner(...,
        keep_tree=True)``); without, the plan and obstacles are drawn alone.
    path : str or os.PathLike
        PNG file to write.
    index : int, optional
        Index into ``result.plans``; default :func:`default_cycle`.
    field : Field, optional
        Defaults to :meth:`Field.msl`.
    robot_radius : float, optional
        Defaults to the simulator's.
    elev, azim : float
        View angles [deg].
    dpi : int, default 120

    Returns
    -------
    pathlib.Path
    """
    plt = style.pyplot()
    out = output_path(path)
    _require_plans(result)
    index = default_cycle(result) if index is None else int(index)
    if not -len(result.plans) <= index < len(result.plans):
        raise InvalidInputError(f"index: expected a plan cycle in [0, {len(result.plans)}), got {index}")
    index %= len(result.plans)
    field = Field.msl() if field is None else field
    view = EpisodeView.of(result, robot_radius)
    fig = plt.figure(figsize=(9.5, 6.6))
    try:
        ax = fig.add_subplot(projection="3d")
        caption = _draw_cycle(ax, result, index, view, field)
        ax.view_init(elev=elev, azim=azim)
        handles, labels = _legend_handles()
        fig.legend(handles, labels, loc="lower center", ncol=3, frameon=False, fontsize=8)
        fig.suptitle("Kinodynamic RRT* in time-space\n" + caption, fontsize=10)
        fig.subplots_adjust(left=0.0, right=0.97, bottom=0.06, top=0.95)
        fig.savefig(out, dpi=dpi)
    finally:
        plt.close(fig)
    return out


def plot_timespace_grid(
    result,
    path,
    indices=None,
    *,
    n: int = 4,
    field: Field | None = None,
    robot_radius: float | None = None,
    elev: float = 22.0,
    azim: float = -60.0,
    dpi: int = 110,
):
    """Several plan cycles in time-space side by side (like the paper's RViz snapshots).

    Parameters
    ----------
    result : EpisodeResult
    path : str or os.PathLike
        PNG file to write.
    indices : sequence of int, optional
        Indices into ``result.plans``; default :func:`timespace_cycles` (``n`` cycles
        spread over the episode, preferring those that grew a tree).
    n : int, default 4
    field, robot_radius, elev, azim, dpi
        As :func:`plot_timespace`.

    Returns
    -------
    pathlib.Path
    """
    plt = style.pyplot()
    out = output_path(path)
    _require_plans(result)
    indices = timespace_cycles(result, n) if indices is None else [int(i) % len(result.plans) for i in indices]
    field = Field.msl() if field is None else field
    view = EpisodeView.of(result, robot_radius)
    rows, cols = grid_shape(len(indices), max_cols=3 if len(indices) != 4 else 2)
    fig = plt.figure(figsize=(5.6 * cols, 4.4 * rows + 0.8))
    try:
        for k, index in enumerate(indices):
            ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
            caption = _draw_cycle(ax, result, index, view, field, compact=True)
            ax.view_init(elev=elev, azim=azim)
            head, _, tail = caption.partition(": ")
            ax.set_title(head + "\n" + tail, fontsize=7, pad=0)
        handles, labels = _legend_handles()
        fig.legend(handles, labels, loc="lower center", ncol=6, frameon=False, fontsize=7)
        fig.suptitle("Plan cycles in time-space — " + metrics_title(result.metrics), fontsize=9)
        fig.subplots_adjust(left=0.0, right=0.96, bottom=0.05, top=0.93, wspace=0.08, hspace=0.1)
        fig.savefig(out, dpi=dpi)
    finally:
        plt.close(fig)
    return out
