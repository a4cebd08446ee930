"""kinoplan.recording: episodes as Foxglove data, in an MCAP file or live over WebSocket.

An adapter (docs/architecture.md, "Layers"): it reads what the runtime and the simulator produced and
writes it with Foxglove's well-known schemas through ``foxglove-sdk`` (the ``foxglove``
extra: ``pip install "kinoplan[foxglove]"``). ``import kinoplan`` never imports it.

* :class:`Recorder` — one recording: sinks (an MCAP file, a WebSocket server on
  127.0.0.1), and ``field`` / ``tick`` / ``plan`` calls that log one instant each.
* :class:`TickStream` — ``run_episode(on_tick=TickStream(recorder))``: each tick logged
  while the episode runs (``--live``: a viewer watches it happen).
* :func:`record_episode` — an :class:`~kinoplan.online.loop.EpisodeResult` written after
  the run, all ticks encoded at once (the cheapest way: the episode is not slowed at all
  while it runs).

Channels (topics) and schemas are listed in :mod:`kinoplan.recording.recorder`.
"""

from __future__ import annotations

from .recorder import CHANNELS, Recorder, RecordingSummary, TickStream, record_episode

__all__ = ["CHANNELS", "Recorder", "RecordingSummary", "TickStream", "record_episode"]
