"""A commander with no control in it, for `bench.py`: the bus cost of any Python autopilot.

It plays the external `commander` role (docs/external.md, *Playing a role*) as participant `autopilot`: it
decodes every AUV_NAV and, each tick, publishes a fixed AUV_THRUSTER_CMD (all thrusters at 0)
and a fixed AUV_AUTOPILOT_STATUS of the same sizes as the autopilot's, then acks. What a tick
costs with it, against the autopilot's tick, is what the control itself costs.

    python bench/null_commander.py --lcm-url URL --thrusters stern,sway_fore,... [--ack-only] [--run-id N]
"""
from __future__ import annotations

import argparse
import sys

from auv import autopilot_status_t, nav_t, sim_clock_t, thruster_command_t
from auvbus.channels import AUV_AUTOPILOT_STATUS, AUV_NAV, AUV_THRUSTER_CMD, BusConfig
from auvbus.cli import add_run_id_argument
from auvbus.participant import LockstepParticipant

DOF_NAMES = ("surge", "sway", "heave", "yaw")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lcm-url", required=True)
    parser.add_argument("--thrusters", required=True, help="comma-separated thruster names")
    parser.add_argument("--ack-only", action="store_true", help="publish nothing but the acks (the lockstep floor)")
    add_run_id_argument(parser)
    args = parser.parse_args()
    names = args.thrusters.split(",")

    def on_tick(clock: sim_clock_t) -> None:
        if args.ack_only:
            return
        cmd = thruster_command_t()
        cmd.utime, cmd.seq, cmd.run_id = clock.utime, clock.seq, participant.run_id
        cmd.names, cmd.command, cmd.num_thrusters = list(names), [0.0] * len(names), len(names)
        participant.publish(AUV_THRUSTER_CMD, cmd)
        status = autopilot_status_t()
        status.utime, status.num_dofs, status.dof_names = clock.utime, len(DOF_NAMES), list(DOF_NAMES)
        status.enabled, status.saturated = [True] * len(DOF_NAMES), [False] * len(DOF_NAMES)
        status.reference = status.reference_rate = status.measured = [0.0] * len(DOF_NAMES)
        status.error = status.demand = [0.0] * len(DOF_NAMES)
        status.fault, status.fault_text = 0, ""
        participant.publish(AUV_AUTOPILOT_STATUS, status)

    participant = LockstepParticipant("commander", BusConfig(args.lcm_url, run_id=args.run_id or 0), on_tick)
    participant.subscribe(AUV_NAV, nav_t, lambda _nav: None)
    return participant.run()


if __name__ == "__main__":
    sys.exit(main())
