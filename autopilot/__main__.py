"""autopilot: thin main. Config (written by `auvsim run` as autopilot.json) -> core -> node."""
from __future__ import annotations

import sys

import autopilot.core
from auvbus.cli import bus_config, participant_parser, read_config
from autopilot.config import read
from autopilot.core.autopilot import Autopilot
from autopilot.node import AutopilotNode


def main(argv: list[str] | None = None) -> int:
    parser = participant_parser(
        "python -m autopilot",
        "Per-DOF PID autopilot with reference models and thrust allocation. Subscribes AUV_NAV and "
        "AUV_REFERENCE; publishes AUV_THRUSTER_CMD and AUV_AUTOPILOT_STATUS once per SIM_CLOCK tick "
        "and acks it on SIM_ACK.",
        "autopilot",
        "JSON with the resolved thrusters, the gains per DOF and the loop's settings; `auvsim run` writes it "
        "as autopilot.json (keys and units: autopilot/config.py)")
    args = parser.parse_args(argv)
    config = read_config(parser, args.config, read)
    core = Autopilot(config.core, config.thrusters)
    which = "compiled (mypyc)" if autopilot.core.STATE == "compiled" else "from the Python sources"
    print(f"{args.name}: control core {which}", file=sys.stderr)
    return AutopilotNode(args.name, bus_config(args), core).run()


if __name__ == "__main__":
    sys.exit(main())
