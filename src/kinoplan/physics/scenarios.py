"""The paper's dynamic experiment (§IV-D) in MuJoCo."""

from __future__ import annotations

import numpy as np

from .._validation import describe
from ..errors import InvalidInputError
from ..sim.config import SimConfig
from ..sim.scenarios import PAPER_GOAL, PAPER_START_POSE, paper_config
from .config import PhysicsConfig
from .simulator import MujocoSimulator

__all__ = ["paper_scenario"]


def paper_scenario(
    seed: np.random.Generator | int | None = 0,
    *,
    config: SimConfig | None = None,
    physics: PhysicsConfig | None = None,
) -> MujocoSimulator:
    """A fresh :class:`MujocoSimulator` of the paper's dynamic experiment: the robot at
    rest at (-8, -5) facing +x, the goal at (8, 5), 8 robots in between (4 crossing, 3
    wandering, 1 chasing); the same placement as :func:`kinoplan.sim.paper_scenario`
    for the same seed.

    Parameters
    ----------
    seed : int or numpy.random.Generator or None, default 0
    config : SimConfig, optional
        Defaults to :func:`kinoplan.sim.paper_config()`.
    physics : PhysicsConfig, optional

    Examples
    --------
    >>> sim = paper_scenario(3)
    >>> sim.start_pose.tolist(), sim.goal.tolist(), len(sim.obstacle_behaviours), sim.substeps
    ([-8.0, -5.0, 0.0], [8.0, 5.0], 8, 9)
    """
    if config is None:
        config = paper_config()
    elif not isinstance(config, SimConfig):
        raise InvalidInputError(f"config: expected a SimConfig, got {describe(config)}")
    return MujocoSimulator(config, PAPER_START_POSE, PAPER_GOAL, seed, physics=physics)
