"""The recorder (viz/): what a short case-study run's .rrd holds, read back with Rerun's own
reader; the live recorder and the replay of the log agree; a log with only AUV_NAV and
AUV_THRUSTER_STATE (a real vehicle link) still replays; planner channels become plan geometry and
text entries, each plan at its own time; the live node end to end over LCM, as its own process."""
from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import lcm
import numpy as np
import pytest

from viz_fixtures import SHORT_DURATION_S, blueprint_entities, read_rrd, run_short_case_study

from auv import mission_plan_t, mission_status_t, poi_detection_t, sim_ack_t
from auvbus.channels import BusConfig
from auvbus.eventlog import iter_events, read_log
from viz.node import RecorderNode
from viz.recording import (TRAJECTORY_ENTITIES, Recorder, VehicleInfo, make_blueprint, open_stream,
                           quat_xyzw_from_rpy)
from viz.replay import build_recording

HERE = Path(__file__).resolve().parent
CONTROL_PERIOD_S = 0.01     # cs1_sway_100mm
SEABED_DEPTH_M = 20.0       # cs1_sway_100mm environment
HULL_LENGTH_M, HULL_DIAMETER_M = 3.5, 0.2   # vehicles/case_study.yaml
TRAIL_STEP_M = 0.01         # Recorder default
RECORD_PERIOD_US = 100_000  # the thinning: a row per 0.1 s (a 5 s run is far below 4000 rows a series)
F32 = 1e-5                  # float32 storage of positions, quaternions and arrows [m or 1]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    return run_short_case_study(tmp_path_factory.mktemp("viz_run"))


@pytest.fixture(scope="module")
def log(run_dir) -> dict[str, list]:
    return read_log(run_dir / "bus.lcmlog")


@pytest.fixture(scope="module")
def replayed(run_dir, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("viz_replay") / "replay.rrd"
    build_recording(run_dir, out)
    return out


def trail_rows(points: list[tuple]) -> int:
    """Segments of a path drawn with a new vertex whenever the point moved >= TRAIL_STEP_M."""
    n, last = 0, None
    for p in points:
        if last is None:
            last = p
        elif math.dist(p, last) >= TRAIL_STEP_M:
            n, last = n + 1, p
    return n


def thinned(msgs: list) -> list:
    """The messages that get a row: the first, then the first one at least RECORD_PERIOD_US after
    the last row, and the last message."""
    out, due = [], None
    for m in msgs:
        if due is None or m.utime >= due:
            out.append(m)
            due = m.utime + RECORD_PERIOD_US
    if msgs and out[-1] is not msgs[-1]:
        out.append(msgs[-1])
    return out


def ns(utimes) -> list[int]:
    return [u * 1000 for u in utimes]


def test_replayed_recording_holds_the_run(run_dir, log, replayed):
    ticks = len(log["SIM_CLOCK"])
    assert ticks == round(SHORT_DURATION_S / CONTROL_PERIOD_S) + 1
    e = read_rrd(replayed)
    states, navs, thr, status = log["AUV_STATE"], log["AUV_NAV"], log["AUV_THRUSTER_STATE"], log["AUV_AUTOPILOT_STATUS"]
    assert len(states) == len(thr) == len(status) == len(log["AUV_THRUSTER_CMD"]) == ticks

    # One row per 0.1 s of the 100 Hz ticks (and the last), stamped with the message's utime on
    # sim_time, for every per-tick entity.
    per_tick = ["/auv/body", "/auv/body/thrusters", "/plots/position/north/truth", "/plots/position/east/truth",
                "/plots/position/depth/truth", "/plots/heading/truth", "/plots/velocity/u/truth",
                "/plots/velocity/v/truth", "/plots/velocity/w/truth", "/plots/velocity/speed/truth",
                "/plots/thrusters/thrust", "/plots/thrusters/power", "/plots/thrusters/energy",
                "/plots/thrusters/command/applied", "/plots/thrusters/command/sent", "/plots/autopilot/demand"]
    rows = round(SHORT_DURATION_S * 1e6 / RECORD_PERIOD_US) + 1
    for path in per_tick:
        assert e[path].rows == rows, path
    assert e["/auv/body"].times_ns == ns(s.utime for s in thinned(states))
    assert e["/plots/thrusters/thrust"].times_ns == ns(m.utime for m in thinned(thr))

    # Measured navigation: a row per sample whose validity bit is set (the first 0.25 s are delayed away).
    nav_rows = thinned(navs)
    valid_pos = [n for n in nav_rows if n.valid & 1]
    assert 0 < len(valid_pos) < rows
    assert e["/plots/position/east/nav"].rows == len(valid_pos)
    assert e["/plots/heading/nav"].rows == sum(1 for n in nav_rows if n.valid & 8)
    # Autopilot per DOF while enabled: only sway is in this scenario.
    sway_on = [s for s in thinned(status) if s.enabled[list(s.dof_names).index("sway")]]
    assert 0 < len(sway_on) <= rows
    for part in ("reference", "measured", "error"):
        assert e[f"/plots/autopilot/sway/{part}"].rows == len(sway_on)
    assert not any(p.startswith("/plots/autopilot/surge") for p in e)
    # |V| is the norm of the body velocity's components, row by row
    uvw = np.array([[e[f"/plots/velocity/{c}/truth"].columns["Scalars:scalars"][i][0] for c in "uvw"]
                    for i in range(rows)])
    speed = np.array([r[0] for r in e["/plots/velocity/speed/truth"].columns["Scalars:scalars"]])
    assert np.allclose(np.linalg.norm(uvw, axis=1), speed, rtol=1e-12, atol=0.0)

    # Paths: one segment per >= 1 cm of motion of the true CG and of the navigation estimate, sampled.
    assert e["/auv/state/trajectory"].rows == trail_rows([tuple(s.position_ned) for s in thinned(states)])
    nav_points = [tuple(n.position_ned) for n in nav_rows if n.valid & 1 and n.valid & 2]
    assert e["/auv/nav/trajectory"].rows == trail_rows(nav_points)
    assert e["/auv/state/trajectory"].rows > 10   # the vehicle sways about 1 m

    # The pose is the truth: translation and quaternion (x, y, z, w) of the last AUV_STATE.
    body = e["/auv/body"]
    last = states[-1]
    assert np.allclose(body.columns["Transform3D:translation"][-1], last.position_ned, atol=F32)
    w, x, y, z = last.quat_wxyz_ned_body
    assert np.allclose(body.columns["Transform3D:quaternion"][-1], [x, y, z, w], atol=F32)
    assert e["/plots/position/east/truth"].columns["Scalars:scalars"][-1] == [last.position_ned[1]]

    # Static world: NED view coordinates, seabed at the scenario's depth, hull of the vehicle's size.
    assert "ViewCoordinates:xyz" in e["/"].static
    # The seabed is on the timeline from the first message (a plan could re-lay it).
    assert e["/world/seabed"].times_ns == [0] and e["/world/seabed"].static == {}
    assert e["/world/seabed"].columns["Boxes3D:centers"][0][0][2] == SEABED_DEPTH_M
    assert np.allclose(e["/auv/body/hull"].static["Ellipsoids3D:half_sizes"][0],
                       [HULL_LENGTH_M / 2, HULL_DIAMETER_M / 2, HULL_DIAMETER_M / 2])

    # Thrust arrows at the thruster sites: sway_fore at (0.5, 0, 0) pushing along +y, T * scale long.
    vehicle = VehicleInfo.from_run_dir(run_dir)
    arrows = e["/auv/body/thrusters"]
    names = [t.name for t in vehicle.thrusters]
    assert arrows.static["Arrows3D:labels"] == names
    k = names.index("sway_fore")
    assert np.allclose(arrows.static["Arrows3D:origins"][k], [0.5, 0.0, 0.0])
    i = list(thr[-1].names).index("sway_fore")
    expected = thr[-1].thrust[i] * vehicle.arrow_scale_m_per_n()
    assert abs(expected) > 0.01
    assert np.allclose(arrows.columns["Arrows3D:vectors"][-1][k], [0.0, expected, 0.0], atol=F32)

    # The reference (hold pose 0, 1, 2) is drawn, and the blueprint came with the recording,
    # its trajectories shown from the start of the run up to the cursor.
    assert np.allclose(e["/auv/reference/pose"].columns["Points3D:positions"][-1][0], [0.0, 1.0, 2.0])
    bp = blueprint_entities(replayed)
    for t in TRAJECTORY_ENTITIES:
        assert any(p.endswith("/overrides" + t + "/visualizers") for p in bp), t
    # No mission channels in this run: no mission entities.
    assert not any(p.startswith("/mission") for p in e)


def feed_live_node(log_path: Path, vehicle: VehicleInfo, out: Path) -> tuple[RecorderNode, list[int]]:
    """The live node on an in-process LCM (memq): every event of the log published in order and
    handled at once, as the node would hear the bus; returns the node and the seqs it acked."""
    rec = open_stream(out, blueprint=make_blueprint())
    node = RecorderNode(Recorder(rec, vehicle, flush_period_s=None), BusConfig("memq://"), "recorder")
    lc = node.participant.lc
    acks: list[int] = []
    lc.subscribe("SIM_ACK", lambda _c, d: acks.append(sim_ack_t.decode(d).seq))
    for ch, data in iter_events(log_path):
        if ch in ("SIM_ACK", "AUV_HEARTBEAT"):
            continue
        lc.publish(ch, data)
        while lc.handle_timeout(0) > 0:
            pass
    node.close()
    return node, acks


def test_live_recording_agrees_with_replay(run_dir, log, replayed, tmp_path):
    live_rrd = tmp_path / "live.rrd"
    node, acks = feed_live_node(run_dir / "bus.lcmlog", VehicleInfo.from_run_dir(run_dir), live_rrd)
    ticks = len(log["SIM_CLOCK"])
    assert acks == list(range(ticks))           # one ack per tick, in order
    assert node.ticks == ticks and node.errors == 0
    live, rep = read_rrd(live_rrd), read_rrd(replayed)
    assert sorted(live) == sorted(rep)
    for path in rep:
        assert live[path].rows == rep[path].rows, path
        assert live[path].times_ns == rep[path].times_ns, path
        assert live[path].static.keys() == rep[path].static.keys(), path
    for path in ("/auv/body", "/plots/position/east/truth", "/auv/body/thrusters"):
        assert live[path].columns == rep[path].columns, path


def write_log(path: Path, events: list[tuple[str, bytes]]) -> None:
    out = lcm.EventLog(str(path), "w", overwrite=True)
    for i, (ch, data) in enumerate(events):
        out.write_event(i, ch, data)
    out.close()


def test_nav_and_thruster_state_only_log_replays(run_dir, log, tmp_path):
    """A real vehicle link's log: no truth, no clock, no autopilot, no scenario beside it.
    The pose comes from AUV_NAV (position and ZYX attitude), thrusters are plotted."""
    link_log = tmp_path / "link.lcmlog"
    write_log(link_log, [(ch, d) for ch, d in iter_events(run_dir / "bus.lcmlog")
                         if ch in ("AUV_NAV", "AUV_THRUSTER_STATE")])
    out = tmp_path / "link.rrd"
    result = build_recording(link_log, out)
    assert set(result.messages) == {"AUV_NAV", "AUV_THRUSTER_STATE"}
    e = read_rrd(out)
    navs, thr = thinned(log["AUV_NAV"]), thinned(log["AUV_THRUSTER_STATE"])
    posed = [n for n in navs if n.valid & 1 and n.valid & 2]
    assert e["/auv/body"].rows == len(posed)
    assert e["/auv/body"].times_ns == ns(n.utime for n in posed)
    last = posed[-1]
    assert np.allclose(e["/auv/body"].columns["Transform3D:translation"][-1], last.position_ned, atol=F32)
    assert np.allclose(e["/auv/body"].columns["Transform3D:quaternion"][-1], quat_xyzw_from_rpy(*last.rpy), atol=F32)
    assert e["/auv/nav/trajectory"].rows == trail_rows([tuple(n.position_ned) for n in posed])
    assert e["/plots/thrusters/thrust"].rows == len(thr)
    assert e["/plots/position/east/nav"].rows == sum(1 for n in navs if n.valid & 1)
    # Nothing that would need the absent channels or the vehicle file.
    assert e.get("/auv/state/trajectory") is None or e["/auv/state/trajectory"].rows == 0
    for absent in ("/plots/position/east/truth", "/plots/autopilot/demand", "/plots/thrusters/command/sent"):
        assert absent not in e or e[absent].rows == 0, absent
    assert "/auv/body/thrusters" not in e          # thruster sites unknown without the scenario
    # The seabed comes from the measured altitude: depth + altitude = 20 m here.
    # It is laid when the first altitude (with depth) arrives, on the timeline.
    seabed, first = e["/world/seabed"], next(n.utime for n in navs if n.valid & 4 and n.valid & 2)
    assert seabed.rows == 1 and seabed.times_ns == ns([first])
    assert seabed.columns["Boxes3D:centers"][0][0][2] == pytest.approx(SEABED_DEPTH_M, abs=0.11)


@pytest.mark.unit  # in this process, on memq://
def test_quaternion_from_rpy_rotates_body_into_ned():
    """Heading 90 deg: the bow (body x) points east; pitch up 90 deg: the bow points up (-z)."""
    def rotate(q, v):
        x, y, z, w = q
        u = np.array([x, y, z])
        return 2 * np.dot(u, v) * u + (w * w - np.dot(u, u)) * np.asarray(v) + 2 * w * np.cross(u, v)
    assert np.allclose(rotate(quat_xyzw_from_rpy(0, 0, math.pi / 2), [1, 0, 0]), [0, 1, 0], atol=1e-12)
    assert np.allclose(rotate(quat_xyzw_from_rpy(0, math.pi / 2, 0), [1, 0, 0]), [0, 0, -1], atol=1e-12)
    assert np.allclose(rotate(quat_xyzw_from_rpy(math.pi / 2, 0, 0), [0, 1, 0]), [0, 0, 1], atol=1e-12)


def test_live_node_end_to_end(run_dir, replayed, tmp_path):
    """`python -m viz` as a separate process on a private network namespace, the run's log
    played to it in lockstep: it acks every tick, exits 0 after the final one, and its
    recording.rrd agrees with the replay (same entities, rows and times)."""
    node_dir = tmp_path / "run"
    node_dir.mkdir()
    shutil.copy(run_dir / "scenario.resolved.yaml", node_dir)
    out, result = node_dir / "recording.rrd", tmp_path / "probe.json"
    subprocess.run([sys.executable, str(HERE / "node_probe.py"), str(run_dir / "bus.lcmlog"), str(node_dir),
                    str(out), str(result)], check=True, timeout=300)
    r = json.loads(result.read_text())
    if "skipped" in r:
        pytest.skip(r["skipped"])
    assert r["error"] == "" and r["exit_status"] == 0, r
    assert r["acks"] == r["ticks_played"] == round(SHORT_DURATION_S / CONTROL_PERIOD_S) + 1
    live, rep = read_rrd(out), read_rrd(replayed)
    assert sorted(live) == sorted(rep)
    for path in rep:
        assert (live[path].rows, live[path].times_ns) == (rep[path].rows, rep[path].times_ns), path


@pytest.mark.unit  # in this process, on memq://
def test_mission_channels_become_plan_and_text_entries(tmp_path):
    """Synthetic planner traffic: the plan's legs and POI rectangles are geometry at the plan's time, coverage
    a time series, and phase changes, 10 % coverage steps, detections and the end text entries."""
    plan = mission_plan_t()
    plan.utime = 0
    plan.waypoints_ned = [[0.0, 0.0, 5.0], [10.0, 0.0, 5.0], [10.0, 4.0, 5.0]]
    plan.num_waypoints = 3
    plan.leg_poi = [-1, -1, 7]
    plan.poi_id, plan.num_pois = [7], 1
    plan.poi_center_ned = [[10.0, 2.0, 20.0]]
    plan.poi_length, plan.poi_width, plan.poi_heading = [4.0], [2.0], [math.pi / 2]

    def status(utime: int, phase: int, coverage: float, done: bool = False) -> mission_status_t:
        s = mission_status_t()
        s.utime, s.phase, s.current_poi, s.current_leg = utime, phase, 7 if phase == 4 else -1, 1
        s.poi_id, s.num_pois, s.poi_coverage, s.poi_energy, s.poi_failed = [7], 1, [coverage], [0.0], [False]
        s.done, s.failed, s.reason = done, False, "all POIs mapped" if done else ""
        return s

    detection = poi_detection_t()
    detection.utime, detection.poi_id, detection.position_ned = 2_000_000, 7, [10.1, 2.1, 20.0]
    out = tmp_path / "mission.rrd"
    vehicle = VehicleInfo(seabed_depth_m=20.0, known=True)
    r = Recorder(open_stream(out, blueprint=make_blueprint()), vehicle)
    r.on_message("AUV_MISSION_PLAN", plan)
    # dive, survey, mapping with coverage 0 -> 0.25 -> 1.0, done
    timeline = [(1_000_000, 1, 0.0), (1_500_000, 2, 0.0), (2_500_000, 4, 0.05), (3_000_000, 4, 0.25),
                (3_500_000, 4, 1.0)]
    for utime, phase, cov in timeline:
        r.on_message("AUV_MISSION_STATUS", status(utime, phase, cov))
        if utime == 1_500_000:
            r.on_message("AUV_POI_DETECTION", detection)
    r.on_message("AUV_MISSION_STATUS", status(4_000_000, 6, 1.0, done=True))
    r.close()

    e = read_rrd(out)
    pois = e["/mission/plan/pois"]
    assert pois.static == {} and pois.times_ns == [0]
    assert pois.columns["Boxes3D:centers"][0] == [[10.0, 2.0, 20.0]]
    assert np.allclose(pois.columns["Boxes3D:half_sizes"][0][0][:2], [2.0, 1.0])
    # heading 90 deg: the rectangle's long side (local x) points east
    assert np.allclose(pois.columns["Boxes3D:quaternions"][0][0], [0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)],
                       atol=F32)
    assert pois.columns["Boxes3D:labels"][0] == ["POI 7"]
    assert len(e["/mission/plan/legs"].columns["LineStrips3D:strips"][0]) == 2
    assert e["/plots/mission/coverage"].rows == len(timeline) + 1
    texts = [t[0] for t in e["/mission/status"].columns["TextLog:text"]]
    assert texts == ["phase DIVE (POI -1, leg 1)", "phase SURVEY (POI -1, leg 1)", "phase MAPPING (POI 7, leg 1)",
                     "current POI 7", "POI 7 coverage 25 %", "POI 7 coverage 100 %", "phase DONE (POI -1, leg 1)",
                     "mission done: all POIs mapped"]
    assert e["/mission/detections"].columns["Points3D:positions"][-1] == [[np.float32(10.1), np.float32(2.1), 20.0]]
    assert e["/mission/plan"].rows == 1
    # The seabed plane was re-laid to cover the plan (at the scenario's depth), at the plan's time.
    seabed = e["/world/seabed"]
    assert seabed.times_ns == [0] and seabed.columns["Boxes3D:centers"][0] == [[5.0, 2.0, 20.0]]


@pytest.mark.unit  # in this process, on memq://
def test_camera_footprints_are_drawn_on_the_seabed_while_mapping(tmp_path):
    """While the mission is MAPPING, the camera footprint at the true pose is drawn on the seabed:
    half sizes h tan(fov / 2) along and across the heading, h the true altitude; none before
    mapping, none from above the planner's camera altitude limit, one per 0.25 m of travel."""
    from auv import vehicle_state_t

    fov_along, fov_across, seabed = 50.0, 65.0, 8.0
    vehicle = VehicleInfo(seabed_depth_m=seabed, known=True, camera_fov_deg=(fov_along, fov_across),
                          camera_max_altitude_m=1.25 * 2.5)

    def state(utime: int, north: float, depth: float, yaw: float):
        s = vehicle_state_t()
        s.utime, s.position_ned, s.rpy = utime, [north, 0.0, depth], [0.0, 0.0, yaw]
        s.quat_wxyz_ned_body = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
        s.velocity_body = s.angular_velocity_body = s.acceleration_body = [0.0, 0.0, 0.0]
        s.angular_acceleration_body = s.velocity_water_body = [0.0, 0.0, 0.0]
        s.submerged_fraction = 1.0
        return s

    def status(utime: int, phase: int):
        s = mission_status_t()
        s.utime, s.phase, s.current_poi, s.current_leg = utime, phase, 0, 0
        s.poi_id, s.num_pois, s.poi_coverage, s.poi_energy, s.poi_failed = [0], 1, [0.0], [0.0], [False]
        s.done = s.failed = False
        s.reason = ""
        return s

    out = tmp_path / "footprint.rrd"
    r = Recorder(open_stream(out, blueprint=make_blueprint()), vehicle)
    r.on_message("AUV_STATE", state(0, 0.0, 5.5, 0.0))            # transit: no footprint
    r.on_message("AUV_MISSION_STATUS", status(0, 4))               # mapping from now on
    r.on_message("AUV_STATE", state(100_000, 0.0, 2.0, 0.0))       # 6 m up: above the limit
    for k in range(11):                                            # 0.1 m steps at 2.5 m altitude
        r.on_message("AUV_STATE", state(200_000 + 100_000 * k, 0.1 * k, 5.5, 0.3))
    r.close()

    fp = read_rrd(out)["/mission/camera/footprint"]
    assert fp.rows == 4  # at 0.0, 0.3, 0.6, 0.9 m (each >= 0.25 m from the last)
    half = fp.columns["Boxes3D:half_sizes"][0][0]
    assert half[0] == pytest.approx(2.5 * math.tan(math.radians(fov_along / 2)), rel=1e-6)
    assert half[1] == pytest.approx(2.5 * math.tan(math.radians(fov_across / 2)), rel=1e-6)
    assert fp.columns["Boxes3D:centers"][0][0][2] == pytest.approx(seabed - 0.02, abs=1e-5)
    q = fp.columns["Boxes3D:quaternions"][0][0]
    assert np.allclose(q, [0.0, 0.0, math.sin(0.15), math.cos(0.15)], atol=1e-6)


def mission_plan(utime: int, waypoints: list, pois: list[tuple]) -> mission_plan_t:
    """A plan message: waypoints [[n, e, d], ...], pois [(id, [n, e, d], length, width, heading), ...];
    every leg maps the first POI (if any)."""
    m = mission_plan_t()
    m.utime = utime
    m.waypoints_ned, m.num_waypoints = [list(map(float, w)) for w in waypoints], len(waypoints)
    m.leg_poi = [-1] + [pois[0][0] if pois else -1] * (len(waypoints) - 1) if waypoints else []
    m.num_pois = len(pois)
    m.poi_id = [p[0] for p in pois]
    m.poi_center_ned = [list(map(float, p[1])) for p in pois]
    m.poi_length, m.poi_width, m.poi_heading = [p[2] for p in pois], [p[3] for p in pois], [p[4] for p in pois]
    return m


def latest_at(e, component: str, t_ns: int):
    """What the viewer shows of a temporal component at sim_time t_ns: its value in the newest row
    at or before t_ns that has it, None if there is none or a Clear came after it."""
    value = None
    for t, values in e.records:
        if t > t_ns:
            break
        if component in values:
            value = values[component]
        elif "Clear:is_recursive" in values:
            value = None
    return value


# Three plans of a run: the start (survey only), after a detection (a visit of POI 3 added),
# and one without POIs and legs (e.g. a single end waypoint).
PLAN_TIMES_US = (0, 2_000_000, 6_000_000)
PLANS = (
    mission_plan(0, [[0, 0, 5], [20, 0, 5]], []),
    mission_plan(2_000_000, [[0, 0, 5], [20, 0, 5], [20, 30, 5], [25, 30, 5]], [(3, [22, 30, 20], 4.0, 2.0, 0.0)]),
    mission_plan(6_000_000, [[25, 30, 0]], []),
)


def check_plan_timeline(e: dict) -> None:
    t0, t1, t2 = ns(PLAN_TIMES_US)
    for path in ("/mission/plan/legs", "/mission/plan/waypoints", "/mission/plan/pois"):
        assert e[path].static == {}, f"{path} is static: the viewer shows the newest plan at every time"
    wp, legs, pois = e["/mission/plan/waypoints"], e["/mission/plan/legs"], e["/mission/plan/pois"]
    assert wp.times_ns == [t0, t1, t2]
    # At the start only the survey leg; no POI rectangle before the detection.
    assert latest_at(wp, "Points3D:positions", t0) == [[0.0, 0.0, 5.0], [20.0, 0.0, 5.0]]
    assert len(latest_at(legs, "LineStrips3D:strips", t0)) == 1
    assert latest_at(pois, "Boxes3D:centers", t0) is None
    assert latest_at(pois, "Boxes3D:centers", t1 - 1) is None
    # After the detection: the visit is planned, the rectangle drawn.
    assert len(latest_at(wp, "Points3D:positions", t1)) == 4
    assert len(latest_at(legs, "LineStrips3D:strips", t1)) == 3
    assert latest_at(pois, "Boxes3D:centers", t1) == [[22.0, 30.0, 20.0]]
    assert latest_at(pois, "Boxes3D:labels", t1 + 1) == ["POI 3"]
    # A plan without legs or POIs clears them (they are not left over from the previous plan).
    assert latest_at(wp, "Points3D:positions", t2) == [[25.0, 30.0, 0.0]]
    assert latest_at(legs, "LineStrips3D:strips", t2) is None
    assert latest_at(pois, "Boxes3D:centers", t2) is None
    # The text entry, as before, once per plan.
    assert e["/mission/plan"].times_ns == [t0, t1, t2]
    # The seabed is laid at the first message and re-laid to cover each plan, on the same timeline.
    seabed = e["/world/seabed"]
    assert seabed.static == {} and seabed.times_ns == [t0, t1, t2]
    assert latest_at(seabed, "Boxes3D:centers", t0) == [[10.0, 0.0, SEABED_DEPTH_M]]
    assert latest_at(seabed, "Boxes3D:centers", t1) == [[12.5, 15.0, SEABED_DEPTH_M]]
    assert e["/world/surface"].static == {} and e["/world/surface"].times_ns == [t0, t1, t2]


@pytest.mark.unit  # in this process, on memq://
def test_plan_changes_are_on_the_timeline(tmp_path):
    """Each AUV_MISSION_PLAN is logged at its own utime on sim_time, in both recording modes (the
    replay of the bus log and the live recorder on the bus): scrubbing shows the plan as it was."""
    log_path = tmp_path / "plans.lcmlog"
    write_log(log_path, [("AUV_MISSION_PLAN", p.encode()) for p in PLANS])
    vehicle = VehicleInfo(seabed_depth_m=SEABED_DEPTH_M, known=True)
    replay_rrd, live_rrd = tmp_path / "replay.rrd", tmp_path / "live.rrd"
    build_recording(log_path, replay_rrd, vehicle)
    node, _ = feed_live_node(log_path, vehicle, live_rrd)
    assert node.errors == 0
    rep, live = read_rrd(replay_rrd), read_rrd(live_rrd)
    check_plan_timeline(rep)
    check_plan_timeline(live)
    for path in ("/mission/plan/legs", "/mission/plan/waypoints", "/mission/plan/pois", "/world/seabed"):
        assert live[path].times_ns == rep[path].times_ns and live[path].columns == rep[path].columns, path


def _packed(c) -> int:
    """The packed 0xRRGGBBAA Rerun stores an opaque colour as."""
    return (c[0] << 24) | (c[1] << 16) | (c[2] << 8) | 255


def test_plot_series_have_one_colour_per_quantity(run_dir, replayed):
    """The case study's recording: every pose and velocity panel's truth blue and navigation
    orange; the autopilot's sway reference green, measured orange, error grey; the demand in the
    DOFs' colours by name; each thruster in the colour of the axis it pushes along (x surge, y
    sway, z heave), the foremost of a pair wide, the aft one narrow and lighter, in every thruster panel."""
    from viz import recording as R
    e = read_rrd(replayed)
    for base in ("/plots/position/north", "/plots/position/east", "/plots/position/depth", "/plots/heading",
                 "/plots/velocity/u", "/plots/velocity/v", "/plots/velocity/w", "/plots/velocity/speed"):
        assert e[base + "/truth"].static["SeriesLines:colors"] == [_packed(R.COLOR_TRUTH)], base
        assert e[base + "/nav"].static["SeriesLines:colors"] == [_packed(R.COLOR_NAV)], base
    for part, colour in (("reference", R.COLOR_REFERENCE), ("measured", R.COLOR_NAV), ("error", R.COLOR_ERROR)):
        assert e[f"/plots/autopilot/sway/{part}"].static["SeriesLines:colors"] == [_packed(colour)], part
    demand = e["/plots/autopilot/demand"].static
    assert demand["SeriesLines:colors"] == [_packed(R.DOF_COLORS[n]) for n in demand["SeriesLines:names"]]
    thrusters = VehicleInfo.from_run_dir(run_dir).thrusters
    assert {t.name for t in thrusters} == {"stern", "sway_fore", "sway_aft", "heave_fore", "heave_aft"}
    axis_dof = {0: "surge", 1: "sway", 2: "heave"}
    for entity in ("/plots/thrusters/thrust", "/plots/thrusters/power", "/plots/thrusters/command/sent",
                   "/plots/thrusters/command/applied"):
        st = e[entity].static
        for name, colour, width in zip(st["SeriesLines:names"], st["SeriesLines:colors"], st["SeriesLines:widths"]):
            t = next(t for t in thrusters if t.name == name)
            dof = axis_dof[max(range(3), key=lambda i: abs(t.direction_body[i]))]
            aft = any(o.name != name and axis_dof[max(range(3), key=lambda i: abs(o.direction_body[i]))] == dof
                      and o.position_body_m[0] > t.position_body_m[0] for o in thrusters)
            base = R.DOF_COLORS[dof]
            want = tuple(round(c + (255 - c) * R.THRUSTER_TINT) for c in base) if aft else base
            assert colour == _packed(want), (entity, name)
            assert width == (R.THRUSTER_WIDTH_OTHER_UI if aft else R.THRUSTER_WIDTH_FIRST_UI), (entity, name)
        assert [n.endswith("aft") for n in st["SeriesLines:names"]] == \
            [w == R.THRUSTER_WIDTH_OTHER_UI for w in st["SeriesLines:widths"]], entity
    energy = e["/plots/thrusters/energy"].static
    assert energy["SeriesLines:names"][-1] == "total" and energy["SeriesLines:colors"][-1] == _packed(R.COLOR_TOTAL)
