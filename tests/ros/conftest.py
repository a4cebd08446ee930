"""A real ROS 1 master for the ROS tests, on a free loopback port, stopped after.

Without ROS 1 installed the tests that need it skip with the reason (the apt line); with
``CI`` set they fail instead, because CI installs ROS (see the README's "with ROS").
"""

from __future__ import annotations

import os

import pytest
from rosproc import require_ros


@pytest.fixture(scope="session")
def ros_env(tmp_path_factory):
    """Environment of a running ``rosmaster --core`` on 127.0.0.1 (also set in this process)."""
    require_ros()
    from kinoplan.ros._rospy import RosUnavailableError
    from kinoplan.ros.master import local_master

    try:
        master = local_master(tmp_path_factory.mktemp("ros_home"))
        env = master.__enter__()
    except RosUnavailableError as exc:
        pytest.fail(str(exc))
    saved = {k: os.environ.get(k) for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOSTNAME", "ROS_HOME")}
    os.environ.update({k: env[k] for k in saved})
    try:
        yield env
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        master.__exit__(None, None, None)


@pytest.fixture(scope="session")
def rospy_node(ros_env):
    """This test process as one ROS node (rospy allows one per process)."""
    from kinoplan.ros._rospy import import_rospy

    rospy = import_rospy()
    rospy.init_node("kinoplan_tests", anonymous=True, disable_signals=True)
    yield rospy
    rospy.signal_shutdown("tests done")
