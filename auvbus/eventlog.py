"""The event-log reader: a run's LCM event log (lcm-logger format) into decoded messages.

`read_log` skips, besides events that do not decode, messages that cannot be the run's own
(docs/bus.md, *What the metrics read from the log*: a shared bus may carry a broken or hostile sender's messages):
- of another run: a type with a `run_id` whose id is not the run's (the run id the plant stamped
  on most SIM_CLOCKs of the log, or the one given), untagged (0) ones included;
- with a NaN or infinite number in a field;
- of the wrong shape: on a channel whose arrays have one size for the whole run (the plant's
  thrusters on AUV_THRUSTER_STATE and AUV_THRUSTER_CMD, the autopilot's DOFs on
  AUV_AUTOPILOT_STATUS), a message whose names differ from those most messages carry; on
  AUV_MISSION_STATUS one whose POI ids are not nested with those most statuses list (the planner
  only adds POIs, so its statuses' id sets are all subsets or supersets of each other);
- an AUV_REFERENCE with an unknown mode or heading policy or a negative speed, a SIM_CLOCK with
  an unknown mode.
Each skip is counted per channel and reason in `skipped` (metrics.json `log_messages_skipped`).
"""
from __future__ import annotations

import math
from collections import Counter, defaultdict
from pathlib import Path
from typing import Callable, Iterable, Optional

import lcm

import auv

from .channels import (AUV_AUTOPILOT_STATUS, AUV_HEARTBEAT, AUV_MISSION_PLAN, AUV_MISSION_STATUS, AUV_NAV,
                       AUV_POI_DETECTION, AUV_REFERENCE, AUV_STATE, AUV_THRUSTER_CMD, AUV_THRUSTER_STATE,
                       AUVSIM_RUN, SIM_ACK, SIM_CLOCK)
from .contract import HeadingPolicy, Mode
from .runid import run_id_accepted

CHANNEL_TYPES = {  # the type each channel carries
    SIM_CLOCK: auv.sim_clock_t,
    SIM_ACK: auv.sim_ack_t,
    AUV_STATE: auv.vehicle_state_t,
    AUV_NAV: auv.nav_t,
    AUV_THRUSTER_CMD: auv.thruster_command_t,
    AUV_THRUSTER_STATE: auv.thruster_state_t,
    AUV_REFERENCE: auv.autopilot_reference_t,
    AUV_AUTOPILOT_STATUS: auv.autopilot_status_t,
    AUV_MISSION_PLAN: auv.mission_plan_t,
    AUV_MISSION_STATUS: auv.mission_status_t,
    AUV_POI_DETECTION: auv.poi_detection_t,
    AUV_HEARTBEAT: auv.heartbeat_t,
    AUVSIM_RUN: auv.run_info_t,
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


# Channels whose messages have the same names (array sizes) for the whole run.
SHAPE_KEYS: dict[str, Callable] = {
    "AUV_THRUSTER_STATE": lambda m: tuple(m.names),
    "AUV_THRUSTER_CMD": lambda m: tuple(m.names),
    "AUV_AUTOPILOT_STATUS": lambda m: tuple(m.dof_names),
}
_REFERENCE_MODES = {int(m) for m in Mode}
_HEADING_POLICIES = {int(p) for p in HeadingPolicy}
_FLOAT_FIELDS: dict[type, tuple[tuple[str, int], ...]] = {}  # per type: (field, array depth) of its doubles


def _float_fields(msg_type) -> tuple[tuple[str, int], ...]:
    if msg_type not in _FLOAT_FIELDS:
        _FLOAT_FIELDS[msg_type] = tuple((name, len(dims) if dims else 0) for name, typ, dims in
                                        zip(msg_type.__slots__, msg_type.__typenames__, msg_type.__dimensions__)
                                        if typ in ("double", "float"))
    return _FLOAT_FIELDS[msg_type]


def all_finite(msg) -> bool:
    """Whether no number of the message is NaN or infinite."""
    for name, depth in _float_fields(type(msg)):
        value = getattr(msg, name)
        if depth == 0:
            values = (value,)
        elif depth == 1:
            values = value
        else:
            values = [v for row in value for v in row]
        for v in values:
            if not math.isfinite(v):
                return False
    return True


def message_problem(channel: str, msg) -> Optional[str]:
    """Why one decoded message cannot be the run's own, or None (the shape and the run id are checked
    across the log by `read_log`)."""
    if not all_finite(msg):
        return "a NaN or infinite value"
    if channel == "AUV_REFERENCE":
        if msg.mode not in _REFERENCE_MODES:
            return f"unknown mode {msg.mode}"
        if msg.heading_policy not in _HEADING_POLICIES:
            return f"unknown heading policy {msg.heading_policy}"
        if msg.speed < 0.0:
            return "a negative speed"
    if channel == "SIM_CLOCK" and msg.mode not in (auv.sim_clock_t.MODE_LOCKSTEP, auv.sim_clock_t.MODE_REALTIME):
        return f"unknown clock mode {msg.mode}"
    return None


def log_run_id(clocks: list) -> int:
    """The run id the plant stamped on most SIM_CLOCKs (0: none stamped)."""
    ids = Counter(int(c.run_id) for c in clocks if c.run_id)
    return ids.most_common(1)[0][0] if ids else 0


def read_log(path: Path, channels: Optional[Iterable[str]] = None, channel_prefix: str = "",
             run_id: Optional[int] = None, skipped: Optional[dict] = None) -> dict[str, list]:
    """Decoded messages per channel (prefix removed), in log order. Undecodable events are skipped, and so
    are messages that cannot be the run's (see the module's doc), counted in `skipped` as
    {channel: {reason: count}} when a dict is given. `run_id`: the run's id (default: the one the
    SIM_CLOCKs of the log carry; 0: messages of every run id)."""
    wanted = set(channels) if channels is not None else set(CHANNEL_TYPES)
    decoded: dict[str, list] = defaultdict(list)
    skips: dict[str, Counter] = defaultdict(Counter)
    for ch, data in iter_events(path, channel_prefix):
        if ch in wanted or (ch == "SIM_CLOCK" and run_id is None):
            try:
                msg = CHANNEL_TYPES[ch].decode(data)
            except Exception:  # noqa: BLE001 - a corrupt event is skipped, not fatal
                skips[ch]["does not decode"] += 1
                continue
            problem = message_problem(ch, msg)
            if problem is not None:
                skips[ch][problem] += 1
                continue
            decoded[ch].append(msg)
    own = log_run_id(decoded.get("SIM_CLOCK", [])) if run_id is None else run_id
    out: dict[str, list] = defaultdict(list)
    for ch, msgs in decoded.items():
        if ch not in wanted:
            continue
        if own and "run_id" in CHANNEL_TYPES[ch].__slots__:
            kept = [m for m in msgs if run_id_accepted(own, m.run_id)]
            if len(kept) < len(msgs):
                skips[ch]["another run id"] += len(msgs) - len(kept)
            msgs = kept
        if ch in SHAPE_KEYS and msgs:
            key = SHAPE_KEYS[ch]
            shapes = Counter(key(m) for m in msgs)
            usual = shapes.most_common(1)[0][0]
            kept = [m for m in msgs if key(m) == usual]
            if len(kept) < len(msgs):
                skips[ch][f"names other than the run's {len(usual)} ({', '.join(usual)})"] += len(msgs) - len(kept)
            msgs = kept
        if ch == "AUV_MISSION_STATUS":
            msgs = _nested_pois(msgs, skips[ch])
        if msgs:
            out[ch] = msgs
    if skipped is not None:
        for ch, reasons in skips.items():
            if ch in wanted and reasons:
                skipped.setdefault(ch, {})
                for reason, n in reasons.items():
                    skipped[ch][reason] = skipped[ch].get(reason, 0) + n
    return out


def _nested_pois(statuses: list, skips: Counter) -> list:
    """The mission statuses whose POI ids are nested with (a subset or a superset of) those most statuses
    list: the planner adds POIs as it detects them and never removes one, so its own statuses are all
    nested with each other."""
    if not statuses:
        return statuses
    usual = set(Counter(frozenset(m.poi_id) for m in statuses).most_common(1)[0][0])
    kept = []
    for m in statuses:
        ids = set(m.poi_id)
        if ids <= usual or usual <= ids:
            kept.append(m)
        else:
            skips["POI ids not nested with the run's"] += 1
    return kept


def raw_channel(path: Path, channel: str, channel_prefix: str = "", clear_run_id: bool = False) -> list[bytes]:
    """The raw bytes of every event on one channel: for bit-identity checks. `clear_run_id`: each
    message re-encoded with its run_id set to 0, to compare two runs (each draws its own run id,
    docs/bus.md, *Run id*) of a channel whose type carries one."""
    raw = [data for ch, data in iter_events(path, channel_prefix) if ch == channel]
    msg_type = CHANNEL_TYPES[channel]
    if not clear_run_id or "run_id" not in msg_type.__slots__:
        return raw
    out = []
    for data in raw:
        m = msg_type.decode(data)
        m.run_id = 0
        out.append(m.encode())
    return out
