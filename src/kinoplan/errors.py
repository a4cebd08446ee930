"""Exceptions raised at kinoplan's public boundary.

Only bad *input* raises. Situations a robot meets during a match (no path, start in
collision, planner late) are reported as statuses on results, never as exceptions.
"""

from __future__ import annotations

__all__ = ["InvalidInputError"]


class InvalidInputError(ValueError):
    """Bad input at a public function: the message names the argument, what was
    expected and what arrived, e.g. ``"r: expected a finite number > 0, got -1.0"``."""
