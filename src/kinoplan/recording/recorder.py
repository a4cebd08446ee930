"""Foxglove recording of kinoplan episodes: MCAP files and a live WebSocket server.

Every channel uses a Foxglove well-known schema (protobuf ``foxglove.*``), or a JSON
schema for the numbers that Foxglove's Plot panel draws, so a file opens in Foxglove as
it is: a 3D panel on ``/field``, ``/robot``, ``/obstacles``, ``/predictions``, ``/plan``
and ``/tree`` (fixed frame ``field``), a Plot panel on ``/tracking.error_position`` etc.

========================  ==========================  =====================================
topic                     schema                      what, when
========================  ==========================  =====================================
``/field``                ``foxglove.SceneUpdate``    floor, play area, halfway line, centre
                                                      circle, goal; once
``/tf``                   ``foxglove.FrameTransform`` ``field`` → ``base_link``; every tick
``/robot``                ``foxglove.SceneUpdate``    the robot disc and its heading, and the
                                                      reference pose it tracks; every tick
``/obstacles``            ``foxglove.SceneUpdate``    the other robots and their velocities;
                                                      every tick
``/predictions``          ``foxglove.SceneUpdate``    each obstacle's constant-velocity
                                                      prediction over the plan; every plan cycle
``/plan``                 ``foxglove.SceneUpdate``    the reference translation adopted; every
                                                      plan cycle that adopts one
``/tree``                 ``foxglove.SceneUpdate``    the RRT* tree (edges drawn as the cubics
                                                      the planner checked); cycles with a tree
``/tracking``             JSON ``kinoplan.Tracking``  tracking errors, speeds, command; every tick
``/plan_cycles``          JSON ``kinoplan.PlanCycle`` status, action, compute time; every cycle
========================  ==========================  =====================================

Times: the episode's time ``t`` [s] is logged at ``start_ns + t·10⁹`` nanoseconds
(``start_ns`` defaults to the wall clock when the recording opens), both as the MCAP log
time and as the scene entities' timestamps.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..world.field import Field

__all__ = ["CHANNELS", "Recorder", "RecordingSummary", "record_episode"]

#: Topic -> schema name, for readers and tests.
CHANNELS: dict[str, str] = {
    "/field": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransform",
    "/robot": "foxglove.SceneUpdate",
    "/obstacles": "foxglove.SceneUpdate",
    "/predictions": "foxglove.SceneUpdate",
    "/plan": "foxglove.SceneUpdate",
    "/tree": "foxglove.SceneUpdate",
    "/tracking": "kinoplan.Tracking",
    "/plan_cycles": "kinoplan.PlanCycle",
}

_TRACKING_FIELDS = (
    "t",
    "error_x",
    "error_y",
    "error_position",
    "error_heading",
    "speed",
    "ref_speed",
    "u",
    "v",
    "r",
)
_PLAN_FIELDS = {"t_snapshot": "number", "t_effect": "number", "compute_ms": "number", "status": "string"}
_PLAN_FIELDS["action"] = "string"

# Colours (r, g, b, a): the robot yellow as in kinoplan's figures, obstacles grey-blue.
_ROBOT = (1.0, 0.85, 0.1, 1.0)
_REFERENCE = (1.0, 0.85, 0.1, 0.35)
_OBSTACLE = (0.35, 0.45, 0.6, 0.9)
_PREDICTION = (0.35, 0.45, 0.6, 0.35)
_PLAN = (0.1, 0.4, 1.0, 1.0)
_TREE = (0.5, 0.5, 0.5, 0.6)
_LINES = (1.0, 1.0, 1.0, 0.8)
_GOAL = (0.1, 0.8, 0.2, 0.9)

#: Height [m] of the discs drawn for robots (MSL robots are at most 0.8 m tall).
_HEIGHT = 0.4
#: Samples per tree edge (each edge is a cubic): 3 points show its bend at field scale; the tree
#: is most of a recording's cost (hundreds of edges per plan cycle), so no more.
_EDGE_SAMPLES = 3


def _foxglove():
    try:
        # Lazy import: optional extra (foxglove), imported when a recording starts.
        import foxglove
        import foxglove.channels
        import foxglove.messages
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError('kinoplan.recording needs foxglove-sdk: pip install "kinoplan[foxglove]"') from exc
    return foxglove


def _json_schema(fox, name: str, properties: dict[str, str]):
    body = {"type": "object", "properties": {k: {"type": v} for k, v in properties.items()}}
    return fox.Schema(name=name, encoding="jsonschema", data=json.dumps(body).encode())


@dataclass(frozen=True)
class RecordingSummary:
    """What a recording wrote: its file (or ``None``), message count, wall time [s]."""

    path: Path | None
    messages: int
    wall_s: float


class Recorder:
    """One Foxglove recording: an MCAP file, a live WebSocket server, or both.

    Each recorder has its own ``foxglove.Context``, so two recordings in one process never
    mix. Messages logged with :meth:`field`, :meth:`tick` and :meth:`plan` go to every sink.

    Parameters
    ----------
    mcap : path, optional
        MCAP file to write (overwritten if it exists).
    live : bool, default False
        Start a Foxglove WebSocket server (Foxglove's "Open connection").
    host : str, default "127.0.0.1"
        Address the server binds. Loopback unless another address is asked for
        explicitly: the server has no authentication.
    port : int, default 8765
        Server port (0: any free port; see :attr:`port`).
    robot_radius : float, default 0.25
        [m].
    start_ns : int, optional
        Wall time [ns since the epoch] of ``t = 0``; default: now.

    Examples
    --------
    >>> import tempfile, os, numpy as np
    >>> from kinoplan.recording import Recorder
    >>> path = os.path.join(tempfile.mkdtemp(), "run.mcap")
    >>> with Recorder(mcap=path) as rec:
    ...     rec.tick(0.0, pose=[0, 0, 0], velocity=[0, 0, 0], ref_pose=[0, 0, 0],
    ...              ref_velocity=[0, 0, 0], command=[0, 0, 0], obstacles=np.zeros((0, 5)))
    >>> rec.messages
    4
    """

    def __init__(
        self,
        *,
        mcap: str | Path | None = None,
        live: bool = False,
        host: str = "127.0.0.1",
        port: int = 8765,
        robot_radius: float = 0.25,
        start_ns: int | None = None,
    ):
        if mcap is None and not live:
            raise InvalidInputError("Recorder: expected mcap=PATH and/or live=True, got neither")
        fox = _foxglove()
        self._fox = fox
        self._m = fox.messages
        ch = fox.channels
        self.robot_radius = float(robot_radius)
        self.start_ns = time.time_ns() if start_ns is None else int(start_ns)
        self.path = None if mcap is None else Path(mcap)
        self.messages = 0
        self._ctx = fox.Context()
        self._writer = None
        self._server = None
        self._colors: dict = {}
        self._sizes: dict = {}
        self._identity = self._m.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
        self._origin = self._m.Pose(position=self._m.Vector3(x=0.0, y=0.0, z=0.0), orientation=self._identity)
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._writer = fox.open_mcap(self.path, allow_overwrite=True, context=self._ctx)
        if live:
            self._server = fox.start_server(name="kinoplan", host=host, port=port, context=self._ctx)
        ctx = self._ctx
        scene = {name: ch.SceneUpdateChannel(name, context=ctx) for name, s in CHANNELS.items() if s.endswith("Update")}
        self._scene = scene
        self._tf = ch.FrameTransformChannel("/tf", context=ctx)
        self._tracking = fox.Channel(
            "/tracking",
            message_encoding="json",
            schema=_json_schema(fox, "kinoplan.Tracking", dict.fromkeys(_TRACKING_FIELDS, "number")),
            context=ctx,
        )
        self._cycles = fox.Channel(
            "/plan_cycles",
            message_encoding="json",
            schema=_json_schema(fox, "kinoplan.PlanCycle", _PLAN_FIELDS),
            context=ctx,
        )

    # ------------------------------------------------------------------ sinks
    @property
    def port(self) -> int | None:
        """The live server's port (useful with ``port=0``), or ``None`` without one."""
        return None if self._server is None else int(self._server.port)

    def close(self) -> None:
        """Finish the MCAP file and stop the server (idempotent)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        if self._server is not None:
            self._server.stop()
            self._server = None

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ primitives
    def _ns(self, t: float) -> int:
        return self.start_ns + round(float(t) * 1e9)

    def _stamp(self, t: float):
        ns = self._ns(t)
        return self._m.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)

    # Message objects are immutable, so colours, orientations and sizes are built once
    # and shared: about half of the cost of a tick otherwise.
    def _color(self, rgba):
        c = self._colors.get(rgba)
        if c is None:
            r, g, b, a = rgba
            c = self._colors[rgba] = self._m.Color(r=r, g=g, b=b, a=a)
        return c

    def _quat(self, theta: float):
        if theta == 0.0:
            return self._identity
        return self._m.Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * theta), w=math.cos(0.5 * theta))

    def _pose(self, x: float, y: float, z: float = 0.0, theta: float = 0.0):
        m = self._m
        return m.Pose(position=m.Vector3(x=float(x), y=float(y), z=float(z)), orientation=self._quat(theta))

    def _points(self, xy, z: float = 0.02) -> list:
        p3 = self._m.Point3
        return [p3(x=x, y=y, z=z) for x, y in np.asarray(xy, dtype=np.float64).reshape(-1, 2).tolist()]

    def _line(self, xy, rgba, *, kind: str = "LineStrip", thickness: float = 0.04, z: float = 0.02):
        m = self._m
        return m.LinePrimitive(
            type=getattr(m.LinePrimitiveLineType, kind),
            pose=self._origin,
            thickness=thickness,
            points=self._points(xy, z),
            color=self._color(rgba),
        )

    def _disc(self, x, y, radius, rgba, height=_HEIGHT):
        m = self._m
        key = (float(radius), height)
        size = self._sizes.get(key)
        if size is None:
            size = self._sizes[key] = m.Vector3(x=2.0 * key[0], y=2.0 * key[0], z=height)
        return m.CylinderPrimitive(
            pose=self._pose(x, y, 0.5 * height),
            size=size,
            bottom_scale=1.0,
            top_scale=1.0,
            color=self._color(rgba),
        )

    def _entity(self, t: float, entity_id: str, **primitives):
        return self._m.SceneEntity(timestamp=self._stamp(t), frame_id="field", id=entity_id, **primitives)

    def _log_scene(self, topic: str, t: float, entities: list) -> None:
        self._scene[topic].log(self._m.SceneUpdate(entities=entities), log_time=self._ns(t))
        self.messages += 1

    def _check_time(self, t: float) -> float:
        t = float(t)
        if not math.isfinite(t):
            raise InvalidInputError(f"t: expected a finite time [s], got {t!r}")
        return t

    # ------------------------------------------------------------------ what is logged
    def field(self, field, goal=None, t: float = 0.0) -> None:
        """The field's lines (``kp.Field``: floor and play area) and the goal, at ``t``."""
        t = self._check_time(t)
        hl, hw = 0.5 * field.length, 0.5 * field.width
        pl, pw = 0.5 * field.play_length, 0.5 * field.play_width
        floor = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
        play = np.array([[-pl, -pw], [pl, -pw], [pl, pw], [-pl, pw]])
        ang = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
        circle = 2.0 * np.column_stack([np.cos(ang), np.sin(ang)])  # MSL centre circle: 2 m radius
        lines = [
            self._line(floor, _LINES, kind="LineLoop", thickness=0.03),
            self._line(play, _LINES, kind="LineLoop", thickness=0.12),
            self._line([[0.0, -pw], [0.0, pw]], _LINES, thickness=0.12),
            self._line(circle, _LINES, kind="LineLoop", thickness=0.12),
        ]
        entities = [self._entity(t, "field", lines=lines)]
        if goal is not None:
            g = np.asarray(goal, dtype=np.float64)
            theta = float(g[2]) if g.size > 2 else 0.0
            m = self._m
            arrow = m.ArrowPrimitive(
                pose=self._pose(g[0], g[1], 0.05, theta),
                shaft_length=0.4,
                shaft_diameter=0.05,
                head_length=0.15,
                head_diameter=0.12,
                color=self._color(_GOAL),
            )
            disc = self._disc(g[0], g[1], self.robot_radius, _GOAL, 0.02)
            entities.append(self._entity(t, "goal", cylinders=[disc], arrows=[arrow]))
        self._log_scene("/field", t, entities)

    def tick(self, t, *, pose, velocity, ref_pose, ref_velocity, command, obstacles=None) -> None:
        """One control tick at ``t`` [s]: measured ``pose`` ``[x, y, θ]`` and world-frame
        ``velocity``, the reference pose and velocity, the body-frame ``command``
        ``[u, v, r]``, and ``obstacles`` ``(K, 5)`` rows ``x, y, vx, vy, radius``."""
        t = self._check_time(t)
        m = self._m
        pose = np.asarray(pose, dtype=np.float64)
        vel = np.asarray(velocity, dtype=np.float64)
        ref = np.asarray(ref_pose, dtype=np.float64)
        ref_vel = np.asarray(ref_velocity, dtype=np.float64)
        cmd = np.asarray(command, dtype=np.float64)
        ns = self._ns(t)
        self._tf.log(
            m.FrameTransform(
                timestamp=self._stamp(t),
                parent_frame_id="field",
                child_frame_id="base_link",
                translation=m.Vector3(x=float(pose[0]), y=float(pose[1]), z=0.0),
                rotation=self._quat(float(pose[2])),
            ),
            log_time=ns,
        )
        self.messages += 1
        heading = pose[:2] + self.robot_radius * np.array([math.cos(pose[2]), math.sin(pose[2])])
        robot = self._entity(
            t,
            "robot",
            cylinders=[self._disc(pose[0], pose[1], self.robot_radius, _ROBOT)],
            lines=[self._line([pose[:2], heading], (0, 0, 0, 1), z=_HEIGHT + 0.01)],
        )
        reference = self._entity(
            t, "reference", cylinders=[self._disc(ref[0], ref[1], self.robot_radius, _REFERENCE, 0.05)]
        )
        self._log_scene("/robot", t, [robot, reference])  # one message: a tick's cost is per message
        obs = np.zeros((0, 5)) if obstacles is None else np.asarray(obstacles, dtype=np.float64).reshape(-1, 5)
        discs = [self._disc(x, y, rho, _OBSTACLE) for x, y, _, _, rho in obs.tolist()]
        # Velocities as segments one second long: the constant-velocity model the planner uses.
        seg = np.stack([obs[:, :2], obs[:, :2] + obs[:, 2:4]], axis=1).reshape(-1, 2)
        lines = [self._line(seg, _OBSTACLE, kind="LineList", z=_HEIGHT + 0.01)] if len(obs) else []
        self._log_scene("/obstacles", t, [self._entity(t, "obstacles", cylinders=discs, lines=lines)])
        err = ref - pose
        err_heading = math.remainder(float(err[2]), 2.0 * math.pi)
        row = dict(
            zip(
                _TRACKING_FIELDS,
                (
                    t,
                    float(err[0]),
                    float(err[1]),
                    float(math.hypot(err[0], err[1])),
                    err_heading,
                    float(math.hypot(vel[0], vel[1])),
                    float(math.hypot(ref_vel[0], ref_vel[1])),
                    float(cmd[0]),
                    float(cmd[1]),
                    float(cmd[2]),
                ),
                strict=True,
            )
        )
        self._tracking.log(row, log_time=ns)
        self.messages += 1

    def plan(
        self,
        t: float,
        *,
        status: str,
        action: str = "new",
        compute_ms: float = 0.0,
        t_effect: float | None = None,
        trajectory=None,
        obstacles=None,
        tree=None,
    ) -> None:
        """One plan cycle whose snapshot was taken at ``t`` [s].

        ``trajectory`` is the reference translation adopted (episode time) or ``None``;
        ``obstacles`` the ``(K, 5)`` snapshot it planned against; ``tree`` a
        ``kp.PlanTree`` in the planner's time base (``t = 0`` at the snapshot).
        """
        t = self._check_time(t)
        t_effect = t if t_effect is None else float(t_effect)
        self._cycles.log(
            {
                "t_snapshot": t,
                "t_effect": t_effect,
                "compute_ms": float(compute_ms),
                "status": str(getattr(status, "value", status)),
                "action": str(getattr(action, "value", action)),  # enum members by their value
            },
            log_time=self._ns(t),
        )
        self.messages += 1
        horizon = 2.0
        if trajectory is not None:
            horizon = max(float(trajectory.t_end) - t, 0.5)
            ts = np.linspace(trajectory.t0, trajectory.t_end, max(2, int(trajectory.duration / 0.05) + 1))
            xy = trajectory.state(ts)[:, :2]
            self._log_scene("/plan", t, [self._entity(t, "plan", lines=[self._line(xy, _PLAN, thickness=0.06)])])
        if obstacles is not None:
            obs = np.asarray(obstacles, dtype=np.float64).reshape(-1, 5)
            lines = [self._line([o[:2], o[:2] + horizon * o[2:4]], _PREDICTION, thickness=0.03) for o in obs]
            tips = obs[:, :2] + horizon * obs[:, 2:4]
            ends = [self._disc(x, y, o[4], _PREDICTION, 0.02) for (x, y), o in zip(tips, obs)]
            self._log_scene("/predictions", t, [self._entity(t, "predictions", lines=lines, cylinders=ends)])
        if tree is not None and len(tree.parents) > 1:
            self._log_scene("/tree", t, [self._entity(t, "tree", lines=[self._tree_lines(tree)])])

    def _tree_lines(self, tree):
        """All tree edges as one line list, each edge sampled along its cubic."""
        child = np.flatnonzero(np.asarray(tree.parents) >= 0)
        s = np.linspace(0.0, 1.0, _EDGE_SAMPLES)[None, :] * np.asarray(tree.edge_durations)[child, None]
        c = np.asarray(tree.edge_coeffs)[child]  # (n, 2, 4): per-axis cubic in local time
        pos = c[:, None, :, 0] + s[..., None] * (
            c[:, None, :, 1] + s[..., None] * (c[:, None, :, 2] + s[..., None] * c[:, None, :, 3])
        )  # (n, samples, 2)
        seg = np.stack([pos[:, :-1], pos[:, 1:]], axis=2).reshape(-1, 2)  # pairs for a line list
        return self._line(seg, _TREE, kind="LineList", thickness=0.015, z=0.01)


def record_episode(
    result,
    path: str | Path | None = None,
    *,
    field=None,
    live: bool = False,
    host: str = "127.0.0.1",
    port: int = 8765,
    realtime: bool = False,
    linger: bool = False,
    start_ns: int | None = None,
) -> RecordingSummary:
    """Write an :class:`~kinoplan.online.loop.EpisodeResult` to ``path`` (MCAP) and/or
    stream it to a live server.

    The per-tick log (``t``, ``pose``, ``velocity``, ``ref_pose``, ``ref_velocity``,
    ``command``), the simulator's obstacle history and every plan cycle (trajectory,
    obstacle snapshot, tree when kept) become the channels of :data:`CHANNELS`.

    Parameters
    ----------
    result : EpisodeResult
    path : path, optional
        MCAP file.
    field : kinoplan.Field, optional
        Default ``Field.msl()``.
    live, host, port
        See :class:`Recorder`.
    realtime : bool, default False
        Pace the messages at the episode's own speed (for ``live`` viewers).
    linger : bool, default False
        With ``live``, keep serving after the last message until Enter is pressed (only
        when standard input is a terminal).

    Returns
    -------
    RecordingSummary
    """
    wall0 = time.perf_counter()
    field = field or Field.msl()
    robot_radius = float(getattr(result, "robot_radius", 0.25))
    with Recorder(mcap=path, live=live, host=host, port=port, robot_radius=robot_radius, start_ns=start_ns) as rec:
        _replay(rec, result, field, realtime)
        messages = rec.messages
        if live and linger and sys.stdin is not None and sys.stdin.isatty():
            input("episode streamed; press Enter to stop the Foxglove server ")
    return RecordingSummary(None if path is None else Path(path), messages, time.perf_counter() - wall0)


def _obstacle_rows(result) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Obstacle positions and velocities per control tick, and radii (from the plan snapshots)."""
    hist = result.history
    t = np.asarray(result.t, dtype=np.float64)
    ht = np.asarray(hist.t, dtype=np.float64)
    pos = np.asarray(hist.obstacle_positions, dtype=np.float64)
    vel = np.asarray(hist.obstacle_velocities, dtype=np.float64)
    n = pos.shape[1] if pos.ndim == 3 else 0
    radii = np.full(n, 0.25)
    for record in result.plans:
        obs = getattr(record, "obstacles", None)
        if obs is not None and len(obs) == n:
            radii = np.asarray(obs, dtype=np.float64)[:, 4]
            break
    rows = np.clip(np.searchsorted(ht, t - 1e-9), 0, max(len(ht) - 1, 0))
    return pos[rows], vel[rows], radii


def _replay(rec: Recorder, result, field, realtime: bool) -> None:
    rec.field(field, goal=getattr(result, "goal", None), t=0.0)
    t = np.asarray(result.t, dtype=np.float64)
    pos, vel, radii = _obstacle_rows(result)
    plans: list[Any] = sorted(result.plans, key=lambda p: p.t_snapshot)
    k_plan = 0
    wall0 = time.perf_counter()
    for i, ti in enumerate(t):
        while k_plan < len(plans) and plans[k_plan].t_snapshot <= ti + 1e-9:
            p = plans[k_plan]
            rec.plan(
                p.t_snapshot,
                status=getattr(p, "label", p.status),
                action=p.action,
                compute_ms=p.compute_ms,
                t_effect=p.t_effect,
                trajectory=p.trajectory,
                obstacles=p.obstacles,
                tree=p.tree,
            )
            k_plan += 1
        n = len(radii)
        obstacles = np.column_stack([pos[i], vel[i], radii]) if n else np.zeros((0, 5))
        rec.tick(
            ti,
            pose=result.pose[i],
            velocity=result.velocity[i],
            ref_pose=result.ref_pose[i],
            ref_velocity=result.ref_velocity[i],
            command=result.command[i],
            obstacles=obstacles,
        )
        if realtime:
            delay = wall0 + float(ti) - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
