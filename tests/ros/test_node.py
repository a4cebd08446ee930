"""The Navigator node against a real ROS master, in this process, with a fake Navigator:
what the node passes in and out, its rate, the command's age, stale and bad inputs.

The fake records what it is given, so each test checks the conversions and the node's
decisions (zero twist, statuses) exactly; the real Navigator drives in test_e2e.py.
"""

from __future__ import annotations

import enum
import math
import threading
import time
from types import SimpleNamespace

import numpy as np
import pytest
from rosproc import Rates, require_ros

from kinoplan.errors import InvalidInputError

pytestmark = [
    pytest.mark.usefixtures("rospy_node"),
    pytest.mark.filterwarnings("ignore:notifyAll:DeprecationWarning"),  # Debian's rospy
]


class _Status(enum.Enum):
    DRIVING = 1


class FakeNavigator:
    """Returns a fixed command; records every call (thread-safe)."""

    BODY = (0.5, -0.25, 0.125)

    def __init__(self):
        self.lock = threading.Lock()
        self.updates: list[dict] = []
        self.goals: list[np.ndarray] = []
        self.trajectory = None
        self.last_plan = None
        self.obstacles = np.zeros((0, 5))

    def set_goal(self, goal):
        goal = np.asarray(goal, dtype=np.float64)
        if not np.all(np.isfinite(goal)):
            raise InvalidInputError(f"goal: expected finite numbers, got {goal}")
        with self.lock:
            self.goals.append(goal)

    def update(self, t, *, pose, velocity, obstacles=None, obstacle_ids=None):
        with self.lock:
            self.updates.append(
                {
                    "t": t,
                    "pose": np.array(pose),
                    "velocity": np.array(velocity),
                    "obstacles": obstacles,
                    "ids": obstacle_ids,
                }
            )
        return SimpleNamespace(body=np.array(self.BODY), world=np.zeros(3), status=_Status.DRIVING)


class Harness:
    """A NavigatorNode in namespace ``ns`` plus this test's publishers and listeners."""

    def __init__(self, ns: str, **config):
        require_ros()
        from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
        from nav_msgs.msg import Odometry
        from std_msgs.msg import String
        from visualization_msgs.msg import MarkerArray

        from kinoplan.ros._rospy import import_rospy
        from kinoplan.ros.node import NavigatorNode, NodeConfig

        self.rospy = rospy = import_rospy()
        self.ns = ns
        self.fake = FakeNavigator()
        self.node = NavigatorNode(self.fake, NodeConfig(**config), ns=ns)
        self.cmds: list[tuple[float, tuple]] = []
        self.stamped: list[tuple[float, float]] = []
        self.statuses: list[str] = []
        self.lock = threading.Lock()
        self.odom_pub = rospy.Publisher(f"{ns}/odom", Odometry, queue_size=1, tcp_nodelay=True)
        self.obs_pub = rospy.Publisher(f"{ns}/obstacles", MarkerArray, queue_size=1)
        self.goal_pub = rospy.Publisher(f"{ns}/goal", PoseStamped, queue_size=1)
        self.subs = [
            rospy.Subscriber(f"{ns}/cmd_vel", Twist, self._on_cmd, tcp_nodelay=True),
            rospy.Subscriber(f"{ns}/cmd_vel_stamped", TwistStamped, self._on_stamped, tcp_nodelay=True),
            rospy.Subscriber(f"{ns}/status", String, self._on_status),
        ]
        self._stop = threading.Event()
        self.paused = threading.Event()
        self.obstacles_paused = threading.Event()
        self.bad_odom = None
        self.obstacle_rows = np.array([[1.0, 1.0, 0.5, 0.0, 0.25]])
        self.obstacle_velocities = True
        self._wait_connected()

    def _wait_connected(self):
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:
            if (
                self.odom_pub.get_num_connections()
                and self.obs_pub.get_num_connections()
                and self.goal_pub.get_num_connections()
                and all(s.get_num_connections() for s in self.subs)
            ):
                return
            time.sleep(0.02)
        raise AssertionError("publishers and subscribers did not connect")

    def _on_cmd(self, msg):
        with self.lock:
            self.cmds.append((time.perf_counter(), (msg.linear.x, msg.linear.y, msg.angular.z)))

    def _on_stamped(self, msg):
        with self.lock:
            self.stamped.append((self.rospy.get_time(), msg.header.stamp.to_sec()))

    def _on_status(self, msg):
        with self.lock:
            self.statuses.append(msg.data)

    def feed(self):
        """Publish odometry at 60 Hz and obstacles at 30 Hz until stopped (a thread)."""
        from kinoplan.ros import conversions as conv

        def loop():
            k = 0
            while not self._stop.is_set():
                now = self.rospy.Time.now()
                if not self.paused.is_set():
                    odom = conv.odometry_from_state([1.0, 2.0, 0.5], [0.2, 0.1, 0.0], stamp=now, frame_id="field")
                    if self.bad_odom is not None:
                        self.bad_odom(odom)
                    self.odom_pub.publish(odom)
                    if k % 2 == 0 and not self.obstacles_paused.is_set():
                        arr = conv.markers_from_obstacles(
                            self.obstacle_rows, frame_id="field", stamp=now, with_velocity=self.obstacle_velocities
                        )
                        self.obs_pub.publish(arr)
                k += 1
                time.sleep(1 / 60)

        self.thread = threading.Thread(target=loop, daemon=True)
        self.thread.start()
        return self

    def wait_status(self, prefix: str, timeout: float = 3.0) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self.lock:
                hits = [s for s in self.statuses if s.startswith(prefix)]
            if hits:
                return hits[-1]
            time.sleep(0.01)
        raise AssertionError(f"no status {prefix!r}; got {self.statuses[-5:]}")

    def clear(self):
        with self.lock:
            self.cmds.clear()
            self.statuses.clear()
            self.stamped.clear()

    def close(self):
        self._stop.set()
        self.node.close()
        for s in self.subs:
            s.unregister()
        for p in (self.odom_pub, self.obs_pub, self.goal_pub):
            p.unregister()


@pytest.fixture
def harness(request):
    made = []

    def make(ns, **config):
        h = Harness(ns, **config)
        made.append(h)
        return h

    yield make
    for h in made:
        h.close()


def _goal(rospy, x, y, yaw, frame="field"):
    from geometry_msgs.msg import PoseStamped

    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.header.stamp = rospy.Time.now()
    msg.pose.position.x, msg.pose.position.y = x, y
    msg.pose.orientation.z, msg.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return msg


def test_commands_at_60_hz_with_measured_age(harness):
    h = harness("/rate").feed()
    h.node.start()
    h.wait_status("DRIVING")
    h.clear()
    time.sleep(3.0)
    with h.lock:
        cmds = [c for c in h.cmds if c[1] == FakeNavigator.BODY]
        stamped = list(h.stamped)
    times = np.array([c[0] for c in cmds])
    ticks = np.array([u["t"] for u in h.fake.updates])
    ticks = ticks[ticks >= ticks[-1] - 3.0]  # the node's own clock, over the same seconds
    rates = Rates(times, ticks)
    ages = np.array([(recv - stamp) * 1e3 for recv, stamp in stamped])
    lateness = np.asarray(h.node.lateness_ms)
    print(
        f"\n{rates}, over {len(times)} commands; command age [ms] "
        f"median {np.median(ages):.2f} p99 {np.percentile(ages, 99):.2f}; node tick lateness [ms] "
        f"median {np.median(lateness):.3f} p99 {np.percentile(lateness, 99):.3f}"
    )
    rates.check(60.0)
    assert np.all(ages >= 0.0)  # every command answers odometry that had already arrived
    # The node passes the odometry through in the field frame, velocity into the world frame.
    last = h.fake.updates[-1]
    np.testing.assert_allclose(last["pose"], [1.0, 2.0, 0.5])
    np.testing.assert_allclose(last["velocity"], [0.2, 0.1, 0.0], atol=1e-12)
    np.testing.assert_allclose(last["obstacles"], h.obstacle_rows)
    assert last["ids"] is None
    assert np.all(np.diff([u["t"] for u in h.fake.updates]) > 0)  # strictly increasing t


def test_stale_odometry_gives_zero_twist_then_recovers(harness):
    h = harness("/stale").feed()
    h.node.start()
    h.wait_status("DRIVING")
    h.paused.set()
    status = h.wait_status("STALE_ODOM")
    assert "age" in status
    calls = len(h.fake.updates)
    h.clear()
    time.sleep(0.3)
    with h.lock:
        cmds = [c[1] for c in h.cmds]
    assert cmds and all(c == (0.0, 0.0, 0.0) for c in cmds)  # never the last command repeated
    assert len(h.fake.updates) == calls  # the Navigator is not fed stale data
    h.clear()
    h.paused.clear()
    h.wait_status("DRIVING")


def test_stale_obstacles_stop_the_robot(harness):
    h = harness("/stale_obs", obstacle_timeout=0.2).feed()
    h.node.start()
    h.wait_status("DRIVING")
    h.obstacles_paused.set()  # perception dies, odometry goes on
    h.wait_status("STALE_OBSTACLES")
    time.sleep(0.1)
    with h.lock:
        assert h.cmds[-1][1] == (0.0, 0.0, 0.0)


def test_obstacles_without_velocities_pass_ids(harness):
    h = harness("/ids").feed()
    h.obstacle_rows = np.array([[1.0, 1.0, 0.0, 0.0, 0.25], [2.0, -1.0, 0.0, 0.0, 0.5]])
    h.obstacle_velocities = False
    h.node.start()
    h.wait_status("DRIVING")
    time.sleep(0.2)
    last = h.fake.updates[-1]
    np.testing.assert_allclose(last["obstacles"], [[1.0, 1.0, 0.25], [2.0, -1.0, 0.5]])
    assert last["ids"].tolist() == [0, 1]


def test_bad_messages_give_statuses_not_crashes(harness):
    from visualization_msgs.msg import MarkerArray

    from kinoplan.ros import conversions as conv

    h = harness("/bad").feed()
    h.node.start()
    h.wait_status("DRIVING")

    # NaN pose: zero twist and BAD_ODOM while it lasts.
    def nan_pose(odom):
        odom.pose.pose.position.x = float("nan")

    h.bad_odom = nan_pose
    assert "odom.pose.position" in h.wait_status("BAD_ODOM")
    time.sleep(0.1)
    with h.lock:
        assert h.cmds[-1][1] == (0.0, 0.0, 0.0)

    def zero_quaternion(odom):
        q = odom.pose.pose.orientation
        q.x = q.y = q.z = q.w = 0.0

    h.bad_odom = zero_quaternion
    assert "quaternion" in h.wait_status("BAD_ODOM: odom.pose.orientation")
    h.bad_odom = None
    h.wait_status("DRIVING")

    # A goal with NaN, a goal in a frame tf does not know: refused, nothing else changes.
    h.goal_pub.publish(_goal(h.rospy, float("nan"), 0.0, 0.0))
    assert "goal.pose.position" in h.wait_status("REJECTED_GOAL")
    h.clear()
    h.goal_pub.publish(_goal(h.rospy, 1.0, 0.0, 0.0, frame="nowhere"))
    assert "nowhere" in h.wait_status("REJECTED_GOAL")
    h.goal_pub.publish(_goal(h.rospy, 8.0, 5.0, 1.5))
    deadline = time.monotonic() + 2
    while not h.fake.goals and time.monotonic() < deadline:
        time.sleep(0.01)
    np.testing.assert_allclose(h.fake.goals[-1], [8.0, 5.0, 1.5])

    # An obstacle array with NaN: refused; an empty array: an empty field, accepted.
    bad = conv.markers_from_obstacles([[float("nan"), 0.0, 0.0, 0.0, 0.25]], frame_id="field")
    h.obstacle_rows = np.zeros((0, 5))
    h.obs_pub.publish(bad)
    assert "obstacles.pose.position" in h.wait_status("REJECTED_OBSTACLES")
    h.obs_pub.publish(MarkerArray())
    time.sleep(0.2)
    assert h.fake.updates[-1]["obstacles"].shape == (0, 5)
    assert h.node.status == "DRIVING"
    assert h.node._thread is not None and h.node._thread.is_alive()


def test_goal_in_another_frame_goes_through_tf(harness):
    import tf2_ros
    from geometry_msgs.msg import TransformStamped

    h = harness("/tf").feed()
    h.node.start()
    h.wait_status("DRIVING")
    broadcaster = tf2_ros.StaticTransformBroadcaster()
    tf = TransformStamped()
    tf.header.frame_id, tf.child_frame_id = "field", "robot_team_frame"
    tf.header.stamp = h.rospy.Time.now()
    tf.transform.translation.x = 1.0
    tf.transform.rotation.z, tf.transform.rotation.w = 1.0, 0.0  # half a turn
    broadcaster.sendTransform(tf)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        h.goal_pub.publish(_goal(h.rospy, 2.0, 0.0, 0.0, frame="robot_team_frame"))
        time.sleep(0.2)
        if h.fake.goals:
            break
    np.testing.assert_allclose(h.fake.goals[-1], [-1.0, 0.0, math.pi], atol=1e-9)
