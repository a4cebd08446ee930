"""Concurrent online planning and tracking (paper section III-E, Fig. "Online Computation").

Three activities run at their own rates: the simulator (``sim.config.dt``, paper 60 Hz),
the PI tracker (``f_control``, paper 60 Hz) and the planner (``f_plan``, paper 3 Hz).

A plan cycle that starts at snapshot time ``t_s`` takes effect at ``t_e = t_s + L``
(``L = plan_latency``). It starts from the state the *current reference* predicts for
``t_e`` (not the stale measured state), so the new reference joins the old one exactly
where it takes over; only when the robot has fallen more than ``deviation_replan`` behind
its reference does the plan start from the measured state instead. Every reference is
swapped atomically at a control tick.

Failures never leave the robot in danger: when a cycle yields no plan (no solution,
invalid start, an exception, or a wall-clock plan that arrives too late), the loop keeps
the current reference if it stays free of contact for ``horizon_check`` seconds against
the newest snapshot, and otherwise switches to braking to rest.

Two clocks (:class:`~kinoplan.online.config.OnlineConfig`):

* ``"sim"`` — deterministic. The plan is computed synchronously at ``t_s`` and charged
  ``L`` of simulated time; the planner stops by tree size only.
* ``"wall"`` — real time. The control loop ticks at ``f_control`` on the wall clock
  while the planner runs in a thread beside it (its compiled loop releases the GIL);
  control lateness is measured at every tick.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..dynamics.braking import braking_trajectory
from ..dynamics.rotation import rotation_profile
from ..tracking.pi_tracker import PITracker
from ..tracking.reference import PoseReference, wrap_angle
from ..trajectory import Trajectory
from .config import OnlineConfig
from .planners import Planner, PlanReply, PlanRequest

__all__ = ["EpisodeResult", "PlanRecord", "run_episode"]


@dataclass
class PlanRecord:
    """One plan cycle. Times are episode times [s]."""

    t_snapshot: float
    t_effect: float
    status: str
    compute_ms: float
    action: str  # "new", "keep", "partial", "brake", "late"
    trajectory: Trajectory | None  # the reference translation adopted (episode time), if any
    obstacles: np.ndarray | None = None  # (K, 5): x, y, vx, vy, radius at the snapshot
    tree: Any = None
    applied_at: float | None = None


@dataclass
class EpisodeResult:
    """Everything an episode produced: metrics, per-tick log, plan cycles, sim history."""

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


def _stats(values) -> dict:
    a = np.asarray(values, dtype=np.float64)
    if a.size == 0:
        return {"median": None, "p99": None}
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99))}


class _Cycle:
    """The planning side of one cycle: build the request, run the planner, decide."""

    def __init__(self, planner: Planner, config: OnlineConfig, goal_pose: np.ndarray, keep_obstacles: bool):
        self.planner = planner
        self.config = config
        self.goal_pose = goal_pose
        self.goal_state = np.array([goal_pose[0], goal_pose[1], 0.0, 0.0])
        self.keep_obstacles = keep_obstacles
        self.previous: Trajectory | None = None

    def start_state(self, snapshot, reference: PoseReference, t_effect: float) -> np.ndarray:
        measured = snapshot.robot_state
        ref_now = reference.translation.state(snapshot.t)
        if np.hypot(*(measured[:2] - ref_now[:2])) > self.config.deviation_replan:
            lead = t_effect - snapshot.t  # fell behind: start from the measured motion
            return np.array(
                [measured[0] + measured[2] * lead, measured[1] + measured[3] * lead, measured[2], measured[3]]
            )
        return reference.translation.state(t_effect)

    def heading(self, reference: PoseReference, t_effect: float, duration: float):
        cfg = self.config
        theta0 = float(wrap_angle(reference.pose(t_effect)[2]))
        omega0 = float(np.clip(reference.velocity(t_effect)[2], -cfg.rotation_max_rate, cfg.rotation_max_rate))
        prof = rotation_profile(
            theta0,
            omega0,
            float(self.goal_pose[2]),
            max_rate=cfg.rotation_max_rate,
            max_accel=cfg.rotation_max_accel,
            wrap=True,
        )
        if cfg.sync_rotation and duration > prof.duration:
            prof = prof.stretched(duration)
        return prof

    def inflated(self, world):
        """The planning world: radii + ``safety_margin``, growing at ``uncertainty_growth``."""
        cfg = self.config
        if not world.n_obstacles or (cfg.safety_margin == 0.0 and cfg.uncertainty_growth == 0.0):
            return world
        return world.with_obstacles(
            [
                replace(
                    ob,
                    radius=ob.radius + cfg.safety_margin,
                    radius_growth=ob.radius_growth + cfg.uncertainty_growth,
                    growth_limit=min(ob.growth_limit, cfg.growth_limit),
                )
                for ob in world.obstacles
            ]
        )

    @staticmethod
    def escape_world(world, start: np.ndarray, start_time: float):
        """``world`` with every obstacle that already touches ``start`` shrunk to the
        current separation (no growth), or ``None`` when none touches it.

        A robot that is already in contact (a chaser caught it, or tracking error) must
        move away, not brake in place; against the shrunk obstacle the planner can leave
        but cannot drive deeper in.
        """
        changed, obstacles = False, []
        for ob in world.obstacles:
            gap = float(np.hypot(*(start[:2] - ob.position_at(start_time))))
            reach = float(ob.radius_at(start_time)) + world.robot_radius
            if gap <= reach + 1e-9:
                changed = True
                shrunk = gap - world.robot_radius - 1e-3
                if shrunk <= 0.0:
                    continue  # centres (nearly) coincide: no direction to keep clear of
                ob = replace(ob, radius=shrunk, radius_growth=0.0)
            obstacles.append(ob)
        return world.with_obstacles(obstacles) if changed else None

    def _ask(self, request: PlanRequest) -> PlanReply:
        tick = time.perf_counter()
        try:
            return self.planner(request)
        except Exception as exc:  # a planner bug must not stop the robot: it is a status
            return PlanReply(
                solved=False,
                status=f"EXCEPTION:{type(exc).__name__}",
                trajectory=None,
                compute_ms=(time.perf_counter() - tick) * 1e3,
            )

    def run(self, snapshot, reference: PoseReference, t_effect: float, budget: float | None) -> PlanRecord:
        t_s = snapshot.t
        world = snapshot.world()
        start = self.start_state(snapshot, reference, t_effect)
        previous = None if self.previous is None else self.previous.shifted(-t_s)
        request = PlanRequest(
            world=self.inflated(world),
            start=start,
            start_time=t_effect - t_s,
            goal=self.goal_state,
            previous=previous,
            budget=budget,
        )
        reply = self._ask(request)
        if not reply.solved and reply.status == "NO_SOLUTION" and self.config.retry_effort != 1.0:
            retry = self._ask(replace(request, effort=self.config.retry_effort))
            reply = replace(retry, compute_ms=retry.compute_ms + reply.compute_ms)
        if not reply.solved and reply.status in ("INVALID_START", "INVALID_GOAL") and request.world is not world:
            # Inside a margin (an obstacle came close): plan against the true radii instead.
            retry = self._ask(replace(request, world=world))
            reply = replace(retry, compute_ms=retry.compute_ms + reply.compute_ms)
        if not reply.solved and reply.status == "INVALID_START":
            escape = self.escape_world(world, start, request.start_time)
            if escape is not None:
                retry = self._ask(replace(request, world=escape))
                status = retry.status if retry.solved else reply.status
                reply = replace(
                    retry,
                    status=f"ESCAPE:{status}" if retry.solved else status,
                    compute_ms=retry.compute_ms + reply.compute_ms,
                )
        obstacles = None
        if self.keep_obstacles:
            obstacles = np.column_stack(
                [snapshot.obstacle_positions, snapshot.obstacle_velocities, snapshot.obstacle_radii]
            )
        if reply.solved and reply.trajectory is not None:
            traj = reply.trajectory.shifted(t_s)
            self.previous = traj
            return PlanRecord(t_s, t_effect, reply.status, reply.compute_ms, "new", traj, obstacles, reply.tree)
        # No plan. Candidates, in order of preference: keep the current reference, drive
        # the planner's partial plan (checked edges towards the goal), brake to rest.
        # Take the first that stays clear for horizon_check against the snapshot (with the
        # planning margins if possible); if none does, the one whose first contact comes
        # latest (braking in traffic is not safe by itself: a moving robot can still drive
        # into a stopped one).
        horizon = t_effect + self.config.horizon_check
        candidates = [("keep", reference.translation.after(t_effect))]
        if reply.partial is not None and reply.partial.duration > 0.0:
            candidates.append(("partial", reply.partial.shifted(t_s)))
        candidates.append(("brake", braking_trajectory(start, t0=t_effect, decel=self.config.brake_decel)))

        # Rank: clear of the inflated prediction, then clear of the bare one, then latest contact.
        def score(traj):
            probe = _extend(traj, horizon).shifted(-t_s)
            contact = world.first_contact(probe)
            margin_clear = math.isinf(contact) and math.isinf(request.world.first_contact(probe))
            return (margin_clear, math.isinf(contact), contact)

        scores = [score(traj) for _, traj in candidates]
        action, traj = candidates[max(range(len(candidates)), key=lambda i: (scores[i], -i))]
        if action != "keep":
            self.previous = traj if action == "partial" else None
        return PlanRecord(
            t_s,
            t_effect,
            reply.status,
            reply.compute_ms,
            action,
            None if action == "keep" else traj,
            obstacles,
            reply.tree,
        )


def _extend(traj: Trajectory, t_until: float) -> Trajectory:
    """``traj`` continued from its end state at constant velocity until ``t_until``."""
    if traj.t_end >= t_until:
        return traj
    return Trajectory.concatenate([traj, Trajectory.hold(traj.end, t0=traj.t_end, duration=t_until - traj.t_end)])


def run_episode(
    sim,
    goal_pose,
    planner: Planner,
    config: OnlineConfig | None = None,
    *,
    progress: Callable[[float], None] | None = None,
) -> EpisodeResult:
    """Drive ``sim``'s robot to ``goal_pose`` ``[x, y, θ]`` with ``planner`` and a PI tracker.

    Returns an :class:`EpisodeResult` whose ``metrics`` hold (DESIGN.md): ``reached_goal``,
    ``collisions`` (contact events), ``min_clearance`` [m], ``time_to_goal`` [s or None],
    ``replans``, ``plan_time_ms`` and ``control_lateness_ms`` (median and p99), and more.
    """
    config = config or OnlineConfig()
    goal_pose = np.asarray(goal_pose, dtype=np.float64)
    sim_dt = float(sim.config.dt)
    substeps = round(config.control_dt / sim_dt)
    if substeps < 1 or abs(substeps * sim_dt - config.control_dt) > 1e-9:
        from ..errors import InvalidInputError

        raise InvalidInputError(
            f"f_control: expected the simulator rate {1 / sim_dt:g} Hz to be a whole multiple "
            f"of f_control, got {config.f_control:g} Hz"
        )
    cycle = _Cycle(planner, config, goal_pose, keep_obstacles=True)
    if hasattr(planner, "warmup") and not (config.clock == "wall" and config.planner_process):
        planner.warmup()  # load compiled kernels before the clock starts (the worker does its own)
    tracker = PITracker(config.tracker)
    runner = _WallRunner if config.clock == "wall" else _SimRunner
    return runner(sim, cycle, tracker, config, progress).run()


class _Runner:
    def __init__(self, sim, cycle: _Cycle, tracker: PITracker, config: OnlineConfig, progress):
        self.sim, self.cycle, self.tracker, self.config, self.progress = sim, cycle, tracker, config, progress
        pose = np.asarray(sim.robot_pose, dtype=np.float64)
        self.reference = PoseReference.hold(pose, t0=0.0)
        self.plans: list[PlanRecord] = []
        self.log: list[tuple] = []
        self.lateness: list[float] = []
        self.reached_at: float | None = None
        self.dt = config.control_dt
        self.substeps = round(config.control_dt / float(sim.config.dt))

    def control_tick(self, t: float) -> None:
        sim, ref = self.sim, self.reference
        pose = np.asarray(sim.robot_pose, dtype=np.float64)
        cmd = self.tracker.update(t, pose, ref, self.dt)
        self.log.append((t, pose, np.asarray(sim.robot_velocity, dtype=np.float64), ref.pose(t), ref.velocity(t), cmd))
        for _ in range(self.substeps):
            sim.step(cmd)
        if self.reached_at is None:
            vel = np.asarray(sim.robot_velocity)
            if (
                sim.distance_to_goal <= self.config.goal_tolerance
                and math.hypot(vel[0], vel[1]) <= self.config.goal_speed_tolerance
            ):
                self.reached_at = float(sim.t)

    def adopt(self, record: PlanRecord, t: float) -> None:
        record.applied_at = t
        if record.trajectory is not None:
            duration = record.trajectory.t_end - record.t_effect
            heading = self.cycle.heading(self.reference, record.t_effect, duration)
            self.reference = PoseReference(record.trajectory, heading=heading, heading_t0=record.t_effect)

    def tick_done(self, t: float, ticks: int) -> bool:
        """Run the control tick at ``t``, report progress; whether the episode is over
        after ``ticks`` ticks."""
        self.control_tick(t)
        if self.progress is not None:
            self.progress(self.sim.t)
        return self.finished(ticks * self.dt)

    def finished(self, t: float) -> bool:
        if self.reached_at is not None and t >= self.reached_at + self.config.settle_time:
            return True
        return t >= self.config.max_time

    def result(self) -> EpisodeResult:
        sim = self.sim
        rows = list(zip(*self.log)) if self.log else [[] for _ in range(6)]
        arr = [np.asarray(r, dtype=np.float64) for r in rows]
        compute = [p.compute_ms for p in self.plans]
        actions = [p.action for p in self.plans]
        statuses: dict[str, int] = {}
        for p in self.plans:
            statuses[p.status] = statuses.get(p.status, 0) + 1
        lateness = np.asarray(self.lateness) if self.config.clock == "wall" else np.zeros(len(self.log))
        path = arr[1][:, :2] if len(self.log) else np.zeros((0, 2))
        metrics = {
            "reached_goal": self.reached_at is not None,
            "collisions": int(sim.contacts),
            "min_clearance": float(sim.min_clearance),
            "time_to_goal": self.reached_at,
            "replans": len(self.plans),
            "plan_time_ms": _stats(compute),
            "control_lateness_ms": _stats(lateness),
            "clock": self.config.clock,
            "planner": getattr(self.cycle.planner, "name", type(self.cycle.planner).__name__),
            "plan_statuses": statuses,
            "fallbacks": {a: actions.count(a) for a in ("keep", "partial", "brake", "late")},
            "left_field": bool(getattr(sim, "left_field", False)),
            "path_length": float(np.sum(np.hypot(*np.diff(path, axis=0).T))) if len(path) > 1 else 0.0,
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
            history=sim.history(),
            goal=self.cycle.goal_pose,
            lateness_ms=lateness,
            robot_radius=float(sim.config.robot_radius),
        )


class _SimRunner(_Runner):
    """Deterministic: plan synchronously, charge ``plan_latency`` of simulated time."""

    def run(self) -> EpisodeResult:
        cfg = self.config
        pending: PlanRecord | None = None
        k = 0
        while True:
            t = k * self.dt
            if pending is not None and t >= pending.t_effect - 1e-9:
                self.adopt(pending, t)
                pending = None
            if k % cfg.plan_every == 0 and self.reached_at is None:
                t_effect = t + cfg.latency_ticks * self.dt
                pending = self.cycle.run(self.sim.snapshot(), self.reference, t_effect, budget=None)
                self.plans.append(pending)
            k += 1
            if self.tick_done(t, k):
                return self.result()


class _WallRunner(_Runner):
    """Real time: control at ``f_control`` on the wall clock, planner in its own thread."""

    def run(self) -> EpisodeResult:
        if not self.config.planner_process:
            return self._run()
        from .worker import ProcessPlanner

        inner = self.cycle.planner
        with ProcessPlanner(inner) as remote:
            self.cycle.planner = remote
            try:
                return self._run()
            finally:
                self.cycle.planner = inner

    def _run(self) -> EpisodeResult:
        cfg = self.config
        lock = threading.Lock()
        stop = threading.Event()
        wake = threading.Event()
        box: dict[str, Any] = {"request": None, "reply": None}

        def planner_thread():
            while not stop.is_set():
                wake.wait(0.05)
                wake.clear()
                with lock:
                    job, box["request"] = box["request"], None
                if job is None:
                    continue
                snapshot, reference, t_effect = job
                record = self.cycle.run(snapshot, reference, t_effect, budget=0.8 * cfg.plan_latency)
                with lock:
                    box["reply"] = record

        worker = threading.Thread(target=planner_thread, name="kinoplan-planner", daemon=True)
        worker.start()
        previous_switch = _set_switch_interval(0.0005)
        pending: PlanRecord | None = None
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
                t = k * self.dt
                with lock:
                    record, box["reply"] = box["reply"], None
                if record is not None:
                    self.plans.append(record)
                    if t - record.t_effect > cfg.max_late:
                        record.action = "late"  # stale: its start state is long past
                    elif record.action != "keep":
                        pending = record
                if pending is not None and t >= pending.t_effect - 1e-9:
                    self.adopt(pending, t)
                    pending = None
                if k % cfg.plan_every == 0 and self.reached_at is None:
                    t_effect = t + cfg.latency_ticks * self.dt
                    with lock:
                        box["request"] = (self.sim.snapshot(), self.reference, t_effect)
                    wake.set()
                k += 1
                if self.tick_done(t, k):
                    return self.result()
        finally:
            stop.set()
            wake.set()
            worker.join(timeout=5.0)
            _set_switch_interval(previous_switch)


def _set_switch_interval(value: float) -> float:
    """Shorter GIL hand-over while the wall-clock loop runs, so the control thread gets
    the interpreter back quickly from the planner thread's Python glue."""
    import sys

    old = sys.getswitchinterval()
    sys.setswitchinterval(value)
    return old
