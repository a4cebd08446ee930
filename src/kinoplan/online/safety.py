"""The safety layer: what to drive when no plan solves, and when the reference turns unsafe.

Braking is not safe by itself in traffic: a crossing robot drives into one that stops
in its path, and a chaser catches one that stands still. So when the planner has
nothing, the runtime ranks *evasive candidates* against the newest prediction and drives
the one whose first contact comes latest:

* ``KEEP``: the reference in force;
* ``PARTIAL``: the planner's checked progress towards the goal;
* ``BRAKE``: brake to rest at the robot's deceleration limit;
* ``DODGE``: maximum-acceleration swerves — accelerate towards a velocity of the robot's
  top speed in one of several directions about the current heading (either side,
  diagonally, backwards, straight on), then keep it.

Each is a piecewise polynomial :class:`~kinoplan.Trajectory`, extended at constant
velocity to the horizon, and checked exactly by ``World.first_contact``. Ranking: clear of
the planning prediction (margins and growth) first, then clear of the bare prediction,
then latest first contact; ties keep the order above (progress before swerving).
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics.braking import braking_trajectory
from ..status import Action
from ..trajectory import Trajectory
from ..world.world import World

__all__ = ["Action", "choose", "dodges", "extend"]


def extend(traj: Trajectory, t_until: float) -> Trajectory:
    """``traj`` continued from its end state at constant velocity until ``t_until``."""
    if traj.t_end >= t_until:
        return traj
    return Trajectory.concatenate([traj, Trajectory.hold(traj.end, t0=traj.t_end, duration=t_until - traj.t_end)])


def _accelerate(state: np.ndarray, t0: float, v_target: np.ndarray, max_accel: float, duration: float) -> Trajectory:
    """Constant acceleration ``max_accel`` from ``state`` towards velocity ``v_target``
    until it is reached, then constant velocity, ``duration`` seconds in all."""
    v0 = state[2:]
    dv = v_target - v0
    mag = float(np.hypot(*dv))
    t1 = min(mag / max_accel, duration) if mag > 0.0 else 0.0
    knots = [t0]
    coeffs = []
    if t1 > 0.0:
        a = dv / mag * max_accel
        c = np.zeros((2, 4))
        c[:, 0], c[:, 1], c[:, 2] = state[:2], v0, 0.5 * a
        coeffs.append(c)
        knots.append(t0 + t1)
        p1 = state[:2] + v0 * t1 + 0.5 * a * t1 * t1
        v1 = v0 + a * t1
    else:
        p1, v1 = state[:2], v0
    rest = duration - t1
    if rest > 0.0 or not coeffs:
        c = np.zeros((2, 4))
        c[:, 0], c[:, 1] = p1, v1
        coeffs.append(c)
        knots.append(knots[-1] + max(rest, 0.0))
    return Trajectory._trusted(np.asarray(knots), np.stack(coeffs))


#: Dodge directions relative to the current heading of motion [rad]: either side first,
#: then diagonally forwards and backwards, straight back, straight on.
DODGE_ANGLES = tuple(math.pi * f for f in (0.5, -0.5, 0.25, -0.25, 0.75, -0.75, 1.0, 0.0))


def dodges(
    state: np.ndarray,
    t0: float,
    *,
    max_speed: float,
    max_accel: float,
    duration: float,
    heading: float | None = None,
    speeds=(1.0,),
) -> list[Trajectory]:
    """Maximum-acceleration swerves from ``state`` at ``t0`` (see the module docstring):
    towards a velocity of ``f · max_speed`` in each of :data:`DODGE_ANGLES`, for every
    fraction ``f`` in ``speeds``.

    ``heading`` [rad] is the direction the angles are measured from; by default the
    direction of motion (or +x when standing).
    """
    v = state[2:]
    if heading is None:
        heading = math.atan2(v[1], v[0]) if float(np.hypot(*v)) > 1e-6 else 0.0
    out = []
    for f in speeds:
        for angle in DODGE_ANGLES:
            d = np.array([math.cos(heading + angle), math.sin(heading + angle)])
            out.append(_accelerate(state, t0, f * max_speed * d, max_accel, duration))
    return out


def _sampled_clearance(world: World, traj: Trajectory, step: float = 0.05) -> float:
    """Smallest surface distance to the obstacles at samples ``step`` apart [m] (a
    preference between candidates that all collide, not a safety certificate)."""
    n = max(2, math.ceil(traj.duration / step) + 1)
    ts = np.linspace(traj.t0, traj.t_end, n)
    d = world.surface_distances(traj.state(ts), ts)
    return float(d.min()) if d.size else math.inf


def choose(
    candidates: list[tuple[Action, Trajectory]],
    world_planning: World | list[World],
    world_bare: World | list[World],
    horizon_end: float,
    soon: float = 1.0,
    min_gap: float = 0.05,
) -> tuple[int, float]:
    """Index of the best candidate and its first contact against ``world_bare`` [s or inf].

    Ranking: clear of the planning prediction, then clear of the bare one by at least
    ``min_gap`` [m] (sampled); among those
    that collide, the latest first contact — counted only up to ``soon`` seconds after
    the candidates start, since the robot replans long before a later one — then the
    one that keeps the most clearance (the least penetration, sampled); ties keep the
    candidates' order. Worlds share the candidates' time base (``t = 0`` at the
    observation); either world may be a list with one world per candidate (pursuers
    that chase each candidate, :func:`~kinoplan.online.prediction.pursuer_worlds`).
    """
    m = len(candidates)
    plannings = world_planning if isinstance(world_planning, list) else [world_planning] * m
    bares = world_bare if isinstance(world_bare, list) else [world_bare] * m
    best, best_key, best_contact = 0, None, math.inf
    t_start = min(traj.t0 for _, traj in candidates) if candidates else 0.0
    for i, (_action, traj) in enumerate(candidates):
        probe = extend(traj, horizon_end)
        contact = bares[i].first_contact(probe)
        gap = _sampled_clearance(bares[i], probe)
        clear = math.isinf(contact) and gap >= min_gap  # a razor-thin pass is no pass
        margin_clear = clear and math.isinf(plannings[i].first_contact(probe))
        early = 0.0 if clear else round(min(contact - t_start, soon), 2)
        depth = 0.0 if clear else round(gap, 3)
        key = (margin_clear, clear, early, depth, -i)
        if best_key is None or key > best_key:
            best, best_key, best_contact = i, key, contact
    return best, best_contact


def brake(state: np.ndarray, t0: float, decel: float) -> Trajectory:
    """Brake to rest from ``state`` at ``t0`` at ``decel`` [m/s²]."""
    return braking_trajectory(state, t0=t0, decel=decel)
