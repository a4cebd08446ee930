"""The pitch: a rectangle centred at the origin that the robot's centre must stay in."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import as_array, positive_float
from ..errors import InvalidInputError

__all__ = ["Field"]


@dataclass(frozen=True)
class Field:
    """A rectangular field ``[-length/2, length/2] x [-width/2, width/2]`` [m].

    The robot's centre must stay strictly inside; :meth:`kinoplan.World.first_contact`
    reports the first time it reaches a line. ``length``/``width`` are the whole floor the
    robot may use (play area plus run-off); ``play_length``/``play_width`` are the area
    of play inside it, kept for drawing (default: the whole field).

    Parameters
    ----------
    length, width : float
        Size along x and y [m]. Defaults 22 x 14: the MSL floor (see :meth:`msl`).
    play_length, play_width : float, optional
        Size of the area of play [m], at most ``length``/``width``.

    Examples
    --------
    >>> import kinoplan as kp
    >>> f = kp.Field.msl()
    >>> (f.length, f.width, f.play_length, f.play_width)
    (22.0, 14.0, 18.0, 12.0)
    >>> f.bounds
    (-11.0, 11.0, -7.0, 7.0)
    >>> f.contains([[0.0, 0.0], [11.5, 0.0]])
    array([ True, False])
    """

    length: float = 22.0
    width: float = 14.0
    play_length: float | None = None
    play_width: float | None = None

    def __post_init__(self):
        length = positive_float(self.length, "length")
        width = positive_float(self.width, "width")
        play_length = length if self.play_length is None else positive_float(self.play_length, "play_length")
        play_width = width if self.play_width is None else positive_float(self.play_width, "play_width")
        if play_length > length:
            raise InvalidInputError(f"play_length: expected at most length = {length}, got {play_length}")
        if play_width > width:
            raise InvalidInputError(f"play_width: expected at most width = {width}, got {play_width}")
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "width", width)
        object.__setattr__(self, "play_length", play_length)
        object.__setattr__(self, "play_width", play_width)

    @classmethod
    def msl(cls) -> Field:
        """The RoboCup MSL field: 18 x 12 m of play inside a 22 x 14 m floor with run-off."""
        return cls(length=22.0, width=14.0, play_length=18.0, play_width=12.0)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` of the whole field [m]."""
        return (-0.5 * self.length, 0.5 * self.length, -0.5 * self.width, 0.5 * self.width)

    @property
    def play_bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` of the area of play [m]."""
        pl, pw = self.play_length, self.play_width
        assert pl is not None and pw is not None  # __post_init__ fills them in
        return (-0.5 * pl, 0.5 * pl, -0.5 * pw, 0.5 * pw)

    def contains(self, points) -> np.ndarray:
        """Whether positions ``points`` (..., 2) lie strictly inside the field -> (...) bool."""
        p = as_array(points, "points", last=2)
        return (np.abs(p[..., 0]) < 0.5 * self.length) & (np.abs(p[..., 1]) < 0.5 * self.width)
