"""kinoplan.world: obstacles and their prediction, the field, and exact collision checks.

* :mod:`~kinoplan.world.obstacles` — the :class:`ObstacleModel` seam and its models:
  :class:`MovingCircle` (constant velocity, paper II-D; optionally with a radius that
  grows with prediction time) and :class:`TrajectoryObstacle` (a known teammate plan).
* :mod:`~kinoplan.world.field` — :class:`Field`, the rectangle the robot must stay in.
* :mod:`~kinoplan.world.world` — :class:`World`: first contact, clearance, small queries.
* :mod:`~kinoplan.world.collision` — the Bernstein-subdivision kernels, Numba-compiled
  (``edge_first_contact``) and vectorised numpy (``first_contact_batch``).
* :mod:`~kinoplan.world.clearance` — exact minimum clearance per edge.
"""

from __future__ import annotations

from .collision import TIME_RESOLUTION, PackedWorld, edge_first_contact, edges_first_contact
from .field import Field
from .obstacles import MotionPieces, MovingCircle, ObstacleModel, TrajectoryObstacle
from .world import Clearance, World

__all__ = [
    "TIME_RESOLUTION",
    "Clearance",
    "Field",
    "MotionPieces",
    "MovingCircle",
    "ObstacleModel",
    "PackedWorld",
    "TrajectoryObstacle",
    "World",
    "edge_first_contact",
    "edges_first_contact",
]
