"""The safe fallback motion: brake to rest along the current velocity.

When no plan is available (planner failed, raised or ran late) the robot must not keep
driving blindly. Constant deceleration ``a`` opposite to the velocity is one exact
cubic edge with ``c3 = 0`` (``p = p0 + v0 s - a v̂ s² / 2`` until ``s = |v0| / a``),
followed by rest.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_states, finite_float, positive_float
from ..errors import InvalidInputError
from ..trajectory import Trajectory, all_fit, hold_arrays, representable

__all__ = ["braking_from", "braking_trajectory"]


def braking_trajectory(state, t0: float = 0.0, decel: float = 3.0, hold: float = 1.0) -> Trajectory:
    """Brake from ``state`` ``[x, y, vx, vy]`` at absolute time ``t0`` to rest at ``decel``
    [m/s²], then stand still for ``hold`` seconds.

    Examples
    --------
    >>> import kinoplan as kp
    >>> from kinoplan.dynamics.braking import braking_trajectory
    >>> b = braking_trajectory([0.0, 0.0, 2.0, 0.0], t0=1.0, decel=4.0)
    >>> float(b.knots[1]), b.end.tolist()
    (1.5, [0.5, 0.0, 0.0, 0.0])
    """
    state = as_states(state, "state")
    if state.shape != (4,):
        raise InvalidInputError(f"state: expected shape (4,), got {state.shape}")
    t0 = finite_float(t0, "t0")
    decel = positive_float(decel, "decel")
    hold = positive_float(hold, "hold")
    return braking_from(state, t0, decel, hold)


def braking_from(state: np.ndarray, t0: float, decel: float, hold: float = 1.0) -> Trajectory:
    """:func:`braking_trajectory` on arguments already checked: ``state`` a finite float64
    array of shape (4,), ``t0`` a finite float, ``decel`` and ``hold`` positive floats (as
    the planner's result has them, its entry point having checked its own). Only what
    float64 cannot hold of the motion is still refused."""
    speed = float(np.hypot(state[2], state[3]))
    if speed == 0.0:
        knots, c = hold_arrays(state, t0, hold)
    else:
        t_stop = speed / decel
        c = np.zeros((2, 2, 4))
        c[0, :, 0] = state[:2]
        c[0, :, 1] = state[2:]
        with np.errstate(over="ignore"):  # refused just below
            c[0, :, 2] = -0.5 * decel * state[2:] / speed
            c[1, :, 0] = state[:2] + 0.5 * state[2:] * t_stop  # distance v^2 / (2a) along v
            knots = np.array([t0, t0 + t_stop, t0 + t_stop + hold])
    # No edge lasts longer than the whole motion, so one bound on the largest coefficient
    # (all_fit, False for an infinite or NaN span) settles it on any field; the per-edge
    # check runs only otherwise.
    if all_fit(float(np.abs(c).max()), float(knots[-1]) - t0):
        return Trajectory._trusted(knots, c)
    if not (np.all(np.isfinite(knots)) and np.all(representable(c, np.diff(knots)))):
        raise InvalidInputError(
            f"state: expected a state whose braking motion float64 can hold (v^2 / (2 decel) finite), "
            f"got {state.tolist()} with decel={decel!r}"
        )
    return Trajectory._trusted(knots, c)
