"""The navigation UDP bridge's config (links.nav_udp): where it listens and the name it heartbeats
under. Given as options (`--listen`, `--name`) or as a JSON file (`--config FILE`), with keys:

    listen  "HOST:PORT" or "[V6HOST]:PORT" the UDP datagrams come to (default 127.0.0.1:9870:
            this host only)
    name    its name on AUV_HEARTBEAT (default nav_udp)
    origin  "LAT,LON": latitude and longitude [deg, WGS 84] of the bus's NED (0, 0), the scenario's
            `mission.origin`; NAVLL (latitude/longitude) datagrams are converted about it. Default
            none: a NAVLL datagram with a position is then invalid

An option given on the command line wins over the file. Reads nothing but this file: no scenario
schema, no launcher (a link is started by hand, beside a run that joins its bus).
"""
from __future__ import annotations

import socket
from dataclasses import dataclass
from typing import Optional

from auvbus.configfile import ConfigError, ConfigFile
from links.nav_datagram import GeoOrigin

DEFAULT_LISTEN = "127.0.0.1:9870"
DEFAULT_NAME = "nav_udp"


def parse_listen(text: str) -> tuple[int, tuple[str, int]]:
    """'HOST:PORT' or '[V6HOST]:PORT' -> (address family, (host, port)); ValueError otherwise."""
    host, sep, port_s = text.rpartition(":")
    if not sep or not host or not port_s.isdigit() or not 0 <= int(port_s) <= 65535:
        raise ValueError(f"expected HOST:PORT, got {text!r}")
    if host.startswith("[") and host.endswith("]"):
        return socket.AF_INET6, (host[1:-1], int(port_s))
    return socket.AF_INET, (host, int(port_s))


def parse_origin(text: str) -> GeoOrigin:
    """'LAT,LON' in degrees -> GeoOrigin; ValueError saying what was expected otherwise."""
    expected = "expected LAT,LON in degrees (latitude in [-90, 90], longitude in [-180, 180], e.g. 64.1466,-21.9426)"
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        lat, lon = float(parts[0]), float(parts[1])
        return GeoOrigin(lat, lon)
    except ValueError:
        raise ValueError(f"{expected}, got {text!r}") from None


@dataclass(frozen=True)
class NavUdpConfig:
    family: int                   # socket.AF_INET or AF_INET6
    address: tuple[str, int]      # (host, port) to bind
    name: str = DEFAULT_NAME
    origin: Optional[GeoOrigin] = None   # where NED (0, 0) is, for NAVLL datagrams

    @property
    def label(self) -> str:
        host, port = self.address
        return f"{host}:{port}" if self.family == socket.AF_INET else f"[{host}]:{port}"


def nav_udp_config(c: Optional[ConfigFile], listen: Optional[str] = None, name: Optional[str] = None,
                   origin: Optional[str] = None) -> NavUdpConfig:
    """The config from a file (or none) and the options given (None: not given; they win). A bad
    value of the file is a ConfigError naming the file and the key; a bad option a ValueError
    (its message says what was expected; the caller names the option)."""
    file_listen = c.str("listen", default=DEFAULT_LISTEN) if c is not None else DEFAULT_LISTEN
    file_name = c.str("name", default=DEFAULT_NAME) if c is not None else DEFAULT_NAME
    file_origin = c.raw("origin", None) if c is not None else None
    if file_origin is not None and not isinstance(file_origin, str):
        raise c.error("origin", 'a string "LAT,LON" in degrees', file_origin)
    if c is not None:
        c.done()

    def parsed(key: str, option: Optional[str], from_file: Optional[str], parse):
        text = option if option is not None else from_file
        try:
            return parse(text)
        except ValueError as e:
            if option is None and c is not None:
                raise ConfigError(f"{c.path}: {key}: {e}") from None
            raise ValueError(f"argument --{key}: {e}") from None
    family, address = parsed("listen", listen, file_listen, parse_listen)
    geo = parsed("origin", origin, file_origin, parse_origin) if (origin or file_origin) is not None else None
    return NavUdpConfig(family, address, name if name is not None else file_name, geo)
