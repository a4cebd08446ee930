"""Protobuf wire format for the few Foxglove schemas kinoplan records, in bulk.

A recording is thousands of small messages whose *shape* never changes: a robot disc, K
obstacle discs, a line of M points. Building them as message objects costs a Python
object per vector, colour and point (hundreds per tick). Here each shape is encoded once
as a template, with every varying number at a fixed byte offset (a ``double`` is always
8 bytes on the wire, wire type 1), and a NumPy structured view over copies of the template
fills N records at once: one array assignment per number for a whole episode or a whole
tree. Only the timestamp (a varint) and the length prefixes of variable-length parts are
written per message, in a few bytes of Python.

The bytes are standard protobuf (the proto3 encoding of ``foxglove.*`` messages, see
https://protobuf.dev/programming-guides/encoding/). Constant zeros are left out as proto3
does; a slot is written even when it holds 0.0, which every parser reads as the same
message.
Field numbers follow the schemas that ``foxglove-sdk`` ships (``foxglove.messages.X
.get_schema()``); ``tests/recording/test_wire.py`` decodes these bytes and the SDK's own
encoding of the same content and compares them field by field.
"""

from __future__ import annotations

import functools
import math
import struct

import numpy as np

__all__ = [
    "Layout",
    "cat",
    "color",
    "cylinder",
    "double",
    "entity_prefix",
    "enum",
    "line",
    "line_piece",
    "line_prefix",
    "line_suffix",
    "message",
    "point",
    "point_xy",
    "pose",
    "quaternion",
    "string",
    "timestamp_field",
    "varint",
    "vector3",
]

_F64_AT = struct.Struct("<d")
_LEN = 2  # wire type: length-delimited
_F64 = 1  # wire type: 64-bit


def varint(n: int) -> bytes:
    """Base-128 varint of a non-negative integer (negative int64: two's complement)."""
    n = int(n)
    if n < 0:
        n += 1 << 64
    if n < 0x80:
        return bytes((n,))
    out = bytearray()
    while n > 0x7F:
        out.append((n & 0x7F) | 0x80)
        n >>= 7
    out.append(n)
    return bytes(out)


def _key(field: int, wire: int) -> bytes:
    return varint(field << 3 | wire)


#: A piece of a message: its bytes and the byte offsets of its named ``double`` slots.
Piece = tuple[bytes, dict[str, int]]


def double(field: int, value: float | str) -> Piece:
    """A ``double`` field: a constant, or a slot named ``value`` filled later. A constant
    0.0 is left out, as proto3 writes it (a slot is always written, whatever it holds)."""
    k = _key(field, _F64)
    if isinstance(value, str):
        return k + bytes(8), {value: len(k)}
    value = float(value)
    if value == 0.0 and math.copysign(1.0, value) > 0:
        return b"", {}
    return k + struct.pack("<d", value), {}


def string(field: int, text: str) -> Piece:
    data = text.encode()
    return _key(field, _LEN) + varint(len(data)) + data, {}


def enum(field: int, value: int) -> Piece:
    return _key(field, 0) + varint(value), {}


def cat(*pieces: Piece) -> Piece:
    """Pieces one after the other (fields of one message)."""
    data = bytearray()
    slots: dict[str, int] = {}
    for body, names in pieces:
        for name, offset in names.items():
            if name in slots:
                raise ValueError(f"slot {name!r} appears twice")
            slots[name] = len(data) + offset
        data += body
    return bytes(data), slots


def message(field: int, *pieces: Piece) -> Piece:
    """A nested message in field ``field`` (its length is fixed: every slot is 8 bytes)."""
    body, slots = cat(*pieces)
    head = _key(field, _LEN) + varint(len(body))
    return head + body, {name: offset + len(head) for name, offset in slots.items()}


def vector3(field: int, x, y, z) -> Piece:
    """``foxglove.Vector3`` (also ``foxglove.Point3``: the same three doubles)."""
    return message(field, double(1, x), double(2, y), double(3, z))


def quaternion(field: int, x, y, z, w) -> Piece:
    return message(field, double(1, x), double(2, y), double(3, z), double(4, w))


def color(field: int, rgba) -> Piece:
    return message(field, *(double(i + 1, c) for i, c in enumerate(rgba)))


def pose(field: int, x, y, z, qz=0.0, qw=1.0) -> Piece:
    """``foxglove.Pose``: position and a rotation about z (``qz``, ``qw``)."""
    return message(field, vector3(1, x, y, z), quaternion(2, 0.0, 0.0, qz, qw))


def point(x="x", y="y", z="z") -> Piece:
    """One ``LinePrimitive.points`` element (field 5, ``foxglove.Point3``)."""
    return vector3(5, x, y, z)


def point_xy() -> Piece:
    """A ``LinePrimitive.points`` element in the line's plane: ``x``, ``y`` slots and no
    ``z`` (0, the line's pose gives the height): 20 bytes instead of 29."""
    return message(5, double(1, "x"), double(2, "y"))


def cylinder(x, y, z, sx, sy, sz, rgba) -> Piece:
    """One ``SceneEntity.cylinders`` element (field 10, ``foxglove.CylinderPrimitive``)."""
    return message(
        10,
        pose(1, x, y, z),
        vector3(2, sx, sy, sz),
        double(3, 1.0),  # bottom_scale
        double(4, 1.0),  # top_scale
        color(5, rgba),
    )


#: ``foxglove.LinePrimitive.Type``.
LINE_TYPES = {"LineStrip": 0, "LineLoop": 1, "LineList": 2}


@functools.lru_cache(maxsize=256)
def _line_head(kind: str, thickness: float, z: float = 0.0) -> bytes:
    body, _ = cat(enum(1, LINE_TYPES[kind]), pose(2, 0.0, 0.0, z), double(3, thickness))
    return body


@functools.lru_cache(maxsize=4096)
def line_prefix(kind: str, thickness: float, n_points: int, point_size: int, rgba: tuple, z: float = 0.0) -> bytes:
    """The bytes of a ``SceneEntity.lines`` element (field 11) that come before its
    ``n_points`` points of ``point_size`` bytes each, the line's pose raised by ``z``;
    :func:`line_suffix` follows them."""
    head = _line_head(kind, thickness, z)
    tail = line_suffix(rgba)
    return _key(11, _LEN) + varint(len(head) + n_points * point_size + len(tail)) + head


@functools.lru_cache(maxsize=256)
def line_suffix(rgba: tuple) -> bytes:
    body, _ = color(6, rgba)
    return body


def line_piece(kind: str, thickness: float, points: list[Piece], rgba) -> Piece:
    """A ``SceneEntity.lines`` element with a fixed number of points (slots allowed)."""
    return message(11, enum(1, LINE_TYPES[kind]), pose(2, 0.0, 0.0, 0.0), double(3, thickness), *points, color(6, rgba))


def line(kind: str, thickness: float, points_blob: bytes, n_points: int, rgba, z: float = 0.0) -> bytes:
    """A whole ``SceneEntity.lines`` element around already-encoded points (see
    :func:`point_xy`), at height ``z``."""
    size = len(points_blob) // n_points if n_points else 0
    return line_prefix(kind, thickness, n_points, size, rgba, z) + points_blob + line_suffix(rgba)


@functools.lru_cache(maxsize=64)
def _seconds(sec: int) -> bytes:
    return b"\x08" + varint(sec) if sec else b""


def timestamp_field(field: int, ns: int) -> bytes:
    """A ``google.protobuf.Timestamp`` in field ``field`` (seconds, nanoseconds)."""
    sec, nsec = divmod(int(ns), 1_000_000_000)
    body = _seconds(sec) + (b"\x10" + varint(nsec) if nsec else b"")
    return _key(field, _LEN) + varint(len(body)) + body


@functools.lru_cache(maxsize=4096)
def entity_prefix(length: int) -> bytes:
    """``SceneUpdate.entities`` (field 2) element header for an entity of ``length`` bytes."""
    return b"\x12" + varint(length)


class Layout:
    """A message shape whose numbers are filled for many records at once.

    Parameters
    ----------
    piece : Piece
        Template bytes and the offsets of the ``double`` slots (see :func:`double`).

    Examples
    --------
    >>> lay = Layout(point())
    >>> lay.size
    29
    >>> blob = lay.fill(2, x=[1.0, 2.0], y=0.5, z=0.0)
    >>> len(blob)
    58
    """

    def __init__(self, piece: Piece):
        data, slots = piece
        self.size = len(data)
        self.slots = tuple(slots)
        self._template = np.frombuffer(data, dtype=np.uint8)
        self._bytes = data
        self._offsets = slots
        # The slots as fields of a structured view over the records' bytes.
        self._dtype = np.dtype(
            {
                "names": list(slots),
                "formats": ["<f8"] * len(slots),
                "offsets": list(slots.values()),
                "itemsize": len(data),
            }
        )

    def pack(self, **values: float) -> bytes:
        """One record from scalars (a live tick: ``struct`` beats NumPy's per-call overhead)."""
        buf = bytearray(self._bytes)
        offsets = self._offsets
        for name, value in values.items():
            _F64_AT.pack_into(buf, offsets[name], value)
        return bytes(buf)

    def fill(self, n: int, **values) -> bytes:
        """``n`` records, slot by slot from scalars or length-``n`` arrays, as one blob
        (a slot not given keeps the template's value, 0.0)."""
        n = int(n)
        if n == 1:
            return self.pack(**{k: np.asarray(v, dtype=np.float64).reshape(-1)[0] for k, v in values.items()})
        raw = np.empty((n, self.size), dtype=np.uint8)
        raw[:] = self._template
        view = raw.reshape(-1).view(self._dtype)
        for name, value in values.items():
            view[name] = value
        return raw.tobytes()
