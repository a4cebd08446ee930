"""Message conversions. Readers run on plain namespaces (no ROS needed); builders and
round trips use the real message classes."""

from __future__ import annotations

import math
from types import SimpleNamespace as NS

import numpy as np
import pytest
from rosproc import require_ros

from kinoplan.errors import InvalidInputError
from kinoplan.ros import conversions as conv


def _stamp(t: float) -> NS:
    return NS(secs=int(t), nsecs=round((t - int(t)) * 1e9))


def _quat(yaw: float) -> NS:
    return NS(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def _odom(x=1.0, y=2.0, yaw=0.5, u=1.0, v=0.5, r=0.2, frame="odom", t=12.25) -> NS:
    return NS(
        header=NS(stamp=_stamp(t), frame_id=frame),
        child_frame_id="base_link",
        pose=NS(pose=NS(position=NS(x=x, y=y, z=0.0), orientation=_quat(yaw))),
        twist=NS(twist=NS(linear=NS(x=u, y=v, z=0.0), angular=NS(x=0.0, y=0.0, z=r))),
    )


def _marker(i, x, y, radius, velocity=None, frame="field", kind=conv.CYLINDER, action=conv.ADD) -> NS:
    points = [] if velocity is None else [NS(x=velocity[0], y=velocity[1], z=0.0)]
    return NS(
        header=NS(stamp=_stamp(3.5), frame_id=frame),
        id=i,
        type=kind,
        action=action,
        pose=NS(position=NS(x=x, y=y, z=0.2), orientation=_quat(0.0)),
        scale=NS(x=2 * radius, y=2 * radius, z=0.4),
        points=points,
    )


def test_yaw_from_quaternion_and_its_checks():
    for yaw in np.linspace(-3.1, 3.1, 13):
        assert conv.yaw_from_quaternion(_quat(yaw)) == pytest.approx(yaw, abs=1e-12)
    # Not normalised: the same yaw.
    q = _quat(1.0)
    assert conv.yaw_from_quaternion(NS(x=0.0, y=0.0, z=3 * q.z, w=3 * q.w)) == pytest.approx(1.0)
    with pytest.raises(InvalidInputError, match="orientation: expected a unit quaternion, got all zeros"):
        conv.yaw_from_quaternion(NS(x=0.0, y=0.0, z=0.0, w=0.0))
    with pytest.raises(InvalidInputError, match="orientation: expected finite"):
        conv.yaw_from_quaternion(NS(x=0.0, y=0.0, z=float("nan"), w=1.0))


def test_odometry_twist_is_body_frame_rotated_into_the_world():
    stamp, frame, pose, vel = conv.state_from_odometry(_odom(yaw=math.pi / 2, u=1.0, v=0.0, r=0.3))
    assert stamp == pytest.approx(12.25) and frame == "odom"
    np.testing.assert_allclose(pose, [1.0, 2.0, math.pi / 2])
    np.testing.assert_allclose(vel, [0.0, 1.0, 0.3], atol=1e-12)  # forward while facing +y is +y
    _, _, _, vel = conv.state_from_odometry(_odom(yaw=math.pi / 2, u=0.0, v=1.0))
    np.testing.assert_allclose(vel[:2], [-1.0, 0.0], atol=1e-12)  # left while facing +y is -x


def test_bad_odometry_names_the_field():
    with pytest.raises(InvalidInputError, match=r"odom\.pose\.position: expected finite"):
        conv.state_from_odometry(_odom(x=float("nan")))
    with pytest.raises(InvalidInputError, match=r"odom\.twist: expected finite"):
        conv.state_from_odometry(_odom(r=float("inf")))


def test_markers_with_velocities_give_rows_of_five():
    msg = NS(
        markers=[
            _marker(4, 1.0, 2.0, 0.25, velocity=(0.5, -0.5)),
            _marker(9, -3.0, 0.0, 0.3, velocity=(0.0, 1.0)),
            _marker(1, 0.0, 0.0, 5.0, kind=9),  # a TEXT_VIEW_FACING label: ignored
            _marker(2, 0.0, 0.0, 5.0, action=2),  # DELETE: ignored
        ]
    )
    frame, stamp, rows, ids = conv.obstacles_from_markers(msg)
    assert frame == "field" and stamp == pytest.approx(3.5) and ids is None
    np.testing.assert_allclose(rows, [[1.0, 2.0, 0.5, -0.5, 0.25], [-3.0, 0.0, 0.0, 1.0, 0.3]])


def test_markers_without_velocities_give_rows_of_three_and_ids():
    msg = NS(markers=[_marker(4, 1.0, 2.0, 0.25), _marker(9, -3.0, 0.0, 0.3, velocity=(1.0, 0.0))])
    _, _, rows, ids = conv.obstacles_from_markers(msg)
    np.testing.assert_allclose(rows, [[1.0, 2.0, 0.25], [-3.0, 0.0, 0.3]])
    assert ids.tolist() == [4, 9]


def test_empty_marker_array_is_an_empty_field():
    frame, _, rows, ids = conv.obstacles_from_markers(NS(markers=[]))
    assert rows.shape == (0, 5) and ids is None and frame == ""


@pytest.mark.parametrize(
    ("markers", "match"),
    [
        ([_marker(1, float("nan"), 0.0, 0.25)], r"obstacles\.pose\.position: expected finite"),
        ([_marker(1, 0.0, 0.0, -0.25)], r"obstacles\.scale\.x: expected diameters >= 0"),
        ([_marker(1, 0.0, 0.0, 0.25), _marker(1, 1.0, 0.0, 0.25)], "distinct marker ids"),
        ([_marker(1, 0.0, 0.0, 0.25), _marker(2, 1.0, 0.0, 0.25, frame="odom")], "one frame_id"),
        ([_marker(1, 0.0, 0.0, 0.25, velocity=(float("nan"), 0.0))], "velocity"),
    ],
)
def test_bad_marker_arrays_name_what_is_wrong(markers, match):
    with pytest.raises(InvalidInputError, match=match):
        conv.obstacles_from_markers(NS(markers=markers))


def test_transform2d_moves_poses_and_rotates_velocities():
    tf = conv.Transform2D(1.0, -2.0, math.pi / 2)
    np.testing.assert_allclose(tf.pose(np.array([1.0, 0.0, 0.25])), [1.0, -1.0, 0.25 + math.pi / 2], atol=1e-12)
    rows = tf.obstacles(np.array([[1.0, 0.0, 1.0, 0.0, 0.3]]))
    np.testing.assert_allclose(rows, [[1.0, -1.0, 0.0, 1.0, 0.3]], atol=1e-12)
    msg = NS(transform=NS(translation=NS(x=1.0, y=-2.0, z=0.0), rotation=_quat(math.pi / 2)))
    assert conv.Transform2D.from_msg(msg).yaw == pytest.approx(math.pi / 2)


def test_goal_from_pose_stamped():
    msg = NS(header=NS(frame_id="field"), pose=NS(position=NS(x=8.0, y=5.0, z=0.0), orientation=_quat(1.2)))
    frame, goal = conv.goal_from_pose_stamped(msg)
    assert frame == "field"
    np.testing.assert_allclose(goal, [8.0, 5.0, 1.2])


def test_builders_round_trip_with_real_messages():
    require_ros()
    from kinoplan.ros._rospy import import_rospy

    rospy = import_rospy()
    stamp = rospy.Time.from_sec(5.5)
    odom = conv.odometry_from_state([1.0, -1.0, 2.0], [0.3, -0.4, 0.1], stamp=stamp)
    t, frame, pose, vel = conv.state_from_odometry(odom)
    assert t == pytest.approx(5.5) and frame == "odom" and odom.child_frame_id == "base_link"
    np.testing.assert_allclose(pose, [1.0, -1.0, 2.0])
    np.testing.assert_allclose(vel, [0.3, -0.4, 0.1], atol=1e-12)
    rows = np.array([[1.0, 2.0, 0.5, 0.0, 0.25], [3.0, 4.0, 0.0, -1.0, 0.3]])
    arr = conv.markers_from_obstacles(rows, ids=[7, 8], frame_id="field", stamp=stamp)
    _, _, back, ids = conv.obstacles_from_markers(arr)
    np.testing.assert_allclose(back, rows)
    arr = conv.markers_from_obstacles(rows, ids=[7, 8], frame_id="field", stamp=stamp, with_velocity=False)
    _, _, back, ids = conv.obstacles_from_markers(arr)
    np.testing.assert_allclose(back, rows[:, [0, 1, 4]])
    assert ids.tolist() == [7, 8]
    twist = conv.twist_from_body([0.5, -0.25, 1.0])
    assert (twist.linear.x, twist.linear.y, twist.angular.z) == (0.5, -0.25, 1.0)


def test_importing_the_adapters_imports_neither_rospy_nor_foxglove():
    import subprocess
    import sys

    code = (
        "import sys, kinoplan, kinoplan.ros, kinoplan.ros.node, kinoplan.ros.sim_node, kinoplan.recording;"
        "print(sorted(m for m in ('rospy', 'foxglove', 'mcap') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
