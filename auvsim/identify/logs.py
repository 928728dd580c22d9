"""Bus logs and run folders -> the identification's inputs (reads files; the rest is pure).

A LOG argument is a bus log (an LCM event log) or a run folder holding `bus.lcmlog`. Beside the
log, a run folder's `scenario.resolved.yaml` gives the vehicle the run flew (with its overrides),
the water density and the sensors' delays; a log recorded off a real vehicle has none of them,
and the vehicle file and the delays come from the command line.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from auvsim.identify.model import VehicleModel, vehicle_model
from auvsim.identify.series import LogSeries, NavDelays, log_series

CHANNELS = ("AUV_NAV", "AUV_THRUSTER_STATE", "AUV_THRUSTER_CMD")


class IdentifyError(Exception):
    """Bad input to the identification: the message names the file and what was expected."""


@dataclass(frozen=True)
class LogFile:
    path: Path                       # the event log
    run_folder: Optional[Path]       # the folder holding it and its scenario.resolved.yaml, if any


def find_log(arg: str | Path) -> LogFile:
    p = Path(arg)
    if p.is_dir():
        log = p / "bus.lcmlog"
        if not log.is_file():
            raise IdentifyError(f"{p}: a folder but not a run folder: expected {log.name} in it")
        return LogFile(log, p)
    if not p.is_file():
        raise IdentifyError(f"{p}: no such file: expected a bus log (LCM event log) or a run folder")
    folder = p.parent if (p.parent / "scenario.resolved.yaml").is_file() else None
    return LogFile(p, folder)


def resolved_run(folder: Optional[Path]) -> Optional[dict]:
    """The run folder's scenario.resolved.yaml as a mapping, or None."""
    if folder is None:
        return None
    import yaml
    f = folder / "scenario.resolved.yaml"
    if not f.is_file():
        return None
    with open(f) as fh:
        return yaml.safe_load(fh)


def run_vehicle(folder: Path) -> tuple[VehicleModel, dict]:
    """The vehicle a run flew (the file with the scenario's overrides) and its raw mapping."""
    from auvsim.schema import Vehicle
    resolved = resolved_run(folder)
    if resolved is None or "vehicle" not in resolved:
        raise IdentifyError(f"{folder}: no scenario.resolved.yaml with a 'vehicle': give the vehicle with --vehicle")
    rho = float(resolved.get("scenario", {}).get("environment", {}).get("water_density_kg_m3", 1000.0))
    v = Vehicle.model_validate(resolved["vehicle"])
    return vehicle_model(v, v.resolved_thrusters(), rho), resolved["vehicle"]


def vehicle_file(path: str | Path, rho_kg_m3: float = 1000.0) -> tuple[VehicleModel, dict]:
    """A vehicle file (validated by the schema) -> its model and its raw mapping."""
    from auvsim.schema import ScenarioError
    from auvsim.schema.loading import load_vehicle
    from auvsim.schema.yaml_files import read_yaml
    try:
        vehicle, thrusters = load_vehicle(path)
    except ScenarioError as e:
        raise IdentifyError(str(e)) from None
    return vehicle_model(vehicle, thrusters, rho_kg_m3), read_yaml(Path(path))


def run_delays(folder: Optional[Path]) -> Optional[NavDelays]:
    """The sensors' delays of a run (its resolved scenario), or None when unknown."""
    resolved = resolved_run(folder)
    if resolved is None:
        return None
    sensors = resolved.get("scenario", {}).get("sensors", {})

    def delay(name: str) -> float:
        s = sensors.get(name) or {}
        return float(s.get("delay_s", 0.0)) if s.get("enabled", True) else 0.0
    return NavDelays(position_s=delay("position"), depth_s=delay("depth"), heading_s=delay("heading"),
                     velocity_s=delay("velocity"), angular_velocity_s=delay("angular_velocity"))


def read_series(log: LogFile, vehicle: VehicleModel, delays: NavDelays, channel_prefix: str = "",
                use_measured_thrust: bool = True, differentiate: bool = False) -> LogSeries:
    from auvbus.eventlog import read_log
    try:
        msgs = read_log(log.path, channels=CHANNELS, channel_prefix=channel_prefix)
    except Exception as e:  # noqa: BLE001 - lcm raises IOError or ValueError on a file that is not a log
        raise IdentifyError(f"{log.path}: not an LCM event log ({e})") from None
    nav = msgs.get("AUV_NAV", [])
    if not msgs:
        raise IdentifyError(f"{log.path}: no event of a bus channel in it: expected an LCM event log of a run or "
                            f"of a vehicle's link (AUV_NAV and the thrusters' commands or state)"
                            + ("" if channel_prefix else "; a prefixed log needs --channel-prefix"))
    if not nav:
        raise IdentifyError(f"{log.path}: no AUV_NAV message{' with prefix ' + channel_prefix if channel_prefix else ''}"
                            f": expected the measured navigation and the thrusters' commands or state")
    try:
        return log_series(str(log.path), nav, msgs.get("AUV_THRUSTER_STATE", []), msgs.get("AUV_THRUSTER_CMD", []),
                          vehicle, delays, use_measured_thrust, differentiate)
    except ValueError as e:
        raise IdentifyError(f"{log.path}: {e}") from None
