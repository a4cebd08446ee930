"""``--live``: each control tick reaches a Foxglove WebSocket client while the episode runs.

A real client (``websockets``) connects to the server on loopback and subscribes; the
episode then runs with :class:`~kinoplan.recording.TickStream` as its ``on_tick`` hook.
One simulated second in, the hook waits for the client to have received ticks: had they
been sent only after the episode, none could have arrived by then.
"""

from __future__ import annotations

import asyncio
import json
import os
import threading
import time

import pytest

_IN_CI = bool(os.environ.get("CI"))
if not _IN_CI:
    pytest.importorskip("foxglove", reason="foxglove-sdk not installed: pip install 'kinoplan[foxglove]'")
    pytest.importorskip("websockets", reason="websockets not installed (test extra)")

import websockets  # noqa: E402

from kinoplan.experiments.episode import episode, episode_goal  # noqa: E402
from kinoplan.online import OnlineConfig  # noqa: E402
from kinoplan.recording import Recorder, TickStream  # noqa: E402

_TOPICS = ("/tracking", "/plan_cycles", "/robot")


class _Client:
    """A Foxglove WebSocket client in its own thread: subscribes to ``_TOPICS`` and keeps
    every message's topic and payload, in arrival order."""

    def __init__(self, port: int):
        self.port = port
        self.messages: list[tuple[str, bytes]] = []
        self.lock = threading.Lock()
        self.arrived = threading.Event()  # the first /tracking message is in
        self.stop = threading.Event()
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        try:
            asyncio.run(self._main())
        except BaseException as exc:  # reported by the test, not lost in the thread
            self.error = exc

    async def _main(self) -> None:
        uri = f"ws://127.0.0.1:{self.port}"
        async with websockets.connect(uri, subprotocols=["foxglove.sdk.v1"], open_timeout=10) as ws:
            channels: dict[str, dict] = {}
            while not set(_TOPICS) <= set(channels):
                msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
                if msg["op"] == "advertise":
                    channels.update({c["topic"]: c for c in msg["channels"]})
            topic_of = {}
            subs = []
            for k, topic in enumerate(_TOPICS):
                topic_of[k + 1] = topic
                subs.append({"id": k + 1, "channelId": channels[topic]["id"]})
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            while not self.stop.is_set():
                try:
                    data = await asyncio.wait_for(ws.recv(), 0.1)
                except TimeoutError:
                    continue
                if isinstance(data, bytes) and data[0] == 1:  # opcode 1: message data
                    topic = topic_of[int.from_bytes(data[1:5], "little")]
                    with self.lock:
                        self.messages.append((topic, data[13:]))
                    if topic == "/tracking":
                        self.arrived.set()

    def tracking_times(self) -> list[float]:
        with self.lock:
            return [json.loads(p)["t"] for topic, p in self.messages if topic == "/tracking"]

    def count(self, topic: str) -> int:
        with self.lock:
            return sum(t == topic for t, _ in self.messages)


def test_ticks_reach_a_websocket_client_during_the_episode():
    subscribed = threading.Event()

    class Listener:  # foxglove.websocket.ServerListener
        def on_subscribe(self, client, channel):
            if channel.topic == "/tracking":
                subscribed.set()

    rec = Recorder(live=True, port=0, server_listener=Listener())
    client = _Client(rec.port)
    try:
        client.thread.start()
        assert subscribed.wait(15), f"the client never subscribed ({client.error!r})"
        stream = TickStream(rec, goal=episode_goal())
        during: list = []

        def on_tick(tick):
            stream(tick)
            if tick.t >= 1.0 and not during:  # one simulated second in, the episode still running
                during.append((client.arrived.wait(15), client.tracking_times(), tick.t))

        result = episode(seed=3, sections={"online": OnlineConfig(max_time=2.0)}, on_tick=on_tick)
        stream.flush()  # the ticks of the last 0.1 s
        assert during, "the episode ended before t = 1 s"
        arrived, times, t_check = during[0]
        assert arrived, f"no tick had reached the client by t = {t_check:.2f} s ({client.error!r})"
        assert times and max(times) <= t_check < float(result.t[-1])
        # Everything arrives, in order, once: every tick and every plan cycle of the episode.
        for _ in range(100):
            if client.count("/tracking") >= len(result.t) or client.error is not None:
                break
            client.arrived.clear()
            client.arrived.wait(0.1)
        assert client.tracking_times() == pytest.approx(result.t.tolist(), abs=1e-9)
        assert client.count("/plan_cycles") == len(result.plans) > 0
        assert client.count("/robot") == len(result.t)
        assert stream.ticks == len(result.t) and stream.slept_s == 0.0
    finally:
        client.stop.set()
        client.thread.join(5)
        rec.close()
    assert client.error is None, repr(client.error)


def test_simulate_live_streams_tick_by_tick(tmp_path, capsys):
    """``kinoplan simulate --live --record``: the same recording, logged while the episode
    runs (a one-second episode, paced to its own speed on the simulated clock)."""
    from mcap.reader import make_reader

    from kinoplan.cli import main

    config = tmp_path / "short.toml"
    config.write_text("[online]\nmax_time = 1.0\n")
    path = tmp_path / "live.mcap"
    args = ["simulate", "--seed", "2", "--obstacles", "2", "--config", str(config), "--live", "--port", "0"]
    assert main([*args, "--record", str(path), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Foxglove live: open connection ws://127.0.0.1:" in out
    assert "tick by tick" in out and "% of the episode's" in out
    with open(path, "rb") as fh:
        summary = make_reader(fh).get_summary()
    counts = {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}
    assert counts["/tracking"] == counts["/robot"] == 60  # one second at 60 Hz
    assert counts["/field"] == 1 and counts["/plan_cycles"] > 0


def test_an_interrupted_live_episode_still_finishes_the_file_and_stops_the_server(tmp_path, capsys, monkeypatch):
    """Ctrl-C half a second into ``kinoplan simulate --live --record``: the stream is closed
    on the way out (TickStream.closing_on_error): the ticks so far are in a finished MCAP
    file and nothing listens on the port any more."""
    import re
    import socket

    from mcap.reader import make_reader

    import kinoplan.experiments.episode as episode_module
    from kinoplan.cli import main

    real = episode_module.episode

    def interrupted(**kwargs):
        stream = kwargs["on_tick"]

        def on_tick(tick):
            stream(tick)
            if tick.t >= 0.5 - 1e-9:
                raise KeyboardInterrupt

        return real(**{**kwargs, "on_tick": on_tick})

    monkeypatch.setattr(episode_module, "episode", interrupted)
    path = tmp_path / "cut.mcap"
    args = ["simulate", "--seed", "2", "--obstacles", "2", "--live", "--port", "0", "--record", str(path)]
    assert main([*args, "--out", str(tmp_path)]) == 130
    out = capsys.readouterr().out
    port = int(re.search(r"ws://127\.0\.0\.1:(\d+)", out).group(1))
    with open(path, "rb") as fh:
        summary = make_reader(fh).get_summary()  # None for a file that was never finished
    assert summary is not None
    counts = {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}
    assert counts["/tracking"] == counts["/robot"] == 31  # t = 0, 1/60, ..., 0.5: held ones flushed too
    # The server's stop() returns before its runtime has closed the listening socket: wait
    # (up to 10 s) for the port to refuse, which it never does if the server was left up.
    deadline = time.monotonic() + 10.0
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=5).close()
        except ConnectionRefusedError:
            break
        assert time.monotonic() < deadline, f"port {port} still accepts connections 10 s after the interrupt"
        time.sleep(0.05)
