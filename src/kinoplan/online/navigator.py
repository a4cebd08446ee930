r"""The robot-facing runtime: observations in, body-frame commands out.

:class:`Navigator` is the paper's concurrent planning-and-tracking system (its §III-E and
figure "Online Computation") as one object that any robot loop can own: a real robot's
60 Hz loop, a ROS node, someone else's simulator, or kinoplan's own episode runner. The
caller owns the loop and the clock; at every control tick it passes the measured pose and
velocity and the observed obstacles, and sends the returned command to its base.

What happens in one :meth:`Navigator.update`
--------------------------------------------
1. **Observe.** Obstacle rows are taken as they are, or, from perception without
   velocities, estimated per id (:class:`~kinoplan.online.observation.ObstacleTracker`).
   Robots that keep heading at us are flagged as pursuers.
2. **Adopt** a plan whose effect time has come (replacing the reference atomically).
3. **Check** the reference in force against the newest observation (exact time-space
   first contact over ``contact_horizon``), and the robot's deviation from it.
4. **Replan** when the period is up, when contact is predicted, or when the robot has
   deviated. A plan starts at its *effect time* ``t_e`` from the state the current
   reference predicts for ``t_e`` (or, after a deviation, from the measured motion), so
   consecutive references join smoothly. On the sim clock the plan is computed now and
   takes effect ``plan_latency`` later; on the wall clock it is sent to a worker process
   with the measured latency as lead, and the reply is picked up by a later tick.
5. **Fall back** when a plan fails: rank keep / partial / brake / dodges
   (:mod:`kinoplan.online.safety`) by their first contact against the newest prediction.
   When the reference is predicted to collide before any new plan could take effect,
   the same ranking runs at once, on this tick.
6. **Track** the reference with the PI tracker (paper §III-D, Liu et al.) and return the
   command, saturated at the robot's limits.

Nothing here imports a simulator; :func:`kinoplan.online.loop.run_episode` drives
kinoplan's own simulator through these same calls.
"""

from __future__ import annotations

import gc
import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from enum import Enum
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validation import as_array, describe, finite_float
from ..dynamics.rotation import rotation_profile
from ..errors import InvalidInputError
from ..limits import RobotLimits
from ..status import ReplanReason, ReplyStatus, Retry, reply_label
from ..tracking.pi_tracker import PITracker
from ..tracking.reference import ConstantHeading, PoseReference, wrap_angle
from ..trajectory import Trajectory
from ..world.field import Field
from ..world.obstacles import MovingCircle, TrajectoryObstacle
from ..world.world import World
from . import safety
from .config import OnlineConfig
from .observation import ObstacleTracker
from .planners import make_planner
from .prediction import inflate, observed_world, pursuer_worlds
from .protocol import Planner, PlanReply, PlanRequest
from .safety import Action

if TYPE_CHECKING:  # the worker module loads only on the wall clock (see _start_worker)
    from .worker import PlannerWorker, ThreadWorker

__all__ = ["Command", "NavStatus", "Navigator", "PlanRecord"]


class NavStatus(Enum):
    """What the robot is doing, as reported with every :class:`Command`."""

    IDLE = "idle"  # no goal: the command is zero
    PLANNING = "planning"  # a goal, but no plan yet (wall clock: the worker is starting)
    DRIVING = "driving"  # following a plan (or the planner's partial plan)
    ARRIVED = "arrived"  # at the goal, holding it
    BRAKING = "braking"  # fallback: braking to rest
    EVADING = "evading"  # fallback: a dodge away from a predicted contact


@dataclass(frozen=True, slots=True)
class Command:
    """The runtime's answer to one tick.

    Attributes
    ----------
    t : float
        The tick's time [s] (the caller's clock).
    body : (3,) array
        ``[u, v, r]``: body-frame velocity command (m/s, m/s, rad/s), paper eq. 1.
    world : (3,) array
        ``[vx, vy, ω]``: the same in the world frame.
    status : NavStatus
    """

    t: float
    body: np.ndarray
    world: np.ndarray
    status: NavStatus


@dataclass
class PlanRecord:
    """One plan cycle. Times are in the caller's clock [s].

    Attributes
    ----------
    t_snapshot, t_effect : float
        The observation it planned from, and when its result takes over.
    status : ReplyStatus
        The planner's status (``SOLVED``, ``APPROXIMATE``, ``NO_SOLUTION``,
        ``INVALID_START``, ...), or a worker status (``WORKER_DIED``, ``WORKER_HUNG``); a
        ``str`` enum, so ``status == "SOLVED"`` holds. :attr:`label` adds the retry and
        the exception (``"BARE:SOLVED"``, ``"EXCEPTION:RuntimeError"``).
    compute_ms : float
        Planner time (wall clock: request to reply).
    action : Action
        What was adopted: a NEW plan, or a fallback (KEEP, PARTIAL, BRAKE, DODGE), or LATE.
    reason : ReplanReason
        Why it ran (``GOAL``, ``PERIODIC``, ``CONTACT``, ``DEVIATION``, ``EMERGENCY``); a
        ``str`` enum, so ``reason == "contact"`` holds.
    trajectory : Trajectory or None
        The translation adopted (caller's time base), if any.
    obstacles : (K, 5) array
        The observation planned against (x, y, vx, vy, radius at ``t_snapshot``).
    pursuers : (K,) bool array
    tree : PlanTree or None
        The planner's tree when it keeps one (``keep_tree``).
    applied_at : float or None
        When it took effect.
    retry : Retry or None
        Which of the runtime's retries produced the plan, if one did.
    error : str or None
        With ``EXCEPTION``: the type name of what the planner raised.
    """

    t_snapshot: float
    t_effect: float
    status: ReplyStatus
    compute_ms: float
    action: Action
    reason: ReplanReason
    trajectory: Trajectory | None
    obstacles: np.ndarray
    pursuers: np.ndarray
    tree: Any = None
    applied_at: float | None = None
    retry: Retry | None = None
    error: str | None = None

    @property
    def label(self) -> str:
        """The status as ``metrics.json`` counts it (``"SOLVED"``, ``"BARE:SOLVED"``, ...)."""
        return reply_label(self.status, retry=self.retry, error=self.error)


@dataclass
class _Pending:
    record: PlanRecord
    heading_from: float  # heading profile starts at t_effect


@dataclass
class _InFlight:
    t_snapshot: float
    t_effect: float
    reason: ReplanReason
    start: np.ndarray
    request: PlanRequest | None  # None for an emergency cycle, which asks no planner
    obstacles: np.ndarray
    pursuers: np.ndarray
    world_bare: World
    sent_wall: float = field(default_factory=time.perf_counter)


def _obstacle_rows(obstacles, obstacle_ids, name: str = "obstacles"):
    """(rows (K, 5) or None, positions (K, 2), radii (K,), ids or None) from the accepted
    forms; rows is None when velocities must be estimated."""
    if obstacles is None:
        return np.zeros((0, 5)), np.zeros((0, 2)), np.zeros(0), None
    if isinstance(obstacles, (list, tuple)) and obstacles and isinstance(obstacles[0], MovingCircle):
        for k, ob in enumerate(obstacles):
            if not isinstance(ob, MovingCircle):
                raise InvalidInputError(f"{name}[{k}]: expected a kinoplan.MovingCircle, got {describe(ob)}")
        rows = np.array([[*ob.position, *ob.velocity, ob.radius] for ob in obstacles], dtype=np.float64)
        return rows, rows[:, :2], rows[:, 4], None
    arr = as_array(obstacles, name)
    if arr.size == 0:
        arr = arr.reshape(0, 5)
    if arr.ndim != 2 or arr.shape[1] not in (3, 5):
        raise InvalidInputError(
            f"{name}: expected shape (K, 5) rows x, y, vx, vy, radius, or (K, 3) rows x, y, radius "
            f"with obstacle_ids, got shape {arr.shape}"
        )
    if np.any(arr[:, -1] < 0.0):
        raise InvalidInputError(f"{name}: expected radii >= 0 in the last column, got {arr[:, -1].min()!r}")
    if arr.shape[1] == 3:
        if obstacle_ids is None:
            raise InvalidInputError(
                f"obstacle_ids: expected ids (K,) for obstacles without velocities (shape {arr.shape}), got None"
            )
        return None, arr[:, :2], arr[:, 2], obstacle_ids
    return arr, arr[:, :2], arr[:, 4], obstacle_ids


#: Measurements beyond these are sensor faults, not situations [m, m/s, rad/s, rad, s]:
#: they are refused (InvalidInputError) before any arithmetic can overflow with them.
MAX_POSITION = 1e4
MAX_SPEED = 100.0
MAX_RATE = 1e3
MAX_ANGLE = 1e6
MAX_TIME = 1e9


def _bounded(values: np.ndarray, limit: float, name: str, what: str) -> None:
    if values.size:
        peak = max(map(abs, values.ravel().tolist()))  # finite already (as_array)
        if peak > limit:
            raise InvalidInputError(f"{name}: expected {what} within ±{limit:g}, got {peak:.6g}")


def _ids(obstacle_ids, k: int) -> list[int]:
    if obstacle_ids is None:
        return list(range(k))
    try:
        ids = [int(i) for i in obstacle_ids]
    except (TypeError, ValueError):
        raise InvalidInputError(f"obstacle_ids: expected {k} integers, got {describe(obstacle_ids)}") from None
    if len(ids) != k:
        raise InvalidInputError(f"obstacle_ids: expected {k} ids (one per obstacle row), got {len(ids)}")
    if len(set(ids)) != k:
        raise InvalidInputError(f"obstacle_ids: expected distinct ids, got {ids}")
    return ids


def cruise_seeds(start: np.ndarray, goal: np.ndarray, max_speed: float, max_accel: float) -> np.ndarray:
    """The corners of the straight accelerate-cruise-brake profile from ``start`` to a
    ``goal`` at rest: the state where acceleration ends and where braking begins.

    With hard limits, a single cubic edge from rest to rest takes at least 1.5 d / v_max
    (its peak speed is at mid-edge); through these two states the fitted edges are the
    trapezoid itself (constant acceleration, constant velocity, constant deceleration),
    so the time-optimal straight motion is in the tree whenever it is free. The start's
    velocity is projected on the line (its sideways part is the tree's business).
    """
    d_vec = goal[:2] - start[:2]
    d = float(np.hypot(*d_vec))
    if d < 1e-6 or not (math.isfinite(max_speed) and math.isfinite(max_accel)):
        return np.zeros((0, 4))
    u = d_vec / d
    v0 = max(0.0, float(start[2:] @ u))
    v = max_speed
    # Distance to reach v from v0 and to brake from v to rest.
    d_acc = max(v * v - v0 * v0, 0.0) / (2.0 * max_accel)
    d_brk = v * v / (2.0 * max_accel)
    if d_acc + d_brk > d:  # triangle: the peak speed where both meet
        v = math.sqrt(max(max_accel * d + 0.5 * v0 * v0, 0.0))
        d_acc = max(v * v - v0 * v0, 0.0) / (2.0 * max_accel)
        d_brk = d - d_acc
        corners = [d_acc]
    else:
        corners = [d_acc, d - d_brk]
    rows = [np.concatenate([start[:2] + s * u, v * u]) for s in corners if 1e-3 < s < d - 1e-3]
    return np.array(rows).reshape(-1, 4)


def corridor_seeds(
    start: np.ndarray, goal: np.ndarray, speed: float, offsets=(-1.5, -0.75, 0.75, 1.5), fractions=(0.2, 0.4, 0.6, 0.8)
) -> np.ndarray:
    """States beside the straight line to the goal, moving along it at ``speed``: a
    lattice at ``fractions`` of the way and lateral ``offsets`` [m].

    A sampling heuristic (the paper's future work): in traffic the best route is nearly
    always a swerve off the straight line at speed, which uniform samples over the whole
    field rarely hit with a small tree. Offered as seeds, each gets its best free parent
    like any sample, and the planner keeps only those that pay.
    """
    d_vec = goal[:2] - start[:2]
    d = float(np.hypot(*d_vec))
    if d < 1.0 or not math.isfinite(speed):
        return np.zeros((0, 4))
    u = d_vec / d
    n = np.array([-u[1], u[0]])
    rows = []
    for f in fractions:
        # Slower near the ends, where the robot accelerates and brakes.
        v = min(speed, math.sqrt(max(2.0 * 2.5 * min(f, 1.0 - f) * d, 0.0)))
        for off in offsets:
            p = start[:2] + f * d_vec + off * n
            rows.append([p[0], p[1], v * u[0], v * u[1]])
    return np.array(rows)


class Navigator:
    """Observations in, body-frame commands out: the online planner-and-tracker as one object.

    Parameters
    ----------
    field : Field, optional
        The floor the robot may use (default ``Field.msl()``).
    robot_radius : float
        [m] (default 0.25: an MSL robot fits a 0.5 m square).
    limits : RobotLimits, optional
        What the base can do (default ``RobotLimits()``); plans respect them by
        construction when ``config.respect_limits``, and commands are saturated at them.
    config : OnlineConfig, optional
        Rates, margins, fallbacks and planner settings (default: the product default;
        ``OnlineConfig.paper()`` is the paper's experiment).
    clock : {"sim", "wall"}, optional
        Overrides ``config.clock``. ``"sim"`` plans synchronously inside :meth:`update`
        and is deterministic given ``rng``; ``"wall"`` plans in a worker and
        :meth:`update` never waits for it.
    rng : None, int or numpy.random.Generator
        The planner's randomness.
    planner : str or Planner, optional
        A back end name (``"kinoplan"`` default, ``"static-replan"``, ``"direct"``,
        ``"sampling"``) or an object with the ``Planner`` protocol.

    Examples
    --------
    >>> import numpy as np, kinoplan as kp
    >>> with kp.Navigator(rng=0) as nav:
    ...     nav.set_goal([2.0, 0.0, 0.0])
    ...     for k in range(6):   # the first plan takes effect plan_latency (50 ms) later
    ...         cmd = nav.update(k / 60, pose=[0.0, 0.0, 0.0], velocity=[0.0, 0.0, 0.0],
    ...                          obstacles=np.array([[1.0, 3.0, 0.0, -0.5, 0.25]]))
    >>> cmd.status, cmd.body.shape
    (<NavStatus.DRIVING: 'driving'>, (3,))
    """

    def __init__(
        self,
        field: Field | None = None,
        robot_radius: float = 0.25,
        limits: RobotLimits | None = None,
        config: OnlineConfig | None = None,
        clock: str | None = None,
        rng=None,
        planner: str | Planner = "kinoplan",
        *,
        keep_tree: bool = False,
    ):
        if field is None:
            field = Field.msl()
        elif not isinstance(field, Field):
            raise InvalidInputError(f"field: expected a kinoplan.Field, got {describe(field)}")
        if limits is None:
            limits = RobotLimits()
        elif not isinstance(limits, RobotLimits):
            raise InvalidInputError(f"limits: expected a kinoplan.RobotLimits, got {describe(limits)}")
        if config is None:
            config = OnlineConfig()
        elif not isinstance(config, OnlineConfig):
            raise InvalidInputError(f"config: expected a kinoplan.OnlineConfig, got {describe(config)}")
        if clock is not None:
            if clock not in ("sim", "wall"):
                raise InvalidInputError(f"clock: expected 'sim' or 'wall', got {clock!r}")
            config = replace(config, clock=clock)
        self.field = field
        self.robot_radius = finite_float(robot_radius, "robot_radius")
        if self.robot_radius < 0.0:
            raise InvalidInputError(f"robot_radius: expected a number >= 0, got {self.robot_radius}")
        self.limits = limits
        self.config = config
        self.clock = config.clock
        self._planner = self._make_planner(planner, rng, keep_tree)
        # With hard limits the tracker may use all of them; otherwise it keeps its own caps within them.
        own = config.tracker
        self._tracker = PITracker(
            replace(
                own,
                max_speed=limits.max_speed if config.respect_limits else min(own.max_speed, limits.max_speed),
                max_rate=limits.max_rate if config.respect_limits else min(own.max_rate, limits.max_rate),
            )
        )
        self._obs = ObstacleTracker()
        self._worker: PlannerWorker | ThreadWorker | None = None
        if self.clock == "wall":
            self._start_worker()
            try:
                _warm_control(self)
            except Exception:  # a rehearsal must never keep the robot from starting
                pass
        elif hasattr(self._planner, "warmup"):
            self._planner.warmup()  # load compiled kernels now, not in the first tick
        self._goal: np.ndarray | None = None
        self._reference: PoseReference | None = None
        self._pending: _Pending | None = None
        self._inflight: _InFlight | None = None
        self._t_prev: float | None = None
        self._next_periodic = -math.inf
        self._last_request = -math.inf
        self._status = NavStatus.IDLE
        self._fallback: Action | None = None
        self._arrived = False
        self._rows = np.zeros((0, 5))
        self._pursuers = np.zeros(0, dtype=bool)
        self._accels: np.ndarray | None = None  # (K, 2) estimated accelerations, with prediction="pursuit"
        self._top: np.ndarray | None = None  # (K,) top speeds seen, likewise
        self._latencies: list[float] = []  # wall clock: request-to-reply [s], caller's clock
        self.last_plan: PlanRecord | None = None
        #: The newest plan cycles (bounded, so an hour of driving keeps memory flat).
        self.plans: deque[PlanRecord] = deque(maxlen=64)
        #: Called with every :class:`PlanRecord` as it is made (front ends log them).
        self.on_plan: Callable[[PlanRecord], None] | None = None
        self.counters = {"events": 0, "emergencies": 0, "late": 0, "worker_restarts": 0}
        self._adopted = False
        self._closed = False

    # -- construction helpers ---------------------------------------------------------------

    def _planner_limits(self) -> tuple[float, float]:
        if not self.config.respect_limits:
            return math.inf, math.inf
        return self.limits.max_speed * self.config.speed_reserve, self.limits.max_accel * self.config.accel_reserve

    def _make_planner(self, planner, rng, keep_tree: bool):
        if isinstance(planner, str):
            kwargs = {"keep_tree": True} if keep_tree and planner in ("kinoplan", "static-replan") else {}
            planner = make_planner(planner, self.config.planner, rng, **kwargs)
        elif not callable(planner):
            raise InvalidInputError(f"planner: expected a back end name or a Planner object, got {describe(planner)}")
        return Retrying(planner, self.config)

    def _start_worker(self) -> None:
        # Lazy import: multiprocessing and the worker (~25 ms of import) load only on the wall clock.
        from .worker import PlannerWorker, ThreadWorker

        if self.config.planner_process:
            self._worker = PlannerWorker(
                self._planner, deadline=self.config.reply_deadline, batch=self.config.planner_batch
            )
        else:
            self._worker = ThreadWorker(self._planner, deadline=self.config.reply_deadline)

    # -- public face --------------------------------------------------------------------------

    @property
    def trajectory(self) -> Trajectory | None:
        """The translation reference in force (caller's time base), or ``None``."""
        return None if self._reference is None else self._reference.translation

    @property
    def reference(self) -> PoseReference | None:
        """The pose reference in force (translation and heading), or ``None``."""
        return self._reference

    @property
    def obstacles(self) -> np.ndarray:
        """(K, 5) the newest obstacle estimate ``x, y, vx, vy, radius``."""
        return self._rows.copy()

    @property
    def pursuers(self) -> np.ndarray:
        """(K,) bool: which of :attr:`obstacles` are predicted as pursuers."""
        return self._pursuers.copy()

    @property
    def status(self) -> NavStatus:
        return self._status

    @property
    def goal(self) -> np.ndarray | None:
        return None if self._goal is None else self._goal.copy()

    @property
    def planner_name(self) -> str:
        return self._planner.name

    @property
    def worker_ready(self) -> bool:
        """Whether the wall-clock worker can take a request now (always True on the sim clock)."""
        return self._worker is None or self._worker.ready

    @property
    def worker_restarts(self) -> int:
        return 0 if self._worker is None else int(self._worker.restarts)

    def set_goal(self, goal) -> None:
        """Drive to ``goal`` ``[x, y, θ]`` (world frame; m, m, rad) from the next tick on."""
        g = as_array(goal, "goal")
        if g.shape != (3,):
            raise InvalidInputError(f"goal: expected shape (3,) [x, y, theta], got {describe(goal)}")
        x_min, x_max, y_min, y_max = self.field.bounds
        if not (x_min < g[0] < x_max and y_min < g[1] < y_max):
            raise InvalidInputError(f"goal: expected a position inside the field {self.field.bounds}, got {g[:2]}")
        self._goal = g.copy()
        self._arrived = False
        self._next_periodic = -math.inf  # plan at the next tick
        self._pending = None

    def clear_goal(self) -> None:
        """Stop driving to a goal: commands brake to rest and then stay zero."""
        self._goal = None
        self._arrived = False
        self._pending = None

    def update(self, t, pose, velocity, obstacles=None, obstacle_ids=None) -> Command:
        """One control tick: fold in what was measured at ``t``; the command to send.

        Parameters
        ----------
        t : float
            The measurement time [s] in the caller's clock; strictly increasing.
        pose : (3,) array_like
            Measured ``[x, y, θ]`` (world frame; m, m, rad).
        velocity : (3,) array_like
            Measured ``[vx, vy, ω]`` (world frame; m/s, m/s, rad/s).
        obstacles : (K, 5) array, list of MovingCircle, (K, 3) array with ids, or None
            Rows ``x, y, vx, vy, radius``; or rows ``x, y, radius`` with ``obstacle_ids``
            (velocities are then estimated per id). Rows of a (K, 5) array without ids
            are taken to keep their order from tick to tick (row k is robot k).
        obstacle_ids : (K,) ints, optional

        Returns
        -------
        Command
        """
        if self._closed:
            raise InvalidInputError("update: expected an open Navigator, got one that was closed")
        t = finite_float(t, "t")
        if self._t_prev is not None and not t > self._t_prev:
            raise InvalidInputError(f"t: expected a time after the previous tick {self._t_prev!r}, got {t!r}")
        pose = as_array(pose, "pose")
        velocity = as_array(velocity, "velocity")
        if pose.shape != (3,):
            raise InvalidInputError(f"pose: expected shape (3,) [x, y, theta], got {describe(pose)}")
        if velocity.shape != (3,):
            raise InvalidInputError(f"velocity: expected shape (3,) [vx, vy, omega], got {describe(velocity)}")
        _bounded(np.array([t]), MAX_TIME, "t", "a time [s]")
        _bounded(pose[:2], MAX_POSITION, "pose", "positions [m]")
        _bounded(pose[2:], MAX_ANGLE, "pose", "a heading [rad]")
        _bounded(velocity[:2], MAX_SPEED, "velocity", "speeds [m/s]")
        _bounded(velocity[2:], MAX_RATE, "velocity", "a turn rate [rad/s]")
        rows, positions, radii, ids = _obstacle_rows(obstacles, obstacle_ids)
        _bounded(positions, MAX_POSITION, "obstacles", "positions [m]")
        _bounded(radii, MAX_POSITION, "obstacles", "radii [m]")
        if rows is not None:
            _bounded(rows[:, 2:4], MAX_SPEED, "obstacles", "speeds [m/s]")
        ids = _ids(ids, positions.shape[0])
        velocities = None if rows is None else rows[:, 2:4]
        self._rows = self._obs.update(t, ids, positions, radii, velocities, robot_xy=pose[:2])
        self._pursuers = (
            self._obs.pursuing(ids) if self.config.prediction == "pursuit" else np.zeros(len(ids), dtype=bool)
        )
        if self.config.prediction == "pursuit":  # the runtime's own model: pursuit, turning, constant velocity
            self._accels, self._top = self._obs.accelerations(ids), self._obs.top_speeds(ids)
        else:
            self._accels = self._top = None
        dt = self.config.control_dt if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        state = np.array([pose[0], pose[1], velocity[0], velocity[1]])

        goal = self._goal
        if goal is None:
            return self._idle(t, pose, velocity, state, dt)
        if self._reference is None:
            self._reference = PoseReference.hold(pose, t0=t)
            self._tracker.reset()
        # From here on, while a goal is set, the reference is only ever replaced (_adopt).
        worker = self._worker
        if worker is not None:
            self._collect(worker, t)
        if self._pending is not None and t >= self._pending.record.t_effect - 1e-9:
            self._adopt(self._pending, t)
            self._pending = None
        self._check_arrival(goal, pose, velocity)

        world_bare: World | None = None
        reason: ReplanReason | None = None
        threat = math.inf
        if self.config.event_replan or self.config.evasion:
            world_bare = self._world(t)
            threat = self._threat(t, world_bare, self._reference)
        deviated = (
            float(np.hypot(*(state[:2] - self._reference.translation.state(t)[:2]))) > self.config.deviation_replan
        )
        if not self._arrived and t >= self._next_periodic - 1e-9:
            reason = ReplanReason.PERIODIC if self._next_periodic > -math.inf else ReplanReason.GOAL
        elif self.config.event_replan and threat < t + self.config.contact_horizon:
            reason = ReplanReason.CONTACT
        elif deviated and not self._arrived:
            reason = ReplanReason.DEVIATION
        if reason is not None and (reason.scheduled or t - self._last_request >= self.config.min_replan_interval):
            if world_bare is None:
                world_bare = self._world(t)
            self._plan(t, state, reason, deviated, world_bare, goal, self._reference)
            if reason is ReplanReason.CONTACT:
                self.counters["events"] += 1
        if self.config.evasion and threat < math.inf and world_bare is not None:  # threat: judged in world_bare
            self._emergency(t, state, threat, world_bare)

        cmd = self._tracker.update(t, pose, self._reference, dt)
        return self._command(t, cmd, pose)

    def close(self) -> None:
        """End the worker (for certain: SIGKILL after a short grace); idempotent."""
        if self._worker is not None:
            self._worker.close()
        self._closed = True

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- the tick's parts ---------------------------------------------------------------------

    def _idle(self, t, pose, velocity, state, dt) -> Command:
        speed = math.hypot(velocity[0], velocity[1])
        if speed > self.config.goal_speed_tolerance and self._reference is not None:
            # The goal was cleared while moving: brake along the current motion.
            if self._fallback is not Action.BRAKE:
                brake = safety.brake(state, t, self._brake_decel())
                self._reference = PoseReference(brake, heading=float(pose[2]), heading_t0=t)
                self._fallback = Action.BRAKE
            self._status = NavStatus.BRAKING
            cmd = self._tracker.update(t, pose, self._reference, dt)
            return self._command(t, cmd, pose, status=NavStatus.BRAKING)
        self._reference = None
        self._fallback = None
        self._tracker.reset()
        self._status = NavStatus.IDLE
        return Command(t=t, body=np.zeros(3), world=np.zeros(3), status=NavStatus.IDLE)

    def _command(self, t: float, body: np.ndarray, pose: np.ndarray, status: NavStatus | None = None) -> Command:
        theta = float(pose[2])
        c, s = math.cos(theta), math.sin(theta)
        world = np.array([c * body[0] - s * body[1], s * body[0] + c * body[1], body[2]])
        if status is None:
            if self._arrived:
                status = NavStatus.ARRIVED
            elif self._fallback is Action.BRAKE:
                status = NavStatus.BRAKING
            elif self._fallback is Action.DODGE:
                status = NavStatus.EVADING
            elif not self._adopted:
                status = NavStatus.PLANNING
            else:
                status = NavStatus.DRIVING
        self._status = status
        return Command(t=t, body=np.asarray(body, dtype=np.float64), world=world, status=status)

    def _brake_decel(self) -> float:
        return min(self.config.brake_decel, self.limits.max_accel)

    def _check_arrival(self, goal: np.ndarray, pose, velocity) -> None:
        cfg = self.config
        near = math.hypot(pose[0] - goal[0], pose[1] - goal[1]) <= cfg.goal_tolerance
        slow = math.hypot(velocity[0], velocity[1]) <= cfg.goal_speed_tolerance
        if near and slow:
            self._arrived = True
        elif self._arrived and not near:
            self._arrived = False  # pushed off the goal: drive back
            self._next_periodic = -math.inf

    def _world(self, t: float) -> World:
        """The bare prediction of the newest observation (``t = 0`` at ``t``)."""
        target = None
        if self._pursuers.any() and self._reference is not None:
            target = self._reference.translation
        return observed_world(
            self._rows,
            self.field,
            self.robot_radius,
            pursuers=self._pursuers,
            target=target,
            t0=t,
            horizon=max(3.0, self.config.horizon_check + 1.0),
            accelerations=self._accels,
            top_speeds=self._top,
        )

    def _planning_world(self, world_bare: World) -> World:
        cfg = self.config
        return inflate(world_bare, cfg.safety_margin, cfg.uncertainty_growth, cfg.growth_limit)

    def _threat(self, t: float, world_bare: World, reference: PoseReference) -> float:
        """First predicted contact [caller's time] of ``reference`` (the one in force) over
        ``contact_horizon``, against the prediction with the safety margin (no growth)."""
        horizon = self.config.contact_horizon
        probe = safety.extend(reference.translation.after(t), t + horizon).shifted(-t)
        if probe.t_end > horizon:
            probe = _until(probe, horizon)
        # A margin on every obstacle is the same contact test as a robot grown by it.
        world = world_bare.with_robot_radius(world_bare.robot_radius + self.config.safety_margin)
        contact = world.first_contact(probe)
        return t + contact if math.isfinite(contact) else math.inf

    def _start_state(
        self, t: float, t_effect: float, state: np.ndarray, deviated: bool, reference: PoseReference
    ) -> np.ndarray:
        if deviated:
            lead = t_effect - t
            return np.array([state[0] + state[2] * lead, state[1] + state[3] * lead, state[2], state[3]])
        return reference.translation.state(t_effect)

    def _lead(self) -> float:
        """How far ahead a plan's effect time is set [s]."""
        if self.clock == "sim" or len(self._latencies) < 3:
            return self.config.plan_latency
        recent = np.asarray(self._latencies[-20:])
        # The 90th percentile of measured latencies plus one tick, within sane bounds.
        return float(np.clip(np.percentile(recent, 90) + self.config.control_dt, self.config.control_dt, 0.5))

    def _plan(
        self,
        t: float,
        state: np.ndarray,
        reason: ReplanReason,
        deviated: bool,
        world_bare: World,
        goal: np.ndarray,
        reference: PoseReference,
    ) -> None:
        """Plan (sim clock) or request a plan (wall clock) towards ``goal`` from the state
        that ``reference``, the one in force, predicts for the effect time."""
        cfg = self.config
        if reason.scheduled:
            base = t if self._next_periodic == -math.inf else self._next_periodic
            self._next_periodic = max(base + cfg.plan_period, t + 0.5 * cfg.plan_period)
        if self._worker is not None and (self._inflight is not None or not self._worker.ready):
            return  # one request at a time; the safety layer covers the gap
        self._last_request = t
        t_effect = t + self._lead()
        start = self._start_state(t, t_effect, state, deviated, reference)
        planning = self._planning_world(world_bare)
        goal_state = np.array([goal[0], goal[1], 0.0, 0.0])
        vmax, amax = self._planner_limits()
        seeds = cruise_seeds(start, goal_state, vmax, amax) if cfg.cruise_seeds else None
        if cfg.corridor_seeds and math.isfinite(vmax):
            corridor = corridor_seeds(start, goal_state, vmax)
            seeds = corridor if seeds is None else np.concatenate([seeds, corridor])
        previous = None
        if reference.translation.duration > 0.0:
            previous = reference.translation.shifted(-t)
        request = PlanRequest(
            world=planning,
            bare_world=world_bare,
            start=start,
            start_time=t_effect - t,
            goal=goal_state,
            previous=previous,
            budget=None if self.clock == "sim" else 0.8 * max(self._lead(), cfg.control_dt),
            seeds=seeds,
            max_speed=vmax,
            max_accel=amax,
        )
        flight = _InFlight(t, t_effect, reason, start, request, self._rows.copy(), self._pursuers.copy(), world_bare)
        if self._worker is None:
            self._decide(flight, self._planner(request), t)
        elif self._worker.submit(request):
            self._inflight = flight

    def _collect(self, worker: PlannerWorker | ThreadWorker, t: float) -> None:
        """Wall clock: pick up the worker's reply, if it has come."""
        if self._inflight is None:
            worker.ready  # noqa: B018 - lets it notice death and restart
            return
        reply = worker.poll()
        if reply is None:
            return
        flight, self._inflight = self._inflight, None
        self._latencies.append(t - flight.t_snapshot)
        if len(self._latencies) > 200:
            del self._latencies[:100]
        if reply.status.worker_failed:
            self.counters["worker_restarts"] += 1
        if t - flight.t_effect > self.config.max_late:
            self.counters["late"] += 1
            self._record(flight, reply, Action.LATE, None)
            return
        self._decide(flight, reply, t)

    def _record(self, flight: _InFlight, reply: PlanReply, action: Action, traj: Trajectory | None) -> PlanRecord:
        record = PlanRecord(
            t_snapshot=flight.t_snapshot,
            t_effect=flight.t_effect,
            status=reply.status,
            compute_ms=float(reply.compute_ms),
            action=action,
            reason=flight.reason,
            trajectory=traj,
            obstacles=flight.obstacles,
            pursuers=flight.pursuers,
            tree=reply.tree,
            retry=reply.retry,
            error=reply.error,
        )
        self.last_plan = record
        self.plans.append(record)
        if self.on_plan is not None:
            self.on_plan(record)
        return record

    def _decide(self, flight: _InFlight, reply: PlanReply, t_now: float) -> None:
        t_s = flight.t_snapshot
        if reply.solved and reply.trajectory is not None:
            traj = reply.trajectory.shifted(t_s)
            record = self._record(flight, reply, Action.NEW, traj)
            self._pending = _Pending(record, flight.t_effect)
            if t_now >= flight.t_effect - 1e-9:
                self._adopt(self._pending, t_now)
                self._pending = None
            return
        # No plan: rank the fallbacks from the effect time on against the newest prediction.
        goal, reference = self._driving()
        t_e = max(flight.t_effect, t_now)
        start = reference.translation.state(t_e)
        candidates = self._candidates(goal, reference, t_s, t_e, start, reply.partial)
        horizon = t_e - t_s + self.config.horizon_check
        bares, plannings = self._judging_worlds(
            flight.world_bare, flight.pursuers, flight.obstacles, candidates, horizon
        )
        best, _ = safety.choose(candidates, plannings, bares, horizon)
        action, traj = candidates[best]
        traj = traj.shifted(t_s)
        record = self._record(flight, reply, action, None if action is Action.KEEP else traj)
        if action is not Action.KEEP:
            self._pending = _Pending(record, t_e)
            if t_now >= t_e - 1e-9:
                self._adopt(self._pending, t_now)
                self._pending = None

    def _judging_worlds(self, world_bare: World, pursuers, rows, candidates, horizon: float):
        """Per candidate, the bare and the planning prediction in which every pursuer
        chases that candidate (one shared pair when nobody pursues)."""
        if pursuers is None or not np.any(pursuers):
            return world_bare, self._planning_world(world_bare)
        extended = [safety.extend(traj, horizon) for _, traj in candidates]
        bares = pursuer_worlds(world_bare, pursuers, rows, extended, horizon + 0.1)
        return bares, [self._planning_world(w) for w in bares]

    def _candidates(
        self,
        goal: np.ndarray,
        reference: PoseReference,
        t_s: float,
        t_e: float,
        start: np.ndarray,
        partial: Trajectory | None,
    ) -> list[tuple[Action, Trajectory]]:
        """Fallback candidates from ``start`` at ``t_e``, in the snapshot frame (t_s = 0):
        keep ``reference`` (the one in force), the planner's partial plan, brake, dodges."""
        cfg = self.config
        e = t_e - t_s
        out: list[tuple[Action, Trajectory]] = [(Action.KEEP, reference.translation.after(t_e).shifted(-t_s))]
        if partial is not None and partial.duration > 0.0:
            out.append((Action.PARTIAL, partial))
        out.append((Action.BRAKE, safety.brake(start, e, self._brake_decel())))
        if cfg.evasion:
            goal_dir = math.atan2(goal[1] - start[1], goal[0] - start[0])
            heading = math.atan2(start[3], start[2]) if math.hypot(start[2], start[3]) > 0.2 else goal_dir
            for traj in safety.dodges(
                start,
                e,
                max_speed=self.limits.max_speed * cfg.speed_reserve,
                max_accel=self.limits.max_accel * cfg.accel_reserve,
                duration=cfg.horizon_check,
                heading=heading,
                speeds=(1.0, 0.5),
            ):
                out.append((Action.DODGE, traj))
        return out

    def _emergency(self, t: float, state: np.ndarray, threat: float, world_bare: World) -> None:
        """The reference is predicted to collide before a new plan could help: rank the
        fallbacks from now, on this tick."""
        pending = self._pending
        # A NEW plan on its way (a NEW record always carries its trajectory).
        on_way = pending.record.trajectory if pending is not None and pending.record.action is Action.NEW else None
        pending_ok = on_way is not None
        soon = t + self._lead() + self.config.emergency_horizon
        if threat >= soon and (pending_ok or self._worker is None or self._inflight is not None):
            return
        if threat >= t + self.config.contact_horizon:
            return
        if self._worker is None and threat >= soon:
            return  # the sim clock just replanned (or will next tick) in time
        goal, reference = self._driving()
        start = reference.translation.state(t)
        if float(np.hypot(*(start[:2] - state[:2]))) > self.config.deviation_replan:
            start = state
        candidates = self._candidates(goal, reference, t, t, start, None)
        if on_way is not None:  # waiting for the plan already on its way is a candidate too
            pend = on_way
            now = reference.translation.after(t)
            waiting = (
                pend.after(t)
                if pend.t0 <= t
                else Trajectory.concatenate([_until(safety.extend(now, pend.t0), pend.t0), pend])
            )
            candidates.insert(1, (Action.NEW, waiting.shifted(-t)))
        horizon = self.config.horizon_check
        bares, plannings = self._judging_worlds(world_bare, self._pursuers, self._rows, candidates, horizon)
        best, _ = safety.choose(candidates, plannings, bares, horizon)
        action, traj = candidates[best]
        if action in (Action.KEEP, Action.NEW):
            return
        self.counters["emergencies"] += 1
        rows, pursuers = self._rows.copy(), self._pursuers.copy()
        flight = _InFlight(t, t, ReplanReason.EMERGENCY, start, None, rows, pursuers, world_bare)
        record = self._record(flight, PlanReply(False, ReplyStatus.EMERGENCY, None, 0.0), action, traj.shifted(t))
        self._pending = None
        self._adopt(_Pending(record, t), t)

    def _driving(self) -> tuple[np.ndarray, PoseReference]:
        """The goal and the reference in force, for the parts of a tick that drive to it.

        :meth:`update` reaches them only after it has checked the goal and held a
        reference, which from then on is only replaced (:meth:`_adopt`), never cleared.
        """
        goal, reference = self._goal, self._reference
        if goal is None or reference is None:
            raise _broken("driving with no goal or no reference in force")
        return goal, reference

    def _adopt(self, pending: _Pending, t: float) -> None:
        record = pending.record
        record.applied_at = t
        traj = record.trajectory
        if traj is None:
            return
        self._adopted = True
        self._fallback = None if record.action in (Action.NEW, Action.PARTIAL) else record.action
        t_e = pending.heading_from
        duration = max(traj.t_end - t_e, 0.0)
        heading = self._heading(t_e, duration, traj)
        self._reference = PoseReference(traj, heading=heading, heading_t0=t_e)

    def _heading(self, t_e: float, duration: float, traj: Trajectory):
        cfg = self.config
        max_rate = cfg.rotation_max_rate or self.limits.max_rate
        max_accel = cfg.rotation_max_accel or self.limits.max_angular_accel
        ref = self._reference
        if ref is None:
            raise _broken("a plan adopted with no reference in force")
        theta0 = float(wrap_angle(ref.pose(t_e)[2]))
        omega0 = float(np.clip(ref.velocity(t_e)[2], -max_rate, max_rate))
        goal = self._goal
        if goal is None:  # (plans are adopted only while a goal is set)
            return ConstantHeading(theta0)
        prof = rotation_profile(theta0, omega0, float(goal[2]), max_rate=max_rate, max_accel=max_accel)
        if cfg.sync_rotation and duration > prof.duration:
            try:
                prof = prof.stretched(duration)
            except InvalidInputError:
                pass  # a moving start that cannot be slowed to end exactly then: turn at once
        return prof


class Retrying:
    """A planner back end with the runtime's retry chain, run where the planner runs (in
    process on the sim clock, inside the worker on the wall clock):

    1. NO_SOLUTION: once more with ``retry_effort`` times the work;
    2. still NO_SOLUTION (boxed in by margins and growth): against the bare prediction
       with half the margin — a plan checked against every robot where it will be
       beats a blind swerve;
    3. INVALID_START / INVALID_GOAL inside a margin: against the bare radii;
    4. INVALID_START (already touching): against an escape world where the touching
       robots are shrunk to the current separation, so the plan can leave but not go
       deeper.

    A back end that raises or returns something other than a ``PlanReply`` yields an
    unsolved reply (``EXCEPTION`` with the type as ``error``, ``BAD_REPLY``): a planner
    bug never stops the robot. A reply solved by retry 2 or 4 says so in ``retry``
    (``BARE``, ``ESCAPE``). Every attempt's compute time is charged.
    """

    def __init__(self, planner: Planner, config: OnlineConfig):
        self.planner = planner
        self.config = config
        self.name = getattr(planner, "name", type(planner).__name__)

    def warmup(self) -> None:
        if hasattr(self.planner, "warmup"):
            self.planner.warmup()

    def _ask(self, request: PlanRequest) -> PlanReply:
        tick = time.perf_counter()
        try:
            reply = self.planner(request)
        except Exception as exc:
            return PlanReply(
                solved=False,
                status=ReplyStatus.EXCEPTION,
                trajectory=None,
                compute_ms=(time.perf_counter() - tick) * 1e3,
                error=type(exc).__name__,
            )
        if not isinstance(reply, PlanReply):
            return PlanReply(
                solved=False,
                status=ReplyStatus.BAD_REPLY,
                trajectory=None,
                compute_ms=(time.perf_counter() - tick) * 1e3,
            )
        return reply

    def __call__(self, request: PlanRequest) -> PlanReply:
        cfg = self.config
        bare = request.bare_world
        reply = self._ask(request)
        if not reply.solved and reply.status is ReplyStatus.NO_SOLUTION and cfg.retry_effort != 1.0:
            again = self._ask(replace(request, effort=cfg.retry_effort))
            reply = replace(again, compute_ms=again.compute_ms + reply.compute_ms)
        if bare is None:
            return reply
        if not reply.solved and reply.status is ReplyStatus.NO_SOLUTION and cfg.evasion and request.world is not bare:
            again = self._ask(replace(request, world=inflate(bare, 0.5 * cfg.safety_margin, 0.0, 0.0)))
            if again.solved:
                reply = replace(again, retry=Retry.BARE, compute_ms=again.compute_ms + reply.compute_ms)
        if not reply.solved and reply.status.invalid:
            again = self._ask(replace(request, world=bare))
            reply = replace(again, compute_ms=again.compute_ms + reply.compute_ms)
        if not reply.solved and reply.status is ReplyStatus.INVALID_START:
            escape = _escape_world(bare, request.start, request.start_time)
            if escape is not None:
                again = self._ask(replace(request, world=escape))
                if again.solved:
                    reply = replace(again, retry=Retry.ESCAPE, compute_ms=again.compute_ms + reply.compute_ms)
                else:  # still the start's status: the escape attempt only adds its time
                    spent = again.compute_ms + reply.compute_ms
                    reply = replace(again, status=reply.status, error=reply.error, compute_ms=spent)
        return reply


class _RehearsalPlanner:
    """Answers in turn with a straight plan and with no solution (see :func:`_warm_control`)."""

    name = "rehearsal"

    def __init__(self):
        self.calls = 0

    def __call__(self, request: PlanRequest) -> PlanReply:
        self.calls += 1
        if self.calls % 3 == 0:
            return PlanReply(solved=False, status=ReplyStatus.NO_SOLUTION, trajectory=None, compute_ms=0.0)
        start, goal = request.start, request.goal
        t0 = request.start_time
        traj = Trajectory.from_states(np.stack([start, goal]), np.array([t0, t0 + 2.0]))
        return PlanReply(solved=True, status=ReplyStatus.SOLVED, trajectory=traj, compute_ms=0.0)


def _warm_control(nav: Navigator, ticks: int = 40) -> None:
    """Rehearse the control thread's code paths before the first real tick.

    On the wall clock the planner runs elsewhere, but the tick itself runs compiled
    collision kernels, the obstacle filter, the pursuit and turning predictions, the
    fallback ranking and the tracker; their first calls load code and allocate caches
    (~0.4 s measured, which made 24 ticks late in a row). A throwaway sim-clock
    Navigator with the same settings drives a scripted scene — a crossing robot, a
    turning one and a chaser, seen without velocities, and a planner that sometimes
    fails — through all of them. Then, with ``realtime_gc``, the garbage is collected
    once and the survivors frozen (``gc.freeze``), so later full collections stay short.
    """
    config = replace(nav.config, clock="sim")
    with Navigator(nav.field, nav.robot_radius, nav.limits, config, planner=_RehearsalPlanner()) as probe:
        probe.set_goal([2.0, 0.0, math.pi / 2])
        dt = config.control_dt
        for k in range(ticks):
            t = k * dt
            s = min(t, 1.0)
            pose = np.array([-2.0 + 1.0 * s * s, 0.0, 0.0])
            velocity = np.array([2.0 * s, 0.0, 0.0])
            angle = 1.5 * t
            rows = np.array(
                [
                    [0.0, 3.0 - 1.5 * t, 0.25],  # crossing
                    [3.0 * math.cos(angle), 3.0 * math.sin(angle), 0.25],  # turning
                    [pose[0] + 1.2 - 0.5 * t, 0.3, 0.25],  # closing in on the robot
                ]
            )
            chaser = probe._obs._tracks.get(9)
            if chaser is not None:
                chaser.pursuit = 1.0  # flagged at once (the score takes a second to build)
            probe.update(t, pose, velocity, rows, obstacle_ids=[7, 8, 9])
    if nav.config.realtime_gc:
        gc.collect()
        gc.freeze()


def _broken(what: str) -> RuntimeError:
    """The error for a broken invariant of the Navigator (a bug in kinoplan, not bad input)."""
    return RuntimeError(f"kinoplan.Navigator: internal invariant broken: {what}")


def _until(traj: Trajectory, t_end: float) -> Trajectory:
    """``traj`` cut exactly at ``t_end`` (clamped to it)."""
    t_end = min(max(t_end, traj.t0), traj.t_end)
    knots = traj.knots
    inner = knots[knots < t_end]
    if inner.size == 0:
        inner = knots[:1]
    new = np.append(inner, t_end)
    return Trajectory._trusted(new, traj.coeffs[: new.size - 1])


def _escape_world(world: World, start: np.ndarray, start_time: float) -> World | None:
    """``world`` with every obstacle that already touches ``start`` shrunk to the current
    separation (no growth), or ``None`` when none touches it: a robot already in contact
    must move away, not brake in place; against the shrunk obstacle it can leave but
    cannot drive deeper in."""
    changed, obstacles = False, []
    for ob in world.obstacles:
        gap = float(np.hypot(*(start[:2] - ob.position_at(start_time))))
        reach = float(ob.radius_at(start_time)) + world.robot_radius
        if gap <= reach + 1e-9:
            changed = True
            shrunk = gap - world.robot_radius - 1e-3
            if shrunk <= 0.0:
                continue  # centres (nearly) coincide: no direction to keep clear of
            if isinstance(ob, (MovingCircle, TrajectoryObstacle)):  # the runtime's own models
                ob = replace(ob, radius=shrunk, radius_growth=0.0)
        obstacles.append(ob)
    return world.with_obstacles(obstacles) if changed else None
