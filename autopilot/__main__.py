"""autopilot: thin main. Config (written by `auvsim run` as autopilot.json) -> core -> node."""
from __future__ import annotations

import sys

import autopilot.core
from auvbus.cli import bus_config, participant_parser, read_config
from auvsim.schema import Autopilot as AutopilotSection
from autopilot.config import autopilot_config
from autopilot.core.autopilot import Autopilot
from autopilot.node import AutopilotNode


def main(argv: list[str] | None = None) -> int:
    parser = participant_parser(
        "python -m autopilot",
        "Per-DOF PID autopilot with reference models and thrust allocation. Subscribes AUV_NAV and "
        "AUV_REFERENCE; publishes AUV_THRUSTER_CMD and AUV_AUTOPILOT_STATUS once per SIM_CLOCK tick "
        "and acks it on SIM_ACK.",
        "autopilot",
        "JSON with 'thrusters' (resolved vehicle thrusters) and 'autopilot' (the scenario's autopilot section); "
        "`auvsim run` writes it as autopilot.json")
    args = parser.parse_args(argv)
    cfg = read_config(args.config)
    core = Autopilot(autopilot_config(AutopilotSection.model_validate(cfg["autopilot"])), cfg["thrusters"])
    which = "compiled (mypyc)" if autopilot.core.STATE == "compiled" else "from the Python sources"
    print(f"{args.name}: control core {which}", file=sys.stderr)
    return AutopilotNode(args.name, bus_config(args), core).run()


if __name__ == "__main__":
    sys.exit(main())
