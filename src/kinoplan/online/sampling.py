"""A trajectory-sampling planner in the style of the strongest RoboCup Small Size League
teams (a baseline for ``kinoplan bench online``).

Each cycle it tries the direct trajectory to the goal, then a few dozen random
*intermediate destinations*: a two-piece trajectory start -> waypoint -> goal, each piece
the optimal double-integrator edge, checked in time against the moving obstacles. It keeps
the cheapest collision-free candidate, and carries the winning waypoint over to the next
cycle (temporal coherence, so the choice does not flicker). All candidates are steered and
checked in single batched calls.

If no candidate is free of contact, it takes the one whose first contact comes latest,
provided that is at least ``horizon`` seconds away (as SSL planners do: it will replan
long before then), and says so: the reply is ``APPROXIMATE``, not ``SOLVED``. Otherwise
the reply is unsolved and the online loop keeps its last safe reference or brakes.
"""

from __future__ import annotations

import time

import numpy as np

from ..dynamics.double_integrator import solve_tau
from ..planning.config import PlannerConfig
from ..status import ReplyStatus
from ..trajectory import Trajectory, hermite_coeffs
from .protocol import PlanReply, PlanRequest

__all__ = ["SamplingPlanner"]


class SamplingPlanner:
    """Direct trajectory first, then ``n_samples`` random via-points; the best free one wins.

    Parameters
    ----------
    config : PlannerConfig, optional
        Supplies ``r`` (the steering cost weight) and the velocity sampling range.
    rng : seed or Generator
    n_samples : int
        Intermediate destinations per cycle (SSL teams use a few dozen).
    spread : float
        Standard deviation [m] of via-point positions around the straight segment.
    horizon : float
        A candidate whose first contact is at least this far ahead [s] is acceptable
        when none is free of contact.
    """

    name = "sampling"

    def __init__(
        self,
        config: PlannerConfig | None = None,
        rng=None,
        *,
        n_samples: int = 40,
        spread: float = 2.5,
        horizon: float = 1.5,
    ):
        self.config = config or PlannerConfig()
        self.rng = np.random.default_rng(rng)
        self.n_samples = int(n_samples)
        self.spread = float(spread)
        self.horizon = float(horizon)
        self._last_via: np.ndarray | None = None

    def _vias(self, start: np.ndarray, goal: np.ndarray, world, effort: float = 1.0) -> np.ndarray:
        rng, n = self.rng, max(1, round(self.n_samples * effort))
        lam = rng.uniform(0.0, 1.0, n)[:, None]
        base = start[:2] + lam * (goal[:2] - start[:2])
        pos = base + rng.normal(0.0, self.spread, (n, 2))
        half = np.array([world.field.length, world.field.width]) / 2.0 - world.robot_radius
        pos = np.clip(pos, -half, half)
        speed = rng.uniform(0.0, getattr(self.config, "sample_speed", 3.0), n)[:, None]
        ang = rng.uniform(-np.pi, np.pi, n)
        vel = speed * np.column_stack([np.cos(ang), np.sin(ang)])
        vias = np.hstack([pos, vel])
        if self._last_via is not None:
            vias = np.vstack([self._last_via[None], vias])
        return vias

    def __call__(self, request: PlanRequest) -> PlanReply:
        tick = time.perf_counter()
        r = self.config.r
        world, start, goal, t0 = request.world, request.start, request.goal, request.start_time
        vias = self._vias(start, goal, world, request.effort)
        m = vias.shape[0]
        # Candidate 0: direct. Candidates 1..m: start -> via -> goal.
        tau_d, cost_d = solve_tau(start, goal, r)
        tau1, cost1 = solve_tau(start[None], vias, r)
        tau2, cost2 = solve_tau(vias, goal[None], r)
        c_direct = hermite_coeffs(start, goal, tau_d)[None]
        c1 = hermite_coeffs(np.broadcast_to(start, vias.shape), vias, tau1)
        c2 = hermite_coeffs(vias, np.broadcast_to(goal, vias.shape), tau2)
        coeffs = np.concatenate([c_direct, c1, c2])
        starts = np.concatenate([[t0], np.full(m, t0), t0 + tau1])
        durations = np.concatenate([[tau_d], tau1, tau2])
        contact = np.asarray(world.first_contact_edges(coeffs, starts, durations))
        first = np.concatenate([[contact[0]], np.minimum(contact[1 : 1 + m], contact[1 + m :])])
        totals = np.concatenate([[cost_d], cost1 + cost2])
        free = np.isinf(first)
        ms = lambda: (time.perf_counter() - tick) * 1e3  # noqa: E731
        if free.any():
            best, status = int(np.argmin(np.where(free, totals, np.inf))), ReplyStatus.SOLVED
        elif first.max() - t0 >= self.horizon:
            best, status = int(np.argmax(first)), ReplyStatus.APPROXIMATE  # collides, but late
        else:
            self._last_via = None
            return PlanReply(solved=False, status=ReplyStatus.NO_SOLUTION, trajectory=None, compute_ms=ms())
        if best == 0:
            self._last_via = None
            traj = Trajectory._trusted(np.array([t0, t0 + float(tau_d)]), c_direct)
        else:
            i = best - 1
            self._last_via = vias[i].copy()
            knots = np.array([t0, t0 + tau1[i], t0 + tau1[i] + tau2[i]])
            traj = Trajectory._trusted(knots, np.stack([c1[i], c2[i]]))
        if traj.duration == 0.0:
            traj = Trajectory.hold(goal, t0=t0)
        return PlanReply(solved=True, status=status, trajectory=traj, compute_ms=ms(), cost=float(totals[best]))
