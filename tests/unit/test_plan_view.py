"""plan_view.png's data (auvsim.plots.plan_data): the survey's lanes, the cells the camera saw,
the legs flown per POI, found and missed targets, detections and their error, the track split by
phase, the scale bar, when a run gets a plan view. Numbers from the geometry of each case."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

import auv
from auvbus.contract import Mode, Phase
from auvsim.plots import plan_data as pd
from mission_planner.core import Camera, Rectangle
from mission_planner.core.state_machine import MappingConfig, SurveyConfig


def _status(utime: int, phase: int, poi: int = -1, leg: int = -1):
    m = auv.mission_status_t()
    m.utime, m.phase, m.current_poi, m.current_leg = utime, phase, poi, leg
    return m


def _state(utime: int, north: float, east: float, depth: float = 2.0, heading: float = 0.0):
    s = auv.vehicle_state_t()
    s.utime, s.position_ned, s.rpy = utime, [north, east, depth], [0.0, 0.0, heading]
    return s


def _plan(utime: int, waypoints, leg_poi, pois=()):
    p = auv.mission_plan_t()
    p.utime = utime
    p.num_waypoints, p.waypoints_ned, p.leg_poi = len(waypoints), [list(w) for w in waypoints], list(leg_poi)
    p.num_pois = len(pois)
    p.poi_id = [i for i, _ in pois]
    p.poi_center_ned = [list(r.center_ned_m) for _, r in pois]
    p.poi_length = [r.length_m for _, r in pois]
    p.poi_width = [r.width_m for _, r in pois]
    p.poi_heading = [r.heading_rad for _, r in pois]
    return p


def test_the_demos_survey_has_three_full_length_lanes_six_metres_apart():
    # scenarios/poi_survey.yaml: area 40 x 20 m about (25, 0), heading 0, swath 8 m, overlap 0.1.
    # Lane spacing <= 8 (1 - 0.1) = 7.2 m over 20 - 8 = 12 m between the outer lanes: 3 lanes at
    # east -6, 0, 6, each the area's full length, north 5 to 45 (a swath sensor sees abeam only).
    area = Rectangle((25.0, 0.0, 8.0), 40.0, 20.0, 0.0)
    mission = SimpleNamespace(survey=SurveyConfig(area, 8.0, 0.1))
    got_area, lanes, swath = pd.survey_geometry(mission)
    assert got_area == area and swath == 8.0
    assert sorted(float(lane[0, 1]) for lane in lanes) == pytest.approx([-6.0, 0.0, 6.0])
    for lane in lanes:
        assert lane[0, 1] == pytest.approx(lane[1, 1])  # north-south lanes
        assert sorted(lane[:, 0]) == pytest.approx([5.0, 45.0])
    assert pd.survey_geometry(SimpleNamespace(survey=None)) == (None, [], None)


def _mapping() -> SimpleNamespace:
    # a 90 x 90 deg camera 1 m above the seabed sees 2 h tan 45 deg = 2 m by 2 m
    return SimpleNamespace(mapping=MappingConfig(Camera(90.0, 90.0), seabed_depth_m=10.0, altitude_m=1.0,
                                                 cell_size_m=0.1), survey=None, hidden_targets=())


def test_the_cells_seen_are_those_under_the_footprint_while_mapping_only():
    rect = Rectangle((0.0, 0.0, 10.0), 4.0, 2.0, 0.0)  # north -2..2, east -1..1: 40 x 20 cells of 0.1 m
    north = np.linspace(-1.0, 0.0, 21)  # the footprint's centre from -1 to 0: it covers north -2..1
    states = [_state(k, n, 0.0, depth=9.0) for k, n in enumerate(north)]
    statuses = [_status(k, Phase.MAPPING) for k in range(len(north))]
    # the same poses further north, but in TRANSIT: they do not count
    states += [_state(100 + k, 1.0, 0.0, depth=9.0) for k in range(5)]
    statuses += [_status(100 + k, Phase.TRANSIT) for k in range(5)]
    grid = pd.true_coverage({7: rect}, states, statuses, _mapping())[7]
    assert grid.covered.shape == (40, 20)
    # cell centres north -1.95 ... 0.95 seen (30 of 40 rows), every column: 3/4 of the rectangle
    assert grid.fraction == pytest.approx(0.75)
    assert grid.covered[:30].all() and not grid.covered[30:].any()


def test_a_camera_above_its_max_altitude_sees_nothing():
    rect = Rectangle((0.0, 0.0, 10.0), 4.0, 2.0, 0.0)
    # the default max altitude is 1.25 x the mapping altitude (1 m): at 1.5 m nothing counts
    states = [_state(k, 0.0, 0.0, depth=8.5) for k in range(5)]
    grid = pd.true_coverage({0: rect}, states, [_status(k, Phase.MAPPING) for k in range(5)], _mapping())[0]
    assert grid.fraction == 0.0


def test_cell_corners_follow_the_rectangles_heading():
    # a 4 x 2 m rectangle heading east (90 deg): its length runs west to east, its width
    # north (port) to south (starboard); corner (0, 0) is (-L/2 along, -W/2 across) = (north 1, east -2)
    from mission_planner.core import CoverageGrid
    grid = CoverageGrid(Rectangle((0.0, 0.0, 0.0), 4.0, 2.0, math.pi / 2), 1.0)
    north, east = pd.cell_corners_ne(grid)
    assert north.shape == east.shape == (5, 3)
    assert (north[0, 0], east[0, 0]) == pytest.approx((1.0, -2.0))
    assert (north[-1, -1], east[-1, -1]) == pytest.approx((-1.0, 2.0))


def test_the_legs_flown_per_poi_are_the_plans_segments_under_mapping():
    # waypoints: start, a transit, a turn on the spot (no length), two lanes with a transfer
    wp = [(0, 0, 2), (10, 0, 2), (10, 0, 2), (20, 0, 2), (20, 1, 2), (10, 1, 2)]
    plan = _plan(0, wp, [-1, -1, 3, 3, 3, 3])
    statuses = [_status(1, Phase.TRANSIT, 3, 1), _status(2, Phase.MAPPING, 3, 2), _status(3, Phase.MAPPING, 3, 3),
                _status(4, Phase.MAPPING, 3, 3), _status(5, Phase.MAPPING, 3, 4), _status(6, Phase.MAPPING, 3, 5)]
    legs = pd.legs_flown([plan], statuses)
    assert list(legs) == [3]
    assert [seg.tolist() for seg in legs[3]] == [[[10, 0], [20, 0]], [[20, 0], [20, 1]], [[20, 1], [10, 1]]]
    # a re-plan moves the later legs: each tick's leg is read from the plan in force then
    moved = _plan(5, wp[:4] + [(20, 2, 2), (10, 2, 2)], [-1, -1, 3, 3, 3, 3])
    legs = pd.legs_flown([plan, moved], statuses)
    assert [seg.tolist() for seg in legs[3]][-2:] == [[[20, 0], [20, 2]], [[20, 2], [10, 2]]]


def test_targets_are_found_or_missed_as_the_outcome_links_them():
    targets = (SimpleNamespace(target_id=0, position_ned_m=(15.0, -4.0, 8.0)),
               SimpleNamespace(target_id=1, position_ned_m=(28.0, 5.0, 8.0)))
    mission = SimpleNamespace(hidden_targets=targets)
    outcome = {"pois": [{"id": 3, "target_id": 0}, {"id": 4, "target_id": None}]}
    marks = pd.target_marks(mission, outcome)
    assert [(m.target_id, m.found, m.poi_id) for m in marks] == [(0, True, 3), (1, False, None)]
    assert [m.found for m in pd.target_marks(mission, None)] == [None, None]  # the mission did not end
    d = auv.poi_detection_t()
    d.utime, d.poi_id, d.position_ned = 71_000_000, 3, [15.3, -4.4, 8.0]
    det = pd.detection_marks([d], marks)[0]
    assert (det.target_id, det.time_s) == (0, 71.0)
    assert det.error_m == pytest.approx(0.5)  # a 3-4-5 triangle: 0.3 m north, 0.4 m west


def test_the_track_is_split_by_phase_without_gaps():
    track = np.array([[0, 0], [0, 0], [1, 0], [2, 0], [2, 1], [2, 2]], dtype=float)
    status_t = np.array([0.0, 1.0, 4.0, 5.0])
    phase = pd.phase_at(np.arange(6.0), status_t, np.array([Phase.DIVE, Phase.SURVEY, Phase.MAPPING, Phase.DONE]))
    assert phase.tolist() == [Phase.DIVE, Phase.SURVEY, Phase.SURVEY, Phase.SURVEY, Phase.MAPPING, Phase.DONE]
    pieces = pd.phase_pieces(track, phase)
    assert [p for p, _ in pieces] == [Phase.DIVE, Phase.SURVEY, Phase.MAPPING, Phase.DONE]
    for (_, a), (_, b) in zip(pieces, pieces[1:]):
        assert np.array_equal(a[-1], b[0])  # each piece ends where the next begins
    view = pd.PlanView(track, phase, np.zeros((0, 2)), mission=True)
    # the dive (in place) and the one DONE tick draw nothing on the map: no legend entry for them
    assert pd.phases_on_map(view) == [Phase.SURVEY, Phase.MAPPING]
    assert pd.phase_at(np.arange(2.0), np.zeros(0), np.zeros(0)).tolist() == [-1, -1]


def test_the_scale_bar_is_a_round_length_of_about_a_quarter_of_the_view():
    assert pd.scale_bar_m(26.0) == 5.0  # the demo's map: a quarter is 6.5 m
    assert pd.scale_bar_m(1.7) == 0.2  # cs1: 0.425 m
    assert pd.scale_bar_m(100.0) == 20.0
    assert pd.scale_bar_m(4.0) == 1.0  # exactly a quarter


def test_a_run_gets_a_plan_view_when_it_moved_or_flew_a_mission():
    still = np.column_stack([1e-16 * np.arange(10), np.zeros(10)])  # cs3's dive: rounding in north
    assert pd.horizontal_motion_m(still) < 1e-14
    assert not pd.worth_drawing(pd.PlanView(still, np.full(10, -1), np.zeros((0, 2))))
    sway = np.column_stack([np.zeros(10), np.linspace(0.0, 1.0, 10)])  # cs1: 1 m east
    assert pd.horizontal_motion_m(sway) == pytest.approx(1.0)
    assert pd.worth_drawing(pd.PlanView(sway, np.full(10, -1), np.zeros((0, 2))))
    assert pd.worth_drawing(pd.PlanView(still, np.full(10, -1), np.zeros((0, 2)), mission=True))


def test_the_references_asked_for_are_each_listed_once():
    refs = []
    for mode, pose, line in ((Mode.HOLD_POSE, (0, 1, 2), None), (Mode.HOLD_POSE, (0, 1, 2), None),
                             (Mode.TRACK_LINE, None, ((0, 1, 2), (5, 1, 2))), (Mode.HOLD_POSE, (5, 1, 2), None)):
        r = auv.autopilot_reference_t()
        r.mode = mode
        if pose:
            r.pose_ned = list(pose)
        if line:
            r.line_start_ned, r.line_end_ned = list(line[0]), list(line[1])
        refs.append(r)
    holds, lines = pd.reference_targets(refs)
    assert holds.tolist() == [[0.0, 1.0], [5.0, 1.0]]
    assert [seg.tolist() for seg in lines] == [[[0.0, 1.0], [5.0, 1.0]]]


def test_plan_view_puts_it_together_from_the_log():
    rect = Rectangle((0.0, 0.0, 10.0), 4.0, 2.0, 0.0)
    plan = _plan(0, [(-3, 0, 9), (-1, 0, 9), (0, 0, 9)], [-1, 5, 5], pois=[(5, rect)])
    states = [_state(k, n, 0.0, depth=9.0) for k, n in enumerate(np.linspace(-3.0, 0.0, 31))]
    statuses = [_status(k, Phase.TRANSIT if k < 20 else Phase.MAPPING, 5, 1 if k < 20 else 2) for k in range(31)]
    for s in statuses:
        s.num_pois, s.poi_id, s.poi_coverage, s.poi_energy, s.poi_failed = 1, [5], [0.5], [0.0], [False]
    view = pd.plan_view({"AUV_STATE": states, "AUV_MISSION_STATUS": statuses, "AUV_MISSION_PLAN": [plan]},
                        _mapping(), None)
    assert view.mission and [p.poi_id for p in view.pois] == [5]
    poi = view.pois[0]
    # mapped from north -1 to 0 (ticks 20..30): the footprint covers north -2..1 of -2..2
    assert poi.coverage == pytest.approx(0.75) and poi.visit == 1 and not poi.failed
    assert [seg.tolist() for seg in poi.legs] == [[[-1.0, 0.0], [0.0, 0.0]]]
    assert view.start_ne_m.tolist() == [-3.0, 0.0] and view.end_ne_m.tolist() == [0.0, 0.0]
    # without the mission's camera (no mission.json) the planner's own coverage is shown
    assert pd.plan_view({"AUV_STATE": states, "AUV_MISSION_STATUS": statuses, "AUV_MISSION_PLAN": [plan]}
                        ).pois[0].coverage == 0.5


def _write_log(path, east_m: np.ndarray) -> None:
    """A bus log of AUV_STATE only, the vehicle at north 0 and the given east positions, 0.05 s apart."""
    import lcm
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for k, e in enumerate(east_m):
        s = _state(k * 50_000, 0.0, float(e))
        log.write_event(k * 50_000, "AUV_STATE", s.encode())
    log.close()


@pytest.mark.parametrize("east_m, plan_view", [(1e-16 * np.arange(40), False),  # rounding: no plan view
                                               (np.linspace(0.0, 1.0, 40), True)])  # 1 m of sway: one
def test_the_entry_point_writes_a_plan_view_only_for_a_run_that_moved(tmp_path, east_m, plan_view):
    pytest.importorskip("matplotlib")
    from auvsim.plots import PLAN_VIEW_PNG, summary_plot
    _write_log(tmp_path / "bus.lcmlog", east_m)
    (tmp_path / PLAN_VIEW_PNG).write_bytes(b"left over from an earlier drawing")
    assert summary_plot(tmp_path / "bus.lcmlog", tmp_path / "summary.png", "t")
    assert (tmp_path / "summary.png").stat().st_size > 10_000
    assert (tmp_path / PLAN_VIEW_PNG).exists() == plan_view  # an old one does not stay behind
    assert not list(tmp_path.glob(".*.tmp*"))  # no temporary file left


@pytest.mark.parametrize("with_telemetry", [False, True])
def test_the_commands_are_read_only_from_a_log_without_thruster_telemetry(tmp_path, monkeypatch, with_telemetry):
    """A plant without AUV_THRUSTER_STATE: the summary plots what was commanded, read in a second
    pass; with telemetry the commands are not decoded at all."""
    import lcm

    import auvsim.plots.summary as summary
    from auvsim.plots import COMMAND_CHANNEL, summary_plot
    log = lcm.EventLog(str(tmp_path / "bus.lcmlog"), "w", overwrite=True)
    for k in range(5):
        log.write_event(k, "AUV_STATE", _state(k * 50_000, 0.0, 0.0).encode())
        c = auv.thruster_command_t()
        c.utime, c.num_thrusters, c.names, c.command = k * 50_000, 1, ["sway_fore"], [0.5]
        log.write_event(k, COMMAND_CHANNEL, c.encode())
        if with_telemetry:
            m = auv.thruster_state_t()
            m.utime, m.num_thrusters, m.names = k * 50_000, 1, ["sway_fore"]
            m.command_applied, m.thrust, m.shaft_speed, m.power, m.energy = [0.5], [1.0], [1.0], [1.0], [0.0]
            log.write_event(k, "AUV_THRUSTER_STATE", m.encode())
    log.close()
    seen = {}
    monkeypatch.setattr(summary, "draw_summary", lambda msgs, *a: seen.update(msgs) or False)
    summary_plot(tmp_path / "bus.lcmlog", tmp_path / "summary.png", "t")
    assert len(seen.get(COMMAND_CHANNEL, [])) == (0 if with_telemetry else 5)


def test_the_missions_end_is_told_under_the_legend():
    pytest.importorskip("matplotlib")
    from auvsim.plots.plan_view import mission_outcome_text
    text = mission_outcome_text({"phase": "FAILED", "time_s": 412.26, "failed": True,
                                 "reason": "dive: leg timed out after 90 s"})
    assert text == "mission FAILED at t = 412 s\ndive: leg timed out after 90 s"
    assert mission_outcome_text(None) == ""  # the mission did not end: nothing claimed


def test_a_found_target_is_labelled_by_the_poi_it_became():
    """The demo's T2 became POI 1 (its rectangle's and metrics.json's id): the label leads with the
    POI; a missed target has no POI and keeps its own id."""
    found = pd.TargetMark(2, (38.0, -3.0), True, 1)
    det = pd.DetectionMark(1, 117.2, (38.0, -3.0), 2, 0.004)
    assert pd.target_label(found, det) == "POI 1 (target T2)\nfound at 117 s\nreported 0.00 m off"
    assert pd.target_label(found, None) == "POI 1 (target T2)"
    assert pd.target_label(pd.TargetMark(0, (0.0, 0.0), False, None), None) == "target T0: MISSED"
    assert pd.target_label(pd.TargetMark(0, (0.0, 0.0), None, None), None) == "target T0"


def test_a_targets_label_goes_to_the_side_the_track_leaves_free():
    """A leg 1-3 m east of the target: the label goes west (left); the same leg west of it: east."""
    north = np.linspace(-5.0, 5.0, 101)
    east_leg = np.column_stack([north, np.full_like(north, 2.0)])
    west_leg = np.column_stack([north, np.full_like(north, -2.0)])
    assert pd.label_side((0.0, 0.0), east_leg, box_width_m=3.0, box_height_m=1.0, gap_m=0.5) == "left"
    assert pd.label_side((0.0, 0.0), west_leg, box_width_m=3.0, box_height_m=1.0, gap_m=0.5) == "right"
    # a leg through the target itself, inside the gap, takes neither side: left, as before
    through = np.column_stack([north, np.zeros_like(north)])
    assert pd.label_side((0.0, 0.0), through, 3.0, 1.0, 0.5) == "left"
    # near the map's west edge the label goes east even over the leg: it stays on the map
    assert pd.label_side((0.0, 0.0), east_leg, 3.0, 1.0, 0.5, east_limits_m=(-2.0, 10.0)) == "right"


def test_coverage_reads_in_percent_in_the_missions_end_too():
    """The planner writes `min coverage (by navigation) 0.998` (mission_planner's reason, 3
    decimals); the map writes 99.8 %: the text under the legend says it the map's way."""
    from auvsim.plots.plan_view import mission_outcome_text
    text = mission_outcome_text({"phase": "DONE", "time_s": 1090.0,
                                 "reason": "3 of 3 POIs mapped, min coverage (by navigation) 0.998"})
    assert "min coverage (by navigation) 99.8 %" in text.replace("\n", " ") and "0.998" not in text
    assert pd.coverage_in_percent("coverage 1.000 of POI 2") == "coverage 100.0 % of POI 2"
    assert pd.coverage_in_percent("coverage 99.8 % seen") == "coverage 99.8 % seen"  # already percent


def test_a_navigation_track_on_the_true_track_is_found():
    from auvsim.plots.series import on_track
    """Within the tolerance of the polyline, not only of its vertices: points half-way between
    vertices 1 m apart, 4 mm off the line, are 0.5 m from the nearest vertex yet on the track."""
    track = np.column_stack([np.linspace(0.0, 10.0, 11), np.zeros(11)])
    between = np.column_stack([np.arange(0.5, 10.0, 1.0), np.full(10, 0.004)])
    assert on_track(track, between, 0.01)
    assert not on_track(track, between + [0.0, 0.05], 0.01)
    assert not on_track(track, [[11.0, 0.0]], 0.5)  # beyond the end of the track
    assert not on_track(track, np.full((3, 2), np.nan), 0.01)
