"""The MuJoCo scene as MJCF text: carpet, MSL lines, boards, the robot and the others.

Every robot moves in the plane: two world slide joints (and, for the controlled robot,
a hinge about the vertical), so it cannot tip or bounce and its pose is read straight
from ``qpos``. Its collision shape is a sphere at mid-height whose radius is the robot's
radius: between bodies at the same height that is exactly the planar disc the planner
assumes, and sphere-sphere and sphere-box are MuJoCo's cheapest contacts. What one sees
is a cylinder drawn as a *site* (MuJoCo draws sites and never collides them; visual
geoms would still cost a little in every step's collision pass).

Collision bits (MuJoCo collides two geoms when ``contype`` of one meets ``conaffinity``
of the other): the robot is ``1/1``, obstacles ``2/1`` (``2/3`` when they collide with
each other), boards ``1/0``; the carpet collides with nothing, since the planar joints
hold every body at its height and the wheels' traction is modelled by their actuators.

The controlled robot's wheels are ``velocity`` actuators on sites at the wheels' contact
points, acting along the drive direction: a wheel speed loop of gain ``kv`` whose
set-point (``ctrl``, a rim speed) is limited to the wheel speed limit and whose force to
the torque (and traction) limit. Obstacles are pushed by ``motor`` actuators on their
slides. A ``touch`` sensor on a sphere just around the robot's collision sphere sums the
normal forces on it, so a step without contact on the robot costs one number to check.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..sim.config import SimConfig
from .config import PhysicsConfig

__all__ = ["ROBOT_HEIGHT", "build_mjcf"]

#: Height of the robots' bodies [m] (MSL: at most 0.8 m; most are about 0.6-0.7 m).
ROBOT_HEIGHT = 0.6

# MSL field markings (rules 2024; drawn as sites, as all visuals): 12.5 cm lines, 2 m centre circle radius, penalty area
# 6.5 m x 2.25 m, goal area 3.5 m x 0.75 m, on the 18 x 12 m field inside the carpet.
_LINE = 0.125
_PLAY = (18.0, 12.0)


def _f(*values: float) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def _line(x0: float, y0: float, x1: float, y1: float) -> str:
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    length = math.hypot(x1 - x0, y1 - y0)
    angle = math.degrees(math.atan2(y1 - y0, x1 - x0))
    return (
        f'<site type="box" size="{_f(0.5 * length + 0.5 * _LINE, 0.5 * _LINE, 0.001)}" pos="{_f(cx, cy, 0.001)}" '
        f'euler="0 0 {angle:.6g}" material="line"/>'
    )


def _markings() -> list[str]:
    hx, hy = 0.5 * _PLAY[0], 0.5 * _PLAY[1]
    out = [_line(-hx, -hy, hx, -hy), _line(hx, -hy, hx, hy), _line(hx, hy, -hx, hy), _line(-hx, hy, -hx, -hy)]
    out.append(_line(0.0, -hy, 0.0, hy))
    n = 32
    for k in range(n):
        a0, a1 = 2.0 * math.pi * k / n, 2.0 * math.pi * (k + 1) / n
        out.append(_line(2.0 * math.cos(a0), 2.0 * math.sin(a0), 2.0 * math.cos(a1), 2.0 * math.sin(a1)))
    for side in (-1.0, 1.0):
        for depth, width in ((2.25, 6.5), (0.75, 3.5)):
            x0, x1 = side * hx, side * (hx - depth)
            out += [_line(x0, -width / 2, x1, -width / 2), _line(x1, -width / 2, x1, width / 2)]
            out.append(_line(x1, width / 2, x0, width / 2))
    return out


def _boards(config: SimConfig, physics: PhysicsConfig) -> list[str]:
    hx, hy, t, h = 0.5 * config.field_length, 0.5 * config.field_width, 0.05, 0.5 * physics.wall_height
    walls = [
        ("board_px", (hx + t, 0.0), (t, hy + 2 * t)),
        ("board_nx", (-hx - t, 0.0), (t, hy + 2 * t)),
        ("board_py", (0.0, hy + t), (hx + 2 * t, t)),
        ("board_ny", (0.0, -hy - t), (hx + 2 * t, t)),
    ]
    return [
        f'<geom name="{name}" type="box" size="{_f(sx, sy, h)}" pos="{_f(x, y, h)}" material="board" '
        f'contype="1" conaffinity="0" friction="{physics.contact_friction:.6g} 0.005 0.0001"/>'
        for name, (x, y), (sx, sy) in walls
    ]


def build_mjcf(
    config: SimConfig,
    physics: PhysicsConfig,
    obstacle_radii: Sequence[float],
    *,
    goal: tuple[float, float] = (0.0, 0.0),
    timestep: float,
    speed_gain: float,
) -> str:
    """The scene's MJCF for ``len(obstacle_radii)`` obstacle robots (all at the origin;
    the simulator sets their positions in ``qpos``)."""
    z = 0.5 * ROBOT_HEIGHT
    r = config.robot_radius
    friction = f"{physics.contact_friction:.6g} 0.005 0.0001"
    rim_speed = physics.max_wheel_speed * physics.wheel_radius
    rim_force = physics.max_rim_force()
    obstacle_affinity = 3 if config.obstacle_collisions else 1
    hx, hy = 0.5 * config.field_length, 0.5 * config.field_width

    wheels, sites, actuators = [], [], []
    for i, delta in enumerate(physics.wheel_angles()):
        px, py = physics.wheel_base * math.cos(delta), physics.wheel_base * math.sin(delta)
        heading = math.degrees(delta) + 90.0  # the site's x axis is the drive direction
        sites.append(
            f'<site name="wheel{i}" pos="{_f(px, py, -z + physics.wheel_radius)}" euler="0 0 {heading:.6g}" group="4"/>'
        )
        wheels.append(
            f'<site type="cylinder" size="{_f(physics.wheel_radius, 0.015)}" '
            f'pos="{_f(px * 1.12, py * 1.12, -z + physics.wheel_radius)}" '
            f'zaxis="{_f(math.cos(delta), math.sin(delta), 0.0)}" material="wheel"/>'
        )
        actuators.append(
            f'<velocity name="wheel{i}" site="wheel{i}" gear="1 0 0 0 0 0" kv="{speed_gain:.6g}" '
            f'ctrllimited="true" ctrlrange="{_f(-rim_speed, rim_speed)}" '
            f'forcelimited="true" forcerange="{_f(-rim_force, rim_force)}"/>'
        )

    obstacles = []
    for k, rho in enumerate(obstacle_radii):
        obstacles.append(
            f"""
    <body name="obstacle{k}" pos="0 0 {z:.6g}">
      <joint name="obstacle{k}_x" type="slide" axis="1 0 0"/>
      <joint name="obstacle{k}_y" type="slide" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="{physics.obstacle_mass:.6g}" diaginertia="1 1 1"/>
      <geom name="obstacle{k}" type="sphere" size="{rho:.6g}" contype="2" conaffinity="{obstacle_affinity}"
            friction="{friction}" group="3"/>
      <site type="cylinder" size="{_f(rho, z)}" material="opponent"/>
      <site type="cylinder" size="{_f(0.6 * rho, 0.01)}" pos="0 0 {z:.6g}" material="marker"/>
    </body>"""
        )
        actuators.append(f'<motor name="obstacle{k}_x" joint="obstacle{k}_x"/>')
        actuators.append(f'<motor name="obstacle{k}_y" joint="obstacle{k}_y"/>')

    turn_damping = physics.rolling_damping * physics.wheel_base**2
    nl = "\n      "
    return f"""<mujoco model="kinoplan-msl">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="{timestep:.9g}" integrator="implicitfast" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.65 0.8" rgb2="0.15 0.2 0.3"
             width="256" height="256"/>
    <texture name="carpet" type="2d" builtin="checker" rgb1="0.13 0.5 0.18" rgb2="0.12 0.46 0.17"
             width="512" height="512"/>
    <material name="carpet" texture="carpet" texrepeat="11 7"/>
    <material name="line" rgba="0.95 0.95 0.95 1"/>
    <material name="board" rgba="0.25 0.25 0.3 1"/>
    <material name="robot" rgba="0.95 0.8 0.1 1"/>
    <material name="opponent" rgba="0.15 0.15 0.18 1"/>
    <material name="marker" rgba="0.2 0.45 0.95 1"/>
    <material name="wheel" rgba="0.1 0.1 0.1 1"/>
    <material name="goal" rgba="0.95 0.8 0.1 0.35"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 20" dir="0.2 0.3 -1" diffuse="0.6 0.6 0.6" castshadow="true"/>
    <camera name="overview" pos="0 -12.5 11" xyaxes="1 0 0 0 0.66 0.75" fovy="50"/>
    <camera name="top" pos="0 0 21" xyaxes="1 0 0 0 1 0" fovy="45"/>
    <geom name="carpet" type="plane" size="{_f(hx, hy, 0.1)}" material="carpet" contype="0" conaffinity="0"/>
    {nl.join(_markings())}
    {nl.join(_boards(config, physics))}
    <site name="goal" type="cylinder" size="{_f(0.3, 0.005)}" pos="{_f(goal[0], goal[1], 0.005)}" material="goal"/>
    <body name="robot" pos="0 0 {z:.6g}">
      <joint name="robot_x" type="slide" axis="1 0 0" damping="{physics.rolling_damping:.6g}"/>
      <joint name="robot_y" type="slide" axis="0 1 0" damping="{physics.rolling_damping:.6g}"/>
      <joint name="robot_yaw" type="hinge" axis="0 0 1" damping="{turn_damping:.6g}"/>
      <inertial pos="0 0 0" mass="{physics.robot_mass:.6g}"
                diaginertia="{_f(physics.robot_inertia, physics.robot_inertia, physics.robot_inertia)}"/>
      <geom name="robot" type="sphere" size="{r:.6g}" contype="1" conaffinity="1" friction="{friction}" group="3"/>
      <site type="cylinder" size="{_f(r, z - physics.wheel_radius)}" pos="0 0 {physics.wheel_radius:.6g}"
            material="robot"/>
      <site type="box" size="{_f(0.5 * r, 0.04, 0.01)}" pos="{_f(0.5 * r, 0.0, z)}" material="marker"/>
      <site name="robot_touch" type="sphere" size="{r + 0.01:.6g}" group="4"/>
      {nl.join(wheels)}
      {nl.join(sites)}
    </body>{"".join(obstacles)}
  </worldbody>
  <actuator>
    {(chr(10) + "    ").join(actuators)}
  </actuator>
  <sensor>
    <touch name="robot_touch" site="robot_touch"/>
  </sensor>
</mujoco>
"""
