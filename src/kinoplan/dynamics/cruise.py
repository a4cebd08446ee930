"""Straight-line accelerate, cruise, brake: the time-optimal profile under norm limits.

Under ``|v| <= v_max`` and ``|u| <= a_max`` a single cubic edge from rest to rest takes
at least ``1.5 d / v_max`` (its peak speed falls at mid-edge), while accelerating at
``a_max``, cruising at ``v_max`` and braking at ``a_max`` takes ``d / v_max + v_max /
a_max`` (``2 sqrt(d / a_max)`` when ``v_max`` is never reached). Each of those phases is
itself a cubic (with ``c3 = 0``) and exactly the fitted edge between its end states
(:func:`kinoplan.dynamics.limits.fit_duration`), so the profile's knots make good seeds
for the planner (``kp.plan(..., previous=profile)``): re-fitted, they give the same
profile back (from rest: accelerating to ``(v^2 / 2a, v)`` fits at ``v / a``, cruising
over ``d`` at ``v`` fits at ``d / v``).
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import as_states, as_vec2, finite_float, positive_float
from ..errors import InvalidInputError
from ..trajectory import Trajectory

__all__ = ["cruise_profile"]


def _turn_cruise_brake(p0, v0, goal, v_max: float, a_max: float):
    """Edges ``(duration, c)`` of: constant acceleration ``a_max`` from ``v0`` to ``vp u``,
    cruise at ``vp u``, braking at ``a_max`` along ``-u`` to rest at ``goal``, where the
    direction ``u`` points from the end of the first phase to the goal (a fixed point,
    found by iteration) and ``vp = min(v_max, the triangle's peak)``. ``None`` when the
    iteration does not settle (the start cannot turn onto a line to the goal in time)."""
    delta = goal - p0
    d = float(np.hypot(*delta))
    u = delta / d if d > 0.0 else v0 / float(np.hypot(*v0))
    x = min(v_max * v_max, a_max * d)  # vp^2 (exact from rest), damped towards min(v_max^2, 2 a_max D)
    for _ in range(200):
        vp = math.sqrt(x)
        t1 = float(np.hypot(*(vp * u - v0))) / a_max
        p1 = p0 + 0.5 * (v0 + vp * u) * t1
        e = goal - p1
        D = float(np.hypot(*e))
        if D == 0.0:
            return None
        u_new = e / D
        x_new = 0.5 * (x + min(v_max * v_max, 2.0 * a_max * D))
        done = float(np.max(np.abs(u_new - u))) <= 1e-13 and abs(x_new - x) <= 1e-13 * x
        u, x = u_new, x_new
        if done:
            break
    else:
        return None
    vp = math.sqrt(x)
    t1 = float(np.hypot(*(vp * u - v0))) / a_max
    p1 = p0 + 0.5 * (v0 + vp * u) * t1
    D = float(np.hypot(*(goal - p1)))
    cruise = D - vp * vp / (2.0 * a_max)
    if cruise < -1e-9 * max(1.0, D):
        return None
    edges = []
    if t1 > 0.0:
        edges.append((t1, _edge(p0, v0, (vp * u - v0) / t1)))
    if cruise > 1e-12 * D:
        edges.append((cruise / vp, _edge(p1, vp * u, np.zeros(2))))
    t3 = vp / a_max
    # The braking edge is written backwards from the goal, so the profile ends exactly there.
    c = _edge(goal - 0.5 * vp * u * t3, vp * u, -a_max * u)
    edges.append((t3, c))
    return edges


def _edge(p, v, a) -> np.ndarray:
    """The constant-acceleration edge (2, 4): position ``p``, velocity ``v``, input ``a``."""
    c = np.zeros((2, 4))
    c[:, 0] = p
    c[:, 1] = v
    c[:, 2] = 0.5 * a
    return c


def cruise_profile(start, goal, max_speed: float, max_accel: float, *, t0: float = 0.0) -> Trajectory:
    """The straight-line accelerate / cruise / brake trajectory from ``start`` to rest at ``goal``.

    Parameters
    ----------
    start : array_like, shape (4,) or (2,)
        Start state ``[x, y, vx, vy]`` [m, m/s], or a position (at rest).
    goal : array_like, shape (4,) or (2,)
        Goal position, or a state at rest (a non-zero goal velocity is refused).
    max_speed, max_accel : float
        Norm limits ``|v| <= max_speed`` [m/s], ``|u| <= max_accel`` [m/s²].
    t0 : float, keyword-only
        Absolute time [s] of the start.

    Returns
    -------
    Trajectory
        From rest, the minimum-time motion along the line under the limits: constant
        acceleration ``max_accel`` up to ``max_speed`` (or to the peak of a triangle on a
        short line), cruise, constant braking ``max_accel`` to rest at the goal; every
        phase is one exact edge with ``c3 = 0``. From a moving start the first phase
        turns the velocity: a constant acceleration of norm ``max_accel`` takes ``v0`` to
        the cruise velocity along the line from where that phase ends to the goal (found
        as a fixed point), so a velocity across the line is removed while speeding up,
        and the path is straight from then on (not a minimum-time turn under a norm
        limit, which would rotate the acceleration, but close to it). Speeds stay within
        ``max(max_speed, |v0|)``: a start above ``max_speed`` slows down to it in that
        phase. When no such turn reaches the goal's line in time (a start too fast to
        stop short of the goal, or heading away), the profile brakes to rest along its
        velocity first and then goes rest to rest.

    Examples
    --------
    >>> from kinoplan.dynamics import cruise_profile
    >>> prof = cruise_profile([0, 0, 0, 0], [9, 0], max_speed=3.0, max_accel=3.0)
    >>> prof.n_edges, round(prof.duration, 12)  # 1 s up, 2 s at 3 m/s, 1 s down
    (3, 4.0)
    >>> prof.max_speed(), prof.max_control()
    (3.0, 3.0)
    """
    start = _point(start, "start")
    goal = _point(goal, "goal")
    if goal[2] != 0.0 or goal[3] != 0.0:
        raise InvalidInputError(f"goal: expected a state at rest (velocity 0), got velocity {goal[2:].tolist()}")
    v_max = positive_float(max_speed, "max_speed")
    a_max = positive_float(max_accel, "max_accel")
    t0 = finite_float(t0, "t0")
    p0, v0 = start[:2], start[2:]
    delta = goal[:2] - p0
    if not np.any(delta != 0.0) and not np.any(v0 != 0.0):
        return Trajectory.hold(start, t0, 0.0)
    edges = _turn_cruise_brake(p0, v0, goal[:2], v_max, a_max)
    if edges is None:
        # Brake to rest along the velocity first, then the rest-to-rest profile.
        speed = float(np.hypot(*v0))
        h = speed / a_max
        stop = p0 + 0.5 * v0 * h
        edges = [(h, _edge(p0, v0, -v0 / h))] + _turn_cruise_brake(stop, np.zeros(2), goal[:2], v_max, a_max)
    knots = t0 + np.concatenate([[0.0], np.cumsum([h for h, _ in edges])])
    return Trajectory._trusted(knots, np.array([c for _, c in edges]))


def _point(value, name: str) -> np.ndarray:
    """A state (4,) or a position (2,) taken as at rest, as a state (4,)."""
    if np.size(value) == 2:
        return np.concatenate([as_vec2(value, name), [0.0, 0.0]])
    arr = as_states(value, name)
    if arr.shape != (4,):
        raise InvalidInputError(f"{name}: expected a state (4,) or a position (2,), got shape {arr.shape}")
    return arr
