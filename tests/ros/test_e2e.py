"""The paper's online experiment over ROS: a real master, ``kinoplan ros-sim`` and
``kinoplan ros`` as two processes, no launch file. The robot crosses corner to corner
among 8 moving robots; the test listens to what a robot base and RViz would see."""

from __future__ import annotations

import ast
import json
import time

import numpy as np
import pytest
from rosproc import Listener, Proc, Rates

pytestmark = [
    pytest.mark.usefixtures("rospy_node"),
    pytest.mark.filterwarnings("ignore:notifyAll:DeprecationWarning"),
]

#: A seed whose episode `kinoplan simulate` finishes without contact (seed 1: 9.6 s).
SEED = 1


@pytest.fixture(scope="module")
def experiment(ros_env, rospy_node, tmp_path_factory):
    from geometry_msgs.msg import Twist, TwistStamped
    from nav_msgs.msg import Path
    from std_msgs.msg import String
    from visualization_msgs.msg import MarkerArray

    rospy = rospy_node
    ns = "/e2e"
    record = tmp_path_factory.mktemp("e2e") / "node.mcap"
    listeners = {
        "cmd": Listener(rospy, f"{ns}/cmd_vel", Twist),
        "stamped": Listener(rospy, f"{ns}/cmd_vel_stamped", TwistStamped),
        "status": Listener(rospy, f"{ns}/status", String),
        "plan": Listener(rospy, f"{ns}/plan", Path),
        "markers": Listener(rospy, f"{ns}/markers", MarkerArray),
        "sim": Listener(rospy, f"{ns}/sim_status", String),
    }
    node = Proc(["ros", "--seed", "0", "--record", str(record), f"__ns:={ns}"], ros_env)
    sim = Proc(["ros-sim", "--seed", str(SEED), "--stop-at-goal", "--max-time", "30", f"__ns:={ns}"], ros_env)
    try:
        sim.proc.wait(timeout=50)
        final = json.loads(sim.lines[-1])
        # The simulator has stopped: the node must notice and stop the robot.
        stale = listeners["status"].wait(lambda m: m.data.startswith("STALE_ODOM"), timeout=5, proc=node)
        time.sleep(0.2)
        last_cmd = listeners["cmd"].latest()
    finally:
        sim.stop()
        node_rc = node.stop()
    yield {
        "final": final,
        "stale": stale.data,
        "last_cmd": last_cmd,
        "node_rc": node_rc,
        "node_out": node.lines,
        "ages": np.array(
            [
                (recv - m.header.stamp.to_sec()) * 1e3
                for recv, (_, m) in zip(listeners["stamped"].ros_times, listeners["stamped"].snapshot())
                if m.header.stamp.to_sec() > 0 and (m.twist.linear.x or m.twist.linear.y or m.twist.angular.z)
            ]
        ),
        "record": record,
        **{k: v.snapshot() for k, v in listeners.items()},
    }
    for v in listeners.values():
        v.close()


def test_corner_to_corner_goal_reached_without_contact(experiment):
    final = experiment["final"]
    print(f"\nros-sim: {final}")
    assert final["reached_at"] is not None, final
    assert final["contacts_at_arrival"] == 0, final
    statuses = {m.data.split(":")[0] for _, m in experiment["status"]}
    assert {"DRIVING", "ARRIVED"} <= statuses, statuses


def _tick_times(record) -> np.ndarray:
    """The node's control ticks that drove the robot, on its own clock: the log times [s]
    of its recording's ``/tracking`` rows."""
    from mcap.reader import make_reader

    with open(record, "rb") as fh:
        return np.array([m.log_time * 1e-9 for _, _, m in make_reader(fh).iter_messages(topics=["/tracking"])])


def test_cmd_vel_at_60_hz_and_its_age(experiment):
    cmds = experiment["cmd"]
    moving = [i for i, (_, m) in enumerate(cmds) if m.linear.x or m.linear.y or m.angular.z]
    # Every command from the first to the last that moves the robot (zeros in between count:
    # the rate is the topic's, whatever the command says).
    times = np.array([t for t, _ in cmds[moving[0] : moving[-1] + 1]])
    assert len(times) > 300  # several seconds of driving
    # The node's own schedule, which no stall of this listening process can move.
    ticks = _tick_times(experiment["record"])
    rates = Rates(times, ticks)
    ages = experiment["ages"]
    ages = ages[np.isfinite(ages)]
    stats = [ln for ln in experiment["node_out"] if ln.startswith("kinoplan ros: {")]
    print(f"\n{rates}; command age [ms] median {np.median(ages):.2f} p99 {np.percentile(ages, 99):.2f}")
    print(f"{len(times)} commands in {np.ptp(times):.2f} s, {len(ticks)} ticks in {np.ptp(ticks):.2f} s")
    print(stats[-1] if stats else experiment["node_out"][-5:])
    rates.check(60.0)
    assert np.all(ages > -1.0)  # stamps are the odometry's: never from the future (1 ms clock slack)
    assert stats, "the node printed no statistics on shutdown"
    parsed = ast.literal_eval(stats[-1].split(": ", 1)[1])
    assert parsed["command_age_ms"]["median"] is not None


def test_stale_odometry_stops_the_robot(experiment):
    assert "age" in experiment["stale"]
    cmd = experiment["last_cmd"]
    assert (cmd.linear.x, cmd.linear.y, cmd.angular.z) == (0.0, 0.0, 0.0)
    assert experiment["node_rc"] == 0, experiment["node_out"][-10:]


def test_plan_and_markers_for_rviz(experiment):
    paths = [m for _, m in experiment["plan"] if m.poses]
    assert paths and {p.header.frame_id for p in paths} == {"field"}
    ends = [p.poses[-1].pose.position for p in paths]
    assert min(np.hypot(e.x - 8.0, e.y - 5.0) for e in ends) < 0.2  # plans lead to the goal
    namespaces = {mk.ns for _, arr in experiment["markers"] for mk in arr.markers}
    assert {"reference", "predictions", "tree"} <= namespaces


def test_node_recording_opens(experiment):
    from mcap.reader import make_reader

    from kinoplan.recording import CHANNELS

    with open(experiment["record"], "rb") as fh:
        summary = make_reader(fh).get_summary()
    topics = {c.topic for c in summary.channels.values()}
    assert topics == set(CHANNELS)
    counts = summary.statistics.channel_message_counts
    by_topic = {summary.channels[cid].topic: n for cid, n in counts.items()}
    assert by_topic["/tracking"] > 300 and by_topic["/plan_cycles"] > 10


def test_use_sim_time_the_simulator_is_the_clock(ros_env, rospy_node):
    """``ros-sim --sim-time`` sets /use_sim_time and publishes /clock; the node then runs
    on it: its commands are stamped in simulated time, not in wall time (~1.8e9 s)."""
    from geometry_msgs.msg import TwistStamped
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    rospy = rospy_node
    ns = "/simtime"
    clock = Listener(rospy, "/clock", Clock)
    stamped = Listener(rospy, f"{ns}/cmd_vel_stamped", TwistStamped)
    status = Listener(rospy, f"{ns}/status", String)
    # ros-sim --sim-time sets /use_sim_time itself; set here first, both can start at once.
    rospy.set_param("/use_sim_time", True)
    sim = Proc(["ros-sim", "--sim-time", "--seed", str(SEED), "--max-time", "3", f"__ns:={ns}"], ros_env)
    node = Proc(["ros", f"__ns:={ns}"], ros_env)
    try:
        clock.wait(timeout=20, proc=sim)
        status.wait(lambda m: m.data == "DRIVING", timeout=30, proc=node)
        msg = stamped.wait(lambda m: m.twist.linear.x != 0.0, timeout=5, proc=node)
        sim_now = clock.latest().clock.to_sec()
        assert 1.0 < msg.header.stamp.to_sec() <= sim_now < 1e6
        sim.proc.wait(timeout=30)
    finally:
        sim.stop()
        node.stop()
        rospy.set_param("/use_sim_time", False)  # the master outlives this test
        for listener in (clock, stamped, status):
            listener.close()
