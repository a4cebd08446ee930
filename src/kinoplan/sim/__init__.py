"""kinoplan.sim: a 60 Hz simulator of an omnidirectional MSL robot among moving robots.

It stands in for the paper's Gazebo experiment (§IV-D): body-frame velocity commands
(paper eq. 1) go through an actuator model (lag, acceleration limits, noise); the other
robots wander, cross the controlled robot's path or chase it; contacts and clearance are
recorded. Randomness comes only from the ``rng`` passed in.
"""

from .config import Behaviour, ObstacleSpec, SimConfig
from .contacts import swept_clearance
from .protocol import SimConfigLike, SimulatorLike
from .robot import OmniRobot
from .scenarios import PAPER_GOAL, PAPER_START_POSE, paper_config, paper_scenario
from .simulator import ContactEvent, SimHistory, SimSnapshot, Simulator, place_obstacles

__all__ = [
    "PAPER_GOAL",
    "PAPER_START_POSE",
    "Behaviour",
    "ContactEvent",
    "ObstacleSpec",
    "OmniRobot",
    "SimConfig",
    "SimConfigLike",
    "SimHistory",
    "SimSnapshot",
    "Simulator",
    "SimulatorLike",
    "paper_config",
    "paper_scenario",
    "place_obstacles",
    "swept_clearance",
]
