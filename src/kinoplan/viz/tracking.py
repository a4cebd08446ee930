"""Time plots of an episode: planned against realised motion (paper Fig. "Planned and
Realized Trajectory") and a small summary of clearance, speed, tracking error and planning."""

from __future__ import annotations

import numpy as np

from ..tracking.reference import wrap_angle
from . import style
from ._episode import EpisodeView, metrics_title, output_path

__all__ = ["plot_episode_summary", "plot_tracking"]

_COMPONENT_COLORS = ("#1e88e5", "#e53935", "#8e24aa")
_ACTION_COLORS = {"new": style.PLAN_COLOR, "keep": "#fb8c00", "brake": "#e53935", "late": "#757575"}


def _switch_times(result) -> np.ndarray:
    """Times at which a new reference took over (plans and braking motions)."""
    return np.array(sorted(p.applied_at for p in result.plans if p.applied_at is not None and p.trajectory is not None))


def _mark_events(ax, result, switches: np.ndarray) -> None:
    for k, ts in enumerate(switches):
        ax.axvline(ts, color=style.SWITCH_COLOR, lw=0.7, alpha=0.5, zorder=0, label="plan switch" if k == 0 else None)
    t_goal = result.metrics.get("time_to_goal")
    if t_goal is not None:
        ax.axvline(t_goal, color="#2e7d32", lw=1.0, ls=":", zorder=0, label="goal reached")


def _without_events(ax):
    """Legend handles and labels of ``ax`` without the event lines (shown once per figure)."""
    pairs = [(h, lab) for h, lab in zip(*ax.get_legend_handles_labels()) if lab not in ("plan switch", "goal reached")]
    return [h for h, _ in pairs], [lab for _, lab in pairs]


def _heading_pair(measured: np.ndarray, planned: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Continuous headings: the measured one unwrapped, the planned one on the same branch."""
    real = np.unwrap(measured)
    return real, real + wrap_angle(planned - real)


def plot_tracking(result, path, *, dpi: int = 120):
    """Planned (dashed) against realised (solid) pose and velocity over time.

    The paper's Fig. "Planned and Realized Trajectory": the left column holds the pose
    ``x``, ``y`` [m] and heading ``θ`` [rad], the right column the world-frame velocity
    ``ẋ``, ``ẏ`` [m/s] and the body rate ``ω`` [rad/s]. "Planned" is the tracker's
    reference at each control tick, i.e. whichever plan was active then; thin grey lines
    mark the instants a new plan (or a braking motion) took over.

    Parameters
    ----------
    result : EpisodeResult
        From :func:`kinoplan.online.loop.run_episode`.
    path : str or os.PathLike
        PNG file to write; its folder is created.
    dpi : int, default 120

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    plt = style.pyplot()
    out = output_path(path)
    t = np.asarray(result.t, dtype=np.float64)
    pose, ref_pose = np.asarray(result.pose), np.asarray(result.ref_pose)
    vel, ref_vel = np.asarray(result.velocity), np.asarray(result.ref_velocity)
    theta, theta_ref = _heading_pair(pose[:, 2], ref_pose[:, 2]) if t.size else (pose[:, 2], ref_pose[:, 2])
    rows = [
        ((pose[:, 0], ref_pose[:, 0], "x [m]"), (vel[:, 0], ref_vel[:, 0], "ẋ [m/s]")),
        ((pose[:, 1], ref_pose[:, 1], "y [m]"), (vel[:, 1], ref_vel[:, 1], "ẏ [m/s]")),
        ((theta, theta_ref, "θ [rad]"), (vel[:, 2], ref_vel[:, 2], "ω [rad/s]")),
    ]
    switches = _switch_times(result)
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
    try:
        for i, row in enumerate(rows):
            for j, (real, planned, label) in enumerate(row):
                ax = axes[i, j]
                _mark_events(ax, result, switches)
                ax.plot(t, real, color=_COMPONENT_COLORS[i], lw=1.6, label="realised")
                ax.plot(t, planned, color="black", lw=1.0, ls="--", label="planned (reference)")
                ax.set_ylabel(label)
        axes[0, 0].set_title("Pose")
        axes[0, 1].set_title("Velocity (world frame)")
        for ax in axes[-1]:
            ax.set_xlabel("time [s]")
            if t.size:
                ax.set_xlim(t[0], t[-1])
        handles, labels = axes[0, 0].get_legend_handles_labels()
        order = [
            labels.index(n) for n in ("realised", "planned (reference)", "plan switch", "goal reached") if n in labels
        ]
        fig.legend(
            [handles[k] for k in order],
            [labels[k] for k in order],
            loc="lower center",
            ncol=len(order),
            frameon=False,
            bbox_to_anchor=(0.5, 0.0),
        )
        fig.suptitle("Planned and realised trajectory\n" + metrics_title(result.metrics), fontsize=10)
        fig.tight_layout(rect=(0, 0.04, 1, 1))
        fig.savefig(out, dpi=dpi)
    finally:
        plt.close(fig)
    return out


def plot_episode_summary(result, path, *, dpi: int = 120, robot_radius: float | None = None):
    """Four small panels: clearance, speed, tracking error and plan cycles over time.

    * clearance — smallest robot-to-obstacle surface distance [m] with the zero line
      (below it the discs overlapped);
    * speed — realised against planned ``|v|`` [m/s];
    * tracking error — distance between measured and reference position [m] and the
      heading error [rad];
    * plan cycles — each cycle's compute time [ms] at its snapshot time, coloured by what
      the loop did with it (new plan, keep the old one, brake, too late).

    Parameters
    ----------
    result : EpisodeResult
    path : str or os.PathLike
        PNG file to write.
    dpi : int, default 120
    robot_radius : float, optional
        Only used when the episode carries no simulator log; defaults to the simulator's.

    Returns
    -------
    pathlib.Path
    """
    plt = style.pyplot()
    out = output_path(path)
    view = EpisodeView.of(result, robot_radius)
    t = np.asarray(result.t, dtype=np.float64)
    switches = _switch_times(result)
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    try:
        ax = axes[0, 0]
        _mark_events(ax, result, switches)
        if view.clearance is not None and np.isfinite(view.clearance).any():
            gap = view.clearance
            ax.plot(view.t, gap, color="#37474f", lw=1.4, label="clearance")
            if np.any(gap < 0.0):
                ax.fill_between(view.t, gap, 0.0, where=gap < 0.0, color="#e53935", alpha=0.4, label="overlap")
            k = int(np.nanargmin(np.where(np.isfinite(gap), gap, np.nan)))
            ax.plot(view.t[k], gap[k], "v", color="#e53935", ms=6, label=f"min {gap[k]:.2f} m at {view.t[k]:.2f} s")
        ax.axhline(0.0, color="#e53935", lw=1.0)
        ax.set_ylabel("clearance [m]")
        ax.set_title("Robot-obstacle clearance (surface distance; < 0: overlap)")
        ax.legend(loc="best", fontsize=7)

        ax = axes[0, 1]
        _mark_events(ax, result, switches)
        ax.plot(
            t,
            np.hypot(result.velocity[:, 0], result.velocity[:, 1]),
            color=_COMPONENT_COLORS[0],
            lw=1.6,
            label="realised",
        )
        ax.plot(
            t,
            np.hypot(result.ref_velocity[:, 0], result.ref_velocity[:, 1]),
            color="black",
            lw=1.0,
            ls="--",
            label="planned",
        )
        ax.set_ylabel("speed [m/s]")
        ax.set_title("Speed")
        ax.legend(*_without_events(ax), loc="best", fontsize=7)

        ax = axes[1, 0]
        _mark_events(ax, result, switches)
        err = np.hypot(*(result.pose[:, :2] - result.ref_pose[:, :2]).T) if t.size else t
        ax.plot(t, err, color=_COMPONENT_COLORS[0], lw=1.4, label="position error [m]")
        if t.size:
            ax.plot(
                t,
                np.abs(wrap_angle(result.pose[:, 2] - result.ref_pose[:, 2])),
                color=_COMPONENT_COLORS[2],
                lw=1.0,
                label="heading error [rad]",
            )
        ax.set_ylabel("tracking error")
        ax.set_title("Tracking error (measured − reference)")
        ax.legend(*_without_events(ax), loc="best", fontsize=7)

        ax = axes[1, 1]
        for action, color in _ACTION_COLORS.items():
            cycles = [p for p in result.plans if p.action == action]
            if cycles:
                ax.scatter(
                    [p.t_snapshot for p in cycles],
                    [max(p.compute_ms, 1e-3) for p in cycles],
                    s=14,
                    color=color,
                    label=f"{action} ({len(cycles)})",
                    zorder=3,
                )
        ax.set_yscale("log")
        ax.set_ylabel("compute time [ms]")
        ax.set_title("Plan cycles")
        if result.plans:
            ax.legend(loc="upper right", fontsize=7)
        for ax in axes[-1]:
            ax.set_xlabel("time [s]")
        if t.size:
            axes[0, 0].set_xlim(t[0], t[-1])
        fig.suptitle("Episode summary\n" + metrics_title(result.metrics), fontsize=10)
        fig.tight_layout()
        fig.savefig(out, dpi=dpi)
    finally:
        plt.close(fig)
    return out
