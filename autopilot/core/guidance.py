"""Guidance: an autopilot reference plus the measured navigation -> per-DOF reference, reference
rate, measurement, measured rate and error, in the order surge, sway, heave, yaw.

Frames as on the bus: NED world, FRD body, headings from north clockwise [rad]. Surge and sway
positions are NED positions projected on the measured heading's level axes (x forward, y
starboard), so their errors are the NED position error rotated into the body frame; heave is
depth, yaw is heading (error wrapped to the shortest turn). The horizontal reference models run
in the level axes of the heading target, so a hold-pose step "1 m to starboard" uses the sway
model. Line tracking moves a target point from the start to the end of the line at the
commanded speed; the vehicle follows it through the reference models, the cross-track error is
taken out by sway (heading along the line) or surge (heading held across it).
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

from auvbus.angles import wrap_angle
from auvbus.contract import (VALID_ALL, VALID_ANGULAR_VELOCITY, VALID_ATTITUDE, VALID_DEPTH, VALID_POSITION,
                             VALID_VELOCITY, HeadingPolicy, Mode, NavValid)
from auvbus.values import Nav, Reference, Vector3

from .reference_models import ReferenceModel, ReferenceModelSpec

DOF_NAMES: Final = ("surge", "sway", "heave", "yaw")
_MIN_LINE_LENGTH_M: Final = 1e-6


# The bits as plain integers (auvbus.contract): the control loop tests them every period, and
# IntFlag operations cost microseconds each. Module constants are Final: mypyc reads them as
# constants.
_POSITION: Final = VALID_POSITION
_DEPTH: Final = VALID_DEPTH
_ATTITUDE: Final = VALID_ATTITUDE
_VELOCITY: Final = VALID_VELOCITY
_ANGULAR_VELOCITY: Final = VALID_ANGULAR_VELOCITY
_ALL: Final = VALID_ALL

# The nav_t bits each control loop measures its DOF with (surge and sway: the position in the
# heading's level axes; surge speed: the DVL; heave: the depth; yaw: the heading).
MEASURED_WITH: Final = {"surge": _POSITION | _ATTITUDE, "surge_speed": _VELOCITY, "sway": _POSITION | _ATTITUDE,
                 "heave": _DEPTH, "yaw": _ATTITUDE}


def nav_from_fields(
    time_s: float,
    position_ned_m: Sequence[float],
    depth_m: float,
    rpy_rad: Sequence[float],
    velocity_body_m_s: Sequence[float],
    angular_velocity_body_rad_s: Sequence[float],
    valid: int,
) -> Nav | None:
    """A Nav from nav_t's fields (3-vectors as sequences), None if a value is not finite."""
    if not all_finite((depth_m,), position_ned_m, rpy_rad, velocity_body_m_s, angular_velocity_body_rad_s):
        return None
    return Nav(time_s, vector3(position_ned_m), depth_m, vector3(rpy_rad), vector3(velocity_body_m_s),
               vector3(angular_velocity_body_rad_s), valid)


def all_finite(*vectors: Sequence[float]) -> bool:
    """Whether no value of these sequences is NaN or infinite."""
    for vector in vectors:
        for value in vector:
            if not math.isfinite(value):
                return False
    return True


def vector3(values: Sequence[float]) -> Vector3:
    """A 3-vector of floats from any sequence of three numbers."""
    return (float(values[0]), float(values[1]), float(values[2]))


def ned_to_level(north: float, east: float, heading_rad: float) -> tuple[float, float]:
    """A horizontal NED vector in the level axes (forward, starboard) of a heading."""
    return _to_level(math.cos(heading_rad), math.sin(heading_rad), north, east)


def level_to_ned(forward: float, starboard: float, heading_rad: float) -> tuple[float, float]:
    """Inverse of `ned_to_level`."""
    return _to_ned(math.cos(heading_rad), math.sin(heading_rad), forward, starboard)


def _to_level(c: float, s: float, north: float, east: float) -> tuple[float, float]:
    """`ned_to_level` for a heading whose cosine and sine are c and s (taken once per period)."""
    return c * north + s * east, -s * north + c * east


def _to_ned(c: float, s: float, forward: float, starboard: float) -> tuple[float, float]:
    """`level_to_ned` for a heading whose cosine and sine are c and s."""
    return c * forward - s * starboard, s * forward + c * starboard


def body_to_ned(rpy_rad: Vector3, vector_body: Vector3) -> Vector3:
    """A body-frame vector in NED, rotated by the ZYX Euler angles (roll, pitch, heading)."""
    phi, theta, psi = rpy_rad
    x, y, z = vector_body
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return (
        cp * ct * x + (cp * st * sf - sp * cf) * y + (cp * st * cf + sp * sf) * z,
        sp * ct * x + (sp * st * sf + cp * cf) * y + (sp * st * cf - cp * sf) * z,
        -st * x + ct * sf * y + ct * cf * z,
    )


def heading_rate(rpy_rad: Vector3, angular_velocity_body_rad_s: Vector3) -> float:
    """d(heading)/dt from the body rates: (q sin(roll) + r cos(roll)) / cos(pitch) [rad/s]."""
    phi, theta, _ = rpy_rad
    _, q, r = angular_velocity_body_rad_s
    return (q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta)


class LinePosition:
    """A horizontal position relative to a line (start -> end)."""

    length_m: float  # horizontal length of the line
    path_angle_rad: float  # direction start -> end, from north clockwise (0 for a point)
    along_track_m: float  # distance along the line from the start to the foot of the position
    cross_track_m: float  # signed distance from the line, positive to the right of travel

    def __init__(self, length_m: float, path_angle_rad: float, along_track_m: float, cross_track_m: float) -> None:
        self.length_m = length_m
        self.path_angle_rad = path_angle_rad
        self.along_track_m = along_track_m
        self.cross_track_m = cross_track_m


def line_position(
    start_ned_m: Vector3, end_ned_m: Vector3, position_ned_m: Vector3
) -> LinePosition:
    """Where a position lies relative to the horizontal projection of a line."""
    d_north, d_east = end_ned_m[0] - start_ned_m[0], end_ned_m[1] - start_ned_m[1]
    length_m = math.hypot(d_north, d_east)
    path_angle_rad = math.atan2(d_east, d_north) if length_m > _MIN_LINE_LENGTH_M else 0.0
    along_m, cross_m = ned_to_level(
        position_ned_m[0] - start_ned_m[0], position_ned_m[1] - start_ned_m[1], path_angle_rad
    )
    return LinePosition(length_m, path_angle_rad, along_m, cross_m)


def _unmeasured(valid: int, wanted: tuple[tuple[str, bool, int], ...]) -> tuple[tuple[str, str], ...]:
    """(DOF, the nav_t bits it lacks, by name) of each (DOF, asked for, bits it needs) asked for
    without all of them."""
    out = []
    for dof, asked, needs in wanted:
        missing = needs & ~valid
        if asked and missing:
            out.append((dof, ", ".join(str(flag.name).lower().replace("_", " ") for flag in NavValid
                                       if flag != NavValid.ALL and flag & missing)))
    return tuple(out)


class DofSetpoint:
    """One DOF for the controller, units m, m/s (surge speed) or rad."""

    active: bool  # enabled, used by the mode and measurable: gets a demand
    reference: float  # reference-model output
    reference_rate: float  # its time derivative
    measured: float
    measured_rate: float | None  # None: not measured, the controller differentiates `measured`
    error: float  # reference - measured (heading: wrapped)

    def __init__(
        self, active: bool, reference: float, reference_rate: float, measured: float, measured_rate: float | None,
        error: float
    ) -> None:
        self.active = active
        self.reference = reference
        self.reference_rate = reference_rate
        self.measured = measured
        self.measured_rate = measured_rate
        self.error = error


class GuidanceOutput:
    dofs: tuple[DofSetpoint, DofSetpoint, DofSetpoint, DofSetpoint]  # surge, sway, heave, yaw
    surge_is_speed: bool  # surge controls speed [m/s] instead of position [m]
    line: LinePosition | None  # measured position relative to the tracked line
    line_progress_m: float | None  # along-track position of the moving target point
    # DOFs the reference asks for that the navigation cannot measure, each with the nav_t bits it
    # lacks, e.g. ("sway", "position"): they get no demand (`active` False), the others go on
    unmeasured: tuple[tuple[str, str], ...]

    def __init__(
        self, dofs: tuple[DofSetpoint, DofSetpoint, DofSetpoint, DofSetpoint], surge_is_speed: bool,
        line: LinePosition | None, line_progress_m: float | None, unmeasured: tuple[tuple[str, str], ...] = ()
    ) -> None:
        self.dofs = dofs
        self.surge_is_speed = surge_is_speed
        self.line = line
        self.line_progress_m = line_progress_m
        self.unmeasured = unmeasured


@dataclass(frozen=True)
class GuidanceConfig:
    """Reference model per DOF; surge_speed is used for the surge speed in MODE_SURGE_SPEED."""

    surge: ReferenceModelSpec = ReferenceModelSpec()
    sway: ReferenceModelSpec = ReferenceModelSpec()
    heave: ReferenceModelSpec = ReferenceModelSpec()
    yaw: ReferenceModelSpec = ReferenceModelSpec()
    surge_speed: ReferenceModelSpec = ReferenceModelSpec()
    # Track line: feed the moving point's velocity forward to the reference models (no lag
    # behind the point; without it a D term brakes against the motion and, without integral
    # action, the vehicle trails the point by about (kd speed + drag) / kp), the point slowing
    # down to stop at the end.
    line_feedforward: bool = False


class _Measured:
    north_east_m: tuple[float, float]
    north_east_rate_m_s: tuple[float, float]
    depth_m: float
    depth_rate_m_s: float
    heading_rad: float
    heading_rate_rad_s: float
    surge_speed_m_s: float

    def __init__(
        self, north_east_m: tuple[float, float], north_east_rate_m_s: tuple[float, float], depth_m: float,
        depth_rate_m_s: float, heading_rad: float, heading_rate_rad_s: float, surge_speed_m_s: float
    ) -> None:
        self.north_east_m = north_east_m
        self.north_east_rate_m_s = north_east_rate_m_s
        self.depth_m = depth_m
        self.depth_rate_m_s = depth_rate_m_s
        self.heading_rad = heading_rad
        self.heading_rate_rad_s = heading_rate_rad_s
        self.surge_speed_m_s = surge_speed_m_s


class Guidance:
    """Stateful guidance: reference models, line progress, rate fallbacks."""

    def __init__(self, config: GuidanceConfig) -> None:
        self.config = config
        self._surge: ReferenceModel = config.surge.build()
        self._sway: ReferenceModel = config.sway.build()
        self._heave: ReferenceModel = config.heave.build()
        self._yaw: ReferenceModel = config.yaw.build(angle=True)
        self._surge_speed: ReferenceModel = config.surge_speed.build()
        # With line_feedforward a tracked line's point slows down to stop at the end no harder
        # than the horizontal reference models may accelerate (their limit, where they have one),
        # and, near the end, with its speed in proportion to the distance left at half the slowest
        # second-order model's omega_n: a point braking at a constant a would leave such a model
        # a / omega_n^2 behind its deceleration, and so past the end when the point stops (0.2 m
        # at 0.1 m/s^2 and 0.5 rad/s); slowing exponentially, the point lets it stop at the end.
        second_order = [m for m in (config.surge, config.sway) if m.kind == "second_order"]
        self._line_stop_acceleration = min([m.max_acceleration for m in second_order] + [math.inf])
        self._line_stop_rate_per_s = min([0.5 * m.omega_n_rad_s for m in second_order] + [math.inf])
        self.reset()

    def reset(self) -> None:
        """Forget references, line progress and previous measurements: the next update
        starts every reference from the measured state."""
        self._reference_ne: tuple[float, float] | None = None  # horizontal reference, NED [m]
        self._reference_ne_rate = (0.0, 0.0)  # [m/s]
        self._line: tuple[Vector3, Vector3] | None = None
        self._line_progress_m = 0.0
        self._previous: Nav | None = None
        self._engaged: set[ReferenceModel] = set()  # scalar models that were active last period

    def update(self, nav: Nav, reference: Reference, dt_s: float) -> GuidanceOutput:
        """One control period of length dt_s [s]."""
        measured = self._measure(nav, dt_s)
        valid = nav.valid
        mode = reference.mode
        enable_surge, enable_sway, enable_heave, enable_yaw = reference.enables
        positional = mode in (Mode.HOLD_POSE, Mode.TRACK_LINE)
        # (DOF, asked for by the reference, the nav_t bits it is measured with): controlled when
        # asked for and measured
        wanted = (
            ("surge", enable_surge and positional, MEASURED_WITH["surge"]),
            ("surge", enable_surge and mode == Mode.SURGE_SPEED, MEASURED_WITH["surge_speed"]),
            ("sway", enable_sway and positional, MEASURED_WITH["sway"]),
            ("heave", enable_heave and mode != Mode.IDLE, MEASURED_WITH["heave"]),
            ("yaw", enable_yaw and mode != Mode.IDLE, MEASURED_WITH["yaw"]),
        )
        surge_position, surge_speed, sway, heave, yaw = [
            asked and valid & bits == bits for _, asked, bits in wanted]
        unmeasured = _unmeasured(valid, wanted) if valid & _ALL != _ALL else ()

        line, target_ne, target_depth_m, target_heading_rad, (target_ne_rate, target_depth_rate) = (
            self._targets(reference, measured, dt_s)
        )
        surge_dof, sway_dof = self._horizontal(
            measured, target_ne, target_heading_rad, surge_position, sway, dt_s, target_ne_rate
        )
        if mode == Mode.SURGE_SPEED:
            surge_dof = self._scalar(
                self._surge_speed, surge_speed, reference.speed_m_s,
                measured.surge_speed_m_s, None, dt_s,
            )
        else:
            self._surge_speed.reset(measured.surge_speed_m_s)
        heave_dof = self._scalar(
            self._heave, heave, target_depth_m, measured.depth_m, measured.depth_rate_m_s, dt_s,
            target_depth_rate,
        )
        yaw_dof = self._scalar(
            self._yaw, yaw, target_heading_rad, measured.heading_rad,
            measured.heading_rate_rad_s, dt_s,
        )
        return GuidanceOutput(
            (surge_dof, sway_dof, heave_dof, yaw_dof),
            mode == Mode.SURGE_SPEED,
            line,
            self._line_progress_m if line is not None else None,
            unmeasured,
        )

    def _measure(self, nav: Nav, dt_s: float) -> _Measured:
        """Measured values and rates; rates the sensors do not give are backward differences."""
        previous = self._previous if dt_s > 0.0 else None
        self._previous = nav

        def difference(now: float, before: float) -> float:
            return (now - before) / dt_s

        north, east, _ = nav.position_ned_m
        heading_rad = nav.rpy_rad[2]
        valid = nav.valid
        if valid & _VELOCITY and valid & _ATTITUDE:
            velocity_ned = body_to_ned(nav.rpy_rad, nav.velocity_body_m_s)
            ne_rate = (velocity_ned[0], velocity_ned[1])
            depth_rate = velocity_ned[2]
        elif previous is not None:
            ne_rate = (difference(north, previous.position_ned_m[0]),
                       difference(east, previous.position_ned_m[1]))
            depth_rate = difference(nav.depth_m, previous.depth_m)
        else:
            ne_rate, depth_rate = (0.0, 0.0), 0.0
        if valid & _ANGULAR_VELOCITY and valid & _ATTITUDE:
            yaw_rate = heading_rate(nav.rpy_rad, nav.angular_velocity_body_rad_s)
        elif previous is not None:
            yaw_rate = wrap_angle(heading_rad - previous.rpy_rad[2]) / dt_s
        else:
            yaw_rate = 0.0
        return _Measured(
            (north, east), ne_rate, nav.depth_m, depth_rate, heading_rad, yaw_rate,
            nav.velocity_body_m_s[0],
        )

    def _targets(
        self, reference: Reference, measured: _Measured, dt_s: float
    ) -> tuple[LinePosition | None, tuple[float, float], float, float, tuple[tuple[float, float], float]]:
        """(line position, horizontal target NED, depth target, heading target, (horizontal
        target rate NED, depth target rate)): the rates of the moving point of a tracked line,
        zero otherwise."""
        rates: tuple[tuple[float, float], float] = ((0.0, 0.0), 0.0)
        if reference.mode != Mode.TRACK_LINE:
            self._line = None
            pose = reference.pose_ned_m
            return None, (pose[0], pose[1]), pose[2], reference.heading_rad, rates

        start, end = reference.line_start_ned_m, reference.line_end_ned_m
        geometry = line_position(start, end, (*measured.north_east_m, 0.0))
        moving = self._line == (start, end)  # on a new line the point starts where the reference is
        if not moving:  # a new line: start from where the reference is
            self._line = (start, end)
            here = measured.north_east_m if self._reference_ne is None else self._reference_ne
            foot = line_position(start, end, (here[0], here[1], 0.0)).along_track_m
            self._line_progress_m = min(max(foot, 0.0), geometry.length_m)
        point_speed = 0.0
        if moving:  # the point runs on at `speed` (with feed-forward slowing down to stop at the end)
            point_speed = max(reference.speed_m_s, 0.0)
            if self.config.line_feedforward and not math.isinf(self._line_stop_rate_per_s):
                remaining_m = max(geometry.length_m - self._line_progress_m, 0.0)
                # (never below 1 % of the speed, so the point does reach the end)
                point_speed = min(point_speed, max(self._line_stop_rate_per_s * remaining_m, 0.01 * point_speed))
                if not math.isinf(self._line_stop_acceleration):
                    point_speed = min(point_speed, math.sqrt(2.0 * self._line_stop_acceleration * remaining_m))
            self._line_progress_m = min(self._line_progress_m + point_speed * max(dt_s, 0.0), geometry.length_m)
        if geometry.length_m > _MIN_LINE_LENGTH_M:
            fraction = self._line_progress_m / geometry.length_m
            d_north, d_east = level_to_ned(self._line_progress_m, 0.0, geometry.path_angle_rad)
            target_ne = (start[0] + d_north, start[1] + d_east)
            if self.config.line_feedforward and point_speed > 0.0 and self._line_progress_m < geometry.length_m:
                rates = (level_to_ned(point_speed, 0.0, geometry.path_angle_rad),
                         point_speed * (end[2] - start[2]) / geometry.length_m)
        else:
            fraction, target_ne = 1.0, (end[0], end[1])
        target_depth_m = start[2] + fraction * (end[2] - start[2])
        along = (reference.heading_policy == HeadingPolicy.ALONG_LINE
                 and geometry.length_m > _MIN_LINE_LENGTH_M)
        heading_rad = geometry.path_angle_rad if along else reference.heading_rad
        return geometry, target_ne, target_depth_m, heading_rad, rates

    def _horizontal(
        self,
        measured: _Measured,
        target_ne: tuple[float, float],
        frame_heading_rad: float,
        surge_active: bool,
        sway_active: bool,
        dt_s: float,
        target_ne_rate: tuple[float, float] = (0.0, 0.0),
    ) -> tuple[DofSetpoint, DofSetpoint]:
        """Surge and sway: reference models in the level axes of the heading target, results
        projected on the measured heading; the target's NED rate is fed forward."""
        if self._reference_ne is None:
            self._reference_ne = measured.north_east_m
            self._reference_ne_rate = measured.north_east_rate_m_s
        # The cosine and sine of each heading are taken once: this runs every period.
        c, s = math.cos(frame_heading_rad), math.sin(frame_heading_rad)
        reference = _to_level(c, s, self._reference_ne[0], self._reference_ne[1])
        reference_rate = _to_level(c, s, self._reference_ne_rate[0], self._reference_ne_rate[1])
        target = _to_level(c, s, target_ne[0], target_ne[1])
        target_rate = _to_level(c, s, target_ne_rate[0], target_ne_rate[1])
        value_meas = _to_level(c, s, measured.north_east_m[0], measured.north_east_m[1])
        rate_meas = _to_level(c, s, measured.north_east_rate_m_s[0], measured.north_east_rate_m_s[1])
        if surge_active:
            self._surge.reset(reference[0], reference_rate[0])
            surge = self._surge.step(target[0], dt_s, target_rate[0])
        else:
            surge = self._surge.reset(value_meas[0], rate_meas[0])
        if sway_active:
            self._sway.reset(reference[1], reference_rate[1])
            sway = self._sway.step(target[1], dt_s, target_rate[1])
        else:
            sway = self._sway.reset(value_meas[1], rate_meas[1])
        self._reference_ne = _to_ned(c, s, surge.value, sway.value)
        self._reference_ne_rate = _to_ned(c, s, surge.rate, sway.rate)

        c, s = math.cos(measured.heading_rad), math.sin(measured.heading_rad)  # now the body's level axes
        reference_body = _to_level(c, s, self._reference_ne[0], self._reference_ne[1])
        reference_rate_body = _to_level(c, s, self._reference_ne_rate[0], self._reference_ne_rate[1])
        measured_body = _to_level(c, s, measured.north_east_m[0], measured.north_east_m[1])
        measured_rate_body = _to_level(c, s, measured.north_east_rate_m_s[0], measured.north_east_rate_m_s[1])
        surge_dof, sway_dof = [
            DofSetpoint(True, reference_body[axis], reference_rate_body[axis], measured_body[axis],
                        measured_rate_body[axis], reference_body[axis] - measured_body[axis]) if active
            else DofSetpoint(False, measured_body[axis], measured_rate_body[axis], measured_body[axis],
                             measured_rate_body[axis], 0.0)
            for axis, active in ((0, surge_active), (1, sway_active))
        ]
        return surge_dof, sway_dof

    def _scalar(
        self,
        model: ReferenceModel,
        active: bool,
        target: float,
        measured: float,
        measured_rate: float | None,
        dt_s: float,
        target_rate: float = 0.0,
    ) -> DofSetpoint:
        """Heave, yaw or surge speed: the model follows the target while active, the
        measurement otherwise (so that it engages without a jump)."""
        rate = 0.0 if measured_rate is None else measured_rate
        if not active:
            self._engaged.discard(model)
            model.reset(measured, rate)
            state = model.state
            return DofSetpoint(False, state.value, state.rate, measured, measured_rate, 0.0)
        if model not in self._engaged:
            self._engaged.add(model)
            model.reset(measured, rate)
        state = model.step(target, dt_s, target_rate)
        error = state.value - measured
        if model.angle:
            error = wrap_angle(error)
        return DofSetpoint(True, state.value, state.rate, measured, measured_rate, error)
