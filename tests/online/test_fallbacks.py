"""Planning failures in traffic: escape when already touching, retry with more effort,
and rank the fallback motions by how long they stay clear."""

import numpy as np

import kinoplan as kp
from kinoplan.online.config import OnlineConfig
from kinoplan.online.loop import _Cycle
from kinoplan.online.planners import DirectPlanner, PlanReply
from kinoplan.sim import ObstacleSpec, SimConfig, Simulator
from kinoplan.tracking.reference import PoseReference


def _world(*obstacles):
    return kp.World(obstacles=list(obstacles), field=kp.Field.msl(), robot_radius=0.25)


def test_escape_world_shrinks_touching_obstacles_and_drops_coincident_ones():
    start = np.array([0.0, 0.0, 0.0, 0.0])
    touching = kp.MovingCircle((0.4, 0.0), (1.0, 0.0), 0.25, radius_growth=0.3)
    on_top = kp.MovingCircle((0.1, 0.0), (0.0, 0.0), 0.25)
    far = kp.MovingCircle((3.0, 0.0), (0.0, 0.0), 0.25)
    escaped = _Cycle.escape_world(_world(touching, on_top, far), start, 0.0)
    assert len(escaped.obstacles) == 2  # the coincident one is dropped
    shrunk = escaped.obstacles[0]
    assert shrunk.radius < 0.4 - 0.25 and shrunk.radius > 0.1 and shrunk.radius_growth == 0.0
    assert not escaped.in_collision(start, 0.0)
    assert escaped.obstacles[1] == far
    assert _Cycle.escape_world(_world(far), start, 0.0) is None


class NeedsEffort:
    """Fails at the normal effort, succeeds when asked to work harder."""

    name = "needs-effort"

    def __init__(self):
        self.inner = DirectPlanner()
        self.efforts = []

    def __call__(self, request):
        self.efforts.append(request.effort)
        if request.effort < 2.0:
            return PlanReply(solved=False, status="NO_SOLUTION", trajectory=None, compute_ms=1.0)
        return self.inner(request)


def _sim(obstacles=()):
    config = SimConfig(n_obstacles=len(obstacles))
    return Simulator(config, (-5.0, 0.0, 0.0), (5.0, 0.0), 0, obstacles=list(obstacles))


def test_a_failed_cycle_is_retried_with_more_effort():
    planner = NeedsEffort()
    cycle = _Cycle(planner, OnlineConfig(retry_effort=4.0), np.array([5.0, 0.0, 0.0]), keep_obstacles=False)
    sim = _sim()
    record = cycle.run(sim.snapshot(), PoseReference.hold(sim.robot_pose, 0.0), 0.1, budget=None)
    assert planner.efforts == [1.0, 4.0]
    assert record.action == "new" and record.trajectory is not None
    assert record.compute_ms >= 1.0  # both attempts are charged


class NeverSolves:
    name = "never"

    def __call__(self, request):
        return PlanReply(solved=False, status="NO_SOLUTION", trajectory=None, compute_ms=0.0)


def test_fallback_brakes_when_keeping_the_reference_would_hit_and_keeps_when_clear():
    sim = _sim([ObstacleSpec(position=(0.0, 0.0))])  # a standing robot in the way
    drive = kp.DoubleIntegrator(0.5).steer([-5.0, 0.0, 2.0, 0.0], [5.0, 0.0, 0.0, 0.0])
    reference = PoseReference(drive, heading=0.0)
    cycle = _Cycle(NeverSolves(), OnlineConfig(horizon_check=4.0), np.array([5.0, 0.0, 0.0]), keep_obstacles=False)
    record = cycle.run(sim.snapshot(), reference, 0.1, budget=None)
    assert record.action == "brake"
    brake = record.trajectory
    assert np.hypot(*brake.end[2:]) == 0.0 and brake.end[0] < -0.5  # stops short of the obstacle
    # With the way clear, the current reference is kept.
    clear = _sim()
    record = cycle.run(clear.snapshot(), reference, 0.1, budget=None)
    assert record.action == "keep" and record.trajectory is None
