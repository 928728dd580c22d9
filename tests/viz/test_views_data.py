"""The data behind each view of the recording, read back with Rerun's own reader from recordings made
in this process (no process, no bus): colours told apart, widths in ui points, rounded short
labels, the hidden targets found and missed, the survey swath, the top-down camera, positions on the
globe (closed forms of the WGS 84 ellipsoid), the GeoJSON's geometry, and the thinning's rule."""
from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import lcm
import numpy as np
import pytest
import yaml

from viz_fixtures import read_rrd

from auv import autopilot_reference_t, mission_plan_t, mission_status_t, poi_detection_t, vehicle_state_t
from auvbus.contract import Mode, Phase
import rerun as rr

from viz import recording as R
from viz.geo import GeoOrigin, MissionGeometry, mission_geojson, rectangle_ne
from viz.recording import Recorder, VehicleInfo, make_blueprint, open_stream, top_down_eye, utime_of
from viz.replay import build_recording, write_geojson

pytestmark = pytest.mark.unit

# WGS 84 (NIMA TR8350.2): semi-major axis and flattening
A_M, F = 6378137.0, 1.0 / 298.257223563
E2 = F * (2.0 - F)
ORIGIN = (64.1466, -21.9426)      # the demo's mission.origin (scenarios/poi_survey.yaml)
SEABED_M = 8.0
TARGETS = ((0, 15.0, -4.0), (1, 28.0, 5.0), (2, 38.0, -3.0))   # the demo's hidden targets
AREA = ((25.0, 0.0), 40.0, 20.0, 0.0)                          # the demo's survey area
SWATH_M = 8.0


def lat_lon_closed_form(north_m: float, east_m: float, lat0_deg: float, lon0_deg: float) -> tuple[float, float]:
    """Small offsets on the ellipsoid: dlat = n / M, dlon = e / (N cos lat), M and N the meridian
    and prime-vertical radii of curvature at the origin; first order: the largest term left out,
    n e tan(lat) / N in position, is 1.6 mm at 100 m x 50 m and 64 deg, 0.03 mm at 25 m x 4 m."""
    phi = math.radians(lat0_deg)
    w = math.sqrt(1.0 - E2 * math.sin(phi) ** 2)
    m, n = A_M * (1.0 - E2) / w ** 3, A_M / w
    return lat0_deg + math.degrees(north_m / m), lon0_deg + math.degrees(east_m / (n * math.cos(phi)))


def lab(c) -> tuple[float, float, float]:
    """sRGB (0-255) -> CIE L*a*b* (D65), the standard formulas."""
    def lin(u: float) -> float:
        u /= 255.0
        return u / 12.92 if u <= 0.04045 else ((u + 0.055) / 1.055) ** 2.4
    r, g, b = (lin(x) for x in c[:3])
    x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047
    y = 0.2126 * r + 0.7152 * g + 0.0722 * b
    z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883

    def f(t: float) -> float:
        return t ** (1 / 3) if t > (6 / 29) ** 3 else t / (3 * (6 / 29) ** 2) + 4 / 29
    return 116 * f(y) - 16, 500 * (f(x) - f(y)), 200 * (f(y) - f(z))


# A CIE76 distance of about 2 is just noticeable; 50 is another colour altogether.
DISTINCT_DELTA_E = 50.0


def test_colours_cannot_be_confused():
    """Everything drawn as a line (truth, navigation, mapping legs, other legs, reference, POI
    edges) and everything drawn as a point on the seabed (detections, targets found and missed)
    differ pairwise by a CIE76 distance of at least 50; the old nav/plan pair (255, 150, 40) /
    (255, 120, 0) differed by 16."""
    lines = {"truth": R.COLOR_TRUTH, "nav": R.COLOR_NAV, "mapping legs": R.COLOR_PLAN_MAPPING,
             "other legs": R.COLOR_PLAN_OTHER, "reference": R.COLOR_REFERENCE, "POI": R.COLOR_POI}
    points = {"detection": R.COLOR_DETECTION, "target": R.COLOR_TARGET, "missed": R.COLOR_TARGET_MISSED,
              "POI": R.COLOR_POI}
    for group in (lines, points):
        for (a, ca), (b, cb) in itertools.combinations(group.items(), 2):
            d = math.dist(lab(ca), lab(cb))
            assert d >= DISTINCT_DELTA_E, f"{a} {ca} and {b} {cb}: delta E {d:.0f}"
    assert math.dist(lab((255, 150, 40)), lab((255, 120, 0))) < 20   # the distance notion tells the old pair apart


def vehicle() -> VehicleInfo:
    return VehicleInfo(name="case_study", length_m=3.5, diameter_m=0.2, seabed_depth_m=SEABED_M, known=True,
                       initial_position_ned_m=(0.0, 0.0, 1.0), camera_fov_deg=(50.0, 65.0), camera_max_altitude_m=3.1,
                       hidden_targets=TARGETS, survey_area=(AREA[0], AREA[1], AREA[2], math.radians(AREA[3])),
                       swath_width_m=SWATH_M, origin=GeoOrigin(*ORIGIN))


def state(utime: int, north: float, east: float, depth: float, yaw: float) -> vehicle_state_t:
    s = vehicle_state_t()
    s.utime, s.position_ned, s.rpy = utime, [north, east, depth], [0.0, 0.0, yaw]
    s.quat_wxyz_ned_body = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
    s.velocity_body = s.angular_velocity_body = s.acceleration_body = [0.0, 0.0, 0.0]
    s.angular_acceleration_body = s.velocity_water_body = [0.0, 0.0, 0.0]
    s.submerged_fraction = 1.0
    return s


def status(utime: int, phase: int, done: bool = False) -> mission_status_t:
    s = mission_status_t()
    s.utime, s.phase, s.current_poi, s.current_leg = utime, phase, -1, 0
    s.poi_id, s.num_pois, s.poi_coverage, s.poi_energy, s.poi_failed = [], 0, [], [], []
    s.done, s.failed, s.reason = done, False, "done" if done else ""
    return s


def reference(utime: int, mode: int, pose, heading: float, start=(0.0, 0.0, 0.0), end=(0.0, 0.0, 0.0)):
    m = autopilot_reference_t()
    m.utime, m.mode, m.pose_ned, m.heading = utime, mode, list(pose), heading
    m.line_start_ned, m.line_end_ned, m.speed = list(start), list(end), 0.5
    m.enable_surge = m.enable_sway = m.enable_heave = m.enable_yaw = True
    return m


def plan(utime: int) -> mission_plan_t:
    m = mission_plan_t()
    m.utime = utime
    m.waypoints_ned = [[0.0, 0.0, 3.0], [5.0, -10.0, 3.0], [5.0, 10.0, 3.0], [5.0, -4.0, 5.5], [25.0, -4.0, 5.5]]
    m.num_waypoints = 5
    m.leg_poi = [-1, -1, -1, -1, 0]
    m.num_pois, m.poi_id, m.poi_center_ned = 1, [0], [[15.0, -4.0, SEABED_M]]
    m.poi_length, m.poi_width, m.poi_heading = [20.0], [4.0], [0.0]
    return m


def detection(utime: int, poi: int, north: float, east: float) -> poi_detection_t:
    d = poi_detection_t()
    d.utime, d.poi_id, d.position_ned = utime, poi, [north, east, SEABED_M]
    return d


MISSION_US = 60_000_000


def mission_messages() -> list[tuple[str, object]]:
    """A small survey: a line tracked north along east -4 at 0.5 m/s for 40 s while surveying,
    target T0 detected 0.3 m off, T1 and T2 never found; then the mission ends."""
    msgs = [("AUV_MISSION_PLAN", plan(0)), ("AUV_MISSION_STATUS", status(0, Phase.SURVEY)),
            ("AUV_REFERENCE", reference(0, Mode.TRACK_LINE, (0, 0, 0), 0.0, (5.0, -4.0, 3.0), (45.0, -4.0, 3.0)))]
    for k in range(0, 801):                     # 50 ms ticks for 40 s
        t = 50_000 * k
        msgs.append(("AUV_STATE", state(t, 5.0 + 0.5 * t / 1e6, -4.0, 3.0, 0.0)))
        if k == 400:
            msgs.append(("AUV_POI_DETECTION", detection(t, 0, 15.3, -4.0)))
    msgs.append(("AUV_REFERENCE", reference(41_000_000, Mode.HOLD_POSE, (29.16583, -2.59268, 3.0), 1.2345)))
    msgs.append(("AUV_MISSION_STATUS", status(MISSION_US, Phase.DONE, done=True)))
    return msgs


@pytest.fixture(scope="module")
def mission_rrd(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("views") / "mission.rrd"
    v = vehicle()
    r = Recorder(open_stream(out, blueprint=make_blueprint(None, v)), v, flush_period_s=None)
    for ch, m in mission_messages():
        r.on_message(ch, m)
    r.close()
    return read_rrd(out)


def test_widths_and_markers_in_ui_points_hull_to_scale(mission_rrd):
    """Rerun stores a radius in ui points as a negative number: the tracks, the legs, the POI edges
    and the points keep their size on screen at any zoom; the hull is an ellipsoid of the vehicle's
    length and diameter (scene units) with a marker of fixed screen size at its CG."""
    e = mission_rrd
    for entity in R.TRAJECTORY_ENTITIES:
        assert e[entity].static["LineStrips3D:radii"] == [-R.TRACK_WIDTH_UI], entity
    assert e["/auv/body/marker"].static["Points3D:radii"] == [-R.MARKER_RADIUS_UI]
    assert e["/auv/body/marker"].static["Points3D:positions"] == [[0.0, 0.0, 0.0]]
    assert np.allclose(e["/auv/body/hull"].static["Ellipsoids3D:half_sizes"][0], [1.75, 0.1, 0.1])
    assert e["/mission/plan/legs"].columns["LineStrips3D:radii"][0] == [-R.TRACK_WIDTH_UI]
    assert e["/mission/plan/pois"].columns["Boxes3D:radii"][0] == [-R.TRACK_WIDTH_UI]
    # the rectangles are outlines (the viewer filled them otherwise, hiding the lanes and footprints)
    assert e["/mission/plan/pois"].columns["Boxes3D:fill_mode"][0] == [rr.components.FillMode.MajorWireframe.value]
    for entity in ("/mission/detections", "/mission/targets", "/auv/reference/pose"):
        radii = [r for r in e[entity].columns["Points3D:radii"] if r]
        assert radii and all(x < 0 for r in radii for x in r), entity
    # the mapping leg is violet, the survey and transit legs grey
    assert e["/mission/plan/legs"].columns["LineStrips3D:colors"][0] == \
        [rgba(R.COLOR_PLAN_OTHER)] * 3 + [rgba(R.COLOR_PLAN_MAPPING)]


def rgba(c) -> int:
    """The packed 0xRRGGBBAA Rerun stores a colour as."""
    r, g, b = c[:3]
    a = c[3] if len(c) > 3 else 255
    return (r << 24) | (g << 16) | (b << 8) | a


def test_labels_short_and_rounded(mission_rrd):
    """The reference is 'ref' in the 3D view (it sits on the vehicle while holding); the event log
    carries it rounded to 0.1 m and 1 deg; the hull's label is hidden; detections are unlabelled
    (their POI's rectangle is)."""
    e = mission_rrd
    assert e["/auv/reference/pose"].columns["Points3D:labels"][-1] == ["ref"]
    assert e["/auv/reference/line"].columns["LineStrips3D:labels"][0] == ["ref"]
    texts = [t[0] for t in e["/auv/reference"].columns["TextLog:text"]]
    # 29.16583 -> 29.2, -2.59268 -> -2.6, 1.2345 rad = 70.73 deg -> 71
    assert "reference: hold pose N 29.2 E -2.6 D 3.0 heading 71 deg; DOFs surge,sway,heave,yaw" in texts
    assert texts[0] == "reference: track line N 5.0 E -4.0 D 3.0 -> N 45.0 E -4.0 D 3.0 at 0.50 m/s; " \
                       "DOFs surge,sway,heave,yaw"
    assert e["/auv/body/hull"].static["Ellipsoids3D:show_labels"] == [False]
    assert "Points3D:labels" not in e["/mission/detections"].columns
    assert e["/mission/plan/pois"].columns["Boxes3D:labels"][0] == ["POI 0"]


def test_hidden_targets_found_and_missed(mission_rrd):
    """Grey from the first message, T0 white from its detection (the nearest target, 0.3 m off),
    T1 and T2 red and labelled when the mission ends without them."""
    tg = mission_rrd["/mission/targets"]
    grey = rgba((120, 120, 120))
    assert tg.times_ns == [0, 20_000_000_000, MISSION_US * 1000]
    assert np.allclose(tg.columns["Points3D:positions"][0], [[n, e_, SEABED_M - 0.05] for _i, n, e_ in TARGETS])
    assert tg.columns["Points3D:colors"][0] == [grey] * 3
    assert tg.columns["Points3D:colors"][1] == [rgba(R.COLOR_TARGET), grey, grey]
    assert tg.columns["Points3D:colors"][2] == [rgba(R.COLOR_TARGET)] + [rgba(R.COLOR_TARGET_MISSED)] * 2
    assert tg.columns["Points3D:labels"][2] == ["", "T1 missed", "T2 missed"]
    det_text = mission_rrd["/mission/detections"].columns["TextLog:text"]
    assert [t for t in det_text if t] == [["detected POI 0 at N 15.3 E -4.0 D 8.0 (target T0, 0.3 m off)"]]
    status_text = [t[0] for t in mission_rrd["/mission/status"].columns["TextLog:text"]]
    assert status_text[-1] == "hidden targets not found: T1, T2"


def test_survey_swath_along_the_tracked_line(mission_rrd):
    """While surveying on a tracked line the swath is laid on the seabed: pieces SWATH_STEP_M long
    and the swath's width across, along the track (here north, east -4), covering the 20 m run."""
    sw = mission_rrd[R.SWATH_ENTITY]
    assert sw.static["Boxes3D:colors"] == [rgba(R.COLOR_SWATH)]
    halves = np.array([h[0] for h in sw.columns["Boxes3D:half_sizes"]])
    centres = np.array([c[0] for c in sw.columns["Boxes3D:centers"]])
    assert np.allclose(halves[:, 1], SWATH_M / 2) and np.all(halves[:, 0] >= R.SWATH_STEP_M / 2 - 1e-6)
    assert np.allclose(centres[:, 1], -4.0, atol=1e-5) and np.allclose(centres[:, 2], SEABED_M - 0.01, atol=1e-5)
    covered = 2 * halves[:, 0].sum()
    assert covered == pytest.approx(20.0, abs=R.SWATH_STEP_M)   # 40 s at 0.5 m/s
    area = mission_rrd["/mission/survey/area"].static["LineStrips3D:strips"][0]
    assert len(area) == 5 and area[0] == area[-1]


def test_positions_on_the_globe(mission_rrd):
    """/geo/vehicle holds the pose as latitude/longitude about mission.origin, one a second; the
    last (N 25, E -4) agrees with the ellipsoid's closed form to 1e-8 deg (1 mm)."""
    g = mission_rrd["/geo/vehicle"]
    assert g.times_ns == [1_000_000_000 * k for k in range(41)]
    lat, lon = g.columns["GeoPoints:positions"][-1][0]
    want = lat_lon_closed_form(25.0, -4.0, *ORIGIN)
    assert lat == pytest.approx(want[0], abs=1e-8) and lon == pytest.approx(want[1], abs=1e-8)
    legs = mission_rrd["/geo/plan/legs"].columns["GeoLineStrings:line_strings"][0]
    assert len(legs) == 4
    assert legs[0][0] == pytest.approx(list(ORIGIN), abs=1e-10)   # the first waypoint is NED (0, 0)
    track = mission_rrd["/geo/track/truth"]
    assert track.rows == pytest.approx(20.0 / R.GEO_TRAIL_STEP_M, abs=1)


def test_known_point_and_inverse():
    """100 m north and 50 m east of the demo's origin against the closed form (to 6e-8 deg, 3 mm
    of longitude here: the closed form's own error is 1.6 mm), and back."""
    o = GeoOrigin(*ORIGIN)
    (lat, lon), = o.lat_lon([[100.0, 50.0, 0.0]])
    want = lat_lon_closed_form(100.0, 50.0, *ORIGIN)
    assert lat == pytest.approx(want[0], abs=6e-8) and lon == pytest.approx(want[1], abs=6e-8)
    assert lat - ORIGIN[0] == pytest.approx(100.0 / 111_400.0, rel=2e-3)   # a degree of latitude at 64 deg: 111.4 km
    n, e, _d = o.ned(lat, lon, 0.0)
    assert (n, e) == pytest.approx((100.0, 50.0), abs=1e-6)
    with pytest.raises(ValueError, match="latitude_deg"):
        GeoOrigin(91.0, 0.0)


def test_geojson_geometry():
    """A POI rectangle 20 x 4 m at heading 0 around N 15 E -4: a closed ring of its four corners,
    counter-clockwise (RFC 7946), [lon, lat] within 1e-8 deg of the closed form; a rectangle at
    heading 90 deg swaps its sides; detections and targets carry their ids and state."""
    o = GeoOrigin(*ORIGIN)
    g = MissionGeometry(pois=[(0, (15.0, -4.0, SEABED_M), 20.0, 4.0, 0.0)],
                        detections=[(0, 20.0, (15.3, -4.0, SEABED_M), 0, 0.3)],
                        hidden_targets=[(0, 15.0, -4.0, True), (1, 28.0, 5.0, False)],
                        waypoints_ned=[[0, 0, 3], [5, -10, 3]], leg_poi=[-1, -1],
                        track_truth_ned=np.array([[0.0, 0.0, 1.0], [5.0, -10.0, 3.0]]))
    doc = mission_geojson(o, g, name="test")
    rect = next(f for f in doc["features"] if f["properties"]["kind"] == "rectangle")
    ring = rect["geometry"]["coordinates"][0]
    assert len(ring) == 5 and ring[0] == ring[-1]
    corners = [(5.0, -6.0), (5.0, -2.0), (25.0, -2.0), (25.0, -6.0)]
    for (lon, lat), (n, e) in zip(ring, corners):
        want = lat_lon_closed_form(n, e, *ORIGIN)
        assert lat == pytest.approx(want[0], abs=1e-8) and lon == pytest.approx(want[1], abs=1e-8)
    shoelace = sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(ring, ring[1:]))
    assert shoelace > 0, "the ring runs clockwise"
    turned = rectangle_ne((0.0, 0.0), 20.0, 4.0, math.pi / 2)
    assert np.ptp(turned[:, 1]) == pytest.approx(20.0) and np.ptp(turned[:, 0]) == pytest.approx(4.0)
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    assert kinds.count("leg") == 1 and kinds.count("track") == 1 and kinds.count("hidden_target") == 2
    det = next(f for f in doc["features"] if f["properties"]["kind"] == "detection")
    assert det["properties"] == {"kind": "detection", "poi_id": 0, "time_s": 20.0, "target_id": 0, "error_m": 0.3}
    found = {f["properties"]["id"]: f["properties"]["found"] for f in doc["features"]
             if f["properties"]["kind"] == "hidden_target"}
    assert found == {0: True, 1: False}


def write_run_folder(tmp: Path) -> Path:
    """A run folder as the launcher leaves it, as far as the GeoJSON needs: the log of
    mission_messages() and the resolved scenario's mission section."""
    run = tmp / "run"
    run.mkdir()
    log = lcm.EventLog(str(run / "bus.lcmlog"), "w", overwrite=True)
    for i, (ch, m) in enumerate(mission_messages()):
        log.write_event(i, ch, m.encode())
    log.close()
    resolved = {"scenario": {"environment": {"seabed_depth_m": SEABED_M},
                             "mission": {"origin": {"latitude_deg": ORIGIN[0], "longitude_deg": ORIGIN[1]},
                                         "survey": {"area": {"center_ne_m": list(AREA[0]), "length_m": AREA[1],
                                                             "width_m": AREA[2], "heading_deg": AREA[3]},
                                                    "swath_width_m": SWATH_M},
                                         "hidden_targets": [{"id": i, "position_ne_m": [n, e]} for i, n, e in TARGETS]}},
                "vehicle": {"name": "case_study", "hull": {"length_m": 3.5, "diameter_m": 0.2}}}
    (run / "scenario.resolved.yaml").write_text(yaml.safe_dump(resolved))
    return run


def test_run_folder_geojson(tmp_path):
    """track.geojson of a run folder: the true track from N 5 to N 25 along E -4, the plan's legs,
    the rectangle, the detection linked to T0 with its 0.3 m error, T0 found and T1, T2 not."""
    run = write_run_folder(tmp_path)
    out = write_geojson(run)
    assert out == run / "track.geojson"
    doc = json.loads(out.read_text())
    feats = {f["properties"]["kind"]: [] for f in doc["features"]}
    for f in doc["features"]:
        feats[f["properties"]["kind"]].append(f)
    track = feats["track"][0]["geometry"]["coordinates"]
    assert track[0] == pytest.approx(list(reversed(lat_lon_closed_form(5.0, -4.0, *ORIGIN))), abs=1e-8)
    assert track[-1] == pytest.approx(list(reversed(lat_lon_closed_form(25.0, -4.0, *ORIGIN))), abs=1e-8)
    assert len(feats["leg"]) == 4 and feats["leg"][-1]["properties"]["poi_id"] == 0
    assert feats["detection"][0]["properties"]["target_id"] == 0
    assert feats["detection"][0]["properties"]["error_m"] == pytest.approx(0.3)
    assert {f["properties"]["id"]: f["properties"]["found"] for f in feats["hidden_target"]} == \
        {0: True, 1: False, 2: False}
    assert len(feats["survey_area"]) == 1 and len(feats["rectangle"]) == 1
    # no origin, no file
    (run / "scenario.resolved.yaml").write_text(yaml.safe_dump({"scenario": {"mission": {}}}))
    assert write_geojson(run, tmp_path / "none.geojson") is None and not (tmp_path / "none.geojson").exists()


def test_thinning_rows_and_the_replay_agree_with_the_live_path(tmp_path):
    """At 20 Hz ticks a row every 0.1 s (every other tick) and the last message; the replay, which
    leaves most messages undecoded, draws what the live path (every message decoded) draws."""
    run = write_run_folder(tmp_path)
    replay = tmp_path / "replay.rrd"
    build_recording(run, replay, record_period_s=R.RECORD_PERIOD_S)
    v = VehicleInfo.from_run_dir(run)
    live = tmp_path / "live.rrd"
    r = Recorder(open_stream(live, blueprint=make_blueprint(None, v)), v, flush_period_s=None)
    for ch, m in mission_messages():
        r.on_message(ch, m)
    r.close()
    a, b = read_rrd(replay), read_rrd(live)
    assert a["/auv/body"].times_ns == [100_000_000 * k for k in range(401)]
    for path in b:
        assert a[path].times_ns == b[path].times_ns, path
        assert a[path].columns == b[path].columns, path


def test_utime_is_read_without_decoding():
    """Every type's first field is its utime: read from the encoded bytes it is the decoded one."""
    from auvbus.eventlog import CHANNEL_TYPES
    checked = set()
    for ch, t in CHANNEL_TYPES.items():
        m = t()
        if "utime" not in m.__slots__:
            continue
        assert m.__slots__[0] == "utime", ch
        m.utime = 1_234_567_890_123
        for name, typename in zip(m.__slots__, m.__typenames__):
            if typename == "string" and getattr(m, name) is None:
                setattr(m, name, "")
        try:
            data = m.encode()
        except Exception:  # noqa: BLE001 - a default message some of whose arrays need sizes
            continue
        assert utime_of(data) == 1_234_567_890_123, ch
        checked.add(ch)
    assert {"AUV_STATE", "AUV_NAV", "SIM_CLOCK", "AUV_POI_DETECTION"} <= checked
    for ch, m in mission_messages()[:3]:       # and messages with arrays and strings
        assert utime_of(m.encode()) == m.utime, ch


def test_top_down_camera_holds_the_mission():
    """Straight above the middle of the survey area and targets, high enough that 55 deg of view
    hold their extent with 5 m to spare each side."""
    eye, target = top_down_eye(vehicle())
    assert target == pytest.approx([22.5, 0.0, SEABED_M])   # north 0 (start) ... 45, east -10 ... 10
    assert eye[:2] == pytest.approx(target[:2])
    height = target[2] - eye[2]
    assert 2 * height * math.tan(math.radians(55.0) / 2) == pytest.approx(45.0 + 10.0)


def test_top_down_camera_without_a_mission():
    """Above the start, 6 hull lengths (here more than 20 m) up, looking straight down at it."""
    v = VehicleInfo(length_m=4.0, seabed_depth_m=20.0, initial_position_ned_m=(1.0, 2.0, 3.0), known=True)
    eye, target = top_down_eye(v)
    assert target == [1.0, 2.0, 3.0] and eye == [1.0, 2.0, 3.0 - 24.0]


def blueprint_view_list(bp, tmp: Path) -> list[dict]:
    """The views of a blueprint as the viewer gets it (saved, read back with Rerun's reader), each
    {"name": display name, "class": view class, "origin": its origin, "props": {property:
    {component: value}}, "overrides": {entity: {component: value}}}."""
    path = tmp / "blueprint.rbl"
    bp.save(R.APPLICATION_ID, str(path))
    from rerun.chunk import RrdReader
    reader = RrdReader(path)
    by_id: dict = {}
    for chunk in reader.stream(store=reader.blueprints()[0]):
        parts = chunk.entity_path.strip("/").split("/")
        if parts[0] != "view" or len(parts) < 2:
            continue
        rb = chunk.to_record_batch()
        comps = {n: rb.column(n).to_pylist()[-1] for n in rb.schema.names if ":" in n}
        view = by_id.setdefault(parts[1], {"props": {}, "overrides": {}})
        rest = parts[2:]
        if not rest:
            view["class"] = comps.get("ViewBlueprint:class_identifier", [view.get("class")])[0]
            view["name"] = comps.get("ViewBlueprint:display_name", [view.get("name")])[0]
            view["origin"] = comps.get("ViewBlueprint:space_origin", [view.get("origin")])[0]
        elif rest[:2] == ["ViewContents", "overrides"] and "visualizers" in rest:
            entity = "/" + "/".join(rest[2:rest.index("visualizers")])
            view["overrides"].setdefault(entity, {}).update(comps)
        else:
            view["props"].setdefault(rest[0], {}).update(comps)
    return list(by_id.values())


def blueprint_views(bp, tmp: Path) -> dict:
    """blueprint_view_list by display name (the last of views of the same name)."""
    return {v["name"]: v for v in blueprint_view_list(bp, tmp)}


def test_legends_and_the_colour_key(tmp_path):
    """Rerun draws a plot's legend inside the plot, over its data: the panels whose lines are the
    sources (Pose, Velocity, Autopilot, Thrusters with a known vehicle) show none, a colour key sits
    in each of those tabs instead; the POI coverage keeps its legend, top-left; without a vehicle the
    thrusters' first panel names them in a legend. Body velocity is a panel per component, each with
    two lines (truth, nav): no panel of eight."""
    v = VehicleInfo(name="case_study", length_m=3.5, known=True, seabed_depth_m=SEABED_M, thrusters=(
        R.Thruster("stern", (-1.75, 0.0, 0.0), (1.0, 0.0, 0.0), 60.0),
        R.Thruster("sway_fore", (0.5, 0.0, 0.0), (0.0, 1.0, 0.0), 56.0),
        R.Thruster("sway_aft", (-0.5, 0.0, 0.0), (0.0, 1.0, 0.0), 56.0)))
    views = blueprint_views(make_blueprint(None, v), tmp_path)
    series = {n: w for n, w in views.items() if w["class"] == "TimeSeries"}
    assert {"Surge u [m/s]", "Sway v [m/s]", "Heave w [m/s]", "Speed |V| [m/s]"} <= set(series)
    assert "Body velocity [m/s]" not in series
    assert series["Surge u [m/s]"]["origin"] == "/plots/velocity/u"
    for name, w in series.items():
        legend = w["props"]["PlotLegend"]
        assert legend["PlotLegend:corner"] == [rrb_corner("LeftTop")], name
        assert legend["PlotLegend:visible"] == [name == "POI coverage [0..1]"], name
    keys = [w for w in blueprint_view_list(make_blueprint(None, v), tmp_path) if w["class"] == "TextDocument"]
    assert len(keys) == 4 and all(w["origin"] == R.KEY_ENTITY for w in keys)   # Pose, Velocity, Autopilot, Thrusters
    # a log alone (no vehicle): the thrusters' colours are Rerun's, so their first panel has a legend
    bare = blueprint_views(make_blueprint(None, None), tmp_path)
    assert bare["Command sent [-1, 1]"]["props"]["PlotLegend"]["PlotLegend:visible"] == [True]
    assert bare["Thrust [N]"]["props"]["PlotLegend"]["PlotLegend:visible"] == [False]


def rrb_corner(name: str) -> int:
    import rerun.blueprint as rrb
    return getattr(rrb.Corner2D, name).value


def test_the_key_names_the_colours_and_the_time_axis():
    """The key says every source's colour and, for a vehicle, each thruster's DOF (read from the
    axis it pushes along), and how Rerun writes a time on the plots' axis: 7 min 30 s is 450 s."""
    v = VehicleInfo(thrusters=(R.Thruster("stern", (-1.75, 0, 0), (1, 0, 0)), R.Thruster("aft_lift", (-1, 0, 0), (0, 0, -1)),
                               R.Thruster("bow_lift", (1, 0, 0), (0, 0, 1))))
    text = R.key_text(v)
    for words in ("**blue** truth", "**orange** navigation", "**green** reference", "**grey** the autopilot's error",
                  "stern surge", "bow_lift, aft_lift heave"):
        assert words in text, words
    assert f"+7m 30s is {7 * 60 + 30} s" in text
    assert "thrusters" not in R.key_text(VehicleInfo())


def test_time_is_a_duration_timeline_in_seconds(mission_rrd, tmp_path):
    """Every temporal row is on one timeline, sim_time, a duration (the viewer's time panel and
    its hover read seconds, +450.0s; its plot axis writes whole minutes +7m): no second timeline
    and no wall-clock log_time. A row's sim_time is its message's utime."""
    from rerun.chunk import RrdReader
    out = tmp_path / "t.rrd"
    v = vehicle()
    r = Recorder(open_stream(out, blueprint=make_blueprint(None, v)), v, flush_period_s=None)
    for ch, m in mission_messages():
        r.on_message(ch, m)
    r.close()
    timelines = set()
    for chunk in RrdReader(out).stream():
        if chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        for f in rb.schema:
            if ":" not in f.name and not f.name.startswith("rerun.") and f.name != "row_id":
                timelines.add((f.name, str(f.type)))
    assert {n for n, _t in timelines} == {R.TIMELINE}, timelines
    assert {t for _n, t in timelines} == {"duration[ns]"}, timelines
    assert mission_rrd["/plots/position/north/truth"].times_ns[-1] == 40_000_000 * 1000   # the last tick, 40 s


def test_the_reference_is_labelled_in_the_3d_view_only(tmp_path):
    """From above, the reference's 'ref' sat on the POI's label and the vehicle: the top-down
    view's overrides turn the labels of the reference's point and line off; the 3D view keeps them."""
    views = blueprint_views(make_blueprint(None, vehicle()), tmp_path)
    top, view3d = views[R.VIEW_TOP_NAME], views[R.VIEW_3D_NAME]
    assert top["overrides"]["/auv/reference/pose"]["Points3D:show_labels"] == [False]
    assert top["overrides"]["/auv/reference/line"]["LineStrips3D:show_labels"] == [False]
    for entity in R.REFERENCE_ENTITIES:
        assert entity not in view3d["overrides"], entity
    # the trails keep their time range in both views
    for entity in R.TRAJECTORY_ENTITIES:
        assert entity in top["overrides"] and entity in view3d["overrides"], entity


def test_plot_colours_agree_with_the_pngs():
    """The recording's plots follow the PNGs' rule (auvsim/plots/style.py, which viz does not
    import): the DOFs' colours are the same Okabe-Ito ones; the truth and the navigation are,
    of the PNGs' palette, nearest to its truth blue and measured orange (CIE76), brighter for the
    viewer's dark background; each shipped vehicle's thrusters serve the same DOF read from their
    axis as from their names."""
    from auvsim.plots import style

    def rgb(h: str) -> tuple[int, int, int]:
        return int(h[1:3], 16), int(h[3:5], 16), int(h[5:7], 16)
    assert {d: R.DOF_COLORS[d] for d in R.DOF_COLORS} == {d: rgb(h) for d, h in style.DOF_COLOURS.items()}
    palette = {n: rgb(getattr(style, n)) for n in ("BLACK", "ORANGE", "SKY_BLUE", "GREEN", "YELLOW", "BLUE",
                                                   "VERMILLION", "PURPLE", "GREY")}
    nearest = {ours: min(palette, key=lambda n: math.dist(lab(palette[n]), lab(ours)))
               for ours in (R.COLOR_TRUTH, R.COLOR_NAV)}
    assert palette[nearest[R.COLOR_TRUTH]] == rgb(style.TRUTH)
    assert palette[nearest[R.COLOR_NAV]] == rgb(style.MEASURED)
    checked = 0
    for path in sorted((Path(__file__).resolve().parents[2] / "vehicles").glob("*.yaml")):
        for name, t in ((yaml.safe_load(path.read_text()) or {}).get("thrusters") or {}).items():
            ours = R.thruster_dof(R.Thruster(name, tuple(t["position_body_m"]), tuple(t["direction_body"])))
            assert ours == style.thruster_dof(name), (path.name, name)
            checked += 1
    assert checked >= 5
