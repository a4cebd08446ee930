"""kinoplan.experiments: the front ends behind the command line — the demo, one episode,
the paper's reproduction, benchmarks, sweeps and their executors, the ORCA-driven world.

Each is a module with a ``run`` (``kinoplan.experiments.demo.run``, ``.reproduce.run``,
``.bench.run``, ``.sweep.run``, ...). The names below load on first use: a front end may
import plotting libraries and optional extras, and nothing else imports this package.
"""

from __future__ import annotations

from .._lazy import lazy_namespace

_EXPORTS = {
    "LocalExecutor": "kinoplan.experiments.executors",
    "DaskExecutor": "kinoplan.experiments.executors",
    "make_executor": "kinoplan.experiments.executors",
    "SweepConfig": "kinoplan.experiments.sweep",
    "load_sweep": "kinoplan.experiments.sweep",
    "OrcaWorld": "kinoplan.experiments.orca_world",
    "wilson": "kinoplan.experiments.stats",
    "bootstrap_median_ci": "kinoplan.experiments.stats",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
