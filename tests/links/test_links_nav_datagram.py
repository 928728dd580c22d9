"""Pure core of the navigation UDP bridge (links.nav_datagram): parse, format, nav_t fields."""
from __future__ import annotations

import math

import pytest

from auv import nav_t
from auvbus.angles import wrap_angle
from links.nav_datagram import (DatagramError, NavBridgeCore, NavDatagram, Rejection, format_datagram,
                                parse_datagram, to_nav_fields)

pytestmark = pytest.mark.unit  # a pure core: no process, no bus

FULL = "NAV,12.5,3.2,-1.05,2.0,87.5,8.1,0.12,-0.02,0.0,1.5,-2.0,0.1,-0.3,4.5\n"


def test_parse_full():
    d = parse_datagram(FULL.encode())
    assert d == NavDatagram(12.5, 3.2, -1.05, 2.0, 87.5, 8.1, 0.12, -0.02, 0.0, 1.5, -2.0, 0.1, -0.3, 4.5)
    f = to_nav_fields(d)
    assert f.utime == 12_500_000
    assert f.valid == 63
    assert f.position_ned == (3.2, -1.05, 2.0) and f.depth == 2.0 and f.altitude == 8.1
    assert f.rpy == pytest.approx((math.radians(1.5), math.radians(-2.0), math.radians(87.5)))
    assert f.velocity_body == (0.12, -0.02, 0.0)
    assert f.angular_velocity_body == pytest.approx((math.radians(0.1), math.radians(-0.3), math.radians(4.5)))


@pytest.mark.parametrize("text, valid", [
    ("NAV,1", 0),
    ("NAV,1,,,2.0,87.5", nav_t.VALID_DEPTH | nav_t.VALID_ATTITUDE),   # the thesis's Gavia link
    ("NAV,1,3,4", nav_t.VALID_POSITION),
    ("NAV,1,,,,,5", nav_t.VALID_ALTITUDE),
    ("NAV,1,,,,,,1,2,3", nav_t.VALID_VELOCITY),
    ("NAV,1,,,,10,,,,,1,2", nav_t.VALID_ATTITUDE),
    ("NAV,1,,,,,,,,,,,1,2,3", nav_t.VALID_ANGULAR_VELOCITY),
    ("NAV,1,,,,,,,,,,,,,", 0),
    (" NAV , 1 , 3 , 4 \r\n", nav_t.VALID_POSITION),
])
def test_validity_only_for_fields_present(text, valid):
    f = to_nav_fields(parse_datagram(text))
    assert f.valid == valid
    if not valid & nav_t.VALID_POSITION:
        assert f.position_ned[:2] == (0.0, 0.0)
    if not valid & nav_t.VALID_ATTITUDE:
        assert f.rpy == (0.0, 0.0, 0.0)


def test_heading_only_leaves_roll_pitch_zero_and_wraps():
    f = to_nav_fields(parse_datagram("NAV,1,,,,270"))
    assert f.rpy[:2] == (0.0, 0.0)
    assert f.rpy[2] == pytest.approx(-math.pi / 2)
    assert to_nav_fields(parse_datagram("NAV,1,,,,180")).rpy[2] == math.pi
    assert to_nav_fields(parse_datagram("NAV,1,,,,-180")).rpy[2] == math.pi
    assert to_nav_fields(parse_datagram("NAV,1,,,,-540.5")).rpy[2] == pytest.approx(math.radians(179.5))


def test_wrap_angle_range():
    for k in range(-2000, 2001):
        a = wrap_angle(k * 0.01)
        assert -math.pi < a <= math.pi
        assert math.isclose(math.cos(a), math.cos(k * 0.01), abs_tol=1e-9)


def test_utime_rounds_to_microseconds():
    assert to_nav_fields(parse_datagram("NAV,0.0000015")).utime == 2
    assert to_nav_fields(parse_datagram("NAV,1e-6")).utime == 1
    assert to_nav_fields(parse_datagram("NAV,3600")).utime == 3_600_000_000


@pytest.mark.parametrize("d", [
    NavDatagram(0.0),
    NavDatagram(1.25, depth_m=3.0, heading_deg=-45.0),
    NavDatagram(0.1 + 0.2, north_m=1 / 3, east_m=-2 / 7, altitude_m=1e-7),
    parse_datagram(FULL),
    NavDatagram(5.0, u_m_s=0.1, v_m_s=0.2, w_m_s=0.3, p_deg_s=1.0, q_deg_s=2.0, r_deg_s=3.0),
])
def test_format_parse_round_trip(d):
    text = format_datagram(d)
    assert text.startswith("NAV,") and text.endswith("\n") and not text.endswith(",\n")
    assert parse_datagram(text) == d
    assert parse_datagram(text.encode("ascii")) == d


def test_format_examples():
    assert format_datagram(NavDatagram(12.5, depth_m=2.0, heading_deg=87.5)) == "NAV,12.5,,,2.0,87.5\n"
    assert format_datagram(NavDatagram(1.0)) == "NAV,1.0\n"


@pytest.mark.parametrize("data", [
    b"", b"garbage", b"NAV", b"NAV,", b"nav,1", b"NAV;1;2", b"NAV,abc", b"NAV,1,2", b"NAV,1,,3",
    b"NAV,1,1,2,3,4,5,6,7", b"NAV,1,,,,,,1", b"NAV,1,,,,,,,,,,,,1,2", b"NAV,1,,,,,,,,,1,2",  # roll/pitch w/o heading
    b"NAV,1,,,,10,,,,,1", b"NAV,1,2,3,4,5,6,7,8,9,10,11,12,13,14,15", b"NAV,1\nNAV,2", b"NAV,1,\xff",
    b"NAV,1,0x10,1", b"NAV,1,1 2,3", b"X" * 2000, "NAV,1,é,2",
])
def test_malformed(data):
    with pytest.raises(DatagramError) as e:
        parse_datagram(data)
    assert e.value.kind is Rejection.MALFORMED


@pytest.mark.parametrize("data", [
    b"NAV,nan", b"NAV,inf", b"NAV,-1", b"NAV,1,nan,2", b"NAV,1,,,inf", b"NAV,1,,,,-inf", b"NAV,1,,,,,-0.1",
    b"NAV,1,,,,10,,,,,181,0", b"NAV,1,,,,10,,,,,0,90.5", b"NAV,1,,,,,,101,0,0", b"NAV,1,,,,,,,,,,,0,0,5000",
    b"NAV,1,1e8,0", b"NAV,1e13",
])
def test_invalid(data):
    with pytest.raises(DatagramError) as e:
        parse_datagram(data)
    assert e.value.kind is Rejection.INVALID


def test_bridge_core_counts_and_orders():
    core = NavBridgeCore()
    assert core.offer(b"NAV,1,0,0") is not None
    assert core.offer(b"NAV,1,0,0") is None        # duplicate time
    assert core.offer(b"NAV,0.5,0,0") is None      # reordered
    assert core.offer(b"bogus") is None
    assert core.offer(b"NAV,2,nan,0") is None
    f = core.offer(b"NAV,2,,,1")
    assert f is not None and f.utime == 2_000_000 and f.valid == nav_t.VALID_DEPTH
    c = core.counters
    assert (c.received, c.accepted, c.malformed, c.invalid, c.out_of_order) == (6, 2, 1, 3, 2)
    assert core.last_utime == 2_000_000


# ----------------------------------------------------------------------------- latitude/longitude (NAVLL)

from links.nav_datagram import GeoOrigin  # noqa: E402

ORIGIN = GeoOrigin(64.1466, -21.9426)     # the demo's mission.origin (scenarios/poi_survey.yaml)
A_M, F = 6378137.0, 1.0 / 298.257223563  # WGS 84
E2 = F * (2.0 - F)


def lat_lon_of(north_m: float, east_m: float) -> tuple[float, float]:
    """The ellipsoid's closed form for small offsets about ORIGIN: dlat = n / M, dlon = e / (N cos lat)
    (first order; the largest term left out, n e tan(lat) / N, is 1.6 mm at 100 m x 50 m here)."""
    phi = math.radians(ORIGIN.latitude_deg)
    w = math.sqrt(1.0 - E2 * math.sin(phi) ** 2)
    m, n = A_M * (1.0 - E2) / w ** 3, A_M / w
    return (ORIGIN.latitude_deg + math.degrees(north_m / m),
            ORIGIN.longitude_deg + math.degrees(east_m / (n * math.cos(phi))))


def test_lat_lon_datagram_is_converted_about_the_origin():
    """A NAVLL datagram 100 m north and 50 m east of the origin gives that north and east (to 3 mm,
    the closed form's own error being 1.6 mm), with depth and heading as in a NAV datagram."""
    lat, lon = lat_lon_of(100.0, 50.0)
    d = parse_datagram(f"NAVLL,3.5,{lat!r},{lon!r},2.0,87.5\n".encode())
    assert (d.latitude_deg, d.longitude_deg, d.north_m, d.east_m) == (lat, lon, None, None)
    f = to_nav_fields(d, ORIGIN)
    assert f.valid == nav_t.VALID_POSITION | nav_t.VALID_DEPTH | nav_t.VALID_ATTITUDE
    assert f.position_ned[:2] == pytest.approx((100.0, 50.0), abs=3e-3)
    assert f.position_ned[2] == 2.0 and f.depth == 2.0
    assert f.rpy[2] == pytest.approx(math.radians(87.5))
    # the origin itself is NED (0, 0)
    o = to_nav_fields(parse_datagram(f"NAVLL,1,{ORIGIN.latitude_deg},{ORIGIN.longitude_deg}"), ORIGIN)
    assert o.position_ned[:2] == pytest.approx((0.0, 0.0), abs=1e-9)


def test_lat_lon_datagram_format_round_trip_and_refusals():
    d = NavDatagram(4.0, depth_m=1.0, latitude_deg=64.15, longitude_deg=-21.94)
    text = format_datagram(d)
    assert text.startswith("NAVLL,4.0,64.15,-21.94,1.0")
    assert parse_datagram(text) == d
    with pytest.raises(DatagramError) as e:
        parse_datagram("NAVLL,1,91.0,0.0")
    assert e.value.kind is Rejection.INVALID and "latitude_deg" in e.value.reason
    with pytest.raises(DatagramError) as e:
        parse_datagram("NAVLL,1,64.0")
    assert e.value.kind is Rejection.MALFORMED and "latitude_deg, longitude_deg" in e.value.reason
    with pytest.raises(DatagramError) as e:                 # no origin to convert about
        to_nav_fields(parse_datagram("NAVLL,1,64.0,-21.9"))
    assert e.value.kind is Rejection.INVALID and "origin" in e.value.reason
    # without a position a NAVLL datagram needs no origin
    assert to_nav_fields(parse_datagram("NAVLL,1,,,2.0")).valid == nav_t.VALID_DEPTH
    with pytest.raises(ValueError, match="latitude"):
        GeoOrigin(-95.0, 0.0)


def test_bridge_core_counts_lat_lon_datagrams():
    lat, lon = lat_lon_of(-20.0, 10.0)
    with_origin, without = NavBridgeCore(ORIGIN), NavBridgeCore()
    data = f"NAVLL,1.0,{lat!r},{lon!r},3.0".encode()
    out = with_origin.offer(data)
    assert out is not None and out.position_ned[:2] == pytest.approx((-20.0, 10.0), abs=3e-3)
    assert with_origin.counters.accepted == 1
    assert without.offer(data) is None and without.counters.invalid == 1
