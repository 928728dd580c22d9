"""A long, seeded sequence of control periods through the autopilot core, for the test that the
compiled core computes what the sources compute (test_autopilot_compiled.py runs this file in
two interpreters, one with AUVSIM_CORE_SOURCES=1, and compares what they print).

It drives both shipped thruster layouts (the Gavia test rig, the case-study vehicle) with every
reference mode and heading policy, every reference-model kind (second order with and without
limits, first order, step), thruster weights, a nav delay and a command period, navigation with
valid bits cleared at random, and demands far beyond the thrusters (saturation, redistribution,
scaling), with both output laws (force allocated, normalized command mixed). It prints the
core's state and a SHA-256 of the repr of every output.

    python tests/unit/core_sequence.py
"""
from __future__ import annotations

import hashlib
import math
import random
import sys
from pathlib import Path

import yaml

import autopilot.core
from autopilot.core.autopilot import Autopilot, AutopilotConfig, DofControl, NavDelay
from auvbus.contract import Mode
from auvbus.values import Nav, Reference
from autopilot.core.pid import PidGains
from autopilot.core.reference_models import ReferenceModelSpec

REPO = Path(__file__).resolve().parents[2]
PERIODS = 3000  # per configuration
CONTROL_PERIOD_S = 0.05


def thrusters(vehicle_file: str) -> list[dict]:
    vehicle = yaml.safe_load((REPO / "vehicles" / vehicle_file).read_text())
    return [{"name": name, **vehicle["thruster_models"][spec["model"]], **spec}
            for name, spec in vehicle["thrusters"].items()]


def unit(gains: PidGains) -> PidGains:
    """The same loop with its output a normalized command: gains over 100, limits +-1."""
    return PidGains(kp=gains.kp / 100.0, ki=gains.ki / 100.0, kd=gains.kd / 100.0,
                    derivative_filter_time_constant_s=gains.derivative_filter_time_constant_s,
                    output_min=-1.0, output_max=1.0)


def configs() -> list[tuple[str, AutopilotConfig]]:
    position = PidGains(kp=40.0, ki=4.0, kd=120.0, derivative_filter_time_constant_s=0.2,
                        output_min=-150.0, output_max=150.0)
    heading = PidGains(kp=30.0, ki=3.0, kd=60.0, derivative_filter_time_constant_s=0.2)
    speed = PidGains(kp=60.0, ki=10.0)
    limited = ReferenceModelSpec("second_order", omega_n_rad_s=0.6, zeta=0.9, max_rate=0.4, max_acceleration=0.2)
    plain = ReferenceModelSpec("second_order", omega_n_rad_s=0.5, zeta=1.0)
    first = ReferenceModelSpec("first_order", time_constant_s=10.0)
    step = ReferenceModelSpec("step")
    return [
        ("gavia_tested.yaml", AutopilotConfig(
            surge=DofControl(position, limited), sway=DofControl(position, plain), heave=DofControl(position, first),
            yaw=DofControl(heading, limited), surge_speed=DofControl(speed, first), track_line_feedforward=True)),
        ("case_study.yaml", AutopilotConfig(
            surge=DofControl(position, step), sway=DofControl(position, limited), heave=DofControl(position, plain),
            yaw=DofControl(heading, first), surge_speed=DofControl(speed, step),
            nav_delay=NavDelay(horizontal_s=0.3, vertical_s=0.1, heading_s=0.2), command_period_s=0.1)),
        # the command-valued output (normalized commands mixed to the thrusters, limited to 1)
        ("case_study.yaml", AutopilotConfig(
            surge=DofControl(unit(position), step), sway=DofControl(unit(position), limited),
            heave=DofControl(unit(position), plain), yaw=DofControl(unit(heading), first),
            surge_speed=DofControl(unit(speed), step), output="command")),
    ]


def reference(rng: random.Random) -> Reference:
    point = (rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(0, 10))
    return Reference(
        mode=rng.choice(list(Mode)), pose_ned_m=point, heading_rad=rng.uniform(-math.pi, math.pi),
        line_start_ned_m=(rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(0, 10)),
        line_end_ned_m=point, speed_m_s=rng.uniform(0.0, 1.5), heading_policy=rng.choice([0, 1]),
        enable_surge=rng.random() < 0.8, enable_sway=rng.random() < 0.8, enable_heave=rng.random() < 0.8,
        enable_yaw=rng.random() < 0.8)


def navigation(rng: random.Random, time_s: float) -> Nav:
    def vector(size: float) -> tuple[float, float, float]:
        return (rng.uniform(-size, size), rng.uniform(-size, size), rng.uniform(-size, size))

    valid = 63 if rng.random() < 0.7 else rng.randrange(64)
    return Nav(time_s, vector(25.0), rng.uniform(0.0, 12.0), (rng.gauss(0, 0.1), rng.gauss(0, 0.1),
               rng.uniform(-math.pi, math.pi)), vector(1.5), vector(0.3), valid)


def main() -> int:
    digest = hashlib.sha256()
    rng = random.Random(20121214)
    for vehicle_file, config in configs():
        core = Autopilot(config, thrusters(vehicle_file))
        ref = reference(rng)
        for k in range(PERIODS):
            time_s = k * CONTROL_PERIOD_S
            if rng.random() < 0.02:
                ref = reference(rng)
            nav = navigation(rng, time_s) if rng.random() < 0.9 else None
            out = core.step(time_s, nav, ref if rng.random() < 0.5 else None)
            record = (out.time_s, sorted(out.commands.items()), int(out.fault), out.fault_text, out.updated,
                      [(d.name, d.enabled, d.reference, d.reference_rate, d.measured, d.error, d.demand, d.saturated)
                       for d in out.dofs],
                      None if out.allocation is None else (out.allocation.thrust_n, out.allocation.achieved_wrench,
                                                           out.allocation.scale, out.allocation.saturated))
            digest.update(repr(record).encode())
    print(autopilot.core.STATE, digest.hexdigest())
    return 0


if __name__ == "__main__":
    sys.exit(main())
