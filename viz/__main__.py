"""python -m viz: record a run live (lockstep participant "recorder") into RUN_DIR/recording.rrd.

The node is on the bus first (it heartbeats and acks at once); Rerun is imported and the recording
opened in a thread of its own meanwhile (viz.node.RecorderStart): importing Rerun takes longer than
the rest of the start.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import viz  # noqa: F401  (turns Rerun analytics off before rerun is imported)
from auvbus.cli import add_bus_arguments, bus_config
from auvbus.configfile import ConfigError
from viz import config as recorder_config
from viz.node import LOOPBACK, RecorderNode, RecorderStart


def vehicle_info(cfg: recorder_config.RecorderConfig):
    """The recorder's config -> the VehicleInfo the Recorder draws with (imports Rerun): what the
    replay takes from the run folder's scenario.resolved.yaml (VehicleInfo.from_resolved), so the
    live recording draws what the replay draws."""
    from viz.geo import GeoOrigin
    from viz.recording import Thruster, VehicleInfo
    return VehicleInfo(name=cfg.vehicle_name, length_m=cfg.hull_length_m, diameter_m=cfg.hull_diameter_m,
                       thrusters=tuple(Thruster(t.name, t.position_body_m, t.direction_body, t.max_thrust_n)
                                       for t in cfg.thrusters),
                       seabed_depth_m=cfg.seabed_depth_m, initial_position_ned_m=cfg.initial_position_ned_m,
                       known=True, camera_fov_deg=cfg.camera_fov_deg, camera_max_altitude_m=cfg.camera_max_altitude_m,
                       hidden_targets=cfg.hidden_targets, survey_area=cfg.survey_area, swath_width_m=cfg.swath_width_m,
                       origin=GeoOrigin(*cfg.origin) if cfg.origin is not None else None, current=cfg.current)


def open_recorder(args, cfg: recorder_config.RecorderConfig, out: Path):
    """The recording stream and its Recorder (with any viewer sink the options ask for)."""
    import rerun as rr

    from viz.node import spawn_viewer
    from viz.recording import Recorder, make_blueprint, open_stream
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
    vehicle = vehicle_info(cfg)
    rec = open_stream(out, sinks=sinks, blueprint=make_blueprint(vehicle=vehicle))  # the top-down view, the Map tab
    return Recorder(rec, vehicle, flush_period_s=None)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m viz",
        description="Live recorder: subscribes AUV_STATE, AUV_NAV, AUV_THRUSTER_STATE, AUV_THRUSTER_CMD, "
                    "AUV_REFERENCE, AUV_AUTOPILOT_STATUS, AUV_MISSION_PLAN, AUV_MISSION_STATUS and "
                    "AUV_POI_DETECTION, acks every SIM_CLOCK tick on SIM_ACK, writes a Rerun recording and "
                    "closes it after the final tick or on SIGTERM. Vehicle size, thrusters, seabed and camera "
                    "come from its config file (recorder.json, written by auvsim run: viz/config.py lists its keys). "
                    "For a finished run's log use `python -m viz.replay`.")
    parser.add_argument("--run-dir", type=Path, required=True, help="run folder (recording.rrd is written there)")
    parser.add_argument("--config", type=Path,
                        help=f"the recorder's config file (default: RUN_DIR/{recorder_config.CONFIG_NAME})")
    parser.add_argument("--out", type=Path, help=f"output .rrd (default: RUN_DIR/{recorder_config.RRD_NAME})")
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
    try:
        cfg = recorder_config.read(str(args.config or args.run_dir / recorder_config.CONFIG_NAME))
    except ConfigError as e:
        print(f"recorder: {e}", file=sys.stderr)
        return 2
    out = args.out or args.run_dir / recorder_config.RRD_NAME
    node = RecorderNode(RecorderStart(lambda: open_recorder(args, cfg, out)), bus_config(args), args.name,
                        flush_period_s=args.flush_period_s)
    rc = node.run()
    print(f"recorder: wrote {out}", file=sys.stderr)
    return rc


if __name__ == "__main__":
    status = main()
    # The recording is closed (flushed, its file whole) by now: end without the interpreter's
    # tear-down, in which Rerun's exit handlers took 1.35 s on a loaded 2-core box (load 8.5).
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)
