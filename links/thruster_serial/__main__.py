"""thruster_serial: thin main of the thruster serial bridge (the thesis's "Arduino communicator",
Helgason 2012 sec. 4.2.2).

    python -m links.thruster_serial --port /dev/ttyUSB0 --baud 115200 \\
        --map sway_fore=1,sway_aft=2,heave_fore=3,heave_aft=4 --ignore stern [--rate-hz 20] [--stale-s 0.5]

Subscribes AUV_THRUSTER_CMD (auv.thruster_command_t) and writes servo angles to the serial port.

Conversion: command c in [-1, 1] -> servo angle 90 + 90 c, rounded (half away from 90) to an
integer in [0, 180]: 0 full backward, 90 stop, 180 full forward. Out-of-range commands are
clamped to [-1, 1] first (counted).

Serial line format: ASCII, one line per update, LF terminated, no checksum:

    T <ch>:<deg> <ch>:<deg> ...\\n

`T`, a space, then one `<ch>:<deg>` pair for EVERY mapped channel, in ascending channel order,
separated by single spaces; <ch> = channel number from --map (0-255), <deg> = integer 0-180
(no sign, no leading zeros). All-stop = 90 on every mapped channel. Example with
--map sway_fore=1,sway_aft=2,heave_fore=3,heave_aft=4, sway_fore at +0.5 and the others at 0:

    T 1:135 2:90 3:90 4:90

Behaviour:
- a message with a NaN/Inf command, a name neither in --map nor in --ignore, or a repeated name is
  rejected as a whole (counted as invalid); thrusters a message does not name keep their last value;
- update lines are rate limited to --rate-hz (latest command wins; it is written as soon as the
  interval allows);
- all-stop is written at start, when no valid command came for --stale-s seconds of WALL time
  (held commands are then reset to 0), and on exit (SIGINT/SIGTERM, or a serial error); all-stops
  are written at once, not delayed by the rate limiter;
- AUV_HEARTBEAT (name --name) once a second and on each change between commanding and stale:
  received / dropped (undecodable) / invalid counters, and in status_text the lines written,
  accepted, clamped, all-stops and stale events.
Exit status: 0 after SIGINT/SIGTERM, 2 bad arguments, 4 the serial port cannot be opened or failed.
"""
from __future__ import annotations

import argparse
import sys

from pathlib import Path

from auvbus.cli import add_bus_arguments, bus_config
from auvbus.configfile import ConfigError, ConfigFile
from links.servo import ServoBridgeCore, parse_channel_map, parse_name_list
from links.thruster_serial.config import DEFAULTS, thruster_serial_config


def _positive(text: str) -> float:
    v = float(text)
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return v


def _non_negative(text: str) -> float:
    v = float(text)
    if not v >= 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a number >= 0, got {text}")
    return v


def _channel_map(text: str) -> dict[str, int]:
    try:
        return parse_channel_map(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from e


def _names(text: str) -> list[str]:
    try:
        return parse_name_list(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from e


def build_parser() -> argparse.ArgumentParser:
    doc = __doc__ or ""
    epilog = doc[doc.index("Conversion:"):]
    parser = argparse.ArgumentParser(
        prog="python -m links.thruster_serial",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Thruster serial bridge: AUV_THRUSTER_CMD -> servo angle lines (90 = stop) on a serial port.",
        epilog=epilog)
    parser.add_argument("--config", type=Path, metavar="FILE",
                        help="JSON config with the options' keys (port, baud, map, ignore, rate_hz, stale_s, "
                             "keepalive_s, open_delay_s, name: links/thruster_serial/config.py); an option given "
                             "here wins over it")
    parser.add_argument("--port", default=None,
                        help="serial device (e.g. /dev/ttyUSB0, /dev/ttyACM0) or a pyserial URL (e.g. loop://); "
                             "needed here or in --config")
    parser.add_argument("--baud", type=int, default=None, help=f"baud rate (default {DEFAULTS['baud']})")
    parser.add_argument("--map", type=_channel_map, default=None, metavar="NAME=CH,...",
                        help="thruster name (as in the vehicle file) = channel number, e.g. sway_fore=1,sway_aft=2; "
                             "needed here or in --config")
    parser.add_argument("--ignore", type=_names, default=None, metavar="NAME,...",
                        help="thruster names this link accepts in commands but does not drive (e.g. stern, "
                             "driven by the vehicle's own software); any other unmapped name rejects the message")
    parser.add_argument("--rate-hz", type=_positive, default=None,
                        help=f"at most this many update lines per second (default {DEFAULTS['rate_hz']:g})")
    parser.add_argument("--stale-s", type=_positive, default=None,
                        help=f"all-stop when no valid command came for this long, wall time "
                             f"(default {DEFAULTS['stale_s']:g})")
    parser.add_argument("--keepalive-s", type=_non_negative, default=None,
                        help="repeat the current line when nothing was written for this long; 0 = off "
                             f"(default {DEFAULTS['keepalive_s']:g})")
    parser.add_argument("--open-delay-s", type=_non_negative, default=None,
                        help="wait this long after opening the port before the first line (an Arduino resets "
                             "when the port opens and its bootloader eats the first bytes: use 1-2) "
                             f"(default {DEFAULTS['open_delay_s']:g})")
    parser.add_argument("--name", default=None, help=f"process name on AUV_HEARTBEAT (default {DEFAULTS['name']})")
    add_bus_arguments(parser, ticks=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    given = {"port": args.port, "baud": args.baud, "map": args.map, "ignore": args.ignore, "rate_hz": args.rate_hz,
             "stale_s": args.stale_s, "keepalive_s": args.keepalive_s, "open_delay_s": args.open_delay_s,
             "name": args.name}
    try:
        config = thruster_serial_config(ConfigFile.read(str(args.config)) if args.config is not None else None, given)
    except ConfigError as e:
        print(f"thruster_serial: {e}", file=sys.stderr)
        return 2
    except ValueError as e:
        parser.error(str(e))
    try:
        core = ServoBridgeCore(config.channels, rate_hz=config.rate_hz, stale_s=config.stale_s,
                               keepalive_s=config.keepalive_s, ignored=config.ignore)
    except ValueError as e:
        parser.error(str(e))
    import serial  # pyserial; imported here so --help works without it

    from links.thruster_serial.node import ThrusterSerialNode
    try:
        port = serial.serial_for_url(config.port, baudrate=config.baud, timeout=0, write_timeout=1.0)
    except (serial.SerialException, OSError, ValueError) as e:
        print(f"{config.name}: cannot open {config.port}: {e}", file=sys.stderr)
        return 4
    node = ThrusterSerialNode(config.name, bus_config(args), core, port, config.port)
    return node.run(open_delay_s=config.open_delay_s)


if __name__ == "__main__":
    sys.exit(main())
