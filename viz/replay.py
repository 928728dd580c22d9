"""A run's event log -> `.rrd`, with the live recorder's entity layout (same `Recorder`).

    python -m viz.replay RUN_DIR_OR_LOG [--out PATH] [--channel-prefix P]

Works for any lcm-logger log of our channels, e.g. one recorded off a real vehicle link that
has only AUV_NAV and AUV_THRUSTER_STATE: without AUV_STATE the pose comes from AUV_NAV.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import viz  # noqa: F401  (turns Rerun analytics off before rerun is imported)
from auvsim.logs import CHANNEL_TYPES, iter_events
from viz.recording import RECORDED_CHANNELS, Recorder, VehicleInfo, make_blueprint, open_stream

LOG_NAME = "bus.lcmlog"
RRD_NAME = "recording.rrd"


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


def channels_in(log: Path, channel_prefix: str = "") -> set[str]:
    """The recorded channels that occur in a log (a pass without decoding)."""
    return {ch for ch, _ in iter_events(log, channel_prefix) if ch in RECORDED_CHANNELS}


def build_recording(run_dir_or_log: Path, out_rrd: Optional[Path] = None, vehicle: Optional[VehicleInfo] = None, *,
                    channel_prefix: str = "", recording_id: Optional[str] = None,
                    flush_period_s: float = 10.0) -> ReplayResult:
    """Reads the event log in order and writes the recording. `vehicle` defaults to the run
    folder's scenario.resolved.yaml (or plant_config.json) when there is one; `out_rrd` to
    recording.rrd beside the log. The blueprint shows panels only for channels in the log."""
    log, run_dir = resolve_log(run_dir_or_log)
    if not log.exists():
        raise FileNotFoundError(f"no event log at {log}")
    if vehicle is None:
        vehicle = VehicleInfo.from_run_dir(run_dir) if run_dir is not None else VehicleInfo()
    out = Path(out_rrd) if out_rrd is not None else log.parent / RRD_NAME
    present = channels_in(log, channel_prefix)
    rec = open_stream(out, recording_id=recording_id, blueprint=make_blueprint(present))
    recorder = Recorder(rec, vehicle, flush_period_s=flush_period_s)
    bad = 0
    try:
        for ch, data in iter_events(log, channel_prefix):
            if ch not in present:
                continue
            try:
                msg = CHANNEL_TYPES[ch].decode(data)
            except Exception:  # noqa: BLE001 - a corrupt event is skipped, as auvsim.logs does
                bad += 1
                continue
            recorder.on_message(ch, msg)
    finally:
        recorder.close()
    return ReplayResult(out, dict(recorder.messages), bad)


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m viz.replay",
                                     description="Build a Rerun recording (.rrd) from a run's LCM event log.")
    parser.add_argument("source", type=Path, help=f"run folder (uses its {LOG_NAME}) or an event log")
    parser.add_argument("--out", type=Path, help=f"output .rrd (default: {RRD_NAME} beside the log)")
    parser.add_argument("--channel-prefix", default="", help="prefix of the channel names in the log")
    args = parser.parse_args(argv)
    try:
        r = build_recording(args.source, args.out, channel_prefix=args.channel_prefix)
    except FileNotFoundError as e:
        print(f"viz.replay: {e}", file=sys.stderr)
        return 2
    counts = ", ".join(f"{k} {v}" for k, v in sorted(r.messages.items()))
    print(f"viz.replay: wrote {r.out_rrd} ({counts}; {r.undecodable} undecodable)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
