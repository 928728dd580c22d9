"""open_loop: thin main. Reads its config (written by `auvsim run`), then replays the schedule."""
from __future__ import annotations

import sys

from auv import thruster_command_t, sim_clock_t
from auvbus.channels import AUV_THRUSTER_CMD
from auvbus.cli import bus_config, participant_parser, read_config
from auvbus.participant import LockstepParticipant
from open_loop.config import read


def main(argv: list[str] | None = None) -> int:
    parser = participant_parser(
        "python -m open_loop",
        "Open-loop commander: publishes AUV_THRUSTER_CMD from a schedule, one per SIM_CLOCK tick, and acks each "
        "tick on SIM_ACK.",
        "open_loop",
        "JSON with 'thrusters' (names), 'schedule' ([{t_s, commands}]) and optional 'stop_commands_after_s'; "
        "`auvsim run` writes it as open_loop.json (keys and units: open_loop/config.py)")
    args = parser.parse_args(argv)
    schedule = read_config(parser, args.config, read)
    bus = bus_config(args)

    def on_tick(clock: sim_clock_t) -> None:
        commands = schedule.commands_at(clock.utime * 1e-6)
        if commands is None:
            return
        msg = thruster_command_t()
        msg.utime = clock.utime
        msg.seq = clock.seq
        msg.run_id = node.run_id
        msg.num_thrusters = len(schedule.names)
        msg.names = schedule.names
        msg.command = commands
        node.publish(AUV_THRUSTER_CMD, msg)

    node = LockstepParticipant(args.name, bus, on_tick)
    return node.run()


if __name__ == "__main__":
    sys.exit(main())
