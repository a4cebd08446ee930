"""A ROS 1 master of one's own: ``rosmaster --core`` on a free loopback port.

For tests and benchmarks that need a real master and must leave nothing behind; a robot
uses its own ``roscore``.
"""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import time
import xmlrpc.client
from collections.abc import Iterator

from ._rospy import RosUnavailableError

__all__ = ["local_master"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def local_master(ros_home: str | os.PathLike, *, timeout: float = 15.0) -> Iterator[dict]:
    """Start ``rosmaster --core`` on 127.0.0.1 and yield the environment that points at it
    (``ROS_MASTER_URI``, ``ROS_IP``, ``ROS_HOSTNAME``, ``ROS_HOME``); stopped on exit.

    Raises
    ------
    RosUnavailableError
        ``rosmaster`` is not installed, or did not answer within ``timeout`` seconds.
    """
    port = _free_port()
    uri = f"http://127.0.0.1:{port}"
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_IP="127.0.0.1", ROS_HOSTNAME="127.0.0.1", ROS_HOME=str(ros_home))
    env.pop("ROS_NAMESPACE", None)
    try:
        master = subprocess.Popen(
            ["rosmaster", "--core", "-p", str(port)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
        )
    except FileNotFoundError:
        raise RosUnavailableError("rosmaster is not installed (apt-get install ros-core python3-rosmaster)") from None
    try:
        proxy = xmlrpc.client.ServerProxy(uri)
        deadline = time.monotonic() + timeout
        while True:
            try:
                proxy.getPid("/kinoplan")
                break
            except OSError:
                if master.poll() is not None or time.monotonic() > deadline:
                    master.kill()
                    err = master.stderr.read().decode()[-500:] if master.stderr is not None else ""
                    raise RosUnavailableError(f"rosmaster did not start on {uri}: {err}") from None
                time.sleep(0.05)
        yield env
    finally:
        master.terminate()
        try:
            master.wait(timeout=5)
        except subprocess.TimeoutExpired:
            master.kill()
