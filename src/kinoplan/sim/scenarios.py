"""Ready-made episodes: the paper's dynamic simulation experiment (§IV-D)."""

from __future__ import annotations

import dataclasses

import numpy as np

from .._validation import describe
from ..errors import InvalidInputError
from .config import Behaviour, SimConfig
from .simulator import Simulator

__all__ = ["PAPER_GOAL", "PAPER_START_POSE", "paper_config", "paper_scenario"]

#: Corner to corner of the 18 x 12 m play area, 1 m inside its lines (paper §IV-D:
#: "from one corner of the field to another corner").
PAPER_START_POSE = (-8.0, -5.0, 0.0)
PAPER_GOAL = (8.0, 5.0)

# Eight other robots: half of them cross the straight start-goal path (the situations
# the planner must anticipate), three wander, one chases the controlled robot.
_PAPER_BEHAVIOURS = (
    Behaviour.CROSS,
    Behaviour.WANDER,
    Behaviour.CROSS,
    Behaviour.WANDER,
    Behaviour.CROSS,
    Behaviour.CHASE,
    Behaviour.CROSS,
    Behaviour.WANDER,
)


def paper_config(**overrides) -> SimConfig:
    """The :class:`SimConfig` of the paper's experiment (60 Hz, MSL field, 8 robots of
    mixed behaviours at up to 1.5 m/s), with keyword ``overrides``."""
    base = SimConfig(n_obstacles=8, behaviours=_PAPER_BEHAVIOURS)
    try:
        return dataclasses.replace(base, **overrides)
    except TypeError as exc:
        raise InvalidInputError(f"overrides: expected SimConfig fields, got {sorted(overrides)} ({exc})") from None


def paper_scenario(seed: np.random.Generator | int | None = 0, *, config: SimConfig | None = None) -> Simulator:
    """A fresh :class:`Simulator` of the paper's dynamic experiment.

    The controlled robot starts at rest at (-8, -5) with heading 0 and must reach
    (8, 5), the opposite corner of the play area, while 8 other robots move in between:
    4 crossing its straight path, 3 wandering, 1 chasing it.

    Parameters
    ----------
    seed : int or numpy.random.Generator or None, default 0
        Obstacle placement and motion; the same seed gives the same episode.
    config : SimConfig, optional
        Defaults to :func:`paper_config()`.

    Examples
    --------
    >>> sim = paper_scenario(3)
    >>> sim.start_pose.tolist(), sim.goal.tolist(), len(sim.obstacle_behaviours)
    ([-8.0, -5.0, 0.0], [8.0, 5.0], 8)
    """
    if config is None:
        config = paper_config()
    elif not isinstance(config, SimConfig):
        raise InvalidInputError(f"config: expected a SimConfig, got {describe(config)}")
    return Simulator(config, PAPER_START_POSE, PAPER_GOAL, seed)
