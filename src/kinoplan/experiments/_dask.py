"""The Dask side of :class:`~kinoplan.experiments.executors.DaskExecutor` (imports distributed)."""

from __future__ import annotations

from collections.abc import Callable

from distributed.diagnostics.plugin import WorkerPlugin

__all__ = ["Initializer"]


class Initializer(WorkerPlugin):
    """Call ``fn()`` once on every worker, those present and those that join later."""

    #: Registering the same initializer again (a second sweep on the cluster) is a no-op.
    idempotent = True

    def __init__(self, fn: Callable[[], None]):
        self.fn = fn

    def setup(self, worker) -> None:
        self.fn()
