"""Decoded bus messages -> a Rerun recording (pure: no LCM, no sockets of its own).

`Recorder.on_message(channel, msg)` takes one decoded message at a time, in bus order, and logs
it on the `sim_time` timeline (the message's `utime`); only what cannot change during a run is
static (a static component hides every timed row of that component). Entity paths mirror the
channels:

    /                                   ViewCoordinates FRD = NED (x north, y east, z down), static
    /world/seabed, /world/surface       planes at the seabed depth and at z = 0: laid at the first
                                        message, re-laid to cover each plan
    /auv/body                           vehicle pose: Transform3D from AUV_STATE (AUV_NAV when the
                                        source has no AUV_STATE), body axes (static)
    /auv/body/hull                      ellipsoid of the hull's length and diameter, static, body frame
    /auv/body/thrusters                 thrust arrows at the thruster sites (AUV_THRUSTER_STATE),
                                        origins and labels static, vectors per message
    /auv/thrusters                      text: watchdog trips and releases (AUV_THRUSTER_STATE)
    /auv/state/trajectory               true CG path (AUV_STATE): one segment per >= trail step
    /auv/nav/trajectory                 navigation estimate (AUV_NAV), likewise
    /auv/reference, .../pose, .../line  what the autopilot is told (AUV_REFERENCE), on change
    /auv/autopilot                      text: autopilot faults (AUV_AUTOPILOT_STATUS)
    /auv/current                        the horizontal water current at the CG (AUV_STATE.current_ned):
                                        an arrow from the CG, one hull length per CURRENT_REFERENCE_M_S
    /mission/plan, .../legs, .../waypoints, .../pois   plan (AUV_MISSION_PLAN) at its utime: geometry
                                        (what a new plan lacks is cleared), text
    /mission/status                     text: phase, POI, coverage steps, done / failed (AUV_MISSION_STATUS)
    /mission/camera/footprint           camera footprints on the seabed while mapping (true pose)
    /mission/detections                 detected POIs so far + text (AUV_POI_DETECTION)
    /plots/position/{north,east,depth}/{truth,nav}, /plots/heading/{truth,nav}, /plots/altitude/nav
    /plots/velocity/{u,v,w,speed}/{truth,nav}   body velocity components and |V| [m/s], a panel each
    /plots/autopilot/<dof>/{reference,measured,error}   while the DOF is enabled; yaw in degrees
    /plots/autopilot/demand             per DOF [N, N m]
    /plots/thrusters/command/{sent,applied}, /plots/thrusters/{thrust,power,energy}
    /plots/mission/coverage             per POI [0..1]
    /plots/current/{speed,direction}    the current at the CG: hypot(N, E) [m/s], atan2(E, N) [deg] (the
                                        way it flows, from north clockwise, unwrapped); the current's
                                        entities only once the log's current is not zero

Cost per message is a few list appends: time series, poses, arrows and trail segments are
buffered and sent as columns (`send_columns`) once per `flush_period_s` of simulation time and
on `flush()` / `close()`. Trajectories are short segments; the blueprint gives those two
entities a visible time range from the start to the cursor, so they accumulate into a path
without the strip ever being resent. Only channels that occur are recorded.

Why FRD: NED is right-handed with x north, y east, z down; seen as the vehicle's "forward" at
zero heading, that is Rerun's FRD (X=Forward, Y=Right, Z=Down), so the viewer's up is -z (the
surface) and east is to the right of north. RIGHT_HAND_Z_DOWN in Rerun means X=Right, Y=Back,
Z=Down: it would draw north to the right and east backwards.
"""
from __future__ import annotations

import json
import math
import struct
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Optional, Sequence

import numpy as np
import yaml

from auvbus.contract import VALID_ALTITUDE, VALID_ATTITUDE, VALID_DEPTH, VALID_POSITION, VALID_VELOCITY, Mode, Phase
from viz import _analytics
from viz.geo import GeoOrigin, nearest_target
from viz.channels import RECORDED_CHANNELS

_analytics.disable()  # before Rerun is imported (also when viz/__init__ did not run first)

import rerun as rr  # noqa: E402
import rerun.blueprint as rrb  # noqa: E402

TIMELINE = "sim_time"
_UTIME = struct.Struct(">q")
APPLICATION_ID = "auvsim"

# RECORDED_CHANNELS (viz/channels.py): the channels the recorder turns into entities (SIM_CLOCK,
# SIM_ACK and AUV_HEARTBEAT are bus control).

TRAJECTORY_ENTITIES = ("/auv/state/trajectory", "/auv/nav/trajectory")
# Camera footprints on the seabed while mapping (true pose): together they show the area seen.
FOOTPRINT_ENTITY = "/mission/camera/footprint"
FOOTPRINT_STEP_M = 0.25           # a new footprint after this much travel ...
FOOTPRINT_STEP_RAD = math.radians(10.0)   # ... or this much turn

DEG = 180.0 / math.pi

# One hue per kind of thing, far apart (tests/viz check their CIE Lab distances): true track blue,
# navigation orange, the plan's mapping legs violet (survey and transit legs grey), the reference
# green, POI rectangles pink, detections yellow, hidden targets white (red once missed).
COLOR_TRUTH = (30, 110, 255)
COLOR_NAV = (255, 140, 0)
COLOR_PLAN_MAPPING = (170, 0, 255)
COLOR_PLAN_OTHER = (170, 170, 170)
COLOR_REFERENCE = (40, 200, 90)
COLOR_POI = (240, 60, 170)
COLOR_DETECTION = (255, 230, 0)
COLOR_TARGET = (235, 235, 235)
COLOR_TARGET_MISSED = (230, 30, 30)
COLOR_HULL = (230, 200, 40)
COLOR_THRUST = (230, 60, 60)
COLOR_SWATH = (0, 190, 200, 25)
COLOR_FOOTPRINT = (80, 220, 120, 45)
COLOR_CURRENT = (0, 200, 255)     # the water current's arrow and its series: sky blue

# Time series: one colour per quantity in every panel, the rule of the run's PNGs (summary.png,
# auvsim/plots/style.py, which viz does not import; tests/viz/test_views_data.py checks that the
# two agree). A signal's source: the truth blue (COLOR_TRUTH), the navigation orange (COLOR_NAV),
# the reference green (COLOR_REFERENCE, as in the 3D view: the PNGs' black would not show on the
# viewer's dark background), the autopilot's error light grey. A degree of freedom (the autopilot's
# demand, the thrusters serving it) in Okabe and Ito's colours, as the PNGs: surge green, sway
# reddish purple, heave sky blue, yaw vermillion.
DOF_COLORS = {"surge": (0x00, 0x9E, 0x73), "sway": (0xCC, 0x79, 0xA7), "heave": (0x56, 0xB4, 0xE9),
              "yaw": (0xD5, 0x5E, 0x00)}
COLOR_ERROR = (200, 200, 200)
COLOR_TOTAL = (235, 235, 235)     # a sum over thrusters (the energy's total)
# Two thrusters serving the same DOF (fore and aft) share its colour: the first (the fore one) is a
# wide line, the next ones narrow and lighter, drawn over it, so that curves that coincide (a pair
# holding depth together) stay both visible.
THRUSTER_WIDTH_FIRST_UI = 3.0
THRUSTER_WIDTH_OTHER_UI = 1.25
THRUSTER_TINT = 0.55              # the share of white mixed into the DOF's colour for the next ones
# Legends: Rerun 0.41 draws a plot's legend inside the plot, over the data, in a corner. So the
# panels whose lines are the sources above (Pose, Velocity, Autopilot) have none: their colours
# are the same in every panel and a key beside them (KEY_ENTITY, a text panel in each tab's free
# cell, key_text) says which is which, the vehicle's thrusters by name; hovering a line shows its
# name. A legend in the top-left corner: the POIs' in the coverage panel, the thrusters' in the
# Thrusters tab's first panel when the vehicle is not known (a log alone: Rerun's own colours).
LEGEND_CORNER = rrb.Corner2D.LeftTop
KEY_ENTITY = "/plots/key"
KEY_VIEW_NAME = "Colours"

# Body velocity: one panel per component, each with its truth and navigation.
VELOCITY_COMPONENTS = (("u", "Surge u [m/s]"), ("v", "Sway v [m/s]"), ("w", "Heave w [m/s]"),
                       ("speed", "Speed |V| [m/s]"))

# Widths and sizes in ui points (pixels at 100 % UI scale, whatever the zoom): a mission of 50 m
# and a hull of 3.5 m stay readable in the same view. The hull itself is to scale.
TRACK_WIDTH_UI = 1.5          # true and navigation tracks, plan legs [ui points, radius]
MARKER_RADIUS_UI = 6.0        # the vehicle's marker at its CG, seen however far out [ui points]
POINT_RADIUS_UI = 5.0         # waypoints, detections, targets, the reference [ui points]

# Thinning: the time series, the pose and the thrust arrows get one row per RECORD_PERIOD_S of
# simulation time (10 Hz: at a viewer's playback rate and a panel's width nothing finer can be told
# apart in a mission of minutes); the last message of each channel is always recorded. Events
# (faults, watchdog, phases, coverage steps) are read from every message.
RECORD_PERIOD_S = 0.1
# ... and at most this many rows per series over a whole run (the replay, which knows the run's
# length, thins a long run further: the demo's 1090 s get one row per 0.27 s). A time-series panel
# is at most about 2000 pixels wide: 4000 rows are two a pixel seen whole.
MAX_ROWS_PER_SERIES = 4000


def record_period_for(span_s: float) -> float:
    """The thinning period of a recording of `span_s` of simulation time [s]."""
    return max(RECORD_PERIOD_S, span_s / MAX_ROWS_PER_SERIES)
# Channels whose messages between two rows are not needed at all (no event in them): the replay
# does not even decode those (their utime, the first field of every type, says which).
ROWS_ONLY_CHANNELS = frozenset({"AUV_STATE", "AUV_NAV", "AUV_THRUSTER_CMD"})
# Channels with events: every message is read, rows are thinned.
SAMPLED_CHANNELS = frozenset({"AUV_THRUSTER_STATE", "AUV_AUTOPILOT_STATUS", "AUV_MISSION_STATUS"})

# The fields of a sampled channel whose change is an event: a message between two rows whose
# bytes at those fields (and whose length) are those of the last one decoded is not decoded.
EVENT_FIELDS = {"AUV_THRUSTER_STATE": ("watchdog_tripped",), "AUV_AUTOPILOT_STATUS": ("fault",)}

# Entities drawn from the start of the run to the cursor (the blueprint's visible time range), so
# that they build up: the paths, the camera footprints and the survey swath.
SWATH_ENTITY = "/mission/survey/swath"
SWATH_STEP_M = 1.0                # a new piece of swath after this much travel while surveying ...
SWATH_ALONG_RAD = math.radians(20.0)   # ... within this of the heading (or its reverse)
GEO_TRACK_ENTITIES = ("/geo/track/truth", "/geo/track/nav")
GEO_TRAIL_STEP_M = 0.5            # the map's tracks: a vertex per this much travel
GEO_PERIOD_S = 1.0                # the map's vehicle point: one row per this much time
VIEW_3D_NAME = "3D (NED: x north, y east, z down)"
# The water current (AUV_STATE.current_ned): an arrow at the CG in the horizontal plane, scaled to
# the hull as the thrust arrows are (a thruster at full thrust draws a quarter hull length): a
# current of CURRENT_REFERENCE_M_S draws one hull length (the demo's hull, 3.5 m long, in a
# 0.1 m/s current: 1.75 m); a time series of its speed and its direction.
CURRENT_ENTITY = "/auv/current"
CURRENT_REFERENCE_M_S = 0.2
CURRENT_SPEED_ENTITY = "/plots/current/speed"
CURRENT_DIRECTION_ENTITY = "/plots/current/direction"
VIEW_TOP_NAME = "Top-down (north up)"
REFERENCE_ENTITIES = ("/auv/reference/pose", "/auv/reference/line")
# The top-down view's overrides that keep labels off (the reference is labelled in the 3D view)
TOP_DOWN_UNLABELLED = {"/auv/reference/pose": [rr.Points3D.from_fields(show_labels=False)],
                       "/auv/reference/line": [rr.LineStrips3D.from_fields(show_labels=False)]}
FOV_Y_RAD = math.radians(55.0)    # the Rerun viewer's vertical field of view of a 3D view


def utime_of(data: bytes) -> int:
    """The utime of an encoded message of ours without decoding it: every type's first field is
    `int64_t utime` (lcmtypes/*.lcm), after LCM's 8-byte fingerprint, big-endian."""
    return _UTIME.unpack_from(data, 8)[0]


# ----------------------------------------------------------------------------- vehicle

@dataclass(frozen=True)
class Thruster:
    name: str
    position_body_m: tuple[float, float, float]
    direction_body: tuple[float, float, float]
    max_thrust_n: float = 0.0


@dataclass(frozen=True)
class VehicleInfo:
    """What the 3D view needs to know about the vehicle and its world."""
    name: str = "vehicle"
    length_m: float = 1.0
    diameter_m: float = 0.2
    thrusters: tuple[Thruster, ...] = ()
    seabed_depth_m: Optional[float] = None
    initial_position_ned_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    known: bool = False  # False: defaults, the run folder said nothing
    camera_fov_deg: Optional[tuple[float, float]] = None  # mission camera (along, across track)
    camera_max_altitude_m: float = math.inf  # images from higher up do not count (as the planner's coverage)
    hidden_targets: tuple[tuple[int, float, float], ...] = ()  # (id, north, east) [m] of the survey's targets
    survey_area: Optional[tuple] = None   # ((north, east) centre [m], length [m], width [m], heading [rad])
    swath_width_m: Optional[float] = None  # the survey sensor's full swath [m]
    origin: Optional[GeoOrigin] = None     # where NED (0, 0) is on the globe (mission.origin)
    current: bool = False   # the water current may not be zero (the blueprint's Current tab)

    def mission_extent_ne(self) -> Optional[tuple[float, float, float, float]]:
        """(north min, east min, north max, east max) [m] of the survey area, the targets and the
        start; None when the vehicle info has no mission."""
        if self.survey_area is None and not self.hidden_targets:
            return None
        pts = [self.initial_position_ned_m[:2]] + [t[1:] for t in self.hidden_targets]
        if self.survey_area is not None:
            from viz.geo import rectangle_ne
            pts += [tuple(c) for c in rectangle_ne(*self.survey_area)]
        ns_, es = [p[0] for p in pts], [p[1] for p in pts]
        return min(ns_), min(es), max(ns_), max(es)

    @staticmethod
    def from_resolved(resolved: dict) -> "VehicleInfo":
        """From a parsed scenario.resolved.yaml (sections scenario, vehicle, thrusters_resolved)."""
        vehicle = resolved.get("vehicle") or {}
        scenario = resolved.get("scenario") or {}
        hull = vehicle.get("hull") or {}
        thrusters = resolved.get("thrusters_resolved")
        if thrusters is None:  # plant_config.json keeps them in the vehicle section
            thrusters = vehicle.get("thrusters") or []
        env = scenario.get("environment") or resolved.get("environment") or {}
        init = scenario.get("initial_state") or resolved.get("initial_state") or {}
        mission = scenario.get("mission") or {}
        survey = mission.get("survey") or {}
        area = survey.get("area")
        swath = (mission.get("detection") or {}).get("swath_width_m") or survey.get("swath_width_m")
        return VehicleInfo(
            name=str(vehicle.get("name", "vehicle")),
            length_m=float(hull.get("length_m", 1.0)),
            diameter_m=float(hull.get("diameter_m", 0.2)),
            thrusters=tuple(Thruster(str(t["name"]), tuple(map(float, t["position_body_m"])),
                                     tuple(map(float, t["direction_body"])),
                                     float(max(t.get("forward_max_n") or 0.0, t.get("backward_max_n") or 0.0)))
                            for t in thrusters if isinstance(t, dict) and "name" in t),
            seabed_depth_m=float(env["seabed_depth_m"]) if env.get("seabed_depth_m") is not None else None,
            initial_position_ned_m=tuple(map(float, init.get("position_ned_m", (0.0, 0.0, 0.0)))),
            known=True,
            camera_fov_deg=_camera_fov((scenario.get("mission") or {}).get("camera")),
            camera_max_altitude_m=_camera_max_altitude((scenario.get("mission") or {}).get("camera"),
                                                       env.get("seabed_depth_m")),
            hidden_targets=tuple((int(t["id"]), float(t["position_ne_m"][0]), float(t["position_ne_m"][1]))
                                 for t in mission.get("hidden_targets") or []),
            survey_area=((float(area["center_ne_m"][0]), float(area["center_ne_m"][1])), float(area["length_m"]),
                         float(area["width_m"]), math.radians(float(area.get("heading_deg", 0.0))))
            if area else None,
            swath_width_m=float(swath) if swath else None,
            origin=GeoOrigin.from_mission(mission),
            current=_has_current(env))

    @staticmethod
    def from_run_dir(run_dir: Path) -> "VehicleInfo":
        """scenario.resolved.yaml of a run folder, else its plant_config.json, else defaults."""
        run_dir = Path(run_dir)
        for name, parse in (("scenario.resolved.yaml", yaml.safe_load), ("plant_config.json", json.loads)):
            path = run_dir / name
            if path.exists():
                data = parse(path.read_text())
                if isinstance(data, dict):
                    return VehicleInfo.from_resolved(data)
        return VehicleInfo()

    def current_arrow_scale_s(self) -> float:
        """Arrow length per m/s of current [m / (m/s) = s]: CURRENT_REFERENCE_M_S draws one hull length."""
        return self.length_m / CURRENT_REFERENCE_M_S

    def arrow_scale_m_per_n(self) -> float:
        """Arrow length per newton: the strongest thruster at full thrust draws a quarter hull length."""
        top = max((t.max_thrust_n for t in self.thrusters), default=0.0)
        return 0.25 * self.length_m / top if top > 0 else 0.02


def thruster_dof(t: Thruster) -> Optional[str]:
    """The DOF a thruster serves, read from its direction in the body: along x surge, along y
    sway, along z heave (its largest component); None for a thruster without a direction."""
    d = [abs(c) for c in t.direction_body]
    if not any(d):
        return None
    return ("surge", "sway", "heave")[d.index(max(d))]


def _tint(c: Sequence[int], white: float) -> tuple[int, int, int]:
    return tuple(int(round(x + (255 - x) * white)) for x in c[:3])


def thruster_series_style(vehicle: VehicleInfo, names: Sequence[str]) -> Optional[tuple[list, list]]:
    """(colours, widths) of a per-thruster series with these names, in their order: each thruster
    in the colour of the DOF it serves (DOF_COLORS), the first of a DOF (the foremost) wide, the
    next ones narrow and lighter; None when the vehicle does not know every name (a log without
    its scenario: Rerun's own colours)."""
    known = {t.name: t for t in vehicle.thrusters}
    if not names or any(n not in known for n in names):
        return None
    rank: dict[str, int] = {}
    by_dof: dict[Optional[str], list[Thruster]] = {}
    for t in vehicle.thrusters:
        by_dof.setdefault(thruster_dof(t), []).append(t)
    for group in by_dof.values():
        for k, t in enumerate(sorted(group, key=lambda t: -t.position_body_m[0])):   # fore first
            rank[t.name] = k
    colors, widths = [], []
    for n in names:
        dof = thruster_dof(known[n])
        base = DOF_COLORS[dof] if dof is not None else COLOR_ERROR
        colors.append(base if rank[n] == 0 else _tint(base, THRUSTER_TINT))
        widths.append(THRUSTER_WIDTH_FIRST_UI if rank[n] == 0 else THRUSTER_WIDTH_OTHER_UI)
    return colors, widths


def key_text(vehicle: Optional[VehicleInfo] = None) -> str:
    """The plots' colour key (markdown): the sources, the DOFs, the vehicle's thrusters by name
    (those without a vehicle that knows them are in Rerun's own colours, in a legend), the time axis."""
    lines = ["**One colour per quantity, in every panel**", "",
             "- **blue** truth (AUV_STATE), **orange** navigation (AUV_NAV; the autopilot's measured value)",
             "- **green** reference, **grey** the autopilot's error",
             "- demand, by DOF: **bluish green** surge, **reddish purple** sway, **sky blue** heave, **vermillion** yaw"]
    v = vehicle or VehicleInfo()
    if v.thrusters:
        by_dof: dict[str, list[str]] = {}
        for t in sorted(v.thrusters, key=lambda t: -t.position_body_m[0]):
            by_dof.setdefault(thruster_dof(t) or "other", []).append(t.name)
        parts = [f"{', '.join(by_dof[dof])} {dof}" for dof in (*DOF_COLORS, "other") if dof in by_dof]
        lines.append("- thrusters, their DOF's colour: " + "; ".join(parts) + " (the first wide, the next narrow and lighter)")
    lines += ["", "The time axis is Rerun's: +7m 30s is 450 s. The time panel and a hovered line read seconds."]
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- helpers

def _unwrapped_deg(angle_deg: float, near_deg: Optional[float]) -> float:
    """angle_deg moved by whole turns to within 180 deg of near_deg (None: as it is), so that an
    angle's curve does not jump 360 deg where it passes +-180 and two curves of one angle that
    agree are drawn over each other."""
    if near_deg is None or not (math.isfinite(near_deg) and math.isfinite(angle_deg)):
        return angle_deg
    return near_deg + math.remainder(angle_deg - near_deg, 360.0)


def quat_xyzw_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """ZYX Euler angles (body relative to NED) -> quaternion (x, y, z, w) rotating body vectors into NED."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def _ned_text(p: Sequence[float]) -> str:
    """A NED position as people read it: N 29.2 E -2.6 D 3.0 (0.1 m)."""
    return f"N {p[0]:.1f} E {p[1]:.1f} D {p[2]:.1f}"


def _finite(values: Iterable[float]) -> bool:
    return all(math.isfinite(v) for v in values)


def _duration(utimes: Sequence[int]) -> np.ndarray:
    return np.asarray(utimes, dtype=np.int64).astype("timedelta64[us]")


class _Buffer:
    """Rows of one entity awaiting `send_columns`: utimes and fixed-width float rows."""
    __slots__ = ("entity", "make", "width", "utimes", "rows")

    def __init__(self, entity: str, make: Callable[[np.ndarray], object], width: int) -> None:
        self.entity = entity
        self.make = make   # (n, width) array -> component columns
        self.width = width
        self.utimes: list[int] = []
        self.rows: list[Sequence[float]] = []

    def send(self, rec: rr.RecordingStream) -> None:
        if not self.rows:
            return
        values = np.asarray(self.rows, dtype=np.float64).reshape(len(self.rows), self.width)
        rec.send_columns(self.entity, indexes=[rr.TimeColumn(TIMELINE, duration=_duration(self.utimes))],
                         columns=self.make(values))
        self.utimes = []
        self.rows = []


def _scalars(values: np.ndarray):
    n, w = values.shape
    cols = rr.Scalars.columns(scalars=values.ravel())
    return cols if w == 1 else cols.partition([w] * n)


def _pose(values: np.ndarray):
    return rr.Transform3D.columns(translation=values[:, 0:3], quaternion=values[:, 3:7])


def _segments(values: np.ndarray):
    return rr.LineStrips3D.columns(strips=values.reshape(len(values), 2, 3).astype(np.float32))


def _arrows(values: np.ndarray):
    n, w = values.shape
    return rr.Arrows3D.columns(vectors=values.reshape(n * (w // 3), 3).astype(np.float32)).partition([w // 3] * n)


def _world_arrows(values: np.ndarray):
    """Rows of (origin, vector) -> one Arrows3D a row (colour and label static)."""
    return rr.Arrows3D.columns(origins=values[:, 0:3].astype(np.float32), vectors=values[:, 3:6].astype(np.float32))


def _flat_boxes(values: np.ndarray):
    """Rows of (centre, half sizes, quaternion xyzw) -> one Boxes3D a row (colour and fill static)."""
    return rr.Boxes3D.columns(centers=values[:, 0:3], half_sizes=values[:, 3:6], quaternions=values[:, 6:10])


def _geo_segments(origin: GeoOrigin):
    """Rows of two NED points -> GeoLineStrings columns (one segment a row), converted about `origin`."""
    def make(values: np.ndarray):
        n = len(values)
        return rr.GeoLineStrings.columns(line_strings=origin.lat_lon(values.reshape(2 * n, 3)).reshape(n, 2, 2))
    return make


def _geo_points(origin: GeoOrigin):
    """Rows of one NED point -> GeoPoints columns, converted about `origin`."""
    def make(values: np.ndarray):
        return rr.GeoPoints.columns(positions=origin.lat_lon(values))
    return make


def _ui(radius: float) -> np.ndarray:
    return rr.components.Radius.ui_points(radius)


_FLIP = {"boolean": lambda v: not v, "int8_t": lambda v: v ^ 0x01, "int16_t": lambda v: v ^ 0x0101,
         "int32_t": lambda v: v ^ 0x01010101, "int64_t": lambda v: v ^ 0x0101010101010101}


class _EventBytes:
    """Where a channel's event fields are in its encoded messages, learnt from LCM's own encoder:
    the message is encoded with each field changed in every byte, and the bytes that differ are
    the field's. `same(data)`: a message of the same length with the same bytes there (so the
    same event fields as the message learnt from). None of it when the encoding does not give
    the message's bytes back."""
    __slots__ = ("length", "checks")

    def __init__(self, msg, data: bytes, fields: Sequence[str]) -> None:
        self.length = -1
        self.checks: tuple = ()
        try:
            if msg.encode() != data:
                return
            checks = []
            for name in fields:
                changed = type(msg).decode(data)
                typename = msg.__typenames__[msg.__slots__.index(name)]
                setattr(changed, name, _FLIP[typename](getattr(msg, name)))
                other = changed.encode()
                if len(other) != len(data):
                    return
                checks += [(i, data[i]) for i in range(8, len(data)) if other[i] != data[i]]
            self.checks = tuple(checks)
            self.length = len(data) if checks else -1
        except (AttributeError, KeyError, ValueError, TypeError, struct.error):
            self.length = -1

    def same(self, data: bytes) -> bool:
        if len(data) != self.length:
            return False
        for i, b in self.checks:
            if data[i] != b:
                return False
        return True


class _Trail:
    """A path drawn as segments: a new one whenever the point moved at least `min_step_m`."""
    __slots__ = ("buffer", "min_step2", "last")

    def __init__(self, buffer: _Buffer, min_step_m: float) -> None:
        self.buffer = buffer
        self.min_step2 = min_step_m * min_step_m
        self.last: Optional[tuple[float, float, float]] = None

    def add(self, utime: int, p: tuple[float, float, float]) -> None:
        last = self.last
        if last is None:
            self.last = p
            return
        dx, dy, dz = p[0] - last[0], p[1] - last[1], p[2] - last[2]
        if dx * dx + dy * dy + dz * dz >= self.min_step2:
            self.buffer.utimes.append(utime)
            self.buffer.rows.append((*last, *p))
            self.last = p


# ----------------------------------------------------------------------------- blueprint

def top_down_eye(vehicle: Optional[VehicleInfo]) -> tuple[list[float], list[float]]:
    """(eye, look target) of the top-down view: straight above the mission's extent (the survey
    area, the targets and the start), high enough that the viewer's 55 deg field of view holds it
    with a margin; without a mission, above the start, 20 m or 6 hull lengths up."""
    v = vehicle or VehicleInfo()
    seabed = v.seabed_depth_m if v.seabed_depth_m is not None else 0.0
    extent = v.mission_extent_ne()
    if extent is None:
        n, e, d = v.initial_position_ned_m
        return [n, e, d - max(20.0, 6.0 * v.length_m)], [n, e, d]
    n0, e0, n1, e1 = extent
    span = max(n1 - n0, e1 - e0, v.length_m) + 10.0          # 5 m of margin on each side
    height = span / (2.0 * math.tan(FOV_Y_RAD / 2.0))
    cn, ce = (n0 + n1) / 2.0, (e0 + e1) / 2.0
    return [cn, ce, seabed - height], [cn, ce, seabed]


def make_blueprint(channels: Optional[Iterable[str]] = None, vehicle: Optional[VehicleInfo] = None) -> rrb.Blueprint:
    """The 3D view and a top-down view of the same scene side by side (the event log below them)
    beside tabs of time-series panels, and a map tab when the vehicle info has a globe origin. With
    `channels`, panels of channels that do not occur are left out; `vehicle` places the top-down
    camera over the mission."""
    have = set(channels) if channels is not None else set(RECORDED_CHANNELS)
    trail_range = rrb.VisibleTimeRanges(timeline=TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                        end=rrb.TimeRangeBoundary.cursor_relative())
    contents = ["+ /auv/**", "+ /mission/**", "+ /world/**"]
    overrides = {**{e: [rr.LineStrips3D.from_fields().visualizer(), trail_range] for e in TRAJECTORY_ENTITIES},
                 FOOTPRINT_ENTITY: [trail_range], SWATH_ENTITY: [trail_range]}
    view3d = rrb.Spatial3DView(name=VIEW_3D_NAME, origin="/", contents=contents, overrides=overrides)
    eye, target = top_down_eye(vehicle)
    # From above, the reference's label sits on the POI's and the vehicle's: it is labelled in the 3D view only
    top_overrides = {**overrides, **TOP_DOWN_UNLABELLED}
    top = rrb.Spatial3DView(name=VIEW_TOP_NAME, origin="/", contents=contents, overrides=top_overrides,
                            eye_controls=rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=eye,
                                                           look_target=target, eye_up=[1.0, 0.0, 0.0]))
    events = rrb.TextLogView(name="Events", origin="/", contents=["+ /auv/**", "+ /mission/**"])

    def ts(origin: str, name: str, legend: bool = False) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(origin=origin, name=name,
                                  plot_legend=rrb.PlotLegend(corner=LEGEND_CORNER, visible=legend))

    def key() -> rrb.TextDocumentView:
        return rrb.TextDocumentView(origin=KEY_ENTITY, name=KEY_VIEW_NAME)

    tabs = []
    if have & {"AUV_STATE", "AUV_NAV"}:
        panels = [ts("/plots/position/north", "North [m]"), ts("/plots/position/east", "East [m]"),
                  ts("/plots/position/depth", "Depth [m]"), ts("/plots/heading", "Heading [deg]")]
        if "AUV_NAV" in have:
            panels.append(ts("/plots/altitude", "Altitude [m]"))
        tabs.append(rrb.Grid(*panels, key(), grid_columns=2, name="Pose"))
        tabs.append(rrb.Grid(*(ts(f"/plots/velocity/{c}", name) for c, name in VELOCITY_COMPONENTS), key(),
                             grid_columns=2, name="Velocity"))
    if "AUV_AUTOPILOT_STATUS" in have:
        tabs.append(rrb.Grid(ts("/plots/autopilot/surge", "Surge [m]"), ts("/plots/autopilot/sway", "Sway [m]"),
                             ts("/plots/autopilot/heave", "Heave [m]"), ts("/plots/autopilot/yaw", "Yaw [deg]"),
                             ts("/plots/autopilot/demand", "Demand [N, N m]"), key(), grid_columns=2,
                             name="Autopilot"))
    if have & {"AUV_THRUSTER_STATE", "AUV_THRUSTER_CMD"}:
        panels = [("/plots/thrusters/command/sent", "Command sent [-1, 1]")] if "AUV_THRUSTER_CMD" in have else []
        if "AUV_THRUSTER_STATE" in have:
            panels += [("/plots/thrusters/command/applied", "Command applied [-1, 1]"),
                       ("/plots/thrusters/thrust", "Thrust [N]"), ("/plots/thrusters/power", "Power [W]"),
                       ("/plots/thrusters/energy", "Energy [J]")]
        # the key names the vehicle's thrusters; without them (a log alone) a legend does, in the first panel
        legend = vehicle is None or not vehicle.thrusters
        tabs.append(rrb.Grid(*(ts(o, n, legend=legend and i == 0) for i, (o, n) in enumerate(panels)), key(),
                             grid_columns=2, name="Thrusters"))
    if "AUV_MISSION_STATUS" in have:
        tabs.append(rrb.Grid(ts("/plots/mission/coverage", "POI coverage [0..1]", legend=True), name="Mission"))
    if vehicle is not None and vehicle.current and "AUV_STATE" in have:
        tabs.append(rrb.Grid(ts(CURRENT_SPEED_ENTITY, "Current at the CG: speed hypot(N, E) [m/s]"),
                             ts(CURRENT_DIRECTION_ENTITY, "Current at the CG: flows towards atan2(E, N) [deg from north]"),
                             grid_columns=1, name="Current"))
    if vehicle is not None and vehicle.origin is not None:
        # OpenStreetMap tiles: the viewer fetches them when this tab is shown, nothing else does
        tabs.append(rrb.MapView(origin="/geo", name="Map", zoom=19.0, background=rrb.MapProvider.OpenStreetMap,
                                overrides={e: [trail_range] for e in GEO_TRACK_ENTITIES}))
    left = rrb.Vertical(rrb.Horizontal(view3d, top), events, row_shares=[3, 1])
    layout = rrb.Horizontal(left, rrb.Tabs(*tabs), column_shares=[3, 2]) if tabs else left
    return rrb.Blueprint(layout, rrb.TimePanel(timeline=TIMELINE), collapse_panels=False)


def open_stream(out_rrd: Optional[Path] = None, *, sinks: Sequence[object] = (), recording_id: Optional[str] = None,
                blueprint: Optional[rrb.Blueprint] = None) -> rr.RecordingStream:
    """A recording stream writing `out_rrd` (and streaming to any extra Rerun sinks), blueprint
    attached as the default. No wall-clock `log_time` timeline: only `sim_time`."""
    all_sinks = ([rr.FileSink(str(out_rrd))] if out_rrd is not None else []) + list(sinks)
    if not all_sinks:
        raise ValueError("a recording needs an output file or a sink")
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
    rec.set_log_time_enabled(False)
    rec.set_sinks(*all_sinks, default_blueprint=blueprint if blueprint is not None else make_blueprint())
    return rec


# ----------------------------------------------------------------------------- recorder

def _has_current(env: dict) -> bool:
    """Whether a scenario's (resolved) environment sets a water current that may not be zero: a
    horizontal constant part, a current against depth with a speed, or a Gauss-Markov current."""
    constant = env.get("current_ned_m_s") or (0.0, 0.0, 0.0)
    profile = env.get("current_profile") or []
    return bool(constant[0] or constant[1] or any(r.get("speed_m_s") for r in profile if isinstance(r, dict))
                or env.get("current_gauss_markov"))


def _camera_fov(camera: Optional[dict]) -> Optional[tuple[float, float]]:
    if not isinstance(camera, dict) or "fov_along_deg" not in camera or "fov_across_deg" not in camera:
        return None
    return float(camera["fov_along_deg"]), float(camera["fov_across_deg"])


def _camera_max_altitude(camera: Optional[dict], seabed_depth_m: Optional[float]) -> float:
    """The schema's rule: max_altitude_m, else 1.25 x the mapping altitude."""
    if not isinstance(camera, dict):
        return math.inf
    if camera.get("max_altitude_m") is not None:
        return float(camera["max_altitude_m"])
    if camera.get("altitude_m") is not None:
        return 1.25 * float(camera["altitude_m"])
    if camera.get("depth_m") is not None and seabed_depth_m is not None:
        return 1.25 * (float(seabed_depth_m) - float(camera["depth_m"]))
    return math.inf


@dataclass
class _MissionState:
    phase: Optional[int] = None
    current_poi: Optional[int] = None
    coverage_step: dict = field(default_factory=dict)   # POI id -> last reported 10 % step
    failed_pois: set = field(default_factory=set)
    ended: bool = False


class Recorder:
    """Logs decoded bus messages into a Rerun recording stream.

    pose_source: "auto" (AUV_NAV drives /auv/body until the first AUV_STATE, AUV_STATE from then
    on), "state" or "nav". flush_period_s: simulation time between column sends; None leaves
    flushing to the caller (`flush()`). Either way a buffer is sent when it holds max_rows rows.
    trail_step_m: path resolution. record_period_s: the thinning of rows (RECORD_PERIOD_S; 0 records
    every message).
    """

    def __init__(self, rec: rr.RecordingStream, vehicle: Optional[VehicleInfo] = None, *,
                 flush_period_s: Optional[float] = 1.0, max_rows: int = 4096, trail_step_m: float = 0.01,
                 pose_source: str = "auto", record_period_s: float = RECORD_PERIOD_S) -> None:
        if pose_source not in ("auto", "state", "nav"):
            raise ValueError(f"pose_source must be auto, state or nav, not {pose_source!r}")
        if not (math.isfinite(record_period_s) and record_period_s >= 0.0):
            raise ValueError(f"record_period_s must be >= 0 s, not {record_period_s!r}")
        self.rec = rec
        self.vehicle = vehicle or VehicleInfo()
        self.flush_period_us = int(round(flush_period_s * 1e6)) if flush_period_s is not None else None
        self.record_period_us = int(round(record_period_s * 1e6))
        self._next_due: dict[str, int] = {}     # channel -> utime from which its next row is due
        self._held: dict[str, tuple] = {}       # channel -> (utime, message or raw bytes, decoder) not yet recorded
        self.max_rows = max_rows
        self.pose_source = pose_source
        self.messages: dict[str, int] = {}
        self.undecodable = 0   # encoded messages (on_encoded) that did not decode
        self._event_bytes: dict[str, _EventBytes] = {}
        self._buffers: dict[str, _Buffer] = {}
        self._last_flush_utime: Optional[int] = None
        self._seen_state = False
        self._closed = False
        self._trails = {e: _Trail(self._buffer(e, _segments, 6), trail_step_m) for e in TRAJECTORY_ENTITIES}
        self._thruster_index: dict[tuple, tuple] = {}  # names -> (indices into the message, unit directions)
        self._series_names: dict[str, tuple] = {}
        self._autopilot_dofs: set[str] = set()
        self._nav_pose = [None, None, None, 0.0, 0.0, 0.0]  # last valid n, e, d, roll, pitch, yaw
        self._reference_key: Optional[tuple] = None
        self._watchdog: Optional[bool] = None
        self._fault: Optional[int] = None
        self._mission = _MissionState()
        self._detections: list[tuple[int, tuple]] = []
        self._seabed_logged = False
        self._seabed_pending: Optional[tuple] = None  # the vehicle's seabed, laid at the first message
        self._plan_shown: set[str] = set()            # plan entities the newest plan drew
        self._last_footprint: Optional[tuple[float, float, float]] = None
        self._last_swath: Optional[tuple[float, float]] = None
        self._first_utime: Optional[int] = None
        self._current_on = False                      # a current not zero has been recorded
        self._current_zero: Optional[tuple[int, int]] = None   # (first, last) utime of zero current before it
        self._current_direction: Optional[float] = None        # the last direction drawn [deg], unwrapped
        self._heading_deg: Optional[float] = None   # the last true heading drawn [deg], unwrapped
        self._nav_heading_deg: Optional[float] = None  # the last navigation heading drawn [deg], unwrapped
        self._yaw_measured_deg: Optional[float] = None  # the autopilot's last measured yaw drawn [deg]
        self._found_targets: dict[int, tuple[int, float]] = {}   # target id -> (POI id, error [m])
        self._targets_missed_logged = False
        origin = self.vehicle.origin
        self._geo_next_us: Optional[int] = None
        if origin is not None:
            self._geo_trails = {e: _Trail(self._buffer(e, _geo_segments(origin), 6), GEO_TRAIL_STEP_M)
                                for e in GEO_TRACK_ENTITIES}
        self._handlers = {
            "AUV_STATE": self._on_state, "AUV_NAV": self._on_nav, "AUV_THRUSTER_STATE": self._on_thruster_state,
            "AUV_THRUSTER_CMD": self._on_thruster_cmd, "AUV_REFERENCE": self._on_reference,
            "AUV_AUTOPILOT_STATUS": self._on_autopilot_status, "AUV_MISSION_PLAN": self._on_mission_plan,
            "AUV_MISSION_STATUS": self._on_mission_status, "AUV_POI_DETECTION": self._on_poi_detection,
        }
        self._log_static()

    # ------------------------------------------------------------------ public
    def on_message(self, channel: str, msg) -> None:
        """Records one decoded message of `channel` (prefix removed). Other channels are ignored."""
        handler = self._handlers.get(channel)
        if handler is None or self._closed:
            return
        self.messages[channel] = self.messages.get(channel, 0) + 1
        self._handle(channel, handler, int(msg.utime), msg)

    def on_encoded(self, channel: str, data: bytes, decode: Callable[[bytes], object]) -> None:
        """Records one encoded message: as on_message(channel, decode(data)), but a message the
        thinning leaves out of a rows-only channel is not decoded (the last one is kept, to be
        recorded at close)."""
        handler = self._handlers.get(channel)
        if handler is None or self._closed:
            return
        self.messages[channel] = self.messages.get(channel, 0) + 1
        events = self._event_bytes.get(channel) if channel in EVENT_FIELDS else None
        if self.record_period_us and (channel in ROWS_ONLY_CHANNELS or events is not None):
            utime = _UTIME.unpack_from(data, 8)[0]   # utime_of, inline: this runs for most messages
            due = self._next_due.get(channel)
            if due is not None and utime < due and (events is None or events.same(data)):
                # a row of this channel came before, so the first message's work is done
                if self.flush_period_us is not None or self._seabed_pending is not None:
                    self._before(utime)
                    self._after(utime)
                self._held[channel] = (utime, data, decode)
                return
        msg = self._decode(channel, data, decode)
        if msg is None:
            return
        if channel in EVENT_FIELDS and (events is None or not events.same(data)):
            self._event_bytes[channel] = _EventBytes(msg, data, EVENT_FIELDS[channel])
        self._handle(channel, handler, int(msg.utime), msg)

    def _decode(self, channel: str, data: bytes, decode: Callable[[bytes], object]):
        """The decoded message, or None for one that does not decode (counted: `undecodable`)."""
        try:
            return decode(data)
        except Exception:  # noqa: BLE001 - a corrupt event is skipped, as auvbus.eventlog does
            self.undecodable += 1
            self.messages[channel] -= 1
            return None

    def _due(self, channel: str, utime: int, peek: bool = False) -> bool:
        """Whether a row of `channel` is due at `utime` (the first message, then the first one at
        least record_period_s after the last row); a due one (unless `peek`) moves the next due time."""
        due = self._next_due.get(channel)
        if due is not None and utime < due:
            return False
        if not peek:
            self._next_due[channel] = utime + self.record_period_us
        return True

    def _before(self, utime: int) -> None:
        """What every message does first: the periodic flush, the things laid at the first message."""
        if self.flush_period_us is not None:
            last = self._last_flush_utime
            if last is None:
                self._last_flush_utime = utime
            elif utime - last >= self.flush_period_us:
                self.flush()
                self._last_flush_utime = utime
        if self._first_utime is None:
            self._first_utime = utime
            self._log_mission_static(utime)

    def _after(self, utime: int) -> None:
        """What every message does last: the seabed is laid at the first message unless a plan re-laid it."""
        if self._seabed_pending is not None:
            self._log_seabed(utime, *self._seabed_pending)

    def _handle(self, channel: str, handler, utime: int, msg, force: bool = False) -> None:
        self._before(utime)
        try:
            self._dispatch(channel, handler, utime, msg, force)
        finally:
            self._after(utime)

    def _dispatch(self, channel: str, handler, utime: int, msg, force: bool) -> None:
        if not self.record_period_us or channel not in self._held_channels:
            handler(utime, msg)
            return
        if force or self._due(channel, utime):
            self._held.pop(channel, None)
            self._next_due[channel] = utime + self.record_period_us
            if channel in SAMPLED_CHANNELS:
                handler(utime, msg, True)
            else:
                handler(utime, msg)
        else:
            self._held[channel] = (utime, msg, None)
            if channel in SAMPLED_CHANNELS:
                handler(utime, msg, False)   # its events; no rows

    _held_channels = ROWS_ONLY_CHANNELS | SAMPLED_CHANNELS

    def _record_held(self) -> None:
        """The last message of each thinned channel, if the thinning left it out: recorded now."""
        held, self._held = self._held, {}
        for channel, (utime, msg, decode) in sorted(held.items(), key=lambda kv: kv[1][0]):
            if decode is not None:
                msg = self._decode(channel, msg, decode)
            if msg is not None:
                self._handle(channel, self._handlers[channel], utime, msg, force=True)

    def flush(self) -> None:
        """Sends every buffered row to the stream."""
        for b in self._buffers.values():
            b.send(self.rec)

    def close(self, timeout_s: float = 30.0) -> None:
        """Sends what is buffered, flushes the stream and closes its sinks (the .rrd gets its footer)."""
        if self._closed:
            return
        try:
            self._record_held()
            if self._seabed_pending is not None:  # no message at all: no timeline, the seabed is static
                self._log_seabed(None, *self._seabed_pending)
            self.flush()
            self.rec.flush(timeout_sec=timeout_s)
        except RuntimeError as e:  # e.g. a viewer that never answered: the file sink still gets everything
            print(f"viz: flushing the recording: {e}", file=sys.stderr)
        finally:
            self._closed = True
            self.rec.disconnect()

    # ------------------------------------------------------------------ plumbing
    def _buffer(self, entity: str, make, width: int) -> _Buffer:
        b = self._buffers.get(entity)
        if b is None:
            b = self._buffers[entity] = _Buffer(entity, make, width)
        elif b.width != width:  # e.g. a different number of thrusters: send the old rows first
            b.send(self.rec)
            b.width = width
        return b

    def _row(self, entity: str, utime: int, values: Sequence[float], make=_scalars) -> None:
        b = self._buffers.get(entity)
        if b is None or b.width != len(values):
            b = self._buffer(entity, make, len(values))
        b.utimes.append(utime)
        b.rows.append(values)
        if len(b.rows) >= self.max_rows:
            b.send(self.rec)

    def _series(self, entity: str, names: Sequence[str], colors: Optional[Sequence] = None,
                widths: Optional[Sequence[float]] = None) -> None:
        """Static legend of a multi-series entity (names, colours, widths), logged when the names change."""
        key = tuple(names)
        if self._series_names.get(entity) != key:
            self._series_names[entity] = key
            self.rec.log(entity, rr.SeriesLines(names=list(key), colors=colors, widths=widths), static=True)

    def _thruster_series(self, entity: str, names: Sequence[str], labels: Optional[Sequence[str]] = None,
                         extra: Sequence[tuple[str, tuple]] = ()) -> None:
        """Static legend of a per-thruster entity: each thruster in its DOF's colour
        (thruster_series_style), then `extra` (name, colour) entries such as the total."""
        key = (*(labels or names), *(n for n, _c in extra))
        if self._series_names.get(entity) == key:
            return
        style = thruster_series_style(self.vehicle, names)
        if style is None:
            self._series(entity, key)
            return
        colors, widths = style
        self._series(entity, key, [*colors, *(c for _n, c in extra)],
                     [*widths, *(THRUSTER_WIDTH_OTHER_UI for _e in extra)])

    def _text(self, entity: str, utime: int, text: str, level: str = "INFO") -> None:
        self.rec.set_time(TIMELINE, duration=np.timedelta64(utime, "us"))
        self.rec.log(entity, rr.TextLog(text, level=level))

    def _log_static(self) -> None:
        v, rec = self.vehicle, self.rec
        rec.log("/", rr.ViewCoordinates.FRD, static=True)  # NED world: x forward = north, y right = east, z down
        rec.log("/auv/body", rr.TransformAxes3D(0.3 * v.length_m), static=True)
        rec.log("/auv/body/hull", rr.Ellipsoids3D(half_sizes=[[v.length_m / 2, v.diameter_m / 2, v.diameter_m / 2]],
                                                   colors=[COLOR_HULL], fill_mode=rr.components.FillMode.Solid,
                                                   labels=[v.name], show_labels=False), static=True)
        # the marker: a dot of a fixed size on screen at the CG, the vehicle seen from any distance
        rec.log("/auv/body/marker", rr.Points3D([[0.0, 0.0, 0.0]], radii=_ui(MARKER_RADIUS_UI), colors=[COLOR_HULL]),
                static=True)
        for entity, color in zip(TRAJECTORY_ENTITIES, (COLOR_TRUTH, COLOR_NAV)):
            rec.log(entity, rr.LineStrips3D.from_fields(colors=[color], radii=_ui(TRACK_WIDTH_UI)), static=True)
        if v.origin is not None:
            for entity, color in zip(GEO_TRACK_ENTITIES, (COLOR_TRUTH, COLOR_NAV)):
                rec.log(entity, rr.GeoLineStrings.from_fields(colors=[color], radii=_ui(TRACK_WIDTH_UI)), static=True)
            rec.log("/geo/vehicle", rr.GeoPoints.from_fields(colors=[COLOR_HULL], radii=_ui(MARKER_RADIUS_UI)),
                    static=True)
        for entity, color in ((FOOTPRINT_ENTITY, COLOR_FOOTPRINT), (SWATH_ENTITY, COLOR_SWATH)):
            if (entity == FOOTPRINT_ENTITY and v.camera_fov_deg is not None) or \
                    (entity == SWATH_ENTITY and v.swath_width_m is not None):
                rec.log(entity, rr.Boxes3D.from_fields(colors=[color], fill_mode=rr.components.FillMode.Solid),
                        static=True)
        if v.thrusters:
            rec.log("/auv/body/thrusters", rr.Arrows3D.from_fields(
                origins=[t.position_body_m for t in v.thrusters], labels=[t.name for t in v.thrusters],
                colors=[COLOR_THRUST], show_labels=False), static=True)
        # one colour per source in every panel: truth blue, navigation orange
        quantities = ("/plots/position/north", "/plots/position/east", "/plots/position/depth", "/plots/heading",
                      *(f"/plots/velocity/{c}" for c, _name in VELOCITY_COMPONENTS))
        for base in quantities:
            rec.log(base + "/truth", rr.SeriesLines(names=["truth"], colors=[COLOR_TRUTH]), static=True)
            rec.log(base + "/nav", rr.SeriesLines(names=["nav"], colors=[COLOR_NAV]), static=True)
        rec.log("/plots/altitude/nav", rr.SeriesLines(names=["nav"], colors=[COLOR_NAV]), static=True)
        rec.log(KEY_ENTITY, rr.TextDocument(key_text(v), media_type=rr.MediaType.MARKDOWN), static=True)
        if v.seabed_depth_m is not None:  # on the timeline (each plan re-lays it): at the first message
            self._seabed_logged = True
            self._seabed_pending = (v.seabed_depth_m, v.initial_position_ned_m[:2], 25.0)

    def _log_mission_static(self, utime: int) -> None:
        """At the first message: the survey area and the hidden targets, none found yet (on the
        timeline: their state changes when they are found or missed)."""
        v, rec = self.vehicle, self.rec
        depth = v.seabed_depth_m if v.seabed_depth_m is not None else 0.0
        if v.survey_area is not None:
            from viz.geo import rectangle_ne
            ring = [[float(c[0]), float(c[1]), depth - 0.03] for c in rectangle_ne(*v.survey_area)]
            rec.log("/mission/survey/area", rr.LineStrips3D([ring + ring[:1]], colors=[COLOR_SWATH[:3]],
                                                            radii=_ui(1.0)), static=True)
            if v.origin is not None:
                rec.log("/geo/mission/survey_area", rr.GeoLineStrings(lat_lon=[v.origin.lat_lon(ring + ring[:1])],
                                                                      colors=[COLOR_SWATH[:3]], radii=_ui(1.0)),
                        static=True)
        if v.hidden_targets:
            self._log_targets(utime)

    def _log_targets(self, utime: int, missed: bool = False) -> None:
        """The hidden targets on the seabed: grey until found, white once found, red when the mission
        ended without finding them (labelled then, as their rectangle labels the found ones)."""
        v = self.vehicle
        depth = v.seabed_depth_m if v.seabed_depth_m is not None else 0.0
        grey = (120, 120, 120)
        colors, labels = [], []
        for tid, _n, _e in v.hidden_targets:
            found = tid in self._found_targets
            colors.append(COLOR_TARGET if found else COLOR_TARGET_MISSED if missed else grey)
            labels.append(f"T{tid} missed" if missed and not found else "")
        self.rec.set_time(TIMELINE, duration=np.timedelta64(utime, "us"))
        positions = [[n, e, depth - 0.05] for _t, n, e in v.hidden_targets]
        self.rec.log("/mission/targets", rr.Points3D(positions, radii=_ui(POINT_RADIUS_UI), colors=colors,
                                                     labels=labels))
        if v.origin is not None:
            self.rec.log("/geo/mission/targets", rr.GeoPoints(lat_lon=v.origin.lat_lon(positions),
                                                             radii=_ui(POINT_RADIUS_UI), colors=colors))

    def _log_seabed(self, utime: Optional[int], depth: float, centre_ne: Sequence[float], half_extent: float) -> None:
        """Seabed and surface planes from `utime` on (static when None: a recording without messages)."""
        self._seabed_logged = True
        self._seabed_pending = None
        static = utime is None
        if not static:
            self.rec.set_time(TIMELINE, duration=np.timedelta64(utime, "us"))
        c = [float(centre_ne[0]), float(centre_ne[1])]
        self.rec.log("/world/seabed", rr.Boxes3D(centers=[[*c, depth]], half_sizes=[[half_extent, half_extent, 0.01]],
                                                 colors=[(120, 100, 70, 140)], fill_mode=rr.components.FillMode.Solid,
                                                 labels=[f"seabed {depth:g} m"], show_labels=False), static=static)
        self.rec.log("/world/surface", rr.Boxes3D(centers=[[*c, 0.0]], half_sizes=[[half_extent, half_extent, 0.0]],
                                                  colors=[(80, 160, 255, 60)]), static=static)

    def _pose_row(self, utime: int, position: Sequence[float], quat_xyzw: Sequence[float]) -> None:
        self._row("/auv/body", utime, (*position, *quat_xyzw), _pose)
        origin = self.vehicle.origin
        if origin is not None and (self._geo_next_us is None or utime >= self._geo_next_us):
            self._geo_next_us = utime + int(GEO_PERIOD_S * 1e6)
            self._row("/geo/vehicle", utime, tuple(position), _geo_points(origin))

    # ------------------------------------------------------------------ channels
    def _on_state(self, utime: int, m) -> None:
        p = m.position_ned
        q = m.quat_wxyz_ned_body
        p = (p[0], p[1], p[2])
        if not _finite(p):
            return
        self._seen_state = True
        if self.pose_source != "nav" and _finite(q):
            self._pose_row(utime, p, (q[1], q[2], q[3], q[0]))
        self._trails["/auv/state/trajectory"].add(utime, p)
        if self.vehicle.origin is not None:
            self._geo_trails["/geo/track/truth"].add(utime, p)
        current = getattr(m, "current_ned", None)   # a message of a type without it: no current drawn
        if current is not None:
            self._current(utime, p, current)
        if self._mission.phase == Phase.MAPPING:
            self._footprint(utime, p, m.rpy[2])
        elif self._mission.phase == Phase.SURVEY and self._reference_key is not None and \
                self._reference_key[0] == Mode.TRACK_LINE:
            self._swath(utime, p, m.rpy[2])
        else:
            self._last_swath = None
        row = self._row
        row("/plots/position/north/truth", utime, (p[0],))
        row("/plots/position/east/truth", utime, (p[1],))
        row("/plots/position/depth/truth", utime, (p[2],))
        self._heading_deg = _unwrapped_deg(m.rpy[2] * DEG, self._heading_deg)
        row("/plots/heading/truth", utime, (self._heading_deg,))
        self._velocity_rows(utime, m.velocity_body, "truth")

    def _velocity_rows(self, utime: int, velocity_body: Sequence[float], source: str) -> None:
        """u, v, w and |V| of the body velocity [m/s], one entity each (its panel), of `source`."""
        u, v, w = velocity_body
        row = self._row
        row("/plots/velocity/u/" + source, utime, (u,))
        row("/plots/velocity/v/" + source, utime, (v,))
        row("/plots/velocity/w/" + source, utime, (w,))
        row("/plots/velocity/speed/" + source, utime, (math.sqrt(u * u + v * v + w * w),))

    def _current(self, utime: int, p: tuple, current: Sequence[float]) -> None:
        """The horizontal current at the CG: its speed and direction, an arrow from the CG. Nothing
        while it has been zero from the start (a run without a current draws none of it); at the
        first current that is not zero, its speed's zero from the start until then."""
        n, e = float(current[0]), float(current[1])
        if not (math.isfinite(n) and math.isfinite(e)):
            return
        speed = math.hypot(n, e)
        if not self._current_on:
            if speed == 0.0:
                zero = self._current_zero
                self._current_zero = (utime, utime) if zero is None else (zero[0], utime)
                return
            self._current_on = True
            self.rec.log(CURRENT_SPEED_ENTITY, rr.SeriesLines(names=["speed"], colors=[COLOR_CURRENT]), static=True)
            self.rec.log(CURRENT_DIRECTION_ENTITY, rr.SeriesLines(names=["towards"], colors=[COLOR_CURRENT]),
                         static=True)
            self.rec.log(CURRENT_ENTITY, rr.Arrows3D.from_fields(
                colors=[COLOR_CURRENT], radii=_ui(TRACK_WIDTH_UI), show_labels=False,
                labels=[f"current (1 hull length = {CURRENT_REFERENCE_M_S:g} m/s)"]), static=True)
            if self._current_zero is not None:
                for t in sorted(set(self._current_zero)):
                    self._row(CURRENT_SPEED_ENTITY, t, (0.0,))
        self._row(CURRENT_SPEED_ENTITY, utime, (speed,))
        if speed > 0.0:   # at rest the current has no direction
            towards = math.degrees(math.atan2(e, n))
            last = self._current_direction
            if last is not None:   # unwrapped: no jump of 360 deg where it turns through south
                towards = last + math.remainder(towards - last, 360.0)
            self._current_direction = towards
            self._row(CURRENT_DIRECTION_ENTITY, utime, (towards,))
        k = self.vehicle.current_arrow_scale_s()
        self._row(CURRENT_ENTITY, utime, (p[0], p[1], p[2], n * k, e * k, 0.0), _world_arrows)

    def _on_nav(self, utime: int, m) -> None:
        valid, row, pose = m.valid, self._row, self._nav_pose
        p = m.position_ned
        if valid & VALID_POSITION and math.isfinite(p[0]) and math.isfinite(p[1]):
            pose[0], pose[1] = p[0], p[1]
            row("/plots/position/north/nav", utime, (p[0],))
            row("/plots/position/east/nav", utime, (p[1],))
        if valid & VALID_DEPTH and math.isfinite(m.depth):
            pose[2] = p[2] if math.isfinite(p[2]) else m.depth
            row("/plots/position/depth/nav", utime, (m.depth,))
        if valid & VALID_ATTITUDE and _finite(m.rpy):
            pose[3], pose[4], pose[5] = m.rpy
            near = self._heading_deg if self._heading_deg is not None else self._nav_heading_deg
            self._nav_heading_deg = _unwrapped_deg(m.rpy[2] * DEG, near)
            row("/plots/heading/nav", utime, (self._nav_heading_deg,))
        if valid & VALID_ALTITUDE and math.isfinite(m.altitude):
            row("/plots/altitude/nav", utime, (m.altitude,))
            if not self._seabed_logged and valid & VALID_DEPTH and math.isfinite(m.depth):
                self._log_seabed(utime, m.depth + m.altitude, (pose[0] or 0.0, pose[1] or 0.0), 25.0)
        if valid & VALID_VELOCITY and _finite(m.velocity_body):
            self._velocity_rows(utime, m.velocity_body, "nav")
        if pose[0] is not None and pose[2] is not None:
            position = (pose[0], pose[1], pose[2])
            self._trails["/auv/nav/trajectory"].add(utime, position)
            if self.vehicle.origin is not None:
                self._geo_trails["/geo/track/nav"].add(utime, position)
            if self.pose_source == "nav" or (self.pose_source == "auto" and not self._seen_state):
                self._pose_row(utime, position, quat_xyzw_from_rpy(pose[3], pose[4], pose[5]))

    def _on_thruster_state(self, utime: int, m, sample: bool = True) -> None:
        if m.watchdog_tripped != self._watchdog:
            if m.watchdog_tripped:
                self._text("/auv/thrusters", utime, "watchdog tripped: commands stale, thrusters held at zero", "WARN")
            elif self._watchdog is not None:
                self._text("/auv/thrusters", utime, "watchdog released: commands fresh again")
            self._watchdog = bool(m.watchdog_tripped)
        if not sample:
            return
        names = tuple(m.names)
        row = self._row
        thrusters = self._thruster_series
        thrusters("/plots/thrusters/command/applied", names)
        thrusters("/plots/thrusters/thrust", names)
        thrusters("/plots/thrusters/power", names)
        thrusters("/plots/thrusters/energy", names, extra=(("total", COLOR_TOTAL),))
        row("/plots/thrusters/command/applied", utime, tuple(m.command_applied))
        row("/plots/thrusters/thrust", utime, tuple(m.thrust))
        row("/plots/thrusters/power", utime, tuple(m.power))
        row("/plots/thrusters/energy", utime, (*m.energy, m.energy_total))
        if self.vehicle.thrusters:
            index, dirs = self._thrusters_for(names)
            thrust = m.thrust
            vectors = []
            for i, d in zip(index, dirs):
                f = thrust[i] if i >= 0 and math.isfinite(thrust[i]) else 0.0
                vectors += (d[0] * f, d[1] * f, d[2] * f)
            row("/auv/body/thrusters", utime, vectors, _arrows)

    def _thrusters_for(self, names: tuple) -> tuple:
        """Per vehicle thruster: its index in the message (-1 if absent) and direction scaled to m/N."""
        cached = self._thruster_index.get(names)
        if cached is None:
            scale = self.vehicle.arrow_scale_m_per_n()
            pos = {n: i for i, n in enumerate(names)}
            dirs = []
            for t in self.vehicle.thrusters:
                norm = math.sqrt(sum(c * c for c in t.direction_body)) or 1.0
                dirs.append(tuple(c / norm * scale for c in t.direction_body))
            cached = self._thruster_index[names] = (tuple(pos.get(t.name, -1) for t in self.vehicle.thrusters),
                                                    tuple(dirs))
        return cached

    def _on_thruster_cmd(self, utime: int, m) -> None:
        self._thruster_series("/plots/thrusters/command/sent", tuple(m.names))
        self._row("/plots/thrusters/command/sent", utime, tuple(m.command))

    def _on_reference(self, utime: int, m) -> None:
        key = (m.mode, tuple(m.pose_ned), m.heading, tuple(m.line_start_ned), tuple(m.line_end_ned), m.speed,
               m.heading_policy, m.enable_surge, m.enable_sway, m.enable_heave, m.enable_yaw)
        if key == self._reference_key:
            return
        self._reference_key = key
        self.rec.set_time(TIMELINE, duration=np.timedelta64(utime, "us"))
        dofs = ",".join(d for d, on in zip(("surge", "sway", "heave", "yaw"),
                                           (m.enable_surge, m.enable_sway, m.enable_heave, m.enable_yaw)) if on)
        p = [float(x) for x in m.pose_ned]
        # the 3D view gets the short name "ref" (it often sits on the vehicle); the event log the
        # whole reference, rounded to 0.1 m, 0.01 m/s and 1 deg
        if m.mode in (Mode.HOLD_POSE, Mode.SURGE_SPEED):
            what = "hold pose" if m.mode == Mode.HOLD_POSE else f"surge {m.speed:.2f} m/s at depth"
            label = f"{what} {_ned_text(p)} heading {m.heading * DEG:.0f} deg"
            if _finite(p):
                self.rec.log("/auv/reference/pose", rr.Points3D([p], radii=_ui(POINT_RADIUS_UI), colors=[COLOR_REFERENCE],
                                                                labels=["ref"]))
            self.rec.log("/auv/reference/line", rr.Clear(recursive=False))
        elif m.mode == Mode.TRACK_LINE:
            a, b = [float(x) for x in m.line_start_ned], [float(x) for x in m.line_end_ned]
            label = f"track line {_ned_text(a)} -> {_ned_text(b)} at {m.speed:.2f} m/s"
            if _finite(a + b):
                self.rec.log("/auv/reference/line", rr.LineStrips3D([[a, b]], colors=[COLOR_REFERENCE],
                                                                    radii=_ui(TRACK_WIDTH_UI), labels=["ref"]))
            self.rec.log("/auv/reference/pose", rr.Clear(recursive=False))
        else:
            label = "idle"
            self.rec.log("/auv/reference/pose", rr.Clear(recursive=False))
            self.rec.log("/auv/reference/line", rr.Clear(recursive=False))
        self.rec.log("/auv/reference", rr.TextLog(f"reference: {label}; DOFs {dofs or 'none'}", level="INFO"))

    def _on_autopilot_status(self, utime: int, m, sample: bool = True) -> None:
        if m.fault != self._fault:
            if m.fault:
                self._text("/auv/autopilot", utime, f"autopilot fault {m.fault}: {m.fault_text}", "WARN")
            elif self._fault is not None:
                self._text("/auv/autopilot", utime, "autopilot fault cleared")
            self._fault = m.fault
        if not sample:
            return
        row = self._row
        names = tuple(m.dof_names)
        for i, dof in enumerate(names):
            if not m.enabled[i]:
                continue
            k = DEG if dof == "yaw" else 1.0
            base = "/plots/autopilot/" + dof
            if dof not in self._autopilot_dofs:   # its legend: reference green, measured orange, error grey
                self._autopilot_dofs.add(dof)
                for part, color in (("reference", COLOR_REFERENCE), ("measured", COLOR_NAV), ("error", COLOR_ERROR)):
                    self.rec.log(f"{base}/{part}", rr.SeriesLines(names=[part], colors=[color]), static=True)
            reference, measured = m.reference[i] * k, m.measured[i] * k
            if dof == "yaw":   # on the true heading's branch, the reference on the measured value's
                near = self._heading_deg if self._heading_deg is not None else self._yaw_measured_deg
                measured = self._yaw_measured_deg = _unwrapped_deg(measured, near)
                reference = _unwrapped_deg(reference, measured)
            row(base + "/reference", utime, (reference,))
            row(base + "/measured", utime, (measured,))
            row(base + "/error", utime, (m.error[i] * k,))   # the autopilot's error: already the wrapped difference
        self._series("/plots/autopilot/demand", names,
                     [DOF_COLORS[n] for n in names] if all(n in DOF_COLORS for n in names) else None)
        row("/plots/autopilot/demand", utime, tuple(m.demand))

    def _on_mission_plan(self, utime: int, m) -> None:
        """The plan from its utime on: legs, waypoints and POI rectangles replace the previous
        plan's; what this plan has none of is cleared, so scrubbing shows the plan of that time."""
        self.rec.set_time(TIMELINE, duration=np.timedelta64(utime, "us"))
        wps = [[float(c) for c in w] for w in m.waypoints_ned]
        legs = [[wps[i - 1], wps[i]] for i in range(1, len(wps))]
        colors = [COLOR_PLAN_MAPPING if m.leg_poi[i] >= 0 else COLOR_PLAN_OTHER for i in range(1, len(wps))]
        self._plan_entity("/mission/plan/legs", rr.LineStrips3D(legs, colors=colors, radii=_ui(TRACK_WIDTH_UI))
                          if legs else None)
        self._plan_entity("/mission/plan/waypoints",
                          rr.Points3D(wps, radii=_ui(0.6 * POINT_RADIUS_UI), colors=[COLOR_PLAN_OTHER]) if wps else None)
        origin = self.vehicle.origin
        if origin is not None:
            self._plan_entity("/geo/plan/legs", rr.GeoLineStrings(
                lat_lon=[origin.lat_lon(leg) for leg in legs], colors=colors, radii=_ui(TRACK_WIDTH_UI))
                if legs else None)
        pois = None
        if m.num_pois:
            centres = [[float(c) for c in p] for p in m.poi_center_ned]
            quats = [rr.Quaternion(xyzw=[0.0, 0.0, math.sin(h / 2), math.cos(h / 2)]) for h in m.poi_heading]
            halves = [[l / 2, w / 2, 0.02] for l, w in zip(m.poi_length, m.poi_width)]
            pois = rr.Boxes3D(centers=centres, half_sizes=halves, quaternions=quats, colors=[COLOR_POI],
                              radii=_ui(TRACK_WIDTH_UI), labels=[f"POI {i}" for i in m.poi_id],
                              fill_mode=rr.components.FillMode.MajorWireframe)
        self._plan_entity("/mission/plan/pois", pois)
        if origin is not None:
            from viz.geo import rectangle_ne
            rings = []
            for c, length, width, h in zip(m.poi_center_ned, m.poi_length, m.poi_width, m.poi_heading):
                corners = rectangle_ne(c, length, width, h)
                rings.append(origin.lat_lon(np.vstack([corners, corners[:1]])))
            self._plan_entity("/geo/plan/pois", rr.GeoLineStrings(lat_lon=rings, colors=[COLOR_POI],
                                                                  radii=_ui(TRACK_WIDTH_UI)) if rings else None)
        points = wps + [[float(c) for c in p] for p in m.poi_center_ned]
        depth = self.vehicle.seabed_depth_m
        if points and depth is not None:
            ne = np.asarray(points)[:, :2]
            lo, hi = ne.min(axis=0), ne.max(axis=0)
            half = 0.5 * float(np.max(hi - lo)) + 10.0
            self._log_seabed(utime, depth, (lo + hi) / 2, max(half, 25.0))
        self._text("/mission/plan", utime, f"plan: {len(wps)} waypoints, {m.num_pois} POIs "
                                           f"({', '.join(str(i) for i in m.poi_id) or 'none'})")

    def _plan_entity(self, entity: str, archetype) -> None:
        """One plan entity at the current time: drawn, or cleared when the plan has none of it
        (an entity no plan drew yet is not created)."""
        if archetype is not None:
            self.rec.log(entity, archetype)
            self._plan_shown.add(entity)
        elif entity in self._plan_shown:
            self.rec.log(entity, rr.Clear(recursive=False))
            self._plan_shown.discard(entity)

    def _footprint(self, utime: int, p: tuple, yaw: float) -> None:
        """The downward camera's footprint on the seabed: 2 h tan(fov / 2) along and across the
        heading, h the true altitude; one every FOOTPRINT_STEP_M of travel or FOOTPRINT_STEP_RAD."""
        fov, seabed = self.vehicle.camera_fov_deg, self.vehicle.seabed_depth_m
        altitude = seabed - p[2] if seabed is not None else None
        if fov is None or altitude is None or not 0.0 < altitude <= self.vehicle.camera_max_altitude_m:
            return
        last = self._last_footprint
        if last is not None and math.hypot(p[0] - last[0], p[1] - last[1]) < FOOTPRINT_STEP_M and \
                abs(math.remainder(yaw - last[2], 2 * math.pi)) < FOOTPRINT_STEP_RAD:
            return
        self._last_footprint = (p[0], p[1], yaw)
        along = altitude * math.tan(math.radians(fov[0]) / 2.0)
        across = altitude * math.tan(math.radians(fov[1]) / 2.0)
        self._row(FOOTPRINT_ENTITY, utime, (p[0], p[1], seabed - 0.02, along, across, 0.0,
                                            0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)), _flat_boxes)

    def _swath(self, utime: int, p: tuple, heading: float) -> None:
        """The survey sensor's swath on the seabed while surveying: a piece of swath_width_m across
        the track per SWATH_STEP_M of travel along the heading while a line is tracked (lanes and
        the transits between them; not the turns on the spot or a sideways transfer), from the
        last piece's end to here."""
        width, seabed = self.vehicle.swath_width_m, self.vehicle.seabed_depth_m
        if width is None or seabed is None:
            return
        last = self._last_swath
        if last is None:
            self._last_swath = (p[0], p[1])
            return
        dn, de = p[0] - last[0], p[1] - last[1]
        step = math.hypot(dn, de)
        if step < SWATH_STEP_M:
            return
        self._last_swath = (p[0], p[1])
        yaw = math.atan2(de, dn)
        if abs(math.remainder(yaw - heading, math.pi)) > SWATH_ALONG_RAD:
            return   # moving sideways: a transfer between lanes
        self._row(SWATH_ENTITY, utime, (last[0] + dn / 2, last[1] + de / 2, seabed - 0.01, step / 2, width / 2, 0.0,
                                        0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)), _flat_boxes)

    def _on_mission_status(self, utime: int, m, sample: bool = True) -> None:
        st = self._mission
        ids = tuple(m.poi_id)
        if ids and sample:
            self._series("/plots/mission/coverage", [f"POI {i}" for i in ids])
            self._row("/plots/mission/coverage", utime, tuple(m.poi_coverage))
        if m.phase != st.phase:
            name = Phase(m.phase).name if 0 <= m.phase <= max(Phase) else str(m.phase)
            self._text("/mission/status", utime, f"phase {name} (POI {m.current_poi}, leg {m.current_leg})")
            st.phase = m.phase
        if m.current_poi != st.current_poi:
            if m.current_poi >= 0:
                self._text("/mission/status", utime, f"current POI {m.current_poi}")
            st.current_poi = m.current_poi
        for pid, cov, failed in zip(ids, m.poi_coverage, m.poi_failed):
            step = int(math.floor(cov * 10 + 1e-9)) if math.isfinite(cov) else 0
            if step > st.coverage_step.get(pid, 0):
                st.coverage_step[pid] = step
                self._text("/mission/status", utime, f"POI {pid} coverage {100 * cov:.0f} %")
            if failed and pid not in st.failed_pois:
                st.failed_pois.add(pid)
                self._text("/mission/status", utime, f"POI {pid} failed: its legs timed out", "WARN")
        if (m.done or m.failed) and not st.ended:
            st.ended = True
            if m.failed:
                self._text("/mission/status", utime, f"mission failed: {m.reason}", "ERROR")
            else:
                self._text("/mission/status", utime, f"mission done: {m.reason}")
            if self.vehicle.hidden_targets:
                missed = [t[0] for t in self.vehicle.hidden_targets if t[0] not in self._found_targets]
                self._log_targets(utime, missed=True)
                if missed:
                    self._text("/mission/status", utime, "hidden targets not found: "
                               + ", ".join(f"T{t}" for t in missed), "WARN")

    def _on_poi_detection(self, utime: int, m) -> None:
        """A detection: a yellow point (unlabelled: the POI's rectangle carries its name), the
        hidden target it came from (the nearest one not found yet) turned white, and a text with
        the detection's error."""
        p = [float(c) for c in m.position_ned]
        self._detections.append((m.poi_id, p))
        self.rec.set_time(TIMELINE, duration=np.timedelta64(utime, "us"))
        self.rec.log("/mission/detections", rr.Points3D([d[1] for d in self._detections],
                                                        radii=_ui(POINT_RADIUS_UI), colors=[COLOR_DETECTION]))
        origin = self.vehicle.origin
        if origin is not None:
            self.rec.log("/geo/mission/detections", rr.GeoPoints(lat_lon=origin.lat_lon([d[1] for d in self._detections]),
                                                                radii=_ui(POINT_RADIUS_UI), colors=[COLOR_DETECTION]))
        text = f"detected POI {m.poi_id} at {_ned_text(p)}"
        match = nearest_target(self.vehicle.hidden_targets, p[0], p[1], exclude=self._found_targets)
        if match is not None:
            self._found_targets[match[0]] = (m.poi_id, match[1])
            text += f" (target T{match[0]}, {match[1]:.1f} m off)"
            self._log_targets(utime)
        self.rec.log("/mission/detections", rr.TextLog(text, level="INFO"))
