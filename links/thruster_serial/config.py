"""The thruster serial bridge's config (links.thruster_serial): the port, the channel of each
thruster and the timing. Given as options or as a JSON file (`--config FILE`), with keys (each
option's name with underscores):

    port          serial device (/dev/ttyUSB0) or a pyserial URL (loop://)
    baud          baud rate (default 115200)
    map           {thruster name: channel number 0-255}
    ignore        [thruster names] accepted in commands but not driven (default none)
    rate_hz       at most this many update lines a second [Hz] (default 20)
    stale_s       all-stop after this long without a valid command, wall time [s] (default 0.5)
    keepalive_s   repeat the line after this long without one; 0 = off [s] (default 0)
    open_delay_s  wait after opening the port before the first line [s] (default 0)
    name          its name on AUV_HEARTBEAT (default thruster_serial)

An option given on the command line wins over the file; port and map are needed from one or the
other. Reads nothing but this file: no scenario schema, no launcher (a link is started by hand).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional

from auvbus.configfile import ConfigError, ConfigFile

DEFAULTS: dict[str, Any] = {"baud": 115200, "ignore": [], "rate_hz": 20.0, "stale_s": 0.5, "keepalive_s": 0.0,
                            "open_delay_s": 0.0, "name": "thruster_serial"}


@dataclass(frozen=True)
class ThrusterSerialConfig:
    port: str
    channels: dict[str, int]                       # thruster name -> channel
    baud: int = 115200
    ignore: tuple[str, ...] = field(default_factory=tuple)
    rate_hz: float = 20.0
    stale_s: float = 0.5
    keepalive_s: float = 0.0
    open_delay_s: float = 0.0
    name: str = "thruster_serial"


def _from_file(c: ConfigFile) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if "port" in c.data:
        out["port"] = c.str("port")
    if "map" in c.data:
        raw = c.raw("map")
        if not isinstance(raw, dict) or not all(isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 255
                                                for v in raw.values()):
            raise c.error("map", "an object of channel numbers 0-255 by thruster name", raw)
        out["map"] = {str(k): v for k, v in raw.items()}
    if "ignore" in c.data:
        out["ignore"] = c.strings("ignore")
    if "baud" in c.data:
        out["baud"] = c.int("baud")
    for key, positive in (("rate_hz", True), ("stale_s", True), ("keepalive_s", False), ("open_delay_s", False)):
        if key in c.data:
            v = c.float(key)
            if not (v > 0 if positive else v >= 0):
                raise c.error(key, "a number > 0" if positive else "a number >= 0", v)
            out[key] = v
    if "name" in c.data:
        out["name"] = c.str("name")
    c.done()
    return out


def thruster_serial_config(c: Optional[ConfigFile], given: dict[str, Any]) -> ThrusterSerialConfig:
    """The config from a file (or none) and the options given (`given`: option -> value, None for
    one not given; they win). ValueError when port or map is given by neither."""
    values = dict(DEFAULTS)
    if c is not None:
        values.update(_from_file(c))
    values.update({k: v for k, v in given.items() if v is not None})
    missing = [k for k in ("port", "map") if k not in values]
    if missing:
        where = f" nor in {c.path}" if c is not None else ""
        raise ValueError(f"{' and '.join('--' + k for k in missing)} not given (on the command line{where})")
    if not math.isfinite(values["rate_hz"]):
        raise ValueError("rate_hz must be finite")
    return ThrusterSerialConfig(port=values["port"], channels=dict(values["map"]), baud=values["baud"],
                                ignore=tuple(values["ignore"]), rate_hz=values["rate_hz"], stale_s=values["stale_s"],
                                keepalive_s=values["keepalive_s"], open_delay_s=values["open_delay_s"],
                                name=values["name"])


__all__ = ["ConfigError", "ThrusterSerialConfig", "thruster_serial_config"]
