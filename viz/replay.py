"""A run's event log -> `.rrd`, with the live recorder's entity layout (same `Recorder`).

    python -m viz.replay RUN_DIR_OR_LOG [--out PATH] [--channel-prefix P]

Works for any lcm-logger log of our channels, e.g. one recorded off a real vehicle link that
has only AUV_NAV and AUV_THRUSTER_STATE: without AUV_STATE the pose comes from AUV_NAV.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import struct
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

import viz  # noqa: F401  (turns Rerun analytics off before rerun is imported)
import lcm
import numpy as np

from auvbus.contract import VALID_DEPTH, VALID_POSITION
from auvbus.eventlog import CHANNEL_TYPES
from viz.geo import MissionGeometry, mission_geojson, nearest_target
from viz.config import RRD_NAME
from viz.recording import (RECORDED_CHANNELS, Recorder, VehicleInfo, make_blueprint, open_stream, record_period_for,
                           utime_of)

LOG_NAME = "bus.lcmlog"


LCM_LOG_MAGIC = bytes.fromhex("eda1da01")  # every LCM event log event starts with it (big-endian)


class ReplayInputError(ValueError):
    """Input the replay cannot use; `exit_code` 2: missing or not an LCM event log, 1: a log
    without any of the recorded channels (nothing is written)."""

    def __init__(self, message: str, exit_code: int) -> None:
        super().__init__(message)
        self.exit_code = exit_code


@dataclass
class ReplayResult:
    out_rrd: Path
    messages: dict[str, int]   # recorded messages per channel
    undecodable: int


def resolve_log(run_dir_or_log: Path) -> tuple[Path, Optional[Path]]:
    """(event log, run folder or None) for a run folder or a log path."""
    p = Path(run_dir_or_log)
    if p.is_dir():
        return p / LOG_NAME, p
    return p, p.parent if (p.parent / "scenario.resolved.yaml").exists() else None


def all_channels(log: Path, keep: Optional[Callable[[str], bool]] = None,
                 kept: Optional[list] = None) -> Counter:
    """Events per channel name (prefix included) of an LCM event log; ReplayInputError (2) for a
    file that is not one (LCM's reader skips what is not an event, so a text file reads as
    empty: the first bytes tell). With `keep` and `kept`, the (channel, data) of the events whose
    channel `keep` accepts are appended to `kept`, in log order (one pass over the file)."""
    try:
        with open(log, "rb") as f:
            head = f.read(4)
    except OSError as e:
        raise ReplayInputError(f"{log}: cannot read it: {e.strerror}", 2) from None
    if head and head != LCM_LOG_MAGIC:
        raise ReplayInputError(f"{log}: not an LCM event log (it does not start with an LCM event)", 2)
    names: Counter = Counter()
    ev = lcm.EventLog(str(log), "r")
    # the reader's own call, (event number, timestamp, channel, data) per event: lcm.EventLog's
    # iterator wraps each tuple in an Event object, a third of the reading time of a long log
    read = ev.c_eventlog.read_next_event
    try:
        wanted: dict[str, bool] = {}
        while True:
            event = read()
            if not event:
                break
            ch = event[2]
            names[ch] += 1
            if keep is not None:
                w = wanted.get(ch)
                if w is None:
                    w = wanted[ch] = keep(ch)
                if w:
                    kept.append((ch, event[3]))
    except OSError as e:  # a damaged event: what came before counts
        if not names:
            raise ReplayInputError(f"{log}: not a readable LCM event log ({e})", 2) from None
    finally:
        ev.close()
    return names


def prefixes_found(names: Counter) -> list[str]:
    """Channel prefixes under which our channels occur in a log ('' for none), most events first."""
    found: Counter = Counter()
    for name in names:
        for known in CHANNEL_TYPES:
            if name.endswith(known):
                found[name[: -len(known)]] += names[name]
    return [p for p, _ in found.most_common()]


def check_log(log: Path, channel_prefix: str = "", kept: Optional[list] = None) -> set[str]:
    """The recorded channels (prefix removed) in `log`; ReplayInputError unless it is an LCM
    event log holding one under `channel_prefix` (the message names the prefix its channels
    carry, if another). With `kept`, the recorded channels' events are appended to it as
    (channel without prefix, data), in log order."""
    n = len(channel_prefix)
    keep = (lambda ch: ch.startswith(channel_prefix) and ch[n:] in RECORDED_CHANNELS) if kept is not None else None
    names = all_channels(log, keep, kept)
    if kept is not None and n:
        kept[:] = [(ch[n:], data) for ch, data in kept]
    present = {ch[len(channel_prefix):] for ch in names
               if ch.startswith(channel_prefix) and ch[len(channel_prefix):] in RECORDED_CHANNELS}
    if present:
        return present
    under = f" under --channel-prefix {channel_prefix!r}" if channel_prefix else ""
    if not names:
        raise ReplayInputError(f"{log}: the log holds no events: nothing to record", 1)
    text = f"{log}: none of the recorded channels ({', '.join(sorted(RECORDED_CHANNELS))}) is in this log{under}"
    others = [p for p in prefixes_found(names) if p != channel_prefix]
    if others:
        p = others[0]
        example = min((n for n in names if n.startswith(p) and n[len(p):] in CHANNEL_TYPES),
                      key=lambda n: (n[len(p):] != "AUV_STATE", n[len(p):] not in RECORDED_CHANNELS, n))
        text += (f"; its channels carry the prefix {p!r} (e.g. {example}): replay with --channel-prefix {p}" if p
                 else f"; its channels carry no prefix (e.g. {example}): replay without --channel-prefix")
    else:
        shown = sorted(names)[:8]
        text += f"; its channels: {', '.join(shown)}{', ...' if len(names) > len(shown) else ''}"
    raise ReplayInputError(text, 1)


def _span_s(events: list[tuple[str, bytes]]) -> float:
    """Simulation time from the first to the last event of the log [s] (0 for fewer than two)."""
    times = [utime_of(data) for _ch, data in (events[:50] + events[-50:]) if len(data) >= 16]
    return (max(times) - min(times)) / 1e6 if len(times) >= 2 else 0.0


_CURRENT_NE = struct.Struct(">2d")


def log_has_current(events: list[tuple[str, bytes]]) -> bool:
    """Whether any AUV_STATE of the log carries a horizontal current that is not zero: its
    current_ned, the type's last field, read from the message's last 24 bytes (a message of
    another type version, whose fingerprint differs, has none)."""
    from auv import vehicle_state_t
    fingerprint = vehicle_state_t._get_packed_fingerprint()
    unpack = _CURRENT_NE.unpack_from
    for ch, data in events:
        if ch == "AUV_STATE" and data[:8] == fingerprint and len(data) >= 32:
            n, e = unpack(data, len(data) - 24)
            if n or e:
                return True
    return False


def build_recording(run_dir_or_log: Path, out_rrd: Optional[Path] = None, vehicle: Optional[VehicleInfo] = None, *,
                    channel_prefix: str = "", recording_id: Optional[str] = None,
                    flush_period_s: Optional[float] = None, record_period_s: Optional[float] = None) -> ReplayResult:
    """Reads the event log once, in order, and writes the recording. `vehicle` defaults to the run
    folder's scenario.resolved.yaml (or plant_config.json) when there is one; `out_rrd` to
    recording.rrd beside the log. The blueprint shows panels only for channels in the log.
    `record_period_s`: the rows' thinning, by default viz.recording.record_period_for the log's
    span of simulation time; 0 records every message."""
    log, run_dir = resolve_log(run_dir_or_log)
    if not log.exists():
        raise FileNotFoundError(f"no event log at {log}")
    events: list[tuple[str, bytes]] = []
    present = check_log(log, channel_prefix, events)  # before any output is opened: no empty recording
    if vehicle is None:
        vehicle = VehicleInfo.from_run_dir(run_dir) if run_dir is not None else VehicleInfo()
    # the Current tab when the log's current is not zero somewhere (whatever the scenario said)
    vehicle = dataclasses.replace(vehicle, current="AUV_STATE" in present and log_has_current(events))
    out = Path(out_rrd) if out_rrd is not None else log.parent / RRD_NAME
    rec = open_stream(out, recording_id=recording_id, blueprint=make_blueprint(present, vehicle))
    if record_period_s is None:
        record_period_s = record_period_for(_span_s(events))
    recorder = Recorder(rec, vehicle, flush_period_s=flush_period_s, record_period_s=record_period_s)
    decoders = {ch: CHANNEL_TYPES[ch].decode for ch in present}
    try:
        for ch, data in events:
            recorder.on_encoded(ch, data, decoders[ch])
    finally:
        recorder.close()
    return ReplayResult(out, dict(recorder.messages), recorder.undecodable)


GEOJSON_NAME = "track.geojson"
GEOJSON_TRACK_STEP_M = 0.5      # a vertex of the GeoJSON tracks per this much travel
GEOJSON_SAMPLE_S = 0.1          # the positions looked at (the recording's rate)


def _track(points: list, step_m: float) -> Optional[np.ndarray]:
    """The vertices of a path: the first point, each one at least step_m from the last vertex, the last."""
    if not points:
        return None
    out = [points[0]]
    for p in points[1:]:
        if math.dist(p, out[-1]) >= step_m:
            out.append(p)
    if out[-1] != points[-1]:
        out.append(points[-1])
    return np.asarray(out, dtype=np.float64)


def write_geojson(run_dir: Path, out: Optional[Path] = None, channel_prefix: str = "") -> Optional[Path]:
    """track.geojson of a run folder whose scenario sets mission.origin (None, nothing written,
    without one): the true and navigation tracks, the last plan's legs, the POI rectangles with
    their final coverage, the survey area, the detections (with the hidden target each came from,
    by the planner's mission_done.json when there is one, else the nearest) and the hidden targets
    found or not, in longitude/latitude about the origin (viz.geo). One pass over the bus log."""
    run_dir = Path(run_dir)
    vehicle = VehicleInfo.from_run_dir(run_dir)
    if vehicle.origin is None:
        return None
    log = run_dir / LOG_NAME
    period_us = int(GEOJSON_SAMPLE_S * 1e6)
    truth: list = []
    nav: list = []
    plan = None
    detections: list = []
    last_status: Optional[bytes] = None
    next_us = {"AUV_STATE": -1, "AUV_NAV": -1}
    n = len(channel_prefix)
    ev = lcm.EventLog(str(log), "r")
    read = ev.c_eventlog.read_next_event   # (event number, timestamp, channel, data), as all_channels
    while True:
        event = read()
        if not event:
            break
        ch, data = event[2], event[3]
        if n:
            if not ch.startswith(channel_prefix):
                continue
            ch = ch[n:]
        if ch in next_us:
            utime = utime_of(data)
            if utime < next_us[ch]:
                continue
            try:
                m = CHANNEL_TYPES[ch].decode(data)
            except Exception:  # noqa: BLE001 - a corrupt event is skipped
                continue
            next_us[ch] = utime + period_us
            if ch == "AUV_STATE":
                truth.append(tuple(m.position_ned))
            elif m.valid & VALID_POSITION and m.valid & VALID_DEPTH:
                nav.append((m.position_ned[0], m.position_ned[1], m.depth))
        elif ch == "AUV_MISSION_PLAN":
            try:
                plan = CHANNEL_TYPES[ch].decode(data)
            except Exception:  # noqa: BLE001
                pass
        elif ch == "AUV_POI_DETECTION":
            try:
                d = CHANNEL_TYPES[ch].decode(data)
            except Exception:  # noqa: BLE001
                continue
            detections.append((d.poi_id, d.utime / 1e6, tuple(d.position_ned)))
        elif ch == "AUV_MISSION_STATUS":
            last_status = data
    ev.close()
    coverage = {}
    if last_status is not None:
        try:
            st = CHANNEL_TYPES["AUV_MISSION_STATUS"].decode(last_status)
            coverage = dict(zip(st.poi_id, st.poi_coverage))
        except Exception:  # noqa: BLE001
            pass
    outcome = {}
    try:
        outcome = {int(p["id"]): p.get("target_id") for p in
                   json.loads((run_dir / "mission_done.json").read_text()).get("pois", [])}
    except (OSError, ValueError, AttributeError, KeyError, TypeError):
        pass
    targets = {t[0]: t for t in vehicle.hidden_targets}
    found: set = set()
    dets = []
    for pid, time_s, ned in detections:
        tid = outcome.get(pid)
        if tid not in targets:
            match = nearest_target(vehicle.hidden_targets, ned[0], ned[1], exclude=found)
            tid = match[0] if match is not None else None
        error = math.hypot(ned[0] - targets[tid][1], ned[1] - targets[tid][2]) if tid in targets else None
        if tid is not None:
            found.add(tid)
        dets.append((pid, time_s, ned, tid, error))
    geometry = MissionGeometry(
        track_truth_ned=_track(truth, GEOJSON_TRACK_STEP_M), track_nav_ned=_track(nav, GEOJSON_TRACK_STEP_M),
        waypoints_ned=[list(w) for w in plan.waypoints_ned] if plan is not None else [],
        leg_poi=list(plan.leg_poi) if plan is not None else [],
        pois=[(pid, c, length, width, h) for pid, c, length, width, h in
              zip(plan.poi_id, plan.poi_center_ned, plan.poi_length, plan.poi_width, plan.poi_heading)]
        if plan is not None else [],
        poi_coverage=coverage, detections=dets,
        hidden_targets=[(t[0], t[1], t[2], t[0] in found) for t in vehicle.hidden_targets],
        survey_area=vehicle.survey_area)
    out = Path(out) if out is not None else run_dir / GEOJSON_NAME
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(mission_geojson(vehicle.origin, geometry, name=run_dir.name), indent=1))
    tmp.replace(out)
    return out


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m viz.replay",
                                     description="Build a Rerun recording (.rrd) from a run's LCM event log. "
                                                 "Exit 0 written, 1 the log holds none of the recorded channels "
                                                 "(e.g. a prefixed log without --channel-prefix; nothing is "
                                                 "written), 2 no such file or not an LCM event log.")
    parser.add_argument("source", type=Path, help=f"run folder (uses its {LOG_NAME}) or an event log")
    parser.add_argument("--out", type=Path, help=f"output .rrd (default: {RRD_NAME} beside the log)")
    parser.add_argument("--channel-prefix", default="", help="prefix of the channel names in the log")
    parser.add_argument("--record-period-s", type=float,
                        help="one row of the time series, pose and thrust per this much simulation time; 0 for every "
                             "message (default: 0.1 s, longer for a run of over 400 s: 4000 rows a series)")
    args = parser.parse_args(argv)
    if args.record_period_s is not None and not (math.isfinite(args.record_period_s) and args.record_period_s >= 0.0):
        parser.error(f"--record-period-s {args.record_period_s}: expected a time >= 0 s")
    try:
        r = build_recording(args.source, args.out, channel_prefix=args.channel_prefix,
                            record_period_s=args.record_period_s)
    except FileNotFoundError as e:
        print(f"viz.replay: {e}", file=sys.stderr)
        return 2
    except ReplayInputError as e:
        print(f"viz.replay: {e}", file=sys.stderr)
        return e.exit_code
    counts = ", ".join(f"{k} {v}" for k, v in sorted(r.messages.items()))
    print(f"viz.replay: wrote {r.out_rrd} ({counts}; {r.undecodable} undecodable)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
