"""What the planner returns: a status, the trajectory, the tree and statistics.

Outcomes a robot meets in a match are statuses, never exceptions: ``PlanStatus`` (defined
with the rest of the vocabulary in :mod:`kinoplan.status`) is truthy only for ``SOLVED``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..status import PlanStatus, StopReason
from ..trajectory import Trajectory

__all__ = ["PlanResult", "PlanStats", "PlanStatus", "PlanTree"]


@dataclass(frozen=True, eq=False)
class PlanTree:
    """The final search tree in time-space, for inspection and visualisation.

    Row 0 is the start (root). Rows ``1 .. n_nodes - 1`` are the states added by
    sampling or seeding, in insertion order. When the goal was reached it is the last
    row, ``goal_index``; it is always a leaf and is not counted in :attr:`n_nodes`.

    Attributes
    ----------
    states : ndarray (m, 4)
        Node states ``[x, y, vx, vy]`` [m, m/s].
    parents : ndarray (m,) int64
        Parent row of each node; -1 for the root.
    arrival_times : ndarray (m,)
        Absolute time at which each node is reached [s] (the root's is ``start_time``).
    costs : ndarray (m,)
        Cost-to-come of each node (paper eq. for c(π), summed along the tree path).
    edge_durations, edge_costs : ndarray (m,)
        Duration [s] and cost of the edge from each node's parent (0 for the root).
    edge_coeffs : ndarray (m, 2, 4)
        Cubic coefficients of each node's incoming edge in the edge's local time (the
        layout of :attr:`Trajectory.coeffs`), exactly those the planner checked; the
        edge of node ``i`` is driven over ``[arrival_times[parents[i]],
        arrival_times[i]]``. The root's row holds its state as a constant-velocity stub.
    goal_index : int
        Row of the goal, or -1 when it was not reached.
    """

    states: np.ndarray
    parents: np.ndarray
    arrival_times: np.ndarray
    costs: np.ndarray
    edge_durations: np.ndarray
    edge_costs: np.ndarray
    edge_coeffs: np.ndarray
    goal_index: int = -1

    @property
    def n_nodes(self) -> int:
        """Nodes counted against ``tree_size``: all rows but the goal."""
        return int(self.states.shape[0] - (1 if self.goal_index >= 0 else 0))

    def __len__(self) -> int:
        return int(self.states.shape[0])

    def path(self, i: int) -> Trajectory | None:
        """The trajectory along the tree from the root to row ``i`` (``None`` for the root)."""
        i = int(i)
        if not 0 <= i < len(self):
            raise IndexError(f"i: expected a row in [0, {len(self)}), got {i}")
        chain = [i]
        while self.parents[chain[-1]] >= 0:
            chain.append(int(self.parents[chain[-1]]))
        if len(chain) == 1:
            return None
        chain.reverse()
        rows = np.asarray(chain)
        knots = self.arrival_times[rows]
        return Trajectory._trusted(knots, self.edge_coeffs[rows[1:]])


@dataclass(frozen=True)
class PlanStats:
    """Counters and timing of one planner run.

    Attributes
    ----------
    iterations : int
        Loop iterations: samples, goal samples and seeds each count one.
    goal_samples : int
        Iterations in which the goal was the sample (direct sampling).
    rejected_samples : int
        Samples for which no candidate parent had a free edge.
    seeds : int
        Waypoints of the previous plan offered to the tree (``reuse_previous``).
    collision_checks : int
        Exact edge-versus-world checks (first-contact kernel calls).
    exact_solves : int
        Two-point boundary value solves (``c*``, ``tau*``); the lower bound skipped the rest.
    rewires : int
        Accepted rewires, goal re-parenting included.
    rewires_rejected : int
        Rewires refused because the re-timed subtree would have collided.
    limit_fits : int
        Candidate edges stretched to fit the hard limits (``PlannerConfig.max_speed``,
        ``max_accel``): joined in the smallest duration above ``tau*`` that keeps them.
    first_solution_iteration : int
        Iteration at which the goal was first reached; 0 for the direct edge, -1 never.
    direct : bool
        Whether the direct start-to-goal edge was free and fitted the limits as it was
        (and so was returned, being optimal).
    compute_time_ms : float
        Wall-clock time of the whole call [ms].
    stopped_by : StopReason
        What stopped the planner (a ``str`` enum: ``stopped_by == "time"`` holds).
    """

    iterations: int = 0
    goal_samples: int = 0
    rejected_samples: int = 0
    seeds: int = 0
    collision_checks: int = 0
    exact_solves: int = 0
    rewires: int = 0
    rewires_rejected: int = 0
    limit_fits: int = 0
    first_solution_iteration: int = -1
    direct: bool = False
    compute_time_ms: float = 0.0
    stopped_by: StopReason = StopReason.TREE_SIZE


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Result of :func:`kinoplan.plan`. ``bool(result)`` is True only when SOLVED.

    Attributes
    ----------
    status : PlanStatus
    trajectory : Trajectory or None
        From the start (at ``t0 = start_time``) to the goal, collision-free at the times
        it will be driven; ``None`` unless SOLVED.
    cost : float
        Cost of :attr:`trajectory`, the sum of its edge costs; ``inf`` unless SOLVED.
    tree : PlanTree
        The final tree (just the root for INVALID_START / INVALID_GOAL).
    stats : PlanStats
    start, goal : ndarray (4,)
        The query.
    start_time : float
        Absolute world time of the start state [s].
    partial : Trajectory or None
        When NO_SOLUTION: the tree path to the node nearest the goal in cost ``c*``;
        ``None`` when that is the root or the status is not NO_SOLUTION.
    braking : Trajectory
        Straight-line braking from the start to rest at ``brake_decel`` (capped at
        ``max_accel``), then a 1 s stand-still
        (:func:`kinoplan.dynamics.braking.braking_trajectory`); what to do when no plan
        is usable. It ignores obstacles: check it with ``world.first_contact`` if that
        matters.
    """

    status: PlanStatus
    trajectory: Trajectory | None
    cost: float
    tree: PlanTree
    stats: PlanStats
    start: np.ndarray
    goal: np.ndarray
    start_time: float
    partial: Trajectory | None = None
    braking: Trajectory | None = field(default=None)

    def __bool__(self) -> bool:
        return self.status is PlanStatus.SOLVED

    @property
    def tree_size(self) -> int:
        """Nodes in the final tree, the start included and the goal leaf not (see
        :attr:`PlannerConfig.tree_size`)."""
        return self.tree.n_nodes

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED

    def __repr__(self) -> str:
        cost = f"{self.cost:.4g}" if math.isfinite(self.cost) else "inf"
        return (
            f"PlanResult(status={self.status.name}, cost={cost}, tree_size={self.tree_size}, "
            f"iterations={self.stats.iterations}, compute_time_ms={self.stats.compute_time_ms:.3g})"
        )
