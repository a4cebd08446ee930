"""The wall-clock planner worker process: replies like the in-process planner, and a dead
worker becomes a status, not a crash."""

import os

import numpy as np

import kinoplan as kp
from kinoplan.online.planners import DirectPlanner, PlanRequest
from kinoplan.online.worker import ProcessPlanner


class Dies:
    """A planner whose process exits in the middle of a request (a segfault, an OOM kill)."""

    name = "dies"

    def __call__(self, request):
        os._exit(3)


def _request():
    return PlanRequest(
        world=kp.World(), start=np.array([-1.0, 0.0, 0.0, 0.0]), start_time=0.1, goal=np.array([1.0, 0.0, 0.0, 0.0])
    )


def test_worker_answers_like_the_planner_in_process():
    with ProcessPlanner(DirectPlanner()) as remote:
        reply = remote(_request())
    local = DirectPlanner()(_request())
    assert reply.solved and reply.status == "SOLVED"
    np.testing.assert_allclose(reply.trajectory.knots, local.trajectory.knots)
    np.testing.assert_allclose(reply.trajectory.coeffs, local.trajectory.coeffs)


def test_a_dead_worker_is_a_status():
    remote = ProcessPlanner(Dies())
    try:
        reply = remote(_request())
        assert not reply.solved and reply.status == "WORKER_DIED"
        assert not remote(_request()).solved  # and it stays a status on later calls
    finally:
        remote.close()
