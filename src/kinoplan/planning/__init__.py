"""kinoplan.planning: kinodynamic RRT* in time-space (paper Algorithm 1; Webb & van den Berg 2013).

* :mod:`~kinoplan.planning.rrt_star` — :func:`plan`, the driver: checks the query, tries
  the direct edge, seeds from the previous plan, runs the compiled loop in chunks and
  builds the result.
* :mod:`~kinoplan.planning.config` — :class:`PlannerConfig`, every tunable with its why.
* :mod:`~kinoplan.planning.termination` — :class:`Termination` (time, iterations, cancel,
  combined with ``|``).
* :mod:`~kinoplan.planning.result` — :class:`PlanResult`, :class:`PlanStatus`,
  :class:`PlanTree`, :class:`PlanStats`.
* :mod:`~kinoplan.planning._kernels` — the Numba-compiled inner loop (neighbour queries
  with a closed-form cost lower bound, lazy choose-parent, rewiring with time
  propagation through subtrees).
"""
