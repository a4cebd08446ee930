"""kinoplan.online: the robot-facing runtime (:class:`Navigator`) and the episode runner.

Observations in, body-frame commands out: the paper's concurrent planning and tracking
(§III-E) as one object any robot loop can own.
"""

from ..status import ReplanReason, ReplyStatus, Retry
from .config import OnlineConfig
from .loop import EpisodeResult, run_episode
from .navigator import Command, Navigator, NavStatus, PlanRecord
from .observation import ObstacleTracker
from .planners import PLANNERS, make_planner
from .protocol import Planner, PlanReply, PlanRequest
from .safety import Action

__all__ = [
    "PLANNERS",
    "Action",
    "Command",
    "EpisodeResult",
    "NavStatus",
    "Navigator",
    "ObstacleTracker",
    "OnlineConfig",
    "PlanRecord",
    "PlanReply",
    "PlanRequest",
    "Planner",
    "ReplanReason",
    "ReplyStatus",
    "Retry",
    "make_planner",
    "run_episode",
]
