"""metrics.json from hand-made bus messages, no simulation: the per-POI state and the link of
detected POIs to the hidden targets (auvsim.mission_metrics), and the average power.

The states follow from the planner's status stream alone (a POI is left only mapped or failed);
the target each detected POI came from only from the planner's mission_done.json, so without it
target_id and undetected_targets are unknown (None), never guessed."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from auv import mission_plan_t, mission_status_t, poi_detection_t
from auvsim.mission_metrics import mission_metrics

TRANSIT, MAPPING, DONE, FAILED = (mission_status_t.PHASE_TRANSIT, mission_status_t.PHASE_MAPPING,
                                  mission_status_t.PHASE_DONE, mission_status_t.PHASE_FAILED)
POIS = (0, 1, 2)
REPO = Path(__file__).resolve().parents[2]


def plan() -> mission_plan_t:
    m = mission_plan_t()
    m.num_waypoints, m.waypoints_ned, m.leg_poi = 1, [[0.0, 0.0, 2.0]], [-1]
    m.num_pois, m.poi_id = len(POIS), list(POIS)
    m.poi_center_ned = [[10.0 * i, 0.0, 20.0] for i in POIS]
    m.poi_length, m.poi_width, m.poi_heading = [4.0] * 3, [2.0] * 3, [0.0] * 3
    return m


def status(utime: int, phase: int, poi: int, failed=(False, False, False), done=False, mission_failed=False,
           reason="") -> mission_status_t:
    m = mission_status_t()
    m.utime, m.phase, m.current_poi, m.current_leg = utime, phase, poi, -1
    m.num_pois, m.poi_id = len(POIS), list(POIS)
    m.poi_coverage, m.poi_energy, m.poi_failed = [0.0] * 3, [0.0] * 3, list(failed)
    m.done, m.failed, m.reason = done, mission_failed, reason
    return m


def by_id(metrics: dict) -> dict[int, dict]:
    return {p["id"]: p for p in metrics["pois"]}


def test_a_run_that_ends_while_mapping_says_which_poi_was_interrupted_and_which_were_not_visited():
    statuses = [status(100_000, TRANSIT, 0), status(200_000, MAPPING, 0), status(300_000, TRANSIT, 1),
                status(400_000, MAPPING, 1)]
    pois = by_id(mission_metrics({"AUV_MISSION_STATUS": statuses, "AUV_MISSION_PLAN": [plan()]}))
    assert (pois[0]["state"], pois[0]["reason"]) == ("done", "")  # mapped, then left for POI 1
    assert pois[1]["state"] == "mapping" and pois[1]["reason"] == "mapping interrupted: the run ended at 0.40 s"
    assert pois[2]["state"] == "pending" and pois[2]["reason"] == "not visited: the run ended at 0.40 s"
    assert not any(p["failed"] for p in pois.values())


def test_states_of_a_failed_mission_and_of_a_failed_poi():
    reason = "dive: leg 0 timed out after 2.0 s"
    statuses = [status(100_000, TRANSIT, 0), status(200_000, FAILED, -1, mission_failed=True, done=True,
                                                      reason=reason)]
    pois = by_id(mission_metrics({"AUV_MISSION_STATUS": statuses, "AUV_MISSION_PLAN": [plan()]}))
    assert {p["state"] for p in pois.values()} == {"pending"}
    assert pois[0]["reason"] == f"not visited: the mission failed ({reason})"

    poi_reason = "POI 1: transit leg 3 timed out after 97.6 s"
    statuses = [status(100_000, MAPPING, 0), status(200_000, TRANSIT, 1), status(300_000, TRANSIT, 2),
                status(400_000, MAPPING, 2), status(500_000, DONE, -1, failed=(False, True, False), done=True,
                                                   reason=f"2 of 3 POIs mapped; failed POIs [1]; {poi_reason}")]
    pois = by_id(mission_metrics({"AUV_MISSION_STATUS": statuses, "AUV_MISSION_PLAN": [plan()]}))
    assert [pois[i]["state"] for i in POIS] == ["done", "failed", "done"]
    assert pois[1]["reason"] == poi_reason and pois[1]["failed"]


def detection(poi_id: int, north: float, east: float) -> poi_detection_t:
    m = poi_detection_t()
    m.utime, m.poi_id, m.position_ned = 50_000, poi_id, [north, east, 20.0]
    return m


def mission_json(hidden_targets: list[dict]) -> dict:
    """mission.json of the shipped demo with these hidden targets (as the launcher translates it)."""
    from auvsim.launcher.configs import mission_section_json
    from auvsim.schema import Mission
    spec = yaml.safe_load((REPO / "scenarios" / "poi_survey.yaml").read_text())
    return mission_section_json(Mission.model_validate(spec["mission"] | {"hidden_targets": hidden_targets}),
                                spec["environment"]["seabed_depth_m"])


def test_detected_pois_are_linked_to_their_hidden_targets_only_through_the_planners_outcome():
    # POI 0 is known; POIs 1 and 2 were detected: from targets 5 and 0 (ids are the planner's own)
    mission = mission_json([{"id": 0, "position_ne_m": [20.0, 0.0]}, {"id": 5, "position_ne_m": [10.0, 0.0]},
                            {"id": 9, "position_ne_m": [60.0, 60.0]}])
    outcome = {"pois": [{"id": 0, "target_id": -1}, {"id": 1, "target_id": 5}, {"id": 2, "target_id": 0}]}
    msgs = {"AUV_MISSION_STATUS": [status(100_000, DONE, -1, done=True)], "AUV_MISSION_PLAN": [plan()],
            "AUV_POI_DETECTION": [detection(1, 10.3, 0.4), detection(2, 20.0, -0.1)]}
    m = mission_metrics(msgs, mission, outcome)
    pois = by_id(m)
    assert [pois[i]["target_id"] for i in POIS] == [None, 5, 0]
    assert [pois[i]["detected"] for i in POIS] == [False, True, True]
    assert pois[0]["position_error_m"] is None
    assert pois[1]["position_error_m"] == pytest.approx(0.5, abs=1e-12)  # (0.3, 0.4) m off
    assert pois[2]["position_error_m"] == pytest.approx(0.1, abs=1e-12)
    detections = {d["id"]: d for d in m["mission"]["detections"]}
    assert detections[1]["target_id"] == 5 and detections[1]["position_error_m"] == pytest.approx(0.5, abs=1e-12)
    assert m["mission"]["undetected_targets"] == [9]

    unknown = mission_metrics(msgs, mission, None)  # the mission did not end: no outcome file
    assert all(p["target_id"] is None and p["position_error_m"] is None for p in unknown["pois"])
    assert unknown["mission"]["undetected_targets"] is None


def test_average_power_is_the_energy_over_the_time_it_took(tmp_path):
    """A thruster at 30 W from t = 0: the plant's samples read 0 W at t = 0 (nothing ran yet) and
    30 W after, its energy 30 W x t. Over 10 ticks of 0.1 s the average is 30 W, where the mean of
    the 11 samples would be 30 x 10 / 11 W."""
    import lcm

    from auv import thruster_state_t
    from auvsim.metrics import compute_metrics

    path = tmp_path / "bus.lcmlog"
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for k in range(11):
        m = thruster_state_t()
        m.utime, m.num_thrusters, m.names = k * 100_000, 1, ["sway"]
        m.command_applied, m.thrust, m.shaft_speed = [0.5], [10.0], [500.0]
        m.power, m.energy = [30.0 if k else 0.0], [30.0 * 0.1 * k]
        m.energy_total, m.last_command_utime = m.energy[0], 0
        log.write_event(k * 100_000, "AUV_THRUSTER_STATE", m.encode())
    log.close()
    power = compute_metrics(path)["average_power_W"]
    assert power["total"] == pytest.approx(30.0, rel=1e-12)
    assert power["per_thruster"] == {"sway": pytest.approx(30.0, rel=1e-12)}


def test_unmet_criteria_say_what_was_missing_when_there_is_no_figure():
    from auvsim.mission_metrics import unmet_criteria
    from auvsim.schema import Success

    success = Success.model_validate({"mapping_cross_track_rms_max_m": 0.15, "tracking_rms_max": {"sway_m": 0.2}})
    unmet = unmet_criteria({"mapping_cross_track": {"rms_m": None}, "tracking": {}}, success)
    assert unmet == ["mapping cross-track RMS <= 0.15 m: no mapping lane was flown",
                     "sway tracking RMS <= 0.2 m: the sway DOF was never controlled"]
    unmet = unmet_criteria({"mapping_cross_track": {"rms_m": 0.5}, "tracking": {"sway": {"rms": 0.25}}}, success)
    assert unmet == ["mapping cross-track RMS 0.500 m > 0.15 m", "sway tracking RMS 0.250 m > 0.2 m"]


def test_surge_tracking_under_a_speed_reference_counts_apart_in_m_per_s(tmp_path):
    """A hold-pose reference at t = 0 and a surge-speed one at t = 0.5 s: the surge errors of the
    ticks before 0.6 s (the first tick after the speed reference answers it) are distances, 0.2 m;
    those after are speeds, 0.05 m/s; sway is a distance throughout."""
    import lcm

    from auv import autopilot_reference_t, autopilot_status_t
    from auvsim.metrics import compute_metrics

    path = tmp_path / "bus.lcmlog"
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for utime, mode in ((0, autopilot_reference_t.MODE_HOLD_POSE), (500_000, autopilot_reference_t.MODE_SURGE_SPEED)):
        r = autopilot_reference_t()
        r.utime, r.mode = utime, mode
        log.write_event(utime, "AUV_REFERENCE", r.encode())
    for k in range(1, 11):
        s = autopilot_status_t()
        s.utime, s.num_dofs, s.dof_names = k * 100_000, 2, ["surge", "sway"]
        s.enabled, s.saturated = [True, True], [False, False]
        s.reference = s.reference_rate = s.measured = s.demand = [0.0, 0.0]
        s.error = [0.2 if k <= 5 else 0.05, 0.1]
        s.fault, s.fault_text = 0, ""
        log.write_event(k * 100_000, "AUV_AUTOPILOT_STATUS", s.encode())
    log.close()
    tracking = compute_metrics(path)["tracking"]
    assert tracking["surge"] == {"rms": pytest.approx(0.2), "max": pytest.approx(0.2), "unit": "m"}
    assert tracking["surge_speed"] == {"rms": pytest.approx(0.05), "max": pytest.approx(0.05), "unit": "m/s"}
    assert tracking["sway"]["unit"] == "m" and tracking["sway"]["rms"] == pytest.approx(0.1)
