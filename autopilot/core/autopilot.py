"""Autopilot: one control period of guidance, a PID per DOF and thrust allocation.

Inputs are the newest navigation and reference (Nav, Reference: no LCM), outputs the per-thruster
commands in [-1, 1] and the per-DOF status of autopilot_status_t. Navigation older than
`nav_timeout_s`, or no reference yet, is a fault: every command is zero and the controllers
restart from the measured state once it clears. A DOF the reference asks for whose navigation
is not valid (nav_t valid bits) gets no demand and raises NAV_INVALID; the others are
controlled. Optional computational delay on the navigation (thesis table 6.3) and a command
period (commands held between updates).

Two output laws (`output`): "force" (default) makes each PID's output a force or moment, which
the allocation turns into thrusts and, through the inverse thrust curves, into commands; "command"
makes it the normalized command itself (the thesis's PID, whose output in servo degrees goes
straight to the thrusters, sec. 3.4.2), which allocation.CommandMixer sends to the thrusters of
its DOF without inverting their curves. Gains and demand limits are then per normalized command
(1/m, 1/rad, ...), and every DOF's output is limited to 1.
"""

from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Final

from auvbus.contract import (VALID_ALTITUDE, VALID_ANGULAR_VELOCITY, VALID_ATTITUDE, VALID_DEPTH, VALID_POSITION,
                             VALID_VELOCITY)
from auvbus.values import Nav, Reference

from .allocation import CONTROLLED_AXES, AllocationResult, Allocator, CommandMixer, Thruster
from .guidance import DOF_NAMES, Guidance, GuidanceConfig
from .pid import Pid, PidGains
from .reference_models import ReferenceModelSpec

# Module constants are Final: mypyc then reads them as constants, not from the module's dict.
_TIME_EPSILON_S: Final = 1e-9
_POSITION: Final = VALID_POSITION
_VELOCITY: Final = VALID_VELOCITY
_DEPTH_ALTITUDE: Final = VALID_DEPTH | VALID_ALTITUDE
_ATTITUDE_RATES: Final = VALID_ATTITUDE | VALID_ANGULAR_VELOCITY
OUTPUT_LAWS: Final = ("force", "command")  # AutopilotConfig.output


class Fault(IntEnum):
    """autopilot_status_t.FAULT_*"""

    NONE = 0
    STALE_NAV = 1  # navigation older than the limit: commands held at zero
    NO_REFERENCE = 2
    NAV_INVALID = 3  # a DOF the reference asks for has no valid navigation: it gets no demand, the others do


@dataclass(frozen=True)
class DofControl:
    """Controller and reference model of one DOF."""

    gains: PidGains
    reference_model: ReferenceModelSpec = ReferenceModelSpec()


@dataclass(frozen=True)
class NavDelay:
    """Computational delay of the navigation the controller sees [s] (thesis table 6.3: 1.0 s
    for surge and sway, 0.5 s for heave and yaw)."""

    horizontal_s: float = 0.0  # north, east, u, v: surge and sway
    vertical_s: float = 0.0  # depth, down, w: heave
    heading_s: float = 0.0  # roll, pitch, heading, p, q, r: yaw

    def __post_init__(self) -> None:
        if min(self.horizontal_s, self.vertical_s, self.heading_s) < 0.0:
            raise ValueError("navigation delays must be >= 0")


@dataclass(frozen=True)
class AutopilotConfig:
    surge: DofControl  # surge position [m] (hold pose, track line)
    sway: DofControl
    heave: DofControl
    yaw: DofControl
    surge_speed: DofControl  # surge speed [m/s] (MODE_SURGE_SPEED)
    nav_timeout_s: float = 1.0  # navigation older than this is a fault
    nav_delay: NavDelay = NavDelay()
    command_period_s: float = 0.0  # time between command updates; 0 = every step
    track_line_feedforward: bool = False  # GuidanceConfig.line_feedforward
    thruster_weights: Mapping[str, float] = field(default_factory=dict)  # allocation weight by name (default 1)
    output: str = "force"  # OUTPUT_LAWS: PID output a force/moment (allocated) or a normalized command (mixed)

    def __post_init__(self) -> None:
        if not self.nav_timeout_s > 0.0 or self.command_period_s < 0.0:
            raise ValueError("nav_timeout_s must be > 0 and command_period_s >= 0")
        if self.output not in OUTPUT_LAWS:
            raise ValueError(f"output must be one of {', '.join(OUTPUT_LAWS)}, not {self.output!r}")
        if self.output == "command":
            for dof in (self.surge, self.sway, self.heave, self.yaw, self.surge_speed):
                if dof.gains.output_min < -1.0 or dof.gains.output_max > 1.0:
                    raise ValueError("with output 'command' a DOF's output limits must lie within [-1, 1] "
                                     "(a normalized command)")


# A value made every control period: a plain class, not a dataclass, so that mypyc compiles its
# __init__ (autopilot/core/__init__.py).
class DofStatus:
    """One DOF of autopilot_status_t; units m, m/s (surge speed) or rad; demand N or N m."""

    name: str
    enabled: bool  # the DOF was controlled this period
    reference: float
    reference_rate: float
    measured: float
    error: float  # reference - measured, body frame (surge, sway), heading wrapped (yaw)
    demand: float  # PID output [N | N m], or a normalized command [-] with output "command"
    saturated: bool  # the allocation could not deliver the demand in full

    def __init__(
        self, name: str, enabled: bool, reference: float, reference_rate: float, measured: float, error: float,
        demand: float, saturated: bool
    ) -> None:
        self.name = name
        self.enabled = enabled
        self.reference = reference
        self.reference_rate = reference_rate
        self.measured = measured
        self.error = error
        self.demand = demand
        self.saturated = saturated


class AutopilotOutput:
    time_s: float  # simulation time of this step [s]
    commands: dict[str, float]  # per thruster name, normalized [-1, 1]
    dofs: tuple[DofStatus, ...]  # surge, sway, heave, yaw
    fault: Fault
    fault_text: str
    updated: bool  # False: commands held from the last update (command period)
    allocation: AllocationResult | None  # None on a fault

    def __init__(
        self, time_s: float, commands: dict[str, float], dofs: tuple[DofStatus, ...], fault: Fault, fault_text: str,
        updated: bool, allocation: AllocationResult | None
    ) -> None:
        self.time_s = time_s
        self.commands = commands
        self.dofs = dofs
        self.fault = fault
        self.fault_text = fault_text
        self.updated = updated
        self.allocation = allocation

    def status_columns(self) -> tuple[list[bool], list[float], list[float], list[float], list[float], list[float],
                                      list[bool]]:
        """The DOFs' fields as autopilot_status_t's arrays, in DOF order: enabled, reference,
        reference_rate, measured, error, demand, saturated."""
        dofs = self.dofs
        return ([d.enabled for d in dofs], [d.reference for d in dofs], [d.reference_rate for d in dofs],
                [d.measured for d in dofs], [d.error for d in dofs], [d.demand for d in dofs],
                [d.saturated for d in dofs])


class NavDelayLine:
    """Delays the navigation by NavDelay: each group of fields comes from the newest sample at
    least its delay old (the oldest sample until there is one)."""

    def __init__(self, delay: NavDelay) -> None:
        self.delay = delay
        self._samples: deque[Nav] = deque()
        self._longest_s = max(delay.horizontal_s, delay.vertical_s, delay.heading_s)

    @property
    def latest(self) -> Nav | None:
        return self._samples[-1] if self._samples else None

    def push(self, nav: Nav) -> None:
        """Add a sample; one not newer than the latest is ignored."""
        if self._samples and nav.time_s <= self._samples[-1].time_s:
            return
        self._samples.append(nav)
        longest_s = self._longest_s
        while len(self._samples) > 1 and self._samples[1].time_s <= nav.time_s - longest_s:
            self._samples.popleft()

    def sample(self, time_s: float) -> Nav | None:
        """The navigation the controller sees at time_s, None before any sample."""
        if not self._samples:
            return None
        newest = self._samples[-1]
        if self._longest_s == 0.0 and newest.time_s <= time_s + _TIME_EPSILON_S:
            return newest  # no delay: what the general case below gives, without rebuilding it
        h = self._delayed(time_s - self.delay.horizontal_s)
        v = self._delayed(time_s - self.delay.vertical_s)
        a = self._delayed(time_s - self.delay.heading_s)
        valid = (
            (h.valid & _POSITION)
            | (v.valid & _DEPTH_ALTITUDE)
            | (a.valid & _ATTITUDE_RATES)
            | (h.valid & v.valid & _VELOCITY)
        )
        return Nav(
            time_s=min(h.time_s, v.time_s, a.time_s),
            position_ned_m=(h.position_ned_m[0], h.position_ned_m[1], v.position_ned_m[2]),
            depth_m=v.depth_m,
            rpy_rad=a.rpy_rad,
            velocity_body_m_s=(
                h.velocity_body_m_s[0], h.velocity_body_m_s[1], v.velocity_body_m_s[2]
            ),
            angular_velocity_body_rad_s=a.angular_velocity_body_rad_s,
            valid=valid,
            altitude_m=v.altitude_m,
        )

    def _delayed(self, cutoff_s: float) -> Nav:
        chosen = self._samples[0]
        for nav in self._samples:
            if nav.time_s > cutoff_s + _TIME_EPSILON_S:
                break
            chosen = nav
        return chosen


class Autopilot:
    """Call `step` once per control period with the newest navigation and reference (None
    when nothing new arrived); the last of each is kept."""

    def __init__(self, config: AutopilotConfig, thrusters: Sequence[Mapping | Thruster]) -> None:
        self.config = config
        resolved = [t if isinstance(t, Thruster) else Thruster.from_dict(t) for t in thrusters]
        unknown = set(config.thruster_weights) - {t.name for t in resolved}
        if unknown:
            raise ValueError(f"thruster_weights name no thruster of the vehicle: {', '.join(sorted(unknown))}")
        self.allocator = Allocator(resolved, weights=[config.thruster_weights.get(t.name, 1.0) for t in resolved])
        self.mixer: CommandMixer | None = CommandMixer(self.allocator) if config.output == "command" else None
        self.guidance = Guidance(GuidanceConfig(
            surge=config.surge.reference_model,
            sway=config.sway.reference_model,
            heave=config.heave.reference_model,
            yaw=config.yaw.reference_model,
            surge_speed=config.surge_speed.reference_model,
            line_feedforward=config.track_line_feedforward,
        ))
        self._position_pids = (
            Pid(config.surge.gains), Pid(config.sway.gains), Pid(config.heave.gains),
            Pid(config.yaw.gains, angle=True),
        )
        self._surge_speed_pid = Pid(config.surge_speed.gains)
        self._delay_line = NavDelayLine(config.nav_delay)
        self._reference: Reference | None = None
        self._engaged: list[Pid | None] = [None] * len(DOF_NAMES)
        self._last_update_s: float | None = None
        self._last_output: AutopilotOutput | None = None

    @property
    def thruster_names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self.allocator.thrusters)

    def reset(self) -> None:
        """Restart controllers and references from the measured state at the next update."""
        self.guidance.reset()
        for pid in (*self._position_pids, self._surge_speed_pid):
            pid.reset()
        self._engaged = [None] * len(DOF_NAMES)
        self._last_update_s = None
        self._last_output = None

    def step(
        self, time_s: float, nav: Nav | None = None, reference: Reference | None = None
    ) -> AutopilotOutput:
        """One control period at simulation time time_s [s]."""
        if nav is not None:
            self._delay_line.push(nav)
        if reference is not None:
            self._reference = reference

        fault, fault_text = self._fault(time_s)
        if fault != Fault.NONE:
            self.reset()
            return self._zero_output(time_s, fault, fault_text)
        if self._last_output is not None and self._last_update_s is not None and (
            time_s - self._last_update_s < self.config.command_period_s - _TIME_EPSILON_S
        ):
            held = self._last_output
            return AutopilotOutput(time_s, held.commands, held.dofs, held.fault, held.fault_text, False, held.allocation)

        dt_s = 0.0 if self._last_update_s is None else time_s - self._last_update_s
        self._last_update_s = time_s
        delayed_nav = self._delay_line.sample(time_s)
        assert delayed_nav is not None and self._reference is not None  # excluded by _fault
        setpoints = self.guidance.update(delayed_nav, self._reference, dt_s)

        demands = [0.0] * len(DOF_NAMES)
        controllers: list[Pid | None] = [None] * len(DOF_NAMES)
        for dof, setpoint in enumerate(setpoints.dofs):
            if not setpoint.active:
                continue
            speed = dof == 0 and setpoints.surge_is_speed
            pid = self._surge_speed_pid if speed else self._position_pids[dof]
            if self._engaged[dof] is not pid:
                pid.reset()
            controllers[dof] = pid
            demands[dof] = pid.update(
                setpoint.error, setpoint.measured, dt_s,
                setpoint.measured_rate, setpoint.reference_rate,
            )
        self._engaged = controllers

        mixer = self.mixer
        if mixer is not None:
            allocation = mixer.mix(demands)
            for dof in range(len(CONTROLLED_AXES)):
                controller = controllers[dof]
                if controller is not None:
                    controller.track_applied(allocation.scale * demands[dof])
        else:
            wrench = [0.0] * 6
            for dof, axis in enumerate(CONTROLLED_AXES):
                wrench[axis] = demands[dof]
            allocation = self.allocator.allocate(wrench)
            for dof, axis in enumerate(CONTROLLED_AXES):
                controller = controllers[dof]
                if controller is not None:
                    controller.track_applied(float(allocation.achieved_wrench[axis]))

        dofs = tuple(
            DofStatus(
                name, s.active, s.reference, s.reference_rate, s.measured, s.error,
                demands[dof], s.active and allocation.saturated[dof],
            )
            for dof, (name, s) in enumerate(zip(DOF_NAMES, setpoints.dofs))
        )
        fault, fault_text = Fault.NONE, ""
        if setpoints.unmeasured:
            fault = Fault.NAV_INVALID
            fault_text = "not controlled for want of valid navigation: " + "; ".join(
                f"{dof} (no {bits})" for dof, bits in setpoints.unmeasured)
        self._last_output = AutopilotOutput(
            time_s, dict(allocation.commands), dofs, fault, fault_text, True, allocation
        )
        return self._last_output

    def _fault(self, time_s: float) -> tuple[Fault, str]:
        latest = self._delay_line.latest
        if latest is None:
            return Fault.STALE_NAV, "no navigation received"
        age_s = time_s - latest.time_s
        if age_s > self.config.nav_timeout_s:
            return Fault.STALE_NAV, (
                f"navigation is {age_s:.3f} s old (limit {self.config.nav_timeout_s:.3f} s)"
            )
        if self._reference is None:
            return Fault.NO_REFERENCE, "no reference received"
        return Fault.NONE, ""

    def _zero_output(self, time_s: float, fault: Fault, fault_text: str) -> AutopilotOutput:
        idle = tuple(DofStatus(name, False, 0.0, 0.0, 0.0, 0.0, 0.0, False) for name in DOF_NAMES)
        commands = {name: 0.0 for name in self.thruster_names}
        return AutopilotOutput(time_s, commands, idle, fault, fault_text, True, None)
