"""Pure core of the navigation UDP bridge (no sockets, no LCM): the datagram format, its parser
and formatter, and the conversion to the fields of auv.nav_t.

Datagram format: one ASCII line of comma-separated values per UDP datagram (an optional
trailing LF or CRLF is allowed; at most 1024 bytes):

    NAV,<t_s>,<north_m>,<east_m>,<depth_m>,<heading_deg>,<altitude_m>,<u_m_s>,<v_m_s>,<w_m_s>,<roll_deg>,<pitch_deg>,<p_deg_s>,<q_deg_s>,<r_deg_s>

| # | field | unit | nav_t field | validity bit |
|---|---|---|---|---|
| 0 | `NAV` | literal tag | | |
| 1 | t_s | s since the sender started (required) | utime = round(t_s * 1e6) | |
| 2, 3 | north_m, east_m | m, local NED | position_ned[0..1] | VALID_POSITION (both or neither) |
| 4 | depth_m | m, positive down | depth, position_ned[2] | VALID_DEPTH |
| 5 | heading_deg | deg, any value (wrapped to (-180, 180]) | rpy[2] [rad] | VALID_ATTITUDE |
| 6 | altitude_m | m above the seabed, >= 0 | altitude | VALID_ALTITUDE |
| 7-9 | u_m_s, v_m_s, w_m_s | m/s, body FRD (DVL) | velocity_body | VALID_VELOCITY (all three or none) |
| 10, 11 | roll_deg, pitch_deg | deg, roll in [-180, 180], pitch in [-90, 90] | rpy[0..1] [rad] | (with heading) |
| 12-14 | p_deg_s, q_deg_s, r_deg_s | deg/s, body FRD | angular_velocity_body [rad/s] | VALID_ANGULAR_VELOCITY (all three or none) |

A field may be empty (absent) and trailing fields may be left out; only t_s is required. A
validity bit is set only when its fields are present; absent fields are 0 in nav_t. Roll and pitch
(both or neither) need the heading: VALID_ATTITUDE vouches for the heading, and roll and pitch are
0 unless sent (a torpedo hull is passively level; the thesis's Gavia link sent heading only).
Position is local north/east in metres from the sender's origin. A sender with latitude/longitude
sends them instead, tag `NAVLL`, the same fields with latitude and longitude in place of north and
east:

    NAVLL,<t_s>,<latitude_deg>,<longitude_deg>,<depth_m>,<heading_deg>,...   (fields 5-14 as NAV)

| # | field | unit | nav_t field | validity bit |
|---|---|---|---|---|
| 2, 3 | latitude_deg, longitude_deg | deg, WGS 84, [-90, 90] and [-180, 180] | position_ned[0..1], north and east of the bridge's origin | VALID_POSITION (both or neither) |

The bridge converts them about its origin (the scenario's `mission.origin`, given to the bridge)
with pymap3d's `geodetic2ned` (the local tangent plane at the origin, on the ellipsoid: the depth
comes from the depth field, not from the conversion); without an origin a NAVLL datagram with a
position is invalid. Numbers are decimal (Python float syntax, e.g. `12`, `-0.5`, `1e-3`).

Examples (full, and the thesis's Gavia link: depth and heading only):

    NAV,12.5,3.2,-1.05,2.0,87.5,8.1,0.12,-0.02,0.0,1.5,-2.0,0.1,-0.3,4.5
    NAV,12.5,,,2.0,87.5

Time: t_s is the link's own clock in seconds since it started (the bus's simulation-time
semantics: utime counts from the start of the run, not the wall clock). A datagram whose t_s is
not later than the last one accepted is dropped (UDP may reorder or duplicate), so a sender that
restarts its clock needs the bridge restarted too.

Rejections: a datagram that does not follow the syntax (not ASCII, wrong tag, too many fields,
not a number, half a field group, roll/pitch without heading) is *malformed*; one that parses but
carries NaN/Inf, a value out of range or an old time is *invalid*. Both are counted and dropped.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from enum import Enum
from typing import Optional

from auvbus.angles import wrap_angle
from auvbus.contract import (VALID_ALTITUDE, VALID_ANGULAR_VELOCITY, VALID_ATTITUDE, VALID_DEPTH, VALID_POSITION,
                             VALID_VELOCITY)

TAG = "NAV"
TAG_LAT_LON = "NAVLL"
MAX_DATAGRAM_BYTES = 1024
FIELD_NAMES = ("t_s", "north_m", "east_m", "depth_m", "heading_deg", "altitude_m", "u_m_s", "v_m_s", "w_m_s",
               "roll_deg", "pitch_deg", "p_deg_s", "q_deg_s", "r_deg_s")
FIELD_NAMES_LAT_LON = ("t_s", "latitude_deg", "longitude_deg") + FIELD_NAMES[3:]
MAX_ABS_POSITION_M = 1.0e7
MAX_ABS_DEPTH_M = 1.2e4
MAX_ABS_SPEED_M_S = 100.0
MAX_ABS_RATE_DEG_S = 3600.0
MAX_T_S = 9.2e12  # keeps utime inside int64

_GROUPS = (("north_m", "east_m"), ("latitude_deg", "longitude_deg"), ("u_m_s", "v_m_s", "w_m_s"),
           ("roll_deg", "pitch_deg"), ("p_deg_s", "q_deg_s", "r_deg_s"))


class Rejection(Enum):
    MALFORMED = "malformed"   # does not follow the syntax
    INVALID = "invalid"       # parses, but NaN/Inf, out of range, or not newer than the last one


class DatagramError(ValueError):
    def __init__(self, kind: Rejection, reason: str) -> None:
        super().__init__(f"{kind.value}: {reason}")
        self.kind = kind
        self.reason = reason


@dataclass(frozen=True)
class NavDatagram:
    """One datagram; None = field absent."""
    t_s: float
    north_m: Optional[float] = None
    east_m: Optional[float] = None
    depth_m: Optional[float] = None
    heading_deg: Optional[float] = None
    altitude_m: Optional[float] = None
    u_m_s: Optional[float] = None
    v_m_s: Optional[float] = None
    w_m_s: Optional[float] = None
    roll_deg: Optional[float] = None
    pitch_deg: Optional[float] = None
    p_deg_s: Optional[float] = None
    q_deg_s: Optional[float] = None
    r_deg_s: Optional[float] = None
    latitude_deg: Optional[float] = None    # a NAVLL datagram's position (then north_m, east_m are None)
    longitude_deg: Optional[float] = None


@dataclass(frozen=True)
class GeoOrigin:
    """Where the bus's NED (0, 0) is on the globe: latitude and longitude [deg], WGS 84."""
    latitude_deg: float
    longitude_deg: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.latitude_deg) and -90.0 <= self.latitude_deg <= 90.0):
            raise ValueError(f"origin latitude {self.latitude_deg!r}: expected degrees in [-90, 90]")
        if not (math.isfinite(self.longitude_deg) and -180.0 <= self.longitude_deg <= 180.0):
            raise ValueError(f"origin longitude {self.longitude_deg!r}: expected degrees in [-180, 180]")

    def north_east(self, latitude_deg: float, longitude_deg: float) -> tuple[float, float]:
        """North and east [m] of a point on the ellipsoid, in the tangent plane at the origin (pymap3d)."""
        import pymap3d

        n, e, _d = pymap3d.geodetic2ned(latitude_deg, longitude_deg, 0.0, self.latitude_deg, self.longitude_deg, 0.0)
        return float(n), float(e)


@dataclass(frozen=True)
class NavFields:
    """The fields of auv.nav_t (SI units, radians), ready to copy into the message."""
    utime: int
    valid: int
    position_ned: tuple[float, float, float]
    depth: float
    altitude: float
    rpy: tuple[float, float, float]
    velocity_body: tuple[float, float, float]
    angular_velocity_body: tuple[float, float, float]


def _malformed(reason: str) -> DatagramError:
    return DatagramError(Rejection.MALFORMED, reason)


def _invalid(reason: str) -> DatagramError:
    return DatagramError(Rejection.INVALID, reason)


def _number(text: str, name: str) -> Optional[float]:
    text = text.strip()
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        raise _malformed(f"{name} is not a number: {text!r}") from None


def parse_datagram(data: bytes | str) -> NavDatagram:
    """Datagram -> NavDatagram; raises DatagramError (kind MALFORMED or INVALID)."""
    if isinstance(data, bytes):
        if len(data) > MAX_DATAGRAM_BYTES:
            raise _malformed(f"longer than {MAX_DATAGRAM_BYTES} bytes")
        try:
            text = data.decode("ascii")
        except UnicodeDecodeError:
            raise _malformed("not ASCII") from None
    else:
        text = data
        if not text.isascii():
            raise _malformed("not ASCII")
    if text.endswith("\r\n"):
        text = text[:-2]
    elif text.endswith("\n"):
        text = text[:-1]
    if "\n" in text or "\r" in text:
        raise _malformed("more than one line")
    parts = text.split(",")
    tag = parts[0].strip()
    if tag not in (TAG, TAG_LAT_LON):
        raise _malformed(f"does not start with {TAG} or {TAG_LAT_LON}")
    names = FIELD_NAMES if tag == TAG else FIELD_NAMES_LAT_LON
    values = parts[1:]
    if not values:
        raise _malformed("no time")
    if len(values) > len(names):
        raise _malformed(f"{len(values)} fields after the tag, at most {len(names)}")
    parsed = {name: _number(text, name) for name, text in zip(names, values)}
    if parsed["t_s"] is None:
        raise _malformed("t_s is required")
    for group in _GROUPS:
        present = [parsed.get(n) is not None for n in group]
        if any(present) and not all(present):
            raise _malformed(f"{', '.join(group)}: give all or none")
    if parsed.get("roll_deg") is not None and parsed.get("heading_deg") is None:
        raise _malformed("roll and pitch without heading")
    d = NavDatagram(**parsed)  # type: ignore[arg-type]
    check_ranges(d)
    return d


def check_ranges(d: NavDatagram) -> None:
    """Raises DatagramError(INVALID) for NaN/Inf or an out-of-range value."""
    for f in fields(d):
        v = getattr(d, f.name)
        if v is not None and not math.isfinite(v):
            raise _invalid(f"{f.name} is not finite")
    limits = {"t_s": (0.0, MAX_T_S), "north_m": (-MAX_ABS_POSITION_M, MAX_ABS_POSITION_M),
              "east_m": (-MAX_ABS_POSITION_M, MAX_ABS_POSITION_M), "depth_m": (-MAX_ABS_DEPTH_M, MAX_ABS_DEPTH_M),
              "heading_deg": (-1.0e6, 1.0e6), "altitude_m": (0.0, MAX_ABS_DEPTH_M),
              "latitude_deg": (-90.0, 90.0), "longitude_deg": (-180.0, 180.0),
              "roll_deg": (-180.0, 180.0), "pitch_deg": (-90.0, 90.0)}
    for name in ("u_m_s", "v_m_s", "w_m_s"):
        limits[name] = (-MAX_ABS_SPEED_M_S, MAX_ABS_SPEED_M_S)
    for name in ("p_deg_s", "q_deg_s", "r_deg_s"):
        limits[name] = (-MAX_ABS_RATE_DEG_S, MAX_ABS_RATE_DEG_S)
    for name, (lo, hi) in limits.items():
        v = getattr(d, name)
        if v is not None and not lo <= v <= hi:
            raise _invalid(f"{name} = {v!r} outside [{lo:g}, {hi:g}]")


def format_datagram(d: NavDatagram) -> str:
    """NavDatagram -> its datagram text (with LF); absent fields empty, trailing ones left out.
    Floats are written with repr, so parse_datagram(format_datagram(d)) == d exactly."""
    lat_lon = d.latitude_deg is not None or d.longitude_deg is not None
    values = [getattr(d, name) for name in (FIELD_NAMES_LAT_LON if lat_lon else FIELD_NAMES)]
    while values and values[-1] is None:
        values.pop()
    tag = TAG_LAT_LON if lat_lon else TAG
    return ",".join([tag] + ["" if v is None else repr(float(v)) for v in values]) + "\n"


def to_nav_fields(d: NavDatagram, origin: Optional[GeoOrigin] = None) -> NavFields:
    """NavDatagram -> nav_t fields: SI units, radians, validity bits for the fields present; a
    latitude/longitude converted about `origin` (DatagramError INVALID without one)."""
    valid = 0
    north = east = down = depth = altitude = 0.0
    rpy = (0.0, 0.0, 0.0)
    vel = (0.0, 0.0, 0.0)
    rates = (0.0, 0.0, 0.0)
    if d.north_m is not None and d.east_m is not None:
        valid |= VALID_POSITION
        north, east = d.north_m, d.east_m
    elif d.latitude_deg is not None and d.longitude_deg is not None:
        if origin is None:
            raise _invalid("latitude/longitude, but the bridge has no origin to convert them about")
        valid |= VALID_POSITION
        north, east = origin.north_east(d.latitude_deg, d.longitude_deg)
        if abs(north) > MAX_ABS_POSITION_M or abs(east) > MAX_ABS_POSITION_M:
            raise _invalid(f"latitude/longitude {MAX_ABS_POSITION_M:g} m or more from the origin")
    if d.depth_m is not None:
        valid |= VALID_DEPTH
        depth = down = d.depth_m
    if d.altitude_m is not None:
        valid |= VALID_ALTITUDE
        altitude = d.altitude_m
    if d.heading_deg is not None:
        valid |= VALID_ATTITUDE
        roll = math.radians(d.roll_deg) if d.roll_deg is not None else 0.0
        pitch = math.radians(d.pitch_deg) if d.pitch_deg is not None else 0.0
        rpy = (roll, pitch, wrap_angle(math.radians(d.heading_deg)))
    if d.u_m_s is not None and d.v_m_s is not None and d.w_m_s is not None:
        valid |= VALID_VELOCITY
        vel = (d.u_m_s, d.v_m_s, d.w_m_s)
    if d.p_deg_s is not None and d.q_deg_s is not None and d.r_deg_s is not None:
        valid |= VALID_ANGULAR_VELOCITY
        rates = (math.radians(d.p_deg_s), math.radians(d.q_deg_s), math.radians(d.r_deg_s))
    return NavFields(utime=int(round(d.t_s * 1e6)), valid=valid, position_ned=(north, east, down), depth=depth,
                     altitude=altitude, rpy=rpy, velocity_body=vel, angular_velocity_body=rates)


@dataclass
class NavCounters:
    received: int = 0
    accepted: int = 0
    malformed: int = 0
    invalid: int = 0   # includes out_of_order
    out_of_order: int = 0


class NavBridgeCore:
    """Datagram bytes -> NavFields to publish, or None (counted); enforces increasing time."""

    def __init__(self, origin: Optional[GeoOrigin] = None) -> None:
        self.origin = origin   # for NAVLL datagrams
        self.counters = NavCounters()
        self.last_utime = -1
        self.last_error: Optional[DatagramError] = None

    def offer(self, data: bytes) -> Optional[NavFields]:
        self.counters.received += 1
        try:
            out = to_nav_fields(parse_datagram(data), self.origin)
        except DatagramError as e:
            self.last_error = e
            if e.kind is Rejection.MALFORMED:
                self.counters.malformed += 1
            else:
                self.counters.invalid += 1
            return None
        if out.utime <= self.last_utime:
            self.last_error = _invalid(f"time {out.utime} us not after the last accepted {self.last_utime} us")
            self.counters.invalid += 1
            self.counters.out_of_order += 1
            return None
        self.counters.accepted += 1
        self.last_utime = out.utime
        return out
