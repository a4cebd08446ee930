"""When the anytime planner stops: time budgets, iteration counts, external cancels.

Modelled on OMPL's ``PlannerTerminationCondition``: a condition is an object, conditions
combine with ``|`` (stop when any holds), and the planner polls it between chunks of
compiled iterations (Numba code cannot read the clock). Whatever stops the planner, it
returns the best solution found so far.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .._validation import describe, nonnegative_float, positive_int
from ..errors import InvalidInputError

__all__ = ["Termination"]


@dataclass(frozen=True)
class _Clause:
    kind: str  # "time", "iterations", "cancel"
    value: Any


class Termination:
    """A condition that ends planning early: any of its clauses holding stops the planner.

    Build clauses with :meth:`time`, :meth:`iterations` and :meth:`cancel`, combine them
    with ``|``. The planner always also stops when the tree reaches
    ``PlannerConfig.tree_size`` or ``PlannerConfig.max_iterations``.

    Examples
    --------
    >>> import threading, kinoplan as kp
    >>> stop = threading.Event()
    >>> term = kp.Termination.time(0.02) | kp.Termination.iterations(500) | kp.Termination.cancel(stop)
    >>> term
    Termination(time(0.02 s) | iterations(500) | cancel)
    >>> term.reason(elapsed_s=0.001, iterations=10) is None
    True
    >>> stop.set(); term.reason(elapsed_s=0.001, iterations=10)
    'cancel'
    """

    __slots__ = ("_clauses",)

    def __init__(self, _clauses: tuple[_Clause, ...] = ()):
        self._clauses = tuple(_clauses)

    # -- construction ------------------------------------------------------------------

    @classmethod
    def time(cls, seconds: float) -> Termination:
        """Stop once ``seconds`` [s] of wall-clock time have passed since ``plan`` was called.

        Polled between chunks of ``PlannerConfig.chunk_iterations`` iterations, so it may
        overshoot by one chunk (well under a millisecond at the defaults). How far the tree
        grows then depends on the machine: use :meth:`iterations` for reproducible runs.
        """
        return cls((_Clause("time", nonnegative_float(seconds, "seconds")),))

    @classmethod
    def iterations(cls, n: int) -> Termination:
        """Stop after ``n`` iterations (samples, goal samples and seeds each count one).

        Exact: the compiled loop is never run past ``n``, so the result is reproducible.
        """
        return cls((_Clause("iterations", positive_int(n, "n", minimum=0)),))

    @classmethod
    def cancel(cls, signal) -> Termination:
        """Stop when ``signal`` fires: a ``threading.Event`` (its ``is_set()``) or any
        callable with no arguments that returns true."""
        if hasattr(signal, "is_set") and callable(signal.is_set):
            check: Callable[[], bool] = signal.is_set
        elif callable(signal):
            check = signal
        else:
            raise InvalidInputError(f"signal: expected a threading.Event or a callable, got {describe(signal)}")
        return cls((_Clause("cancel", check),))

    @classmethod
    def never(cls) -> Termination:
        """No clause: only the tree size and the iteration cap stop the planner."""
        return cls(())

    def __or__(self, other: Termination) -> Termination:
        if not isinstance(other, Termination):
            return NotImplemented
        return Termination(self._clauses + other._clauses)

    def __repr__(self) -> str:
        parts = []
        for c in self._clauses:
            if c.kind == "time":
                parts.append(f"time({c.value:g} s)")
            elif c.kind == "iterations":
                parts.append(f"iterations({c.value})")
            else:
                parts.append("cancel")
        return f"Termination({' | '.join(parts) or 'never'})"

    # -- evaluation --------------------------------------------------------------------

    @property
    def max_iterations(self) -> int | None:
        """The smallest iteration clause, or ``None`` (the planner runs exactly up to it)."""
        n = [c.value for c in self._clauses if c.kind == "iterations"]
        return min(n) if n else None

    def reason(self, *, elapsed_s: float, iterations: int) -> str | None:
        """The kind of the first clause that holds (``"time"``, ``"iterations"``,
        ``"cancel"``), or ``None``."""
        for c in self._clauses:
            if (
                (c.kind == "time" and elapsed_s >= c.value)
                or (c.kind == "iterations" and iterations >= c.value)
                or (c.kind == "cancel" and c.value())
            ):
                return c.kind
        return None
