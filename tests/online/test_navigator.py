"""kp.Navigator: the robot-facing runtime's contract, inputs, estimates and safety."""

import math

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.online.navigator import cruise_seeds
from kinoplan.online.protocol import PlanReply

DT = 1.0 / 60.0


def _nav(**kw):
    kw.setdefault("rng", 0)
    return kp.Navigator(**kw)


class Unicycle:
    """The simplest base a test can write: integrates the world-frame command exactly."""

    def __init__(self, pose):
        self.pose = np.array(pose, dtype=float)
        self.vel = np.zeros(3)

    def step(self, cmd, dt=DT):
        self.vel = np.asarray(cmd.world, dtype=float)
        self.pose = self.pose + self.vel * dt


def test_idle_without_a_goal_and_planning_then_driving_with_one():
    with _nav() as nav:
        cmd = nav.update(0.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        assert cmd.status is kp.NavStatus.IDLE
        np.testing.assert_array_equal(cmd.body, np.zeros(3))
        nav.set_goal([3.0, 1.0, 0.5])
        base = Unicycle([0.0, 0.0, 0.0])
        statuses = []
        for k in range(1, 40):
            cmd = nav.update(k * DT, base.pose, base.vel)
            statuses.append(cmd.status)
            base.step(cmd)
        assert statuses[0] is kp.NavStatus.PLANNING  # the first plan takes effect after plan_latency
        assert statuses[-1] is kp.NavStatus.DRIVING
        assert nav.trajectory is not None and nav.trajectory.duration > 0.0
        assert nav.last_plan.status == "SOLVED"


def test_body_and_world_commands_are_the_same_velocity_in_two_frames():
    with _nav() as nav:
        nav.set_goal([4.0, 2.0, 0.0])
        theta = 0.7
        for k in range(20):
            cmd = nav.update(k * DT, [0.0, 0.0, theta], [0.0, 0.0, 0.0])
        c, s = math.cos(theta), math.sin(theta)
        u, v, r = cmd.body
        np.testing.assert_allclose(cmd.world, [c * u - s * v, s * u + c * v, r])
        assert np.hypot(*cmd.world[:2]) > 0.05  # it is moving towards the goal


def _drive(nav, goal, obstacles_fn, pose=(-4.0, 0.0, 0.0), seconds=6.0):
    base = Unicycle(pose)
    nav.set_goal(goal)
    cmds = []
    for k in range(round(seconds / DT)):
        t = k * DT
        cmd = nav.update(t, base.pose, base.vel, obstacles_fn(t))
        cmds.append(cmd)
        base.step(cmd)
    return base, cmds


def test_sim_clock_is_deterministic_given_rng():
    obs = lambda t: np.array([[0.0, 3.0 - 1.0 * t, 0.0, -1.0, 0.3]])  # noqa: E731
    runs = []
    for _ in range(2):
        with _nav(rng=7) as nav:
            _, cmds = _drive(nav, [4.0, 0.0, 0.0], obs, seconds=2.0)
        runs.append(np.array([c.body for c in cmds]))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_obstacles_as_moving_circles_equal_the_array_form():
    rows = lambda t: np.array([[0.5, 2.0 - 0.8 * t, 0.0, -0.8, 0.25], [2.0, -1.0, 0.3, 0.0, 0.3]])  # noqa: E731
    circles = lambda t: [kp.MovingCircle(r[:2], r[2:4], r[4]) for r in rows(t)]  # noqa: E731
    out = []
    for fn in (rows, circles):
        with _nav(rng=3) as nav:
            _, cmds = _drive(nav, [4.0, 0.0, 0.0], fn, seconds=1.0)
        out.append(np.array([c.body for c in cmds]))
    np.testing.assert_array_equal(out[0], out[1])


def test_velocities_are_estimated_per_id_when_perception_gives_none():
    with _nav() as nav:
        nav.set_goal([5.0, 0.0, 0.0])
        truth = np.array([[1.2, -0.5], [0.0, 0.0], [-0.7, 0.9]])
        p0 = np.array([[-3.0, 3.0], [2.0, -3.0], [4.0, -4.0]])
        rng = np.random.default_rng(0)
        for k in range(60):
            t = k * DT
            pos = p0 + truth * t + rng.normal(0.0, 0.005, p0.shape)
            order = rng.permutation(3)  # perception lists them in any order
            rows = np.column_stack([pos[order], np.full(3, 0.25)])
            nav.update(t, [-6.0, 0.0, 0.0], [0.0, 0.0, 0.0], rows, obstacle_ids=[10 + i for i in order])
        est = nav.obstacles
        by_id = {10 + i: k for k, i in enumerate(order)}
        for i in range(3):
            np.testing.assert_allclose(est[by_id[10 + i], 2:4], truth[i], atol=0.15)
            np.testing.assert_allclose(est[by_id[10 + i], :2], p0[i] + truth[i] * t, atol=0.02)


def test_the_velocity_estimate_follows_a_turn():
    tracker = kp.online.ObstacleTracker()
    p = np.zeros(2)
    for k in range(90):
        t = k * DT
        v = np.array([1.5, 0.0]) if t < 1.0 else np.array([0.0, 1.5])
        p = p + v * DT if k else p
        rows = tracker.update(t, [4], p[None], np.array([0.3]))
    np.testing.assert_allclose(rows[0, 2:4], [0.0, 1.5], atol=0.1)  # 0.5 s after a 90° turn
    assert rows[0, 4] == 0.3


def test_a_robot_heading_at_us_is_flagged_as_a_pursuer_and_a_crosser_is_not():
    with _nav() as nav:
        nav.set_goal([6.0, 0.0, 0.0])
        for k in range(90):
            t = k * DT
            chaser = [4.0 - 1.2 * t, 3.0 - 0.9 * t, -1.2, -0.9, 0.25]  # straight at the origin
            crosser = [-2.0, -4.0 + 1.5 * t, 0.0, 1.5, 0.25]
            nav.update(t, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], np.array([chaser, crosser]))
        assert nav.pursuers.tolist() == [True, False]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"pose": [0.0, 0.0]}, "pose: expected shape \\(3,\\)"),
        ({"pose": [np.nan, 0.0, 0.0]}, "pose"),
        ({"velocity": [0.0, 0.0, np.inf]}, "velocity"),
        ({"obstacles": np.zeros((2, 4))}, "obstacles: expected shape \\(K, 5\\)"),
        ({"obstacles": np.zeros((2, 3))}, "obstacle_ids: expected ids"),
        ({"obstacles": np.zeros((2, 3)), "obstacle_ids": [1, 1]}, "obstacle_ids: expected distinct ids"),
        ({"obstacles": np.zeros((2, 3)), "obstacle_ids": [1]}, "obstacle_ids: expected 2 ids"),
        ({"obstacles": np.array([[0.0, 0.0, 0.0, 0.0, -0.1]])}, "obstacles: expected radii >= 0"),
        ({"t": "now"}, "t: expected"),
    ],
)
def test_bad_input_names_the_argument(kwargs, match):
    args = {"t": 0.0, "pose": [0.0, 0.0, 0.0], "velocity": [0.0, 0.0, 0.0], "obstacles": None}
    args.update(kwargs)
    with _nav() as nav, pytest.raises(kp.InvalidInputError, match=match):
        nav.update(args.pop("t"), **args)


def test_time_must_increase_and_goals_lie_in_the_field():
    with _nav() as nav:
        nav.update(1.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        with pytest.raises(kp.InvalidInputError, match="t: expected a time after the previous tick"):
            nav.update(1.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        with pytest.raises(kp.InvalidInputError, match="goal: expected a position inside the field"):
            nav.set_goal([30.0, 0.0, 0.0])
        with pytest.raises(kp.InvalidInputError, match="goal: expected shape \\(3,\\)"):
            nav.set_goal([1.0, 0.0])
    with pytest.raises(kp.InvalidInputError, match="limits: expected a kinoplan.RobotLimits"):
        kp.Navigator(limits=3.0)
    with pytest.raises(kp.InvalidInputError, match="clock: expected 'sim' or 'wall'"):
        kp.Navigator(clock="gps")
    with pytest.raises(kp.InvalidInputError, match="max_speed"):
        kp.RobotLimits(max_speed=0.0)


def test_plans_respect_the_robot_limits_by_construction():
    limits = kp.RobotLimits(max_speed=1.5, max_accel=1.0, max_rate=1.0, max_angular_accel=2.0)
    obs = lambda t: np.array([[0.0, 2.5 - 0.6 * t, 0.0, -0.6, 0.3]])  # noqa: E731
    with _nav(limits=limits) as nav:
        seen = []
        nav.on_plan = seen.append
        _drive(nav, [4.0, 0.0, math.pi / 2], obs, seconds=4.0)
    new = [p.trajectory for p in seen if p.action is kp.online.Action.NEW]
    assert len(new) >= 10
    for traj in new:
        assert traj.max_speed() <= 1.5 * (1 + 1e-9)
        assert traj.max_control() <= 1.0 * (1 + 1e-9)
    ref = nav.reference
    ts = np.linspace(ref.heading_t0, ref.t_end, 200)
    assert np.abs(ref.velocity(ts)[:, 2]).max() <= 1.0 + 1e-9


def test_cruise_seeds_are_the_corners_of_the_trapezoid():
    seeds = cruise_seeds(np.array([0.0, 0.0, 0.0, 0.0]), np.array([10.0, 0.0, 0.0, 0.0]), 2.0, 1.0)
    np.testing.assert_allclose(seeds, [[2.0, 0.0, 2.0, 0.0], [8.0, 0.0, 2.0, 0.0]])
    tri = cruise_seeds(np.array([0.0, 0.0, 0.0, 0.0]), np.array([2.0, 0.0, 0.0, 0.0]), 2.0, 1.0)
    np.testing.assert_allclose(tri, [[1.0, 0.0, 1.0, 0.0]])  # peak speed sqrt(a d) = 1 at mid-way


class NeverSolves:
    name = "never"

    def __call__(self, request):
        return PlanReply(solved=False, status="NO_SOLUTION", trajectory=None, compute_ms=0.0)


class ReturnsNone:
    name = "none"

    def __call__(self, request):
        return None


def test_a_planner_returning_none_is_a_status():
    with _nav(planner=ReturnsNone()) as nav:
        nav.set_goal([3.0, 0.0, 0.0])
        for k in range(10):
            cmd = nav.update(k * DT, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert nav.last_plan.status == "BAD_REPLY"
    assert np.allclose(cmd.body, 0.0)


def test_without_plans_it_dodges_a_crossing_robot_instead_of_braking_into_its_path():
    # Standing still is a collision: a robot comes straight through the start position.
    obs = lambda t: np.array([[0.0, 3.0 - 1.5 * t, 0.0, -1.5, 0.25]])  # noqa: E731
    with _nav(planner=NeverSolves()) as nav:
        base, cmds = _drive(nav, [4.0, 0.0, 0.0], obs, pose=(0.0, 0.0, 0.0), seconds=3.0)
    ts = np.arange(len(cmds)) * DT
    statuses = {c.status for c in cmds}
    assert kp.NavStatus.EVADING in statuses
    # The dodge kept the robot clear: replay the log against the obstacle.
    track = Unicycle((0.0, 0.0, 0.0))
    gaps = []
    for t, c in zip(ts, cmds):
        gaps.append(np.hypot(*(track.pose[:2] - obs(t)[0, :2])) - 0.5)
        track.step(c)
    assert min(gaps) > 0.0


def test_a_stopped_robot_runs_from_a_chaser():
    def obs(t, state={"p": np.array([3.0, 0.0])}):
        return None

    base = Unicycle((0.0, 0.0, 0.0))
    chaser = np.array([3.0, 0.5])
    with _nav() as nav:
        nav.set_goal([0.0, 0.0, 0.0])  # already at the goal
        gaps = []
        for k in range(240):
            t = k * DT
            to = base.pose[:2] - chaser
            v = 1.5 * to / max(np.hypot(*to), 1e-9)
            cmd = nav.update(t, base.pose, base.vel, np.array([[*chaser, *v, 0.25]]))
            base.step(cmd)
            chaser = chaser + v * DT
            gaps.append(np.hypot(*(base.pose[:2] - chaser)) - 0.5)
    assert min(gaps) > 0.0  # it never let the chaser touch it
    assert nav.pursuers.tolist() == [True]


def test_event_replanning_reacts_to_a_robot_that_turns_into_the_path():
    def obs(t):
        if t < 1.0:
            return np.array([[1.0, 3.0, 1.0, 0.0, 0.25]])  # moving parallel, harmless
        p = np.array([2.0, 3.0]) + np.array([0.0, -1.5]) * (t - 1.0)
        return np.array([[*p, 0.0, -1.5, 0.25]])  # turned towards the path

    config = kp.OnlineConfig(f_plan=1.0)  # periodic replanning alone would be far too slow
    with _nav(config=config) as nav:
        seen = []
        nav.on_plan = seen.append
        base = Unicycle((-4.0, 0.0, 0.0))
        nav.set_goal([4.0, 0.0, 0.0])
        gaps = []
        for k in range(round(5.0 / DT)):
            t = k * DT
            cmd = nav.update(t, base.pose, base.vel, obs(t))
            base.step(cmd)
            gaps.append(np.hypot(*(base.pose[:2] - obs(t + DT)[0, :2])) - 0.5)
    reasons = [p.reason for p in seen]
    assert "contact" in reasons
    assert min(gaps) > 0.0
