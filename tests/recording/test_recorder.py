"""MCAP recording read back with the mcap reader; the live server with a WebSocket client."""

from __future__ import annotations

import asyncio
import json
import math
import os

import numpy as np
import pytest

from kinoplan.errors import InvalidInputError

# foxglove-sdk and mcap come with the foxglove extra, which CI installs (test extra).
_IN_CI = bool(os.environ.get("CI"))
if not _IN_CI:
    pytest.importorskip("foxglove", reason="foxglove-sdk not installed: pip install 'kinoplan[foxglove]'")
    pytest.importorskip("mcap", reason="mcap reader not installed: pip install 'kinoplan[foxglove]'")

from mcap.reader import make_reader  # noqa: E402

from kinoplan.recording import CHANNELS, Recorder, record_episode  # noqa: E402


@pytest.fixture(scope="module")
def result():
    from kinoplan.experiments.episode import episode

    return episode(seed=3, keep_tree=True)


@pytest.fixture(scope="module")
def recorded(result, tmp_path_factory):
    path = tmp_path_factory.mktemp("mcap") / "episode.mcap"
    summary = record_episode(result, path, start_ns=1_700_000_000_000_000_000)
    return path, summary


def _read(path):
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        messages = [(channel.topic, message.log_time, message.data) for _, channel, message in reader.iter_messages()]
    return summary, messages


def test_channels_and_schemas(recorded):
    path, _ = recorded
    summary, _ = _read(path)
    topics = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
    assert set(topics) == set(CHANNELS)
    for topic, schema in topics.items():
        assert schema.name == CHANNELS[topic]
        if schema.name.startswith("foxglove."):
            assert schema.encoding == "protobuf" and len(schema.data) > 0  # a FileDescriptorSet
        else:
            assert schema.encoding == "jsonschema"
            assert "error_position" in json.loads(schema.data)["properties"] or topic == "/plan_cycles"


def test_message_counts(recorded, result):
    path, summary = recorded
    mcap_summary, messages = _read(path)
    counts: dict[str, int] = {}
    for topic, _, _ in messages:
        counts[topic] = counts.get(topic, 0) + 1
    ticks = len(result.t)
    assert ticks > 100
    for topic in ("/tf", "/robot", "/obstacles", "/tracking"):
        assert counts[topic] == ticks, topic
    assert counts["/field"] == 1
    assert counts["/plan_cycles"] == len(result.plans)
    assert counts["/predictions"] == sum(p.obstacles is not None for p in result.plans)
    assert counts["/plan"] == sum(p.trajectory is not None for p in result.plans)
    # A tree that is only its root (the start already at the goal) has no edge to draw.
    assert counts["/tree"] == sum(p.tree is not None and len(p.tree.parents) > 1 for p in result.plans) > 0
    assert summary.messages == len(messages) == sum(mcap_summary.statistics.channel_message_counts.values())


def test_timestamps_monotonic_and_on_the_episode_clock(recorded, result):
    path, _ = recorded
    _, messages = _read(path)
    by_topic: dict[str, list[int]] = {}
    for topic, log_time, _ in messages:
        by_topic.setdefault(topic, []).append(log_time)
    for topic, times in by_topic.items():
        assert np.all(np.diff(times) >= 0), topic
    tracking = np.array(by_topic["/tracking"], dtype=np.int64) - 1_700_000_000_000_000_000
    np.testing.assert_allclose(tracking * 1e-9, result.t, atol=1e-9)
    # Ticks are strictly increasing: one message per tick, none repeated.
    assert np.all(np.diff(by_topic["/tf"]) > 0)


def test_tracking_rows_are_the_episode_errors(recorded, result):
    path, _ = recorded
    _, messages = _read(path)
    rows = [json.loads(data) for topic, _, data in messages if topic == "/tracking"]
    err = result.ref_pose[:, :2] - result.pose[:, :2]
    np.testing.assert_allclose([r["error_position"] for r in rows], np.hypot(err[:, 0], err[:, 1]), atol=1e-12)
    np.testing.assert_allclose([r["u"] for r in rows], result.command[:, 0])
    assert all(-math.pi <= r["error_heading"] <= math.pi for r in rows)
    cycles = [json.loads(data) for topic, _, data in messages if topic == "/plan_cycles"]
    assert [c["status"] for c in cycles] == [p.status for p in sorted(result.plans, key=lambda p: p.t_snapshot)]


def test_scene_messages_are_protobuf_scene_updates(recorded):
    """Without a protobuf runtime, check the wire format: a SceneUpdate whose entity
    carries the frame id and entity id that the 3D panel needs."""
    path, _ = recorded
    _, messages = _read(path)
    robot = next(data for topic, _, data in messages if topic == "/robot")
    assert b"field" in robot and b"robot" in robot and b"reference" in robot
    tree = next(data for topic, _, data in messages if topic == "/tree")
    assert len(tree) > 1000  # dozens of edges, three samples each


def test_recorder_refuses_no_sink_and_bad_time(tmp_path):
    with pytest.raises(InvalidInputError, match="mcap"):
        Recorder()
    with Recorder(mcap=tmp_path / "x.mcap") as rec, pytest.raises(InvalidInputError, match="t: expected a finite"):
        zeros = [0.0, 0.0, 0.0]
        rec.tick(float("nan"), pose=zeros, velocity=zeros, ref_pose=zeros, ref_velocity=zeros, command=zeros)


def test_live_server_on_loopback_streams_channels():
    if not _IN_CI:
        pytest.importorskip("websockets", reason="websockets not installed (test extra)")
    import websockets

    rec = Recorder(live=True, port=0)
    try:
        port = rec.port
        assert port and port > 0

        async def client():
            uri = f"ws://127.0.0.1:{port}"
            async with websockets.connect(uri, subprotocols=["foxglove.sdk.v1"], open_timeout=5) as ws:
                info = json.loads(await asyncio.wait_for(ws.recv(), 5))
                assert info["op"] == "serverInfo"
                advertised = {}
                while set(advertised) != set(CHANNELS):
                    msg = json.loads(await asyncio.wait_for(ws.recv(), 5))
                    if msg["op"] == "advertise":
                        advertised.update({c["topic"]: c for c in msg["channels"]})
                assert advertised["/robot"]["schemaName"] == "foxglove.SceneUpdate"
                channel_id = advertised["/tracking"]["id"]
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": channel_id}]}))
                for k in range(50):  # log until the subscription is in place and a message arrives
                    rec.tick(
                        k / 60,
                        pose=[0, 0, 0],
                        velocity=[0, 0, 0],
                        ref_pose=[0.3, 0.4, 0],
                        ref_velocity=[0, 0, 0],
                        command=[0, 0, 0],
                    )
                    try:
                        data = await asyncio.wait_for(ws.recv(), 0.1)
                    except TimeoutError:
                        continue
                    if isinstance(data, bytes) and data[0] == 1:  # opcode 1: message data
                        sub_id = int.from_bytes(data[1:5], "little")
                        payload = json.loads(data[13:])
                        return sub_id, payload
                raise AssertionError("no message data arrived")

        sub_id, payload = asyncio.run(client())
        assert sub_id == 7
        assert payload["error_position"] == pytest.approx(0.5)
    finally:
        rec.close()


def test_simulate_record_writes_an_mcap(tmp_path, capsys):
    from kinoplan.cli import main

    path = tmp_path / "run.mcap"
    assert main(["simulate", "--seed", "2", "--obstacles", "3", "--record", str(path), "--out", str(tmp_path)]) == 0
    assert "% of the episode's" in capsys.readouterr().out
    with open(path, "rb") as fh:
        summary = make_reader(fh).get_summary()
    assert {c.topic for c in summary.channels.values()} == set(CHANNELS)
    tree_channel = next(c.id for c in summary.channels.values() if c.topic == "/tree")
    assert summary.statistics.channel_message_counts[tree_channel] > 0  # --record keeps the trees
