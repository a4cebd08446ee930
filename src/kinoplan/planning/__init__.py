"""kinoplan.planning: kinodynamic RRT* in time-space (paper Algorithm 1; Webb & van den Berg 2013).

* :mod:`~kinoplan.planning.rrt_star` — :func:`plan`, the driver: checks the query, tries
  the direct edge, seeds from the previous plan, runs the compiled loop in chunks and
  builds the result.
* :mod:`~kinoplan.planning.config` — :class:`PlannerConfig`, every tunable with its why.
* :mod:`~kinoplan.planning.termination` — :class:`Termination`, composable stop
  conditions (time, iterations, nodes, first solution, cancel; ``|`` and ``&``) over the
  planner's :class:`Progress`.
* :mod:`~kinoplan.planning.result` — :class:`PlanResult`, :class:`PlanStatus`,
  :class:`PlanTree`, :class:`PlanStats` (whose ``stopped_by`` is a
  :class:`~kinoplan.status.StopReason`).
* :mod:`~kinoplan.planning._kernels` — the Numba-compiled inner loop (neighbour queries
  with a closed-form cost lower bound, lazy choose-parent, rewiring with time
  propagation through subtrees).

Names are imported lazily (the planner loads Numba).
"""

from __future__ import annotations

from .._lazy import lazy_namespace

_EXPORTS = {
    "plan": "kinoplan.planning.rrt_star",
    "PlannerConfig": "kinoplan.planning.config",
    "Termination": "kinoplan.planning.termination",
    "Progress": "kinoplan.planning.termination",
    "PlanResult": "kinoplan.planning.result",
    "PlanStats": "kinoplan.planning.result",
    "PlanStatus": "kinoplan.planning.result",
    "PlanTree": "kinoplan.planning.result",
    "StopReason": "kinoplan.status",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
