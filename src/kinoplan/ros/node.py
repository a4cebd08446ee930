"""``kinoplan ros``: a ROS 1 node around a :class:`~kinoplan.Navigator`.

The node converts messages and calls the Navigator; it holds no planning logic.

Topics (relative names, so ``odom:=/robot1/odom`` remaps them):

===================  ==================================  ====================================
topic                type                                 meaning
===================  ==================================  ====================================
``odom`` (in)        ``nav_msgs/Odometry``               measured pose; twist in the body frame
``goal`` (in)        ``geometry_msgs/PoseStamped``       target pose (RViz "2D Nav Goal")
``obstacles`` (in)   ``visualization_msgs/MarkerArray``  the obstacle set (format:
                                                         :mod:`kinoplan.ros.conversions`)
``cmd_vel`` (out)    ``geometry_msgs/Twist``             body-frame ``u, v, r`` at ``~rate`` (60 Hz)
``cmd_vel_stamped``  ``geometry_msgs/TwistStamped``      the same command, stamped with the
(out)                                                    odometry it answers: its age is
                                                         receipt time − ``header.stamp``
``plan`` (out)       ``nav_msgs/Path``                   the translation reference in force
``markers`` (out)    ``visualization_msgs/MarkerArray``  predicted obstacles, tree, reference
``status`` (out)     ``std_msgs/String``                 ``NAME`` or ``NAME: detail``; see below
===================  ==================================  ====================================

Status names: the Navigator's (``IDLE``, ``DRIVING``, ``ARRIVED``, ``BRAKING``, ``EVADING``)
while it drives, else the node's :class:`NodeStatus` — with a zero twist whenever the node
cannot trust its inputs (no, stale or unusable odometry; stale obstacles; no transform; a
Navigator error). Refused goals and obstacle arrays are published as events
(``REJECTED_GOAL: …``) and change nothing else: the previous goal stays, the previous
obstacles age until they are stale.

Frames (REP 105): ``~field_frame`` (default ``field``) is the fixed frame the Navigator
works in. Odometry, goals and obstacles stamped in another frame are transformed into it
through tf (latest transform); when tf has none, or ``tf2_ros`` is missing, they are
refused with a status. An empty ``frame_id`` means the field frame.

Time: ``rospy`` time, so ``/use_sim_time`` (a ``/clock`` publisher, e.g. ``kinoplan
ros-sim``) drives the node; a message's age is the node's time minus its stamp (its
receipt time when the stamp is zero).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import queue
import sys
import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

import kinoplan as kp

from ..errors import InvalidInputError
from ..world.field import Field
from . import conversions as conv
from ._rospy import import_rospy

__all__ = ["NavigatorNode", "NodeConfig", "NodeStatus", "bare_ticker_lateness", "run"]


#: Lateness [s] past which the control loop drops missed ticks instead of catching up.
#: Shorter stalls (this class of machine shows 40 ms at p99 even for an empty ticker) are
#: caught up, so that ``cmd_vel`` keeps its rate to well within 1 %.
_RESYNC = 0.25


class NodeStatus(enum.Enum):
    """What the node reports when it does not pass the Navigator's command through."""

    WAITING_FOR_CLOCK = "no /clock yet (use_sim_time)"
    WAITING_FOR_ODOM = "no odometry received yet"
    WAITING_FOR_OBSTACLES = "no obstacle array received yet"
    STALE_ODOM = "odometry older than odom_timeout"
    STALE_OBSTACLES = "obstacles older than obstacle_timeout"
    BAD_ODOM = "the newest odometry is unusable"
    TF_UNAVAILABLE = "no transform into the field frame"
    NAV_ERROR = "the Navigator refused the inputs"
    REJECTED_GOAL = "a goal was refused"
    REJECTED_OBSTACLES = "an obstacle array was refused"


@dataclass(frozen=True, kw_only=True)
class NodeConfig:
    """Settings of the ROS node (private parameters ``~name`` of the same names).

    Attributes
    ----------
    field_frame : str
        Fixed frame the Navigator works in (REP 105's ``map`` role).
    base_frame : str
        The robot's body frame; ``cmd_vel_stamped``'s ``frame_id``.
    rate : float
        Command rate [Hz] (paper: 60).
    odom_timeout : float
        Odometry older than this [s] stops the robot (zero twist, ``STALE_ODOM``). Four
        60 Hz periods: one lost message is tolerated, a stalled driver is not.
    obstacle_timeout : float
        Likewise for the obstacle array [s]; ``<= 0`` drives without obstacle input.
        0.5 s: perception at 10-30 Hz may drop a few frames.
    plan_dt : float
        Sampling of the published ``plan`` path [s].
    record : str or None
        MCAP file to record to (needs the ``foxglove`` extra).
    live : bool
        Also serve a Foxglove WebSocket on ``live_host:live_port``.
    """

    field_frame: str = "field"
    base_frame: str = "base_link"
    rate: float = 60.0
    odom_timeout: float = 4.0 / 60.0
    obstacle_timeout: float = 0.5
    plan_dt: float = 0.05
    record: str | None = None
    live: bool = False
    live_host: str = "127.0.0.1"
    live_port: int = 8765

    def __post_init__(self):
        if not (self.rate > 0 and math.isfinite(self.rate)):
            raise InvalidInputError(f"rate: expected a finite rate > 0 [Hz], got {self.rate!r}")
        if not self.odom_timeout > 0:
            raise InvalidInputError(f"odom_timeout: expected a time > 0 [s], got {self.odom_timeout!r}")

    @classmethod
    def from_params(cls, get_param, **overrides) -> NodeConfig:
        """Read ``~field`` for every field from the parameter server (``get_param(name, default)``)."""
        base = cls(**overrides)
        values = {f.name: get_param(f"~{f.name}", getattr(base, f.name)) for f in dataclasses.fields(cls)}
        return cls(**values)


class _Inputs:
    """The newest inputs, written by subscriber threads, read by the control thread."""

    def __init__(self):
        self.lock = threading.Lock()
        self.odom: tuple[float, np.ndarray, np.ndarray] | None = None  # stamp, pose, velocity
        self.odom_error: str | None = None
        self.obstacles: tuple[float, np.ndarray, np.ndarray | None] | None = None  # stamp, rows, ids
        self.goal: np.ndarray | None = None


class NavigatorNode:
    """The ROS side of a :class:`~kinoplan.Navigator`: subscriptions, a control thread
    ticking at ``config.rate``, publications.

    Build it after ``rospy.init_node``; :meth:`start` begins ticking, :meth:`close` stops
    (publishing a zero twist). The ``navigator`` is used from the control thread only.

    Parameters
    ----------
    navigator : kinoplan.Navigator
        Anything with ``set_goal``, ``update``, ``trajectory`` and ``last_plan``.
    config : NodeConfig
    ns : str
        Prefix for every topic (default: the node's namespace).
    """

    def __init__(self, navigator, config: NodeConfig | None = None, *, ns: str = ""):
        self.rospy = rospy = import_rospy()
        # Lazy import: ROS 1 loads only when a node or a message is built: kinoplan.ros imports without it.
        from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
        from nav_msgs.msg import Odometry, Path
        from std_msgs.msg import String
        from visualization_msgs.msg import MarkerArray

        self.nav = navigator
        self.config = config or NodeConfig()
        self._in = _Inputs()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._viz: queue.SimpleQueue = queue.SimpleQueue()
        self._viz_thread: threading.Thread | None = None
        self._sim_time = bool(rospy.get_param("/use_sim_time", False))
        self.lateness_ms: list[float] = []
        self.command_age_ms: list[float] = []
        self.tick_ms: list[float] = []  # compute time of each control tick
        self.ticks = 0
        self.status = NodeStatus.WAITING_FOR_ODOM.name
        self._last_status_pub = -math.inf
        self._last_plan = None
        self._last_t = -math.inf
        self._t0: float | None = None  # ROS time of the first tick: the Navigator's t = 0
        self._tf = None
        try:
            # Lazy import: ROS 1 loads only when a node or a message is built: kinoplan.ros imports without it.
            import tf2_ros

            self._tf = tf2_ros.Buffer()
            self._tf_listener = tf2_ros.TransformListener(self._tf)
        except ImportError:
            pass

        def name(topic: str) -> str:
            return f"{ns.rstrip('/')}/{topic}" if ns else topic

        self._cmd = rospy.Publisher(name("cmd_vel"), Twist, queue_size=1)
        self._cmd_stamped = rospy.Publisher(name("cmd_vel_stamped"), TwistStamped, queue_size=1)
        self._plan = rospy.Publisher(name("plan"), Path, queue_size=1, latch=True)
        self._markers = rospy.Publisher(name("markers"), MarkerArray, queue_size=1, latch=True)
        self._status = rospy.Publisher(name("status"), String, queue_size=10, latch=True)
        self._Twist, self._TwistStamped, self._String = Twist, TwistStamped, String
        self._subs = [
            rospy.Subscriber(name("odom"), Odometry, self._on_odom, queue_size=1, tcp_nodelay=True),
            rospy.Subscriber(name("goal"), PoseStamped, self._on_goal, queue_size=1),
            rospy.Subscriber(name("obstacles"), MarkerArray, self._on_obstacles, queue_size=1, tcp_nodelay=True),
        ]
        self._recorder = None
        if self.config.record or self.config.live:
            # Lazy import: the recorder (~45 ms of import) loads only when recording.
            from ..recording import Recorder

            self._recorder = Recorder(
                mcap=self.config.record,
                live=self.config.live,
                host=self.config.live_host,
                port=self.config.live_port,
            )

    # ------------------------------------------------------------------ inputs
    def _to_field(self, frame: str):
        """The transform from ``frame`` into the field frame, ``None`` for the field
        frame itself; raises ``LookupError`` with the reason when there is none."""
        if frame in ("", self.config.field_frame):
            return None
        if self._tf is None:
            raise LookupError(f"frame {frame!r} is not {self.config.field_frame!r} and tf2_ros is not installed")
        try:
            msg = self._tf.lookup_transform(
                self.config.field_frame, frame, self.rospy.Time(0), self.rospy.Duration(0.01)
            )
        except Exception as exc:  # tf2's Lookup/Connectivity/Extrapolation exceptions
            raise LookupError(f"no transform {frame!r} -> {self.config.field_frame!r}: {exc}") from None
        return conv.Transform2D.from_msg(msg)

    def _receipt(self, stamp: float) -> float:
        return stamp if stamp > 0.0 else self.rospy.get_time()

    def _on_odom(self, msg) -> None:
        try:
            stamp, frame, pose, velocity = conv.state_from_odometry(msg)
            tf = self._to_field(frame)
        except (InvalidInputError, LookupError) as exc:
            with self._in.lock:
                self._in.odom_error = f"{'TF_UNAVAILABLE' if isinstance(exc, LookupError) else 'BAD_ODOM'}: {exc}"
            return
        if tf is not None:
            pose = tf.pose(pose)
            velocity = np.concatenate([tf.vectors(velocity[:2]), velocity[2:]])
        with self._in.lock:
            self._in.odom = (self._receipt(stamp), pose, velocity)
            self._in.odom_error = None

    def _on_goal(self, msg) -> None:
        try:
            frame, goal = conv.goal_from_pose_stamped(msg)
            tf = self._to_field(frame)
        except (InvalidInputError, LookupError) as exc:
            self._publish_status(f"{NodeStatus.REJECTED_GOAL.name}: {exc}", force=True)
            return
        if tf is not None:
            goal = tf.pose(goal)
        with self._in.lock:
            self._in.goal = goal

    def _on_obstacles(self, msg) -> None:
        try:
            frame, stamp, rows, ids = conv.obstacles_from_markers(msg)
            tf = self._to_field(frame)
        except (InvalidInputError, LookupError) as exc:
            self._publish_status(f"{NodeStatus.REJECTED_OBSTACLES.name}: {exc}", force=True)
            return
        if tf is not None and len(rows):
            rows = tf.obstacles(rows)
        with self._in.lock:
            self._in.obstacles = (self._receipt(stamp), rows, ids)

    # ------------------------------------------------------------------ outputs
    def _publish_status(self, text: str, *, force: bool = False) -> None:
        now = time.monotonic()
        if force or text != self.status or now - self._last_status_pub >= 0.5:
            self._status.publish(self._String(data=text))
            self._last_status_pub = now
        if not text.startswith("REJECTED"):
            self.status = text

    def _publish_command(self, body, stamp: float, now: float, *, measure: bool = False) -> None:
        twist = conv.twist_from_body(body)
        self._cmd.publish(twist)
        stamped = self._TwistStamped(twist=twist)
        stamped.header.frame_id = self.config.base_frame
        stamped.header.stamp = self.rospy.Time.from_sec(stamp) if stamp > 0 else self.rospy.Time(0)
        self._cmd_stamped.publish(stamped)
        if measure:  # the age of the odometry a driving command answers
            self.command_age_ms.append((self.rospy.get_time() - stamp) * 1e3)

    def _stop_robot(self, status: NodeStatus | str, detail: str = "", stamp: float = 0.0, now: float = 0.0) -> None:
        name = status.name if isinstance(status, NodeStatus) else status
        self._publish_command((0.0, 0.0, 0.0), stamp, now)
        self._publish_status(f"{name}: {detail}" if detail else name)

    # ------------------------------------------------------------------ the control tick
    def tick(self) -> None:
        """One control tick: check the inputs' age, ask the Navigator, publish."""
        cfg = self.config
        now = self.rospy.get_time()
        if now <= 0.0:
            self._stop_robot(NodeStatus.WAITING_FOR_CLOCK)
            return
        if now <= self._last_t:
            return  # the clock has not advanced (sim time): the Navigator needs increasing t
        self._last_t = now
        if self._t0 is None:
            self._t0 = now
        with self._in.lock:
            odom, odom_error, obstacles, goal = self._in.odom, self._in.odom_error, self._in.obstacles, self._in.goal
            self._in.goal = None
        if goal is not None:
            try:
                self.nav.set_goal(goal)
            except InvalidInputError as exc:
                self._publish_status(f"{NodeStatus.REJECTED_GOAL.name}: {exc}", force=True)
            else:
                if self._recorder is not None:
                    self._viz.put(("goal", now - (self._t0 or now), goal))
        if odom_error is not None:
            name, _, detail = odom_error.partition(": ")
            return self._stop_robot(name, detail, now=now)
        if odom is None:
            return self._stop_robot(NodeStatus.WAITING_FOR_ODOM, now=now)
        stamp, pose, velocity = odom
        age = now - stamp
        if abs(age) > cfg.odom_timeout:
            return self._stop_robot(NodeStatus.STALE_ODOM, f"age {age:.3f} s", stamp, now)
        kwargs: dict[str, Any] = {}
        if cfg.obstacle_timeout > 0.0:
            if obstacles is None:
                return self._stop_robot(NodeStatus.WAITING_FOR_OBSTACLES, stamp=stamp, now=now)
            obs_age = now - obstacles[0]
            if abs(obs_age) > cfg.obstacle_timeout:
                return self._stop_robot(NodeStatus.STALE_OBSTACLES, f"age {obs_age:.3f} s", stamp, now)
        if obstacles is not None:
            kwargs["obstacles"] = obstacles[1]
            if obstacles[2] is not None:
                kwargs["obstacle_ids"] = obstacles[2]
        try:
            # Seconds since the first tick, not since 1970: the reference's polynomials keep
            # their precision (ROS wall time is ~1.8e9 s).
            cmd = self.nav.update(now - self._t0, pose=pose, velocity=velocity, **kwargs)
        except InvalidInputError as exc:
            return self._stop_robot(NodeStatus.NAV_ERROR, str(exc), stamp, now)
        self._publish_command(cmd.body, stamp, now, measure=True)
        self._publish_status(cmd.status.name)
        plan = getattr(self.nav, "last_plan", None)
        if plan is not None and plan is not self._last_plan:
            self._last_plan = plan
            self._viz.put(("plan", now - self._t0, plan, self.nav.trajectory))
        if self._recorder is not None:
            obstacles_now = getattr(self.nav, "obstacles", None)  # read here: the Navigator is this thread's
            self._viz.put(
                ("tick", now - self._t0, pose, velocity, np.asarray(cmd.body), self.nav.trajectory, obstacles_now)
            )

    # ------------------------------------------------------------------ threads
    def start(self) -> NavigatorNode:
        """Start the control and visualisation threads."""
        self._thread = threading.Thread(target=self._loop, name="kinoplan-ros-control", daemon=True)
        self._viz_thread = threading.Thread(target=self._viz_loop, name="kinoplan-ros-viz", daemon=True)
        self._viz_thread.start()
        self._thread.start()
        return self

    def _loop(self) -> None:
        period = 1.0 / self.config.rate
        if self._sim_time:  # the ROS clock paces the ticks
            rate = self.rospy.Rate(self.config.rate)
            while not self._stop.is_set() and not self.rospy.is_shutdown():
                self._safe_tick()
                try:
                    rate.sleep()
                except self.rospy.ROSException:
                    if self._stop.is_set() or self.rospy.is_shutdown():
                        break
            return
        t0, k = time.perf_counter(), 0
        while not self._stop.is_set() and not self.rospy.is_shutdown():
            due = t0 + k * period
            delay = due - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            late = time.perf_counter() - due
            if late > _RESYNC:  # a long stall (suspended process): resume the schedule, no burst
                k = int((time.perf_counter() - t0) / period)
                due = t0 + k * period
                late = time.perf_counter() - due
            self.lateness_ms.append(late * 1e3)
            self._safe_tick()
            k += 1

    def _safe_tick(self) -> None:
        try:
            start = time.perf_counter()
            self.tick()
            self.tick_ms.append((time.perf_counter() - start) * 1e3)
            self.ticks += 1
        except Exception as exc:  # the robot must stop, the node must not die
            if self.rospy.is_shutdown():
                return
            self.rospy.logerr(f"kinoplan ros: control tick failed: {exc!r}")
            try:
                self._stop_robot(NodeStatus.NAV_ERROR, repr(exc))
            except Exception:
                pass

    def _viz_loop(self) -> None:
        while True:
            item = self._viz.get()
            if item is None:
                return
            try:
                if item[0] == "plan":
                    self._publish_plan(*item[1:])
                elif item[0] == "goal" and self._recorder is not None:  # only queued with a recorder
                    field = getattr(self.nav, "field", None) or Field.msl()
                    self._recorder.field(field, goal=item[2], t=max(item[1], 0.0))
                elif self._recorder is not None:
                    self._record_tick(*item[1:])
            except Exception as exc:  # visualisation never stops the robot
                self.rospy.logwarn(f"kinoplan ros: visualisation failed: {exc!r}")

    def _publish_plan(self, t, plan, trajectory) -> None:
        """Path and markers of a new plan cycle; ``t`` and the trajectory are in the
        Navigator's time (seconds since the first tick)."""
        t0 = self._t0 or 0.0
        stamp = self.rospy.Time.from_sec(t + t0)
        frame = self.config.field_frame
        if trajectory is not None:

            def to_stamp(t_nav: float):
                return self.rospy.Time.from_sec(t_nav + t0)

            self._plan.publish(
                conv.path_from_trajectory(trajectory, frame_id=frame, to_stamp=to_stamp, dt=self.config.plan_dt)
            )
        self._markers.publish(conv.plan_markers(plan, frame_id=frame, stamp=stamp))
        if self._recorder is not None:
            self._recorder.plan(
                t,
                status=str(getattr(plan, "status", "")),
                compute_ms=float(getattr(plan, "compute_ms", 0.0) or 0.0),
                trajectory=trajectory,
                obstacles=getattr(plan, "obstacles", None),
                tree=getattr(plan, "tree", None),
            )

    def _record_tick(self, now, pose, velocity, body, trajectory, obstacles) -> None:  # now: Navigator time
        assert self._recorder is not None  # ticks are queued only with a recorder
        if trajectory is not None:
            ref = trajectory.state(now)
            ref_pose, ref_vel = np.array([ref[0], ref[1], pose[2]]), np.array([ref[2], ref[3], 0.0])
        else:
            ref_pose, ref_vel = pose, np.zeros(3)
        self._recorder.tick(
            now,
            pose=pose,
            velocity=velocity,
            ref_pose=ref_pose,
            ref_velocity=ref_vel,
            command=body,
            obstacles=obstacles,
        )

    def close(self) -> None:
        """Stop ticking, publish a zero twist, finish any recording (idempotent)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        if self._viz_thread is not None:
            self._viz.put(None)
            self._viz_thread.join(timeout=5.0)
            self._viz_thread = None
        if not self.rospy.is_shutdown():
            self._cmd.publish(self._Twist())
        for sub in self._subs:
            sub.unregister()
        self._subs = []
        if self._recorder is not None:
            self._recorder.close()
            self._recorder = None

    def __enter__(self) -> NavigatorNode:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    def stats(self) -> dict:
        """Control-tick lateness, tick compute time and command age [ms] (median, p99, max); tick count."""

        def summary(values):
            a = np.asarray(values, dtype=np.float64)
            if a.size == 0:
                return {"median": None, "p99": None, "max": None}
            return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99)), "max": float(a.max())}

        return {
            "ticks": self.ticks,
            "lateness_ms": summary(self.lateness_ms),
            "tick_ms": summary(self.tick_ms),
            "command_age_ms": summary(self.command_age_ms),
        }


def bare_ticker_lateness(rate: float = 60.0, seconds: float = 5.0) -> np.ndarray:
    """Lateness [ms] of an empty ticker with the node's schedule: the baseline that the
    node's own lateness is compared with (the machine's scheduling, not the node)."""
    period = 1.0 / rate
    out = []
    t0 = time.perf_counter()
    for k in range(int(seconds * rate)):
        due = t0 + k * period
        delay = due - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        out.append((time.perf_counter() - due) * 1e3)
    return np.asarray(out)


def _apply_params(obj, table: dict, section: str):
    """``dataclasses.replace(obj, **table)``, refusing names ``obj`` does not have."""
    if not table:
        return obj
    names = {f.name for f in dataclasses.fields(obj)}
    unknown = sorted(set(table) - names)
    if unknown:
        raise InvalidInputError(f"~{section}: unknown parameters {unknown}; expected some of {sorted(names)}")
    return dataclasses.replace(obj, **{k: tuple(v) if isinstance(v, list) else v for k, v in table.items()})


def run(args, sections: dict | None = None, ros_argv: list[str] | None = None) -> int:
    """``kinoplan ros``: build a Navigator from parameters and TOML sections, spin the node.

    ``args`` carries ``seed``, ``record`` and ``live``/``host``/``port`` from the command
    line; ``sections`` the ``--config`` file's dataclasses; parameters ``~online`` and
    ``~planner`` (dicts) override their fields, ``~robot_radius``, ``~max_speed``,
    ``~max_accel``, ``~max_rate`` set the robot.
    """
    rospy = import_rospy()
    rospy.init_node("kinoplan", argv=["kinoplan", *(ros_argv or [])], disable_signals=False)
    sections = dict(sections or {})
    online = sections.get("online", kp.OnlineConfig())
    if "planner" in sections:
        online = dataclasses.replace(online, planner=sections["planner"])
    if "tracker" in sections:
        online = dataclasses.replace(online, tracker=sections["tracker"])
    online = _apply_params(online, rospy.get_param("~online", {}), "online")
    online = dataclasses.replace(
        online, planner=_apply_params(online.planner, rospy.get_param("~planner", {}), "planner")
    )
    limits = kp.RobotLimits(
        max_speed=float(rospy.get_param("~max_speed", 3.0)),
        max_accel=float(rospy.get_param("~max_accel", 3.0)),
        max_rate=float(rospy.get_param("~max_rate", 3.0)),
    )
    overrides: dict[str, Any] = {}
    if getattr(args, "record", None):
        overrides["record"] = str(args.record)
    if getattr(args, "live", False):
        overrides.update(live=True, live_host=args.host, live_port=args.port)
    config = NodeConfig.from_params(rospy.get_param, rate=online.f_control, **overrides)
    nav = kp.Navigator(
        field=kp.Field.msl(),
        robot_radius=float(rospy.get_param("~robot_radius", 0.25)),
        limits=limits,
        config=online,
        clock="wall",
        rng=getattr(args, "seed", 0),
        keep_tree=bool(rospy.get_param("~keep_tree", True)),  # for the tree markers
    )
    # Hand the interpreter lock over within 0.5 ms, not 5 ms: the control thread shares
    # it with rospy's receive threads and the visualisation thread.
    sys.setswitchinterval(0.0005)
    with nav, NavigatorNode(nav, config) as node:
        rospy.loginfo(f"kinoplan ros: {config.rate:g} Hz, field frame {config.field_frame!r}")
        rospy.spin()
    print(f"kinoplan ros: {node.stats()}")
    return 0
