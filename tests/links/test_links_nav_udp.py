"""The navigation UDP bridge end to end: datagrams from a loopback UDP sender in, auv.nav_t on
AUV_NAV out, on a private network namespace (udp_probe.py)."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from auv import nav_t

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]


@pytest.fixture(scope="module")
def probe(tmp_path_factory):
    out = tmp_path_factory.mktemp("udp") / "udp.json"
    subprocess.run([sys.executable, str(HERE / "udp_probe.py"), str(out)], check=True, timeout=120, cwd=REPO)
    return json.loads(out.read_text())


def test_bridge_starts_and_stops(probe):
    assert probe["started"], probe["stderr"]
    assert probe["rc"] == 0, probe["stderr"]


def test_nav_fields_and_validity_bits(probe):
    navs = probe["navs"]
    assert len(navs) == probe["expected_accepted"] == 4, probe["stderr"]
    full, gavia, pos, lat_lon = navs
    # every field: NAV,1.5,10.0,-2.5,3.25,270,4.5,0.1,-0.2,0.05,1.0,-2.0,0.5,-0.5,10
    assert full["utime"] == 1_500_000
    assert full["valid"] == 63
    assert full["position_ned"] == [10.0, -2.5, 3.25] and full["depth"] == 3.25 and full["altitude"] == 4.5
    assert full["rpy"] == pytest.approx([math.radians(1.0), math.radians(-2.0), -math.pi / 2])
    assert full["velocity_body"] == [0.1, -0.2, 0.05]
    assert full["angular_velocity_body"] == pytest.approx([math.radians(0.5), math.radians(-0.5), math.radians(10)])
    # depth and heading only: NAV,2.0,,,1.0,45
    assert gavia["utime"] == 2_000_000
    assert gavia["valid"] == nav_t.VALID_DEPTH | nav_t.VALID_ATTITUDE
    assert gavia["depth"] == 1.0 and gavia["position_ned"] == [0.0, 0.0, 1.0]
    assert gavia["rpy"] == pytest.approx([0.0, 0.0, math.pi / 4])
    # position only: NAV,4.0,7.5,-1.25
    assert pos["utime"] == 4_000_000
    assert pos["valid"] == nav_t.VALID_POSITION
    assert pos["position_ned"][:2] == [7.5, -1.25]
    # NAVLL,5.0,<64.1466 + 1e-4>,<-21.9426 + 1e-4>,2.0,90 about --origin 64.1466,-21.9426: on WGS 84
    # (a = 6378137 m, e^2 = 6.69437999014e-3) 1e-4 deg of latitude is M dphi north and of longitude
    # N cos(phi) dlambda east, M = a (1 - e^2) / W^3 the meridian's and N = a / W the prime
    # vertical's radius of curvature, W = sqrt(1 - e^2 sin^2 phi); the tangent plane differs from
    # these arcs by (11 m)^3 / R^2, far below a millimetre
    a, e2, phi, step = 6378137.0, 6.69437999014e-3, math.radians(64.1466), math.radians(1e-4)
    w = math.sqrt(1.0 - e2 * math.sin(phi) ** 2)
    assert lat_lon["utime"] == 5_000_000
    assert lat_lon["valid"] == nav_t.VALID_POSITION | nav_t.VALID_DEPTH | nav_t.VALID_ATTITUDE
    assert lat_lon["position_ned"][0] == pytest.approx(a * (1.0 - e2) / w ** 3 * step, abs=1e-3)
    assert lat_lon["position_ned"][1] == pytest.approx(a / w * math.cos(phi) * step, abs=1e-3)
    assert lat_lon["depth"] == 2.0 and lat_lon["position_ned"][2] == 2.0  # the depth field's, not the conversion's


def test_malformed_and_invalid_are_counted_and_dropped(probe):
    hbs = probe["heartbeats"]
    assert hbs, "no heartbeat"
    last = hbs[-1]
    assert last["state"] == 2  # STATE_DONE
    assert last["received"] == probe["sent"]
    assert last["dropped"] == probe["expected_malformed"]
    assert last["invalid"] == probe["expected_invalid"]
    assert last["utime"] == 5_000_000
    assert "out_of_order=1" in last["status_text"]


def test_help_documents_the_format():
    out = subprocess.run([sys.executable, "-m", "links.nav_udp", "--help"], capture_output=True, text=True,
                         timeout=30, cwd=REPO, check=True).stdout
    assert "127.0.0.1:9870" in out and "NAV,<t_s>,<north_m>,<east_m>,<depth_m>,<heading_deg>" in out


@pytest.mark.parametrize("origin", ["64.1466", "95,-21.9", "64.1,-200", "north,east", "nan,1"])
def test_a_bad_origin_is_refused_before_anything_starts(origin):
    """Exit 2 naming the option and what it expects, before the socket or the bus (an in-process bus:
    a bridge that got past the check would bind a free port of loopback until the timeout)."""
    r = subprocess.run([sys.executable, "-m", "links.nav_udp", f"--origin={origin}", "--listen", "127.0.0.1:0",
                        "--lcm-url", "memq://"], capture_output=True, text=True, timeout=30, cwd=REPO)
    assert r.returncode == 2
    assert "argument --origin: expected LAT,LON in degrees" in r.stderr and repr(origin) in r.stderr, r.stderr


def test_bad_listen_address_is_rejected():
    r = subprocess.run([sys.executable, "-m", "links.nav_udp", "--listen", "nohostport"], capture_output=True,
                       text=True, timeout=30, cwd=REPO)
    assert r.returncode == 2
