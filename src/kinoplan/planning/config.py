"""Planner configuration: one frozen, keyword-only dataclass with every tunable in one place.

Variants are made with :func:`dataclasses.replace`; every field is validated in
``__post_init__`` so a bad value fails where it is written, not deep in the planner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .._validation import describe, nonnegative_float, positive_float, positive_int, real_number
from ..errors import InvalidInputError

__all__ = ["MAX_TREE_SIZE", "PlannerConfig"]

#: Largest ``tree_size`` accepted [nodes]. The tree's arrays take ~200 B per node and
#: grow with it (a time budget stops growth early without paying for the rest); 10^7
#: nodes (~2 GB, minutes of planning) is far beyond any real-time use, and larger values
#: would only end in a MemoryError deep in the planner.
MAX_TREE_SIZE = 10_000_000


def _flag(value, name: str) -> bool:
    if not isinstance(value, bool):
        raise InvalidInputError(f"{name}: expected True or False, got {describe(value)}")
    return value


def _probability(value, name: str) -> float:
    out = real_number(value, name, "a probability in [0, 1)")  # text and complex refused
    if not (0.0 <= out < 1.0):
        raise InvalidInputError(f"{name}: expected a probability in [0, 1), got {out!r}")
    return out


@dataclass(frozen=True, kw_only=True)
class PlannerConfig:
    """Settings of the kinodynamic RRT* planner (paper Algorithm 1, Webb & van den Berg 2013).

    Attributes
    ----------
    tree_size : int
        Target number of nodes in the final tree [-], the start (root) included and the
        goal *not* included: the goal is attached as one extra leaf once reached (see
        :class:`~kinoplan.planning.result.PlanTree`). Growth stops when the tree holds
        ``tree_size`` nodes. Default 75, the paper's online setting. At most
        :data:`MAX_TREE_SIZE`; memory is taken as the tree grows, not up front.
    goal_bias : float
        Probability ``p`` of "direct sampling" [-]: with probability ``p`` the sample is
        the goal itself (paper III-B, after Bruce & Veloso 2002). A goal sample adds no
        node; it tries to give the goal a cheaper parent. Default 0.1 (the paper's).
    r : float
        Input weight in ``R = r I`` of the cost ``∫(1 + uᵀRu) dt`` [s³/m²] (paper eq. for
        c(π)). Default 0.5, the paper's online experiment.
    sample_speed : float
        Sampled velocities are uniform in the disc ``|v| <= sample_speed`` [m/s]. Default
        3.0: about the top speed of an MSL robot, and above the ~2.3 m/s mean speed of an
        optimal corner-to-corner move at ``r = 0.5``. Clipped to ``max_speed``.
    sample_margin : float or None
        Sampled positions keep this distance [m] from the field lines. ``None`` (default)
        uses the world's robot radius, so sampled states do not put the robot's body
        over a line.
    neighbor_factor : float
        ``k`` in the k-nearest neighbour rule ``k(n) = ceil(neighbor_factor · ln(n + 1))``
        [-], applied with the kinodynamic cost c* as the distance, for choosing parents
        and for rewiring; ``k`` is capped at 64. Default 4.0, just above Karaman &
        Frazzoli's bound ``e (1 + 1/d) ≈ 3.40`` for ``d = 4`` (asymptotic optimality);
        measured: 2.0 is ~25 % faster at 1000 nodes for ~2 % higher cost, 6.0 the reverse.
    max_speed, max_accel : float
        Optional hard limits ``|v| <= max_speed`` [m/s] and ``|u| <= max_accel`` [m/s²]
        (Euclidean norms), kept by construction: every edge is fitted, i.e. joined in the
        smallest duration ``tau >= tau*`` at which it keeps them (a start faster than
        ``max_speed`` may keep its own speed while it slows down). Default ``inf``: only
        the soft limit through ``r``, as in the paper.
    brake_decel : float
        Deceleration [m/s²] of the braking trajectory put on every result (what to do
        when there is no plan). Default 3.0, a firm but safe stop for an MSL base;
        capped at ``max_accel``.
    try_direct : bool
        Try the direct start-to-goal edge first. ``c*`` is the exact optimum of the
        obstacle-free problem, so when that edge is free and fits the limits as it is, it
        is the optimal plan and the planner returns at once; a direct edge that had to be
        fitted is kept as a first solution while the tree grows. Default True.
    reuse_previous : bool
        When ``plan(..., previous=...)`` is given, insert the remaining waypoints of the
        previous plan before sampling (re-timed and re-checked from the new start).
        Default True.
    max_iterations : int or None
        Hard cap on iterations [-] (a sample, a goal sample or a seed each count one),
        for worlds where most samples are rejected. ``None`` (default): ``30 · tree_size
        + 200``, far above the ~1.3 · tree_size a typical field needs.
    chunk_iterations : int
        Iterations per call of the compiled loop [-] when :func:`~kinoplan.plan` is given a
        ``termination``, which is checked between calls (without one, the loop runs to the
        tree size or the iteration cap in one call). Default 32: about 0.1 to 1 ms of work,
        so a time budget overshoots by well under a millisecond while the ~10 µs cost of a
        call stays small.
    """

    tree_size: int = 75
    goal_bias: float = 0.1
    r: float = 0.5
    sample_speed: float = 3.0
    sample_margin: float | None = None
    neighbor_factor: float = 4.0
    max_speed: float = math.inf
    max_accel: float = math.inf
    brake_decel: float = 3.0
    try_direct: bool = True
    reuse_previous: bool = True
    max_iterations: int | None = None
    chunk_iterations: int = 32

    def __post_init__(self):
        s = object.__setattr__
        s(self, "tree_size", positive_int(self.tree_size, "tree_size"))
        if self.tree_size > MAX_TREE_SIZE:
            raise InvalidInputError(
                f"tree_size: expected at most MAX_TREE_SIZE = {MAX_TREE_SIZE:_} nodes (~200 B each), "
                f"got {self.tree_size:_}"
            )
        s(self, "goal_bias", _probability(self.goal_bias, "goal_bias"))
        s(self, "r", positive_float(self.r, "r"))
        s(self, "sample_speed", nonnegative_float(self.sample_speed, "sample_speed"))
        if self.sample_margin is not None:
            s(self, "sample_margin", nonnegative_float(self.sample_margin, "sample_margin"))
        s(self, "neighbor_factor", positive_float(self.neighbor_factor, "neighbor_factor"))
        s(self, "max_speed", positive_float(self.max_speed, "max_speed", allow_inf=True))
        s(self, "max_accel", positive_float(self.max_accel, "max_accel", allow_inf=True))
        s(self, "brake_decel", positive_float(self.brake_decel, "brake_decel"))
        s(self, "try_direct", _flag(self.try_direct, "try_direct"))
        s(self, "reuse_previous", _flag(self.reuse_previous, "reuse_previous"))
        if self.max_iterations is not None:
            s(self, "max_iterations", positive_int(self.max_iterations, "max_iterations"))
        s(self, "chunk_iterations", positive_int(self.chunk_iterations, "chunk_iterations"))

    @property
    def iteration_cap(self) -> int:
        """The effective :attr:`max_iterations`."""
        return self.max_iterations if self.max_iterations is not None else 30 * self.tree_size + 200
