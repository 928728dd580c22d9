"""mission_planner: thin main. Config (written by `auvsim run` as mission.json) -> core -> node."""
from __future__ import annotations

import sys
from pathlib import Path

from auvbus.cli import bus_config, participant_parser, read_config
from mission_planner.config import read
from mission_planner.core import MissionPlanner
from mission_planner.node import MissionPlannerNode


def main(argv: list[str] | None = None) -> int:
    parser = participant_parser(
        "python -m mission_planner",
        "Mission planner (thesis case study 1): dive, survey for hidden targets, visit and camera-map a rectangle "
        "around each point of interest, end action. Subscribes AUV_NAV and AUV_THRUSTER_STATE; publishes "
        "AUV_REFERENCE, AUV_MISSION_PLAN (when it changes), AUV_MISSION_STATUS (every tick) and AUV_POI_DETECTION "
        "once per SIM_CLOCK tick, and acks it on SIM_ACK. When the mission is done or failed it writes --done-file, "
        "then ends the run in that tick's ack (sim_ack_t.end_run).",
        "mission_planner",
        "JSON with the mission in SI units (radians, points on the seabed); `auvsim run` writes it as "
        "mission.json (keys and units: mission_planner/config.py)")
    parser.add_argument("--done-file", type=Path, default=None,
                        help="written (atomically) once the mission is done or failed: outcome, reason, per-POI "
                             "results; `auvsim run` passes <run folder>/mission_done.json and reads the outcome "
                             "from it")
    args = parser.parse_args(argv)
    planner = MissionPlanner(read_config(parser, args.config, read))
    return MissionPlannerNode(args.name, bus_config(args), planner, args.done_file).run()


if __name__ == "__main__":
    sys.exit(main())
