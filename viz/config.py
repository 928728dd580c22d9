"""The live recorder's config file (recorder.json, written by `auvsim run`) -> RecorderConfig.

What the recorder draws besides the messages: the vehicle's size and thrusters, the seabed, where
the vehicle starts, and the mission camera's footprint. Keys (SI units, body frame x forward,
y starboard, z down; NED for positions):

    vehicle_name            the vehicle's name (the 3D view's label)
    hull_length_m           hull length [m]
    hull_diameter_m         hull diameter [m]
    thrusters               [{name, position_body_m [m, 3], direction_body [-, 3], max_thrust_n [N]}]:
                            max_thrust_n is the larger of the forward and backward limits (arrows are
                            drawn to that scale)
    seabed_depth_m          the seabed's depth, or null for no seabed [m]
    initial_position_ned_m  where the vehicle starts [m, 3]
    camera_fov_deg          null, or [along track, across track] of the mission camera [deg]
    camera_max_altitude_m   null (no limit), or the altitude above which images do not count [m]
    hidden_targets          [{id, position_ne_m [m, 2]}]: the survey's targets (drawn grey, white once
                            found, red when missed); absent: none
    survey_area             null, or {center_ne_m [m, 2], length_m [m], width_m [m], heading_rad [rad,
                            of the length side from north clockwise]}
    swath_width_m           null, or the survey sensor's full swath [m] (the swath drawn while surveying)
    origin                  null, or {latitude_deg, longitude_deg} [deg, WGS 84] of NED (0, 0): the
                            scenario's mission.origin (the /geo entities and the Map tab)
    current                 true when the scenario sets a water current that may not be zero (the
                            Current tab); absent: false

Reads nothing but this file: no scenario schema, no launcher, no Rerun (the recorder imports
Rerun itself, in parallel with its start on the bus).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

from auvbus.configfile import ConfigFile

CONFIG_NAME = "recorder.json"  # in the run folder: --config's default
RRD_NAME = "recording.rrd"     # the recording in the run folder (live, or built from the log after the run)


@dataclass(frozen=True)
class ThrusterDrawing:
    """One thruster as the 3D view draws it."""

    name: str
    position_body_m: tuple[float, float, float]
    direction_body: tuple[float, float, float]
    max_thrust_n: float


@dataclass(frozen=True)
class RecorderConfig:
    """What `python -m viz` records with, besides the bus."""

    vehicle_name: str
    hull_length_m: float
    hull_diameter_m: float
    thrusters: tuple[ThrusterDrawing, ...]
    seabed_depth_m: Optional[float]
    initial_position_ned_m: tuple[float, float, float]
    camera_fov_deg: Optional[tuple[float, float]]
    camera_max_altitude_m: float  # math.inf: no limit
    hidden_targets: tuple[tuple[int, float, float], ...] = ()   # (id, north [m], east [m])
    survey_area: Optional[tuple[tuple[float, float], float, float, float]] = None  # ((n, e) [m], length [m],
    #                                                               width [m], heading [rad])
    swath_width_m: Optional[float] = None
    origin: Optional[tuple[float, float]] = None   # (latitude, longitude) [deg]
    current: bool = False


def recorder_config(c: ConfigFile) -> RecorderConfig:
    """recorder.json (read as a ConfigFile) -> RecorderConfig; ConfigError names a bad key."""
    thrusters = []
    for t in c.sections("thrusters"):
        thrusters.append(ThrusterDrawing(t.str("name"), t.floats("position_body_m", 3), t.floats("direction_body", 3),
                                         t.float("max_thrust_n")))
        t.done()
    fov = c.raw("camera_fov_deg", None)
    max_altitude = c.optional_float("camera_max_altitude_m")
    targets = []
    for t in c.sections("hidden_targets") if c.raw("hidden_targets", None) is not None else []:
        ne = t.floats("position_ne_m", 2)
        targets.append((t.int("id"), ne[0], ne[1]))
        t.done()
    area = None
    a = c.optional_section("survey_area")
    if a is not None:
        area = (a.floats("center_ne_m", 2), a.float("length_m"), a.float("width_m"), a.float("heading_rad"))
        for key, value in (("length_m", area[1]), ("width_m", area[2])):
            if value <= 0.0:
                raise a.error(key, "a length > 0 m", value)
        a.done()
    swath = c.optional_float("swath_width_m")
    if swath is not None and swath <= 0.0:
        raise c.error("swath_width_m", "null or a width > 0 m", swath)
    origin = None
    o = c.optional_section("origin")
    if o is not None:
        origin = (o.float("latitude_deg"), o.float("longitude_deg"))
        if not -90.0 <= origin[0] <= 90.0:
            raise o.error("latitude_deg", "degrees in [-90, 90]", origin[0])
        if not -180.0 <= origin[1] <= 180.0:
            raise o.error("longitude_deg", "degrees in [-180, 180]", origin[1])
        o.done()
    config = RecorderConfig(
        vehicle_name=c.str("vehicle_name"), hull_length_m=c.float("hull_length_m"),
        hull_diameter_m=c.float("hull_diameter_m"), thrusters=tuple(thrusters),
        seabed_depth_m=c.optional_float("seabed_depth_m"),
        initial_position_ned_m=c.floats("initial_position_ned_m", 3),
        camera_fov_deg=None if fov is None else c.floats("camera_fov_deg", 2),
        camera_max_altitude_m=math.inf if max_altitude is None else max_altitude,
        hidden_targets=tuple(targets), survey_area=area, swath_width_m=swath, origin=origin,
        current=c.bool("current", default=False))
    c.done()
    return config


def read(path: str) -> RecorderConfig:
    """The recorder's config file at `path`."""
    return recorder_config(ConfigFile.read(path))
