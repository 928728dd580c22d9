"""scripted_references: thin main. Config (written by `auvsim run` as references.json) -> node."""
from __future__ import annotations

import sys

from auvbus.cli import bus_config, participant_parser, read_config
from scripted_references.config import read
from scripted_references.node import ScriptedReferencesNode


def main(argv: list[str] | None = None) -> int:
    parser = participant_parser(
        "python -m scripted_references",
        "Scripted references: publishes the scenario's reference schedule on AUV_REFERENCE (the entry holding at "
        "a tick, when it changes and once per simulated second) and acks SIM_CLOCK ticks on SIM_ACK, naming in "
        "each ack the next tick it has something to publish on.",
        "scripted_references",
        "JSON with 'steps', the reference schedule; `auvsim run` writes it as references.json (keys and units: "
        "scripted_references/config.py)")
    args = parser.parse_args(argv)
    steps = read_config(parser, args.config, read)
    return ScriptedReferencesNode(args.name, bus_config(args), steps).run()


if __name__ == "__main__":
    sys.exit(main())
