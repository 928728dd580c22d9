"""The two commanders' sections: `autopilot` (per-DOF PID gains, reference models, allocation,
delays) and `open_loop` (a schedule of normalized thruster commands, and seeded pseudo-random
excitations over it)."""
from __future__ import annotations

from typing import Annotated, Literal, Optional

from pydantic import Field, NonNegativeFloat, PositiveFloat, model_validator

from auvsim.schema.base import FieldError, Strict


class ReferenceModelConfig(Strict):
    kind: Literal["second_order", "first_order", "step"] = Field(
        "step", description="second_order: eq. 3.1; first_order: 1/(T s + 1) (eqs. 6.1-6.3); step")
    omega_n_rad_s: PositiveFloat = Field(
        0.5, description="second order: natural frequency omega_n of the reference model [rad/s]")
    zeta: PositiveFloat = Field(
        1.0, description="second order: relative damping zeta of the reference model [-] (1: critically damped)")
    max_rate: Optional[PositiveFloat] = Field(None, description="second order: rate limit [m/s or rad/s]")
    max_acceleration: Optional[PositiveFloat] = Field(None, description="second order: [m/s^2 or rad/s^2]")
    time_constant_s: PositiveFloat = Field(10.0, description="first order: time constant T of 1/(T s + 1) [s]")


class DofGains(Strict):
    """PID of one DOF. Units: position DOFs kp [N/m], ki [N/(m s)], kd [N s/m]; yaw kp [N m/rad],
    ki [N m/(rad s)], kd [N m s/rad]; surge_speed kp [N/(m/s)], ki [N/m], kd [N s^2/m]."""
    kp: NonNegativeFloat = Field(
        0.0, description="proportional gain (units in the section's description; with output 'command', per unit "
                         "of command)")
    ki: NonNegativeFloat = Field(0.0, description="integral gain (units in the section's description)")
    kd: NonNegativeFloat = Field(
        0.0, description="derivative gain, on the measured rate (units in the section's description)")
    derivative_filter_s: NonNegativeFloat = Field(0.0, description="low-pass time constant on the measured rate [s]")
    max_demand: Optional[PositiveFloat] = Field(None, description="limit of |demand| [N or N m]; none: thrusters' limit")
    reference: ReferenceModelConfig = Field(
        ReferenceModelConfig(), description="the reference model that shapes this DOF's set-point before the PID "
                                            "(default: a step)")


class ComputationalDelay(Strict):
    """Delay of the navigation the autopilot works on (thesis table 6.3: 1.0 s surge/sway, 0.5 s heave/yaw)."""
    horizontal_s: NonNegativeFloat = Field(
        0.0, description="delay of the north/east navigation the surge and sway loops use [s]; thesis table 6.3: "
                         "1.0 s")
    vertical_s: NonNegativeFloat = Field(
        0.0, description="delay of the depth the heave loop uses [s]; thesis table 6.3: 0.5 s")
    heading_s: NonNegativeFloat = Field(
        0.0, description="delay of the heading the yaw loop uses [s]; thesis table 6.3: 0.5 s")


class AutopilotDofs(Strict):
    surge: DofGains = Field(
        DofGains(), description="position loop along body x, hold_pose and track_line [N from m]")
    sway: DofGains = Field(DofGains(), description="position loop along body y [N from m]")
    heave: DofGains = Field(DofGains(), description="depth loop along body z [N from m]")
    yaw: DofGains = Field(DofGains(), description="heading loop about body z [N m from rad]")
    surge_speed: DofGains = Field(DofGains(), description="speed loop along body x, mode surge_speed [N from m/s]")


class Autopilot(Strict):
    dofs: AutopilotDofs = Field(
        AutopilotDofs(), description="PID gains and reference model per DOF; a DOF with all gains 0 is not "
                                     "controlled")
    nav_timeout_s: PositiveFloat = Field(1.0, description="navigation older than this: zero commands and a fault")
    command_period_s: NonNegativeFloat = Field(0.0, description="time between command updates; 0 = every tick")
    computational_delay: ComputationalDelay = Field(
        ComputationalDelay(), description="extra delay of the navigation each loop works on (thesis sec. 6, table "
                                          "6.3)")
    thruster_weights: dict[str, PositiveFloat] = Field(
        {}, description="allocation cost of thrust squared per thruster name (default 1): where thrusters can "
                        "share a demand (a null space), each takes a share in inverse proportion to its weight")
    output: Literal["force", "command"] = Field(
        "force", description="what a DOF's PID puts out: 'force' (a force [N] or moment [N m], allocated to the "
                             "thrusters and turned into commands through their inverse thrust curves) or 'command' "
                             "(the thesis's servo output, sec. 3.4.2: a normalized command, servo degrees / 90, sent "
                             "to the thrusters acting in that DOF without inverting their thrust curves; gains are "
                             "then per unit of command, e.g. kp [1/m] = the thesis's P / 90, and max_demand at most 1)")
    track_line_feedforward: bool = Field(
        False, description="track_line: feed the moving target point's velocity forward to the reference models, "
                           "so the reference follows the point without lag and the D term no longer brakes against "
                           "the motion (without it, and without integral action, the vehicle trails the point by "
                           "about (kd * speed + drag) / kp plus the reference model's own lag; with it by drag / "
                           "kp); the point then slows down to stop at the end of the line, no harder than the surge "
                           "and sway reference models' max_acceleration and, near the end, in proportion to the "
                           "distance left, so that the reference does not run past the end")

    @model_validator(mode="after")
    def _command_limits(self) -> "Autopilot":
        if self.output == "command":
            for dof in ("surge", "sway", "heave", "yaw", "surge_speed"):
                limit = getattr(self.dofs, dof).max_demand
                if limit is not None and limit > 1.0:
                    raise FieldError(f"dofs.{dof}.max_demand", f"with output 'command' the demand is a normalized "
                                     f"command: expected at most 1, got {limit:g}")
        return self



class OpenLoopStep(Strict):
    t_s: NonNegativeFloat = Field(description="time from which these commands hold [s]")
    commands: dict[str, Annotated[float, Field(ge=-1.0, le=1.0)]] = Field(
        description="thruster name -> normalized command [-1, 1]; unnamed thrusters keep their value")


class OpenLoopPrbs(Strict):
    """A seeded pseudo-random level sequence over the schedule (open_loop/schedule.py, Prbs): an
    excitation for identification logs (docs/identify.md)."""
    start_s: NonNegativeFloat = Field(description="time of the first bit [s]")
    end_s: PositiveFloat = Field(description="time at which the thrusters it drives go back to 0 [s]")
    bit_period_s: PositiveFloat = Field(
        description="hold of each drawn level [s]; a few time constants of the DOF (mass over linear damping) lets "
                    "the speed settle at some levels and not at others")
    seed: Annotated[int, Field(ge=0)] = Field(
        description="seed of the level draws (Python's random.Random): the same seed, the same sequence")
    levels: list[Annotated[float, Field(ge=-1.0, le=1.0)]] = Field(
        min_length=2, description="normalized commands [-1, 1] each bit draws from, uniformly; two: a random binary "
                                  "sequence; several sizes both ways separate linear from quadratic damping")
    gains: dict[str, Annotated[float, Field(ge=-1.0, le=1.0)]] = Field(
        min_length=1, description="thruster name -> gain [-1, 1] applied to the drawn level (a differential pair for "
                                  "yaw: +1 and -1)")

    @model_validator(mode="after")
    def _window(self) -> "OpenLoopPrbs":
        if self.end_s <= self.start_s:
            raise FieldError("end_s", f"must be after start_s ({self.end_s:g} s is not after {self.start_s:g} s)")
        if len(set(self.levels)) < 2:
            raise FieldError("levels", "needs at least two different levels (one level is a step, not an excitation)")
        return self


class OpenLoop(Strict):
    schedule: list[OpenLoopStep] = Field(min_length=1,
        description="thruster commands from times t_s on, times increasing strictly (at least one entry)")
    stop_commands_after_s: Optional[PositiveFloat] = Field(
        None, description="fault injection: stop publishing commands after this time (watchdog tests)")
    prbs: list[OpenLoopPrbs] = Field(
        [], description="seeded pseudo-random excitations played over the schedule: inside its window a sequence "
                        "sets the thrusters it drives (docs/identify.md)")

    @model_validator(mode="after")
    def _increasing(self) -> "OpenLoop":
        ts = [s.t_s for s in self.schedule]
        for i, (a, b) in enumerate(zip(ts, ts[1:]), 1):
            if b <= a:
                raise FieldError(f"schedule.{i}.t_s", f"times t_s must increase strictly ({b:g} s follows {a:g} s)")
        return self
