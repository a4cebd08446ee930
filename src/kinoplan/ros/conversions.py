"""ROS 1 messages to kinoplan arrays and back.

Readers take any object with the message's field names (a ``rospy`` message, a ROS 2
message, a test's namespace), so they run without ROS; builders import the message
classes when called. Conventions (REP 103): metres, seconds, radians; x forward, y left,
z up; yaw counter-clockwise about z. Frames (REP 105): the field frame is the fixed
frame, ``odom`` → ``base_link`` the robot's.

Obstacles travel as ``visualization_msgs/MarkerArray`` (no custom message to build,
and RViz draws them as they are). One array is the whole current obstacle set:

* every ``CYLINDER`` (or ``SPHERE``) marker with action ``ADD`` is one obstacle: its
  ``id`` is the obstacle's identity, ``pose.position.x/y`` its centre [m] and
  ``scale.x / 2`` its radius [m] (``scale.x`` is the diameter, as RViz draws it);
* its velocity, optional, is ``points[0].x, points[0].y`` [m/s] in the marker's frame
  (RViz ignores ``points`` for cylinders, so the same array still displays). When every
  obstacle carries one the Navigator gets ``(K, 5)`` rows; otherwise ``(K, 3)`` rows
  and the ids, and it estimates each velocity per id from successive arrays;
* other marker types and actions (``DELETE``, ``DELETEALL``, text, arrows) are ignored,
  so an array may carry its own labels.

Every reader raises :class:`~kinoplan.errors.InvalidInputError` naming the field when a
message is unusable (NaN, zero quaternion, negative radius); the node turns that into a
status, never a crash.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import InvalidInputError

__all__ = [
    "CYLINDER",
    "SPHERE",
    "Transform2D",
    "goal_from_pose_stamped",
    "markers_from_obstacles",
    "obstacles_from_markers",
    "odometry_from_state",
    "path_from_trajectory",
    "stamp_seconds",
    "state_from_odometry",
    "twist_from_body",
    "yaw_from_quaternion",
]

#: visualization_msgs/Marker type and action constants (fixed by the message definition).
CYLINDER, SPHERE, LINE_STRIP, LINE_LIST = 3, 2, 4, 5
ADD = 0


def stamp_seconds(stamp) -> float:
    """A ``time`` field (``secs``/``nsecs``, or ROS 2's ``sec``/``nanosec``) in seconds."""
    if hasattr(stamp, "secs"):
        return float(stamp.secs) + 1e-9 * float(stamp.nsecs)
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def _finite(values, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name}: expected finite numbers, got {arr.tolist()}")
    return arr


def yaw_from_quaternion(q, name: str = "orientation") -> float:
    """Yaw [rad] of a quaternion (``x, y, z, w``) about z, in ``(-π, π]``.

    A planar robot's orientation; roll and pitch, if any, are dropped.

    >>> from types import SimpleNamespace as Q
    >>> round(yaw_from_quaternion(Q(x=0.0, y=0.0, z=math.sin(0.5), w=math.cos(0.5))), 12)
    1.0
    """
    x, y, z, w = _finite([q.x, q.y, q.z, q.w], name)
    if x * x + y * y + z * z + w * w < 1e-12:
        raise InvalidInputError(f"{name}: expected a unit quaternion, got all zeros")
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)  # scale-invariant form


def _quaternion(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


class Transform2D:
    """A planar rigid transform ``p_target = R(yaw) p_source + (x, y)``, from tf.

    Built from a ``geometry_msgs/TransformStamped`` (the transform *from* its
    ``child_frame_id`` *to* its ``header.frame_id``, as tf's ``lookup_transform(target,
    source)`` returns), or directly.
    """

    __slots__ = ("c", "s", "x", "y", "yaw")

    def __init__(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0):
        self.x, self.y, self.yaw = float(x), float(y), float(yaw)
        self.c, self.s = math.cos(self.yaw), math.sin(self.yaw)

    @classmethod
    def from_msg(cls, transform_stamped) -> Transform2D:
        tr = transform_stamped.transform
        t = _finite([tr.translation.x, tr.translation.y], "transform.translation")
        return cls(t[0], t[1], yaw_from_quaternion(tr.rotation, "transform.rotation"))

    def pose(self, pose: np.ndarray) -> np.ndarray:
        """``[x, y, θ]`` in the target frame."""
        x, y, th = pose
        return np.array([self.c * x - self.s * y + self.x, self.s * x + self.c * y + self.y, _wrap(th + self.yaw)])

    def vectors(self, v: np.ndarray) -> np.ndarray:
        """Rotate ``(..., 2)`` free vectors (velocities)."""
        v = np.asarray(v, dtype=np.float64)
        return np.stack([self.c * v[..., 0] - self.s * v[..., 1], self.s * v[..., 0] + self.c * v[..., 1]], axis=-1)

    def points(self, p: np.ndarray) -> np.ndarray:
        """Move ``(..., 2)`` points."""
        return self.vectors(p) + np.array([self.x, self.y])

    def obstacles(self, rows: np.ndarray) -> np.ndarray:
        """``(K, 3)`` or ``(K, 5)`` obstacle rows (positions, velocities, radius)."""
        out = np.array(rows, dtype=np.float64)
        out[:, :2] = self.points(out[:, :2])
        if out.shape[1] == 5:
            out[:, 2:4] = self.vectors(out[:, 2:4])
        return out


def _wrap(a: float) -> float:
    return math.remainder(a, 2.0 * math.pi)


def state_from_odometry(msg) -> tuple[float, str, np.ndarray, np.ndarray]:
    """``nav_msgs/Odometry`` → ``(stamp [s], frame_id, pose, velocity)``.

    ``pose`` is ``[x, y, θ]`` in ``header.frame_id``; ``velocity`` is the world-frame
    ``[ẋ, ẏ, ω]`` in that frame. Odometry's twist is expressed in ``child_frame_id``
    (the body, REP 105), so it is rotated by the robot's yaw here.
    """
    p = msg.pose.pose.position
    xy = _finite([p.x, p.y], "odom.pose.position")
    theta = yaw_from_quaternion(msg.pose.pose.orientation, "odom.pose.orientation")
    tw = msg.twist.twist
    body = _finite([tw.linear.x, tw.linear.y, tw.angular.z], "odom.twist")
    c, s = math.cos(theta), math.sin(theta)
    velocity = np.array([c * body[0] - s * body[1], s * body[0] + c * body[1], body[2]])
    return stamp_seconds(msg.header.stamp), msg.header.frame_id, np.array([xy[0], xy[1], theta]), velocity


def goal_from_pose_stamped(msg) -> tuple[str, np.ndarray]:
    """``geometry_msgs/PoseStamped`` (RViz's "2D Nav Goal") → ``(frame_id, [x, y, θ])``."""
    p = msg.pose.position
    xy = _finite([p.x, p.y], "goal.pose.position")
    return msg.header.frame_id, np.array([xy[0], xy[1], yaw_from_quaternion(msg.pose.orientation, "goal.orientation")])


def obstacles_from_markers(msg) -> tuple[str, float, np.ndarray, np.ndarray | None]:
    """``visualization_msgs/MarkerArray`` → ``(frame_id, stamp [s], rows, ids)``.

    ``rows`` is ``(K, 5)`` ``x, y, vx, vy, radius`` when every obstacle marker carries a
    velocity, then ``ids`` is ``None``; otherwise ``(K, 3)`` ``x, y, radius`` with ``ids``
    ``(K,)`` int64. All obstacle markers must share one frame. An array without obstacle
    markers gives ``K = 0`` (an empty field), frame ``""``.
    """
    markers = [m for m in msg.markers if m.type in (CYLINDER, SPHERE) and m.action == ADD]
    if not markers:
        return "", 0.0, np.zeros((0, 5)), None
    frames = {m.header.frame_id for m in markers}
    if len(frames) > 1:
        raise InvalidInputError(f"obstacles: expected one frame_id for all markers, got {sorted(frames)}")
    ids = np.array([m.id for m in markers], dtype=np.int64)
    if len(set(ids.tolist())) != len(ids):
        raise InvalidInputError(f"obstacles: expected distinct marker ids, got {ids.tolist()}")
    pos = _finite([[m.pose.position.x, m.pose.position.y] for m in markers], "obstacles.pose.position")
    radius = 0.5 * _finite([m.scale.x for m in markers], "obstacles.scale.x")
    if np.any(radius < 0.0):
        raise InvalidInputError(f"obstacles.scale.x: expected diameters >= 0, got {(2 * radius).tolist()}")
    stamp = max(stamp_seconds(m.header.stamp) for m in markers)
    if all(len(m.points) > 0 for m in markers):
        vel = _finite([[m.points[0].x, m.points[0].y] for m in markers], "obstacles.points[0] (velocity)")
        return frames.pop(), stamp, np.column_stack([pos, vel, radius]), None
    return frames.pop(), stamp, np.column_stack([pos, radius]), ids


# ---------------------------------------------------------------------- builders
def _header(header, frame_id: str, stamp) -> None:
    header.frame_id = frame_id
    if stamp is not None:
        header.stamp = stamp


def twist_from_body(body) -> Any:
    """``(u, v, r)`` body-frame command → ``geometry_msgs/Twist`` (x forward, y left)."""
    # Lazy import: ROS 1 loads only when a node or a message is built: kinoplan.ros imports without it.
    from geometry_msgs.msg import Twist

    msg = Twist()
    msg.linear.x, msg.linear.y, msg.angular.z = (float(b) for b in body)
    return msg


def odometry_from_state(pose, velocity, *, stamp, frame_id: str = "odom", child_frame_id: str = "base_link"):
    """``[x, y, θ]`` and world-frame ``[ẋ, ẏ, ω]`` → ``nav_msgs/Odometry`` (twist in the body frame)."""
    # Lazy import: ROS 1 loads only when a node or a message is built: kinoplan.ros imports without it.
    from nav_msgs.msg import Odometry

    msg = Odometry()
    _header(msg.header, frame_id, stamp)
    msg.child_frame_id = child_frame_id
    x, y, th = (float(v) for v in pose)
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = _quaternion(th)
    c, s = math.cos(th), math.sin(th)
    vx, vy, om = (float(v) for v in velocity)
    msg.twist.twist.linear.x, msg.twist.twist.linear.y = c * vx + s * vy, -s * vx + c * vy
    msg.twist.twist.angular.z = om
    return msg


def _cylinder(marker_id: int, x: float, y: float, radius: float, *, frame_id, stamp, ns, rgba, height=0.4):
    # Lazy import: ROS 1 loads only when a node or a message is built: kinoplan.ros imports without it.
    from visualization_msgs.msg import Marker

    m = Marker()
    _header(m.header, frame_id, stamp)
    m.ns, m.id, m.type, m.action = ns, int(marker_id), CYLINDER, ADD
    m.pose.position.x, m.pose.position.y, m.pose.position.z = float(x), float(y), 0.5 * height
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = 2.0 * float(radius)
    m.scale.z = height
    m.color.r, m.color.g, m.color.b, m.color.a = rgba
    return m


def markers_from_obstacles(rows, ids=None, *, frame_id: str, stamp=None, with_velocity: bool = True, ns="obstacles"):
    """``(K, 5)`` obstacle rows → ``visualization_msgs/MarkerArray`` in the format that
    :func:`obstacles_from_markers` reads (velocity in ``points[0]`` when ``with_velocity``)."""
    # Lazy import: ROS 1 loads only when a node or a message is built: kinoplan.ros imports without it.
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import MarkerArray

    rows = np.asarray(rows, dtype=np.float64).reshape(-1, 5)
    ids = range(len(rows)) if ids is None else ids
    out = MarkerArray()
    for i, row in zip(ids, rows):
        m = _cylinder(i, row[0], row[1], row[4], frame_id=frame_id, stamp=stamp, ns=ns, rgba=(0.35, 0.45, 0.6, 0.9))
        if with_velocity:
            m.points = [Point(x=float(row[2]), y=float(row[3]), z=0.0)]
        out.markers.append(m)
    return out


def path_from_trajectory(traj, *, frame_id: str, to_stamp, dt: float = 0.05):
    """A ``kp.Trajectory`` (x, y over time) → ``nav_msgs/Path``; ``to_stamp(t)`` gives each
    pose's ``header.stamp``, headings follow the direction of travel."""
    # Lazy import: ROS 1 loads only when a node or a message is built: kinoplan.ros imports without it.
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path

    msg = Path()
    _header(msg.header, frame_id, to_stamp(traj.t0))
    ts = np.linspace(traj.t0, traj.t_end, max(2, int(traj.duration / dt) + 1))
    states = traj.state(ts)
    for t, s in zip(ts, states):
        ps = PoseStamped()
        _header(ps.header, frame_id, to_stamp(float(t)))
        ps.pose.position.x, ps.pose.position.y = float(s[0]), float(s[1])
        yaw = math.atan2(s[3], s[2]) if math.hypot(s[2], s[3]) > 1e-6 else 0.0
        q = ps.pose.orientation
        q.x, q.y, q.z, q.w = _quaternion(yaw)
        msg.poses.append(ps)
    return msg


def plan_markers(last_plan, *, frame_id: str, stamp, horizon: float = 2.0):
    """Markers of one plan cycle: predicted obstacles (their constant-velocity paths and
    positions at the plan's end), the tree's edges, the reference translation."""
    # Lazy import: ROS 1 loads only when a node or a message is built: kinoplan.ros imports without it.
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker, MarkerArray

    out = MarkerArray()
    clear = Marker()
    clear.action = 3  # DELETEALL: this array replaces the previous cycle's
    out.markers.append(clear)

    def line(ns: str, kind: int, xy: np.ndarray, rgba, width: float):
        m = Marker()
        _header(m.header, frame_id, stamp)
        m.ns, m.id, m.type, m.action = ns, 0, kind, ADD
        m.pose.orientation.w = 1.0
        m.scale.x = width
        m.color.r, m.color.g, m.color.b, m.color.a = rgba
        m.points = [Point(x=float(x), y=float(y), z=0.02) for x, y in np.asarray(xy).reshape(-1, 2)]
        return m

    traj = getattr(last_plan, "trajectory", None)
    if traj is not None:
        horizon = max(float(traj.duration), 0.5)
        ts = np.linspace(traj.t0, traj.t_end, max(2, int(traj.duration / 0.05) + 1))
        out.markers.append(line("reference", LINE_STRIP, traj.state(ts)[:, :2], (0.1, 0.4, 1.0, 1.0), 0.05))
    obstacles = getattr(last_plan, "obstacles", None)
    if obstacles is not None and len(obstacles):
        obs = np.asarray(obstacles, dtype=np.float64).reshape(-1, 5)
        ends = obs[:, :2] + horizon * obs[:, 2:4]
        seg = np.stack([obs[:, :2], ends], axis=1).reshape(-1, 2)
        out.markers.append(line("predictions", LINE_LIST, seg, (0.35, 0.45, 0.6, 0.6), 0.03))
        for k, (end, o) in enumerate(zip(ends, obs)):
            m = _cylinder(
                k, end[0], end[1], o[4], frame_id=frame_id, stamp=stamp, ns="predicted", rgba=(0.35, 0.45, 0.6, 0.3)
            )
            m.scale.z = 0.02
            out.markers.append(m)
    tree = getattr(last_plan, "tree", None)
    if tree is not None and len(tree.parents) > 1:
        parents = np.asarray(tree.parents)
        child = np.flatnonzero(parents >= 0)
        seg = np.stack([tree.states[parents[child], :2], tree.states[child, :2]], axis=1).reshape(-1, 2)
        out.markers.append(line("tree", LINE_LIST, seg, (0.5, 0.5, 0.5, 0.6), 0.015))
    return out
