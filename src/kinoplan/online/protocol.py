"""The planner seam of the runtime: what a back end is asked and what it answers.

Every back end (:mod:`kinoplan.online.planners`, :mod:`kinoplan.online.sampling`, a
worker process wrapping either) answers a :class:`PlanRequest` with a
:class:`PlanReply`; the :class:`~kinoplan.online.navigator.Navigator` is the same for all
of them, so comparisons measure the planner alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..errors import InvalidInputError
from ..status import PlanStatus, ReplyStatus, Retry, reply_label
from ..trajectory import Trajectory
from ..world.world import World

__all__ = ["PlanReply", "PlanRequest", "Planner"]


@dataclass(frozen=True)
class PlanRequest:
    """What a planner is asked, in the snapshot's time frame (``t = 0`` at the snapshot).

    Attributes
    ----------
    world : World
        The prediction to plan against (margins and growth already applied).
    start : (4,) array
        The state the robot will be in at ``start_time`` [s].
    goal : (4,) array
    previous : Trajectory or None
        The plan being followed (snapshot frame), for reuse.
    budget : float or None
        Wall-clock allowance [s], or ``None``: stop by tree size only (the deterministic
        sim clock).
    effort : float
        Multiplies the planner's work (tree size, samples) on a retry.
    seeds : (M, 4) array or None
        Extra states to try first (e.g. the straight cruise profile's corners).
    max_speed, max_accel : float
        Hard limits [m/s, m/s²] the plan must respect (``inf``: soft limits only).
    bare_world : World or None
        The same prediction without margins and growth, for the runtime's retries.
    """

    world: World
    start: np.ndarray
    start_time: float
    goal: np.ndarray
    previous: Trajectory | None = None
    budget: float | None = None
    effort: float = 1.0
    seeds: np.ndarray | None = None
    max_speed: float = float("inf")
    max_accel: float = float("inf")
    bare_world: World | None = None


@dataclass(frozen=True)
class PlanReply:
    """A planner's answer. ``trajectory`` starts at ``request.start_time`` (snapshot frame)
    when ``solved``; when not, ``partial`` may carry checked progress towards the goal.

    Attributes
    ----------
    solved : bool
        Whether ``trajectory`` is there to drive.
    status : ReplyStatus
        The outcome (:class:`kinoplan.status.ReplyStatus`). A back end may also give its
        text (``"SOLVED"``) or a :class:`~kinoplan.PlanStatus`; it is stored as the member.
    retry : Retry or None
        Which of the runtime's retries produced this reply, if one did.
    error : str or None
        With ``EXCEPTION``: the type name of what the back end raised.
    """

    solved: bool
    status: ReplyStatus
    trajectory: Trajectory | None
    compute_ms: float
    cost: float = float("nan")
    tree: Any = None
    partial: Trajectory | None = None
    retry: Retry | None = None
    error: str | None = None

    def __post_init__(self) -> None:
        status = self.status
        if isinstance(status, PlanStatus):
            status = ReplyStatus.of(status)
        elif not isinstance(status, ReplyStatus):
            try:
                status = ReplyStatus(status)
            except ValueError:
                names = ", ".join(m.value for m in ReplyStatus)
                raise InvalidInputError(f"status: expected one of {names}, got {status!r}") from None
        object.__setattr__(self, "status", status)

    @property
    def label(self) -> str:
        """The reply's text as ``metrics.json`` counts it (``"BARE:SOLVED"``, ...)."""
        return reply_label(self.status, retry=self.retry, error=self.error)


class Planner(Protocol):
    """A planner back end: a name and a call."""

    name: str

    def __call__(self, request: PlanRequest) -> PlanReply: ...
