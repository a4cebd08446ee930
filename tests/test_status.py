"""The one vocabulary of outcomes (kinoplan.status): str enums that keep their text."""

import json

import pytest

import kinoplan as kp
from kinoplan.online import Action as OnlineAction
from kinoplan.online.protocol import PlanReply
from kinoplan.planning.result import PlanStats
from kinoplan.status import Action, PlanStatus, ReplyStatus, Retry, StopReason, reply_label


def test_public_names_are_the_vocabulary():
    assert kp.PlanStatus is PlanStatus and OnlineAction is Action


@pytest.mark.parametrize("enum", [StopReason, ReplyStatus, Retry, Action])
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
