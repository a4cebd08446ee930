"""``kinoplan ros-sim``: kinoplan's simulator (the paper's scenario) as a ROS 1 node.

It stands in for the robot and its perception, so that a master and two nodes
(``kinoplan ros-sim`` and ``kinoplan ros``) reproduce the paper's online experiment:

===================  ==================================  ====================================
topic                type                                 meaning
===================  ==================================  ====================================
``cmd_vel`` (in)     ``geometry_msgs/Twist``             body-frame ``u, v, r``; older than
                                                         ``~cmd_timeout`` counts as zero
``odom`` (out)       ``nav_msgs/Odometry``               every tick, frame ``~odom_frame``,
                                                         child ``~base_frame``
``obstacles`` (out)  ``visualization_msgs/MarkerArray``  every ``~obstacle_every`` ticks, in
                                                         ``~field_frame``; velocities in
                                                         ``points[0]`` unless
                                                         ``~obstacle_velocities`` is false
``goal`` (out)       ``geometry_msgs/PoseStamped``       the scenario's goal, latched
``sim_status`` (out) ``std_msgs/String``                 JSON: ``t``, ``contacts``,
                                                         ``min_clearance``, ``distance_to_goal``,
                                                         ``reached_goal``; 5 Hz, latched
``/clock`` (out)     ``rosgraph_msgs/Clock``             with ``--sim-time``: the simulator
                                                         is the ROS clock
``/tf``              ``tf2_msgs/TFMessage``              ``odom`` → ``base_link``; static
                                                         ``field`` → ``odom`` (identity)
===================  ==================================  ====================================

The simulator steps at its own ``dt`` (60 Hz) paced by the wall clock. With
``--sim-time`` it sets ``/use_sim_time`` and publishes ``/clock``: 1 s (ROS reads time 0
as "no clock yet"), plus the time spent waiting for the first command, plus ``t_sim``;
otherwise messages carry wall-clock stamps. Start it before the other nodes, so that
they read ``/use_sim_time`` as set.
"""

from __future__ import annotations

import dataclasses
import json
import math
import threading
import time
from dataclasses import dataclass

import numpy as np

from . import conversions as conv
from ._rospy import import_rospy

__all__ = ["SimNode", "SimNodeConfig", "run"]

#: Sim-time offset [s]: rospy treats a zero time as "clock not received".
CLOCK_OFFSET = 1.0


@dataclass(frozen=True, kw_only=True)
class SimNodeConfig:
    """Settings of ``kinoplan ros-sim`` (also private parameters ``~name``).

    Attributes
    ----------
    field_frame, odom_frame, base_frame : str
        REP 105 frames; odometry is ``odom_frame`` → ``base_frame``; ``odom`` coincides
        with the field here (static identity transform).
    sim_time : bool
        Publish ``/clock`` and stamp with simulated time.
    cmd_timeout : float
        A command older than this [s] is replaced by zero (a robot base's watchdog).
    obstacle_every : int
        Publish obstacles every this many ticks (2: 30 Hz, a camera's rate).
    obstacle_velocities : bool
        Put each obstacle's velocity into its marker; off, the Navigator estimates them.
    send_goal : bool
        Publish the scenario's goal (latched) so that no RViz click is needed.
    goal_heading : float
        Heading [rad] of that goal (the robot starts facing +x).
    wait_for_cmd : bool
        Hold the scenario at its start (publishing it) until the first ``cmd_vel``
        arrives, so a node that is still starting up does not miss the episode's beginning.
    """

    field_frame: str = "field"
    odom_frame: str = "odom"
    base_frame: str = "base_link"
    sim_time: bool = False
    cmd_timeout: float = 0.25
    obstacle_every: int = 2
    obstacle_velocities: bool = True
    send_goal: bool = True
    goal_heading: float = math.pi / 2
    wait_for_cmd: bool = True


class SimNode:
    """A :class:`~kinoplan.sim.Simulator` behind ROS topics. Build after ``rospy.init_node``."""

    def __init__(self, sim, config: SimNodeConfig | None = None, *, ns: str = ""):
        self.rospy = rospy = import_rospy()
        # Lazy import: ROS 1 loads only when a node or a message is built: kinoplan.ros imports without it.
        from geometry_msgs.msg import PoseStamped, TransformStamped, Twist
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import String
        from visualization_msgs.msg import MarkerArray

        self.sim = sim
        self.config = cfg = config or SimNodeConfig()

        def name(topic: str) -> str:
            return f"{ns.rstrip('/')}/{topic}" if ns else topic

        self._lock = threading.Lock()
        self._clock_base = CLOCK_OFFSET  # grows while waiting for the driver: time runs on
        self._cmd = np.zeros(3)
        self._cmd_at = -math.inf
        self.commands = 0
        self._odom = rospy.Publisher(name("odom"), Odometry, queue_size=1, tcp_nodelay=True)
        self._obstacles = rospy.Publisher(name("obstacles"), MarkerArray, queue_size=1, tcp_nodelay=True)
        self._status = rospy.Publisher(name("sim_status"), String, queue_size=1, latch=True)
        self._goal = rospy.Publisher(name("goal"), PoseStamped, queue_size=1, latch=True)
        self._clock = rospy.Publisher("/clock", Clock, queue_size=1) if cfg.sim_time else None
        self._sub = rospy.Subscriber(name("cmd_vel"), Twist, self._on_cmd, queue_size=1, tcp_nodelay=True)
        self._Clock, self._String, self._PoseStamped, self._TransformStamped = (
            Clock,
            String,
            PoseStamped,
            TransformStamped,
        )
        self._tf = self._static_tf = None
        try:
            # Lazy import: ROS 1 loads only when a node or a message is built: kinoplan.ros imports without it.
            import tf2_ros

            self._tf = tf2_ros.TransformBroadcaster()
            self._static_tf = tf2_ros.StaticTransformBroadcaster()
            identity = TransformStamped()
            identity.header.frame_id, identity.child_frame_id = cfg.field_frame, cfg.odom_frame
            identity.header.stamp = rospy.Time.from_sec(self._now())
            identity.transform.rotation.w = 1.0
            self._static_tf.sendTransform(identity)
        except ImportError:
            rospy.logwarn("kinoplan ros-sim: tf2_ros missing, no /tf (set ~odom_frame to the field frame)")
        self.reached_at: float | None = None  # first time at the goal and at rest [s]
        self.contacts_at_arrival: int | None = None

    def _now(self) -> float:
        return self._clock_base + float(self.sim.t) if self.config.sim_time else self.rospy.get_time()

    def _on_cmd(self, msg) -> None:
        body = np.array([msg.linear.x, msg.linear.y, msg.angular.z], dtype=np.float64)
        if not np.all(np.isfinite(body)):
            self.rospy.logwarn_throttle(1.0, f"kinoplan ros-sim: ignoring a non-finite cmd_vel {body.tolist()}")
            return
        with self._lock:
            self._cmd, self._cmd_at = body, time.monotonic()
            self.commands += 1

    def publish_goal(self) -> None:
        cfg = self.config
        goal = self._PoseStamped()
        goal.header.frame_id = cfg.field_frame
        goal.header.stamp = self.rospy.Time.from_sec(self._now())
        goal.pose.position.x, goal.pose.position.y = (float(v) for v in self.sim.goal)
        goal.pose.orientation.z, goal.pose.orientation.w = (
            math.sin(0.5 * cfg.goal_heading),
            math.cos(0.5 * cfg.goal_heading),
        )
        self._goal.publish(goal)

    def _at_goal(self) -> bool:
        speed = float(np.hypot(*np.asarray(self.sim.robot_velocity)[:2]))
        # The episode's own criterion (OnlineConfig.goal_tolerance, goal_speed_tolerance).
        return bool(self.sim.distance_to_goal <= 0.15 and speed <= 0.3)

    def status(self) -> dict:
        """``t``, ``contacts``, ``min_clearance``, ``distance_to_goal``, ``reached_goal``
        (now), ``reached_at`` and ``contacts_at_arrival`` (first arrival), ``commands``."""
        sim = self.sim
        return {
            "t": float(sim.t),
            "contacts": int(sim.contacts),
            "min_clearance": float(sim.min_clearance) if math.isfinite(sim.min_clearance) else None,
            "distance_to_goal": float(sim.distance_to_goal),
            "reached_goal": self._at_goal(),
            "reached_at": self.reached_at,
            "contacts_at_arrival": self.contacts_at_arrival,
            "commands": self.commands,
        }

    def step(self) -> None:
        """Apply the newest command (zero when stale), step, publish."""
        cfg, sim = self.config, self.sim
        with self._lock:
            fresh = time.monotonic() - self._cmd_at <= cfg.cmd_timeout
            cmd = self._cmd if fresh else np.zeros(3)
        sim.step(cmd)
        if self.reached_at is None and self._at_goal():
            self.reached_at, self.contacts_at_arrival = float(sim.t), int(sim.contacts)
        self.publish()

    def publish(self) -> None:
        """Publish the current state: clock, odometry, tf, obstacles, status."""
        cfg, sim, rospy = self.config, self.sim, self.rospy
        now = self._now()
        stamp = rospy.Time.from_sec(now)
        if self._clock is not None:
            self._clock.publish(self._Clock(clock=stamp))
        pose, vel = np.asarray(sim.robot_pose), np.asarray(sim.robot_velocity)
        self._odom.publish(
            conv.odometry_from_state(pose, vel, stamp=stamp, frame_id=cfg.odom_frame, child_frame_id=cfg.base_frame)
        )
        if self._tf is not None:
            tf = self._TransformStamped()
            tf.header.stamp, tf.header.frame_id, tf.child_frame_id = stamp, cfg.odom_frame, cfg.base_frame
            tf.transform.translation.x, tf.transform.translation.y = float(pose[0]), float(pose[1])
            tf.transform.rotation.z, tf.transform.rotation.w = math.sin(0.5 * pose[2]), math.cos(0.5 * pose[2])
            self._tf.sendTransform(tf)
        if sim.steps % max(1, cfg.obstacle_every) == 0:
            rows = np.column_stack([sim.obstacle_positions, sim.obstacle_velocities, sim.obstacle_radii])
            self._obstacles.publish(
                conv.markers_from_obstacles(
                    rows, frame_id=cfg.field_frame, stamp=stamp, with_velocity=cfg.obstacle_velocities
                )
            )
        if sim.steps % max(1, round(0.2 / sim.config.dt)) == 0:
            self._status.publish(self._String(data=json.dumps(self.status())))

    def run(self, max_time: float | None = None, *, stop_at_goal: bool = False) -> dict:
        """Step at the simulator's rate on the wall clock until shutdown, ``max_time``
        simulated seconds, or (``stop_at_goal``) half a second after arrival, as an
        episode ends; return the final :meth:`status`."""
        dt = float(self.sim.config.dt)
        if self.config.send_goal:
            self.publish_goal()
        while self.config.wait_for_cmd and self.commands == 0 and not self.rospy.is_shutdown():
            self.publish()  # the start state, until the robot's driver answers
            time.sleep(dt)
            # The clock runs while the scenario waits, else a sim-time driver that ticks
            # on /clock would wait for it forever.
            self._clock_base += dt
        t0, k = time.perf_counter(), 0
        while not self.rospy.is_shutdown() and (max_time is None or self.sim.t < max_time):
            if stop_at_goal and self.reached_at is not None and self.sim.t >= self.reached_at + 0.5:
                break
            due = t0 + k * dt
            delay = due - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            elif delay < -0.25:  # stalled for long (suspended): resume the schedule, no burst
                t0, k = time.perf_counter(), 0
            self.step()
            k += 1
        final = self.status()
        self._status.publish(self._String(data=json.dumps(final)))
        return final


def run(args, ros_argv: list[str] | None = None) -> int:
    """``kinoplan ros-sim``: the paper's scenario (``args.seed``, ``args.obstacles``,
    ``args.obstacle_speed``) as a node until shutdown or ``args.max_time``."""
    # Lazy import: kinoplan's simulator (~0.5 s with its kernels) loads only when the node runs.
    from ..sim import paper_config, paper_scenario

    rospy = import_rospy()
    if args.sim_time:
        # Before init_node: rospy reads /use_sim_time when it starts its clock.
        import rosgraph

        master = rosgraph.Master("/kinoplan_sim_setup")
        master.setParam("/use_sim_time", True)
    rospy.init_node("kinoplan_sim", argv=["kinoplan_sim", *(ros_argv or [])])
    defaults = SimNodeConfig(sim_time=bool(args.sim_time), obstacle_velocities=not args.no_obstacle_velocities)
    values = {
        f.name: rospy.get_param(f"~{f.name}", getattr(defaults, f.name)) for f in dataclasses.fields(SimNodeConfig)
    }
    config = SimNodeConfig(**values)
    sim_cfg = paper_config(n_obstacles=args.obstacles, obstacle_max_speed=args.obstacle_speed)
    sim_seed, _ = np.random.SeedSequence(args.seed).spawn(2)  # the stream `kinoplan simulate` uses
    sim = paper_scenario(np.random.default_rng(sim_seed), config=sim_cfg)
    node = SimNode(sim, config)
    final = node.run(max_time=args.max_time, stop_at_goal=args.stop_at_goal)
    print(json.dumps(final))
    return 0
