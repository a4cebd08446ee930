"""When the anytime planner stops: composable predicates over the planner's progress.

Modelled on OMPL's ``PlannerTerminationCondition``: a condition is an object that the
planner asks "should I stop now, and why?" with a :class:`Progress` snapshot. Leaves are
a wall-clock budget, an iteration count, a node count, "a solution was found" and an
external cancel; ``a | b`` stops when either holds (OMPL's ``plannerOrTerminationCondition``),
``a & b`` when both do (``plannerAndTerminationCondition``). The planner polls the
condition between chunks of compiled iterations (Numba code cannot read the clock), and
asks it where the next poll must fall so that count conditions stop exactly. Whatever
stops the planner, it returns the best solution found so far.

The planner's own limits (``PlannerConfig.tree_size``, ``max_iterations``) are conditions
of the same kind, joined to the caller's with ``|``
(:func:`kinoplan.planning.rrt_star.plan`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

from .._validation import describe, nonnegative_float, positive_int
from ..errors import InvalidInputError
from ..status import StopReason

__all__ = ["Progress", "Termination"]


class Progress(NamedTuple):
    """What the planner has done so far, as termination conditions see it.

    Attributes
    ----------
    elapsed_s : float
        Wall-clock time since :func:`kinoplan.plan` was called [s].
    iterations : int
        Loop iterations so far (samples, goal samples and seeds each count one).
    nodes : int
        Nodes in the tree (the start included, the goal leaf not).
    solved : bool
        Whether the goal has been reached.
    """

    elapsed_s: float = 0.0
    iterations: int = 0
    nodes: int = 1
    solved: bool = False


class Termination:
    """A condition that ends planning: :meth:`reason` is the :class:`StopReason` when it
    holds, ``None`` while the planner should go on.

    Build leaves with :meth:`time`, :meth:`iterations`, :meth:`nodes`, :meth:`solution`
    and :meth:`cancel`; combine them with ``|`` (any) and ``&`` (all). The planner always
    also stops when the tree reaches ``PlannerConfig.tree_size`` or after
    ``PlannerConfig.max_iterations``. A condition of your own is a subclass that
    overrides :meth:`reason` (and :meth:`next_poll`, if it must stop at an exact count).

    Examples
    --------
    >>> import threading, kinoplan as kp
    >>> from kinoplan.planning.termination import Progress
    >>> stop = threading.Event()
    >>> term = kp.Termination.time(0.02) | kp.Termination.iterations(500) | kp.Termination.cancel(stop)
    >>> term
    Termination(time(0.02 s) | iterations(500) | cancel)
    >>> term.reason(Progress(elapsed_s=0.001, iterations=10)) is None
    True
    >>> stop.set(); term.reason(Progress(elapsed_s=0.001, iterations=10))
    <StopReason.CANCEL: 'cancel'>

    Stop at the first solution, but not before 200 iterations:

    >>> first = kp.Termination.solution() & kp.Termination.iterations(200)
    >>> first.reason(Progress(iterations=50, solved=True)) is None
    True
    >>> first.reason(Progress(iterations=200, solved=True)) == "iterations"
    True
    """

    __slots__ = ()

    # -- the predicate ------------------------------------------------------------------

    def reason(self, progress: Progress) -> StopReason | None:
        """The reason to stop now, or ``None`` to go on."""
        return None

    def next_poll(self, progress: Progress) -> int | None:
        """The iteration count by which the planner must ask again, or ``None`` (any
        time): what lets :meth:`iterations` and :meth:`nodes` stop exactly."""
        return None

    def check(self, progress: Progress) -> tuple[StopReason | None, int | None]:
        """:meth:`reason` and, while it is ``None``, :meth:`next_poll`, in one call (the
        planner asks this once per chunk)."""
        why = self.reason(progress)
        return (why, None) if why is not None else (None, self.next_poll(progress))

    # -- construction ------------------------------------------------------------------

    @staticmethod
    def time(seconds: float) -> Termination:
        """Stop once ``seconds`` [s] of wall-clock time have passed since ``plan`` was called.

        Polled between chunks of ``PlannerConfig.chunk_iterations`` iterations, so it may
        overshoot by one chunk (well under a millisecond at the defaults). How far the tree
        grows then depends on the machine: use :meth:`iterations` for reproducible runs.
        """
        return _TimeBudget(nonnegative_float(seconds, "seconds"))

    @staticmethod
    def iterations(n: int) -> Termination:
        """Stop after ``n`` iterations (samples, goal samples and seeds each count one).

        Exact: the compiled loop is never run past ``n``, so the result is reproducible.
        """
        return _IterationCount(positive_int(n, "n", minimum=0))

    @staticmethod
    def nodes(n: int) -> Termination:
        """Stop once the tree holds ``n`` nodes (the start included), below
        ``PlannerConfig.tree_size``. Exact, as :meth:`iterations`."""
        return _NodeCount(positive_int(n, "n", minimum=1))

    @staticmethod
    def solution() -> Termination:
        """Stop as soon as the goal is reached (checked between chunks, so the tree may
        improve the first solution for up to one chunk)."""
        return _SolutionFound()

    @staticmethod
    def cancel(signal: object) -> Termination:
        """Stop when ``signal`` fires: a ``threading.Event`` (its ``is_set()``) or any
        callable with no arguments that returns true."""
        is_set = getattr(signal, "is_set", None)
        if callable(is_set):
            check: Callable[[], object] = is_set
        elif callable(signal):
            check = signal
        else:
            raise InvalidInputError(f"signal: expected a threading.Event or a callable, got {describe(signal)}")
        return _Cancel(check)

    @staticmethod
    def never() -> Termination:
        """No condition: only the tree size and the iteration cap stop the planner."""
        return _Never()

    def __or__(self, other: Termination) -> Termination:
        if not isinstance(other, Termination):
            return NotImplemented
        return _AnyOf(_parts(self, _AnyOf) + _parts(other, _AnyOf))

    def __and__(self, other: Termination) -> Termination:
        if not isinstance(other, Termination):
            return NotImplemented
        if isinstance(self, _Never) or isinstance(other, _Never):
            return _Never()  # "and never" never holds
        return _AllOf(_parts(self, _AllOf) + _parts(other, _AllOf))

    def __repr__(self) -> str:
        return f"Termination({self._text()})"

    def _text(self) -> str:
        return type(self).__name__


def _parts(term: Termination, kind: type) -> tuple[Termination, ...]:
    """``term``'s members when it is already a ``kind`` combination (keeps ``a | b | c`` flat)."""
    if isinstance(term, _Never):
        return ()
    if isinstance(term, (_AnyOf, _AllOf)) and isinstance(term, kind):
        return term.parts
    return (term,)


class _Never(Termination):
    __slots__ = ()

    def _text(self) -> str:
        return "never"


class _TimeBudget(Termination):
    __slots__ = ("seconds",)

    def __init__(self, seconds: float):
        self.seconds = seconds

    def reason(self, progress: Progress) -> StopReason | None:
        return StopReason.TIME if progress.elapsed_s >= self.seconds else None

    def _text(self) -> str:
        return f"time({self.seconds:g} s)"


class _IterationCount(Termination):
    __slots__ = ("n", "why")

    def __init__(self, n: int, why: StopReason = StopReason.ITERATIONS):
        self.n, self.why = n, why

    def reason(self, progress: Progress) -> StopReason | None:
        return self.why if progress.iterations >= self.n else None

    def next_poll(self, progress: Progress) -> int | None:
        return self.n if progress.iterations < self.n else None

    def _text(self) -> str:
        return f"iterations({self.n})" if self.why is StopReason.ITERATIONS else f"{self.why}({self.n})"


class _NodeCount(Termination):
    __slots__ = ("exact", "n", "why")

    def __init__(self, n: int, why: StopReason = StopReason.NODES, *, exact: bool = True):
        self.n, self.why, self.exact = n, why, exact

    def reason(self, progress: Progress) -> StopReason | None:
        return self.why if progress.nodes >= self.n else None

    def next_poll(self, progress: Progress) -> int | None:
        if not self.exact or progress.nodes >= self.n:
            return None
        # An iteration adds at most one node: the count cannot be reached sooner.
        return progress.iterations + (self.n - progress.nodes)

    def _text(self) -> str:
        return f"nodes({self.n})" if self.why is StopReason.NODES else f"{self.why}({self.n})"


class _SolutionFound(Termination):
    __slots__ = ()

    def reason(self, progress: Progress) -> StopReason | None:
        return StopReason.SOLUTION if progress.solved else None

    def _text(self) -> str:
        return "solution"


class _Cancel(Termination):
    __slots__ = ("fired",)

    def __init__(self, fired: Callable[[], object]):
        self.fired = fired

    def reason(self, progress: Progress) -> StopReason | None:
        return StopReason.CANCEL if self.fired() else None

    def _text(self) -> str:
        return "cancel"


class _AnyOf(Termination):
    """Holds when any member holds; the reason is the first member's that holds."""

    __slots__ = ("parts",)

    def __init__(self, parts: tuple[Termination, ...]):
        self.parts = parts

    def reason(self, progress: Progress) -> StopReason | None:
        for part in self.parts:
            why = part.reason(progress)
            if why is not None:
                return why
        return None

    def next_poll(self, progress: Progress) -> int | None:
        polls = [n for n in (p.next_poll(progress) for p in self.parts) if n is not None]
        return min(polls) if polls else None

    def check(self, progress: Progress) -> tuple[StopReason | None, int | None]:
        # One pass, no lists: this runs once per chunk of the planner's compiled loop.
        soonest = None
        for part in self.parts:
            why = part.reason(progress)
            if why is not None:
                return why, None
            n = part.next_poll(progress)
            if n is not None and (soonest is None or n < soonest):
                soonest = n
        return None, soonest

    def _text(self) -> str:
        return " | ".join(p._text() for p in self.parts) or "never"


class _AllOf(Termination):
    """Holds when every member holds (read ``a & b`` as "a, and then b": the reason is
    the last member's)."""

    __slots__ = ("parts",)

    def __init__(self, parts: tuple[Termination, ...]):
        self.parts = parts

    def reason(self, progress: Progress) -> StopReason | None:
        why = None
        for part in self.parts:
            why = part.reason(progress)
            if why is None:
                return None
        return why

    def next_poll(self, progress: Progress) -> int | None:
        polls = [n for n in (p.next_poll(progress) for p in self.parts) if n is not None]
        return min(polls) if polls else None

    def _text(self) -> str:
        return " & ".join(f"({p._text()})" if isinstance(p, _AnyOf) else p._text() for p in self.parts) or "never"


def with_planner_limits(termination: Termination | None, tree_size: int, max_iterations: int) -> Termination:
    """``termination`` joined with the planner's own stops: the tree size first, then the
    caller's condition, then the iteration cap (the order in which reasons are reported)."""
    inner = _parts(termination, _AnyOf) if termination is not None else ()
    # The compiled loop itself stops at the tree size: no extra polls for it.
    first = _NodeCount(tree_size, StopReason.TREE_SIZE, exact=False)
    last = _IterationCount(max_iterations, StopReason.MAX_ITERATIONS)
    return _AnyOf((first, *inner, last))
