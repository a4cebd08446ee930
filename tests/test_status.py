"""The one vocabulary of outcomes (kinoplan.status): str enums that keep their text."""

import json

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.online import Action as OnlineAction
from kinoplan.online import ReplanReason as OnlineReplanReason
from kinoplan.online.protocol import PlanReply
from kinoplan.planning.result import PlanStats
from kinoplan.status import Action, PlanStatus, ReplanReason, ReplyStatus, Retry, StopReason, reply_label


def test_public_names_are_the_vocabulary():
    assert kp.PlanStatus is PlanStatus and OnlineAction is Action and OnlineReplanReason is ReplanReason


@pytest.mark.parametrize("enum", [StopReason, ReplyStatus, Retry, Action, ReplanReason])
def test_members_are_their_text(enum):
    for member in enum:
        assert member == member.value and str(member) == member.value and f"{member}" == member.value
        assert json.dumps({member: member}) == json.dumps({member.value: member.value})
        assert enum(member.value) is member


def test_plan_status_is_truthy_only_when_solved():
    assert [bool(s) for s in PlanStatus] == [True, False, False, False]
    for status in PlanStatus:
        assert ReplyStatus.of(status).name == status.name


def test_reply_status_groups():
    assert {s for s in ReplyStatus if s.solved} == {ReplyStatus.SOLVED, ReplyStatus.APPROXIMATE}
    assert {s for s in ReplyStatus if s.invalid} == {ReplyStatus.INVALID_START, ReplyStatus.INVALID_GOAL}
    assert {s for s in ReplyStatus if s.worker_failed} == {ReplyStatus.WORKER_DIED, ReplyStatus.WORKER_HUNG}


def test_labels_keep_the_old_text():
    assert reply_label(ReplyStatus.SOLVED) == "SOLVED"
    assert reply_label(ReplyStatus.SOLVED, retry=Retry.BARE) == "BARE:SOLVED"
    assert reply_label(ReplyStatus.APPROXIMATE, retry=Retry.ESCAPE) == "ESCAPE:APPROXIMATE"
    assert reply_label(ReplyStatus.EXCEPTION, error="KeyError") == "EXCEPTION:KeyError"


def test_plan_reply_takes_text_or_plan_status_and_stores_the_member():
    text = PlanReply(solved=False, status="NO_SOLUTION", trajectory=None, compute_ms=0.0)
    plan = PlanReply(solved=False, status=PlanStatus.INVALID_GOAL, trajectory=None, compute_ms=0.0)
    assert text.status is ReplyStatus.NO_SOLUTION and plan.status is ReplyStatus.INVALID_GOAL
    assert text.label == "NO_SOLUTION"
    with pytest.raises(kp.InvalidInputError, match=r"^status: expected one of SOLVED, APPROXIMATE, .*got 'solved'"):
        PlanReply(solved=True, status="solved", trajectory=None, compute_ms=0.0)


def test_stop_reasons_of_plan_stats_serialise_as_before():
    stats = PlanStats(stopped_by=StopReason.CANCEL)
    assert stats.stopped_by == "cancel" and json.dumps(stats.stopped_by) == '"cancel"'
    assert PlanStats().stopped_by is StopReason.TREE_SIZE


def test_replan_reasons_keep_the_words_the_records_always_had():
    assert [r.value for r in ReplanReason] == ["goal", "periodic", "contact", "deviation", "emergency"]
    # The schedule (which sets the next period and is never held back) is goal and period.
    assert {r for r in ReplanReason if r.scheduled} == {ReplanReason.GOAL, ReplanReason.PERIODIC}


def test_every_reason_the_navigator_records_is_a_replan_reason_member():
    """A sim-clock drive that meets every trigger: the goal, the period, a robot turning
    into the path (contact), a push (deviation), a robot that appears head-on (emergency)."""
    dt = 1.0 / 60.0

    def rows(t):
        if t < 1.0:
            return np.array([[1.0, 3.0, 1.0, 0.0, 0.25]])  # moving parallel, harmless
        p = np.array([2.0, 3.0]) + np.array([0.0, -1.5]) * (t - 1.0)  # turned towards the path
        return np.array([[*p, 0.0, -1.5, 0.25]])

    seen = []
    with kp.Navigator(config=kp.OnlineConfig(f_plan=1.0), rng=0) as nav:
        nav.on_plan = seen.append
        pose, vel = np.array([-4.0, 0.0, 0.0]), np.zeros(3)
        nav.set_goal([4.0, 0.0, 0.0])
        ahead = None
        for k in range(round(6.0 / dt)):
            t = k * dt
            obstacles = rows(t)
            if t >= 3.0:  # a robot appears 0.9 m ahead, coming head-on
                ahead = pose[0] + 0.9 if ahead is None else ahead - 1.0 * dt
                obstacles = np.vstack([obstacles, [ahead, pose[1], -1.0, 0.0, 0.25]])
            cmd = nav.update(t, pose, vel, obstacles)
            vel = cmd.world.copy()
            pose = pose + vel * dt
            if k == 60:
                pose = pose + np.array([0.0, -0.8, 0.0])  # pushed off the reference
    assert seen and all(type(p.reason) is ReplanReason for p in seen)
    assert {p.reason for p in seen} == set(ReplanReason)  # every member is reachable
    emergencies = [p for p in seen if p.reason is ReplanReason.EMERGENCY]
    assert len(emergencies) == nav.counters["emergencies"]
    assert all(p.status is ReplyStatus.EMERGENCY for p in emergencies)
    assert sum(p.reason is ReplanReason.CONTACT for p in seen) == nav.counters["events"]
