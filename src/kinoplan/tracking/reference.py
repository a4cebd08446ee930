"""Pose references for the tracker: a translational trajectory plus a heading profile.

The planner solves translation and rotation separately (paper §III-A): a
:class:`~kinoplan.trajectory.Trajectory` for ``(x, y)`` and a 1-D minimum-time rotation
profile for the heading ``θ`` (Purwin & D'Andrea, paper §III-C). :class:`PoseReference`
puts the two back together as the tracker's desired pose ``[x_d, y_d, θ_d](t)`` and its
world-frame rate ``[ẋ_d, ẏ_d, θ̇_d](t)``, both in absolute time.

This module depends only on the core (numpy, :mod:`kinoplan.trajectory`); the rotation
profile is seen through the small :class:`HeadingProfile` protocol, so any object with
``angle(t)`` and ``rate(t)`` in local time fits (``kp.rotation_profile`` does).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from typing import Any, Protocol, cast, runtime_checkable

import numpy as np

from .._validation import as_array, describe, finite_float
from ..errors import InvalidInputError
from ..trajectory import Trajectory

__all__ = ["ConstantHeading", "HeadingProfile", "PoseReference", "TrackingReference", "wrap_angle"]

_TWO_PI = 2.0 * math.pi


def wrap_angle(theta):
    """Angle(s) wrapped to ``(-π, π]`` [rad]; a scalar in gives a float out.

    Examples
    --------
    >>> wrap_angle(3.0 * np.pi / 2.0)
    -1.5707963267948966
    >>> float(wrap_angle(-np.pi))
    3.141592653589793
    """
    if isinstance(theta, float | int):
        return math.pi - (math.pi - theta) % _TWO_PI
    return math.pi - np.mod(math.pi - np.asarray(theta, dtype=np.float64), _TWO_PI)


@runtime_checkable
class HeadingProfile(Protocol):
    """A heading ``θ(s)`` [rad] and its rate ``θ̇(s)`` [rad/s] in *local* time ``s`` [s]
    from 0, vectorised over ``s``; holding its final value beyond its end.

    ``kp.rotation_profile(...)`` returns such an object.
    """

    def angle(self, t: Any) -> Any: ...

    def rate(self, t: Any) -> Any: ...


@runtime_checkable
class TrackingReference(Protocol):
    """What :class:`~kinoplan.tracking.PITracker` follows: a desired pose and its rate.

    ``pose(t)`` returns ``[x_d, y_d, θ_d]`` (m, m, rad) and ``velocity(t)`` returns the
    world-frame ``[ẋ_d, ẏ_d, θ̇_d]`` (m/s, m/s, rad/s), both at absolute time ``t`` [s].
    """

    def pose(self, t: Any) -> Any: ...

    def velocity(self, t: Any) -> Any: ...


class ConstantHeading:
    """A heading that never changes: ``θ(s) = theta``, ``θ̇(s) = 0``.

    Parameters
    ----------
    theta : float
        The heading [rad].

    Examples
    --------
    >>> h = ConstantHeading(0.5)
    >>> float(h.angle(3.0)), h.rate([0.0, 1.0]).shape
    (0.5, (2,))
    """

    __slots__ = ("_theta",)

    def __init__(self, theta: float):
        self._theta = finite_float(theta, "theta")

    @property
    def theta(self) -> float:
        return self._theta

    @property
    def duration(self) -> float:
        return 0.0

    def angle(self, t) -> np.ndarray:
        return np.full(np.shape(t), self._theta)

    def rate(self, t) -> np.ndarray:
        return np.zeros(np.shape(t))

    def __repr__(self) -> str:
        return f"ConstantHeading({self._theta!r})"


def _is_scalar(t) -> bool:
    return isinstance(t, float | int) or (isinstance(t, np.ndarray | np.generic) and np.ndim(t) == 0)


class PoseReference:
    """Desired pose ``[x_d, y_d, θ_d](t)`` from a translational trajectory and a heading.

    Parameters
    ----------
    translation : Trajectory
        The planned ``(x, y, vx, vy)(t)`` in absolute time; clamped outside
        ``[t0, t_end]``, so after its end the reference holds its final state.
    heading : HeadingProfile or float, default 0.0
        The heading in local time from ``heading_t0`` (e.g. ``kp.rotation_profile(...)``),
        or a constant heading [rad].
    heading_t0 : float, optional
        Absolute time [s] at which the heading profile's local time is 0. Defaults to
        ``translation.t0`` (both planned from the same snapshot).

    Notes
    -----
    Scalar times take a fast path (no numpy dispatch, one bisection over the knots), as
    the tracker reads the reference at 60 Hz; arrays of times are vectorised and give
    shape ``(..., 3)``.

    Examples
    --------
    >>> traj = Trajectory.from_states([[0, 0, 0, 0], [1, 0, 0, 0]], [0.0, 2.0])
    >>> ref = PoseReference(traj, heading=0.25)
    >>> ref.pose(1.0)
    array([0.5 , 0.  , 0.25])
    >>> ref.velocity(1.0)
    array([0.75, 0.  , 0.  ])
    >>> ref.pose([0.0, 1.0, 2.0]).shape
    (3, 3)
    """

    __slots__ = ("_coef", "_heading", "_heading_t0", "_knots", "_n", "_translation")

    def __init__(self, translation: Trajectory, heading: HeadingProfile | float = 0.0, heading_t0: float | None = None):
        if not isinstance(translation, Trajectory):
            raise InvalidInputError(f"translation: expected a kinoplan Trajectory, got {describe(translation)}")
        profile: HeadingProfile
        if isinstance(heading, float | int | np.floating | np.integer) and not isinstance(heading, bool):
            profile = ConstantHeading(float(heading))
        elif callable(getattr(heading, "angle", None)) and callable(getattr(heading, "rate", None)):
            profile = cast(HeadingProfile, heading)  # checked by its methods: any duck-typed profile
        else:
            raise InvalidInputError(
                f"heading: expected a number [rad] or an object with angle(t) and rate(t), got {describe(heading)}"
            )
        self._translation = translation
        self._heading = profile
        self._heading_t0 = translation.t0 if heading_t0 is None else finite_float(heading_t0, "heading_t0")
        # Plain lists for the scalar fast path (built once per plan, read at 60 Hz).
        self._knots = translation.knots.tolist()
        self._coef = translation.coeffs.tolist()
        self._n = len(self._coef)

    @classmethod
    def hold(cls, pose, t0: float = 0.0) -> PoseReference:
        """Stand still at ``pose`` ``[x, y, θ]`` from ``t0`` on (e.g. before the first plan)."""
        pose = as_array(pose, "pose")
        if pose.shape != (3,):
            raise InvalidInputError(f"pose: expected shape (3,) [x, y, theta], got {pose.shape}")
        traj = Trajectory.hold([pose[0], pose[1], 0.0, 0.0], t0=t0, duration=0.0)
        return cls(traj, heading=float(pose[2]), heading_t0=t0)

    # -- properties --------------------------------------------------------------------

    @property
    def translation(self) -> Trajectory:
        return self._translation

    @property
    def heading(self) -> HeadingProfile:
        return self._heading

    @property
    def heading_t0(self) -> float:
        return self._heading_t0

    @property
    def t0(self) -> float:
        return self._translation.t0

    @property
    def t_end(self) -> float:
        """End of the translation or the heading profile, whichever is later [s]."""
        duration = getattr(self._heading, "duration", 0.0)
        return max(self._translation.t_end, self._heading_t0 + float(duration))

    def __repr__(self) -> str:
        return f"PoseReference({self._translation!r}, heading={self._heading!r}, heading_t0={self._heading_t0:.4g})"

    # -- evaluation --------------------------------------------------------------------

    def _xy(self, t: float) -> tuple[float, float, float, float]:
        """``(x, y, vx, vy)`` at scalar ``t``; same clamping as ``Trajectory.state``."""
        knots = self._knots
        t = min(max(t, knots[0]), knots[-1])
        k = min(max(bisect_right(knots, t) - 1, 0), self._n - 1)
        s = t - knots[k]
        (x0, x1, x2, x3), (y0, y1, y2, y3) = self._coef[k]
        return (
            x0 + s * (x1 + s * (x2 + s * x3)),
            y0 + s * (y1 + s * (y2 + s * y3)),
            x1 + s * (2.0 * x2 + 3.0 * s * x3),
            y1 + s * (2.0 * y2 + 3.0 * s * y3),
        )

    def pose(self, t) -> np.ndarray:
        """Desired pose ``[x_d, y_d, θ_d]`` at absolute times ``t`` (...,) -> (..., 3)."""
        if _is_scalar(t):
            t = float(t)
            x, y, _, _ = self._xy(t)
            return np.array([x, y, float(self._heading.angle(t - self._heading_t0))])
        t = np.asarray(t, dtype=np.float64)
        state = self._translation.state(t)
        theta = np.broadcast_to(np.asarray(self._heading.angle(t - self._heading_t0), dtype=np.float64), t.shape)
        return np.concatenate([state[..., :2], theta[..., None]], axis=-1)

    def velocity(self, t) -> np.ndarray:
        """World-frame ``[ẋ_d, ẏ_d, θ̇_d]`` at absolute times ``t`` (...,) -> (..., 3)."""
        if _is_scalar(t):
            t = float(t)
            _, _, vx, vy = self._xy(t)
            return np.array([vx, vy, float(self._heading.rate(t - self._heading_t0))])
        t = np.asarray(t, dtype=np.float64)
        state = self._translation.state(t)
        rate = np.broadcast_to(np.asarray(self._heading.rate(t - self._heading_t0), dtype=np.float64), t.shape)
        return np.concatenate([state[..., 2:], rate[..., None]], axis=-1)
