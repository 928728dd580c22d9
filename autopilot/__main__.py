"""autopilot: thin main. Config (written by `auvsim run` as autopilot.json) -> core -> node."""
from __future__ import annotations

import argparse
import json
import sys

from auvsim.bus import add_bus_arguments, bus_config
from auvsim.schema import Autopilot as AutopilotSection
from autopilot.config import autopilot_config
from autopilot.core.autopilot import Autopilot
from autopilot.node import AutopilotNode


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m autopilot",
        description="Per-DOF PID autopilot with reference models and thrust allocation. Subscribes AUV_NAV and "
                    "AUV_REFERENCE; publishes AUV_THRUSTER_CMD and AUV_AUTOPILOT_STATUS once per SIM_CLOCK tick "
                    "and acks it on SIM_ACK.")
    parser.add_argument("--config", required=True,
                        help="JSON with 'thrusters' (resolved vehicle thrusters) and 'autopilot' (the scenario's "
                             "autopilot section); `auvsim run` writes it as autopilot.json")
    parser.add_argument("--name", default="autopilot", help="participant name on SIM_ACK")
    add_bus_arguments(parser)
    args = parser.parse_args(argv)
    with open(args.config) as f:
        cfg = json.load(f)
    core = Autopilot(autopilot_config(AutopilotSection.model_validate(cfg["autopilot"])), cfg["thrusters"])
    return AutopilotNode(args.name, bus_config(args), core).run()


if __name__ == "__main__":
    sys.exit(main())
