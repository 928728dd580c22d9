"""Navigation and reference as the process cores see them: `Nav` (a nav_t in SI units, NED world
and FRD body frames) and `Reference` (an autopilot_reference_t). The autopilot core reads both,
the mission planner core makes references from navigation: one definition each, here, below both.

Pure (no LCM). Typed for mypyc: a Nav is made every control period, so it is a plain class (a
dataclass's generated __init__ would run interpreted in a compiled build).
"""

import math
from dataclasses import dataclass

from .contract import VALID_ALL, HeadingPolicy, Mode

Vector3 = tuple[float, float, float]
# The zero vectors of the defaults are written out: mypyc 2.4.1 compiles a Final tuple of floats as a
# default argument so that reading it always fails ("value for final name ... was not set").


class Nav:
    """Measured navigation (nav_t), SI units, NED world and FRD body frames."""

    time_s: float  # simulation time of the measurement [s since the run started]
    position_ned_m: Vector3  # CG north, east, down
    depth_m: float  # CG depth below the surface, positive down
    rpy_rad: Vector3  # roll, pitch, heading (ZYX Euler; heading from north clockwise)
    velocity_body_m_s: Vector3  # u, v, w over ground (DVL)
    angular_velocity_body_rad_s: Vector3  # p, q, r (gyro)
    valid: int  # nav_t.VALID_* bit set (auvbus.contract); a cleared bit's fields are not used
    altitude_m: float  # above the seabed; NaN when not given

    def __init__(
        self,
        time_s: float,
        position_ned_m: Vector3 = (0.0, 0.0, 0.0),
        depth_m: float = 0.0,
        rpy_rad: Vector3 = (0.0, 0.0, 0.0),
        velocity_body_m_s: Vector3 = (0.0, 0.0, 0.0),
        angular_velocity_body_rad_s: Vector3 = (0.0, 0.0, 0.0),
        valid: int = VALID_ALL,
        altitude_m: float = math.nan,
    ) -> None:
        self.time_s = time_s
        self.position_ned_m = position_ned_m
        self.depth_m = depth_m
        self.rpy_rad = rpy_rad
        self.velocity_body_m_s = velocity_body_m_s
        self.angular_velocity_body_rad_s = angular_velocity_body_rad_s
        self.valid = valid
        self.altitude_m = altitude_m

    @property
    def heading_rad(self) -> float:
        """The heading, from north clockwise [rad] (rpy_rad[2])."""
        return self.rpy_rad[2]


@dataclass(frozen=True)
class Reference:
    """What the autopilot should do (autopilot_reference_t), SI units, NED world frame."""

    mode: Mode | int = Mode.IDLE  # an int (the message's) becomes a Mode
    pose_ned_m: Vector3 = (0.0, 0.0, 0.0)  # hold: N, E, depth; speed: [2] depth (track line: the line end)
    heading_rad: float = 0.0  # heading to hold, from north clockwise (along line: the line's direction)
    line_start_ned_m: Vector3 = (0.0, 0.0, 0.0)
    line_end_ned_m: Vector3 = (0.0, 0.0, 0.0)
    speed_m_s: float = 0.0  # along-track speed (track line) or surge speed (surge speed)
    heading_policy: HeadingPolicy | int = HeadingPolicy.HOLD
    enable_surge: bool = True  # a disabled DOF gets no demand
    enable_sway: bool = True
    enable_heave: bool = True
    enable_yaw: bool = True

    def __post_init__(self) -> None:  # accepts the message's integers; unknown values raise
        object.__setattr__(self, "mode", Mode(self.mode))
        object.__setattr__(self, "heading_policy", HeadingPolicy(self.heading_policy))

    @property
    def enables(self) -> tuple[bool, bool, bool, bool]:
        return (self.enable_surge, self.enable_sway, self.enable_heave, self.enable_yaw)
