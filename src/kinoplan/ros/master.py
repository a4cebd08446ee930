"""A ROS 1 master of one's own, and kinoplan's nodes as processes beside it.

For tests and benchmarks that need a real master and must leave nothing behind; a robot
uses its own ``roscore``. rospy allows one node per process, so each node runs as
``python -m kinoplan ros`` / ``ros-sim`` (:class:`KinoplanProcess`).
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import xmlrpc.client
from collections.abc import Iterator

from ._rospy import RosUnavailableError

__all__ = ["KinoplanProcess", "local_master"]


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


class KinoplanProcess:
    """``python -m kinoplan ARGS`` in the environment ``env`` (e.g. :func:`local_master`'s),
    its output kept line by line in :attr:`lines`; :meth:`stop` sends SIGINT (as Ctrl-C),
    so a node shuts down cleanly and prints its summary, and kills it after ``timeout``."""

    def __init__(self, args: list[str], env: dict):
        self.args = args
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "kinoplan", *args],
            env=dict(env, PYTHONUNBUFFERED="1"),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def stop(self, timeout: float = 10.0) -> int:
        """End the process (SIGINT, then SIGKILL after ``timeout`` seconds); its exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._reader.join(timeout=2.0)
        return self.proc.returncode

    @property
    def output(self) -> str:
        """The last 40 lines."""
        return "\n".join(self.lines[-40:])
