"""The navigation UDP bridge's config (links.nav_udp): where it listens and the name it heartbeats
under. Given as options (`--listen`, `--name`) or as a JSON file (`--config FILE`), with keys:

    listen  "HOST:PORT" or "[V6HOST]:PORT" the UDP datagrams come to (default 127.0.0.1:9870:
            this host only)
    name    its name on AUV_HEARTBEAT (default nav_udp)

An option given on the command line wins over the file. Reads nothing but this file: no scenario
schema, no launcher (a link is started by hand, beside a run that joins its bus).
"""
from __future__ import annotations

import socket
from dataclasses import dataclass
from typing import Optional

from auvbus.configfile import ConfigError, ConfigFile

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


@dataclass(frozen=True)
class NavUdpConfig:
    family: int                   # socket.AF_INET or AF_INET6
    address: tuple[str, int]      # (host, port) to bind
    name: str = DEFAULT_NAME

    @property
    def label(self) -> str:
        host, port = self.address
        return f"{host}:{port}" if self.family == socket.AF_INET else f"[{host}]:{port}"


def nav_udp_config(c: Optional[ConfigFile], listen: Optional[str] = None, name: Optional[str] = None) -> NavUdpConfig:
    """The config from a file (or none) and the options given (None: not given; they win)."""
    file_listen = c.str("listen", default=DEFAULT_LISTEN) if c is not None else DEFAULT_LISTEN
    file_name = c.str("name", default=DEFAULT_NAME) if c is not None else DEFAULT_NAME
    if c is not None:
        c.done()
    text = listen if listen is not None else file_listen
    try:
        family, address = parse_listen(text)
    except ValueError as e:
        if listen is None and c is not None:
            raise ConfigError(f"{c.path}: listen: {e}") from None
        raise
    return NavUdpConfig(family, address, name if name is not None else file_name)
