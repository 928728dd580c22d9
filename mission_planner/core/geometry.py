"""Mission geometry: oriented rectangles, the camera's seabed footprint, lawnmower lanes over a
rectangle and the legs that fly them.

Frames as on the bus: NED world [m], headings from north clockwise [rad]. The level axes of a
heading psi are forward (cos psi, sin psi) and starboard (-sin psi, cos psi) in (north, east).
A rectangle's local coordinates are (along its heading, across it to starboard) from its centre.

Lane policies (thesis sec. 6.1: the camera maps "without moving in surge", with sway and yaw):
- TURN_ON_SPOT: surge along each lane (bow along the lane), rotate 180 deg on the spot at its
  end, then sway over to the next lane at constant heading ("surge 20 m, rotate 180 deg,
  sway 4 m"). The camera's across-track footprint spans the lanes. (Lanes of zero length, when
  the rectangle is no longer than the footprint, are not turned between.)
- SWAY_BETWEEN_LANES: one heading for the whole rectangle, perpendicular to the lanes, pointing
  from the first lane to the last. Lanes are flown by sway (port or starboard, alternately);
  the step from one lane to the next is a short surge ahead, so the stern propeller never runs
  astern and the vehicle never turns. The camera's along-track footprint spans the lanes.
Both policies put the lanes parallel to the rectangle's long side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from auvbus.angles import wrap_angle
from auvbus.contract import HeadingPolicy

Vector3 = tuple[float, float, float]
EPS_M = 1e-9  # geometric tolerance [m]


def heading_axes(heading_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """(forward, starboard) unit vectors of a heading, in (north, east)."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    return np.array([c, s]), np.array([-s, c])


def course_rad(start_ned_m: Vector3, end_ned_m: Vector3) -> float | None:
    """Direction start -> end from north clockwise [rad], None for a (horizontal) point."""
    d_north, d_east = end_ned_m[0] - start_ned_m[0], end_ned_m[1] - start_ned_m[1]
    if math.hypot(d_north, d_east) <= EPS_M:
        return None
    return math.atan2(d_east, d_north)


class LegKind(str, Enum):
    LANE = "lane"  # a mapping or survey lane
    TRANSFER = "transfer"  # from the end of one lane to the start of the next
    TURN = "turn"  # hold position, turn to a heading (also: align before the first lane)
    TRANSIT = "transit"  # from wherever the vehicle is to the next target
    DIVE = "dive"  # hold position, go to the transit depth
    SURFACE = "surface"  # hold position, go to the surface

    @property
    def is_hold(self) -> bool:
        """Flown as MODE_HOLD_POSE at the leg's end (else MODE_TRACK_LINE)."""
        return self in (LegKind.TURN, LegKind.DIVE, LegKind.SURFACE)


class LanePolicy(str, Enum):
    SWAY_BETWEEN_LANES = "sway_between_lanes"  # constant heading across the lanes, lanes by sway
    TURN_ON_SPOT = "turn_on_spot"  # surge along lanes, rotate 180 deg, sway to the next lane


def as_vector3(v) -> Vector3:
    x = tuple(float(c) for c in v)
    if len(x) != 3:
        raise ValueError(f"expected 3 components, got {len(x)}")
    return x  # type: ignore[return-value]


@dataclass(frozen=True)
class Leg:
    """One piece of the path, as the planner hands it to the autopilot."""

    start_ned_m: Vector3
    end_ned_m: Vector3  # hold legs: the pose to hold (start == end)
    heading_rad: float  # HOLD: heading to keep; ALONG_LINE: the line's direction
    heading_policy: HeadingPolicy
    kind: LegKind
    speed_m_s: float = 0.0  # along-track speed (0 for hold legs)

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_ned_m", as_vector3(self.start_ned_m))
        object.__setattr__(self, "end_ned_m", as_vector3(self.end_ned_m))
        object.__setattr__(self, "heading_rad", wrap_angle(float(self.heading_rad)))
        object.__setattr__(self, "heading_policy", HeadingPolicy(self.heading_policy))
        object.__setattr__(self, "kind", LegKind(self.kind))

    @property
    def length_m(self) -> float:
        """Horizontal length [m]."""
        return math.hypot(self.end_ned_m[0] - self.start_ned_m[0],
                          self.end_ned_m[1] - self.start_ned_m[1])

    @property
    def is_hold(self) -> bool:
        return self.kind.is_hold


@dataclass(frozen=True)
class Rectangle:
    """An oriented rectangle on the level plane (the centre's depth is carried along)."""

    center_ned_m: Vector3
    length_m: float  # side along heading_rad
    width_m: float  # side across heading_rad
    heading_rad: float  # direction of the `length` side, from north clockwise

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_ned_m", as_vector3(self.center_ned_m))
        for name in ("length_m", "width_m", "heading_rad"):
            value = float(getattr(self, name))
            if not math.isfinite(value):
                raise ValueError(f"Rectangle.{name} must be finite, got {value}")
            object.__setattr__(self, name, value)
        if self.length_m <= 0.0 or self.width_m <= 0.0:
            raise ValueError(f"Rectangle sides must be > 0, got {self.length_m} x {self.width_m}")

    @property
    def area_m2(self) -> float:
        return self.length_m * self.width_m

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """(along, across) unit vectors in (north, east)."""
        return heading_axes(self.heading_rad)

    @property
    def long_side_heading_rad(self) -> float:
        """Direction of the long side (the heading itself when the sides are equal)."""
        if self.length_m >= self.width_m:
            return self.heading_rad
        return wrap_angle(self.heading_rad + math.pi / 2.0)

    @property
    def half_diagonal_m(self) -> float:
        return 0.5 * math.hypot(self.length_m, self.width_m)

    def to_local(self, points_ned_m) -> np.ndarray:
        """Points (..., >=2) NED -> (..., 2) (along, across) from the centre [m]."""
        p = np.asarray(points_ned_m, dtype=float)[..., :2] - np.asarray(self.center_ned_m[:2])
        along, across = self.axes
        return np.stack([p @ along, p @ across], axis=-1)

    def to_ned(self, local_m, depth_m: float | None = None) -> np.ndarray:
        """Local (..., 2) (along, across) -> NED (..., 3); depth defaults to the centre's."""
        q = np.asarray(local_m, dtype=float)
        along, across = self.axes
        ne = (np.asarray(self.center_ned_m[:2]) + q[..., :1] * along + q[..., 1:2] * across)
        d = self.center_ned_m[2] if depth_m is None else depth_m
        return np.concatenate([ne, np.full(ne.shape[:-1] + (1,), float(d))], axis=-1)

    def contains(self, points_ned_m, tol_m: float = EPS_M):
        """Whether points (horizontally) lie in the rectangle, edges included within tol_m;
        a bool for one point, an array for (..., >=2)."""
        q = self.to_local(points_ned_m)
        inside = ((np.abs(q[..., 0]) <= 0.5 * self.length_m + tol_m)
                  & (np.abs(q[..., 1]) <= 0.5 * self.width_m + tol_m))
        return bool(inside) if inside.ndim == 0 else inside

    def corners_ned(self) -> np.ndarray:
        """(4, 3) corners, clockwise seen from above: front-port, front-starboard,
        rear-starboard, rear-port; depth of the centre."""
        a, w = 0.5 * self.length_m, 0.5 * self.width_m
        return self.to_ned(np.array([[a, -w], [a, w], [-a, w], [-a, -w]]))


@dataclass(frozen=True)
class Footprint:
    """The camera's rectangle on the seabed, centred under the vehicle."""

    along_m: float  # extent along the vehicle's heading
    across_m: float  # extent across it


@dataclass(frozen=True)
class Camera:
    """A downward-looking camera: full fields of view along and across the vehicle."""

    fov_along_deg: float
    fov_across_deg: float

    def __post_init__(self) -> None:
        for name in ("fov_along_deg", "fov_across_deg"):
            value = float(getattr(self, name))
            if not 0.0 < value < 180.0:
                raise ValueError(f"Camera.{name} must be in (0, 180) deg, got {value}")

    def footprint(self, altitude_m: float) -> Footprint:
        return Footprint(footprint_size_m(self.fov_along_deg, altitude_m),
                         footprint_size_m(self.fov_across_deg, altitude_m))


def footprint_size_m(fov_deg: float, altitude_m: float) -> float:
    """Seabed extent seen over a full field of view from an altitude: 2 h tan(fov / 2) [m]."""
    if altitude_m <= 0.0:
        raise ValueError(f"altitude must be > 0, got {altitude_m} m")
    return 2.0 * altitude_m * math.tan(math.radians(fov_deg) / 2.0)


def camera_footprint(camera: Camera, altitude_m: float | None = None, *,
                     depth_m: float | None = None,
                     seabed_depth_m: float | None = None) -> Footprint:
    """The footprint from the altitude, or from depth and seabed depth (altitude = their
    difference)."""
    if altitude_m is None:
        if depth_m is None or seabed_depth_m is None:
            raise ValueError("give altitude_m, or depth_m and seabed_depth_m")
        altitude_m = seabed_depth_m - depth_m
    return camera.footprint(altitude_m)


def lane_spacing_m(footprint_width_m: float, overlap: float) -> float:
    """Largest spacing of adjacent lanes whose footprints (width across the lanes) overlap by
    the fraction `overlap`: width * (1 - overlap) [m]."""
    if footprint_width_m <= 0.0:
        raise ValueError(f"footprint width must be > 0, got {footprint_width_m}")
    if not 0.0 <= overlap < 1.0:
        raise ValueError(f"overlap must be in [0, 1), got {overlap}")
    return footprint_width_m * (1.0 - overlap)


def lane_offsets_m(extent_m: float, footprint_width_m: float, overlap: float) -> np.ndarray:
    """Across-lane offsets from the centre of lanes covering an extent: the first and last lane
    inset by half a footprint (the footprint reaches the edges, the track stays inside), as few
    lanes as keep the spacing <= footprint * (1 - overlap), spread evenly. One centred lane when
    the footprint spans the whole extent."""
    spacing = lane_spacing_m(footprint_width_m, overlap)
    span = extent_m - footprint_width_m
    if span <= EPS_M:
        return np.zeros(1)
    count = int(math.ceil(span / spacing - 1e-9)) + 1
    return np.linspace(-0.5 * span, 0.5 * span, count)


@dataclass(frozen=True)
class Lanes:
    """Lawnmower lanes in flight order (boustrophedon)."""

    lines: tuple[tuple[Vector3, Vector3], ...]  # (start, end) NED [m]
    axis_heading_rad: float  # direction of the lanes' axis (the rectangle's long side)
    step_heading_rad: float  # direction from each lane to the next
    spacing_m: float  # distance between adjacent lanes (0 for one lane)
    offsets_m: tuple[float, ...]  # lane offsets from the centre along step_heading_rad
    headings_rad: tuple[float, ...]  # direction of flight of each lane (also if zero length)


def lawnmower_lanes(rectangle: Rectangle, footprint_width_m: float, overlap: float,
                    end_inset_m: float, depth_m: float,
                    start_near_ned_m: Vector3 | None = None) -> Lanes:
    """Lanes parallel to the rectangle's long side, offsets from `lane_offsets_m`, each lane
    inset by end_inset_m at both ends (zero length if the rectangle is shorter than twice
    that). Of the four ways to fly them (which side first, which way first) the one starting
    nearest start_near_ned_m is taken."""
    swap = rectangle.length_m < rectangle.width_m
    axis_heading = rectangle.long_side_heading_rad
    axis, across = heading_axes(axis_heading)  # across: 90 deg clockwise from the axis
    long_m, short_m = ((rectangle.width_m, rectangle.length_m) if swap
                       else (rectangle.length_m, rectangle.width_m))
    offsets = lane_offsets_m(short_m, footprint_width_m, overlap)
    half = max(0.5 * long_m - end_inset_m, 0.0)
    centre = np.asarray(rectangle.center_ned_m[:2])

    def variant(flip_side: bool, flip_direction: bool) -> list[tuple[np.ndarray, np.ndarray]]:
        ordered = offsets[::-1] if flip_side else offsets
        lines = []
        for k, offset in enumerate(ordered):
            sign = (-1.0 if flip_direction else 1.0) * (-1.0 if k % 2 else 1.0)
            base = centre + offset * across
            lines.append((base - sign * half * axis, base + sign * half * axis))
        return lines

    choices = [(False, False), (False, True), (True, False), (True, True)]
    if start_near_ned_m is None:
        flip_side, flip_direction = choices[0]
    else:
        near = np.asarray(start_near_ned_m[:2], dtype=float)
        distances = [float(np.linalg.norm(variant(*c)[0][0] - near)) for c in choices]
        flip_side, flip_direction = choices[int(np.argmin(distances))]  # first of equals
    lines2d = variant(flip_side, flip_direction)
    step_heading = wrap_angle(axis_heading + math.pi / 2.0 + (math.pi if flip_side else 0.0))
    ordered = offsets[::-1] if flip_side else offsets
    d = float(depth_m)
    lines = tuple(((float(s[0]), float(s[1]), d), (float(e[0]), float(e[1]), d))
                  for s, e in lines2d)
    spacing = float(offsets[1] - offsets[0]) if len(offsets) > 1 else 0.0
    signed = tuple(float(o) * (-1.0 if flip_side else 1.0) for o in ordered)
    headings = tuple(  # zero-length lanes all keep the first lane's direction
        wrap_angle(axis_heading + (math.pi if (half > 0.0 and k % 2 == 1) != flip_direction
                                   else 0.0))
        for k in range(len(lines)))
    return Lanes(lines, axis_heading, step_heading, spacing, signed, headings)


def footprint_on_lanes(footprint: Footprint, policy: LanePolicy) -> tuple[float, float]:
    """(extent across the lanes, extent along them) of the footprint under a lane policy:
    the bow points along the lanes when turning on the spot, across them when swaying."""
    if LanePolicy(policy) == LanePolicy.TURN_ON_SPOT:
        return footprint.across_m, footprint.along_m
    return footprint.along_m, footprint.across_m


def mapping_lanes(rectangle: Rectangle, footprint: Footprint, overlap: float,
                  policy: LanePolicy, depth_m: float,
                  start_near_ned_m: Vector3 | None = None) -> Lanes:
    """The camera lanes of a rectangle: spaced by the footprint across the lanes, each end
    inset by half the footprint along them."""
    across_lanes_m, along_lanes_m = footprint_on_lanes(footprint, policy)
    return lawnmower_lanes(rectangle, across_lanes_m, overlap, 0.5 * along_lanes_m, depth_m,
                           start_near_ned_m)


def lawnmower_legs(rectangle: Rectangle, footprint: Footprint, overlap: float,
                   policy: LanePolicy, depth_m: float, speed_m_s: float,
                   start_near_ned_m: Vector3 | None = None) -> list[Leg]:
    """Legs that map a rectangle with the camera, starting with a turn (hold at the first
    lane's start, align to its heading). See the module docstring for the two policies."""
    policy = LanePolicy(policy)
    lanes = mapping_lanes(rectangle, footprint, overlap, policy, depth_m, start_near_ned_m)
    lines = lanes.lines
    legs: list[Leg] = []
    if policy == LanePolicy.SWAY_BETWEEN_LANES:
        psi = lanes.step_heading_rad  # bow towards the next lanes, the same for all legs
        legs.append(Leg(lines[0][0], lines[0][0], psi, HeadingPolicy.HOLD, LegKind.TURN))
        for k, (start, end) in enumerate(lines):
            legs.append(Leg(start, end, psi, HeadingPolicy.HOLD, LegKind.LANE, speed_m_s))
            if k + 1 < len(lines):
                legs.append(Leg(end, lines[k + 1][0], psi, HeadingPolicy.HOLD,
                                LegKind.TRANSFER, speed_m_s))
        return legs
    first = lanes.headings_rad[0]
    legs.append(Leg(lines[0][0], lines[0][0], first, HeadingPolicy.HOLD, LegKind.TURN))
    for k, (start, end) in enumerate(lines):
        psi = lanes.headings_rad[k]
        legs.append(Leg(start, end, psi, HeadingPolicy.ALONG_LINE, LegKind.LANE, speed_m_s))
        if k + 1 < len(lines):
            back = lanes.headings_rad[k + 1]  # psi + 180 deg (psi for zero-length lanes)
            if abs(wrap_angle(back - psi)) > 1e-12:
                legs.append(Leg(end, end, back, HeadingPolicy.HOLD, LegKind.TURN))
            legs.append(Leg(end, lines[k + 1][0], back, HeadingPolicy.HOLD, LegKind.TRANSFER,
                            speed_m_s))
    return legs
