"""A real ROS 1 master for the ROS tests, on a free loopback port, stopped after.

Without ROS 1 installed the tests that need it skip with the reason (the apt line); with
``CI`` set they fail instead, because CI installs ROS (see the README's "with ROS").
"""

from __future__ import annotations

import os
import socket
import subprocess
import time
import xmlrpc.client

import pytest
from rosproc import require_ros


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def ros_env(tmp_path_factory):
    """Environment of a running ``rosmaster --core`` on 127.0.0.1 (also set in this process)."""
    require_ros()
    port = _free_port()
    uri = f"http://127.0.0.1:{port}"
    env = dict(
        os.environ,
        ROS_MASTER_URI=uri,
        ROS_IP="127.0.0.1",
        ROS_HOSTNAME="127.0.0.1",
        ROS_HOME=str(tmp_path_factory.mktemp("ros_home")),
    )
    env.pop("ROS_NAMESPACE", None)
    master = subprocess.Popen(
        ["rosmaster", "--core", "-p", str(port)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    proxy = xmlrpc.client.ServerProxy(uri)
    deadline = time.monotonic() + 15.0
    while True:
        try:
            proxy.getPid("/kinoplan_tests")
            break
        except OSError:
            if master.poll() is not None or time.monotonic() > deadline:
                master.kill()
                pytest.fail(f"rosmaster did not start on {uri}: {master.stderr.read().decode()[-500:]}")
            time.sleep(0.05)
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
        master.terminate()
        try:
            master.wait(timeout=5)
        except subprocess.TimeoutExpired:
            master.kill()


@pytest.fixture(scope="session")
def rospy_node(ros_env):
    """This test process as one ROS node (rospy allows one per process)."""
    from kinoplan.ros._rospy import import_rospy

    rospy = import_rospy()
    rospy.init_node("kinoplan_tests", anonymous=True, disable_signals=True)
    yield rospy
    rospy.signal_shutdown("tests done")
