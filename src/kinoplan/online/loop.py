"""Episodes: a simulator driven through the :class:`~kinoplan.online.navigator.Navigator`.

The paper's online experiment (§IV-D) runs three activities at their own rates: the
simulator (60 Hz), tracking (60 Hz) and planning (3 Hz). Here the simulator is any object
with the face of :class:`kinoplan.sim.Simulator` (``config.dt``, ``t``, ``snapshot()``,
``step(command)``, and for the metrics ``contacts``, ``min_clearance``,
``distance_to_goal``, ``history()``); :func:`run_episode` ticks it and calls
``Navigator.update`` at every control tick with what the simulator *measures*, exactly as a
robot's loop would. Nothing here imports a simulator.

Two clocks: ``"sim"`` (deterministic; the episode runs as fast as it computes) and
``"wall"`` (real time: ticks are paced on the wall clock, the planner runs in a worker
process, and control lateness is measured at every tick).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..errors import InvalidInputError
from ..limits import RobotLimits
from ..status import ReplanReason
from ..world.field import Field
from .config import OnlineConfig
from .navigator import Navigator, NavStatus, PlanRecord
from .protocol import Planner
from .safety import Action

if TYPE_CHECKING:
    from .orca import OrcaController

__all__ = ["EpisodeResult", "PlanRecord", "TickRecord", "run_episode"]


class TickRecord(NamedTuple):
    """What one control tick saw and did, for ``run_episode(on_tick=...)``: time ``t`` [s],
    measured ``pose`` and world-frame ``velocity`` ``(3,)``, the reference ``ref_pose`` and
    ``ref_velocity`` at ``t``, the body-frame ``command`` ``[u, v, r]``, the ``obstacles``
    observed ``(K, 5)``, the Navigator's ``status`` and the plan cycles that finished since
    the previous tick (``plans``)."""

    t: float
    pose: np.ndarray
    velocity: np.ndarray
    ref_pose: np.ndarray
    ref_velocity: np.ndarray
    command: np.ndarray
    obstacles: np.ndarray
    status: NavStatus
    plans: list[PlanRecord]


@dataclass
class EpisodeResult:
    """Everything an episode produced: metrics, per-tick log, plan cycles, sim history.

    ``metrics`` is what ``kinoplan simulate`` writes to ``metrics.json``. Its keys that
    code outside the repository reads: ``reached_goal`` (bool), ``collisions`` (int:
    contact events), ``min_clearance`` (m: smallest distance between the robot's and an
    obstacle's surfaces, negative when they overlapped), ``time_to_goal`` (s or None),
    ``replans`` (int), ``plan_time_ms`` and ``control_lateness_ms`` (each
    ``{"median": ..., "p99": ...}``). Counts by outcome: ``plan_statuses`` (by
    :attr:`PlanRecord.label <kinoplan.online.navigator.PlanRecord.label>`), ``fallbacks``
    (by :class:`~kinoplan.status.Action` value) and ``nav_statuses`` (by
    :class:`~kinoplan.NavStatus` name).
    """

    metrics: dict
    t: np.ndarray
    pose: np.ndarray  # (k, 3) measured x, y, theta
    velocity: np.ndarray  # (k, 3) measured world-frame velocity
    ref_pose: np.ndarray  # (k, 3)
    ref_velocity: np.ndarray  # (k, 3)
    command: np.ndarray  # (k, 3) body-frame u, v, r
    plans: list[PlanRecord]
    history: Any
    goal: np.ndarray
    lateness_ms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    robot_radius: float = 0.25
    statuses: list[NavStatus] = field(default_factory=list)
    update_ms: np.ndarray = field(default_factory=lambda: np.zeros(0))  # time inside update() per tick


def _stats(values) -> dict:
    a = np.asarray(values, dtype=np.float64)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return {"median": None, "p99": None}
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99))}


def _observation(snapshot) -> np.ndarray:
    return np.column_stack([snapshot.obstacle_positions, snapshot.obstacle_velocities, snapshot.obstacle_radii])


def run_episode(
    sim,
    goal_pose,
    planner: str | Planner | None = None,
    config: OnlineConfig | None = None,
    *,
    limits: RobotLimits | None = None,
    rng=None,
    keep_tree: bool = False,
    progress: Callable[[float], None] | None = None,
    log: bool = True,
    on_tick: Callable[[TickRecord], None] | None = None,
) -> EpisodeResult:
    """Drive ``sim``'s robot to ``goal_pose`` ``[x, y, θ]`` through a :class:`Navigator`.

    Parameters
    ----------
    sim : simulator
        kinoplan's :class:`~kinoplan.sim.Simulator` or anything with its face.
    goal_pose : (3,) array_like
    planner : str or Planner, optional
        Back end name or object (default ``"kinoplan"``); ``"orca"`` drives the robot with
        the ORCA baseline (:class:`~kinoplan.online.orca.OrcaController`) instead.
    config : OnlineConfig, optional
        Default: the product default.
    limits : RobotLimits, optional
        Default ``RobotLimits()`` (3 m/s, 3 m/s², 3 rad/s), inside kinoplan's simulated
        base (4 m/s, 3.5 m/s²).
    rng : seed or Generator
        The planner's randomness.
    log : bool
        Keep the per-tick log (pose, reference, command); ``False`` keeps memory flat for
        long runs (metrics only).
    on_tick : callable, optional
        Called with a :class:`TickRecord` at every control tick, after the command is
        computed and before the simulator steps (live viewers, recorders). On the wall
        clock its time counts against the tick, like the loop's own work.

    Returns
    -------
    EpisodeResult
        ``metrics`` hold ``reached_goal``, ``collisions`` (contact events),
        ``min_clearance`` [m], ``time_to_goal`` [s or None], ``replans``,
        ``plan_time_ms`` and ``control_lateness_ms`` (median and p99), and more.
    """
    config = config or OnlineConfig()
    goal_pose = np.asarray(goal_pose, dtype=np.float64)
    sim_dt = float(sim.config.dt)
    substeps = round(config.control_dt / sim_dt)
    if substeps < 1 or abs(substeps * sim_dt - config.control_dt) > 1e-9:
        raise InvalidInputError(
            f"f_control: expected the simulator rate {1 / sim_dt:g} Hz to be a whole multiple "
            f"of f_control, got {config.f_control:g} Hz"
        )
    snap = sim.snapshot()

    field_ = Field(length=float(snap.field_length), width=float(snap.field_width))
    nav: Navigator | OrcaController
    if planner == "orca":
        # Lazy import: the ORCA baseline loads only when asked for.
        from .orca import OrcaController

        nav = OrcaController(
            field_,
            float(snap.robot_radius),
            limits,
            goal_tolerance=config.goal_tolerance,
            goal_speed_tolerance=config.goal_speed_tolerance,
        )
    else:
        nav = Navigator(
            field=field_,
            robot_radius=float(snap.robot_radius),
            limits=limits,
            config=config,
            rng=rng,
            planner="kinoplan" if planner is None else planner,
            keep_tree=keep_tree,
        )
    runner = _Runner(sim, nav, config, goal_pose, substeps, progress, log)  # either controller face
    runner.on_tick = on_tick
    try:
        return runner.run()
    finally:
        nav.close()


class _Runner:
    def __init__(
        self, sim, nav: Navigator | OrcaController, config: OnlineConfig, goal_pose, substeps: int, progress, log: bool
    ):
        self.sim, self.nav, self.config, self.goal_pose = sim, nav, config, goal_pose
        self.substeps, self.progress, self.keep_log = substeps, progress, log
        self.dt = config.control_dt
        self.plans: list[PlanRecord] = []
        nav.on_plan = self.plans.append
        self.log: list[tuple] = []
        self.statuses: list[NavStatus] = []
        self.status_counts: dict[str, int] = {}
        self.lateness: list[float] = []
        self.update_ms: list[float] = []
        self.reached_at: float | None = None
        self.path_length = 0.0
        self.max_speed = 0.0
        self.track_err: list[float] = []
        self.on_tick: Callable[[TickRecord], None] | None = None
        self._plans_seen = 0

    def tick(self, t: float) -> None:
        sim, nav = self.sim, self.nav
        snap = sim.snapshot()
        pose = np.asarray(snap.robot_pose, dtype=np.float64)
        vel = np.asarray(snap.robot_velocity, dtype=np.float64)
        tick = time.perf_counter()
        observed = _observation(snap)
        cmd = nav.update(t, pose, vel, observed)
        self.update_ms.append((time.perf_counter() - tick) * 1e3)
        ref = nav.reference
        name = cmd.status.name
        self.status_counts[name] = self.status_counts.get(name, 0) + 1
        ref_pose = ref.pose(t) if ref is not None else pose
        self.track_err.append(float(np.hypot(*(pose[:2] - ref_pose[:2]))))
        if self.keep_log or self.on_tick is not None:
            ref_vel = ref.velocity(t) if ref is not None else np.zeros(3)
        if self.keep_log:
            self.log.append((t, pose, vel, ref_pose, ref_vel, cmd.body))
            self.statuses.append(cmd.status)
        if self.on_tick is not None:
            plans, self._plans_seen = self.plans[self._plans_seen :], len(self.plans)
            self.on_tick(TickRecord(t, pose, vel, ref_pose, ref_vel, cmd.body, observed, cmd.status, plans))
        before = pose[:2]
        for _ in range(self.substeps):
            sim.step(cmd.body)
        after = np.asarray(sim.robot_pose, dtype=np.float64)[:2]
        self.path_length += float(np.hypot(*(after - before)))
        self.max_speed = max(self.max_speed, float(np.hypot(*np.asarray(sim.robot_velocity)[:2])))
        if self.reached_at is None:
            v = np.asarray(sim.robot_velocity)
            if (
                sim.distance_to_goal <= self.config.goal_tolerance
                and math.hypot(v[0], v[1]) <= self.config.goal_speed_tolerance
            ):
                self.reached_at = float(sim.t)
        if self.progress is not None:
            self.progress(float(sim.t))

    def finished(self, t: float) -> bool:
        if self.reached_at is not None and t >= self.reached_at + self.config.settle_time:
            return True
        return t >= self.config.max_time

    def run(self) -> EpisodeResult:
        self.nav.set_goal(self.goal_pose)
        if self.nav.clock == "wall":
            return self._run_wall()
        k = 0
        while True:
            t = k * self.dt
            self.tick(t)
            k += 1
            if self.finished(k * self.dt):
                return self.result()

    def _run_wall(self) -> EpisodeResult:
        # Give the worker its start-up (it loads compiled kernels) before the clock runs,
        # as a robot would be switched on before kick-off; bounded, never required.
        end = time.monotonic() + 30.0
        while not getattr(self.nav, "worker_ready", True) and time.monotonic() < end:  # ORCA has no worker
            time.sleep(0.01)
        previous_switch = _set_switch_interval(0.0005)
        try:
            k = 0
            t_wall0 = time.perf_counter()
            while True:
                due = t_wall0 + k * self.dt
                while True:  # sleep until the tick is due (sleep releases the GIL)
                    now = time.perf_counter()
                    if now >= due:
                        break
                    time.sleep(min(due - now, 0.002))
                self.lateness.append((time.perf_counter() - due) * 1e3)
                self.tick(k * self.dt)
                k += 1
                if self.finished(k * self.dt):
                    return self.result()
        finally:
            _set_switch_interval(previous_switch)

    def result(self) -> EpisodeResult:
        sim, nav = self.sim, self.nav
        rows: list[Any] = list(zip(*self.log)) if self.log else [[] for _ in range(6)]
        arr = [np.asarray(r, dtype=np.float64) for r in rows]
        compute = [p.compute_ms for p in self.plans if p.reason is not ReplanReason.EMERGENCY]
        statuses: dict[str, int] = {}
        for p in self.plans:
            statuses[p.label] = statuses.get(p.label, 0) + 1
        lateness = np.asarray(self.lateness) if self.nav.clock == "wall" else np.zeros(len(self.track_err))
        err = np.asarray(self.track_err)
        metrics = {
            "reached_goal": self.reached_at is not None,
            "collisions": int(sim.contacts),
            "min_clearance": float(sim.min_clearance),
            "time_to_goal": self.reached_at,
            "replans": sum(p.reason is not ReplanReason.EMERGENCY for p in self.plans),
            "plan_time_ms": _stats(compute),
            "control_lateness_ms": _stats(lateness),
            "update_ms": _stats(self.update_ms),
            "clock": self.config.clock,
            "planner": nav.planner_name if isinstance(nav, Navigator) else nav.name,
            "plan_statuses": statuses,
            "fallbacks": {a.value: sum(p.action is a for p in self.plans) for a in Action if a is not Action.NEW},
            "replan_reasons": {
                r: sum(p.reason == r for p in self.plans) for r in sorted({p.reason for p in self.plans})
            },
            "nav_statuses": dict(sorted(self.status_counts.items())),
            "worker_restarts": nav.worker_restarts,
            "left_field": bool(getattr(sim, "left_field", False)),
            "path_length": self.path_length,
            "max_speed": self.max_speed,
            "tracking_error_m": {
                "median": float(np.median(err)) if err.size else None,
                "p99": float(np.percentile(err, 99)) if err.size else None,
            },
            "episode_time": float(sim.t),
            "final_distance_to_goal": float(sim.distance_to_goal),
        }
        return EpisodeResult(
            metrics=metrics,
            t=arr[0],
            pose=arr[1],
            velocity=arr[2],
            ref_pose=arr[3],
            ref_velocity=arr[4],
            command=arr[5],
            plans=self.plans,
            history=sim.history() if self.keep_log else None,
            goal=self.goal_pose,
            lateness_ms=lateness,
            robot_radius=float(sim.config.robot_radius),
            statuses=self.statuses,
            update_ms=np.asarray(self.update_ms),
        )


def _set_switch_interval(value: float) -> float:
    """Shorter GIL hand-over while the wall-clock loop runs."""
    old = sys.getswitchinterval()
    sys.setswitchinterval(value)
    return old
