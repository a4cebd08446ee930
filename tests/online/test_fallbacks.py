"""Planning failures in traffic: escape when already touching, retry with more effort,
and rank the fallback motions (keep, partial, brake, dodges) by how long they stay clear."""

import math

import numpy as np

import kinoplan as kp
from kinoplan.online import Action
from kinoplan.online.navigator import _escape_world
from kinoplan.online.planners import DirectPlanner
from kinoplan.online.protocol import PlanReply
from kinoplan.online.safety import choose, dodges, extend

DT = 1.0 / 60.0


def _world(*obstacles):
    return kp.World(obstacles=list(obstacles), field=kp.Field.msl(), robot_radius=0.25)


def test_escape_world_shrinks_touching_obstacles_and_drops_coincident_ones():
    start = np.array([0.0, 0.0, 0.0, 0.0])
    touching = kp.MovingCircle((0.4, 0.0), (1.0, 0.0), 0.25, radius_growth=0.3)
    on_top = kp.MovingCircle((0.1, 0.0), (0.0, 0.0), 0.25)
    far = kp.MovingCircle((3.0, 0.0), (0.0, 0.0), 0.25)
    escaped = _escape_world(_world(touching, on_top, far), start, 0.0)
    assert len(escaped.obstacles) == 2  # the coincident one is dropped
    shrunk = escaped.obstacles[0]
    assert shrunk.radius < 0.4 - 0.25 and shrunk.radius > 0.1 and shrunk.radius_growth == 0.0
    assert not escaped.in_collision(start, 0.0)
    assert escaped.obstacles[1] == far
    assert _escape_world(_world(far), start, 0.0) is None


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


def test_a_failed_cycle_is_retried_with_more_effort():
    planner = NeedsEffort()
    with kp.Navigator(planner=planner, config=kp.OnlineConfig(retry_effort=4.0)) as nav:
        nav.set_goal([5.0, 0.0, 0.0])
        nav.update(0.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert planner.efforts[:2] == [1.0, 4.0]
    record = nav.last_plan
    assert record.action is Action.NEW and record.trajectory is not None
    assert record.compute_ms >= 1.0  # both attempts are charged


def test_dodges_are_limited_swerves_in_every_direction():
    state = np.array([0.0, 0.0, 2.0, 0.0])
    out = dodges(state, 1.0, max_speed=3.0, max_accel=2.5, duration=1.5)
    assert len(out) == 8
    for traj in out:
        assert traj.t0 == 1.0 and abs(traj.t_end - 2.5) < 1e-12
        assert traj.max_control() <= 2.5 * (1 + 1e-12)
        assert traj.max_speed() <= 3.0 * (1 + 1e-12)
        np.testing.assert_allclose(traj.start, state)
    ends = np.array([t.end[2:] for t in out])
    headings = np.degrees(np.arctan2(ends[:, 1], ends[:, 0]))
    # The first two swerve to either side (left, right), as far as 1.5 s of 2.5 m/s² allows.
    assert headings[0] > 30.0 and headings[1] < -30.0


def test_ranking_prefers_clear_then_latest_contact_and_keeps_progress_on_ties():
    wall = kp.MovingCircle((1.5, 0.0), (0.0, 0.0), 0.3)  # a robot standing in the way
    world = _world(wall)
    ahead = kp.Trajectory.hold([0.0, 0.0, 2.0, 0.0], duration=3.0)
    slower = kp.Trajectory.hold([0.0, 0.0, 1.0, 0.0], duration=3.0)
    side = kp.Trajectory.hold([0.0, 0.0, 0.0, 2.0], duration=3.0)
    best, contact = choose([(Action.KEEP, ahead), (Action.BRAKE, slower)], world, world, 3.0)
    assert best == 1 and math.isfinite(contact)  # both hit within a second; the slower one later
    best, contact = choose([(Action.KEEP, ahead), (Action.DODGE, side), (Action.DODGE, side)], world, world, 3.0)
    assert best == 1 and math.isinf(contact)  # the first of the equally clear ones


def test_extend_continues_at_constant_velocity():
    traj = kp.Trajectory.hold([0.0, 0.0, 1.0, 0.0], duration=1.0)
    longer = extend(traj, 3.0)
    assert longer.t_end == 3.0
    np.testing.assert_allclose(longer.end, [3.0, 0.0, 1.0, 0.0])
    assert extend(traj, 0.5) is traj


class NeverSolves:
    name = "never"

    def __call__(self, request):
        return PlanReply(solved=False, status="NO_SOLUTION", trajectory=None, compute_ms=0.0)


def test_fallback_brakes_before_a_standing_robot_and_keeps_when_clear():
    cfg = kp.OnlineConfig(evasion=False, event_replan=False)
    drive = kp.DoubleIntegrator(0.5).steer([-5.0, 0.0, 2.0, 0.0], [5.0, 0.0, 0.0, 0.0])
    for obstacles, expected in ((np.array([[0.0, 0.0, 0.0, 0.0, 0.25]]), Action.BRAKE), (None, Action.KEEP)):
        with kp.Navigator(planner=NeverSolves(), config=cfg) as nav:
            nav.set_goal([5.0, 0.0, 0.0])
            nav._reference = kp.PoseReference(drive, heading=0.0)  # driving it already
            nav.update(0.0, [-5.0, 0.0, 0.0], [2.0, 0.0, 0.0], obstacles)
        assert nav.last_plan.action is expected
        if expected is Action.BRAKE:
            brake = nav.last_plan.trajectory
            assert np.hypot(*brake.end[2:]) == 0.0 and brake.end[0] < -0.5  # stops short of it
