"""The scenario's `clock` (lockstep or real time, periods, integrator) and `processes` (who plays
each role: plant, commander, references) sections."""
from __future__ import annotations

from typing import Literal

from pydantic import Field, PositiveFloat, field_validator, model_validator

from auvsim.schema.base import FieldError, Strict


# MuJoCo's default contact time constant (solref) is 0.02 s, and MuJoCo needs it at least twice
# the timestep (a shorter one is raised to 2 timesteps: a softer seabed). The plant's MJCF keeps it.
MAX_PHYSICS_TIMESTEP_S = 0.01


class Clock(Strict):
    mode: Literal["lockstep", "realtime"] = Field(
        "lockstep", description="lockstep: every participant answers each tick before the next (as fast as they "
                                "answer, bit-identical runs); realtime: the plant ticks on the wall clock, paced "
                                "by realtime_factor")
    control_period_s: PositiveFloat = Field(
        0.01, description="time between control ticks, the period of SIM_CLOCK, AUV_NAV and the commanders [s]: a "
                          "whole multiple of physics_timestep_s")
    physics_timestep_s: PositiveFloat = Field(
        0.005, description="MuJoCo's integration step [s], at most 0.01 (half the contact time constant); the "
                           "shipped scenarios use 0.005")
    integrator: Literal["RK4", "Euler"] = Field(
        "RK4", description="MuJoCo's integrator. RK4 is fourth order in the velocities, but MuJoCo 2.2 updates the "
                           "attitude quaternion to second order: in 3-D rotation the error falls 4-fold per halved "
                           "step (measured: about 7e-7 over 20 s at 5 ms). Euler is first order")
    realtime_factor: PositiveFloat = Field(1.0, description="real-time mode: simulated seconds per wall second")
    ack_timeout_s: PositiveFloat = Field(10.0, description="wall time a lockstep participant may take per tick")
    keep_cpu_awake: bool = Field(
        True, description="real-time mode: pin the plant's tick loop to one CPU and keep that CPU from halting "
                          "between ticks with a spinning SCHED_IDLE thread (the CPU shows 100 % busy). On a "
                          "virtual machine a halted CPU may be run again tens of ms late, a missed tick (measured "
                          "here, 10 min at 100 Hz: the longest period 173 ms without it, 33 to 92 ms in three runs "
                          "with it, the hypervisor pausing the whole machine)")
    lockstep_cpus: Literal["one", "any"] = Field(
        "one", description="lockstep: run the plant, logger and participants on one CPU ('one') or wherever the "
                           "scheduler puts them ('any'). A lockstep tick is a ping-pong between the plant and the "
                           "participants, so little of it runs in parallel, while a wake-up on another CPU is costly "
                           "on a virtual machine (2 vCPUs, 100 Hz closed loop: 47x real time on one CPU, 31x spread)")

    @model_validator(mode="after")
    def _multiple(self) -> "Clock":
        if self.physics_timestep_s > MAX_PHYSICS_TIMESTEP_S * (1 + 1e-9):
            raise FieldError("physics_timestep_s",
                             f"{self.physics_timestep_s:g} s is too long a physics step: expected at most "
                             f"{MAX_PHYSICS_TIMESTEP_S:g} s, half the time constant of MuJoCo's soft contact "
                             f"(solref 0.02 s, which the plant keeps for the hull on the seabed; MuJoCo needs it "
                             f"at least twice the step, else it softens the contact); the shipped scenarios use "
                             f"0.005 s, MuJoCo's own default is 0.002 s")
        n = self.control_period_s / self.physics_timestep_s
        if n < 1 - 1e-9 or abs(n - round(n)) > 1e-6:
            raise FieldError("control_period_s", f"must be a whole multiple of physics_timestep_s "
                                                 f"({self.physics_timestep_s:g} s)")
        # Given means different from the default, as for realtime_factor below: a resolved
        # scenario written back out lists every default.
        if self.mode == "lockstep" and not self.keep_cpu_awake:
            raise FieldError("keep_cpu_awake", "is unused: clock.mode is 'lockstep', and only 'realtime' sleeps "
                                               "between ticks (set clock.mode: realtime, or remove keep_cpu_awake)")
        default = type(self).model_fields["realtime_factor"].default
        if self.mode == "lockstep" and self.realtime_factor != default:
            raise FieldError("realtime_factor", f"{self.realtime_factor:g} is unused: clock.mode is 'lockstep', "
                                                f"which runs as fast as the participants answer, and only "
                                                f"'realtime' paces the run by realtime_factor (set clock.mode: "
                                                f"realtime, or remove realtime_factor)")
        return self


class Processes(Strict):
    plant: Literal["internal", "external"] = Field(
        "internal", description="internal: the launcher runs the MuJoCo plant; external: a plant of your own (or a "
                                "real vehicle) publishes SIM_CLOCK / AUV_NAV")
    commander: Literal["open_loop", "autopilot", "none", "external"] = Field(
        "open_loop", description="what sends AUV_THRUSTER_CMD")
    references: Literal["scripted_references", "none", "external", "mission_planner"] = Field(
        "none", description="what sends AUV_REFERENCE: scripted_references plays the scenario's 'references' "
                            "schedule; mission_planner flies the 'mission' section; none; or external, a process "
                            "of your own")
    external_timeout_s: PositiveFloat = Field(
        30.0, description="wall time to wait for an external role's first heartbeat, and the longest silence "
                          "allowed after it (an external plant)")
    tick_on: Literal["sim_clock", "nav"] = Field(
        "sim_clock", description="what makes a tick for the processes the launcher runs: the plant's SIM_CLOCK, "
                                 "or (real time only) each new AUV_NAV, for a real vehicle or a plant of your own "
                                 "that publishes no simulation clock")

    @field_validator("references", mode="before")
    @classmethod
    def _renamed(cls, value, info):
        """A value of an earlier release, which named a process differently from its folder: refused
        with the name it has now."""
        new_name = RENAMED_PROCESSES.get(info.field_name, {}).get(value) if isinstance(value, str) else None
        if new_name is not None:
            raise FieldError("", f"'{value}' is now '{new_name}' (a process is named for its folder: "
                                 f"python -m {new_name}); write processes.{info.field_name}: {new_name}")
        return value

    def external_roles(self) -> list[str]:
        """Names an external process must use in its AUV_HEARTBEAT (and SIM_ACK, in lockstep)."""
        return ([EXTERNAL_ROLE_NAMES["plant"]] if self.plant == "external" else []) + \
            ([EXTERNAL_ROLE_NAMES["commander"]] if self.commander == "external" else []) + \
            ([EXTERNAL_ROLE_NAMES["references"]] if self.references == "external" else [])


# The participant / heartbeat name of a role played by a process of your own: the role's name (a
# process the launcher starts acks under its folder's name, docs/layout.md).
EXTERNAL_ROLE_NAMES = {"plant": "plant", "commander": "commander", "references": "references"}

# processes.<role> values of earlier releases -> the process's name now.
RENAMED_PROCESSES = {"references": {"scripted": "scripted_references", "planner": "mission_planner"}}
