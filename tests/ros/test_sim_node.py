"""``kinoplan ros-sim`` as a process against a real master: what it publishes, that it
drives by cmd_vel, and that a command that stops arriving stops the robot."""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest
from rosproc import Listener, Proc

pytestmark = [
    pytest.mark.usefixtures("rospy_node"),
    pytest.mark.filterwarnings("ignore:notifyAll:DeprecationWarning"),
]


def test_ros_sim_publishes_the_scenario_and_obeys_cmd_vel(ros_env, rospy_node):
    from geometry_msgs.msg import PoseStamped, Twist
    from nav_msgs.msg import Odometry
    from std_msgs.msg import String
    from visualization_msgs.msg import MarkerArray

    from kinoplan.ros import conversions as conv

    rospy = rospy_node
    ns = "/simtest"
    odom = Listener(rospy, f"{ns}/odom", Odometry)
    obstacles = Listener(rospy, f"{ns}/obstacles", MarkerArray)
    goal = Listener(rospy, f"{ns}/goal", PoseStamped)
    status = Listener(rospy, f"{ns}/sim_status", String)
    cmd = rospy.Publisher(f"{ns}/cmd_vel", Twist, queue_size=1)
    sim = Proc(["ros-sim", "--seed", "0", "--max-time", "30", f"__ns:={ns}"], ros_env)
    try:
        first = odom.wait(timeout=20, proc=sim)
        assert (first.header.frame_id, first.child_frame_id) == ("odom", "base_link")
        _, _, pose, _ = conv.state_from_odometry(first)
        np.testing.assert_allclose(pose, [-8.0, -5.0, 0.0], atol=1e-6)  # the paper's start corner
        g = goal.wait(timeout=5, proc=sim)
        frame, target = conv.goal_from_pose_stamped(g)
        assert frame == "field"
        np.testing.assert_allclose(target, [8.0, 5.0, math.pi / 2], atol=1e-9)
        arr = obstacles.wait(lambda m: len(m.markers) > 0, timeout=5, proc=sim)
        frame, _, rows, ids = conv.obstacles_from_markers(arr)
        assert frame == "field" and rows.shape == (8, 5) and ids is None
        # Drive forward (+x, the robot faces +x) for one second.
        start = time.perf_counter()
        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline:
            cmd.publish(Twist(linear=type(Twist().linear)(x=1.0, y=0.0, z=0.0)))
            time.sleep(1 / 30)
        _, _, pose, _ = conv.state_from_odometry(odom.latest())
        # It drove at speed under the commands. (Judged over the whole second, not at its
        # end: on a loaded 2-core machine one stall of the publishing process longer than
        # the 0.25 s watchdog lets the base brake before the last reading.)
        top = max(conv.state_from_odometry(m)[3][0] for t, m in odom.snapshot() if t >= start)
        assert pose[0] > -7.8 and top > 0.5
        # Commands stop: the simulated base's watchdog brings it to rest.
        rest = odom.wait(
            lambda m: abs(m.twist.twist.linear.x) < 1e-3 and m.header.stamp.to_sec() > 0, timeout=5, new_only=True
        )
        assert conv.state_from_odometry(rest)[2][0] >= pose[0]  # it braked forwards (never back), then stopped
        report = json.loads(status.wait(lambda m: json.loads(m.data)["commands"] > 0, timeout=5).data)
        assert report["contacts"] >= 0 and report["reached_goal"] is False
    finally:
        assert sim.stop() == 0, sim.output
        for listener in (odom, obstacles, goal, status):
            listener.close()
        cmd.unregister()
    final = json.loads(sim.lines[-1])  # the summary it prints on exit
    assert set(final) >= {"t", "contacts", "min_clearance", "distance_to_goal", "reached_goal"}
