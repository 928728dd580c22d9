"""python -m viz: record a run live (lockstep participant "recorder") into RUN_DIR/recording.rrd."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import viz  # noqa: F401  (turns Rerun analytics off before rerun is imported)
import rerun as rr

from auvbus.cli import add_bus_arguments, bus_config
from viz.node import LOOPBACK, RecorderNode, spawn_viewer
from viz.recording import Recorder, VehicleInfo, make_blueprint, open_stream
from viz.replay import RRD_NAME


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m viz",
        description="Live recorder: subscribes AUV_STATE, AUV_NAV, AUV_THRUSTER_STATE, AUV_THRUSTER_CMD, "
                    "AUV_REFERENCE, AUV_AUTOPILOT_STATUS, AUV_MISSION_PLAN, AUV_MISSION_STATUS and "
                    "AUV_POI_DETECTION, acks every SIM_CLOCK tick on SIM_ACK, writes a Rerun recording and "
                    "closes it after the final tick or on SIGTERM. Vehicle size and thrusters come from "
                    "RUN_DIR/scenario.resolved.yaml. For a finished run's log use `python -m viz.replay`.")
    parser.add_argument("--run-dir", type=Path, required=True, help="run folder (recording.rrd is written there)")
    parser.add_argument("--out", type=Path, help=f"output .rrd (default: RUN_DIR/{RRD_NAME})")
    view = parser.add_mutually_exclusive_group()
    view.add_argument("--spawn", action="store_true",
                      help=f"also start a native viewer on {LOOPBACK} (see --viewer-port) and stream to it")
    view.add_argument("--connect", metavar="URL",
                      help="also stream to a running viewer or server, e.g. rerun+http://127.0.0.1:9876/proxy")
    view.add_argument("--serve", metavar="PORT", type=int,
                      help=f"also host a gRPC server on {LOOPBACK}:PORT for viewers (lives as long as the recorder)")
    parser.add_argument("--viewer-port", type=int, default=9876, help="port of the spawned viewer (default %(default)s)")
    parser.add_argument("--name", default="recorder", help="participant name on SIM_ACK (default %(default)s)")
    parser.add_argument("--flush-period-s", type=float, default=1.0,
                        help="simulation time between sends of the buffered rows (default %(default)s)")
    add_bus_arguments(parser)
    args = parser.parse_args(argv)

    if not args.run_dir.is_dir():
        parser.error(f"--run-dir {args.run_dir}: not a folder")
    sinks = []
    if args.spawn:
        logs = args.run_dir / "logs"
        try:
            sinks.append(rr.GrpcSink(spawn_viewer(args.viewer_port, logs / "viewer.log" if logs.is_dir() else None)))
        except RuntimeError as e:
            print(f"recorder: no live viewer: {e}; recording to the file only", file=sys.stderr)
    elif args.connect:
        sinks.append(rr.GrpcSink(args.connect))
    elif args.serve is not None:
        server = rr.GrpcServerSink(bind_ip=LOOPBACK, port=args.serve)
        print(f"recorder: serving the recording at {server.uri}", file=sys.stderr)
        sinks.append(server)
    out = args.out or args.run_dir / RRD_NAME
    rec = open_stream(out, sinks=sinks, blueprint=make_blueprint())
    recorder = Recorder(rec, VehicleInfo.from_run_dir(args.run_dir), flush_period_s=None)
    node = RecorderNode(recorder, bus_config(args), args.name,
                        flush_period_s=args.flush_period_s)
    rc = node.run()
    print(f"recorder: wrote {out}", file=sys.stderr)
    return rc


if __name__ == "__main__":
    sys.exit(main())
