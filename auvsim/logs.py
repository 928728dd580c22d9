"""Reading a run's LCM event log (lcm-logger format) into decoded messages."""
from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Iterable, Optional

import lcm

import auv

CHANNEL_TYPES = {
    "SIM_CLOCK": auv.sim_clock_t,
    "SIM_ACK": auv.sim_ack_t,
    "AUV_STATE": auv.vehicle_state_t,
    "AUV_NAV": auv.nav_t,
    "AUV_THRUSTER_CMD": auv.thruster_command_t,
    "AUV_THRUSTER_STATE": auv.thruster_state_t,
    "AUV_REFERENCE": auv.autopilot_reference_t,
    "AUV_AUTOPILOT_STATUS": auv.autopilot_status_t,
    "AUV_MISSION_PLAN": auv.mission_plan_t,
    "AUV_MISSION_STATUS": auv.mission_status_t,
    "AUV_POI_DETECTION": auv.poi_detection_t,
    "AUV_HEARTBEAT": auv.heartbeat_t,
    "AUVSIM_RUN": auv.run_info_t,
}


def iter_events(path: Path, channel_prefix: str = "") -> Iterable[tuple[str, bytes]]:
    """(channel without prefix, raw bytes) of every event of a known channel, in log order."""
    log = lcm.EventLog(str(path), "r")
    try:
        for event in log:
            ch = event.channel
            if channel_prefix:
                if not ch.startswith(channel_prefix):
                    continue
                ch = ch[len(channel_prefix):]
            if ch in CHANNEL_TYPES:
                yield ch, event.data
    finally:
        log.close()


def read_log(path: Path, channels: Optional[Iterable[str]] = None, channel_prefix: str = "") -> dict[str, list]:
    """Decoded messages per channel (prefix removed). Undecodable events are skipped."""
    wanted = set(channels) if channels is not None else set(CHANNEL_TYPES)
    out: dict[str, list] = defaultdict(list)
    for ch, data in iter_events(path, channel_prefix):
        if ch in wanted:
            try:
                out[ch].append(CHANNEL_TYPES[ch].decode(data))
            except Exception:  # noqa: BLE001 - a corrupt event is skipped, not fatal
                continue
    return out


def raw_channel(path: Path, channel: str, channel_prefix: str = "") -> list[bytes]:
    """The raw bytes of every event on one channel: for bit-identity checks."""
    return [data for ch, data in iter_events(path, channel_prefix) if ch == channel]
