"""A thinned copy of a run's bus log (a sweep's `keep: metrics`): what the figures and a later
`auvsim compare` read, at a fraction of the size.

Per channel, a message is kept when its simulated time (utime, the first field of every type but
run_info_t) has reached the channel's next slot of 1/rate_hz; the last message of each channel is
kept too, so the final state is there. SIM_ACK (the lockstep handshake, which no figure draws) is
dropped; AUVSIM_RUN, the references, the mission's plan, statuses and detections and the heartbeats
come at a few Hz or less and are kept at the rate like any channel (all of them when slower). The
SIM_CLOCKs kept carry the run id, so auvbus.eventlog.read_log still tells the run's messages."""
from __future__ import annotations

import struct
from pathlib import Path

import lcm

DROPPED = {"SIM_ACK"}
THIN_LOG = "bus.thin.lcmlog"


def thin_log(src: Path, dst: Path, rate_hz: float, channel_prefix: str = "") -> tuple[int, int]:
    """Writes the thinned copy of `src` to `dst`; returns (events read, events written)."""
    period_us = 1e6 / rate_hz
    next_slot: dict[str, float] = {}
    last: dict[str, object] = {}        # the newest event of a channel not written yet
    read = written = 0
    reader = lcm.EventLog(str(src), "r")
    writer = lcm.EventLog(str(dst), "w", overwrite=True)
    try:
        for event in reader:
            read += 1
            ch = event.channel
            bare = ch[len(channel_prefix):] if channel_prefix and ch.startswith(channel_prefix) else ch
            if bare in DROPPED:
                continue
            data = event.data
            # the fingerprint (8 bytes), then utime (int64, big-endian); run_info_t has none: kept as it comes
            t = struct.unpack_from(">q", data, 8)[0] if bare != "AUVSIM_RUN" and len(data) >= 16 else None
            if t is None or t >= next_slot.get(ch, -1.0):
                if t is not None:
                    next_slot[ch] = (t // period_us + 1) * period_us
                writer.write_event(event.timestamp, ch, data)
                written += 1
                last.pop(ch, None)
            else:
                last[ch] = event
        for event in last.values():  # each channel's final message, where the slots skipped it
            writer.write_event(event.timestamp, event.channel, event.data)
            written += 1
    finally:
        reader.close()
        writer.close()
    return read, written
