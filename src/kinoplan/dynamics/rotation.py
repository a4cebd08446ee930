r"""Minimum-time rotation profiles for the robot's heading (paper Sec. III-C).

The paper decouples rotation from translation (Sec. III-A) and plans the heading as a
1-D double integrator with hard limits on rate and acceleration,

.. math::

    \ddot\theta = \alpha, \qquad |\alpha| \le \alpha_{max}, \qquad |\dot\theta| \le \omega_{max},

driven from :math:`(\theta_0, \omega_0)` to :math:`(\theta_1, \omega_1)` in minimum time,
following Purwin & D'Andrea (2006), "Trajectory generation and control for four wheeled
omnidirectional vehicles", *Robotics and Autonomous Systems* 54(1), 13-22.

Structure of the optimum
------------------------
The optimal rate :math:`\omega(t)` is piecewise linear with slopes :math:`\pm\alpha_{max}`
and is flat only on a rate limit (bang-coast-bang). With :math:`d = \theta_1 - \theta_0`,
every candidate is one of

* **two ramps** -- accelerate with :math:`s\,\alpha_{max}` (:math:`s = \pm 1`) to a peak
  :math:`\omega_p`, then with :math:`-s\,\alpha_{max}` to :math:`\omega_1`. Equating the area
  under :math:`\omega(t)` with :math:`d` gives the closed form

  .. math:: \omega_p^2 = s\,\alpha_{max}\, d + \tfrac12(\omega_0^2 + \omega_1^2);

* **ramp, cruise, ramp** -- ramp to :math:`\omega_c = \pm\omega_{max}`, cruise for
  :math:`t_c \ge 0` (linear in :math:`d`), ramp to :math:`\omega_1`.

plus their common degenerate case, the single ramp :math:`\omega_0 \to \omega_1`. All seven
candidates (two signs times two roots, two cruise rates, the ramp) are evaluated in closed
form; those out of range (a negative phase time, a peak above :math:`\omega_{max}`) are
dropped, the rest are integrated and kept only if they land on :math:`(d, \omega_1)` to
rounding, and the fastest survivor is the profile -- Ruckig's recipe. When
:math:`|\omega_0| > \omega_{max}` every surviving candidate starts by slowing down at
:math:`\alpha_{max}` and never exceeds :math:`\omega_{max}` afterwards.

Precision: the stored final angle is the target exactly; the phases meet it to a few dozen
ulps of the magnitudes involved (:math:`|d|`, the phase distances and
:math:`\omega^2/\alpha_{max}`). Below that resolution a target counts as reached, e.g. a
target :math:`10^{-300}` rad behind a robot turning forward takes no time rather than a
full reversal.

Wrapping: the minimum time :math:`T(d)` is quasi-convex in :math:`d` with its minimum at
the stopping distance :math:`d_s` of the single ramp :math:`\omega_0 \to \omega_1` (the set
of distances reachable by time :math:`\tau` is an interval containing :math:`d_s`). So the
fastest of the targets :math:`\theta_1 + 2\pi k` is one of the two that bracket
:math:`\theta_0 + d_s` -- which, with a large :math:`\omega_0`, can be many turns away.

Stretching (beyond the paper, whose future work asks to synchronise rotation with
translation) is described in :meth:`RotationProfile.stretched`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._validation import as_array, describe, finite_float, positive_float
from ..errors import InvalidInputError

__all__ = ["RotationProfile", "rotation_profile"]

_TWO_PI = 2.0 * math.pi

_EPS = float(np.finfo(np.float64).eps)
# Gate for closed-form candidates: at a switch between structures (peak rate exactly at
# the limit, target exactly at a stopping distance) two closed forms meet and a phase
# time may come out negative by rounding; it is clamped to 0 if within this relative
# slack. Generous on purpose: every candidate is then integrated and must hit.
_GATE_TOL = 1e-9
# A candidate hits when integrating it lands on the target distance and rates within
# this relative slack of the magnitudes involved (phase distances, rate^2 / accel): a
# few dozen ulps, so accepted profiles end on the target to rounding.
_HIT_TOL = 64.0 * _EPS
# A requested duration this far below the minimum (relative) is taken as the minimum:
# callers compute it with their own rounding.
_DURATION_TOL = 1e-12


class RotationProfile:
    r"""A rotation profile: piecewise-constant angular acceleration over local time.

    Phase ``i`` starts at ``phase_starts[i]`` with angle ``phase_angles[i]`` and rate
    ``phase_rates[i]`` and has constant acceleration ``phase_accels[i]``. The last entry is
    the terminal phase, starting at :attr:`duration` with zero acceleration and the final
    rate, so for ``t > duration`` the angle moves on linearly at :attr:`final_rate` (it
    holds when that is zero). Times ``t < 0`` are clamped to 0.

    Instances are immutable. Build them with :func:`rotation_profile` or
    :meth:`stretched`; the constructor only checks that the arrays are consistent.

    Parameters
    ----------
    phase_starts, phase_accels, phase_angles, phase_rates : array_like, shape (n,)
        Phase start times [s] (starting at 0, non-decreasing), accelerations [rad/s^2],
        angles [rad] and rates [rad/s] at each phase start.
    max_rate : float
        Rate limit [rad/s] the profile was planned with.
    max_accel : float
        Acceleration limit [rad/s^2] the profile was planned with.
    """

    __slots__ = ("_accels", "_angles", "_max_accel", "_max_rate", "_rates", "_starts")
    _starts: np.ndarray
    _accels: np.ndarray
    _angles: np.ndarray
    _rates: np.ndarray
    _max_rate: float
    _max_accel: float

    def __init__(
        self,
        phase_starts: Any,
        phase_accels: Any,
        phase_angles: Any,
        phase_rates: Any,
        *,
        max_rate: float,
        max_accel: float,
    ) -> None:
        arrays = {}
        for name, value in (
            ("phase_starts", phase_starts),
            ("phase_accels", phase_accels),
            ("phase_angles", phase_angles),
            ("phase_rates", phase_rates),
        ):
            arr = np.array(as_array(value, name), dtype=np.float64)  # private copy
            if arr.ndim != 1 or arr.size == 0:
                raise InvalidInputError(f"{name}: expected a non-empty 1-D array, got shape {arr.shape}")
            arr.setflags(write=False)
            arrays[name] = arr
        n = arrays["phase_starts"].size
        for name, arr in arrays.items():
            if arr.size != n:
                raise InvalidInputError(f"{name}: expected {n} entries like phase_starts, got {arr.size}")
        starts = arrays["phase_starts"]
        if starts[0] != 0.0 or np.any(np.diff(starts) < 0.0):
            raise InvalidInputError(
                f"phase_starts: expected non-decreasing times starting at 0, got {describe(starts)}"
            )
        object.__setattr__(self, "_starts", starts)
        object.__setattr__(self, "_accels", arrays["phase_accels"])
        object.__setattr__(self, "_angles", arrays["phase_angles"])
        object.__setattr__(self, "_rates", arrays["phase_rates"])
        object.__setattr__(self, "_max_rate", positive_float(max_rate, "max_rate"))
        object.__setattr__(self, "_max_accel", positive_float(max_accel, "max_accel"))

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"RotationProfile is immutable; cannot set {name!r}")

    # -- the stored phases ---------------------------------------------------------------
    @property
    def phase_starts(self) -> np.ndarray:
        """Phase start times [s], shape (n,); the last one equals :attr:`duration`."""
        return self._starts

    @property
    def phase_accels(self) -> np.ndarray:
        """Constant acceleration of each phase [rad/s^2], shape (n,); the last is 0."""
        return self._accels

    @property
    def phase_angles(self) -> np.ndarray:
        """Angle at each phase start [rad], shape (n,)."""
        return self._angles

    @property
    def phase_rates(self) -> np.ndarray:
        """Rate at each phase start [rad/s], shape (n,)."""
        return self._rates

    @property
    def duration(self) -> float:
        """Time [s] at which the target angle and final rate are reached."""
        return float(self._starts[-1])

    @property
    def start_angle(self) -> float:
        """Angle at ``t = 0`` [rad]."""
        return float(self._angles[0])

    @property
    def start_rate(self) -> float:
        """Rate at ``t = 0`` [rad/s]."""
        return float(self._rates[0])

    @property
    def final_angle(self) -> float:
        """Angle reached at :attr:`duration` [rad]: the unwrapped target ``theta1 + 2*pi*k``."""
        return float(self._angles[-1])

    @property
    def final_rate(self) -> float:
        """Rate reached at :attr:`duration` [rad/s] (``omega1``)."""
        return float(self._rates[-1])

    @property
    def max_rate(self) -> float:
        """Rate limit [rad/s] the profile respects (after slowing down from ``omega0``)."""
        return self._max_rate

    @property
    def max_accel(self) -> float:
        """Acceleration limit [rad/s^2] the profile respects."""
        return self._max_accel

    # -- evaluation ----------------------------------------------------------------------
    def _locate(self, t: Any) -> tuple[bool, np.ndarray, np.ndarray]:
        arr = as_array(t, "t")
        tc = np.maximum(arr, 0.0)
        idx = np.searchsorted(self._starts, tc, side="right") - 1
        return arr.ndim == 0, idx, tc - self._starts[idx]

    def _segment(self, t: float) -> tuple[int, float]:
        """Phase index and time into it for one finite local time (the control loop's
        case: the same arithmetic as :meth:`_locate`, without arrays)."""
        tc = max(t, 0.0)
        i = int(np.searchsorted(self._starts, tc, side="right")) - 1
        return i, tc - float(self._starts[i])

    def angle(self, t: Any) -> np.ndarray | float:
        """Angle [rad] at local times ``t`` [s] (any shape; a scalar gives a float)."""
        if type(t) is float and math.isfinite(t):
            i, dt = self._segment(t)
            return float(self._angles[i] + dt * (self._rates[i] + 0.5 * self._accels[i] * dt))
        scalar, idx, dts = self._locate(t)
        out = self._angles[idx] + dts * (self._rates[idx] + 0.5 * self._accels[idx] * dts)
        return float(out) if scalar else out

    def rate(self, t: Any) -> np.ndarray | float:
        """Angular rate [rad/s] at local times ``t`` [s] (any shape; a scalar gives a float)."""
        if type(t) is float and math.isfinite(t):
            i, dt = self._segment(t)
            return float(self._rates[i] + self._accels[i] * dt)
        scalar, idx, dts = self._locate(t)
        out = self._rates[idx] + self._accels[idx] * dts
        return float(out) if scalar else out

    def accel(self, t: Any) -> np.ndarray | float:
        """Angular acceleration [rad/s^2] at local times ``t`` [s] (right-continuous at switches)."""
        scalar, i, _ = self._locate(t)
        out = self._accels[i]
        return float(out) if scalar else out

    # -- synchronisation -----------------------------------------------------------------
    def stretched(self, duration: Any) -> RotationProfile:
        r"""The same manoeuvre slowed down to arrive at exactly ``duration``.

        Goes from the same start state to the same :attr:`final_angle` and
        :attr:`final_rate` within the same limits, arriving at ``duration`` instead of as
        early as possible -- for synchronising the heading with a translation that takes
        longer (the paper's future work; its implementation instead squeezed the rotation
        onto the translation's timestamps and broke its own limits).

        Parameters
        ----------
        duration : float
            Requested arrival time :math:`T` [s], at least the minimum time between the
            profile's start and end states (its :attr:`duration` unless it was itself
            stretched, so a stretched profile can be retimed shorter again).

        Returns
        -------
        RotationProfile
            Ramp :math:`\omega_0 \to \omega_c` at full acceleration, cruise at
            :math:`\omega_c`, ramp :math:`\omega_c \to \omega_1` at full acceleration, with
            the cruise rate :math:`\omega_c \in [-\omega_{max}, \omega_{max}]` chosen in
            closed form so that the whole lasts :math:`T` and covers the distance. This
            covers the start rate pointing towards the target (a lower cruise rate),
            away from it (a longer or deeper reversal) and above ``max_rate`` (slow down
            first, then cruise lower). ``stretched(self.duration)`` returns ``self``.

        Raises
        ------
        InvalidInputError
            If ``duration`` is not finite or is shorter than the minimum time.

        Notes
        -----
        For a fixed :math:`T` the distance covered by that trapezoid is continuous and
        non-decreasing in :math:`\omega_c` (its derivative is the cruise time), and its
        extremes are the largest and smallest distances reachable at :math:`T` with
        final rate :math:`\omega_1`. So the profile exists exactly when the distance lies
        between them, and :math:`\omega_c` is the root of a quadratic (or linear) equation
        on one of three pieces.

        With :math:`\omega_1 = 0` (the usual case) that interval only grows with
        :math:`T`, so every :math:`T` above the minimum is met exactly, by a genuinely
        slower motion rather than arriving early and holding.

        With :math:`\omega_0` and :math:`\omega_1` of the same sign some durations cannot
        be met at all: keeping the final rate forces a minimum distance per unit time
        (e.g. starting and ending at 1 rad/s, 0.5 rad cannot take 1 s). Then the
        profile returned is the one with the **smallest achievable duration above the
        request** (it slows down or reverses further), so ``result.duration`` exceeds
        ``duration``; compare the two to detect it. This never happens when
        ``omega1 == 0`` or when ``omega0`` and ``omega1`` have opposite signs or one is 0.

        Examples
        --------
        Accelerate, cruise at 1 rad/s and brake takes 3 s; in 4.5 s it cruises at 0.5 rad/s:

        >>> import kinoplan as kp
        >>> prof = kp.rotation_profile(0.0, 0.0, 2.0, max_rate=1.0, max_accel=1.0)
        >>> prof.duration
        3.0
        >>> slow = prof.stretched(4.5)
        >>> slow.duration, slow.final_angle, slow.phase_rates.tolist()
        (4.5, 2.0, [0.0, 0.5, 0.5, 0.0])
        """
        t_req = finite_float(duration, "duration")
        if t_req == self.duration:
            return self
        if t_req < self.duration:
            # Shorter than this (already stretched?) profile: fine down to the minimum time.
            d = self.final_angle - self.start_angle
            t_min, segments = _min_time_segments(d, self.start_rate, self.final_rate, self._max_rate, self._max_accel)
            if t_req < t_min - _DURATION_TOL * max(1.0, t_min):
                raise InvalidInputError(
                    f"duration: expected a time >= the minimum duration {t_min!r} s of this profile, got {t_req!r}"
                )
            if t_req <= t_min:  # the minimum itself, or a caller's rounding of it
                if self.duration <= t_min + _DURATION_TOL * max(1.0, t_min):
                    return self  # already the minimum-time profile
                return _build_profile(
                    self.start_angle,
                    self.start_rate,
                    segments,
                    self.final_angle,
                    self.final_rate,
                    self._max_rate,
                    self._max_accel,
                )
        w = max(abs(self.start_rate), abs(self.final_rate), self._max_rate)
        with np.errstate(over="ignore"):
            worst = max(self._max_accel * t_req * t_req, w * t_req, w * w / self._max_accel)
        if not worst * 2.0**16 < math.inf:
            raise InvalidInputError(
                f"duration: expected a time whose stretched profile float64 can hold (max_accel * duration^2 "
                f"below ~1e303), got {t_req!r}"
            )
        return _stretch(self, t_req)

    def __repr__(self) -> str:
        return (
            f"RotationProfile(duration={self.duration:.6g}, "
            f"start=({self.start_angle:.6g} rad, {self.start_rate:.6g} rad/s), "
            f"final=({self.final_angle:.6g} rad, {self.final_rate:.6g} rad/s), "
            f"phases={self._starts.size - 1}, max_rate={self._max_rate:.6g}, max_accel={self._max_accel:.6g})"
        )


# ---------------------------------------------------------------------------------------
# Public constructor
# ---------------------------------------------------------------------------------------
def rotation_profile(
    theta0: Any,
    omega0: Any,
    theta1: Any,
    *,
    max_rate: Any,
    max_accel: Any,
    omega1: Any = 0.0,
    wrap: bool = True,
    duration: Any = None,
) -> RotationProfile:
    r"""Minimum-time rotation from ``(theta0, omega0)`` to ``(theta1, omega1)``.

    Bang-coast-bang profile of Purwin & D'Andrea (2006), as used for the heading in the
    paper's Sec. III-C: :math:`|\omega| \le` ``max_rate`` and :math:`|\alpha| \le`
    ``max_accel`` throughout, every phase in closed form.

    Parameters
    ----------
    theta0 : float
        Start angle [rad].
    omega0 : float
        Start rate [rad/s]. May point away from the target and may exceed ``max_rate``;
        then the profile first slows down at ``max_accel`` and stays within ``max_rate``
        from then on.
    theta1 : float
        Target angle [rad].
    max_rate : float
        Rate limit [rad/s], > 0.
    max_accel : float
        Acceleration limit [rad/s^2], > 0.
    omega1 : float, optional
        Final rate [rad/s], ``|omega1| <= max_rate``. Default 0 (arrive and hold).
    wrap : bool, optional
        If True (default) the target is ``theta1`` modulo :math:`2\pi`: of the targets
        ``theta1 + 2*pi*k`` the fastest to reach is taken (not necessarily the nearest,
        e.g. when spinning fast towards the long way round); an exact tie (half a turn
        from rest) goes the positive way. If False the target is exactly ``theta1``.
    duration : float, optional
        If given, the result is ``rotation_profile(...).stretched(duration)``: the same
        target reached at exactly ``duration`` [s] (see :meth:`RotationProfile.stretched`
        for the durations that cannot be met exactly when ``omega1 != 0``).

    Returns
    -------
    RotationProfile
        ``prof.duration`` is the minimum time [s]; ``prof.angle(t)``, ``prof.rate(t)``
        and ``prof.accel(t)`` evaluate it at local times ``t`` of any shape.
        ``prof.final_angle`` is the unwrapped target reached.

    Raises
    ------
    InvalidInputError
        For a non-finite input, ``max_rate <= 0``, ``max_accel <= 0``,
        ``|omega1| > max_rate``, or a ``duration`` below the minimum time.

    Notes
    -----
    The candidates and why the fastest of them is the optimum are described in the
    module docstring of :mod:`kinoplan.dynamics.rotation`. The paper's Table (Sec. IV-A):
    from -2.3 rad at 1 rad/s to 0 rad takes 4.6 s, 2.8 s and 2.0889 s for limits of
    0.5, 1.0 and 1.5 (rad/s, rad/s^2).

    Examples
    --------
    The paper's case with limits 1.5 rad/s and 1.5 rad/s^2: accelerate, cruise, brake.

    >>> import numpy as np
    >>> import kinoplan as kp
    >>> prof = kp.rotation_profile(-2.3, 1.0, 0.0, max_rate=1.5, max_accel=1.5)
    >>> round(prof.duration, 4)
    2.0889
    >>> prof.phase_accels.tolist()
    [1.5, 0.0, -1.5, 0.0]
    >>> prof.angle(np.array([[0.0], [prof.duration]])).round(6).tolist()  # shape (2, 1) in, (2, 1) out
    [[-2.3], [0.0]]
    >>> prof.rate(10.0), prof.accel(-1.0)  # holds after arrival; t < 0 clamps to the start
    (0.0, 1.5)

    Spinning fast, the long way round is quicker than reversing:

    >>> fast = kp.rotation_profile(0.0, 3.0, -0.5, max_rate=3.0, max_accel=1.0)
    >>> round(fast.final_angle, 4), round(fast.duration, 4)
    (5.7832, 3.4277)
    """
    th0 = finite_float(theta0, "theta0")
    w0 = finite_float(omega0, "omega0")
    th1 = finite_float(theta1, "theta1")
    vmax = positive_float(max_rate, "max_rate")
    acc = positive_float(max_accel, "max_accel")
    w1 = finite_float(omega1, "omega1")
    if abs(w1) > vmax:
        raise InvalidInputError(f"omega1: expected |omega1| <= max_rate = {vmax!r} rad/s, got {w1!r}")
    if not isinstance(wrap, (bool, np.bool_)):
        raise InvalidInputError(f"wrap: expected True or False, got {describe(wrap)}")
    _check_range(th0, w0, th1, w1, vmax, acc)

    best: tuple[tuple[float, float], float, Any] | None = None
    for target in _candidate_targets(th0, w0, th1, w1, acc, bool(wrap)):
        total, segments = _min_time_segments(target - th0, w0, w1, vmax, acc)
        key = (total, th0 - target)  # exact ties (e.g. half a turn from rest): the positive way
        if best is None or key < best[0]:
            best = (key, target, segments)
    assert best is not None  # _candidate_targets always yields the target itself
    _, target, segments = best
    prof = _build_profile(th0, w0, segments, target, w1, vmax, acc)
    if not (np.all(np.isfinite(prof.phase_starts)) and np.all(np.isfinite(prof.phase_angles))):  # pragma: no cover
        raise InvalidInputError(  # _check_range leaves head room; this only guards it
            f"theta0, omega0, theta1: expected a rotation float64 can hold, got {th0!r}, {w0!r}, {th1!r} "
            f"with max_rate={vmax!r}, max_accel={acc!r}"
        )
    if duration is not None:
        prof = prof.stretched(duration)
    return prof


def _check_range(th0: float, w0: float, th1: float, w1: float, vmax: float, acc: float) -> None:
    """Refuse inputs whose profile float64 cannot hold (times, angles or squared rates overflow).

    The closed forms square rates and multiply ``max_accel`` by angles; a bound on each with
    a factor 2^16 of head room keeps every intermediate finite, so an accepted input never
    yields inf or NaN. Any rotation a robot can make is far inside it.
    """
    w = max(abs(w0), abs(w1), vmax)
    span = abs(th0) + abs(th1) + 4.0 * _TWO_PI
    with np.errstate(over="ignore"):
        terms = np.array([w * w / acc, span, acc * (span + w * w / acc), w / acc], dtype=np.float64)
        t_total = (span + terms[0]) / vmax + 2.0 * terms[3]
        worst = max(float(terms.max()), t_total, w * t_total)
    if not worst * 2.0**16 < math.inf:
        raise InvalidInputError(
            f"theta0, omega0, theta1: expected a rotation float64 can hold (times, angles and squared rates "
            f"below ~1e303), got theta0={th0!r}, omega0={w0!r}, theta1={th1!r} with max_rate={vmax!r}, "
            f"max_accel={acc!r} (duration ~{t_total:.3g} s)"
        )


# ---------------------------------------------------------------------------------------
# Kernels (trusted arguments)
# ---------------------------------------------------------------------------------------
# A segment is (duration [s], acceleration [rad/s^2], rate at its start [rad/s]). Rates at
# phase starts are stored exactly (e.g. exactly max_rate while cruising) rather than
# integrated, so limits hold to the last bit.
Segment = tuple[float, float, float]


def _candidate_targets(th0: float, w0: float, th1: float, w1: float, acc: float, wrap: bool) -> list[float]:
    """Targets worth trying: ``theta1`` alone, or the ``theta1 + 2*pi*k`` around the stopping point."""
    if not wrap:
        return [th1]
    # Distance of the single ramp w0 -> w1: the minimum of the quasi-convex T(d).
    d_stop = abs(w1 - w0) * (w0 + w1) / (2.0 * acc)
    k0 = math.floor((th0 + d_stop - th1) / _TWO_PI)
    # k0 and k0 + 1 bracket the stopping point and suffice; the outer two guard rounding.
    return [th1 + _TWO_PI * k for k in range(k0 - 1, k0 + 3)]


def _min_time_segments(d: float, w0: float, w1: float, vmax: float, acc: float) -> tuple[float, list[Segment]]:
    """Fastest bang-coast-bang rate profile covering ``d`` from rate ``w0`` to ``w1``.

    Candidates come from the closed forms with phase times clamped at 0 when they are
    negative only by rounding; each is then integrated and kept only if it really ends at
    ``(d, w1)`` (Ruckig's check), so a clamp never hides a wrong structure.
    """
    half_sq = 0.5 * (w0 * w0 + w1 * w1)
    candidates: list[tuple[float, list[Segment]]] = []

    # A single ramp w0 -> w1. Also a degenerate two-ramp case, but explicit it survives
    # rates so small that their squares underflow.
    ramp = abs(w1 - w0) / acc
    candidates.append((ramp, [(ramp, math.copysign(acc, w1 - w0), w0)]))

    # Two ramps through a peak vp: s*a, then -s*a. Area: vp^2 = s*a*d + (w0^2 + w1^2)/2.
    for s in (1.0, -1.0):
        rad = s * acc * d + half_sq
        if rad < -_GATE_TOL * (abs(acc * d) + half_sq):
            continue
        num0 = s * acc * d + 0.5 * (w1 - w0) * (w1 + w0)  # vp^2 - w0^2
        num1 = s * acc * d + 0.5 * (w0 - w1) * (w0 + w1)  # vp^2 - w1^2
        root = math.sqrt(max(rad, 0.0))
        for vp in (root, -root):
            if abs(vp) > vmax:
                continue  # would exceed the rate limit; the cruise candidates cover this
            # vp - w = (vp^2 - w^2) / (vp + w) when vp and w share a sign: the plain
            # difference would cancel (e.g. a small correction at full speed).
            dv0 = num0 / (vp + w0) if vp * w0 > 0.0 else vp - w0
            dv1 = num1 / (vp + w1) if vp * w1 > 0.0 else vp - w1
            tol_v = _GATE_TOL * (abs(vp) + abs(w0) + abs(w1))
            if s * dv0 < -tol_v or s * dv1 < -tol_v:
                continue
            t1 = max(s * dv0, 0.0) / acc
            t2 = max(s * dv1, 0.0) / acc
            candidates.append((t1 + t2, [(t1, s * acc, w0), (t2, -s * acc, vp)]))

    # Ramp to a cruise rate vc = +-vmax, cruise, ramp to w1; the cruise time is linear in d.
    for vc in (vmax, -vmax):
        t1 = abs(vc - w0) / acc
        t3 = abs(w1 - vc) / acc
        tc = (d - 0.5 * (w0 + vc) * t1 - 0.5 * (vc + w1) * t3) / vc
        if tc < -_GATE_TOL * (t1 + t3 + abs(d) / vmax):
            continue
        tc = max(tc, 0.0)
        segments = [(t1, math.copysign(acc, vc - w0), w0), (tc, 0.0, vc), (t3, math.copysign(acc, w1 - vc), vc)]
        candidates.append((t1 + tc + t3, segments))

    best = None
    for total, segments in candidates:
        miss = _miss(segments, d, w1, acc)
        if miss <= 1.0 and (best is None or total < best[0]):
            best = (total, segments)
    if best is None:  # pragma: no cover - the candidates cover every finite d (module docstring)
        best = min(candidates, key=lambda cand: _miss(cand[1], d, w1, acc))
    return best


def _miss(segments: list[Segment], d: float, w1: float, acc: float) -> float:
    """How far integrating ``segments`` lands from ``(d, w1)``, in units of rounding slack (<= 1 is a hit)."""
    dist, dist_scale, rate_scale = 0.0, abs(d), abs(w1)
    rate_miss = 0.0
    for i, (dur, accel, rate) in enumerate(segments):
        step = dur * (rate + 0.5 * accel * dur)
        dist += step
        end_rate = rate + accel * dur
        next_rate = segments[i + 1][2] if i + 1 < len(segments) else w1
        rate_miss = max(rate_miss, abs(end_rate - next_rate))
        dist_scale += abs(step) + rate * rate / acc
        rate_scale = max(rate_scale, abs(rate), abs(end_rate))
    tol_d = _HIT_TOL * dist_scale
    tol_v = _HIT_TOL * rate_scale
    return max(
        abs(dist - d) / tol_d if tol_d > 0.0 else (0.0 if dist == d else math.inf),
        rate_miss / tol_v if tol_v > 0.0 else (0.0 if rate_miss == 0.0 else math.inf),
    )


def _build_profile(
    th0: float,
    w0: float,
    segments: list[Segment],
    target: float,
    w1: float,
    vmax: float,
    acc: float,
    end_time: float | None = None,
) -> RotationProfile:
    """Integrate segments into phase arrays; the terminal phase is exactly (target, w1).

    Zero-length segments are dropped, except that a start state differing from the end
    (by rounding) is kept as a zero-length first phase so that start_angle/start_rate are
    the inputs. With ``end_time`` the phase starts are capped at it and the profile ends
    exactly then (absorbing rounding in the phase times).
    """
    segments = [seg for seg in segments if seg[0] > 0.0]
    if not segments and (th0 != target or w0 != w1):
        segments = [(0.0, 0.0, w0)]
    durations = np.array([seg[0] for seg in segments], dtype=np.float64)
    starts = np.concatenate(([0.0], np.cumsum(durations)))
    if end_time is not None:
        starts = np.minimum(starts, end_time)
        starts[-1] = end_time
        durations = np.diff(starts)
    accels = np.array([seg[1] for seg in segments] + [0.0], dtype=np.float64)
    rates = np.array([seg[2] for seg in segments] + [w1], dtype=np.float64)
    if rates.size > 1:
        # A dropped first segment changed the rate by at most rounding; start exactly at w0.
        rates[0] = w0
    steps = durations * (rates[:-1] + 0.5 * accels[:-1] * durations)
    angles = np.concatenate(([th0], th0 + np.cumsum(steps)))
    # The closed forms put the end on the target up to rounding; store it exactly so that
    # final_angle is theta1 + 2*pi*k to the last bit (the jump is a few ulps).
    angles[-1] = target
    return RotationProfile(starts, accels, angles, rates, max_rate=vmax, max_accel=acc)


def _trapezoid_distance(vc: float, w0: float, w1: float, acc: float, total: float) -> float:
    """Distance of: ramp w0 -> vc at full accel, cruise at vc, ramp vc -> w1, lasting ``total``."""
    t1 = abs(vc - w0) / acc
    t3 = abs(w1 - vc) / acc
    return 0.5 * (w0 + vc) * t1 + vc * (total - t1 - t3) + 0.5 * (vc + w1) * t3


def _smaller_root(b: float, c: float) -> float:
    """Smaller root of x^2 - b x + c = 0 (discriminant clamped at 0), without cancellation."""
    sq = math.sqrt(max(b * b - 4.0 * c, 0.0))
    if b > 0.0:
        big = 0.5 * (b + sq)
        return c / big
    return 0.5 * (b - sq)


def _cruise_rate(
    d: float, w0: float, w1: float, vmax: float, acc: float, total: float, angle_scale: float = 0.0
) -> tuple[float, int]:
    """Cruise rate of the trapezoid lasting ``total`` that covers ``d``.

    Returns ``(vc, status)`` with status 0 when it exists, -1 when ``d`` is below the
    reachable interval at ``total`` and +1 when above (then ``vc`` is the nearest end).
    ``angle_scale`` (the absolute angles ``d`` was computed from) widens the rounding slack.
    """
    # A minimum time may undercut |w1 - w0| / a by rounding; the bounds need at least that.
    total = max(total, abs(w1 - w0) / acc)
    lo = max(0.5 * (w0 + w1 - acc * total), -vmax)  # tc >= 0 bounds the cruise rate...
    hi = min(0.5 * (w0 + w1 + acc * total), vmax)  # ...and so does the rate limit
    lo = min(lo, hi)
    d_lo = _trapezoid_distance(lo, w0, w1, acc, total)
    d_hi = _trapezoid_distance(hi, w0, w1, acc, total)
    # Rounding slack: the magnitudes _miss uses (so that a minimum time accepted there is
    # accepted here at T_min), plus a few ulps of the absolute angles.
    v_scale = max(abs(w0), vmax)
    tol_d = 4.0 * _HIT_TOL * (abs(d) + v_scale * total + v_scale * v_scale / acc) + 8.0 * _EPS * angle_scale
    if d < d_lo - tol_d:
        return lo, -1
    if d > d_hi + tol_d:
        return hi, 1
    # The distance is piecewise quadratic in vc with pieces split at min/max(w0, w1):
    # below both, d = vc^2/a + vc (T - (w0+w1)/a) + (w0^2+w1^2)/(2a); between them it is
    # linear; above both, d = -vc^2/a + vc (T + (w0+w1)/a) - (w0^2+w1^2)/(2a).
    m, big_m = min(w0, w1), max(w0, w1)
    mc, mc_big = min(max(m, lo), hi), min(max(big_m, lo), hi)
    half_sq = 0.5 * (w0 * w0 + w1 * w1)
    if d <= _trapezoid_distance(mc, w0, w1, acc, total):
        if mc <= lo:
            return lo, 0
        # vc^2 + B vc + C = 0 with B = aT - w0 - w1, C = half_sq - a d; the larger root is
        # minus the smaller root of x^2 - B x + C (x = -vc).
        vc = -_smaller_root(acc * total - w0 - w1, half_sq - acc * d)
    elif d <= _trapezoid_distance(mc_big, w0, w1, acc, total):
        t_mid = total - (big_m - m) / acc
        if t_mid <= 0.0:
            return mc, 0
        d_single = 0.5 * (w0 + w1) * (big_m - m) / acc
        vc = (d - d_single) / t_mid
    else:
        if mc_big >= hi:
            return hi, 0
        # vc^2 - B vc + C = 0 with B = aT + w0 + w1, C = half_sq + a d; the smaller root.
        vc = _smaller_root(acc * total + w0 + w1, half_sq + acc * d)
    return min(max(vc, lo), hi), 0


def _earliest_feasible(d: float, w0: float, w1: float, vmax: float, acc: float, side: int) -> float:
    """Earliest time after which ``d`` is reachable again, when it fell out of the interval.

    ``side = -1``: ``d`` is below the smallest reachable distance, which happens only when
    both rates are positive and the smallest distance first grows; find where it comes
    back down to ``d`` (peak rate ``-sqrt(...)`` of the lower triangle, or cruising at
    ``-vmax``). ``side = +1`` is the mirror image.
    """
    half_sq = 0.5 * (w0 * w0 + w1 * w1)
    # Mirror side +1 onto side -1: negate d and both rates.
    if side > 0:
        d, w0, w1 = -d, -w0, -w1
    v_low = -math.sqrt(max(half_sq - acc * d, 0.0))
    if v_low >= -vmax:
        return (w0 + w1 - 2.0 * v_low) / acc
    t_corner = (w0 + w1 + 2.0 * vmax) / acc
    d_corner = half_sq / acc - vmax * vmax / acc
    return t_corner + (d_corner - d) / vmax


def _stretch(prof: RotationProfile, total: float) -> RotationProfile:
    """The trapezoid of :meth:`RotationProfile.stretched`, without the shortcut for ``T_min``."""
    th0, w0, w1 = prof.start_angle, prof.start_rate, prof.final_rate
    target, vmax, acc = prof.final_angle, prof.max_rate, prof.max_accel
    d = target - th0
    scale = abs(th0) + abs(target)
    vc, status = _cruise_rate(d, w0, w1, vmax, acc, total, scale)
    if status != 0:
        total = max(_earliest_feasible(d, w0, w1, vmax, acc, status), total)
        vc, _ = _cruise_rate(d, w0, w1, vmax, acc, total, scale)
    t1 = abs(vc - w0) / acc
    t3 = abs(w1 - vc) / acc
    tc = max(total - t1 - t3, 0.0)
    segments = [(t1, math.copysign(acc, vc - w0), w0), (tc, 0.0, vc), (t3, math.copysign(acc, w1 - vc), vc)]
    return _build_profile(th0, w0, segments, target, w1, vmax, acc, end_time=total)
