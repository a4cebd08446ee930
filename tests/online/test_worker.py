"""The wall-clock planner worker: replies like the in-process planner; death, a hang and a
failed start-up are statuses and restarts, never a stranded robot or a process that hangs."""

import os
import signal
import time

import numpy as np

import kinoplan as kp
from kinoplan.online.planners import DirectPlanner
from kinoplan.online.protocol import PlanRequest
from kinoplan.online.worker import PlannerWorker, ProcessPlanner, ThreadWorker


class Dies:
    """A planner whose process exits in the middle of a request (a segfault, an OOM kill)."""

    name = "dies"

    def __call__(self, request):
        os._exit(3)


class DiesAtStart:
    name = "dies-at-start"

    def warmup(self):
        os._exit(4)

    def __call__(self, request):  # pragma: no cover - never reached
        raise AssertionError


class Sleeps:
    name = "sleeps"

    def __init__(self, seconds):
        self.seconds = seconds
        self.inner = DirectPlanner()

    def __call__(self, request):
        time.sleep(self.seconds)
        return self.inner(request)


def _request():
    return PlanRequest(
        world=kp.World(), start=np.array([-1.0, 0.0, 0.0, 0.0]), start_time=0.1, goal=np.array([1.0, 0.0, 0.0, 0.0])
    )


def _wait(predicate, timeout=60.0):
    end = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < end, "timed out waiting"
        time.sleep(0.01)


def _next_reply(worker, timeout=60.0):
    """The worker's next reply, waiting for it."""
    replies = []
    _wait(lambda: (r := worker.poll()) is not None and replies.append(r) is None, timeout)
    return replies[0]


def test_worker_answers_like_the_planner_in_process():
    with ProcessPlanner(DirectPlanner()) as remote:
        reply = remote(_request())
    local = DirectPlanner()(_request())
    assert reply.solved and reply.status == "SOLVED"
    np.testing.assert_allclose(reply.trajectory.knots, local.trajectory.knots)
    np.testing.assert_allclose(reply.trajectory.coeffs, local.trajectory.coeffs)


def test_a_dead_worker_is_a_status_and_is_restarted():
    worker = PlannerWorker(Dies(), deadline=5.0)
    try:
        _wait(lambda: worker.ready)
        assert worker.submit(_request())
        reply = _next_reply(worker)
        assert reply.status == "WORKER_DIED" and not reply.solved
        assert worker.restarts == 1
        _wait(lambda: worker.ready)  # a fresh child
    finally:
        worker.close()


def test_a_hung_worker_is_killed_after_the_deadline_and_replaced():
    worker = PlannerWorker(DirectPlanner(), deadline=0.3)
    try:
        _wait(lambda: worker.ready)
        pid = worker.pid
        os.kill(pid, signal.SIGSTOP)  # hangs without dying
        assert worker.submit(_request())
        reply = _next_reply(worker)
        assert reply.status == "WORKER_HUNG"
        _wait(lambda: worker.ready)
        assert worker.pid != pid
        assert worker.submit(_request())
        reply = _next_reply(worker)
        assert reply.solved
    finally:
        worker.close()
    # The stopped child was killed (SIGKILL ends even a stopped process).
    _wait(lambda: not _alive(pid), timeout=10.0)


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:  # a zombie is dead
        return f.read().split()[2] != "Z"


def test_a_worker_that_dies_at_start_up_is_retried_with_back_off_and_never_blocks():
    worker = PlannerWorker(DiesAtStart(), deadline=1.0)
    try:
        tick = time.monotonic()
        assert not worker.submit(_request())  # refused at once, not waited for
        _wait(lambda: worker.ready or worker.restarts >= 2)
        assert worker.restarts >= 2 and not worker.ready
        assert time.monotonic() - tick < 60.0
    finally:
        worker.close()


def test_close_kills_a_stopped_worker():
    worker = PlannerWorker(DirectPlanner())
    _wait(lambda: worker.ready)
    pid = worker.pid
    os.kill(pid, signal.SIGSTOP)
    worker.close()
    _wait(lambda: not _alive(pid), timeout=10.0)


def test_thread_worker_does_not_block_submit_and_replaces_a_hung_thread():
    worker = ThreadWorker(Sleeps(0.5), deadline=0.1)
    assert worker.submit(_request())
    assert worker.poll() is None  # it returned while the planner still sleeps
    reply = _next_reply(worker)
    assert reply.status == "WORKER_HUNG" and worker.restarts == 1
    worker.close()


def test_the_worker_runs_under_sched_batch_so_a_request_never_preempts_the_sender():
    if not hasattr(os, "SCHED_BATCH"):  # pragma: no cover - Linux has it
        import pytest

        pytest.skip("SCHED_BATCH is Linux's")
    for batch, policy in ((True, os.SCHED_BATCH), (False, os.SCHED_OTHER)):
        with PlannerWorker(DirectPlanner(), batch=batch) as worker:
            _wait(lambda: worker.ready)
            assert os.sched_getscheduler(worker.pid) == policy
            assert worker.submit(_request())
            _wait(lambda: worker.poll() is not None or not worker.busy)


def test_a_child_that_dies_while_idle_is_refused_not_a_crash():
    # Found by the type checker: the restart kept the old child's "ready", so the next
    # submit wrote to the closed pipe (AttributeError out of Navigator.update).
    worker = PlannerWorker(DirectPlanner(), deadline=5.0)
    try:
        _wait(lambda: worker.ready)
        pid = worker.pid
        os.kill(pid, signal.SIGKILL)
        # Noticed once the child can be reaped: /proc shows a zombie leader while its other
        # threads are still exiting, and until then the child still counts as alive.
        _wait(lambda: not worker.ready, timeout=10.0)
        assert not worker.submit(_request())  # noticed: refused until a fresh child is ready
        assert worker.events == ["died"] and worker.restarts == 1
        assert worker.poll() is None  # nothing was in flight, so nothing is owed
        _wait(lambda: worker.ready)
        assert worker.pid != pid and worker.submit(_request())
        reply = _next_reply(worker)
        assert reply.solved
    finally:
        worker.close()


def test_a_hang_noticed_by_ready_is_still_reported_by_poll_once():
    # Found by the type checker: a hang noticed by ``ready`` (Navigator.worker_ready) left
    # poll reading the closed pipe, and the lost request was never answered.
    worker = PlannerWorker(DirectPlanner(), deadline=0.3)
    try:
        _wait(lambda: worker.ready)
        pid = worker.pid
        os.kill(pid, signal.SIGSTOP)
        assert worker.submit(_request())
        _wait(lambda: not worker.ready and worker.restarts == 1)  # `ready` watches the child: the hang
        assert worker.events == ["hung"]
        reply = worker.poll()
        assert reply is not None and reply.status == "WORKER_HUNG" and not reply.solved
        assert reply.compute_ms >= 300.0
        assert worker.poll() is None  # once
    finally:
        worker.close()
    _wait(lambda: not _alive(pid), timeout=10.0)
