"""One vocabulary of outcomes: every status, stop reason and fallback action is a member here.

As Ruckig has one ``Result`` enum and OMPL's ``PlannerStatus`` names even ``CRASH``, the
outcomes kinoplan reports are enum members, never free strings compared in if-chains:

* :class:`PlanStatus` — what :func:`kinoplan.plan` found (truthy only when ``SOLVED``);
* :class:`StopReason` — what stopped the anytime planner (``PlanStats.stopped_by``);
* :class:`ReplyStatus` — what a planner back end of the runtime answered (``PlanReply``),
  with the runtime's own outcomes (a worker that died, a reply that was not one);
* :class:`Retry` — which of the runtime's retries produced a reply;
* :class:`Action` — what a plan cycle or the safety layer decided to drive;
* :class:`ReplanReason` — why the runtime ran a plan cycle (``PlanRecord.reason``).

The last five are :class:`enum.StrEnum`: a member *is* its text, so ``status == "SOLVED"``
holds, ``str()`` and f-strings give the bare text, and the records written to JSON
(``metrics.json``, sweep rows, recordings) keep the text they always had.

Examples
--------
>>> from kinoplan.status import ReplyStatus, Retry, StopReason, reply_label
>>> ReplyStatus.SOLVED == "SOLVED", f"{StopReason.TIME}"
(True, 'time')
>>> ReplyStatus.APPROXIMATE.solved, ReplyStatus.NO_SOLUTION.solved
(True, False)
>>> reply_label(ReplyStatus.SOLVED, retry=Retry.BARE)
'BARE:SOLVED'
>>> reply_label(ReplyStatus.EXCEPTION, error="ZeroDivisionError")
'EXCEPTION:ZeroDivisionError'
>>> from kinoplan.status import ReplanReason
>>> ReplanReason.CONTACT == "contact", ReplanReason.PERIODIC.scheduled, ReplanReason.CONTACT.scheduled
(True, True, False)
"""

from __future__ import annotations

import enum

__all__ = ["Action", "PlanStatus", "ReplanReason", "ReplyStatus", "Retry", "StopReason", "reply_label"]


class PlanStatus(enum.Enum):
    """Outcome of :func:`kinoplan.plan`; truthy only for ``SOLVED``, as OMPL's exact solution.

    Members
    -------
    SOLVED
        A collision-free trajectory from the start to the goal was found.
    NO_SOLUTION
        The budget ran out without reaching the goal; the result carries the best partial
        plan towards it and a braking trajectory.
    INVALID_START
        The start is outside the field or in contact with an obstacle at ``start_time``.
    INVALID_GOAL
        The goal is outside the field, faster than ``max_speed``, or inside an obstacle
        that never moves away (blocked at every time).
    """

    SOLVED = "solved"
    NO_SOLUTION = "no_solution"
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"

    def __bool__(self) -> bool:
        return self is PlanStatus.SOLVED


class StopReason(enum.StrEnum):
    """Why the anytime planner stopped (``PlanStats.stopped_by``).

    The first four are the planner's own limits; the others name the
    :class:`~kinoplan.planning.termination.Termination` condition that held.
    """

    TREE_SIZE = "tree_size"  # the tree reached PlannerConfig.tree_size
    MAX_ITERATIONS = "max_iterations"  # PlannerConfig.max_iterations ran out
    DIRECT = "direct"  # the direct start-to-goal edge was free: optimal, nothing to grow
    INVALID = "invalid"  # INVALID_START / INVALID_GOAL: nothing was grown
    TIME = "time"  # Termination.time: the wall-clock budget
    ITERATIONS = "iterations"  # Termination.iterations
    NODES = "nodes"  # Termination.nodes
    SOLUTION = "solution"  # Termination.solution: the goal was reached
    CANCEL = "cancel"  # Termination.cancel: the external signal fired


class ReplyStatus(enum.StrEnum):
    """What a planner back end of the runtime answered (``PlanReply.status``).

    Members
    -------
    SOLVED
        A trajectory to the goal, free of contact in the prediction it was planned in.
    APPROXIMATE
        A trajectory to the goal that the back end *knows* collides, but late enough to
        drive now and replan before then (OMPL's approximate solution; the trajectory
        sampler's fallback, :mod:`kinoplan.online.sampling`).
    NO_SOLUTION, INVALID_START, INVALID_GOAL
        As :class:`PlanStatus`.
    EXCEPTION
        The back end raised; the reply's ``error`` names the exception type.
    BAD_REPLY
        The back end returned something that is not a ``PlanReply``.
    WORKER_DIED, WORKER_HUNG
        The worker process running the back end died, or missed its reply deadline and was
        killed (:mod:`kinoplan.online.worker`).
    EMERGENCY
        Not a planner's answer: the safety layer replaced a reference predicted to collide.
    """

    SOLVED = "SOLVED"
    APPROXIMATE = "APPROXIMATE"
    NO_SOLUTION = "NO_SOLUTION"
    INVALID_START = "INVALID_START"
    INVALID_GOAL = "INVALID_GOAL"
    EXCEPTION = "EXCEPTION"
    BAD_REPLY = "BAD_REPLY"
    WORKER_DIED = "WORKER_DIED"
    WORKER_HUNG = "WORKER_HUNG"
    EMERGENCY = "EMERGENCY"

    @property
    def solved(self) -> bool:
        """Whether the reply carries a trajectory to drive (exact or approximate)."""
        return self in (ReplyStatus.SOLVED, ReplyStatus.APPROXIMATE)

    @property
    def invalid(self) -> bool:
        """Whether the query itself was refused (start or goal in contact or outside)."""
        return self in (ReplyStatus.INVALID_START, ReplyStatus.INVALID_GOAL)

    @property
    def worker_failed(self) -> bool:
        """Whether the worker process, not the planner, failed."""
        return self in (ReplyStatus.WORKER_DIED, ReplyStatus.WORKER_HUNG)

    @classmethod
    def of(cls, status: PlanStatus) -> ReplyStatus:
        """The reply status of a :func:`kinoplan.plan` outcome."""
        return cls[status.name]


class Retry(enum.StrEnum):
    """Which retry of the runtime's chain (``kinoplan.online.navigator.Retrying``) solved."""

    BARE = "BARE"  # against the bare prediction, half the margin, no growth
    ESCAPE = "ESCAPE"  # against the escape world: touching robots shrunk to the separation


class Action(enum.StrEnum):
    """What a plan cycle or the safety layer decided to drive (``PlanRecord.action``)."""

    NEW = "new"  # a new plan from the planner
    KEEP = "keep"  # the reference in force
    PARTIAL = "partial"  # the planner's partial plan
    BRAKE = "brake"  # brake to rest
    DODGE = "dodge"  # a maximum-acceleration swerve
    LATE = "late"  # (wall clock) the reply came too late and was dropped


class ReplanReason(enum.StrEnum):
    """Why the runtime ran a plan cycle (``PlanRecord.reason``; paper §III-E plans
    periodically, the others are the runtime's event replans).

    Members
    -------
    GOAL
        The first cycle for a goal: after ``set_goal``, or once pushed off the goal after
        arriving.
    PERIODIC
        The plan period (``OnlineConfig.plan_period``) is up.
    CONTACT
        The reference in force is predicted to collide within ``contact_horizon``
        (``OnlineConfig.event_replan``).
    DEVIATION
        The robot is farther than ``deviation_replan`` from its reference; the plan starts
        from the measured motion.
    EMERGENCY
        Not a planner cycle: the safety layer replaced a reference predicted to collide
        before any plan could take effect (the record's status is ``EMERGENCY``).
    """

    GOAL = "goal"
    PERIODIC = "periodic"
    CONTACT = "contact"
    DEVIATION = "deviation"
    EMERGENCY = "emergency"

    @property
    def scheduled(self) -> bool:
        """Whether the cycle is on the planning schedule (``GOAL``, ``PERIODIC``): it
        sets the next period, and ``min_replan_interval`` never holds it back."""
        return self is ReplanReason.PERIODIC or self is ReplanReason.GOAL


def reply_label(status: ReplyStatus, *, retry: Retry | None = None, error: str | None = None) -> str:
    """The one-word text of a reply, as ``metrics.json`` counts it: ``"SOLVED"``,
    ``"BARE:SOLVED"``, ``"ESCAPE:SOLVED"``, ``"EXCEPTION:RuntimeError"``, ..."""
    text = str(status) if not error else f"{status}:{error}"
    return text if retry is None else f"{retry}:{text}"
