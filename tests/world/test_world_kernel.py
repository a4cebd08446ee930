"""The scalar Numba kernel: its contract, and agreement with the numpy batched path."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from world_oracle import crosser, random_edge, random_field, random_obstacle, random_trajectory_obstacle

import kinoplan as kp
from kinoplan._jit import JIT_ENABLED, njit
from kinoplan.world.collision import (
    PackedWorld,
    edge_first_contact,
    edges_first_contact,
    first_contact_batch,
)


def _batch_world(seed: int, m: int = 100):
    """A random world and ``m`` random edges, a tenth of them with a fast crosser."""
    rng = np.random.default_rng(seed)
    edges = [random_edge(rng, pos=5.0, vel=4.0) for _ in range(m)]
    c = np.array([e[0] for e in edges])
    t0 = np.array([e[1] for e in edges])
    dur = np.array([e[2] for e in edges])
    obs = [random_obstacle(rng, growth=True) for _ in range(int(rng.integers(0, 11)))]
    obs += [random_trajectory_obstacle(rng, growth=True) for _ in range(int(rng.integers(0, 3)))]
    obs += [crosser(rng, c[k], t0[k], dur[k]) for k in range(0, m, 10)]
    world = kp.World(obs, random_field(rng), robot_radius=float(rng.uniform(0.0, 0.3)))
    return world, c, t0, dur


@pytest.fixture(scope="module")
def batches():
    return [_batch_world(seed) for seed in range(40)]


def test_jit_kernel_equals_numpy_path(batches):
    """4000 random edges: the same operations in the same order, so the same bits."""
    n_hits = 0
    for world, c, t0, dur in batches:
        jit = edges_first_contact(c, t0, dur, *world.packed())
        ref = first_contact_batch(c, t0, dur, world.packed())
        np.testing.assert_array_equal(jit, ref)
        n_hits += int(np.isfinite(jit).sum())
    assert n_hits > 1000


@pytest.mark.parametrize("method", ["jit", "numpy"])
def test_batch_equals_loop(batches, method):
    for world, c, t0, dur in batches[:10]:
        batch = world.first_contact_edges(c, t0, dur, method=method)
        loop = np.array([world.first_contact_edges(c[k], t0[k], dur[k], method=method) for k in range(len(c))])
        np.testing.assert_array_equal(batch, loop)
        # One Trajectory per edge through the public call, too (its duration is a difference
        # of knots, so it may differ from `dur` in the last bit).
        trajs = [kp.Trajectory._trusted(np.array([t0[k], t0[k] + dur[k]]), c[k : k + 1]) for k in range(len(c))]
        single = np.array([world.first_contact(tr, method=method) for tr in trajs])
        np.testing.assert_array_equal(np.isinf(single), np.isinf(loop))
        np.testing.assert_allclose(single, loop, rtol=0, atol=1e-9)


def test_scalar_kernel_signature(batches):
    world, c, t0, dur = batches[3]
    packed = world.packed()
    assert isinstance(packed, PackedWorld)
    assert packed._fields == (
        "piece_lo",
        "piece_hi",
        "piece_origin",
        "piece_coeffs",
        "piece_radius",
        "piece_growth",
        "piece_owner",
        "field",
    )
    for name, arr in packed._asdict().items():
        assert isinstance(arr, np.ndarray) and not arr.flags.writeable, name
        assert arr.dtype == (np.int64 if name == "piece_owner" else np.float64), name
    batch = edges_first_contact(c, t0, dur, *packed)
    for k in range(len(c)):
        t = edge_first_contact(c[k], float(t0[k]), float(dur[k]), *packed)
        assert isinstance(t, float)
        assert t == batch[k] or (math.isinf(t) and math.isinf(batch[k]))


def test_callable_from_user_njit_code():
    """The planner calls the kernel from its own compiled loop."""

    @njit
    def count_free(coeffs, t_start, durations, lo, hi, origin, pc, radius, growth, owner, field):
        free = 0
        for k in range(coeffs.shape[0]):
            t = edge_first_contact(
                coeffs[k], t_start[k], durations[k], lo, hi, origin, pc, radius, growth, owner, field
            )
            if t == math.inf:
                free += 1
        return free

    world, c, t0, dur = _batch_world(99, m=50)
    expected = int(np.isinf(world.first_contact_edges(c, t0, dur, method="numpy")).sum())
    assert count_free(c, t0, dur, *world.packed()) == expected


def test_packed_pieces_owner_and_radii():
    mate = kp.Trajectory.from_states([[0, 0, 0, 0], [1, 0, 0, 0], [2, 1, 0, 0]], [0.0, 1.0, 2.0])
    world = kp.World(
        [
            kp.MovingCircle((1.0, 2.0), (0.5, 0.0), 0.3),
            kp.TrajectoryObstacle(mate, 0.2),
            kp.MovingCircle((0.0, 0.0), radius=0.1, radius_growth=0.2),
        ],
        kp.Field(length=10.0, width=6.0),
        robot_radius=0.25,
    )
    p = world.packed()
    # 1 piece, 2 edges + 2 holds, 2 (split at the snapshot time for the growth).
    np.testing.assert_array_equal(p.piece_owner, [0, 1, 1, 1, 1, 2, 2])
    np.testing.assert_allclose(p.piece_radius[:5], [0.55, 0.45, 0.45, 0.45, 0.45])
    np.testing.assert_allclose(p.field, [-5.0, 5.0, -3.0, 3.0])
    assert kp.World([], None).packed().field.tolist() == [-math.inf, math.inf, -math.inf, math.inf]
    empty = kp.World([]).packed()
    assert empty.piece_coeffs.shape == (0, 2, 4) and empty.piece_owner.dtype == np.int64


def test_never_nan_on_extreme_input():
    rng = np.random.default_rng(0)
    world = kp.World([kp.MovingCircle((1e8, -1e8), (1e6, 0.0), 1e3)], kp.Field(length=1e9, width=1e9))
    c = rng.normal(0, 1e7, (200, 2, 4))
    t0 = rng.uniform(0, 1e3, 200)
    dur = rng.uniform(0, 1e3, 200)
    for method in ["jit", "numpy"]:
        out = world.first_contact_edges(c, t0, dur, method=method)
        assert not np.isnan(out).any()


def test_kernel_runs_without_numba(batches):
    """KINOPLAN_DISABLE_JIT=1: the same code as plain Python gives the same answers."""
    world, c, t0, dur = batches[7]
    world2, c2, t02, dur2 = batches[8]
    n = 40
    script = textwrap.dedent(
        """
        import json, sys
        import numpy as np
        from kinoplan._jit import JIT_ENABLED
        from kinoplan.world.collision import edges_first_contact
        data = json.load(sys.stdin)
        assert not JIT_ENABLED
        out = []
        for item in data:
            packed = [np.asarray(a) for a in item["packed"]]
            packed[6] = packed[6].astype(np.int64)
            packed[3] = packed[3].reshape(-1, 2, 4)
            r = edges_first_contact(np.asarray(item["c"]), np.asarray(item["t0"]), np.asarray(item["dur"]), *packed)
            out.append([float(x) for x in r])
        print(json.dumps(out))
        """
    )

    def pack(w, cc, tt, dd):
        arrs = [np.asarray(a).tolist() for a in w.packed()]
        return {"packed": arrs, "c": cc[:n].tolist(), "t0": tt[:n].tolist(), "dur": dd[:n].tolist()}

    payload = json.dumps([pack(world, c, t0, dur), pack(world2, c2, t02, dur2)])
    env = dict(os.environ, KINOPLAN_DISABLE_JIT="1")
    src = str(Path(kp.__file__).resolve().parents[1])
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.run(
        [sys.executable, "-c", script], input=payload, capture_output=True, text=True, env=env, timeout=300, check=False
    )
    assert proc.returncode == 0, proc.stderr
    plain = json.loads(proc.stdout)
    for got, (w, cc, tt, dd) in zip(plain, [(world, c, t0, dur), (world2, c2, t02, dur2)]):
        ref = first_contact_batch(cc[:n], tt[:n], dd[:n], w.packed())
        np.testing.assert_array_equal(got, ref)
        if JIT_ENABLED:
            np.testing.assert_array_equal(got, edges_first_contact(cc[:n], tt[:n], dd[:n], *w.packed()))
