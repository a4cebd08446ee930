"""Run ``kinoplan ros`` / ``kinoplan ros-sim`` as separate processes (rospy allows one
node per process) and listen to their topics from the test's own node."""

from __future__ import annotations

import functools
import os
import threading
import time

import numpy as np
import pytest

from kinoplan.ros import ros_available
from kinoplan.ros.master import KinoplanProcess


@functools.cache
def _ros() -> tuple[bool, str]:
    # Asked only when a ROS test runs: finding rospy appends Debian's dist-packages to
    # sys.path, which the rest of the suite need not see.
    return ros_available()


def require_ros() -> None:
    """Skip (fail under CI) when ROS 1 is missing."""
    ok, why = _ros()
    if ok:
        return
    if os.environ.get("CI"):
        pytest.fail(f"CI is set, so ROS 1 must be installed for this test: {why}")
    pytest.skip(f"ROS 1 not installed: {why}")


#: The nodes as processes (kept under the tests' old name).
Proc = KinoplanProcess


def steady_rate(times) -> float:
    """A stream's rate [Hz] from its message times, robust to a stall of the listener.

    Each message is paired with the one half the stream later; the rate is that lag (in
    messages) over the median of the pairs' time apart. A stall of the listening process
    (a late tail, a burst after it, or messages lost meanwhile) touches a minority of the
    pairs and leaves the median in place, where a least-squares slope of time against
    count tilts with a late tail; a publisher that runs slow throughout lengthens every
    pair, and so the median. Ticks a publisher skips now and then are for a mean to see.
    """
    times = np.asarray(times, dtype=float)
    if times.size < 4:
        raise AssertionError(f"too few messages for a rate: {times.size}")
    lag = times.size // 2
    return float(lag / np.median(times[lag:] - times[:-lag]))


class Rates:
    """The rates [Hz] a command stream is judged by: ``received``, the listener's receipts
    (:func:`steady_rate`); ``scheduled``, the node's ticks on its own clock (the same);
    ``mean``, those ticks over their span."""

    def __init__(self, received_times, tick_times):
        ticks = np.asarray(tick_times, dtype=float)
        self.received = steady_rate(received_times)
        self.scheduled = steady_rate(ticks)
        self.mean = (ticks.size - 1) / (ticks[-1] - ticks[0])
        self.ticks = ticks.size

    def __str__(self) -> str:
        return (
            f"cmd_vel received at {self.received:.2f} Hz; node ticks {self.scheduled:.2f} Hz (robust), "
            f"{self.mean:.2f} Hz (mean over {self.ticks})"
        )

    def check(self, hz: float) -> None:
        """Assert the node keeps ``hz`` and a listener receives it."""
        assert self.scheduled == pytest.approx(hz, rel=0.01), self
        # Ticks go missing only when the node stalls past its 0.25 s resynchronisation.
        assert self.mean == pytest.approx(hz, rel=0.03), self
        # What a base would receive: the listener's scheduling jitter widens the tolerance.
        assert self.received == pytest.approx(hz, rel=0.02), self


class Listener:
    """Keeps every message of one topic with its receipt time (``time.perf_counter``)."""

    def __init__(self, rospy, topic: str, msg_type):
        self.lock = threading.Lock()
        self.items: list[tuple[float, object]] = []
        self.ros_times: list[float] = []  # receipt on the ROS clock, beside each item
        self._rospy = rospy
        self.sub = rospy.Subscriber(topic, msg_type, self._on, tcp_nodelay=True)

    def _on(self, msg) -> None:
        with self.lock:
            self.items.append((time.perf_counter(), msg))
            self.ros_times.append(self._rospy.get_time())

    def latest(self):
        with self.lock:
            return self.items[-1][1] if self.items else None

    def snapshot(self) -> list[tuple[float, object]]:
        with self.lock:
            return list(self.items)

    def wait(self, predicate=lambda msg: True, timeout: float = 10.0, proc: Proc | None = None, new_only=False):
        """The first message (of those after this call, with ``new_only``) that satisfies ``predicate``."""
        deadline = time.monotonic() + timeout
        with self.lock:
            seen = len(self.items) if new_only else 0
        while time.monotonic() < deadline:
            with self.lock:
                new = self.items[seen:]
                seen = len(self.items)
            for _, msg in new:
                if predicate(msg):
                    return msg
            if proc is not None and proc.proc.poll() is not None:
                raise AssertionError(f"{proc.args} exited with {proc.proc.returncode}:\n{proc.output}")
            time.sleep(0.01)
        extra = f"\n{proc.output}" if proc is not None else ""
        raise AssertionError(f"{self.sub.name}: no matching message in {timeout} s (last: {self.latest()}){extra}")

    def close(self) -> None:
        self.sub.unregister()
