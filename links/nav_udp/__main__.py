"""nav_udp: thin main of the navigation UDP bridge (the thesis's "Gavia link", Helgason 2012
sec. 4.2.2: the vehicle's depth, heading and position sent to the autopilot).

    python -m links.nav_udp [--listen 127.0.0.1:9870] [--origin LAT,LON] [--config FILE]

Receives one navigation datagram per UDP packet and publishes it as auv.nav_t on AUV_NAV, with
a validity bit set only for the fields present; AUV_HEARTBEAT (name --name) once a second with
received / dropped (malformed) / invalid (NaN/Inf, out of range, old time) counters.

Datagram format (ASCII, one line, optional trailing LF; full description in links.nav_datagram
and links/README.md):

    NAV,<t_s>,<north_m>,<east_m>,<depth_m>,<heading_deg>,<altitude_m>,<u_m_s>,<v_m_s>,<w_m_s>,<roll_deg>,<pitch_deg>,<p_deg_s>,<q_deg_s>,<r_deg_s>

Only t_s is required; empty fields are absent and trailing ones may be left out. Groups go
together: north+east, u+v+w, roll+pitch (needs heading), p+q+r. Angles in degrees (heading
wrapped to (-180, 180]), converted to radians on the bus. Example (depth and heading only):

    NAV,12.5,,,2.0,87.5

A sender with latitude and longitude sends NAVLL datagrams, the same fields with latitude_deg and
longitude_deg in place of north_m and east_m; the bridge converts them about --origin LAT,LON (the
scenario's mission.origin) and refuses them as invalid without it:

    NAVLL,12.5,64.1466,-21.9426,2.0,87.5

utime = round(t_s * 1e6): t_s is the link's own time in seconds since it started (the bus's
simulation-time semantics), strictly increasing; an older or repeated time is dropped.
Binds 127.0.0.1 by default; give --listen 0.0.0.0:9870 to hear another host.
Exit status: 0 after SIGINT/SIGTERM, 2 bad arguments, 4 the address cannot be bound.
"""
from __future__ import annotations

import argparse
import socket
import sys
from pathlib import Path

from auvbus.cli import add_bus_arguments, bus_config
from auvbus.configfile import ConfigError, ConfigFile
from links.nav_udp.config import DEFAULT_LISTEN, DEFAULT_NAME, nav_udp_config


def build_parser() -> argparse.ArgumentParser:
    doc = __doc__ or ""
    parser = argparse.ArgumentParser(
        prog="python -m links.nav_udp",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Navigation UDP bridge: UDP navigation datagrams -> auv.nav_t on AUV_NAV.",
        epilog=doc[doc.index("Datagram format"):])
    parser.add_argument("--config", type=Path, metavar="FILE",
                        help="JSON config with the keys listen, name and origin (links/nav_udp/config.py); an option "
                             "given here wins over it")
    parser.add_argument("--listen", type=str, default=None, metavar="HOST:PORT",
                        help=f"UDP address to receive on (default {DEFAULT_LISTEN}: this host only)")
    parser.add_argument("--name", default=None, help=f"process name on AUV_HEARTBEAT (default {DEFAULT_NAME})")
    parser.add_argument("--origin", default=None, metavar="LAT,LON",
                        help="latitude and longitude [deg, WGS 84] of the bus's NED (0, 0), the scenario's "
                             "mission.origin: NAVLL datagrams' positions are converted about it (pymap3d); without "
                             "it a NAVLL datagram with a position is invalid")
    add_bus_arguments(parser, ticks=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        config = nav_udp_config(ConfigFile.read(str(args.config)) if args.config is not None else None,
                                args.listen, args.name, args.origin)
    except ConfigError as e:
        print(f"nav_udp: {e}", file=sys.stderr)
        return 2
    except ValueError as e:
        parser.error(str(e))
    sock = socket.socket(config.family, socket.SOCK_DGRAM)
    try:
        sock.bind(config.address)
    except OSError as e:
        print(f"{config.name}: cannot bind UDP {config.label}: {e}", file=sys.stderr)
        sock.close()
        return 4
    from links.nav_udp.node import NavUdpNode
    return NavUdpNode(config.name, bus_config(args), sock, config.label, origin=config.origin).run()


if __name__ == "__main__":
    sys.exit(main())
