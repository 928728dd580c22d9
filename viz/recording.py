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
    /mission/plan, .../legs, .../waypoints, .../pois   plan (AUV_MISSION_PLAN) at its utime: geometry
                                        (what a new plan lacks is cleared), text
    /mission/status                     text: phase, POI, coverage steps, done / failed (AUV_MISSION_STATUS)
    /mission/camera/footprint           camera footprints on the seabed while mapping (true pose)
    /mission/detections                 detected POIs so far + text (AUV_POI_DETECTION)
    /plots/position/{north,east,depth}/{truth,nav}, /plots/heading/{truth,nav}, /plots/altitude/nav
    /plots/velocity/{truth,nav}         u, v, w, |V|
    /plots/autopilot/<dof>/{reference,measured,error}   while the DOF is enabled; yaw in degrees
    /plots/autopilot/demand             per DOF [N, N m]
    /plots/thrusters/command/{sent,applied}, /plots/thrusters/{thrust,power,energy}
    /plots/mission/coverage             per POI [0..1]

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
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Optional, Sequence

import numpy as np
import yaml

from auvbus.contract import VALID_ALTITUDE, VALID_ATTITUDE, VALID_DEPTH, VALID_POSITION, VALID_VELOCITY, Mode, Phase
from viz import _analytics
from viz.channels import RECORDED_CHANNELS

_analytics.disable()  # before Rerun is imported (also when viz/__init__ did not run first)

import rerun as rr  # noqa: E402
import rerun.blueprint as rrb  # noqa: E402

TIMELINE = "sim_time"
APPLICATION_ID = "auvsim"

# RECORDED_CHANNELS (viz/channels.py): the channels the recorder turns into entities (SIM_CLOCK,
# SIM_ACK and AUV_HEARTBEAT are bus control).

TRAJECTORY_ENTITIES = ("/auv/state/trajectory", "/auv/nav/trajectory")
# Camera footprints on the seabed while mapping (true pose): together they show the area seen.
FOOTPRINT_ENTITY = "/mission/camera/footprint"
FOOTPRINT_STEP_M = 0.25           # a new footprint after this much travel ...
FOOTPRINT_STEP_RAD = math.radians(10.0)   # ... or this much turn

DEG = 180.0 / math.pi

COLOR_TRUTH = (60, 140, 255)
COLOR_NAV = (255, 150, 40)
COLOR_HULL = (230, 200, 40)
COLOR_THRUST = (230, 60, 60)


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
                                                       env.get("seabed_depth_m")))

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

    def arrow_scale_m_per_n(self) -> float:
        """Arrow length per newton: the strongest thruster at full thrust draws a quarter hull length."""
        top = max((t.max_thrust_n for t in self.thrusters), default=0.0)
        return 0.25 * self.length_m / top if top > 0 else 0.02


# ----------------------------------------------------------------------------- helpers

def quat_xyzw_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """ZYX Euler angles (body relative to NED) -> quaternion (x, y, z, w) rotating body vectors into NED."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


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

def make_blueprint(channels: Optional[Iterable[str]] = None) -> rrb.Blueprint:
    """3D view (with the event log below it) beside tabs of time-series panels. With `channels`,
    panels of channels that do not occur are left out."""
    have = set(channels) if channels is not None else set(RECORDED_CHANNELS)
    trail_range = rrb.VisibleTimeRanges(timeline=TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                        end=rrb.TimeRangeBoundary.cursor_relative())
    view3d = rrb.Spatial3DView(name="3D (NED: x north, y east, z down)", origin="/",
                               contents=["+ /auv/**", "+ /mission/**", "+ /world/**"],
                               overrides={**{e: [rr.LineStrips3D.from_fields().visualizer(), trail_range]
                                             for e in TRAJECTORY_ENTITIES},
                                          FOOTPRINT_ENTITY: [trail_range]})
    events = rrb.TextLogView(name="Events", origin="/", contents=["+ /auv/**", "+ /mission/**"])

    def ts(origin: str, name: str) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(origin=origin, name=name)

    tabs = []
    if have & {"AUV_STATE", "AUV_NAV"}:
        panels = [ts("/plots/position/north", "North [m]"), ts("/plots/position/east", "East [m]"),
                  ts("/plots/position/depth", "Depth [m]"), ts("/plots/heading", "Heading [deg]"),
                  ts("/plots/velocity", "Body velocity [m/s]")]
        if "AUV_NAV" in have:
            panels.append(ts("/plots/altitude", "Altitude [m]"))
        tabs.append(rrb.Grid(*panels, grid_columns=2, name="Pose"))
    if "AUV_AUTOPILOT_STATUS" in have:
        tabs.append(rrb.Grid(ts("/plots/autopilot/surge", "Surge [m]"), ts("/plots/autopilot/sway", "Sway [m]"),
                             ts("/plots/autopilot/heave", "Heave [m]"), ts("/plots/autopilot/yaw", "Yaw [deg]"),
                             ts("/plots/autopilot/demand", "Demand [N, N m]"), grid_columns=2, name="Autopilot"))
    if have & {"AUV_THRUSTER_STATE", "AUV_THRUSTER_CMD"}:
        panels = [ts("/plots/thrusters/command", "Command [-1, 1]")]
        if "AUV_THRUSTER_STATE" in have:
            panels += [ts("/plots/thrusters/thrust", "Thrust [N]"), ts("/plots/thrusters/power", "Power [W]"),
                       ts("/plots/thrusters/energy", "Energy [J]")]
        tabs.append(rrb.Grid(*panels, grid_columns=2, name="Thrusters"))
    if "AUV_MISSION_STATUS" in have:
        tabs.append(rrb.Grid(ts("/plots/mission/coverage", "POI coverage [0..1]"), name="Mission"))
    left = rrb.Vertical(view3d, events, row_shares=[3, 1])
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
    trail_step_m: path resolution.
    """

    def __init__(self, rec: rr.RecordingStream, vehicle: Optional[VehicleInfo] = None, *,
                 flush_period_s: Optional[float] = 1.0, max_rows: int = 4096, trail_step_m: float = 0.01,
                 pose_source: str = "auto") -> None:
        if pose_source not in ("auto", "state", "nav"):
            raise ValueError(f"pose_source must be auto, state or nav, not {pose_source!r}")
        self.rec = rec
        self.vehicle = vehicle or VehicleInfo()
        self.flush_period_us = int(round(flush_period_s * 1e6)) if flush_period_s is not None else None
        self.max_rows = max_rows
        self.pose_source = pose_source
        self.messages: dict[str, int] = {}
        self._buffers: dict[str, _Buffer] = {}
        self._last_flush_utime: Optional[int] = None
        self._seen_state = False
        self._closed = False
        self._trails = {e: _Trail(self._buffer(e, _segments, 6), trail_step_m) for e in TRAJECTORY_ENTITIES}
        self._thruster_index: dict[tuple, tuple] = {}  # names -> (indices into the message, unit directions)
        self._series_names: dict[str, tuple] = {}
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
        utime = int(msg.utime)
        if self.flush_period_us is not None:
            last = self._last_flush_utime
            if last is None:
                self._last_flush_utime = utime
            elif utime - last >= self.flush_period_us:
                self.flush()
                self._last_flush_utime = utime
        handler(utime, msg)
        if self._seabed_pending is not None:
            self._log_seabed(utime, *self._seabed_pending)

    def flush(self) -> None:
        """Sends every buffered row to the stream."""
        for b in self._buffers.values():
            b.send(self.rec)

    def close(self, timeout_s: float = 30.0) -> None:
        """Sends what is buffered, flushes the stream and closes its sinks (the .rrd gets its footer)."""
        if self._closed:
            return
        try:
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

    def _series(self, entity: str, names: Sequence[str], colors: Optional[Sequence] = None) -> None:
        """Static legend of a multi-series entity, logged when the names change."""
        key = tuple(names)
        if self._series_names.get(entity) != key:
            self._series_names[entity] = key
            self.rec.log(entity, rr.SeriesLines(names=list(key), colors=colors), static=True)

    def _text(self, entity: str, utime: int, text: str, level: str = "INFO") -> None:
        self.rec.set_time(TIMELINE, duration=np.timedelta64(utime, "us"))
        self.rec.log(entity, rr.TextLog(text, level=level))

    def _log_static(self) -> None:
        v, rec = self.vehicle, self.rec
        rec.log("/", rr.ViewCoordinates.FRD, static=True)  # NED world: x forward = north, y right = east, z down
        rec.log("/auv/body", rr.TransformAxes3D(0.3 * v.length_m), static=True)
        rec.log("/auv/body/hull", rr.Ellipsoids3D(half_sizes=[[v.length_m / 2, v.diameter_m / 2, v.diameter_m / 2]],
                                                   colors=[COLOR_HULL], fill_mode=rr.components.FillMode.Solid,
                                                   labels=[v.name]), static=True)
        for entity, color in zip(TRAJECTORY_ENTITIES, (COLOR_TRUTH, COLOR_NAV)):
            rec.log(entity, rr.LineStrips3D.from_fields(colors=[color], radii=[0.01]), static=True)
        if v.thrusters:
            rec.log("/auv/body/thrusters", rr.Arrows3D.from_fields(
                origins=[t.position_body_m for t in v.thrusters], labels=[t.name for t in v.thrusters],
                colors=[COLOR_THRUST], show_labels=False), static=True)
        for entity, color in (("/plots/position/north/truth", COLOR_TRUTH), ("/plots/position/east/truth", COLOR_TRUTH),
                              ("/plots/position/depth/truth", COLOR_TRUTH), ("/plots/heading/truth", COLOR_TRUTH),
                              ("/plots/position/north/nav", COLOR_NAV), ("/plots/position/east/nav", COLOR_NAV),
                              ("/plots/position/depth/nav", COLOR_NAV), ("/plots/heading/nav", COLOR_NAV)):
            rec.log(entity, rr.SeriesLines(names=[entity.rsplit("/", 1)[1]], colors=[color]), static=True)
        if v.seabed_depth_m is not None:  # on the timeline (each plan re-lays it): at the first message
            self._seabed_logged = True
            self._seabed_pending = (v.seabed_depth_m, v.initial_position_ned_m[:2], 25.0)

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
        if self._mission.phase == Phase.MAPPING:
            self._footprint(utime, p, m.rpy[2])
        row = self._row
        row("/plots/position/north/truth", utime, (p[0],))
        row("/plots/position/east/truth", utime, (p[1],))
        row("/plots/position/depth/truth", utime, (p[2],))
        row("/plots/heading/truth", utime, (m.rpy[2] * DEG,))
        u, v, w = m.velocity_body
        self._series("/plots/velocity/truth", ("u truth", "v truth", "w truth", "|V| truth"))
        row("/plots/velocity/truth", utime, (u, v, w, math.sqrt(u * u + v * v + w * w)))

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
            row("/plots/heading/nav", utime, (m.rpy[2] * DEG,))
        if valid & VALID_ALTITUDE and math.isfinite(m.altitude):
            row("/plots/altitude/nav", utime, (m.altitude,))
            if not self._seabed_logged and valid & VALID_DEPTH and math.isfinite(m.depth):
                self._log_seabed(utime, m.depth + m.altitude, (pose[0] or 0.0, pose[1] or 0.0), 25.0)
        if valid & VALID_VELOCITY and _finite(m.velocity_body):
            u, v, w = m.velocity_body
            self._series("/plots/velocity/nav", ("u nav", "v nav", "w nav", "|V| nav"))
            row("/plots/velocity/nav", utime, (u, v, w, math.sqrt(u * u + v * v + w * w)))
        if pose[0] is not None and pose[2] is not None:
            position = (pose[0], pose[1], pose[2])
            self._trails["/auv/nav/trajectory"].add(utime, position)
            if self.pose_source == "nav" or (self.pose_source == "auto" and not self._seen_state):
                self._pose_row(utime, position, quat_xyzw_from_rpy(pose[3], pose[4], pose[5]))

    def _on_thruster_state(self, utime: int, m) -> None:
        names = tuple(m.names)
        row = self._row
        self._series("/plots/thrusters/command/applied", [f"{n} applied" for n in names])
        self._series("/plots/thrusters/thrust", names)
        self._series("/plots/thrusters/power", names)
        self._series("/plots/thrusters/energy", (*names, "total"))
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
        if m.watchdog_tripped != self._watchdog:
            if m.watchdog_tripped:
                self._text("/auv/thrusters", utime, "watchdog tripped: commands stale, thrusters held at zero", "WARN")
            elif self._watchdog is not None:
                self._text("/auv/thrusters", utime, "watchdog released: commands fresh again")
            self._watchdog = bool(m.watchdog_tripped)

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
        self._series("/plots/thrusters/command/sent", [f"{n} sent" for n in m.names])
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
        if m.mode in (Mode.HOLD_POSE, Mode.SURGE_SPEED):
            what = "hold pose" if m.mode == Mode.HOLD_POSE else f"surge {m.speed:g} m/s at depth"
            label = f"{what} N {p[0]:g} E {p[1]:g} D {p[2]:g} heading {m.heading * DEG:.1f} deg"
            if _finite(p):
                self.rec.log("/auv/reference/pose", rr.Points3D([p], radii=[0.05], colors=[(40, 200, 90)], labels=[label]))
            self.rec.log("/auv/reference/line", rr.Clear(recursive=False))
        elif m.mode == Mode.TRACK_LINE:
            a, b = [float(x) for x in m.line_start_ned], [float(x) for x in m.line_end_ned]
            label = f"track line ({a[0]:g}, {a[1]:g}, {a[2]:g}) -> ({b[0]:g}, {b[1]:g}, {b[2]:g}) at {m.speed:g} m/s"
            if _finite(a + b):
                self.rec.log("/auv/reference/line", rr.LineStrips3D([[a, b]], colors=[(40, 200, 90)], labels=[label]))
            self.rec.log("/auv/reference/pose", rr.Clear(recursive=False))
        else:
            label = "idle"
            self.rec.log("/auv/reference/pose", rr.Clear(recursive=False))
            self.rec.log("/auv/reference/line", rr.Clear(recursive=False))
        self.rec.log("/auv/reference", rr.TextLog(f"reference: {label}; DOFs {dofs or 'none'}", level="INFO"))

    def _on_autopilot_status(self, utime: int, m) -> None:
        row = self._row
        names = tuple(m.dof_names)
        for i, dof in enumerate(names):
            if not m.enabled[i]:
                continue
            k = DEG if dof == "yaw" else 1.0
            base = "/plots/autopilot/" + dof
            row(base + "/reference", utime, (m.reference[i] * k,))
            row(base + "/measured", utime, (m.measured[i] * k,))
            row(base + "/error", utime, (m.error[i] * k,))
        self._series("/plots/autopilot/demand", names)
        row("/plots/autopilot/demand", utime, tuple(m.demand))
        if m.fault != self._fault:
            if m.fault:
                self._text("/auv/autopilot", utime, f"autopilot fault {m.fault}: {m.fault_text}", "WARN")
            elif self._fault is not None:
                self._text("/auv/autopilot", utime, "autopilot fault cleared")
            self._fault = m.fault

    def _on_mission_plan(self, utime: int, m) -> None:
        """The plan from its utime on: legs, waypoints and POI rectangles replace the previous
        plan's; what this plan has none of is cleared, so scrubbing shows the plan of that time."""
        self.rec.set_time(TIMELINE, duration=np.timedelta64(utime, "us"))
        wps = [[float(c) for c in w] for w in m.waypoints_ned]
        legs = [[wps[i - 1], wps[i]] for i in range(1, len(wps))]
        colors = [(255, 120, 0) if m.leg_poi[i] >= 0 else (160, 160, 160) for i in range(1, len(wps))]
        self._plan_entity("/mission/plan/legs", rr.LineStrips3D(legs, colors=colors, radii=[0.02]) if legs else None)
        self._plan_entity("/mission/plan/waypoints",
                          rr.Points3D(wps, radii=[0.04], colors=[(200, 200, 200)]) if wps else None)
        pois = None
        if m.num_pois:
            centres = [[float(c) for c in p] for p in m.poi_center_ned]
            quats = [rr.Quaternion(xyzw=[0.0, 0.0, math.sin(h / 2), math.cos(h / 2)]) for h in m.poi_heading]
            halves = [[l / 2, w / 2, 0.02] for l, w in zip(m.poi_length, m.poi_width)]
            pois = rr.Boxes3D(centers=centres, half_sizes=halves, quaternions=quats, colors=[(240, 60, 200)],
                              labels=[f"POI {i}" for i in m.poi_id])
        self._plan_entity("/mission/plan/pois", pois)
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
        self.rec.set_time(TIMELINE, duration=np.timedelta64(utime, "us"))
        self.rec.log(FOOTPRINT_ENTITY, rr.Boxes3D(
            centers=[[p[0], p[1], seabed - 0.02]], half_sizes=[[along, across, 0.0]],
            quaternions=[rr.Quaternion(xyzw=[0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)])],
            colors=[(80, 220, 120, 60)], fill_mode="solid"))

    def _on_mission_status(self, utime: int, m) -> None:
        st = self._mission
        ids = tuple(m.poi_id)
        if ids:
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

    def _on_poi_detection(self, utime: int, m) -> None:
        p = [float(c) for c in m.position_ned]
        self._detections.append((m.poi_id, p))
        self.rec.set_time(TIMELINE, duration=np.timedelta64(utime, "us"))
        self.rec.log("/mission/detections", rr.Points3D([d[1] for d in self._detections], radii=[0.08],
                                                        colors=[(255, 230, 0)],
                                                        labels=[f"POI {d[0]}" for d in self._detections]))
        self.rec.log("/mission/detections", rr.TextLog(
            f"detected POI {m.poi_id} at N {p[0]:.2f} E {p[1]:.2f} D {p[2]:.2f}", level="INFO"))
