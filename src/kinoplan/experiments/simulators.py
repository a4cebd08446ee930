"""Which simulator an experiment runs in: ``--sim kinematic`` or ``--sim mujoco``.

Both build the paper's scenario (:func:`kinoplan.sim.paper_scenario`,
:func:`kinoplan.physics.paper_scenario`) with the same obstacle placement for the same
seed, and both have the face :class:`kinoplan.sim.SimulatorLike`, so the episode runner
and the figures do not care which one ran.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._validation import describe
from ..errors import InvalidInputError
from ..sim import ObstacleSpec, SimConfig, paper_config, paper_scenario

__all__ = ["SIMULATORS", "make_simulator", "rendered_frames", "simulator_metrics"]

SIMULATORS = ("kinematic", "mujoco")


def make_simulator(kind: str, seed, config: SimConfig | None = None, *, physics=None):
    """A fresh simulator of the paper's experiment.

    Parameters
    ----------
    kind : {"kinematic", "mujoco"}
    seed : int or numpy.random.Generator or None
        The episode's randomness (placement and obstacle motion).
    config : SimConfig, optional
        Defaults to :func:`kinoplan.sim.paper_config()`.
    physics : kinoplan.physics.PhysicsConfig, optional
        For ``"mujoco"`` only.
    """
    if kind == "kinematic":
        if physics is not None:
            raise InvalidInputError("physics: only the mujoco simulator takes a PhysicsConfig, got one for kinematic")
        return paper_scenario(seed, config=config)
    if kind == "mujoco":
        # Lazy import: optional extra (mujoco).
        from ..physics import paper_scenario as physics_scenario

        return physics_scenario(seed, config=config, physics=physics)
    raise InvalidInputError(f"sim: expected one of {SIMULATORS}, got {describe(kind)}")


def simulator_metrics(sim) -> dict:
    """``{"simulator": ...}`` plus whatever extra metrics the simulator reports (MuJoCo:
    contact impulse and force, wheel saturation; see
    :meth:`kinoplan.physics.MujocoSimulator.extra_metrics`)."""
    extra = getattr(sim, "extra_metrics", None)
    return {"simulator": "kinematic", **(extra() if callable(extra) else {})}


def rendered_frames(
    result, out: Path, *, config: SimConfig | None = None, every: float = 1.4, size: tuple[int, int] = (960, 600)
) -> list[Path]:
    """MuJoCo's rendered view of a finished episode, one frame every ``every`` seconds,
    written as ``out/frame_<t>s.png``; returns the paths.

    The scene is rebuilt for the episode's obstacles (radius ``config.obstacle_radius``)
    and posed from ``result.history``, so it also renders an episode that ran in the
    kinematic simulator. Needs an OpenGL context (``MUJOCO_GL=egl`` headless) and Pillow
    (the ``plots`` extra).
    """
    from PIL import Image

    # Lazy import: optional extra (mujoco).
    from ..physics import MujocoSimulator

    history = result.history
    n = history.obstacle_positions.shape[1]
    config = config or paper_config(n_obstacles=n)
    specs = [ObstacleSpec(position=tuple(p)) for p in history.obstacle_positions[0]]
    sim = MujocoSimulator(config, history.robot_pose[0], np.asarray(result.goal)[:2], 0, obstacles=specs)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    try:
        for t in np.arange(0.0, float(history.t[-1]) + 1e-9, every):
            k = min(int(np.searchsorted(history.t, t - 1e-9)), len(history.t) - 1)
            image = sim.render_state(
                history.robot_pose[k], history.obstacle_positions[k], width=size[0], height=size[1]
            )
            path = out / f"frame_{t:04.1f}s.png"
            Image.fromarray(image).save(path)
            paths.append(path)
    finally:
        sim.close()
    return paths
