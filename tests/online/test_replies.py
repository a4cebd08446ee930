"""What back ends and the runtime's retry chain answer: enum statuses, retries named,
exceptions kept as statuses, a knowingly colliding candidate called APPROXIMATE."""

import numpy as np

import kinoplan as kp
from kinoplan.online.navigator import Retrying
from kinoplan.online.protocol import PlanReply, PlanRequest
from kinoplan.online.sampling import SamplingPlanner
from kinoplan.status import ReplyStatus, Retry
from kinoplan.trajectory import Trajectory

START = np.array([0.0, 0.0, 0.0, 0.0])
GOAL = np.array([4.0, 0.0, 0.0, 0.0])


def _world(*obstacles):
    return kp.World(obstacles=list(obstacles), field=kp.Field.msl(), robot_radius=0.25)


class Scripted:
    """Answers by a rule on the request; records every request."""

    name = "scripted"

    def __init__(self, rule):
        self.rule, self.requests = rule, []

    def __call__(self, request):
        self.requests.append(request)
        status = self.rule(request)
        if isinstance(status, Exception):
            raise status
        solved = ReplyStatus(status).solved
        traj = Trajectory.hold(request.goal, t0=request.start_time, duration=1.0) if solved else None
        return PlanReply(solved=solved, status=status, trajectory=traj, compute_ms=1.0)


def _request(world, bare):
    return PlanRequest(world=world, start=START, start_time=0.0, goal=GOAL, bare_world=bare)


def test_a_plan_found_against_the_bare_prediction_says_bare():
    bare = _world(kp.MovingCircle((2.0, 0.0), (0.0, 0.0), 0.25))
    planning = _world(kp.MovingCircle((2.0, 0.0), (0.0, 0.0), 0.5))
    planner = Scripted(lambda r: "NO_SOLUTION" if r.world is planning else "SOLVED")
    reply = Retrying(planner, kp.OnlineConfig())(_request(planning, bare))
    assert reply.solved and reply.status is ReplyStatus.SOLVED and reply.retry is Retry.BARE
    assert reply.label == "BARE:SOLVED"
    assert len(planner.requests) == 3  # normal, more effort, bare with half the margin
    assert reply.compute_ms == 3.0  # every attempt is charged


def test_a_plan_out_of_contact_says_escape():
    touching = kp.MovingCircle((0.4, 0.0), (0.0, 0.0), 0.25)
    bare = _world(touching)
    planner = Scripted(lambda r: "INVALID_START" if r.world is bare or r.world is planning else "SOLVED")
    planning = _world(kp.MovingCircle((0.4, 0.0), (0.0, 0.0), 0.35))
    reply = Retrying(planner, kp.OnlineConfig())(_request(planning, bare))
    assert reply.status is ReplyStatus.SOLVED and reply.retry is Retry.ESCAPE and reply.label == "ESCAPE:SOLVED"
    # No escape either: the start's status stays, without a retry.
    stuck = Scripted(lambda r: "INVALID_START")
    reply = Retrying(stuck, kp.OnlineConfig())(_request(planning, bare))
    assert not reply.solved and reply.status is ReplyStatus.INVALID_START and reply.retry is None


def test_a_raising_back_end_is_a_status_with_the_type():
    world = _world()
    reply = Retrying(Scripted(lambda r: ZeroDivisionError("x")), kp.OnlineConfig())(_request(world, world))
    assert not reply.solved and reply.status is ReplyStatus.EXCEPTION and reply.error == "ZeroDivisionError"
    assert reply.label == "EXCEPTION:ZeroDivisionError"


def test_sampling_calls_a_late_collision_approximate():
    # A wall of robots across the whole field coming towards the robot: every candidate
    # collides, the latest one late enough to drive now and replan before then.
    wall = [kp.MovingCircle((x, y), (-1.0, 0.0), 0.3) for x in (5.0,) for y in np.arange(-7.0, 7.01, 0.5)]
    world = _world(*wall)
    planner = SamplingPlanner(rng=0, horizon=0.5)
    reply = planner(PlanRequest(world=world, start=START, start_time=0.0, goal=np.array([9.0, 0.0, 0.0, 0.0])))
    assert reply.solved and reply.status is ReplyStatus.APPROXIMATE
    assert 0.5 <= world.first_contact(reply.trajectory) < np.inf  # it does collide, as it says
    free = planner(PlanRequest(world=_world(), start=START, start_time=0.0, goal=GOAL))
    assert free.status is ReplyStatus.SOLVED and np.isinf(_world().first_contact(free.trajectory))
