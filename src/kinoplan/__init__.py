"""kinoplan: real-time kinodynamic planning and tracking for omnidirectional robots
among moving obstacles (RoboCup Middle Size League).

The public names below are the contract that code outside the repository calls (the
README's "Library" and "Your own robot loop"; tests/test_public_api.py holds them to it).
They are imported lazily so that ``import kinoplan`` stays fast and front ends (plots,
CLI) load only when used.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    "InvalidInputError": "kinoplan.errors",
    "Trajectory": "kinoplan.trajectory",
    "DoubleIntegrator": "kinoplan.dynamics.double_integrator",
    "TranslationLimits": "kinoplan.dynamics.limits",
    "rotation_profile": "kinoplan.dynamics.rotation",
    "RotationProfile": "kinoplan.dynamics.rotation",
    "MovingCircle": "kinoplan.world.obstacles",
    "TrajectoryObstacle": "kinoplan.world.obstacles",
    "Field": "kinoplan.world.field",
    "World": "kinoplan.world.world",
    "PlannerConfig": "kinoplan.planning.config",
    "plan": "kinoplan.planning.rrt_star",
    "PlanResult": "kinoplan.planning.result",
    "PlanStatus": "kinoplan.planning.result",
    "Termination": "kinoplan.planning.termination",
    "PITracker": "kinoplan.tracking.pi_tracker",
    "TrackerConfig": "kinoplan.tracking.pi_tracker",
    "PoseReference": "kinoplan.tracking.reference",
    "braking_trajectory": "kinoplan.dynamics.braking",
    "PlanTree": "kinoplan.planning.result",
    "Simulator": "kinoplan.sim.simulator",
    "SimConfig": "kinoplan.sim.config",
    "paper_scenario": "kinoplan.sim.scenarios",
    "OnlineConfig": "kinoplan.online.config",
    "Navigator": "kinoplan.online.navigator",
    "NavStatus": "kinoplan.online.navigator",
    "Command": "kinoplan.online.navigator",
    "RobotLimits": "kinoplan.limits",
    "run_episode": "kinoplan.online.loop",
    "make_planner": "kinoplan.online.planners",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


# The same lazy namespace as kinoplan._lazy gives the subpackages, written out here so
# that `import kinoplan` reads one module only.
def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'kinoplan' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
