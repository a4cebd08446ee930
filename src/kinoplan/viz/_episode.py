"""Reading an :class:`~kinoplan.online.loop.EpisodeResult` for drawing (no matplotlib here)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..sim.config import SimConfig
from ..trajectory import Trajectory

__all__ = ["EpisodeView", "metrics_title", "output_path"]


def output_path(path) -> Path:
    """``path`` as a :class:`Path`, its parent folder created."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    return out


def metrics_title(metrics: dict) -> str:
    """One line of the episode's headline metrics for a figure title."""
    parts = []
    if metrics.get("reached_goal"):
        parts.append(f"goal reached at {metrics['time_to_goal']:.2f} s")
    else:
        d = metrics.get("final_distance_to_goal")
        parts.append("goal not reached" + (f" ({d:.2f} m short)" if d is not None else ""))
    parts.append(f"contacts {metrics.get('collisions', 0)}")
    clearance = metrics.get("min_clearance")
    if clearance is not None and math.isfinite(clearance):
        parts.append(f"min clearance {clearance:.2f} m")
    plan_ms = (metrics.get("plan_time_ms") or {}).get("median")
    replans = metrics.get("replans")
    if replans is not None:
        parts.append(f"{replans} plans" + (f" (median {plan_ms:.2g} ms)" if plan_ms is not None else ""))
    if "path_length" in metrics:
        parts.append(f"path {metrics['path_length']:.1f} m")
    return " · ".join(parts)


@dataclass
class EpisodeView:
    """The arrays of one episode that every figure needs, looked up by time.

    Attributes
    ----------
    t : (k,) array
        Simulator sample times [s] (the start and every tick).
    robot_pose, robot_velocity : (k, 3) arrays
        Measured ``[x, y, θ]`` and world-frame ``[ẋ, ẏ, ω]``.
    obstacle_positions, obstacle_velocities : (k, K, 2) arrays
    obstacle_radii : (K,) array [m]
    robot_radius : float [m]
    clearance : (k,) array or None
        Robot-obstacle surface distance at each sample [m].
    adopted : list of PlanRecord
        The plans that became the reference (with a trajectory), in the order applied.
    """

    t: np.ndarray
    robot_pose: np.ndarray
    robot_velocity: np.ndarray
    obstacle_positions: np.ndarray
    obstacle_velocities: np.ndarray
    obstacle_radii: np.ndarray
    robot_radius: float
    clearance: np.ndarray | None
    adopted: list
    _applied: np.ndarray
    _computed: np.ndarray

    @classmethod
    def of(cls, result, robot_radius: float | None = None) -> EpisodeView:
        """Collect the view of ``result`` (an :class:`EpisodeResult`)."""
        history = result.history
        if callable(history):  # the simulator's ``history()`` method rather than its value
            history = history()
        if history is not None:
            t = np.asarray(history.t, dtype=np.float64)
            pose = np.asarray(history.robot_pose, dtype=np.float64)
            vel = np.asarray(history.robot_velocity, dtype=np.float64)
            obs_p = np.asarray(history.obstacle_positions, dtype=np.float64)
            obs_v = np.asarray(history.obstacle_velocities, dtype=np.float64)
            clearance = np.asarray(history.clearance, dtype=np.float64)
        else:  # no simulator log: the control-tick log, without obstacles
            t, pose, vel = result.t, result.pose, result.velocity
            obs_p = obs_v = np.zeros((t.size, 0, 2))
            clearance = None
        n_obs = obs_p.shape[1]
        defaults = SimConfig()
        radii = np.full(n_obs, defaults.obstacle_radius)
        for plan in result.plans:
            if plan.obstacles is not None and len(plan.obstacles) == n_obs:
                radii = np.asarray(plan.obstacles, dtype=np.float64)[:, 4].copy()
                break
        adopted = sorted(
            (p for p in result.plans if p.applied_at is not None and p.trajectory is not None),
            key=lambda p: p.applied_at,
        )
        applied = np.array([p.applied_at for p in adopted], dtype=np.float64)
        computed = np.array([p.t_snapshot for p in adopted], dtype=np.float64)
        return cls(
            t,
            pose,
            vel,
            obs_p,
            obs_v,
            radii,
            float(getattr(result, "robot_radius", defaults.robot_radius) if robot_radius is None else robot_radius),
            clearance,
            adopted,
            applied,
            computed,
        )

    @property
    def t_end(self) -> float:
        return float(self.t[-1]) if self.t.size else 0.0

    def index(self, t: float) -> int:
        """Row of the last sample at or before ``t`` (0 before the start)."""
        return int(np.clip(np.searchsorted(self.t, t + 1e-9, side="right") - 1, 0, max(self.t.size - 1, 0)))

    def plan_at(self, t: float, *, computed: bool = False):
        """The :class:`PlanRecord` whose trajectory is the reference at ``t``, or ``None``.

        With ``computed``, the newest adopted plan whose snapshot is at or before ``t``
        instead: what a live display shows as soon as the planner publishes it, up to
        ``plan_latency`` before the tracker switches to it.
        """
        keys = self._computed if computed else self._applied
        k = int(np.searchsorted(keys, t + 1e-9, side="right")) - 1
        return self.adopted[k] if k >= 0 else None

    def plan_number(self, record) -> int:
        """1-based position of ``record`` among the adopted plans (0 when absent)."""
        for i, p in enumerate(self.adopted):
            if p is record:
                return i + 1
        return 0

    def plan_ahead(self, t: float, dt: float = 0.05) -> np.ndarray:
        """Positions (n, 2) of the newest plan (``plan_at(t, computed=True)``) from ``t``
        (or its start, if later) to its end; empty if none."""
        record = self.plan_at(t, computed=True)
        if record is None:
            return np.zeros((0, 2))
        return trajectory_points(record.trajectory, t, dt)


def trajectory_points(traj: Trajectory, t_from: float | None = None, dt: float = 0.05) -> np.ndarray:
    """Positions (n, 2) of ``traj`` sampled every ``dt`` from ``t_from`` (default its start) to its end."""
    t0 = traj.t0 if t_from is None else max(float(t_from), traj.t0)
    if t0 >= traj.t_end:
        return traj.state(np.array([traj.t_end]))[:, :2]
    t = np.append(np.arange(t0, traj.t_end, dt), traj.t_end)
    return traj.state(t)[:, :2]
