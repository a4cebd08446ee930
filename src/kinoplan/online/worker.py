"""Planning off the control thread, for the wall clock: a worker that cannot strand the robot.

In one process a planner thread competes with the control loop for the GIL (its Python
glue, lazy loading of compiled code). In its own process it cannot delay a control tick
at all; a request (the world snapshot, two states) and a reply (the plan's arrays) cross a
pipe in about a millisecond each way.

:class:`PlannerWorker` is asynchronous: :meth:`~PlannerWorker.submit` hands over a request
and returns at once, :meth:`~PlannerWorker.poll` returns the reply when there is one and
never blocks. It watches its child:

* **start-up** is never waited for: until the child reports ready, ``submit`` refuses;
* **a reply deadline**: a request unanswered after ``deadline`` seconds means the child
  hangs (SIGSTOP, a deadlock, an endless loop); it is killed with SIGKILL and restarted;
* **death** (a crash, an OOM kill, ``os._exit``) is noticed at the next ``poll`` and the
  child is restarted, with a back-off after repeated failures;
* :meth:`~PlannerWorker.close` asks the child to stop, then kills it: a stopped or hung
  child can never keep the process from exiting.

Meanwhile the :class:`~kinoplan.online.navigator.Navigator` keeps the robot on checked
references and fallbacks; it never waits for the worker.

:class:`ThreadWorker` has the same face for ``planner_process=False`` (a hung thread
cannot be killed; it is abandoned and replaced).
"""

from __future__ import annotations

import atexit
import multiprocessing as mp
import multiprocessing.util  # its exit handler (joining children) must be registered before ours
import os
import queue
import threading
import time
import weakref
from typing import TYPE_CHECKING

from ..status import ReplyStatus
from .protocol import Planner, PlanReply, PlanRequest

if TYPE_CHECKING:
    from multiprocessing.connection import Connection
    from multiprocessing.context import SpawnProcess

    #: The parent's end of the pipe: requests (None asks the child to stop) go out;
    #: ``"ready"`` once, then one reply per request, come back.
    _Conn = Connection[PlanRequest | None, PlanReply | str]

__all__ = ["PlannerWorker", "ProcessPlanner", "ThreadWorker"]


def _unsolved(status: ReplyStatus, compute_ms: float = float("nan"), error: str | None = None) -> PlanReply:
    """The reply for a request no plan came back for (``status`` says why)."""
    return PlanReply(solved=False, status=status, trajectory=None, compute_ms=compute_ms, error=error)


def _answer(planner: Planner, request: PlanRequest) -> PlanReply:
    """``planner(request)``, with an exception reported as a status (as in-process
    failures are), in the child process and in the planner thread alike."""
    tick = time.perf_counter()
    try:
        return planner(request)
    except Exception as exc:
        return _unsolved(ReplyStatus.EXCEPTION, (time.perf_counter() - tick) * 1e3, type(exc).__name__)


def _serve(planner, conn, batch: bool = False) -> None:  # pragma: no cover - runs in the child process
    if batch and hasattr(os, "SCHED_BATCH"):
        try:  # a fair share of the CPU, but never preempting the control loop on wake-up
            os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))
        except OSError:
            pass
    if hasattr(planner, "warmup"):
        planner.warmup()
    conn.send("ready")
    while True:
        try:
            request = conn.recv()
        except (EOFError, OSError):
            return
        if request is None:
            return
        reply = _answer(planner, request)
        if not isinstance(reply, PlanReply):
            reply = _unsolved(ReplyStatus.BAD_REPLY)
        conn.send(reply)


def _kill(proc: SpawnProcess | None) -> None:
    if proc is not None and proc.is_alive():
        proc.kill()  # SIGKILL also ends a stopped process
        proc.join(timeout=2.0)


#: Every live worker's process box. At interpreter exit they are killed before
#: multiprocessing's own exit handler joins its children (atexit runs last-registered
#: first), which would wait for ever on a stopped or hung child.
_LIVE: weakref.WeakSet = weakref.WeakSet()


@atexit.register
def _kill_all_at_exit() -> None:
    for worker in list(_LIVE):
        _kill(worker._proc)


class PlannerWorker:
    """A planner back end served asynchronously by a child process (``spawn``).

    Parameters
    ----------
    planner : Planner
        Any picklable back end; each (re)start gets a copy of it as it was given.
    deadline : float
        Seconds a request may take before the child counts as hung [s].
    start_timeout : float
        Seconds the child may take to report ready (it loads, or on a cold cache
        compiles, the planner's kernels) before it counts as hung [s].
    batch : bool
        Run the child under Linux's ``SCHED_BATCH`` policy (see
        ``OnlineConfig.planner_batch``); ignored elsewhere.

    Attributes
    ----------
    restarts : int
        How many times the child was replaced.
    """

    def __init__(self, planner: Planner, *, deadline: float = 0.5, start_timeout: float = 60.0, batch: bool = False):
        self.name = getattr(planner, "name", type(planner).__name__)
        self._planner = planner
        self.deadline = float(deadline)
        self.start_timeout = float(start_timeout)
        self.batch = bool(batch)
        self._ctx = mp.get_context("spawn")
        # Invariants: _proc and _conn are set and cleared together; _ready (the child said
        # so) and _busy_since (a request is in flight) are only ever set while they are set.
        self._proc: SpawnProcess | None = None
        self._conn: _Conn | None = None
        self._ready = False
        self._busy_since: float | None = None
        self._lost: PlanReply | None = None  # owed for a request lost with its child, once
        self._started_at = 0.0
        self._next_start = 0.0
        self._failures = 0
        self.restarts = 0
        self.events: list[str] = []
        self._closed = False
        self._start()
        self._finalizer = weakref.finalize(self, PlannerWorker._finalize, self._proc_box)
        _LIVE.add(self)

    # The finalizer must not hold ``self``; it kills whatever child is current.
    @property
    def _proc_box(self) -> list[SpawnProcess | None]:
        if not hasattr(self, "_box"):
            self._box: list[SpawnProcess | None] = [None]
        return self._box

    @staticmethod
    def _finalize(box: list[SpawnProcess | None]) -> None:
        _kill(box[0])

    def _start(self) -> None:
        conn, child = self._ctx.Pipe()
        proc = self._ctx.Process(
            target=_serve, args=(self._planner, child, self.batch), name=f"kinoplan-{self.name}", daemon=True
        )
        proc.start()
        child.close()
        self._proc, self._conn = proc, conn
        self._proc_box[0] = proc
        self._ready = False
        self._busy_since = None
        self._started_at = time.monotonic()

    def _restart(self, why: str) -> None:
        """Kill the child (``why``: ``"died"``, ``"hung"``, ``"start_timeout"``) and
        schedule a new one; a request in flight is lost with it, and :meth:`poll` owes
        its unsolved reply."""
        self.events.append(why)
        busy_since = self._busy_since
        if busy_since is not None:
            status = ReplyStatus.WORKER_DIED if why == "died" else ReplyStatus.WORKER_HUNG
            waited = (time.monotonic() - busy_since) * 1e3
            self._lost = _unsolved(status, waited)
        _kill(self._proc)
        if self._conn is not None:
            self._conn.close()
        self._proc, self._conn = None, None
        self._proc_box[0] = None
        self._ready = False
        self._busy_since = None
        self._failures += 1
        self.restarts += 1
        # Back off after repeated failures (a child that dies at start-up must not spin).
        self._next_start = time.monotonic() + min(0.05 * 2 ** min(self._failures, 6), 2.0)

    def _watch(self) -> None:
        """Notice death, a hang or a finished start-up; restart when due."""
        now = time.monotonic()
        proc, conn = self._proc, self._conn
        if proc is None or conn is None:
            if not self._closed and now >= self._next_start:
                self._start()
            return
        if not proc.is_alive():
            self._restart("died")
            return
        if not self._ready:
            try:
                if conn.poll():
                    self._ready = conn.recv() == "ready"
            except (EOFError, OSError):
                self._restart("died")
                return
            if not self._ready and now - self._started_at > self.start_timeout:
                self._restart("start_timeout")
            return
        if self._busy_since is not None and now - self._busy_since > self.deadline:
            self._restart("hung")

    @property
    def ready(self) -> bool:
        """Whether a request can be submitted now."""
        self._watch()
        return self._ready and self._busy_since is None

    @property
    def busy(self) -> bool:
        return self._busy_since is not None

    def submit(self, request: PlanRequest) -> bool:
        """Hand ``request`` to the child; ``False`` if it is not ready or still busy."""
        if self._closed or not self.ready:
            return False
        conn = self._conn
        if conn is None:  # never: ready means a child that said so (see __init__)
            return False
        try:
            conn.send(request)
        except (BrokenPipeError, OSError):
            self._restart("died")
            return False
        self._busy_since = time.monotonic()
        return True

    def poll(self) -> PlanReply | None:
        """The reply to the request in flight, if it has arrived; never blocks.

        A request lost with its child (death or hang, noticed here or by :attr:`ready`)
        yields an unsolved reply whose status is ``WORKER_DIED`` or ``WORKER_HUNG``, once.
        """
        lost = self._lost
        if lost is not None:
            self._lost = None
            return lost
        busy_since, proc, conn = self._busy_since, self._proc, self._conn
        if busy_since is None or proc is None or conn is None:  # idle (busy implies a child)
            self._watch()
            return None
        try:
            if conn.poll():
                reply = conn.recv()
                self._busy_since = None
                self._failures = 0
                if isinstance(reply, PlanReply):
                    return reply
                return _unsolved(ReplyStatus.BAD_REPLY)
        except (EOFError, OSError):
            pass
        alive = proc.is_alive()
        hung = time.monotonic() - busy_since > self.deadline
        if alive and not hung:
            return None
        self._restart("died" if not alive else "hung")
        lost, self._lost = self._lost, None
        return lost

    def close(self) -> None:
        """Stop the child for certain: ask, wait briefly, then SIGKILL."""
        if self._closed:
            return
        self._closed = True
        proc, conn = self._proc, self._conn
        if conn is not None:
            try:
                conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        if proc is not None:
            proc.join(timeout=0.5)
            _kill(proc)
        if conn is not None:
            conn.close()
        self._proc = self._conn = None
        self._proc_box[0] = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def pid(self) -> int | None:
        return None if self._proc is None else self._proc.pid


class ThreadWorker:
    """The same face as :class:`PlannerWorker`, planning in a thread of this process."""

    def __init__(self, planner: Planner, *, deadline: float = 0.5, start_timeout: float = 60.0):
        self.name = getattr(planner, "name", type(planner).__name__)
        self._planner = planner
        self.deadline = float(deadline)
        self.restarts = 0
        self.events: list[str] = []
        self._closed = False
        self._busy_since: float | None = None
        self._start()

    def _start(self) -> None:
        self._inbox: queue.Queue = queue.Queue()
        self._outbox: queue.Queue = queue.Queue()
        inbox, outbox, planner = self._inbox, self._outbox, self._planner

        def run():
            while True:
                request = inbox.get()
                if request is None:
                    return
                outbox.put(_answer(planner, request))

        self._thread = threading.Thread(target=run, name=f"kinoplan-{self.name}", daemon=True)
        self._thread.start()

    @property
    def ready(self) -> bool:
        return not self._closed and self._busy_since is None

    @property
    def busy(self) -> bool:
        return self._busy_since is not None

    def submit(self, request: PlanRequest) -> bool:
        if not self.ready:
            return False
        self._inbox.put(request)
        self._busy_since = time.monotonic()
        return True

    def poll(self) -> PlanReply | None:
        if self._busy_since is None:
            return None
        try:
            reply = self._outbox.get_nowait()
        except queue.Empty:
            if time.monotonic() - self._busy_since <= self.deadline:
                return None
            waited = (time.monotonic() - self._busy_since) * 1e3
            self.events.append("hung")
            self.restarts += 1
            self._inbox.put(None)  # if it ever wakes up, it stops
            self._start()
            self._busy_since = None
            return _unsolved(ReplyStatus.WORKER_HUNG, waited)
        self._busy_since = None
        return reply

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._inbox.put(None)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class ProcessPlanner:
    """A synchronous wrapper: the ``Planner`` protocol served by a :class:`PlannerWorker`.

    Each call waits for the child's reply (start-up included, up to ``timeout``); a child
    that dies or hangs makes the call return an unsolved reply (``WORKER_DIED`` /
    ``WORKER_HUNG``), and the next call gets a fresh child.
    """

    def __init__(self, planner: Planner, *, timeout: float = 120.0, deadline: float = 30.0):
        self.name = getattr(planner, "name", type(planner).__name__)
        self.timeout = float(timeout)
        self._worker = PlannerWorker(planner, deadline=deadline, start_timeout=timeout)

    def __call__(self, request: PlanRequest) -> PlanReply:
        tick = time.perf_counter()
        end = time.monotonic() + self.timeout
        while not self._worker.submit(request):
            if time.monotonic() > end:
                return _unsolved(ReplyStatus.WORKER_DIED, (time.perf_counter() - tick) * 1e3)
            time.sleep(0.005)
        while True:
            reply = self._worker.poll()
            if reply is not None:
                return reply
            time.sleep(0.0005)

    def close(self) -> None:
        self._worker.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
