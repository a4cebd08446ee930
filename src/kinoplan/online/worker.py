"""Run a planner back end in its own process (for the wall-clock loop).

In one process, a planner thread competes with the 60 Hz control loop for the GIL: its
Python glue (building worlds, results and trajectories) and any lazy loading of compiled
code can hold the interpreter for milliseconds. In its own process the planner cannot
delay a control tick at all; only a small request (the world snapshot, two states) and
the reply (the plan's arrays) cross the pipe, about a millisecond each way.

:class:`ProcessPlanner` wraps any picklable back end and satisfies the same ``Planner``
protocol, so the loop is unchanged. If the worker dies, the call returns an unsolved
reply with status ``WORKER_DIED`` and the loop's fallbacks keep the robot safe.
"""

from __future__ import annotations

import multiprocessing as mp
import time

from .planners import Planner, PlanReply, PlanRequest

__all__ = ["ProcessPlanner"]


def _serve(planner, conn) -> None:  # pragma: no cover - runs in the child process
    if hasattr(planner, "warmup"):
        planner.warmup()
    conn.send("ready")
    while True:
        try:
            request = conn.recv()
        except EOFError:
            return
        if request is None:
            return
        try:
            reply = planner(request)
        except Exception as exc:  # reported as a status, like in-process failures
            reply = PlanReply(
                solved=False, status=f"EXCEPTION:{type(exc).__name__}", trajectory=None, compute_ms=float("nan")
            )
        conn.send(reply)


class ProcessPlanner:
    """A planner back end served by a child process (``spawn`` start method).

    Parameters
    ----------
    planner : Planner
        Any picklable back end; it is copied into the child, so its state (e.g. its rng)
        lives on there.
    timeout : float
        Seconds to wait for the child to start (it loads the compiled kernels).
    """

    def __init__(self, planner: Planner, *, timeout: float = 120.0):
        self.name = getattr(planner, "name", type(planner).__name__)
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(planner, child), name=f"kinoplan-{self.name}", daemon=True)
        self._proc.start()
        child.close()
        try:
            ready = self._conn.poll(timeout) and self._conn.recv() == "ready"
        except (EOFError, OSError):
            ready = False
        if not ready:
            self.close()
            raise RuntimeError(f"planner worker for {self.name!r} did not start (within {timeout} s)")

    def __call__(self, request: PlanRequest) -> PlanReply:
        tick = time.perf_counter()
        try:
            self._conn.send(request)
            reply = self._conn.recv()
        except (EOFError, BrokenPipeError, OSError):
            return PlanReply(
                solved=False, status="WORKER_DIED", trajectory=None, compute_ms=(time.perf_counter() - tick) * 1e3
            )
        return reply

    def close(self) -> None:
        try:
            self._conn.send(None)
        except (BrokenPipeError, OSError):
            pass
        self._proc.join(timeout=2.0)
        if self._proc.is_alive():
            self._proc.terminate()
        self._conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
