"""kinoplan.tracking: the outer-loop PI trajectory tracker (paper §III-E, Liu et al. 2008).

Depends only on numpy and the core. The tracker follows a :class:`PoseReference`
(translation :class:`~kinoplan.trajectory.Trajectory` + heading profile) and returns
body-frame velocity commands ``[u, v, r]``.
"""

from .pi_tracker import AntiWindup, PITracker, TrackerConfig, liu_gains
from .reference import ConstantHeading, HeadingProfile, PoseReference, TrackingReference, wrap_angle

__all__ = [
    "AntiWindup",
    "ConstantHeading",
    "HeadingProfile",
    "PITracker",
    "PoseReference",
    "TrackerConfig",
    "TrackingReference",
    "liu_gains",
    "wrap_angle",
]
