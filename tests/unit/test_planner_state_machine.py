"""MissionPlanner against a scripted navigation feed: a fake vehicle that moves toward each
reference at a fixed speed. Every phase in order, done with >= 95 % coverage per rectangle; an
unreachable POI times out, only it fails, the mission goes on and ends."""

import math
import time

import pytest

from mission_planner.core.detection import DetectionModel, Target
from auvbus.angles import wrap_angle
from auvbus.contract import VALID_ATTITUDE, VALID_POSITION, HeadingPolicy, Mode, Phase
from auvbus.values import Nav
from mission_planner.core.geometry import Camera, LanePolicy, LegKind, Rectangle
from mission_planner.core.state_machine import (
    EndAction, MappingConfig, MissionConfig, MissionPlanner, Poi, PoiState,
    SurveyConfig, Tolerances,
)

SEABED_M = 20.0
DT_S = 0.1
POWER_W = 10.0  # the fake vehicle's thrusters draw this while it runs


class FakeVehicle:
    """Moves straight toward the reference (hold: the pose, line: the line's end) at a fixed
    speed (the line's speed if lower), depth at a fixed rate, turns at a fixed rate."""

    def __init__(self, north=0.0, east=0.0, depth=0.0, heading=0.0, speed=1.0, climb=0.5, turn=0.5):
        self.n, self.e, self.d, self.h = north, east, depth, heading
        self.speed, self.climb, self.turn = speed, climb, turn
        self.energy_j = 0.0
        self.frozen = False

    def nav(self) -> Nav:
        return Nav(0.0, (self.n, self.e, self.d), self.d, (0.0, 0.0, wrap_angle(self.h)),
                   altitude_m=SEABED_M - self.d)

    def move(self, ref, dt=DT_S):
        self.energy_j += POWER_W * dt
        if ref.mode == Mode.IDLE or self.frozen:
            return
        if ref.mode == Mode.HOLD_POSE:
            target, speed, heading = ref.pose_ned_m, self.speed, ref.heading_rad
        else:
            target, speed = ref.line_end_ned_m, min(self.speed, ref.speed_m_s)
            length = math.dist(ref.line_start_ned_m[:2], ref.line_end_ned_m[:2])
            along = ref.heading_policy == HeadingPolicy.ALONG_LINE and length > 1e-6
            heading = line_course(ref) if along else ref.heading_rad
        dn, de = target[0] - self.n, target[1] - self.e
        dist = math.hypot(dn, de)
        step = min(dist, speed * dt)
        if dist > 0:
            self.n += dn / dist * step
            self.e += de / dist * step
        self.d += max(-self.climb * dt, min(self.climb * dt, target[2] - self.d))
        self.h += max(-self.turn * dt, min(self.turn * dt, wrap_angle(heading - self.h)))


def line_course(ref) -> float:
    start, end = ref.line_start_ned_m, ref.line_end_ned_m
    return math.atan2(end[1] - start[1], end[0] - start[0])


def run(planner, vehicle, limit_s=20000.0, on_output=None):
    outputs, t, worst = [], 0.0, 0.0
    while t < limit_s:
        # The step's CPU time, not its wall time: on a loaded machine the wall time also counts
        # the time this thread waited for a CPU, which says nothing about the planner's work.
        t0 = time.thread_time()
        out = planner.step(t, vehicle.nav(), vehicle.energy_j)
        worst = max(worst, time.thread_time() - t0)
        outputs.append(out)
        if out.done:
            break
        if on_output:
            on_output(out, vehicle)
        vehicle.move(out.reference)
        t = round(t + DT_S, 9)
    return outputs, worst


def phases_in_order(outputs):
    seq = []
    for out in outputs:
        if not seq or seq[-1] != out.phase:
            seq.append(out.phase)
    return seq


CAMERA = Camera(fov_along_deg=60.0, fov_across_deg=50.0)
TOLERANCES = Tolerances(position_m=0.3, depth_m=0.2, heading_rad=math.radians(3.0),
                        settle_time_s=1.0)


def mapping(policy=LanePolicy.TURN_ON_SPOT):
    return MappingConfig(camera=CAMERA, seabed_depth_m=SEABED_M, altitude_m=4.0,
                         rectangle_length_m=12.0, rectangle_width_m=8.0,
                         rectangle_heading_rad=math.radians(30.0), overlap=0.2, speed_m_s=0.3,
                         lane_policy=policy)


TARGETS = (Target(0, (20.0, -5.0, SEABED_M)), Target(1, (35.0, 8.0, SEABED_M)),
           Target(2, (45.0, -10.0, SEABED_M)), Target(3, (100.0, 100.0, SEABED_M)))  # 3: outside


def survey_config(policy):
    return MissionConfig(
        mapping=mapping(policy), origin_ned_m=(0.0, 0.0, 0.0), transit_depth_m=5.0,
        transit_speed_m_s=1.0,
        survey=SurveyConfig(Rectangle((30.0, 0.0, SEABED_M), 40.0, 30.0, 0.0), swath_width_m=8.0,
                            overlap=0.1),
        hidden_targets=TARGETS,
        detection=DetectionModel(8.0, probability=1.0, position_noise_std_m=0.3, seed=3),
        tolerances=TOLERANCES, leg_timeout_s=60.0, leg_timeout_scale=2.0,
        end_action=EndAction.RETURN)


@pytest.mark.parametrize("policy", list(LanePolicy))
def test_full_mission_every_phase_in_order(policy):
    planner = MissionPlanner(survey_config(policy))
    assert planner.phase == Phase.IDLE
    vehicle = FakeVehicle(heading=0.7)
    outputs, worst_step_s = run(planner, vehicle)
    last = outputs[-1]
    assert last.done and not last.failed and last.phase == Phase.DONE
    assert phases_in_order(outputs) == ([Phase.DIVE, Phase.SURVEY]
                                        + [Phase.TRANSIT, Phase.MAPPING] * 3
                                        + [Phase.END_ACTION, Phase.DONE])
    # detections during the survey, one per target in the area, with their poi ids
    detections = [d for out in outputs for d in out.new_detections]
    assert sorted(d.target_id for d in detections) == [0, 1, 2]
    assert sorted(d.poi_id for d in detections) == [0, 1, 2]
    assert all(out.phase == Phase.SURVEY for out in outputs if out.new_detections)
    for d in detections:
        truth = TARGETS[d.target_id].position_ned_m
        assert math.dist(d.position_ned_m[:2], truth[:2]) < 1.5  # 0.3 m noise
    # every rectangle mapped, coverage >= 95 %, energy per rectangle = power * mapping time
    assert len(last.pois) == 3
    for poi in last.pois:
        assert poi.state == PoiState.DONE and not poi.failed
        assert poi.coverage >= 0.95
        assert poi.mapping_time_s > 0
        assert poi.energy_j == pytest.approx(POWER_W * poi.mapping_time_s, abs=POWER_W * 2 * DT_S)
    # the plan: published at the start, on detections and once the visit order is planned
    plan = last.plan
    assert len(plan.visit_order) == 3 and sorted(plan.visit_order) == [0, 1, 2]
    assert len(plan.waypoints_ned_m) == len(plan.leg_poi) == len(planner.legs) + 1
    assert set(plan.leg_poi) == {-1, 0, 1, 2}
    assert outputs[0].plan_changed and sum(out.plan_changed for out in outputs) >= 5
    # the current leg indexes the plan; mapping legs carry their POI id
    for out in outputs:
        if out.phase == Phase.MAPPING:
            assert plan.leg_poi[out.current_leg] == out.current_poi >= 0
            assert plan.leg_kinds[out.current_leg] == out.leg_kind
        if out.phase in (Phase.DIVE, Phase.SURVEY):
            assert out.current_poi == -1
    # the lane policy reaches the autopilot: sway lanes hold a heading across the line
    lanes = [out.reference for out in outputs
             if out.phase == Phase.MAPPING and out.leg_kind == LegKind.LANE]
    assert lanes and all(ref.mode == Mode.TRACK_LINE and ref.speed_m_s == 0.3 for ref in lanes)
    for ref in lanes:
        course = line_course(ref)
        if policy == LanePolicy.SWAY_BETWEEN_LANES:
            assert ref.heading_policy == HeadingPolicy.HOLD
            assert abs(math.cos(course - ref.heading_rad)) < 1e-9
        else:
            assert ref.heading_policy == HeadingPolicy.ALONG_LINE
            assert abs(wrap_angle(course - ref.heading_rad)) < 1e-9
    # mapping at the mapping depth, transit at the transit depth; back home on the surface
    mapping_depths = {round(out.reference.pose_ned_m[2], 9) for out in outputs
                      if out.phase == Phase.MAPPING}
    assert mapping_depths == {16.0}
    assert math.hypot(vehicle.n, vehicle.e) <= TOLERANCES.position_m
    assert abs(vehicle.d) <= TOLERANCES.depth_m
    assert last.reference.mode == Mode.IDLE
    assert "3 of 3 POIs mapped" in last.reason
    assert worst_step_s < 0.25  # planning included


def test_unreachable_poi_times_out_and_the_mission_goes_on():
    pois = tuple(Poi(i, (20.0 * (i + 1), 0.0, SEABED_M)) for i in range(3))
    config = MissionConfig(mapping=mapping(), transit_depth_m=5.0, transit_speed_m_s=1.0,
                           known_pois=pois,
                           tolerances=TOLERANCES, leg_timeout_s=20.0, leg_timeout_scale=1.5)

    def stop_for_poi_1(out, vehicle):  # the vehicle stops whenever it is sent to POI 1
        vehicle.frozen = out.current_poi == 1

    planner = MissionPlanner(config)
    outputs, _ = run(planner, FakeVehicle(), on_output=stop_for_poi_1)
    last = outputs[-1]
    assert last.done and not last.failed and last.phase == Phase.DONE
    assert last.plan.visit_order == (0, 1, 2)
    status = {p.poi_id: p for p in last.pois}
    assert status[1].failed and status[1].state == PoiState.FAILED
    assert "POI 1: transit leg" in status[1].reason and "timed out" in status[1].reason
    for i in (0, 2):
        assert not status[i].failed and status[i].state == PoiState.DONE
        assert status[i].coverage >= 0.95
        assert status[i].reason == ""
    # seen only at its edge, while mapping the neighbouring rectangle 0 (footprint turning)
    assert status[1].coverage < 0.1
    assert status[1].energy_j == 0.0 and status[1].mapping_time_s == 0.0
    # after the timeout the planner goes straight on to POI 2
    k = next(i for i, out in enumerate(outputs)
             if any(p.poi_id == 1 and p.failed for p in out.pois))
    assert outputs[k].phase == Phase.TRANSIT and outputs[k].current_poi == 2
    assert outputs[k - 1].current_poi == 1
    steps = []
    for out in outputs:
        if not steps or steps[-1] != (out.phase, out.current_poi):
            steps.append((out.phase, out.current_poi))
    assert steps == [(Phase.DIVE, -1), (Phase.TRANSIT, 0), (Phase.MAPPING, 0),
                     (Phase.TRANSIT, 1), (Phase.TRANSIT, 2), (Phase.MAPPING, 2),
                     (Phase.END_ACTION, -1), (Phase.DONE, -1)]
    assert "failed POIs [1]" in last.reason


def test_timeout_during_mapping_fails_only_that_poi():
    pois = (Poi(0, (20.0, 0.0, SEABED_M)), Poi(1, (40.0, 0.0, SEABED_M)))
    config = MissionConfig(mapping=mapping(), transit_depth_m=5.0, transit_speed_m_s=1.0,
                           known_pois=pois, tolerances=TOLERANCES, leg_timeout_s=10.0,
                           leg_timeout_scale=1.5)

    def stuck_on_first_transfer(out, vehicle):
        vehicle.frozen = (out.current_poi == 0 and out.phase == Phase.MAPPING
                          and out.leg_kind == LegKind.TRANSFER)

    outputs, _ = run(MissionPlanner(config), FakeVehicle(), on_output=stuck_on_first_transfer)
    status = {p.poi_id: p for p in outputs[-1].pois}
    assert status[0].failed and "transfer" in status[0].reason
    assert 0.0 < status[0].coverage < 0.95 and status[0].energy_j > 0.0  # partly mapped
    assert status[1].state == PoiState.DONE and status[1].coverage >= 0.95
    assert outputs[-1].done and not outputs[-1].failed


def test_dive_timeout_fails_the_mission():
    config = MissionConfig(mapping=mapping(), known_pois=(Poi(0, (20.0, 0.0, SEABED_M)),),
                           tolerances=TOLERANCES, leg_timeout_s=5.0, leg_timeout_scale=0.0)
    vehicle = FakeVehicle()
    vehicle.frozen = True
    outputs, _ = run(MissionPlanner(config), vehicle)
    last = outputs[-1]
    assert last.done and last.failed and last.phase == Phase.FAILED
    assert last.reason.startswith("dive:") and "timed out" in last.reason
    assert last.reference.mode == Mode.IDLE
    assert outputs[-1].time_s == pytest.approx(5.1, abs=DT_S)


def test_idle_until_navigation_is_usable_and_no_pois_surfaces():
    config = MissionConfig(mapping=mapping(), tolerances=TOLERANCES, transit_depth_m=3.0)
    planner = MissionPlanner(config)
    bad = Nav(0.0, (math.nan, 0.0, 0.0), 0.0)
    out = planner.step(0.0, bad)
    assert out.phase == Phase.IDLE and out.reference.mode == Mode.IDLE and not out.done
    assert all(math.isfinite(v) for v in out.reference.pose_ned_m)
    out = planner.step(0.1, Nav(0.1, (1.0, 2.0, 0.0), 0.0, (0.0, 0.0, 0.5), valid=VALID_POSITION | VALID_ATTITUDE))  # no depth
    assert out.phase == Phase.IDLE
    vehicle = FakeVehicle(north=1.0, east=2.0)
    outputs, _ = run(planner, vehicle)
    assert phases_in_order(outputs) == [Phase.DIVE, Phase.END_ACTION, Phase.DONE]
    dive = outputs[0].reference
    assert dive.mode == Mode.HOLD_POSE and dive.pose_ned_m == (1.0, 2.0, 3.0)
    assert outputs[-1].reason == "0 of 0 POIs mapped"


def test_planning_is_fast_with_many_pois():
    """Planning a whole mission (visit order and every leg) takes well under a second: 8 POIs
    by the exact tour, 25 by 2-opt."""
    for n in (8, 25):
        pois = tuple(Poi(i, (10.0 * (i % 5), 12.0 * (i // 5), SEABED_M)) for i in range(n))
        config = MissionConfig(mapping=mapping(LanePolicy.SWAY_BETWEEN_LANES), known_pois=pois)
        t0 = time.thread_time()  # CPU time: see run()
        out = MissionPlanner(config).step(0.0, Nav(0.0))
        assert time.thread_time() - t0 < 0.5
        assert len(out.plan.visit_order) == n and out.plan_changed


def test_config_validation():
    with pytest.raises(ValueError):
        MappingConfig(camera=CAMERA, seabed_depth_m=SEABED_M)  # neither altitude nor depth
    with pytest.raises(ValueError):
        MappingConfig(camera=CAMERA, seabed_depth_m=SEABED_M, depth_m=25.0)  # below the seabed
    with pytest.raises(ValueError):
        MissionConfig(mapping=mapping(), hidden_targets=TARGETS)  # nothing would find them
    with pytest.raises(ValueError):
        MissionConfig(mapping=mapping(), known_pois=(Poi(1, (0, 0, 0)), Poi(1, (1, 1, 0))))
    by_depth = MappingConfig(camera=CAMERA, seabed_depth_m=SEABED_M, depth_m=17.0)
    assert by_depth.mapping_altitude_m == 3.0 and by_depth.mapping_depth_m == 17.0
    assert MissionConfig(mapping=mapping(), end_action="return").end_action == EndAction.RETURN
