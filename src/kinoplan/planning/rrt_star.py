r"""Kinodynamic RRT* in time-space for the double integrator (paper Algorithm 1).

The planner of Webb & van den Berg (2013), "Kinodynamic RRT*: asymptotically optimal
motion planning for robots with linear dynamics", as the paper applies it to an
omnidirectional MSL robot (its section III-B), with what its implementation got wrong put
right:

* **Time-space.** Every node carries its absolute arrival time and every edge is checked
  exactly (:func:`kinoplan.world.collision.edge_first_contact`) against the obstacles
  where they will be while it is driven. A rewire changes the arrival time of the
  rewired node and, by the same amount, of its whole subtree (edge durations depend only
  on the states): the subtree is re-checked at the shifted times and the rewire is
  refused if any of its edges would collide, so no node ever holds a stale time or cost
  and every edge in the tree is free at the times it is stored with.
* **Neighbours that suit the cost.** ``k(n) = ceil(neighbor_factor · ln(n + 1))``
  nearest nodes by the kinodynamic cost ``c*`` (the paper's fixed, giant radius made
  every iteration O(n) exact solves and collision checks). Each query is one compiled
  pass over the tree in which a closed-form lower bound on ``c*`` skips most exact solves
  (:mod:`kinoplan.planning._kernels`). The parent is chosen lazily: candidates sorted by
  cost-to-come plus edge cost, collision-checked cheapest first, the first free one wins.
* **Direct edge first.** ``c*(start, goal)`` is the exact optimum of the obstacle-free
  problem, so if that edge is free it is the optimal plan and is returned at once.
  With hard limits that holds only when the optimal edge already fits; a direct edge
  that had to be fitted is kept as the goal's first parent while the tree grows on.
* **Limits by construction.** With ``max_speed`` / ``max_accel`` every candidate edge is
  *fitted*: joined in the smallest duration ``tau >= tau*`` at which the cubic keeps
  the limits (:func:`kinoplan.dynamics.limits.fit_duration`), at cost
  ``c(tau) >= c(tau*)``, so the lower bounds and the k-nearest search by ``c*`` stay
  valid, and a candidate whose cost rose is re-queued at its new cost.
* **Replanning** can seed the tree with what remains of the previous plan.
* **Anytime**, with OMPL-style :class:`~kinoplan.planning.termination.Termination`; the
  compiled loop runs in chunks and termination is polled between them.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .. import _jit
from .._validation import as_states, describe, finite_float
from ..dynamics.braking import braking_from
from ..dynamics.double_integrator import solve_tau
from ..errors import InvalidInputError
from ..status import StopReason
from ..trajectory import Trajectory
from ..world.collision import PackedWorld, edge_first_contact
from ..world.world import World
from . import _kernels as K
from .config import PlannerConfig
from .result import PlanResult, PlanStats, PlanStatus, PlanTree
from .termination import Progress, Termination, with_planner_limits

__all__ = ["plan"]

#: Tree slots allocated up front [-]; more are added by doubling as the tree grows
#: (:meth:`_Run._more_space`), up to ``tree_size + 1``. 1024 covers the online settings
#: (75 to 1000 nodes) in one allocation of ~200 kB.
INITIAL_CAPACITY = 1024

#: Pre-drawn samples per block. Fixed (not tied to the tree size) so that the random
#: stream, and so the result, depends only on the seed and the configuration.
SAMPLE_BLOCK = 256


def plan(
    world: World,
    start,
    goal,
    config: PlannerConfig | None = None,
    *,
    rng=None,
    start_time: float = 0.0,
    termination: Termination | None = None,
    previous: PlanResult | Trajectory | None = None,
    seeds=None,
) -> PlanResult:
    """Plan a collision-free, dynamically feasible trajectory from ``start`` to ``goal``.

    Kinodynamic RRT* (paper Algorithm 1; Webb & van den Berg 2013) in time-space: the
    tree grows until it holds ``config.tree_size`` nodes (start included, goal not), or
    until ``termination`` or ``config.max_iterations`` stops it, and the best trajectory
    to the goal found so far is returned.

    Parameters
    ----------
    world : kinoplan.World
        Obstacles (predicted from the snapshot at ``t = 0``), field and robot radius.
    start, goal : array_like, shape (4,)
        States ``[x, y, vx, vy]`` [m, m/s]. The goal may have a non-zero velocity.
    config : PlannerConfig, optional
        Default ``PlannerConfig()`` (the paper's online settings).
    rng : None, int, or numpy.random.Generator, keyword-only
        Seed or generator (``np.random.default_rng(rng)``); a fixed seed gives the same
        result, with or without Numba.
    start_time : float, keyword-only
        Absolute world time [s] at which the robot is at ``start``; the returned
        trajectory starts then (``t0 = start_time``) and every edge is checked against the
        obstacles at the times it will be driven.
    termination : Termination, optional, keyword-only
        Stops planning early (time budget, iterations, nodes, first solution, cancel,
        combined with ``|`` and ``&``); see
        :class:`~kinoplan.planning.termination.Termination`.
    previous : PlanResult or Trajectory, optional, keyword-only
        The plan being followed. With ``config.reuse_previous`` the knots of its remainder
        after ``start_time`` are inserted first, as ordinary states: each gets the best
        free parent in the new tree, so the old route is re-timed and re-checked from the
        new start (and dropped where it no longer fits).
    seeds : array_like, shape (M, 4), optional, keyword-only
        More states to insert first, after the previous plan's knots, in the same way
        (e.g. the corners of a straight accelerate-cruise-brake profile to the goal).

    Returns
    -------
    PlanResult
        ``status`` SOLVED (``bool(result)`` is True), NO_SOLUTION (with ``partial`` and
        ``braking``), INVALID_START or INVALID_GOAL. Bad input raises
        :class:`~kinoplan.InvalidInputError` instead.

    Examples
    --------
    >>> import kinoplan as kp
    >>> world = kp.World([kp.MovingCircle((0.0, 0.0), (0.0, 0.5), 0.25)], kp.Field())
    >>> result = kp.plan(world, [-4.0, 0.0, 0.0, 0.0], [4.0, 0.0, 0.0, 0.0],
    ...                  kp.PlannerConfig(tree_size=50), rng=1)
    >>> result.status, bool(result)
    (<PlanStatus.SOLVED: 'solved'>, True)
    >>> result.trajectory.t0, result.tree_size <= 50
    (0.0, True)
    >>> world.first_contact(result.trajectory)
    inf
    >>> abs(result.cost - result.trajectory.cost(0.5)) < 1e-9
    True
    """
    t_call = time.perf_counter()
    _jit.ensure_warming()  # on a cold compile cache: plan as Python now, compile in the background
    if not isinstance(world, World):
        raise InvalidInputError(f"world: expected a kinoplan.World, got {describe(world)}")
    start = _state(start, "start")
    goal = _state(goal, "goal")
    if config is None:
        config = PlannerConfig()
    elif not isinstance(config, PlannerConfig):
        raise InvalidInputError(f"config: expected a kinoplan.PlannerConfig, got {describe(config)}")
    start_time = finite_float(start_time, "start_time")
    if termination is not None and not isinstance(termination, Termination):
        raise InvalidInputError(f"termination: expected a kinoplan.Termination or None, got {describe(termination)}")
    if previous is not None and not isinstance(previous, (PlanResult, Trajectory)):
        raise InvalidInputError(f"previous: expected a PlanResult, a Trajectory or None, got {describe(previous)}")
    try:
        gen = np.random.default_rng(rng)
    except (TypeError, ValueError):
        raise InvalidInputError(f"rng: expected None, an int seed or a numpy Generator, got {describe(rng)}") from None

    run = _Run(world, start, goal, config, start_time, t_call)
    if not run.start_is_valid():
        return run.finish(PlanStatus.INVALID_START, StopReason.INVALID)
    if not run.goal_is_valid():
        return run.finish(PlanStatus.INVALID_GOAL, StopReason.INVALID)
    if run.trivial():
        return run.finish(PlanStatus.SOLVED, StopReason.DIRECT)
    if config.try_direct and run.direct():
        return run.finish(PlanStatus.SOLVED, StopReason.DIRECT)  # optimal: nothing can beat it
    extra = np.empty((0, 4)) if seeds is None else as_states(seeds, "seeds").reshape(-1, 4)
    if seeds is not None and np.asarray(seeds).shape[-1:] != (4,):
        raise InvalidInputError(f"seeds: expected states of shape (M, 4), got shape {np.asarray(seeds).shape}")
    seeds = _seeds(previous, start_time, goal, config) if config.reuse_previous else np.empty((0, 4))
    if extra.shape[0]:
        seeds = np.ascontiguousarray(np.concatenate([seeds, extra])[: max(config.tree_size - 1, 0)])
    stopped_by = run.grow(gen, seeds, termination)
    return run.finish(PlanStatus.SOLVED if run.goal_reached else PlanStatus.NO_SOLUTION, stopped_by)


def _state(value, name: str) -> np.ndarray:
    arr = as_states(value, name)
    if arr.shape != (4,):
        raise InvalidInputError(f"{name}: expected one state [x, y, vx, vy] of shape (4,), got shape {arr.shape}")
    return np.ascontiguousarray(arr)


def _readonly(arr: np.ndarray) -> np.ndarray:
    """A read-only view, so the compiled kernels always see one array type (one compile)."""
    view = np.ascontiguousarray(arr).view()
    view.setflags(write=False)
    return view


def _seeds(previous, start_time: float, goal: np.ndarray, config: PlannerConfig) -> np.ndarray:
    """Knot states of the previous plan's remainder after ``start_time`` (goal excluded)."""
    if previous is None:
        return np.empty((0, 4))
    traj = previous if isinstance(previous, Trajectory) else (previous.trajectory or previous.partial)
    if traj is None:
        return np.empty((0, 4))
    knots = traj.knots[traj.knots > start_time + K.MIN_EDGE_DURATION]
    states = traj.state(knots)
    keep = np.max(np.abs(states - goal), axis=-1) > 1e-9
    return np.ascontiguousarray(states[keep][: max(config.tree_size - 1, 0)])


#: The index of every tree too small to use one (never read or written by the kernels).
_UNUSED_INDEX = K.new_index(1)


class _Run:
    """One call of :func:`plan`: the preallocated tree and the steps of the algorithm."""

    def __init__(self, world: World, start, goal, config: PlannerConfig, start_time: float, t_call: float):
        self.world = world
        self.start = start
        self.goal = goal
        self.config = config
        self.start_time = start_time
        self.t_call = t_call
        self.packed = PackedWorld(*(_readonly(a) for a in world.packed()))
        self.fp = np.array(
            [config.r, config.max_speed, config.max_accel, config.neighbor_factor, float(K.INDEX_MIN_NODES)]
        )
        # Slots grow with the tree (amortised doubling), so a huge tree_size under a short
        # time budget costs only what is used.
        cap = min(config.tree_size, INITIAL_CAPACITY) + 1
        self.kt = K.new_tree(cap)
        self.scratch = K.new_scratch(cap)
        self.index = self._new_index(cap)
        kt = self.kt
        kt.xs[0] = start
        kt.xt[:, 0] = start
        kt.nf[K.T, 0] = start_time
        kt.ec[0, :, 0] = start[:2]
        kt.ec[0, :, 1] = start[2:]
        kt.counters[K.N_NODES] = 1
        goal_slot = cap - 1
        kt.xs[goal_slot] = goal
        kt.nf[K.T, goal_slot] = math.inf
        kt.nf[K.C, goal_slot] = math.inf
        self.direct_used = False
        self.n_seeds = 0

    # The tree's arrays (they are replaced when the tree grows).
    @property
    def goal_slot(self) -> int:
        return self.kt.xs.shape[0] - 1

    @property
    def xs(self) -> np.ndarray:
        return self.kt.xs

    @property
    def nf(self) -> np.ndarray:
        return self.kt.nf

    @property
    def ni(self) -> np.ndarray:
        return self.kt.ni

    @property
    def ec(self) -> np.ndarray:
        return self.kt.ec

    @property
    def counters(self) -> np.ndarray:
        return self.kt.counters

    def _new_index(self, cap: int) -> K.Index:
        """The block index, built by the kernels once the tree passes ``fp[FP_INDEX_FROM]``;
        a tree that never will gets one shared, empty index that no kernel touches."""
        if self.config.tree_size > self.fp[K.FP_INDEX_FROM]:
            return K.new_index(cap)
        return _UNUSED_INDEX

    def _more_space(self) -> None:
        """Double the slots (at most to ``tree_size + 1``)."""
        cap = min(2 * (self.kt.xs.shape[0] - 1), self.config.tree_size) + 1
        self.kt = K.grown_tree(self.kt, cap)
        self.scratch = K.new_scratch(cap)
        self.index = self._new_index(cap)  # rebuilt at the next query

    @property
    def goal_reached(self) -> bool:
        return bool(self.ni[K.PARENT, self.goal_slot] >= 0)

    # -- validity of the query -----------------------------------------------------------

    def _point_in_contact(self, state: np.ndarray, t: float) -> bool:
        c = np.zeros((2, 4))
        c[:, 0] = state[:2]
        return edge_first_contact(c, t, 0.0, *self.packed) < math.inf  # uncounted

    def start_is_valid(self) -> bool:
        """Inside the field and not in contact with an obstacle at ``start_time``."""
        return not self._point_in_contact(self.start, self.start_time)

    def goal_is_valid(self) -> bool:
        """Inside the field, within ``max_speed``, and not inside an obstacle that stays put."""
        x_min, x_max, y_min, y_max = self.packed.field
        gx, gy = self.goal[0], self.goal[1]
        if not (x_min < gx < x_max and y_min < gy < y_max):
            return False
        if math.hypot(self.goal[2], self.goal[3]) > self.config.max_speed * (1.0 + 1e-12):
            return False
        return not K.inside_static(self.packed, float(gx), float(gy), self.start_time)

    def trivial(self) -> bool:
        """Start equals goal: the zero-length plan is optimal."""
        if np.max(np.abs(self.start - self.goal)) > 0.0:
            return False
        self.ni[K.PARENT, self.goal_slot] = 0
        self.ni[K.CHILD, 0] = self.goal_slot
        self.nf[K.T, self.goal_slot] = self.start_time
        self.nf[K.C, self.goal_slot] = 0.0
        self.xs[self.goal_slot] = self.start
        self.ec[self.goal_slot] = self.ec[0]
        self.direct_used = True
        self.counters[K.FIRST_SOLUTION] = 0
        return True

    # -- the algorithm ----------------------------------------------------------------------

    def direct(self) -> bool:
        """Try the direct start-to-goal edge and connect the goal through it when free.

        Returns whether that plan is optimal (and planning can stop): when the optimal
        edge fits the limits as it is. A direct edge that had to be fitted is kept as the
        goal's parent, but the tree must grow on (a fitted single cubic is no optimum).
        """
        tau, cost = K.solve_pair(self.start, self.goal, self.config.r)
        if tau < K.MIN_EDGE_DURATION:
            return False
        cbuf = np.zeros((2, 4))
        fitted, cost = K.fit_edge(self.start, self.goal, tau, cost, self.fp, cbuf, self.counters)
        if not K.check_edge(cbuf, self.start_time, fitted, self.counters, self.packed, self.scratch.hit):
            return False
        K.set_parent(self.kt, self.goal_slot, 0, fitted, cost, cbuf)
        self.counters[K.FIRST_SOLUTION] = 0
        self.direct_used = fitted == tau
        return self.direct_used

    def _draw(self, gen: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """A block of samples: goal flags, positions uniform in the field less the margin,
        velocities uniform in the disc of radius ``min(sample_speed, max_speed)``."""
        cfg = self.config
        u = gen.random((SAMPLE_BLOCK, 5))
        x_lo, x_hi, y_lo, y_hi = self.region
        angle = 2.0 * math.pi * u[:, 4]
        samples = np.empty((SAMPLE_BLOCK, 4))
        is_goal = np.empty(SAMPLE_BLOCK, dtype=np.bool_)
        speed = min(cfg.sample_speed, cfg.max_speed)
        K.fill_samples(u, np.cos(angle), np.sin(angle), x_lo, x_hi, y_lo, y_hi, speed, cfg.goal_bias, samples, is_goal)
        return samples, is_goal

    @property
    def region(self) -> tuple[float, float, float, float]:
        """Box positions are sampled in [m]: the field less the margin, or (unbounded
        field) the box around start and goal grown by half its diagonal plus 2 m."""
        x_min, x_max, y_min, y_max = (float(v) for v in self.packed.field)
        if all(math.isfinite(v) for v in (x_min, x_max, y_min, y_max)):
            m = self.world.robot_radius if self.config.sample_margin is None else self.config.sample_margin
            m = min(m, 0.49 * (x_max - x_min), 0.49 * (y_max - y_min))
            return x_min + m, x_max - m, y_min + m, y_max - m
        lo = np.minimum(self.start[:2], self.goal[:2])
        hi = np.maximum(self.start[:2], self.goal[:2])
        pad = 0.5 * float(np.hypot(*(hi - lo))) + 2.0
        box = [lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad]
        box[0], box[1] = max(box[0], x_min), min(box[1], x_max)
        box[2], box[3] = max(box[2], y_min), min(box[3], y_max)
        return tuple(box)

    def grow(self, gen: np.random.Generator, seeds: np.ndarray, termination: Termination | None) -> StopReason:
        """Run the compiled loop in chunks until the tree is full or something stops it."""
        cfg = self.config
        self.n_seeds = int(seeds.shape[0])
        seeds = np.ascontiguousarray(seeds, dtype=np.float64)
        samples, is_goal = self._draw(gen)
        stop = with_planner_limits(termination, cfg.tree_size, cfg.iteration_cap)
        c = self.counters
        while True:
            progress = Progress(
                elapsed_s=time.perf_counter() - self.t_call,
                iterations=int(c[K.ITER]),
                nodes=int(c[K.N_NODES]),
                solved=self.goal_reached,
            )
            reason, poll = stop.check(progress)
            if reason is not None:
                return reason
            # Without a caller's condition nothing needs the clock: the compiled loop runs
            # to the tree size or the iteration cap in one call (the same iterations).
            chunk = cfg.chunk_iterations if termination is not None else 1 << 62
            if poll is not None:  # never None: the iteration cap is part of the condition
                chunk = min(chunk, poll - progress.iterations)
            code = K.grow(
                self.kt, self.scratch, self.index, self.packed, self.fp, cfg.tree_size, samples, is_goal, seeds, chunk
            )
            if code == K.NEED_SAMPLES:
                samples, is_goal = self._draw(gen)
                c[K.RAND_POS] = 0
            elif code == K.NEED_SPACE:
                self._more_space()
                c = self.counters

    # -- the result -------------------------------------------------------------------------

    def tree(self) -> PlanTree:
        n = int(self.counters[K.N_NODES])
        goal_index = -1
        if self.goal_reached:
            rows = np.arange(n + 1)
            rows[n] = self.goal_slot
            goal_index = n
        else:
            rows = np.arange(n)
        parents = self.ni[K.PARENT, rows]  # the goal slot is never a parent
        nf = self.nf[:, rows]  # one copy of the four rows
        root = parents < 0
        edge_durations = nf[K.TAU]
        edge_durations[root] = 0.0
        edge_costs = nf[K.EC]
        edge_costs[root] = 0.0
        return PlanTree(
            states=self.xs[rows],  # (fancy indexing copies)
            parents=parents,
            arrival_times=nf[K.T],
            costs=nf[K.C],
            edge_durations=edge_durations,
            edge_costs=edge_costs,
            edge_coeffs=self.ec[rows],
            goal_index=goal_index,
        )

    def finish(self, status: PlanStatus, stopped_by: StopReason) -> PlanResult:
        cfg = self.config
        tree = self.tree()
        trajectory = None
        cost = math.inf
        partial = None
        if status is PlanStatus.SOLVED:
            trajectory = tree.path(tree.goal_index)
            cost = float(tree.costs[tree.goal_index])
        elif status is PlanStatus.NO_SOLUTION and tree.n_nodes > 1:
            _, to_go = solve_tau(tree.states, self.goal[None], cfg.r)
            to_go[0] = math.inf  # the root is no progress
            best = int(np.argmin(to_go))
            if math.isfinite(to_go[best]):
                partial = tree.path(best)
        c = self.counters
        stats = PlanStats(
            iterations=int(c[K.ITER]),
            goal_samples=int(c[K.GOAL_SAMPLES]),
            rejected_samples=int(c[K.REJECTED]),
            seeds=self.n_seeds,
            collision_checks=int(c[K.CHECKS]),
            exact_solves=int(c[K.SOLVES]),
            rewires=int(c[K.REWIRES]),
            rewires_rejected=int(c[K.REWIRE_REJECTED]),
            limit_fits=int(c[K.LIMIT_FITTED]),
            first_solution_iteration=int(c[K.FIRST_SOLUTION]),
            direct=self.direct_used,
            compute_time_ms=1e3 * (time.perf_counter() - self.t_call),
            stopped_by=stopped_by,
        )
        decel = min(cfg.brake_decel, cfg.max_accel)
        return PlanResult(
            status=status,
            trajectory=trajectory,
            cost=cost,
            tree=tree,
            stats=stats,
            start=self.start.copy(),
            goal=self.goal.copy(),
            start_time=self.start_time,
            partial=partial,
            braking=braking_from(self.start, self.start_time, decel),
        )
