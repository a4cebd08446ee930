"""The recorder's hand-encoded protobuf decodes to the same messages as foxglove-sdk's own
encoder, field by field, with the schemas the SDK ships (no protobuf runtime needed)."""

from __future__ import annotations

import math
import os
import struct

import numpy as np
import pytest

if not os.environ.get("CI"):
    pytest.importorskip("foxglove", reason="foxglove-sdk not installed: pip install 'kinoplan[foxglove]'")

import foxglove.messages as fm

from kinoplan.recording import _wire as w
from kinoplan.recording.recorder import _HEIGHT, Recorder

# ---------------------------------------------------------------------------- a decoder


def _varint(b: bytes, i: int) -> tuple[int, int]:
    result = shift = 0
    while True:
        c = b[i]
        i += 1
        result |= (c & 0x7F) << shift
        shift += 7
        if c < 0x80:
            return result, i


def _fields(b: bytes):
    i = 0
    while i < len(b):
        key, i = _varint(b, i)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, i = _varint(b, i)
        elif wire == 1:
            value, i = b[i : i + 8], i + 8
        elif wire == 5:
            value, i = b[i : i + 4], i + 4
        elif wire == 2:
            n, i = _varint(b, i)
            value, i = b[i : i + n], i + n
        else:
            raise AssertionError(f"wire type {wire}")
        yield number, wire, value


def _descriptors() -> dict[str, dict[int, tuple]]:
    """Message name -> {field number: (name, type, repeated, type name)} from the SDK's
    FileDescriptorSets (descriptor.proto's own field numbers)."""
    out: dict[str, dict[int, tuple]] = {}
    for cls in (fm.SceneUpdate, fm.FrameTransform):
        for _, _, file in _fields(cls.get_schema().data):
            parts = list(_fields(file))
            package = next((v.decode() for n, _, v in parts if n == 2), "")
            for n, _, message in parts:
                if n != 4:
                    continue
                items = list(_fields(message))
                name = next(v.decode() for k, _, v in items if k == 1)
                table = {}
                for k, _, field in items:
                    if k == 2:
                        f = {a: v for a, _, v in _fields(field)}
                        table[f[3]] = (f[1].decode(), f[5], f.get(4) == 3, f.get(6, b"").decode().lstrip("."))
                out[f"{package}.{name}"] = table
    return out


_DESC = _descriptors()


def decode(name: str, data: bytes) -> dict:
    """``data`` as a dict of every field of ``name`` (absent ones at their defaults)."""
    table = _DESC[name]
    out: dict = {}
    for number, wire, value in _fields(data):
        fname, ftype, repeated, tname = table[number]
        if ftype == 1:
            v = struct.unpack("<d", value)[0]
        elif ftype == 9:
            v = value.decode()
        elif ftype == 11:
            v = decode(tname, value)
        elif ftype == 7 and wire == 2:  # packed fixed32
            out.setdefault(fname, []).extend(struct.unpack(f"<{len(value) // 4}I", value))
            continue
        else:
            v = value
        if repeated:
            out.setdefault(fname, []).append(v)
        else:
            out[fname] = v
    for fname, ftype, repeated, tname in table.values():
        if fname not in out:
            out[fname] = [] if repeated else decode(tname, b"") if ftype == 11 else "" if ftype == 9 else 0
    return out


def assert_same(a, b, path="") -> None:
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), path
        for k in a:
            assert_same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{path}: {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, str):
        assert a == b, path
    else:
        assert a == pytest.approx(b, abs=1e-12), path


# ---------------------------------------------------------------------------- references


def _ts(ns):
    return fm.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def _color(rgba):
    return fm.Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def _quat(theta):
    return fm.Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * theta), w=math.cos(0.5 * theta))


def _pose(x, y, z, theta=0.0):
    return fm.Pose(position=fm.Vector3(x=x, y=y, z=z), orientation=_quat(theta))


def _disc(x, y, radius, rgba, height=_HEIGHT):
    size = fm.Vector3(x=2 * radius, y=2 * radius, z=height)
    return fm.CylinderPrimitive(
        pose=_pose(x, y, 0.5 * height), size=size, bottom_scale=1.0, top_scale=1.0, color=_color(rgba)
    )


def _line(xy, rgba, kind, thickness, z, *, raised=True):
    """A line at height ``z``: its pose raised (``raised``, as the recorder writes lines of
    any length) or its points."""
    return fm.LinePrimitive(
        type=getattr(fm.LinePrimitiveLineType, kind),
        pose=_pose(0.0, 0.0, z if raised else 0.0),
        thickness=thickness,
        points=[fm.Point3(x=float(x), y=float(y), z=0.0 if raised else z) for x, y in np.asarray(xy).reshape(-1, 2)],
        color=_color(rgba),
    )


def _captured(rec: Recorder) -> list:
    """Replace the recorder's sink call: every message logged lands in the returned list."""
    out: list = []
    rec._log = lambda topic, data, ns: out.append((topic, data, ns))
    return out


START = 1_700_000_000_123_456_789


@pytest.fixture
def rec(tmp_path):
    with Recorder(mcap=tmp_path / "w.mcap", start_ns=START, robot_radius=0.26) as r:
        yield r


def test_tick_messages_match_the_sdk_encoding(rec):
    from kinoplan.recording.recorder import _OBSTACLE, _REFERENCE, _ROBOT

    log = _captured(rec)
    pose, ref = [1.0, -2.0, 0.7], [1.2, -2.1, 0.0]
    obs = np.array([[3.0, 1.0, 0.5, -0.25, 0.3], [-1.0, 2.0, 0.0, 0.0, 0.25]])
    t = 1.2345
    rec.tick(
        t,
        pose=pose,
        velocity=[0.1, 0.2, 0.0],
        ref_pose=ref,
        ref_velocity=[0, 0, 0],
        command=[0.5, 0, 0.1],
        obstacles=obs,
    )
    ns = START + round(t * 1e9)
    got = {topic: (data, at) for topic, data, at in log}
    assert set(got) == {"/tf", "/robot", "/obstacles", "/tracking"}
    assert all(at == ns for _, at in got.values())
    tf = fm.FrameTransform(
        timestamp=_ts(ns),
        parent_frame_id="field",
        child_frame_id="base_link",
        translation=fm.Vector3(x=1.0, y=-2.0, z=0.0),
        rotation=_quat(0.7),
    )
    assert_same(decode("foxglove.FrameTransform", got["/tf"][0]), decode("foxglove.FrameTransform", tf.encode()))
    heading = [pose[:2], [1.0 + 0.26 * math.cos(0.7), -2.0 + 0.26 * math.sin(0.7)]]
    robot = fm.SceneUpdate(
        entities=[
            fm.SceneEntity(
                timestamp=_ts(ns),
                frame_id="field",
                id="robot",
                cylinders=[_disc(1.0, -2.0, 0.26, _ROBOT)],
                lines=[_line(heading, (0, 0, 0, 1), "LineStrip", 0.04, _HEIGHT + 0.01, raised=False)],
            ),
            fm.SceneEntity(
                timestamp=_ts(ns),
                frame_id="field",
                id="reference",
                cylinders=[_disc(1.2, -2.1, 0.26, _REFERENCE, 0.05)],
            ),
        ]
    )
    assert_same(decode("foxglove.SceneUpdate", got["/robot"][0]), decode("foxglove.SceneUpdate", robot.encode()))
    seg = np.stack([obs[:, :2], obs[:, :2] + obs[:, 2:4]], axis=1)
    obstacles = fm.SceneUpdate(
        entities=[
            fm.SceneEntity(
                timestamp=_ts(ns),
                frame_id="field",
                id="obstacles",
                cylinders=[_disc(o[0], o[1], o[4], _OBSTACLE) for o in obs],
                lines=[_line(seg, _OBSTACLE, "LineList", 0.04, _HEIGHT + 0.01)],
            )
        ]
    )
    decoded = decode("foxglove.SceneUpdate", got["/obstacles"][0])
    assert_same(decoded, decode("foxglove.SceneUpdate", obstacles.encode()))
    assert decoded["entities"][0]["cylinders"][0]["size"]["x"] == pytest.approx(0.6)  # would fail on a wrong offset


def test_plan_and_field_messages_match_the_sdk_encoding(rec):
    from kinoplan import Field
    from kinoplan.recording.recorder import _GOAL, _PLAN, _PREDICTION, _TREE, _tree_segments

    log = _captured(rec)
    obs = np.array([[3.0, 1.0, 0.5, -0.25, 0.3]])

    class Tree:
        parents = np.array([-1, 0, 1])
        edge_durations = np.array([0.0, 1.0, 2.0])
        edge_coeffs = np.arange(24, dtype=float).reshape(3, 2, 4) * 0.1

    from kinoplan.trajectory import Trajectory

    # Two pieces: 0.25 s (three samples from its start, every 1/12 s) and 0.75 s (eight, every
    # 0.09375 s), then the end.
    coeffs = np.array([[[0.0, 1.0, 0.5, -0.2], [1.0, 0.0, 2.0, 0.0]], [[0.3, 1.2, 0.0, 0.1], [1.1, 0.5, -1.0, 0.3]]])
    plan = Trajectory([0.5, 0.75, 1.5], coeffs)
    rec.plan(0.5, status="solved", compute_ms=3.0, trajectory=plan, obstacles=obs, tree=Tree())
    rec.field(Field.msl(), goal=[8.0, 5.0, math.pi / 2], t=0.0)
    got = {topic: data for topic, data, _ in log}
    assert set(got) == {"/plan_cycles", "/plan", "/predictions", "/tree", "/field"}
    ns = START + 500_000_000
    ts = np.concatenate([0.5 + np.arange(3) / 12, 0.75 + 0.09375 * np.arange(8), [1.5]])
    reference = fm.SceneUpdate(
        entities=[
            fm.SceneEntity(
                timestamp=_ts(ns),
                frame_id="field",
                id="plan",
                lines=[_line(plan.state(ts)[:, :2], _PLAN, "LineStrip", 0.06, 0.02)],
            )
        ]
    )
    assert_same(decode("foxglove.SceneUpdate", got["/plan"]), decode("foxglove.SceneUpdate", reference.encode()))
    ends = obs[:, :2] + 1.0 * obs[:, 2:4]  # the prediction horizon: to the plan's end (1 s)
    predictions = fm.SceneUpdate(
        entities=[
            fm.SceneEntity(
                timestamp=_ts(ns),
                frame_id="field",
                id="predictions",
                cylinders=[_disc(ends[0, 0], ends[0, 1], 0.3, _PREDICTION, 0.02)],
                lines=[_line([obs[0, :2], ends[0]], _PREDICTION, "LineStrip", 0.03, 0.02, raised=False)],
            )
        ]
    )
    assert_same(
        decode("foxglove.SceneUpdate", got["/predictions"]), decode("foxglove.SceneUpdate", predictions.encode())
    )
    tree = fm.SceneUpdate(
        entities=[
            fm.SceneEntity(
                timestamp=_ts(ns),
                frame_id="field",
                id="tree",
                lines=[_line(_tree_segments([Tree()])[0], _TREE, "LineList", 0.015, 0.01)],
            )
        ]
    )
    assert_same(decode("foxglove.SceneUpdate", got["/tree"]), decode("foxglove.SceneUpdate", tree.encode()))
    field = decode("foxglove.SceneUpdate", got["/field"])
    assert [e["id"] for e in field["entities"]] == ["field", "goal"]
    goal = field["entities"][1]
    arrow = fm.ArrowPrimitive(
        pose=_pose(8.0, 5.0, 0.05, math.pi / 2),
        shaft_length=0.4,
        shaft_diameter=0.05,
        head_length=0.15,
        head_diameter=0.12,
        color=_color(_GOAL),
    )
    assert_same(goal["arrows"][0], decode("foxglove.ArrowPrimitive", arrow.encode()))
    assert_same(goal["cylinders"][0], decode("foxglove.CylinderPrimitive", _disc(8.0, 5.0, 0.26, _GOAL, 0.02).encode()))
    assert [len(line["points"]) for line in field["entities"][0]["lines"]] == [4, 4, 2, 48]


def test_bulk_ticks_are_the_same_bytes_as_single_ticks(tmp_path):
    rng = np.random.default_rng(4)
    n, k = 7, 3
    arrays = {name: rng.normal(size=(n, 3)) for name in ("pose", "velocity", "ref_pose", "ref_velocity", "command")}
    obs = rng.normal(size=(n, k, 5))
    t = np.sort(rng.uniform(0, 100, n))
    with Recorder(mcap=tmp_path / "a.mcap", start_ns=0) as one, Recorder(mcap=tmp_path / "b.mcap", start_ns=0) as bulk:
        singles, many = _captured(one), _captured(bulk)
        for i in range(n):
            one.tick(t[i], obstacles=obs[i], **{name: a[i] for name, a in arrays.items()})
        bulk.ticks(t, obstacles=obs, **arrays)
    assert singles == many and len(many) == 4 * n


def test_layout_fills_slots_and_keeps_constants():
    lay = w.Layout(w.cat(w.double(1, "a"), w.double(2, 7.5), w.double(3, "b")))
    blob = lay.fill(3, a=[1.0, 2.0, 3.0], b=-1.0)
    rows = [decode_row(blob[i * lay.size : (i + 1) * lay.size]) for i in range(3)]
    assert rows == [(1.0, 7.5, -1.0), (2.0, 7.5, -1.0), (3.0, 7.5, -1.0)]
    assert w.varint(300) == b"\xac\x02" and w.varint(0) == b"\x00"
    assert w.timestamp_field(1, 0) == b"\x0a\x00"


def decode_row(b: bytes) -> tuple:
    return tuple(struct.unpack("<d", v)[0] for _, _, v in _fields(b))


def test_ticks_refuse_bad_shapes(rec):
    from kinoplan.errors import InvalidInputError

    z = np.zeros((2, 3))
    with pytest.raises(InvalidInputError, match=r"pose: expected an array of shape \(2, 3\)"):
        rec.ticks([0.0, 1.0], pose=np.zeros((3, 3)), velocity=z, ref_pose=z, ref_velocity=z, command=z)
    with pytest.raises(InvalidInputError, match=r"obstacles: expected an array of shape \(2, K, 5\)"):
        rec.ticks([0.0, 1.0], pose=z, velocity=z, ref_pose=z, ref_velocity=z, command=z, obstacles=np.zeros((2, 4)))


def test_tick_stream_batches_log_the_same_messages_as_single_ticks(tmp_path):
    """``TickStream(period=0.1)`` holds ticks and encodes them in bulk; what it logs, and in
    which order (each plan cycle before the tick that brought it), is what logging every
    tick at once gives."""
    from kinoplan.experiments.episode import episode
    from kinoplan.online import OnlineConfig
    from kinoplan.recording import TickStream

    ticks: list = []
    episode(
        seed=2, n_obstacles=3, keep_tree=True, sections={"online": OnlineConfig(max_time=1.0)}, on_tick=ticks.append
    )
    assert sum(len(t.plans) for t in ticks) > 1
    logs = []
    for period in (0.0, 0.1):
        with Recorder(mcap=tmp_path / f"{period}.mcap", start_ns=0) as r:
            logs.append(_captured(r))
            stream = TickStream(r, period=period)
            for tick in ticks:
                stream(tick)
            logged = sum(topic == "/tracking" for topic, _, _ in logs[-1])
            assert logged == len(ticks) if period == 0.0 else 0 < logged < len(ticks)  # the last ones are held
            stream.flush()
    assert logs[0] == logs[1]
    topics = [topic for topic, _, _ in logs[1]]
    assert topics.count("/tracking") == len(ticks) and topics.count("/plan_cycles") == sum(len(t.plans) for t in ticks)
    assert topics[:2] == ["/field", "/plan_cycles"]  # the first plan cycle comes with the first tick
