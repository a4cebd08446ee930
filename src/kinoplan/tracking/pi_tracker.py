r"""Outer-loop PI trajectory tracker in the body frame (paper §III-E, after Liu et al. 2008).

Kinematics (paper eq. 1): the world-frame rate of the pose is the body-frame velocity
rotated by the heading, ``[ẋ, ẏ, θ̇] = B(θ) [u, v, r]`` with ``B(θ)`` the rotation by
``θ`` about the vertical axis (the identity on ``r``). Linearised about the desired pose
and body velocity ``[u_d, v_d, r_d]``, the tracking error ``e = [x, y, θ] - [x_d, y_d, θ_d]``
obeys

.. math::

    \dot e = A_1(t)\, e + B_1(t)\, \tilde{\mathbf u},\qquad
    A_1 = \begin{bmatrix} 0 & 0 & -u_d \sin θ_d - v_d \cos θ_d \\
                          0 & 0 & \phantom{-}u_d \cos θ_d - v_d \sin θ_d \\
                          0 & 0 & 0 \end{bmatrix},\quad B_1 = B(θ_d),

where ``ũ`` is the feedback added to the feed-forward ``[u_d, v_d, r_d]``. The PI law

.. math::

    \tilde{\mathbf u} = -K_P\, e - K_I \int e\, dt,\qquad
    K_P = B_1^{-1}\big(A_1 - \operatorname{diag}(-a_P)\big),\quad
    K_I = -B_1^{-1} \operatorname{diag}(-a_I)

places the closed-loop error of each axis at ``ë + a_P ė + a_I e = 0`` (Liu et al. 2008,
"Omni-directional mobile robot controller based on trajectory linearization", RAS 56).

.. note::

    The paper prints ``K_P = -B_1^{-1}(A_1 - diag(-a_P))``. With its error sign
    ``e = x - x_d`` and ``ũ = -K_P e - ...`` that leading minus gives ``ė = (2A_1 +
    diag(a_P)) e + ...``, which is unstable; Liu et al.'s derivation (and the sign of the
    paper's own ``K_I``) fix it as above. The tests check the stable dynamics.

Since ``A_1 e = [-ẏ_d e_θ, ẋ_d e_θ, 0]`` (``ẋ_d, ẏ_d`` the reference's world velocity),
the law is evaluated in closed form with scalars: no 3x3 matrices per call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .._validation import as_array, describe, finite_float, nonnegative_float, positive_float
from ..errors import InvalidInputError
from .reference import TrackingReference

__all__ = ["AntiWindup", "PITracker", "TrackerConfig", "liu_gains"]

AntiWindup = Literal["back_calculation", "conditional", "none"]
_ANTI_WINDUP = ("back_calculation", "conditional", "none")
_TWO_PI = 2.0 * math.pi


def _gain_triple(value, name: str) -> tuple[float, float, float]:
    arr = as_array(value, name)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise InvalidInputError(f"{name}: expected one number or 3 numbers (x, y, theta), got {describe(value)}")
    return tuple(float(v) for v in arr)  # type: ignore[return-value]


@dataclass(frozen=True, kw_only=True, slots=True)
class TrackerConfig:
    """Gains and limits of :class:`PITracker`. Frozen; vary with ``dataclasses.replace``.

    Attributes
    ----------
    a_p : float or (3,) floats, default (3, 3, 3)
        Closed-loop damping coefficients ``a_P`` per axis (x, y, θ) [1/s]. The paper's
        "Experiment Settings" table.
    a_i : float or (3,) floats, default (5, 5, 5)
        Closed-loop stiffness coefficients ``a_I`` per axis [1/s²]; 0 drops the integral.
        With ``a_P = 3``, ``a_I = 5`` each axis has poles ``-1.5 ± 1.66j``: damping ratio
        0.67, a 1/e decay time of 0.67 s.
    max_speed : float, default 3.0
        Saturation of the translational command norm ``sqrt(u² + v²)`` [m/s]; the
        vector is scaled, so its direction is kept. ``inf`` for none.
    max_rate : float, default 1.5
        Saturation of ``|r|`` [rad/s]; twice the paper's planning limit of 0.75 rad/s,
        leaving room for feedback on top of a planned turn. ``inf`` for none.
    anti_windup : {"back_calculation", "conditional", "none"}, default "back_calculation"
        What the integral does while the command saturates. ``"back_calculation"``
        bleeds the integral at ``back_calculation_gain`` toward the value that would just
        reach the limit (Åström & Hägglund); ``"conditional"`` stops integrating a
        saturated group ((u, v) or r) while integration would grow the integral's
        magnitude; ``"none"`` integrates regardless (the plain paper law).
    back_calculation_gain : float, default 5.0
        ``1 / T_t`` [1/s], the rate at which saturation excess is bled from the integral
        (``κ·dt`` is capped at 1: at most one tick to unwind). Åström & Hägglund start
        from ``T_t`` near the integral time ``a_P / a_I = 0.6 s``; simulating a 6 m step
        with the paper's gains (saturated for ~2 s) gives 0.44 m overshoot at 2 /s, 0.18 m
        at 5 /s, 4.4 m with no anti-windup, and little gain beyond 5 /s.
    feedforward_lookahead : float, default 0.0
        Read the feed-forward velocity ``[ẋ_d, ẏ_d, θ̇_d]`` this many seconds ahead of
        the pose reference [s]. Beyond the paper (its future work notes the tracker sees
        only the current reference): set it to the actuator's lag time constant to
        compensate a first-order lag, or to half the control period to use the mid-tick
        velocity under a zero-order hold. 0 is the paper's law.
    """

    a_p: tuple[float, float, float] = (3.0, 3.0, 3.0)
    a_i: tuple[float, float, float] = (5.0, 5.0, 5.0)
    max_speed: float = 3.0
    max_rate: float = 1.5
    anti_windup: AntiWindup = "back_calculation"
    back_calculation_gain: float = 5.0
    feedforward_lookahead: float = 0.0

    def __post_init__(self):
        a_p = _gain_triple(self.a_p, "a_p")
        a_i = _gain_triple(self.a_i, "a_i")
        if min(a_p) <= 0.0:
            raise InvalidInputError(f"a_p: expected numbers > 0 (a stable loop), got {a_p}")
        if min(a_i) < 0.0:
            raise InvalidInputError(f"a_i: expected numbers >= 0, got {a_i}")
        object.__setattr__(self, "a_p", a_p)
        object.__setattr__(self, "a_i", a_i)
        object.__setattr__(self, "max_speed", positive_float(self.max_speed, "max_speed", allow_inf=True))
        object.__setattr__(self, "max_rate", positive_float(self.max_rate, "max_rate", allow_inf=True))
        if self.anti_windup not in _ANTI_WINDUP:
            raise InvalidInputError(f"anti_windup: expected one of {_ANTI_WINDUP}, got {describe(self.anti_windup)}")
        gain = nonnegative_float(self.back_calculation_gain, "back_calculation_gain")
        object.__setattr__(self, "back_calculation_gain", gain)
        lookahead = nonnegative_float(self.feedforward_lookahead, "feedforward_lookahead")
        object.__setattr__(self, "feedforward_lookahead", lookahead)


def liu_gains(theta_d: float, u_d: float, v_d: float, a_p, a_i) -> tuple[np.ndarray, np.ndarray]:
    """The time-varying gain matrices ``(K_P, K_I)``, each (3, 3), of Liu et al. 2008.

    ``K_P = B_1⁻¹ (A_1 - diag(-a_P))`` and ``K_I = -B_1⁻¹ diag(-a_I)`` at the desired
    heading ``theta_d`` [rad] and body velocity ``(u_d, v_d)`` [m/s] (see the module
    docstring for the sign of ``K_P``). :class:`PITracker` applies the same law in closed
    form; this is the reference form, for analysis and tests.

    Examples
    --------
    >>> K_P, K_I = liu_gains(0.0, 1.0, 0.0, 3.0, 5.0)
    >>> K_P
    array([[3., 0., 0.],
           [0., 3., 1.],
           [0., 0., 3.]])
    """
    a_p = np.asarray(_gain_triple(a_p, "a_p"))
    a_i = np.asarray(_gain_triple(a_i, "a_i"))
    theta_d = finite_float(theta_d, "theta_d")
    u_d = finite_float(u_d, "u_d")
    v_d = finite_float(v_d, "v_d")
    c, s = math.cos(theta_d), math.sin(theta_d)
    a1 = np.zeros((3, 3))
    a1[0, 2] = -u_d * s - v_d * c
    a1[1, 2] = u_d * c - v_d * s
    b1 = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    b1_inv = b1.T
    return b1_inv @ (a1 - np.diag(-a_p)), -b1_inv @ np.diag(-a_i)


class PITracker:
    """Outer-loop PI trajectory tracker (paper §III-E, Liu et al. 2008) with saturation
    and anti-windup.

    Each :meth:`update` reads the reference at the measurement time ``t``, forms the
    error ``e = [x, y, θ] - [x_d, y_d, θ_d]`` (``e_θ`` wrapped to ``(-π, π]``), integrates
    it, and returns the saturated body-frame command ``[u, v, r]`` = feed-forward
    ``[u_d, v_d, r_d]`` + PI feedback. The integral lives in the tracker, not in the
    reference: swapping in a new plan keeps it (a replan is not a disturbance to forget);
    :meth:`reset` clears it.

    Parameters
    ----------
    config : TrackerConfig, optional
        Gains and limits; the paper's defaults when omitted.

    Examples
    --------
    >>> import kinoplan as kp
    >>> from kinoplan.tracking import PoseReference
    >>> traj = kp.Trajectory.from_states([[0, 0, 1, 0], [3, 0, 1, 0]], [0.0, 3.0])
    >>> ref = PoseReference(traj, heading=0.0)
    >>> tracker = PITracker()
    >>> tracker.update(0.0, [0.0, 0.0, 0.0], ref, dt=1 / 60)   # on the reference: feed-forward
    array([1., 0., 0.])
    >>> bool(tracker.update(1 / 60, [0.0, 0.1, 0.0], ref, dt=1 / 60)[1] < 0)   # 0.1 m left: steer right
    True
    """

    __slots__ = ("_config", "_error", "_ith", "_ix", "_iy", "_saturated", "_t_prev")

    def __init__(self, config: TrackerConfig | None = None):
        if config is None:
            config = TrackerConfig()
        elif not isinstance(config, TrackerConfig):
            raise InvalidInputError(f"config: expected a TrackerConfig, got {describe(config)}")
        self._config = config
        self.reset()

    @property
    def config(self) -> TrackerConfig:
        return self._config

    @property
    def integral(self) -> np.ndarray:
        """The world-frame error integral ``∫e dt`` (x [m·s], y [m·s], θ [rad·s]), a copy."""
        return np.array([self._ix, self._iy, self._ith])

    @property
    def last_error(self) -> np.ndarray:
        """The error ``e`` of the last update (zeros before the first), a copy."""
        return np.array(self._error)

    @property
    def saturated(self) -> bool:
        """Whether the last command was clipped by ``max_speed`` or ``max_rate``."""
        return self._saturated

    def reset(self) -> None:
        """Clear the integral and the time of the previous update."""
        self._ix = self._iy = self._ith = 0.0
        self._error = (0.0, 0.0, 0.0)
        self._saturated = False
        self._t_prev: float | None = None

    def update(self, t: float, measured_pose, reference: TrackingReference, dt: float | None = None) -> np.ndarray:
        """One control step: the body-frame velocity command for the period starting at ``t``.

        Parameters
        ----------
        t : float
            Absolute time of the measurement [s]. The reference pose is read at ``t``;
            the feed-forward velocity at ``t + feedforward_lookahead``.
        measured_pose : array_like, shape (3,)
            The robot's ``[x, y, θ]`` at ``t`` (m, m, rad; any branch of θ).
        reference : TrackingReference
            e.g. a :class:`~kinoplan.tracking.PoseReference`. May be a different object on
            every call (replans); the integral carries over.
        dt : float, optional
            Integration step for ``∫e dt`` [s], normally the control period. Defaults to
            ``t`` minus the previous update's ``t`` (0 on the first update after a reset).

        Returns
        -------
        numpy.ndarray, shape (3,)
            ``[u, v, r]``: body-frame velocity (m/s, m/s) and rate (rad/s), saturated.
        """
        cfg = self._config
        t = finite_float(t, "t")
        pose = as_array(measured_pose, "measured_pose")
        if pose.shape != (3,):
            raise InvalidInputError(f"measured_pose: expected shape (3,) [x, y, theta], got {pose.shape}")
        if dt is None:
            dt = 0.0 if self._t_prev is None else t - self._t_prev
            if dt < 0.0:
                raise InvalidInputError(f"t: expected a time >= the previous update's {self._t_prev}, got {t}")
        else:
            dt = nonnegative_float(dt, "dt")
        pose_fn = getattr(reference, "pose", None)
        vel_fn = getattr(reference, "velocity", None)
        if not (callable(pose_fn) and callable(vel_fn)):
            raise InvalidInputError(
                f"reference: expected an object with pose(t) and velocity(t), got {describe(reference)}"
            )

        x, y, th = pose.tolist()
        try:
            xd, yd, thd = (float(v) for v in pose_fn(t))
            vxd, vyd, rd = (float(v) for v in vel_fn(t + cfg.feedforward_lookahead))
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"reference: expected pose(t) and velocity(t) to return 3 numbers each, at t={t}"
            ) from None

        ex, ey = x - xd, y - yd
        eth = math.pi - (math.pi - (th - thd)) % _TWO_PI  # wrapped to (-π, π]
        c, s = math.cos(thd), math.sin(thd)
        # Feed-forward: the reference velocity in the body frame of θ_d (paper eq. 1).
        ud = c * vxd + s * vyd
        vd = -s * vxd + c * vyd
        (apx, apy, apt), (aix, aiy, ait) = cfg.a_p, cfg.a_i

        ix0, iy0, it0 = self._ix, self._iy, self._ith
        ix, iy, it = ix0 + ex * dt, iy0 + ey * dt, it0 + eth * dt
        # World-frame feedback B_1 (K_P e + K_I ∫e); A_1 e = [-ẏ_d e_θ, ẋ_d e_θ, 0].
        px = apx * ex - vyd * eth
        py = apy * ey + vxd * eth
        wx, wy = px + aix * ix, py + aiy * iy
        u = ud - (c * wx + s * wy)
        v = vd - (-s * wx + c * wy)
        r = rd - (apt * eth + ait * it)
        us, vs, rs = _saturate(u, v, r, cfg.max_speed, cfg.max_rate)
        sat_xy = us != u or vs != v
        sat_r = rs != r

        if (sat_xy or sat_r) and cfg.anti_windup == "back_calculation":
            # I += k·dt·K_I⁻¹ (c - sat(c)), K_I⁻¹ = diag(1/a_I) B_1: drives c toward the limit.
            k = min(cfg.back_calculation_gain * dt, 1.0)
            du, dv, dr = u - us, v - vs, r - rs
            if aix > 0.0:
                ix += k * (c * du - s * dv) / aix
            if aiy > 0.0:
                iy += k * (s * du + c * dv) / aiy
            if ait > 0.0:
                it += k * dr / ait
        elif (sat_xy or sat_r) and cfg.anti_windup == "conditional":
            frozen = False
            if sat_xy and ix * ix + iy * iy > ix0 * ix0 + iy0 * iy0:
                ix, iy, frozen = ix0, iy0, True
            if sat_r and abs(it) > abs(it0):
                it, frozen = it0, True
            if frozen:  # the command uses the integral that is kept
                wx, wy = px + aix * ix, py + aiy * iy
                u = ud - (c * wx + s * wy)
                v = vd - (-s * wx + c * wy)
                r = rd - (apt * eth + ait * it)
                us, vs, rs = _saturate(u, v, r, cfg.max_speed, cfg.max_rate)

        if not (math.isfinite(us) and math.isfinite(vs) and math.isfinite(rs)):
            raise InvalidInputError(f"reference: expected finite pose and velocity at t={t}, got a non-finite command")
        self._ix, self._iy, self._ith = ix, iy, it
        self._error = (ex, ey, eth)
        self._saturated = sat_xy or sat_r
        self._t_prev = t
        return np.array([us, vs, rs])


def _saturate(u: float, v: float, r: float, max_speed: float, max_rate: float) -> tuple[float, float, float]:
    """Scale ``(u, v)`` to norm ``<= max_speed`` (direction kept); clip ``r`` to ``±max_rate``."""
    speed = math.hypot(u, v)
    if speed > max_speed:
        scale = max_speed / speed
        u, v = u * scale, v * scale
    if r > max_rate:
        r = max_rate
    elif r < -max_rate:
        r = -max_rate
    return u, v, r
