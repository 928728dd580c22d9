"""The links' configs (links/nav_udp/config.py, links/thruster_serial/config.py): from options, a
JSON file, or both (an option wins); a bad file is refused naming the file, the key and what was
expected."""
from __future__ import annotations

import json
import socket

import pytest

from auvbus.configfile import ConfigError, ConfigFile
from links.nav_udp.config import nav_udp_config
from links.thruster_serial.config import thruster_serial_config

NONE_GIVEN = {"port": None, "baud": None, "map": None, "ignore": None, "rate_hz": None, "stale_s": None,
              "keepalive_s": None, "open_delay_s": None, "name": None}


def _file(tmp_path, data: dict) -> ConfigFile:
    path = tmp_path / "link.json"
    path.write_text(json.dumps(data))
    return ConfigFile.read(str(path))


def test_the_nav_link_listens_where_its_file_says_unless_an_option_says_otherwise(tmp_path):
    assert nav_udp_config(None).address == ("127.0.0.1", 9870)  # this host only, by default
    c = nav_udp_config(_file(tmp_path, {"listen": "[::1]:9999", "name": "plant"}))
    assert (c.family, c.address, c.name, c.label) == (socket.AF_INET6, ("::1", 9999), "plant", "[::1]:9999")
    c = nav_udp_config(_file(tmp_path, {"listen": "[::1]:9999", "name": "plant"}), "0.0.0.0:9870", None)
    assert (c.address, c.name) == (("0.0.0.0", 9870), "plant")


def test_a_bad_nav_link_file_is_refused_by_file_and_key(tmp_path):
    with pytest.raises(ConfigError, match=r"link.json: listen: expected HOST:PORT, got 'nohostport'"):
        nav_udp_config(_file(tmp_path, {"listen": "nohostport"}))
    with pytest.raises(ConfigError, match=r"link.json: the file: unknown key\(s\) port"):
        nav_udp_config(_file(tmp_path, {"port": 9870}))


def test_the_nav_link_takes_its_origin_from_the_file_or_the_option(tmp_path):
    assert nav_udp_config(None).origin is None   # no origin: NAVLL positions are refused
    c = nav_udp_config(_file(tmp_path, {"origin": "64.1466,-21.9426"}))
    assert (c.origin.latitude_deg, c.origin.longitude_deg) == (64.1466, -21.9426)
    c = nav_udp_config(_file(tmp_path, {"origin": "64.1466,-21.9426"}), origin="-33.9,18.4")  # the option wins
    assert (c.origin.latitude_deg, c.origin.longitude_deg) == (-33.9, 18.4)


def test_a_bad_nav_link_origin_is_refused_naming_the_file_key_or_option(tmp_path):
    with pytest.raises(ConfigError, match=r"link.json: origin: expected LAT,LON in degrees .*got '64.1,-200'"):
        nav_udp_config(_file(tmp_path, {"origin": "64.1,-200"}))
    with pytest.raises(ConfigError, match=r"link.json: origin: expected a string \"LAT,LON\" in degrees, got a list"):
        nav_udp_config(_file(tmp_path, {"origin": [64.1, -21.9]}))
    with pytest.raises(ValueError, match=r"argument --origin: expected LAT,LON in degrees .*got '91,0'"):
        nav_udp_config(None, origin="91,0")


def test_the_thruster_link_takes_its_file_and_the_options_given(tmp_path):
    f = _file(tmp_path, {"port": "loop://", "map": {"sway_fore": 1, "sway_aft": 2}, "ignore": ["stern"],
                         "rate_hz": 50})
    c = thruster_serial_config(f, dict(NONE_GIVEN, rate_hz=10.0))
    assert (c.port, c.channels, c.ignore, c.rate_hz, c.baud, c.stale_s) == \
        ("loop://", {"sway_fore": 1, "sway_aft": 2}, ("stern",), 10.0, 115200, 0.5)


def test_a_bad_thruster_link_file_is_refused_by_file_and_key(tmp_path):
    with pytest.raises(ConfigError, match=r"link.json: map: expected an object of channel numbers 0-255"):
        thruster_serial_config(_file(tmp_path, {"port": "loop://", "map": {"a": 300}}), NONE_GIVEN)
    with pytest.raises(ConfigError, match=r"link.json: stale_s: expected a number > 0"):
        thruster_serial_config(_file(tmp_path, {"port": "loop://", "map": {"a": 1}, "stale_s": 0}), NONE_GIVEN)
    with pytest.raises(ValueError, match=r"--port not given \(on the command line nor in .*link.json\)"):
        thruster_serial_config(_file(tmp_path, {"map": {"a": 1}}), NONE_GIVEN)
