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

Cost: messages are encoded straight to protobuf bytes from NumPy arrays
(:mod:`kinoplan.recording._wire`), a whole episode's ticks at once in
:func:`record_episode`, and logged through ``foxglove-sdk`` channels as raw bytes; no
message object is built per vector, colour or point.
"""

from __future__ import annotations

import contextlib
import json
import math
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..errors import InvalidInputError
from ..world.field import Field
from . import _wire as w

__all__ = ["CHANNELS", "Recorder", "RecordingSummary", "TickStream", "record_episode"]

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
#: One ``/tracking`` row as JSON, numbers by ``repr`` (the shortest text that reads back exactly).
_TRACKING_JSON = "{" + ",".join(f'"{k}":%r' for k in _TRACKING_FIELDS) + "}"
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
_HEADING = (0.0, 0.0, 0.0, 1.0)

#: Height [m] of the discs drawn for robots (MSL robots are at most 0.8 m tall).
_HEIGHT = 0.4
#: Largest sampling step [s] of the plan drawn on ``/plan`` (a polyline through the cubics).
_PLAN_DT = 0.1
#: Samples per tree edge (each edge is a cubic): 3 points show its bend at field scale.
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


class _Shapes:
    """Every message shape a recording writes, encoded once (:class:`_wire.Layout`)."""

    def __init__(self, robot_radius: float):
        d = 2.0 * robot_radius
        top = _HEIGHT + 0.01
        self.point = w.Layout(w.point_xy())
        self.tf = w.Layout(
            w.cat(
                w.string(2, "field"),
                w.string(3, "base_link"),
                w.vector3(4, "x", "y", 0.0),
                w.quaternion(5, 0.0, 0.0, "qz", "qw"),
            )
        )
        heading = w.line_piece("LineStrip", 0.04, [w.point("ax", "ay", top), w.point("bx", "by", top)], _HEADING)
        self.robot = w.Layout(
            w.cat(
                w.string(2, "field"),
                w.string(3, "robot"),
                w.cylinder("x", "y", 0.5 * _HEIGHT, d, d, _HEIGHT, _ROBOT),
                heading,
            )
        )
        self.reference = w.Layout(
            w.cat(w.string(2, "field"), w.string(3, "reference"), w.cylinder("x", "y", 0.025, d, d, 0.05, _REFERENCE))
        )
        self.obstacle = w.Layout(w.cylinder("x", "y", 0.5 * _HEIGHT, "sx", "sy", _HEIGHT, _OBSTACLE))
        self.prediction_end = w.Layout(w.cylinder("x", "y", 0.01, "sx", "sy", 0.02, _PREDICTION))
        self.prediction_line = w.Layout(
            w.line_piece("LineStrip", 0.03, [w.point("ax", "ay", 0.02), w.point("bx", "by", 0.02)], _PREDICTION)
        )
        self.heads = {
            name: w.cat(w.string(2, "field"), w.string(3, name))[0]
            for name in ("field", "goal", "obstacles", "predictions", "plan", "tree")
        }

    def line(self, xy: np.ndarray, rgba, *, kind: str = "LineStrip", thickness: float = 0.04, z: float = 0.02) -> bytes:
        """A line through the rows of ``xy`` ``(M, 2)``."""
        n = len(xy)
        blob = self.point.fill(n, x=xy[:, 0], y=xy[:, 1]) if n else b""
        return w.line(kind, thickness, blob, n, rgba, z)


def _entity(ts: bytes, rest: bytes) -> bytes:
    """One ``SceneUpdate.entities`` element: the entity's timestamp field, then the rest."""
    return w.entity_prefix(len(ts) + len(rest)) + ts + rest


def _tracking_rows(t, pose, vel, ref, ref_vel, cmd) -> list[bytes]:
    """``/tracking`` JSON rows for N ticks (non-finite numbers as ``null``)."""
    err = ref - pose
    two_pi = 2.0 * math.pi
    heading = err[:, 2] - two_pi * np.round(err[:, 2] / two_pi)  # IEEE remainder, in [-pi, pi]
    rows = np.column_stack(
        [
            t,
            err[:, 0],
            err[:, 1],
            np.sqrt(err[:, 0] * err[:, 0] + err[:, 1] * err[:, 1]),  # as _tick_row computes them, bit for bit
            heading,
            np.sqrt(vel[:, 0] * vel[:, 0] + vel[:, 1] * vel[:, 1]),
            np.sqrt(ref_vel[:, 0] * ref_vel[:, 0] + ref_vel[:, 1] * ref_vel[:, 1]),
            cmd[:, :3],
        ]
    )
    if np.isfinite(rows).all():
        return [(_TRACKING_JSON % tuple(r)).encode() for r in rows.tolist()]
    return [
        json.dumps({k: (v if math.isfinite(v) else None) for k, v in zip(_TRACKING_FIELDS, r, strict=True)}).encode()
        for r in rows.tolist()
    ]


def _logger(channel):
    def log(data: bytes, ns: int, _sink=None) -> None:
        channel.log(data, log_time=ns)

    return log


def _tick_row(t: float, pose, vel, ref, ref_vel, cmd) -> bytes:
    """One ``/tracking`` row from scalars, the same numbers as :func:`_tracking_rows`."""
    ex, ey, eh = ref[0] - pose[0], ref[1] - pose[1], ref[2] - pose[2]
    two_pi = 2.0 * math.pi
    row = (
        t,
        ex,
        ey,
        math.sqrt(ex * ex + ey * ey),
        eh - two_pi * round(eh / two_pi),
        math.sqrt(vel[0] * vel[0] + vel[1] * vel[1]),
        math.sqrt(ref_vel[0] * ref_vel[0] + ref_vel[1] * ref_vel[1]),
        cmd[0],
        cmd[1],
        cmd[2],
    )
    if all(map(math.isfinite, row)):
        return (_TRACKING_JSON % row).encode()
    return json.dumps(
        {k: (v if math.isfinite(v) else None) for k, v in zip(_TRACKING_FIELDS, row, strict=True)}
    ).encode()


def _floats(name: str, value, width: int) -> list[float]:
    a = np.asarray(value, dtype=np.float64).reshape(-1)
    if a.size < width:
        raise InvalidInputError(f"{name}: expected an array of shape (1, {width}), got shape {np.shape(value)}")
    return a[:width].tolist()


def _array(name: str, value, n: int, width: int) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 1 and n == 1 and a.shape[0] >= width:
        a = a[None, :]
    if a.ndim != 2 or a.shape[0] != n or a.shape[1] < width:
        raise InvalidInputError(f"{name}: expected an array of shape ({n}, {width}), got shape {a.shape}")
    return a


@dataclass(frozen=True)
class RecordingSummary:
    """What a recording wrote: its file (or ``None``), message count, and its own wall
    time and the process's CPU time during it [s]."""

    path: Path | None
    messages: int
    wall_s: float
    cpu_s: float = 0.0


class Recorder:
    """One Foxglove recording: an MCAP file, a live WebSocket server, or both.

    Each recorder has its own ``foxglove.Context``, so two recordings in one process never
    mix. Messages logged with :meth:`field`, :meth:`tick` (or :meth:`ticks`, many at once)
    and :meth:`plan` go to every sink.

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
    compression : {"zstd", "lz4", None}, default "lz4"
        MCAP chunk compression. Measured on an episode's recording (``kinoplan bench
        recording``'s episodes): LZ4 costs about half of zstd's CPU time for a file 1.3
        times larger (1.05 against 0.82 MB), and 2.5 times smaller than none; Foxglove
        reads all three.
    server_listener : foxglove.websocket.ServerListener, optional
        Callbacks of the live server (subscriptions), passed to ``foxglove.start_server``.

    Attributes
    ----------
    messages : int
        Messages logged so far.
    busy_s : float
        Wall time [s] spent inside this recorder's logging calls: what recording cost the
        caller's thread.
    busy_cpu_s : float
        The process's CPU time [s] during the same calls (compression and server threads
        included; unlike ``busy_s``, not inflated when other processes share the cores).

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
        compression: str | None = "lz4",
        server_listener=None,
    ):
        if mcap is None and not live:
            raise InvalidInputError("Recorder: expected mcap=PATH and/or live=True, got neither")
        if compression not in ("zstd", "lz4", None):
            raise InvalidInputError(f"compression: expected 'zstd', 'lz4' or None, got {compression!r}")
        fox = _foxglove()
        import foxglove.mcap as fmcap  # optional extra (foxglove), like _foxglove()

        self.robot_radius = float(robot_radius)
        self.start_ns = time.time_ns() if start_ns is None else int(start_ns)
        self.path = None if mcap is None else Path(mcap)
        self.messages = 0
        self.busy_s = 0.0
        self.busy_cpu_s = 0.0
        self._shapes = _Shapes(self.robot_radius)
        self._ctx = fox.Context()
        self._writer = None
        self._server = None
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            codec = None if compression is None else getattr(fmcap.MCAPCompression, compression.capitalize())
            self._writer = fox.open_mcap(
                self.path,
                allow_overwrite=True,
                context=self._ctx,
                writer_options=fmcap.MCAPWriteOptions(compression=codec),
            )
        if live:
            self._server = fox.start_server(
                name="kinoplan", host=host, port=port, context=self._ctx, server_listener=server_listener
            )
        schemas = {
            "foxglove.SceneUpdate": fox.messages.SceneUpdate.get_schema(),
            "foxglove.FrameTransform": fox.messages.FrameTransform.get_schema(),
            "kinoplan.Tracking": _json_schema(fox, "kinoplan.Tracking", dict.fromkeys(_TRACKING_FIELDS, "number")),
            "kinoplan.PlanCycle": _json_schema(fox, "kinoplan.PlanCycle", _PLAN_FIELDS),
        }
        self._ch = {
            topic: fox.Channel(
                topic,
                message_encoding="json" if schema.startswith("kinoplan.") else "protobuf",
                schema=schemas[schema],
                context=self._ctx,
            )
            for topic, schema in CHANNELS.items()
        }
        # The SDK's channel objects wrap a native channel (``base``) whose log takes bytes as
        # they are; calling it directly skips a Python-level encoding check per message.
        self._log_fns = {
            topic: getattr(getattr(ch, "base", None), "log", None) or _logger(ch) for topic, ch in self._ch.items()
        }

    # ------------------------------------------------------------------ sinks
    @property
    def port(self) -> int | None:
        """The live server's port (useful with ``port=0``), or ``None`` without one."""
        return None if self._server is None else int(self._server.port)

    def close(self) -> None:
        """Finish the MCAP file and stop the server (idempotent)."""
        start = self._clock()
        if self._writer is not None:
            self._writer.close()
            self._writer = None
            self._account(start)
        if self._server is not None:
            self._server.stop()
            self._server = None

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ primitives
    @staticmethod
    def _clock() -> tuple[float, float]:
        return time.perf_counter(), time.process_time()

    def _account(self, start: tuple[float, float]) -> None:
        self.busy_s += time.perf_counter() - start[0]
        self.busy_cpu_s += time.process_time() - start[1]

    def _ns(self, t: float) -> int:
        return self.start_ns + round(float(t) * 1e9)

    def _log(self, topic: str, data: bytes, ns: int) -> None:
        self._log_fns[topic](data, ns, None)
        self.messages += 1

    def _log_scene(self, topic: str, ns: int, rests: list[bytes]) -> None:
        ts = w.timestamp_field(1, ns)
        self._log(topic, b"".join(_entity(ts, rest) for rest in rests), ns)

    def _check_time(self, t: float) -> float:
        t = float(t)
        if not math.isfinite(t):
            raise InvalidInputError(f"t: expected a finite time [s], got {t!r}")
        return t

    # ------------------------------------------------------------------ what is logged
    def field(self, field, goal=None, t: float = 0.0) -> None:
        """The field's lines (``kp.Field``: floor and play area) and the goal, at ``t``."""
        start = self._clock()
        t = self._check_time(t)
        sh = self._shapes
        hl, hw = 0.5 * field.length, 0.5 * field.width
        pl, pw = 0.5 * field.play_length, 0.5 * field.play_width
        floor = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
        play = np.array([[-pl, -pw], [pl, -pw], [pl, pw], [-pl, pw]])
        ang = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
        circle = 2.0 * np.column_stack([np.cos(ang), np.sin(ang)])  # MSL centre circle: 2 m radius
        lines = (
            sh.line(floor, _LINES, kind="LineLoop", thickness=0.03)
            + sh.line(play, _LINES, kind="LineLoop", thickness=0.12)
            + sh.line(np.array([[0.0, -pw], [0.0, pw]]), _LINES, thickness=0.12)
            + sh.line(circle, _LINES, kind="LineLoop", thickness=0.12)
        )
        rests = [sh.heads["field"] + lines]
        if goal is not None:
            g = np.asarray(goal, dtype=np.float64).ravel()
            half = 0.5 * (float(g[2]) if g.size > 2 else 0.0)
            arrow = w.message(
                7,
                w.pose(1, float(g[0]), float(g[1]), 0.05, math.sin(half), math.cos(half)),
                w.double(2, 0.4),  # shaft length
                w.double(3, 0.05),  # shaft diameter
                w.double(4, 0.15),  # head length
                w.double(5, 0.12),  # head diameter
                w.color(6, _GOAL),
            )[0]
            d = 2.0 * self.robot_radius
            disc = w.cylinder(float(g[0]), float(g[1]), 0.01, d, d, 0.02, _GOAL)[0]
            rests.append(sh.heads["goal"] + arrow + disc)
        self._log_scene("/field", self._ns(t), rests)
        self._account(start)

    def tick(self, t, *, pose, velocity, ref_pose, ref_velocity, command, obstacles=None) -> None:
        """One control tick at ``t`` [s]: measured ``pose`` ``[x, y, θ]`` and world-frame
        ``velocity``, the reference pose and velocity, the body-frame ``command``
        ``[u, v, r]``, and ``obstacles`` ``(K, 5)`` rows ``x, y, vx, vy, radius``."""
        t = self._check_time(t)
        obs = np.zeros((1, 0, 5)) if obstacles is None else np.asarray(obstacles, dtype=np.float64).reshape(1, -1, 5)
        self.ticks(
            [t],
            pose=pose,
            velocity=velocity,
            ref_pose=ref_pose,
            ref_velocity=ref_velocity,
            command=command,
            obstacles=obs,
        )

    def ticks(self, t, *, pose, velocity, ref_pose, ref_velocity, command, obstacles=None) -> None:
        """N control ticks at once, encoded in bulk: ``t`` ``(N,)`` increasing, ``pose`` etc.
        ``(N, 3)``, ``obstacles`` ``(N, K, 5)`` (the same K obstacles at every tick)."""
        start = self._clock()
        if np.size(t) == 1 and np.ndim(obstacles) in (2, 3):
            encoded = [self._encode_tick(t, pose, velocity, ref_pose, ref_velocity, command, obstacles)]
        else:
            encoded = self._encode_ticks(t, pose, velocity, ref_pose, ref_velocity, command, obstacles)
        for ns, messages in encoded:
            for topic, data in messages:
                self._log(topic, data, ns)
        self._account(start)

    def _log_ticks(self, ticks: list) -> None:
        """Log :class:`~kinoplan.online.loop.TickRecord` s in order, each after the plan
        cycles it brought; ticks with the same number of obstacles are encoded together."""
        start = self._clock()
        cycles = self._encode_plans([_cycle(p) for tick in ticks for p in tick.plans])
        encoded: list = []
        i = 0
        while i < len(ticks):
            j, k = i + 1, len(np.asarray(ticks[i].obstacles).reshape(-1))
            while j < len(ticks) and len(np.asarray(ticks[j].obstacles).reshape(-1)) == k:
                j += 1
            group = ticks[i:j]
            if len(group) == 1:
                g = group[0]
                encoded.append(
                    self._encode_tick(g.t, g.pose, g.velocity, g.ref_pose, g.ref_velocity, g.command, g.obstacles)
                )
            else:
                encoded.extend(
                    self._encode_ticks(
                        [g.t for g in group],
                        [g.pose for g in group],
                        [g.velocity for g in group],
                        [g.ref_pose for g in group],
                        [g.ref_velocity for g in group],
                        [g.command for g in group],
                        np.array([np.asarray(g.obstacles, dtype=np.float64).reshape(-1, 5) for g in group]),
                    )
                )
            i = j
        c = 0
        for tick, (ns, messages) in zip(ticks, encoded, strict=True):
            for _ in tick.plans:
                for topic, data in cycles[c][1]:
                    self._log(topic, data, cycles[c][0])
                c += 1
            for topic, data in messages:
                self._log(topic, data, ns)
        self._account(start)

    def _encode_tick(self, t, pose, velocity, ref_pose, ref_velocity, command, obstacles):
        """One tick with scalars where :meth:`_encode_ticks` uses arrays (the same bytes;
        a live tick costs a third as much)."""
        t = float(np.asarray(t, dtype=np.float64).reshape(-1)[0])
        if not math.isfinite(t):
            raise InvalidInputError(f"t: expected finite times [s], got {[t]}")
        x, y, theta = p = _floats("pose", pose, 3)
        vel, ref = _floats("velocity", velocity, 2), _floats("ref_pose", ref_pose, 3)
        ref_vel, cmd = _floats("ref_velocity", ref_velocity, 2), _floats("command", command, 3)
        obs = np.asarray(obstacles, dtype=np.float64)
        obs = obs.reshape(-1, 5) if obs.size % 5 == 0 else obs
        if obs.ndim != 2 or obs.shape[1] != 5:
            raise InvalidInputError(f"obstacles: expected an array of shape (1, K, 5), got shape {np.shape(obstacles)}")
        sh = self._shapes
        ns = self.start_ns + round(t * 1e9)
        ts = w.timestamp_field(1, ns)
        half = 0.5 * theta
        c, r = np.cos(theta), self.robot_radius
        robot = sh.robot.pack(x=x, y=y, ax=x, ay=y, bx=x + r * c, by=y + r * np.sin(theta))
        rest = sh.heads["obstacles"]
        k = len(obs)
        if k:
            rest += sh.obstacle.fill(k, x=obs[:, 0], y=obs[:, 1], sx=2.0 * obs[:, 4], sy=2.0 * obs[:, 4])
            seg = np.stack([obs[:, :2], obs[:, :2] + obs[:, 2:4]], axis=1).reshape(-1, 2)
            rest += w.line_prefix("LineList", 0.04, 2 * k, sh.point.size, _OBSTACLE, _HEIGHT + 0.01)
            rest += sh.point.fill(2 * k, x=seg[:, 0], y=seg[:, 1]) + w.line_suffix(_OBSTACLE)
        messages = [
            ("/tf", ts + sh.tf.pack(x=x, y=y, qz=np.sin(half), qw=np.cos(half))),
            ("/robot", _entity(ts, robot) + _entity(ts, sh.reference.pack(x=ref[0], y=ref[1]))),
            ("/obstacles", _entity(ts, rest)),
            ("/tracking", _tick_row(t, p, vel, ref, ref_vel, cmd)),
        ]
        return ns, messages

    def _encode_ticks(
        self, t, pose, velocity, ref_pose, ref_velocity, command, obstacles
    ) -> list[tuple[int, list[tuple[str, bytes]]]]:
        """Per tick: ``(log time [ns], [(topic, bytes), ...])``; the numbers of all N ticks
        are written into their message templates at once."""
        t = np.asarray(t, dtype=np.float64).reshape(-1)
        if not np.isfinite(t).all():
            raise InvalidInputError(f"t: expected finite times [s], got {t[~np.isfinite(t)][:3].tolist()}")
        n = t.size
        pose = _array("pose", pose, n, 3)
        vel = _array("velocity", velocity, n, 2)
        ref = _array("ref_pose", ref_pose, n, 3)
        ref_vel = _array("ref_velocity", ref_velocity, n, 2)
        cmd = _array("command", command, n, 3)
        obs = np.zeros((n, 0, 5)) if obstacles is None else np.asarray(obstacles, dtype=np.float64)
        if obs.ndim != 3 or obs.shape[0] != n or obs.shape[2] != 5:
            raise InvalidInputError(f"obstacles: expected an array of shape ({n}, K, 5), got shape {obs.shape}")
        sh = self._shapes
        ns = (self.start_ns + np.round(t * 1e9).astype(np.int64)).tolist()
        x, y, theta = pose[:, 0], pose[:, 1], pose[:, 2]
        tf = sh.tf.fill(n, x=x, y=y, qz=np.sin(0.5 * theta), qw=np.cos(0.5 * theta))
        r = self.robot_radius
        robot = sh.robot.fill(n, x=x, y=y, ax=x, ay=y, bx=x + r * np.cos(theta), by=y + r * np.sin(theta))
        reference = sh.reference.fill(n, x=ref[:, 0], y=ref[:, 1])
        k = obs.shape[1]
        flat = obs.reshape(-1, 5)
        discs = sh.obstacle.fill(n * k, x=flat[:, 0], y=flat[:, 1], sx=2.0 * flat[:, 4], sy=2.0 * flat[:, 4])
        # Velocities as segments one second long: the constant-velocity model the planner uses.
        seg = np.stack([flat[:, :2], flat[:, :2] + flat[:, 2:4]], axis=1).reshape(-1, 2)
        points = sh.point.fill(2 * n * k, x=seg[:, 0], y=seg[:, 1])
        if k:
            line_head = w.line_prefix("LineList", 0.04, 2 * k, sh.point.size, _OBSTACLE, _HEIGHT + 0.01)
            line_tail = w.line_suffix(_OBSTACLE)
        tracking = _tracking_rows(t, pose, vel, ref, ref_vel, cmd)
        l_tf, l_robot, l_ref = sh.tf.size, sh.robot.size, sh.reference.size
        l_discs, l_points = k * sh.obstacle.size, 2 * k * sh.point.size
        head = sh.heads["obstacles"]
        out = []
        for i in range(n):
            ts = w.timestamp_field(1, ns[i])
            robot_msg = _entity(ts, robot[i * l_robot : (i + 1) * l_robot]) + _entity(
                ts, reference[i * l_ref : (i + 1) * l_ref]
            )
            rest = head + discs[i * l_discs : (i + 1) * l_discs]
            if k:
                rest += line_head + points[i * l_points : (i + 1) * l_points] + line_tail
            out.append(
                (
                    ns[i],
                    [
                        ("/tf", ts + tf[i * l_tf : (i + 1) * l_tf]),
                        ("/robot", robot_msg),  # one message for both: a tick's cost is per message
                        ("/obstacles", _entity(ts, rest)),
                        ("/tracking", tracking[i]),
                    ],
                )
            )
        return out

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
        start = self._clock()
        t = self._check_time(t)
        cycle = _Cycle(t, status, action, compute_ms, t, trajectory, obstacles, tree)
        if t_effect is not None:
            cycle = cycle._replace(t_effect=float(t_effect))
        for ns, messages in self._encode_plans([cycle]):
            for topic, data in messages:
                self._log(topic, data, ns)
        self._account(start)

    def _encode_plans(self, cycles: list[_Cycle]) -> list[tuple[int, list[tuple[str, bytes]]]]:
        """Per plan cycle: ``(log time [ns], [(topic, bytes), ...])``. The points of every
        plan line, prediction and tree of all ``cycles`` are written at once."""
        sh = self._shapes
        plans, predictions, trees = [], [], []  # (cycle index, numbers) per part
        for i, c in enumerate(cycles):
            horizon = 2.0
            if c.trajectory is not None:
                horizon = max(float(c.trajectory.t_end) - c.t, 0.5)
                plans.append((i, c.trajectory))
            if c.obstacles is not None:
                obs = np.asarray(c.obstacles, dtype=np.float64).reshape(-1, 5)
                predictions.append((i, np.column_stack([obs, obs[:, :2] + horizon * obs[:, 2:4]])))
            if c.tree is not None and len(c.tree.parents) > 1:
                trees.append((i, c.tree))
        plan_xy = _trajectory_points([tr for _, tr in plans])
        plan_points = _split_fill(sh.point, plan_xy, lambda a: {"x": a[:, 0], "y": a[:, 1]})
        tree_xy = _tree_segments([tree for _, tree in trees])
        tree_points = _split_fill(sh.point, tree_xy, lambda a: {"x": a[:, 0], "y": a[:, 1]})
        ends = _split_fill(
            sh.prediction_end,
            [p for _, p in predictions],
            lambda a: {"x": a[:, 5], "y": a[:, 6], "sx": 2.0 * a[:, 4], "sy": 2.0 * a[:, 4]},
        )
        segments = _split_fill(
            sh.prediction_line,
            [p for _, p in predictions],
            lambda a: {"ax": a[:, 0], "ay": a[:, 1], "bx": a[:, 5], "by": a[:, 6]},
        )
        out: list[tuple[int, list[tuple[str, bytes]]]] = []
        for c in cycles:
            row = {
                "t_snapshot": c.t,
                "t_effect": float(c.t_effect),
                "compute_ms": float(c.compute_ms),
                "status": str(getattr(c.status, "value", c.status)),
                "action": str(getattr(c.action, "value", c.action)),  # enum members by their value
            }
            out.append((self._ns(c.t), [("/plan_cycles", json.dumps(row).encode())]))
        stamps = [w.timestamp_field(1, ns) for ns, _ in out]  # a cycle's scenes share its time
        for (i, _), xy, blob in zip(plans, plan_xy, plan_points, strict=True):
            line = w.line("LineStrip", 0.06, blob, len(xy), _PLAN, 0.02)
            out[i][1].append(("/plan", _entity(stamps[i], sh.heads["plan"] + line)))
        for (i, _), disc_blob, line_blob in zip(predictions, ends, segments, strict=True):
            rest = sh.heads["predictions"] + disc_blob + line_blob
            out[i][1].append(("/predictions", _entity(stamps[i], rest)))
        for (i, _), xy, blob in zip(trees, tree_xy, tree_points, strict=True):
            line = w.line("LineList", 0.015, blob, len(xy), _TREE, 0.01)
            out[i][1].append(("/tree", _entity(stamps[i], sh.heads["tree"] + line)))
        return out


class _Cycle(NamedTuple):
    """One plan cycle as the recorder logs it (the fields of a ``PlanRecord`` it reads)."""

    t: float
    status: Any
    action: Any
    compute_ms: float
    t_effect: float
    trajectory: Any
    obstacles: Any
    tree: Any


def _split_fill(layout: w.Layout, parts: list[np.ndarray], columns) -> list[bytes]:
    """Fill ``layout`` for the rows of every array in ``parts`` at once (``columns`` maps
    the stacked rows to slot values) and cut the blob back into one piece per part."""
    if not parts:
        return []
    counts = [len(p) for p in parts]
    blob = layout.fill(sum(counts), **columns(np.concatenate(parts))) if sum(counts) else b""
    edges = np.concatenate([[0], np.cumsum(counts)]) * layout.size
    return [blob[a:b] for a, b in zip(edges[:-1].tolist(), edges[1:].tolist(), strict=True)]


def _trajectory_points(trajectories: list) -> list[np.ndarray]:
    """Each trajectory as a polyline ``(M, 2)``: every cubic piece sampled from its start at
    even steps of at most ``_PLAN_DT``, then the trajectory's end; all at once. An object
    without ``knots`` and ``coeffs`` is sampled through its ``state``."""
    out: list = [None] * len(trajectories)
    knots, coeffs, which = [], [], []
    for j, tr in enumerate(trajectories):
        if hasattr(tr, "knots") and hasattr(tr, "coeffs"):
            knots.append(np.asarray(tr.knots, dtype=np.float64))
            coeffs.append(np.asarray(tr.coeffs, dtype=np.float64))
            which.append(j)
        else:
            ts = np.linspace(tr.t0, tr.t_end, max(2, int(tr.duration / _PLAN_DT) + 1))
            out[j] = np.asarray(tr.state(ts), dtype=np.float64)[:, :2]
    if which:
        d = np.concatenate([np.diff(k) for k in knots])  # piece durations, all trajectories
        c = np.concatenate(coeffs)  # (P, 2, 4)
        counts = np.maximum(1, np.ceil(d / _PLAN_DT - 1e-9)).astype(np.intp)
        piece = np.repeat(np.arange(d.size), counts)
        step = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        per_traj = np.array([k.size - 1 for k in knots])
        last = np.cumsum(per_traj) - 1  # each trajectory's last piece: its end point
        rows = np.concatenate([piece, last])
        s = np.concatenate([step * (d / counts)[piece], d[last]])[:, None]
        cr = c[rows]
        pos = cr[:, :, 0] + s * (cr[:, :, 1] + s * (cr[:, :, 2] + s * cr[:, :, 3]))  # (N, 2)
        owner = np.concatenate([np.repeat(np.repeat(np.arange(len(which)), per_traj), counts), np.arange(len(which))])
        order = np.argsort(owner, kind="stable")  # per trajectory: its samples, then its end
        sizes = np.bincount(owner, minlength=len(which))
        for j, xy in zip(which, np.split(pos[order], np.cumsum(sizes)[:-1]), strict=True):
            out[j] = xy
    return out


def _tree_segments(trees: list) -> list[np.ndarray]:
    """Each tree's edges as the point pairs of a line list ``(2 (S - 1) m, 2)``, every edge
    sampled at S points along its cubic; all trees' edges computed at once."""
    if not trees:
        return []
    parents = [np.asarray(tree.parents) for tree in trees]
    child = np.concatenate(parents) >= 0
    counts = np.add.reduceat(child, np.concatenate([[0], np.cumsum([len(p) for p in parents[:-1]])]).astype(np.intp))
    durations = np.concatenate([np.asarray(tree.edge_durations) for tree in trees])[child]
    c = np.concatenate([np.asarray(tree.edge_coeffs) for tree in trees])[child]  # (n, 2, 4): per-axis cubics
    s = np.linspace(0.0, 1.0, _EDGE_SAMPLES)[None, :, None] * durations[:, None, None]  # local time (n, S, 1)
    pos = c[:, None, :, 0] + s * (c[:, None, :, 1] + s * (c[:, None, :, 2] + s * c[:, None, :, 3]))  # (n, S, 2)
    pairs = np.stack([pos[:, :-1], pos[:, 1:]], axis=2).reshape(-1, 2)
    per_edge = 2 * (_EDGE_SAMPLES - 1)
    return np.split(pairs, np.cumsum(counts[:-1]) * per_edge)


class TickStream:
    """Every control tick to a :class:`Recorder` as it happens: ``run_episode(on_tick=...)``.

    Each :class:`~kinoplan.online.loop.TickRecord` brings the plan cycles finished since
    the previous tick and the tick itself; they are logged while the episode runs, so a live
    viewer (``Recorder(live=True)``) watches the episode as it happens, not after.

    Parameters
    ----------
    recorder : Recorder
    field : kinoplan.Field, optional
        Logged with ``goal`` at the first tick; default ``Field.msl()``.
    goal : (3,) array_like, optional
    realtime : bool, default False
        Hold each tick until its time has come on the wall clock (counted from the first
        tick): an episode on the simulated clock then plays at its own speed for viewers.

    period : float, default 0.1
        Ticks are held and logged together once they span ``period`` [s] of episode time
        (6 ticks at 60 Hz), encoded in bulk like :func:`record_episode`: a viewer sees the
        episode 0.1 s late at most, for a third of the cost of logging tick by tick
        (``kinoplan bench recording``). 0 logs every tick at once. :meth:`flush` (or
        :meth:`close`) logs what is held, at the end of an episode.

    Attributes
    ----------
    ticks : int
        Ticks received.
    slept_s : float
        Wall time [s] spent waiting for ``realtime``.
    """

    def __init__(self, recorder: Recorder, *, field=None, goal=None, realtime: bool = False, period: float = 0.1):
        period = float(period)
        if not (math.isfinite(period) and period >= 0.0):
            raise InvalidInputError(f"period: expected a finite time >= 0 [s], got {period!r}")
        self.recorder = recorder
        self.field = field
        self.goal = None if goal is None else np.asarray(goal, dtype=np.float64)
        self.realtime = bool(realtime)
        self.period = period
        self.ticks = 0
        self.slept_s = 0.0
        self._pending: list = []
        self._wall0: float | None = None
        self._t0 = 0.0

    def __call__(self, tick) -> None:
        if self._wall0 is None:
            self._wall0, self._t0 = time.perf_counter(), float(tick.t)
            self.recorder.field(self.field or Field.msl(), goal=self.goal, t=tick.t)
        self._pending.append(tick)
        self.ticks += 1
        if float(tick.t) - float(self._pending[0].t) >= self.period - 1e-9:
            self.flush()
        if self.realtime:
            delay = self._wall0 + (float(tick.t) - self._t0) - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
                self.slept_s += delay

    def flush(self) -> None:
        """Log the ticks held so far (and the plan cycles they brought) now."""
        pending, self._pending = self._pending, []
        if pending:
            self.recorder._log_ticks(pending)

    def close(self) -> None:
        """:meth:`flush`, then close the recorder (also when the flush fails)."""
        try:
            self.flush()
        finally:
            self.recorder.close()

    @contextlib.contextmanager
    def closing_on_error(self) -> Iterator[TickStream]:
        """A block after which the stream is closed if it raised (an error, Ctrl-C):
        what it holds is logged, the file finished and the live server stopped before
        the exception propagates. On success the stream stays open, for the caller to
        flush and finish (a viewer keeps the last frame until then).

        Examples
        --------
        >>> from kinoplan.recording import Recorder, TickStream
        >>> stream = TickStream(Recorder(live=True, port=0))   # a server on a free port
        >>> with stream.closing_on_error():
        ...     pass                                # the episode ran: still serving
        >>> stream.recorder.port is not None
        True
        >>> try:
        ...     with stream.closing_on_error():
        ...         raise KeyboardInterrupt         # the episode, interrupted
        ... except KeyboardInterrupt:
        ...     pass
        >>> stream.recorder.port is None            # the server was stopped
        True
        """
        try:
            yield self
        except BaseException:
            self.close()
            raise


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
    compression: str | None = "lz4",
) -> RecordingSummary:
    """Write an :class:`~kinoplan.online.loop.EpisodeResult` to ``path`` (MCAP) and/or
    stream it to a live server.

    The per-tick log (``t``, ``pose``, ``velocity``, ``ref_pose``, ``ref_velocity``,
    ``command``), the simulator's obstacle history and every plan cycle (trajectory,
    obstacle snapshot, tree when kept) become the channels of :data:`CHANNELS`. All ticks
    are encoded at once (:meth:`Recorder.ticks`), then logged in time order with the plan
    cycles between them.

    Parameters
    ----------
    result : EpisodeResult
    path : path, optional
        MCAP file.
    field : kinoplan.Field, optional
        Default ``Field.msl()``.
    live, host, port, compression
        See :class:`Recorder`.
    realtime : bool, default False
        Pace the messages at the episode's own speed (for ``live`` viewers).
    linger : bool, default False
        With ``live``, keep serving after the last message until Enter is pressed (only
        when standard input is a terminal).

    Returns
    -------
    RecordingSummary
        ``wall_s`` is the recorder's own time (encoding, logging, closing the file); with
        ``realtime`` or ``linger`` the waits are not counted.
    """
    field = field or Field.msl()
    robot_radius = float(getattr(result, "robot_radius", 0.25))
    opening = Recorder._clock()
    rec = Recorder(
        mcap=path,
        live=live,
        host=host,
        port=port,
        robot_radius=robot_radius,
        start_ns=start_ns,
        compression=compression,
    )
    rec._account(opening)  # a file and channels (a server): counted too
    try:
        _replay(rec, result, field, realtime)
        messages = rec.messages
        if live and linger and sys.stdin is not None and sys.stdin.isatty():
            input("episode streamed; press Enter to stop the Foxglove server ")
    finally:
        rec.close()
    return RecordingSummary(None if path is None else Path(path), messages, rec.busy_s, rec.busy_cpu_s)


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


def _cycle(p) -> _Cycle:
    t = float(p.t_snapshot)
    t_effect = t if p.t_effect is None else float(p.t_effect)
    status = getattr(p, "label", p.status)  # a PlanRecord's text with its retry / exception
    return _Cycle(t, status, p.action, p.compute_ms, t_effect, p.trajectory, p.obstacles, p.tree)


def _replay(rec: Recorder, result, field, realtime: bool) -> None:
    start = rec._clock()
    t = np.asarray(result.t, dtype=np.float64)
    pos, vel, radii = _obstacle_rows(result)
    n = len(t)
    k = len(radii)
    obstacles = np.zeros((n, k, 5))
    if k and n:
        obstacles[:, :, :2], obstacles[:, :, 2:4], obstacles[:, :, 4] = pos, vel, radii
    encoded = rec._encode_ticks(
        t, result.pose, result.velocity, result.ref_pose, result.ref_velocity, result.command, obstacles
    )
    rec._account(start)
    rec.field(field, goal=getattr(result, "goal", None), t=0.0)
    plans = sorted(result.plans, key=lambda p: p.t_snapshot)
    start = rec._clock()
    cycles = rec._encode_plans([_cycle(p) for p in plans])
    rec._account(start)
    k_plan = 0
    wall0 = time.perf_counter()
    for ti, (ns, messages) in zip(t.tolist(), encoded, strict=True):
        start = rec._clock()
        while k_plan < len(plans) and plans[k_plan].t_snapshot <= ti + 1e-9:
            for topic, data in cycles[k_plan][1]:
                rec._log(topic, data, cycles[k_plan][0])
            k_plan += 1
        for topic, data in messages:
            rec._log(topic, data, ns)
        rec._account(start)
        if realtime:
            delay = wall0 + ti - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
