"""Planner back ends for the online loop: one small protocol, several implementations.

Every back end answers a :class:`PlanRequest` (a world snapshot whose ``t = 0`` is the
snapshot time, the state the robot will be in at ``start_time``, the goal, the previous
plan) with a :class:`PlanReply`. The online loop, tracker and simulator are the same
for all of them, so comparisons (``kinoplan bench online``) measure the planner alone.

* ``kinoplan``: time-space kinodynamic RRT* (paper Algorithm 1 and beyond).
* ``static-replan``: the same RRT*, but obstacles frozen at their current positions and
  replanned every cycle, as the earlier works the paper cites did.
* ``direct``: the optimal steering trajectory straight to the goal, no obstacles.
* ``sampling``: see :mod:`kinoplan.online.sampling`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import numpy as np

from ..dynamics.double_integrator import DoubleIntegrator
from ..errors import InvalidInputError
from ..planning.config import PlannerConfig
from ..status import ReplyStatus
from ..trajectory import Trajectory
from ..world.obstacles import MovingCircle
from ..world.world import World
from .protocol import Planner, PlanReply, PlanRequest
from .sampling import SamplingPlanner

__all__ = [
    "PLANNERS",
    "DirectPlanner",
    "KinoplanPlanner",
    "PlanReply",
    "PlanRequest",
    "Planner",
    "StaticReplanPlanner",
    "make_planner",
]


class KinoplanPlanner:
    """Time-space kinodynamic RRT* (:func:`kinoplan.plan`) with a persistent seeded rng."""

    name = "kinoplan"

    def __init__(self, config: PlannerConfig | None = None, rng=None, *, keep_tree: bool = False):
        self.config = config or PlannerConfig()
        self.rng = np.random.default_rng(rng)
        self.keep_tree = keep_tree

    def _world(self, request: PlanRequest) -> World:
        return request.world

    def warmup(self) -> None:
        """Load (or compile) the planner's compiled kernels now, not in the first cycle:
        loading holds the GIL for ~0.2 s (~10 s to compile on a cold cache)."""
        # Lazy import: the planner and its compiled loop (~80 ms of import) load with the first plan.
        from ..planning.rrt_star import plan

        world = World(obstacles=(MovingCircle(position=(0.0, 0.0), velocity=(0.5, 0.0), radius=0.5),))
        for start in ([-2.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]):  # a solved and an invalid start
            plan(world, start, [2.0, 0.5, 0.0, 0.0], config=self.config, rng=0)

    def __call__(self, request: PlanRequest) -> PlanReply:
        # Lazy import: the planner and its compiled loop (~80 ms of import) load with the first plan.
        from ..planning.rrt_star import plan
        from ..planning.termination import Termination

        termination = None if request.budget is None else Termination.time(request.budget)
        config = self.config
        if request.effort != 1.0:
            config = dataclasses.replace(config, tree_size=max(2, round(config.tree_size * request.effort)))
        if request.max_speed < config.max_speed or request.max_accel < config.max_accel:
            config = dataclasses.replace(
                config,
                max_speed=min(config.max_speed, request.max_speed),
                max_accel=min(config.max_accel, request.max_accel),
            )
        t = time.perf_counter()
        result = plan(
            self._world(request),
            request.start,
            request.goal,
            config=config,
            rng=self.rng,
            start_time=request.start_time,
            termination=termination,
            previous=request.previous,
            seeds=request.seeds,
        )
        ms = (time.perf_counter() - t) * 1e3
        return PlanReply(
            solved=bool(result),
            status=ReplyStatus.of(result.status),
            trajectory=result.trajectory if result else None,
            compute_ms=ms,
            cost=float(result.cost) if result else float("nan"),
            tree=result.tree if self.keep_tree else None,
            partial=getattr(result, "partial", None),
        )


class StaticReplanPlanner(KinoplanPlanner):
    """The same RRT*, blind to motion: obstacles frozen where they are at the snapshot."""

    name = "static-replan"

    def _world(self, request: PlanRequest) -> World:
        world = request.world
        frozen = [
            MovingCircle(position=p, velocity=(0.0, 0.0), radius=r)
            for p, r in zip(world.obstacle_positions(0.0), world.obstacle_radii(0.0))
        ]
        return world.with_obstacles(frozen)


class DirectPlanner:
    """No planning: the optimal double-integrator edge straight to the goal, every cycle."""

    name = "direct"

    def __init__(self, config: PlannerConfig | None = None, rng=None):
        self.model = DoubleIntegrator((config or PlannerConfig()).r)

    def __call__(self, request: PlanRequest) -> PlanReply:
        t = time.perf_counter()
        traj = self.model.steer(request.start, request.goal, t0=request.start_time)
        if traj.duration == 0.0:
            traj = Trajectory.hold(request.goal, t0=request.start_time)
        ms = (time.perf_counter() - t) * 1e3
        return PlanReply(
            solved=True, status=ReplyStatus.SOLVED, trajectory=traj, compute_ms=ms, cost=traj.cost(self.model.r)
        )


PLANNERS: dict[str, Callable[..., Planner]] = {
    "kinoplan": KinoplanPlanner,
    "static-replan": StaticReplanPlanner,
    "direct": DirectPlanner,
    "sampling": SamplingPlanner,
}


def make_planner(name: str, config: PlannerConfig | None = None, rng=None, **kwargs) -> Planner:
    """A planner back end by name (``kinoplan``, ``static-replan``, ``direct``, ``sampling``)."""
    try:
        factory = PLANNERS[name]
    except KeyError:
        raise InvalidInputError(f"planner: expected one of {sorted(PLANNERS)}, got {name!r}") from None
    return factory(config, rng, **kwargs)
