"""A run's event log -> `.rrd`, with the live recorder's entity layout (same `Recorder`).

    python -m viz.replay RUN_DIR_OR_LOG [--out PATH] [--channel-prefix P]

Works for any lcm-logger log of our channels, e.g. one recorded off a real vehicle link that
has only AUV_NAV and AUV_THRUSTER_STATE: without AUV_STATE the pose comes from AUV_NAV.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import viz  # noqa: F401  (turns Rerun analytics off before rerun is imported)
import lcm

from auvbus.eventlog import CHANNEL_TYPES, iter_events
from viz.config import RRD_NAME
from viz.recording import RECORDED_CHANNELS, Recorder, VehicleInfo, make_blueprint, open_stream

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


def all_channels(log: Path) -> Counter:
    """Events per channel name (prefix included) of an LCM event log; ReplayInputError (2) for a
    file that is not one (LCM's reader skips what is not an event, so a text file reads as
    empty: the first bytes tell)."""
    try:
        with open(log, "rb") as f:
            head = f.read(4)
    except OSError as e:
        raise ReplayInputError(f"{log}: cannot read it: {e.strerror}", 2) from None
    if head and head != LCM_LOG_MAGIC:
        raise ReplayInputError(f"{log}: not an LCM event log (it does not start with an LCM event)", 2)
    names: Counter = Counter()
    ev = lcm.EventLog(str(log), "r")
    try:
        for event in ev:
            names[event.channel] += 1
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


def check_log(log: Path, channel_prefix: str = "") -> set[str]:
    """The recorded channels (prefix removed) in `log`; ReplayInputError unless it is an LCM
    event log holding one under `channel_prefix` (the message names the prefix its channels
    carry, if another)."""
    names = all_channels(log)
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


def build_recording(run_dir_or_log: Path, out_rrd: Optional[Path] = None, vehicle: Optional[VehicleInfo] = None, *,
                    channel_prefix: str = "", recording_id: Optional[str] = None,
                    flush_period_s: float = 10.0) -> ReplayResult:
    """Reads the event log in order and writes the recording. `vehicle` defaults to the run
    folder's scenario.resolved.yaml (or plant_config.json) when there is one; `out_rrd` to
    recording.rrd beside the log. The blueprint shows panels only for channels in the log."""
    log, run_dir = resolve_log(run_dir_or_log)
    if not log.exists():
        raise FileNotFoundError(f"no event log at {log}")
    present = check_log(log, channel_prefix)  # before any output is opened: no empty recording
    if vehicle is None:
        vehicle = VehicleInfo.from_run_dir(run_dir) if run_dir is not None else VehicleInfo()
    out = Path(out_rrd) if out_rrd is not None else log.parent / RRD_NAME
    rec = open_stream(out, recording_id=recording_id, blueprint=make_blueprint(present))
    recorder = Recorder(rec, vehicle, flush_period_s=flush_period_s)
    bad = 0
    try:
        for ch, data in iter_events(log, channel_prefix):
            if ch not in present:
                continue
            try:
                msg = CHANNEL_TYPES[ch].decode(data)
            except Exception:  # noqa: BLE001 - a corrupt event is skipped, as auvbus.eventlog does
                bad += 1
                continue
            recorder.on_message(ch, msg)
    finally:
        recorder.close()
    return ReplayResult(out, dict(recorder.messages), bad)


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m viz.replay",
                                     description="Build a Rerun recording (.rrd) from a run's LCM event log. "
                                                 "Exit 0 written, 1 the log holds none of the recorded channels "
                                                 "(e.g. a prefixed log without --channel-prefix; nothing is "
                                                 "written), 2 no such file or not an LCM event log.")
    parser.add_argument("source", type=Path, help=f"run folder (uses its {LOG_NAME}) or an event log")
    parser.add_argument("--out", type=Path, help=f"output .rrd (default: {RRD_NAME} beside the log)")
    parser.add_argument("--channel-prefix", default="", help="prefix of the channel names in the log")
    args = parser.parse_args(argv)
    try:
        r = build_recording(args.source, args.out, channel_prefix=args.channel_prefix)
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
