"""The online loop: determinism, safety under planner failure, smooth replanning, clocks."""

import dataclasses
import time

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.online.config import OnlineConfig
from kinoplan.online.loop import run_episode
from kinoplan.online import Action
from kinoplan.online.planners import DirectPlanner, KinoplanPlanner, PlanReply, make_planner
from kinoplan.sim import PAPER_GOAL, paper_scenario

GOAL = np.array([PAPER_GOAL[0], PAPER_GOAL[1], 0.0])


def _run(seed, planner=None, paper=False, **online):
    rng = np.random.default_rng(seed)
    sim = paper_scenario(rng)
    planner = planner or KinoplanPlanner((OnlineConfig.paper() if paper else OnlineConfig()).planner, rng=rng)
    config = OnlineConfig.paper(**online) if paper else OnlineConfig(**online)
    return run_episode(sim, GOAL, planner, config)


def test_sim_clock_is_deterministic():
    a = _run(5, max_time=6.0)
    b = _run(5, max_time=6.0)
    np.testing.assert_array_equal(a.pose, b.pose)
    np.testing.assert_array_equal(a.command, b.command)
    keys = ["reached_goal", "collisions", "min_clearance", "time_to_goal", "replans", "plan_statuses"]
    assert {k: a.metrics[k] for k in keys} == {k: b.metrics[k] for k in keys}
    c = _run(6, max_time=6.0)
    assert not np.array_equal(a.pose, c.pose)


@pytest.mark.parametrize(("seed", "paper"), [(0, False), (1, False), (2, False), (0, True), (1, True)])
def test_episodes_reach_the_goal_without_contact(seed, paper):
    result = _run(seed, paper=paper)
    m = result.metrics
    assert m["reached_goal"], m
    assert m["collisions"] == 0, m
    assert m["min_clearance"] > 0.0
    assert np.hypot(*(result.pose[-1, :2] - GOAL[:2])) < 0.2
    rate = 3 if paper else 10
    assert m["replans"] >= rate * int(m["time_to_goal"])  # periodic planning while driving


def test_the_product_default_drives_within_the_limits_and_faster_than_the_paper():
    fast, paper = _run(4), _run(4, paper=True)
    assert fast.metrics["time_to_goal"] < paper.metrics["time_to_goal"]
    limits = kp.RobotLimits()
    for p in fast.plans:
        if p.action is Action.NEW:
            assert p.trajectory.max_speed() <= limits.max_speed * (1 + 1e-9)
            assert p.trajectory.max_control() <= limits.max_accel * (1 + 1e-9)


def test_metrics_have_the_documented_keys():
    m = _run(0, max_time=2.0).metrics
    for key in ["reached_goal", "collisions", "min_clearance", "time_to_goal", "replans"]:
        assert key in m
    for key in ["plan_time_ms", "control_lateness_ms"]:
        assert set(m[key]) == {"median", "p99"}
    assert isinstance(m["reached_goal"], bool) and isinstance(m["collisions"], int)


def test_consecutive_plans_join_smoothly():
    result = _run(2, max_time=8.0)
    # Each plan starts from the reference's own prediction for its effect time, so the
    # reference position never jumps at a swap by more than one tick of motion.
    step = np.hypot(*np.diff(result.ref_pose[:, :2], axis=0).T)
    assert step.max() < 4.0 / 60.0 + 1e-6  # under 4 m/s * one tick
    swaps = [p for p in result.plans if p.action is Action.NEW]
    assert len(swaps) > 10


class Exploding:
    name = "exploding"

    def __init__(self, fail_after=2):
        self.inner = KinoplanPlanner(rng=0)
        self.calls = 0
        self.fail_after = fail_after

    def __call__(self, request):
        self.calls += 1
        if self.calls > self.fail_after:
            raise RuntimeError("planner bug")
        return self.inner(request)


def test_a_planner_that_raises_is_survived():
    # Without dodges (the paper preset) the robot brakes or finishes its last safe plan.
    result = _run(1, planner=Exploding(fail_after=3), paper=True, max_time=8.0)
    statuses = result.metrics["plan_statuses"]
    assert statuses.get("EXCEPTION:RuntimeError", 0) >= 10
    assert np.hypot(*result.velocity[-1, :2]) < 0.2  # at rest, not driving on
    fb = result.metrics["fallbacks"]
    assert sum(fb.values()) >= statuses["EXCEPTION:RuntimeError"]
    # The product's safety layer dodges as well; the loop never dies of the planner. (With
    # no planner at all for five seconds in this traffic a chaser does catch it once: the
    # dodges are fallbacks for the moments between plans, not a planner.)
    result = _run(1, planner=Exploding(fail_after=3), max_time=8.0)
    assert result.metrics["plan_statuses"].get("EXCEPTION:RuntimeError", 0) >= 10
    assert result.metrics["nav_statuses"].get("EVADING", 0) > 0


class NeverSolves:
    name = "never"

    def __call__(self, request):
        return PlanReply(solved=False, status="NO_SOLUTION", trajectory=None, compute_ms=0.0)


def test_no_plan_ever_means_the_robot_stays_put():
    result = _run(0, planner=NeverSolves(), paper=True, max_time=3.0)
    assert np.hypot(*(result.pose[-1, :2] - result.pose[0, :2])) < 0.05
    assert result.metrics["reached_goal"] is False
    assert result.metrics["time_to_goal"] is None


class Slow:
    """A planner that overruns its wall-clock budget by far."""

    name = "slow"

    def __init__(self, delay):
        self.inner = DirectPlanner()
        self.delay = delay

    def __call__(self, request):
        time.sleep(self.delay)
        return self.inner(request)


def test_wall_clock_loop_measures_lateness_and_drops_stale_plans():
    result = _run(0, planner=Slow(0.25), clock="wall", max_time=2.0, planner_process=False, reply_deadline=1.0)
    m = result.metrics
    assert m["clock"] == "wall"
    assert result.lateness_ms.size == result.t.size
    assert m["control_lateness_ms"]["p99"] is not None
    actions = [p.action for p in result.plans]
    assert Action.LATE in actions  # 250 ms > measured lead + max_late 100 ms
    assert all(p.applied_at is None for p in result.plans if p.action is Action.LATE)


def test_wall_clock_with_the_real_planner_reaches_progress():
    result = _run(3, clock="wall", max_time=3.0)
    assert result.metrics["replans"] >= 8
    moved = np.hypot(*(result.pose[-1, :2] - result.pose[0, :2]))
    assert moved > 2.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"clock": "gps"}, "clock: expected 'sim' or 'wall'"),
        ({"f_plan": 90.0}, "f_plan: expected at most f_control"),
        ({"prediction": "psychic"}, "prediction: expected one of"),
        ({"speed_reserve": 1.5}, "speed_reserve: expected a fraction"),
        ({"plan_latency": 0.2}, "plan_latency: expected less than the plan period"),
        ({"f_control": -60.0}, "f_control: expected a finite number > 0"),
        ({"safety_margin": -0.1}, "safety_margin: expected a finite number >= 0"),
        ({"planner": "fast"}, "planner: expected a PlannerConfig"),
    ],
)
def test_bad_online_config(kwargs, match):
    with pytest.raises(kp.InvalidInputError, match=match):
        OnlineConfig(**kwargs)


def test_unknown_planner_name():
    with pytest.raises(kp.InvalidInputError, match="planner: expected one of"):
        make_planner("teleport")


def test_replace_keeps_validation():
    with pytest.raises(kp.InvalidInputError):
        dataclasses.replace(OnlineConfig(), max_time=0.0)
