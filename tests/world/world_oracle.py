"""Independent slow oracle and random scenario generators for the world tests.

The oracle knows nothing of Bernstein forms or motion pieces: it evaluates the robot's
cubic directly and the obstacles through their reference methods (``position_at``,
``radius_at``) on a dense grid, then refines every near-touching local minimum of every
constraint by golden-section search, so contacts shorter than the grid spacing are found.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import kinoplan as kp
from kinoplan.trajectory import hermite_coeffs

#: Largest grid spacing [s]: 20 000 samples over the longest random edge (3 s). Shorter
#: edges get as many samples as keep this spacing, at least MIN_SAMPLES.
SPACING = 3.0 / 20_000
MIN_SAMPLES = 2_000
#: A penetration deeper than this [m] is a contact the kernel must find; shallower ones
#: are below rounding of the squared-distance polynomial and may go either way.
DEPTH = 1e-9
#: The task's tolerance: a reported contact within 1 ms of the oracle's first contact, or
#: at a time where the robot is within 1 mm of contact.
TIME_TOL = 1e-3
DIST_TOL = 1e-3

_GOLD = (math.sqrt(5.0) - 1.0) / 2.0


def robot_position(c: np.ndarray, t_start: float, t: np.ndarray) -> np.ndarray:
    """Robot centre (..., 2) of cubic edge ``c`` (2, 4) at absolute times ``t``."""
    s = np.asarray(t, dtype=float)[..., None] - t_start
    return c[:, 0] + s * (c[:, 1] + s * (c[:, 2] + s * c[:, 3]))


def margins(world: kp.World, c: np.ndarray, t_start: float, t: np.ndarray) -> np.ndarray:
    """Signed margins (C, ...) at times ``t``: surface distance to each obstacle, then the
    distances inside the four field lines (``inf`` without a field). ``<= 0``: contact.

    Constant-velocity discs are evaluated together from their attributes (paper:
    ``D'(0) + v t``, radius ``rho + g max(t, 0)``); other models through ``position_at``.
    """
    t = np.asarray(t, dtype=float)
    p = robot_position(c, t_start, t)
    rows = []
    discs = _discs(world)
    if discs is not None:
        p0, v, rho, g, cap = (a.reshape(a.shape[:1] + (1,) * t.ndim + a.shape[1:]) for a in discs)
        gap = np.hypot(
            p[..., 0] - p0[..., 0] - v[..., 0] * t, p[..., 1] - p0[..., 1] - v[..., 1] * t
        )  # (the components apart: a third of the work on (C, ..., 2) arrays)
        rows.append(gap - rho - np.minimum(g * np.maximum(t, 0.0), cap) - world.robot_radius)
    for ob in world.obstacles:
        if not isinstance(ob, kp.MovingCircle):
            gap = np.linalg.norm(p - ob.position_at(t), axis=-1)
            rows.append((gap - ob.radius_at(t) - world.robot_radius)[None])
    if world.field is not None:
        x_min, x_max, y_min, y_max = world.field.bounds
        rows.append(np.stack([x_max - p[..., 0], p[..., 0] - x_min, y_max - p[..., 1], p[..., 1] - y_min]))
    else:
        rows.append(np.full((4, *t.shape), np.inf))
    return np.concatenate(rows)


_LAST_DISCS: list = [None, None]  # (world, its disc arrays): the oracle asks of one world at a time


def _discs(world: kp.World):
    """The constant-velocity discs' positions, velocities (C, 2), radii, growths and growth
    limits (C,) of ``world``, or None without any."""
    if _LAST_DISCS[0] is not world:
        circles = [ob for ob in world.obstacles if isinstance(ob, kp.MovingCircle)]
        arrays = None
        if circles:
            arrays = tuple(
                np.array([getattr(ob, name) for ob in circles], dtype=float)
                for name in ("position", "velocity", "radius", "radius_growth", "growth_limit")
            )
        _LAST_DISCS[:] = [world, arrays]
    return _LAST_DISCS[1]


def margin_at(world: kp.World, c: np.ndarray, t_start: float, t: float) -> float:
    """Smallest margin over all constraints at one time [m]."""
    return float(margins(world, c, t_start, np.array([t])).min())


@dataclass
class OracleResult:
    t_hit: float  # a time with margin <= -DEPTH (the earliest found), or inf
    t_lo: float  # the first contact begins no earlier than this
    min_margin: float  # smallest margin seen (refined) [m]
    t_min: float


def oracle_first_contact(world: kp.World, c, t_start: float, duration: float, n: int | None = None) -> OracleResult:
    """Dense-sampling oracle with local refinement of near-contacts: ``n`` grid samples
    (by default a spacing of at most :data:`SPACING`)."""
    c = np.asarray(c, dtype=float)
    if n is None:
        n = max(MIN_SAMPLES, math.ceil(duration / SPACING) + 1)
    t = t_start + duration * np.linspace(0.0, 1.0, n)
    dt = duration / (n - 1) if duration > 0 else 0.0
    m = margins(world, c, t_start, t)  # (C, n)
    cands_t = []
    cands_m = []
    # Grid points in contact.
    first = np.argmax(m <= -DEPTH, axis=1)
    has = (m <= -DEPTH).any(axis=1)
    for k in np.nonzero(has)[0]:
        cands_t.append(t[first[k]])
        cands_m.append(m[k, first[k]])
    # Local minima close to contact, refined by golden section between the neighbours.
    if n >= 3 and dt > 0:
        inner = (m[:, 1:-1] <= m[:, :-2]) & (m[:, 1:-1] <= m[:, 2:]) & (m[:, 1:-1] < 0.02)
        ks, idx = np.nonzero(inner)
        idx = idx + 1
        if ks.size:
            # Golden section on every minimum at once: the inner points x1 < x2 split
            # [lo, hi] in the golden ratio, so after each step one of them is the next
            # step's other inner point and only one new margin per minimum is needed.
            lo = t[idx - 1].copy()
            hi = t[idx + 1].copy()
            x1 = hi - _GOLD * (hi - lo)
            x2 = lo + _GOLD * (hi - lo)
            f1 = _item_margins(world, c, t_start, ks, x1)
            f2 = _item_margins(world, c, t_start, ks, x2)
            for _ in range(40):
                left = f1 < f2  # the minimum is in [lo, x2]: x1 becomes the upper inner point
                hi = np.where(left, x2, hi)
                lo = np.where(left, lo, x1)
                new = np.where(left, hi - _GOLD * (hi - lo), lo + _GOLD * (hi - lo))
                f_new = _item_margins(world, c, t_start, ks, new)
                x1, x2, f1, f2 = (
                    np.where(left, new, x2),
                    np.where(left, x1, new),
                    np.where(left, f_new, f2),
                    np.where(left, f1, f_new),
                )
            tm = 0.5 * (lo + hi)
            fm = _item_margins(world, c, t_start, ks, tm)
            for tt, ff in zip(tm, fm):
                cands_t.append(tt)
                cands_m.append(ff)
    all_min = float(m.min())
    t_min = float(t[np.unravel_index(np.argmin(m), m.shape)[1]])
    for tt, ff in zip(cands_t, cands_m):
        if ff < all_min:
            all_min, t_min = float(ff), float(tt)
    hits = [tt for tt, ff in zip(cands_t, cands_m) if ff <= -DEPTH]
    if not hits:
        return OracleResult(math.inf, math.inf, all_min, t_min)
    t_hit = float(min(hits))
    return OracleResult(t_hit, max(t_start, t_hit - 2.0 * dt), all_min, t_min)


def _item_margins(world, c, t_start, ks, t):
    full = margins(world, c, t_start, t)  # (C, N)
    return full[ks, np.arange(ks.size)]


def check_reported(world, c, t_start, duration, reported: float, oracle: OracleResult) -> str | None:
    """``None`` if ``reported`` is acceptable against the oracle, else a description."""
    if math.isnan(reported):
        return "NaN reported"
    if oracle.t_hit < math.inf and not reported <= oracle.t_hit + 1e-9:
        return f"missed contact: oracle contact at {oracle.t_hit!r}, reported {reported!r}"
    if reported == math.inf:
        return None
    if not (t_start - 1e-12 <= reported <= t_start + duration + 1e-12):
        return f"reported {reported!r} outside the edge [{t_start}, {t_start + duration}]"
    if oracle.t_hit < math.inf and reported >= oracle.t_lo - TIME_TOL:
        return None
    gap = margin_at(world, c, t_start, reported)
    if gap <= DIST_TOL:
        return None
    return f"spurious contact at {reported!r}: margin {gap:.3g} m, oracle {oracle}"


# ---------------------------------------------------------------------------------------
# Scenario generators
# ---------------------------------------------------------------------------------------


def random_state(rng, n=None, pos=6.0, vel=3.0):
    shape = () if n is None else (n,)
    return np.concatenate([rng.uniform(-pos, pos, (*shape, 2)), rng.uniform(-vel, vel, (*shape, 2))], axis=-1)


def random_edge(rng, pos=6.0, vel=3.0, dur=(0.05, 3.0), t0=(0.0, 3.0)):
    """One cubic edge (2, 4), its start time and duration."""
    x0, x1 = random_state(rng, pos=pos, vel=vel), random_state(rng, pos=pos, vel=vel)
    tau = float(rng.uniform(*dur))
    return hermite_coeffs(x0, x1, tau), float(rng.uniform(*t0)), tau


def random_obstacle(rng, growth=False, speed=3.0):
    r = float(rng.choice([0.0, rng.uniform(0.05, 0.5)], p=[0.1, 0.9]))
    g = float(rng.uniform(0.0, 0.3)) if growth and rng.random() < 0.7 else 0.0
    cap = float(rng.uniform(0.0, 0.6)) if growth and rng.random() < 0.5 else np.inf
    return kp.MovingCircle(rng.uniform(-7, 7, 2), rng.uniform(-speed, speed, 2), r, radius_growth=g, growth_limit=cap)


def random_trajectory_obstacle(rng, growth=False):
    n = int(rng.integers(1, 4))
    states = random_state(rng, n + 1, pos=6.0, vel=2.5)
    times = float(rng.uniform(-1.0, 3.0)) + np.concatenate([[0.0], np.cumsum(rng.uniform(0.1, 1.5, n))])
    g = float(rng.uniform(0.0, 0.2)) if growth and rng.random() < 0.5 else 0.0
    cap = float(rng.uniform(0.0, 0.4)) if growth and rng.random() < 0.5 else np.inf
    return kp.TrajectoryObstacle(
        kp.Trajectory.from_states(states, times), float(rng.uniform(0.1, 0.4)), radius_growth=g, growth_limit=cap
    )


def random_field(rng):
    kind = int(rng.integers(0, 3))
    if kind == 0:
        return None
    if kind == 1:
        return kp.Field.msl()
    return kp.Field(length=float(rng.uniform(6, 14)), width=float(rng.uniform(4, 10)))


def crosser(rng, c, t_start, duration, *, speed=(1.0, 6.0), radius_sum=(0.004, 0.05), robot_radius=0.0):
    """A fast disc that crosses the robot's path at a random time of the edge.

    The miss distance is a random multiple of the radius sum, often within 1e-3 of it
    (grazing from inside or outside), so contacts last a few milliseconds or just fail.
    """
    tc = t_start + duration * float(rng.uniform(0.0, 1.0))
    s = tc - t_start
    pr = c[:, 0] + s * (c[:, 1] + s * (c[:, 2] + s * c[:, 3]))
    vr = c[:, 1] + s * (2.0 * c[:, 2] + 3.0 * s * c[:, 3])
    theta = float(rng.uniform(0, 2 * np.pi))
    u = np.array([np.cos(theta), np.sin(theta)])
    v_rel = float(rng.uniform(*speed)) * u
    vo = vr - v_rel
    rsum = float(rng.uniform(*radius_sum))
    factor = float(rng.choice([0.0, 0.3, 0.9, 0.999, 0.99999, 1.00001, 1.001, 1.1, 2.0]))
    normal = np.array([-u[1], u[0]])
    po = pr + normal * factor * rsum - vo * tc
    return kp.MovingCircle(po, vo, max(rsum - robot_radius, 0.0))


def paper_chord_check(world: kp.World, c, t_start: float, duration: float, chords: int = 10) -> bool:
    """The paper's check: ``chords`` straight segments per edge against obstacle snapshots
    taken at each segment's start (Bourke's segment-circle test). True: collision."""
    ts = t_start + duration * np.linspace(0.0, 1.0, chords + 1)
    p = robot_position(np.asarray(c), t_start, ts)
    for ob in world.obstacles:
        for i in range(chords):
            q = ob.position_at(ts[i])
            r = float(ob.radius_at(ts[i])) + world.robot_radius
            a, b = p[i], p[i + 1]
            ab = b - a
            denom = float(ab @ ab)
            lam = 0.0 if denom == 0 else float(np.clip((q - a) @ ab / denom, 0.0, 1.0))
            if np.linalg.norm(a + lam * ab - q) <= r:
                return True
    return False
