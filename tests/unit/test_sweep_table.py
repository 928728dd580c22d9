"""auvsim sweep's table and sweep.csv from metrics.json dicts (no simulation): units in every
numeric header (yaw in deg), the mission columns only for a mission, the reason of a failed run
(cut in the printed table, whole in the CSV)."""
import csv
import json
import math

from auvsim.batch.results import write_rows
from auvsim.sweep import REASON_WIDTH, row, short_reason, table, write_csv

# shaped like a real poi_survey_known metrics.json: POI 2 failed, so the run failed
FAILED_REASON = ("mission done, but 1 of 3 POIs failed (2): 2 of 3 POIs mapped; failed POIs [2]; POI 2: lane leg 4 "
                 "to (38.8, -4.4, 5.5) m timed out after 35.0 s (limit 35.0 s), 4.23 m from its end")


def _poi(i: int, coverage: float, failed: bool) -> dict:
    return {"id": i, "rectangle": {"center_ned_m": [15.0, -4.0, 8.0], "length_m": 20.0, "width_m": 4.0,
                                   "heading_deg": 0.0},
            "coverage": coverage, "coverage_source": "truth", "coverage_planner": coverage, "mapping_time_s": 192.1,
            "time_spent_s": 235.65, "energy_J": 2763.4, "energy_J_planner": 2763.4, "cross_track_rms_m": 0.043,
            "cross_track_max_m": 0.127, "failed": failed, "reason": "POI 2: lane leg 4 ..." if failed else ""}


MISSION = {
    "status": "failed", "reason": FAILED_REASON, "realtime_factor": 41.27, "sim_time_s": 1089.6,
    "energy_J": {"total": 23104.567, "per_thruster": {}}, "average_power_W": {"total": 21.2049, "per_thruster": {}},
    "tracking": {"surge": {"rms": 1.94097, "max": 4.6, "unit": "m"}, "sway": {"rms": 0.18557, "max": 1.1, "unit": "m"},
                 "heave": {"rms": 0.0588, "max": 0.37, "unit": "m"},
                 "yaw": {"rms": 0.0676808, "max": 0.22, "unit": "rad"}},
    "step_response": {}, "step_response_measured": {},
    "pois": [_poi(0, 0.998, False), _poi(1, 0.9964, False), _poi(2, 0.5691, True)],
    "coverage_min": 0.5691, "coverage_min_mapped": 0.9964,
    "mapping_cross_track": {"rms_m": 0.052757, "max_m": 0.27, "samples": 8419, "source": "truth"},
    "mission": {"phase": "DONE", "done": True, "failed": False, "reason": "2 of 3 POIs mapped", "end_time_s": 1089.6,
                "visit_order_poi_ids": [1, 2, 0], "detections": []},
}
MISSION_OK = {**MISSION, "status": "ok", "reason": "mission done: 3 of 3 POIs mapped, min coverage 0.996",
              "pois": [_poi(0, 0.998, False), _poi(1, 0.9964, False), _poi(2, 0.9991, False)],
              "coverage_min": 0.9964, "mission": {**MISSION["mission"], "end_time_s": 1036.05}}

# shaped like a real cs3 step-response metrics.json (heave step, yaw held)
STEP = {
    "status": "ok", "reason": "completed", "realtime_factor": 212.04, "sim_time_s": 60.0,
    "energy_J": {"total": 512.3456, "per_thruster": {}}, "average_power_W": {"total": 8.53912, "per_thruster": {}},
    "tracking": {"heave": {"rms": 0.555428, "max": 0.9, "unit": "m"}, "yaw": {"rms": 0.01, "max": 0.02, "unit": "rad"}},
    "step_response": {"heave": {"start": 0.1, "target": 1.0, "overshoot": 0.0312, "rise_time_s": 8.1,
                                "settling_time_s": 14.257, "settling_band": 0.045, "steady_state_error": 0.00421,
                                "steady_state_window_s": 5.0, "unit": "m"},
                      "yaw": {"start": 0.0, "target": 0.5, "overshoot": 0.0, "rise_time_s": None,
                              "settling_time_s": None, "settling_band": 0.025, "steady_state_error": 0.0174533,
                              "steady_state_window_s": 5.0, "unit": "rad"}},
}


def test_a_mission_row_has_coverage_cross_track_end_time_and_failed_pois_with_units():
    r = row({"mission.lanes.policy": "turn_on_spot"}, MISSION, mission=True)
    assert r == {"mission.lanes.policy": "turn_on_spot", "status": "failed", "realtime_x": 41.3, "energy_J": 23104.57,
                 "average_power_W": 21.205, "surge_rms_m": 1.941, "sway_rms_m": 0.1856, "heave_rms_m": 0.0588,
                 "yaw_rms_deg": round(math.degrees(0.0676808), 4), "coverage_min_frac": 0.569,
                 "cross_track_rms_m": 0.053, "mission_end_s": 1089.6, "failed_pois": "2", "reason": FAILED_REASON}
    assert r["yaw_rms_deg"] == 3.8778  # rad converted to deg
    assert row({}, MISSION_OK, mission=True)["failed_pois"] == "-"


def test_a_mission_that_did_not_get_far_has_empty_mission_values():
    r = row({}, {"status": "failed", "reason": "the planner exited with status 1", "realtime_factor": 0.0},
            mission=True)
    assert (r["coverage_min_frac"], r["cross_track_rms_m"], r["mission_end_s"], r["failed_pois"]) == \
        (None, None, None, "-")


def test_a_step_response_row_has_no_mission_columns_and_units_on_every_number():
    r = row({"vehicle.overrides.net_buoyancy_n": 20}, STEP)
    assert r == {"vehicle.overrides.net_buoyancy_n": 20, "status": "ok", "realtime_x": 212.0, "energy_J": 512.35,
                 "average_power_W": 8.539, "heave_rms_m": 0.5554, "yaw_rms_deg": 0.573,
                 "heave_overshoot_frac": 0.0312, "heave_settling_time_s": 14.26,
                 "heave_steady_state_error_m": 0.0042, "yaw_overshoot_frac": 0.0,
                 "yaw_steady_state_error_deg": 1.0, "reason": "completed"}


def _cells(line: str) -> list[str]:
    return line.split()


def test_the_printed_mission_table_and_sweep_csv_share_headers_and_show_a_failed_runs_reason(tmp_path):
    rows = [row({"mission.lanes.policy": "turn_on_spot"}, MISSION_OK, mission=True) | {"run_dir": "runs/a-00"},
            row({"mission.lanes.policy": "sway_between_lanes"}, MISSION, mission=True) | {"run_dir": "runs/a-01"}]
    lines = table(rows).splitlines()
    header = ["mission.lanes.policy", "status", "realtime_x", "energy_J", "average_power_W", "surge_rms_m",
              "sway_rms_m", "heave_rms_m", "yaw_rms_deg", "coverage_min_frac", "cross_track_rms_m", "mission_end_s",
              "failed_pois", "reason"]
    assert _cells(lines[0]) == header and len(lines) == 3
    assert _cells(lines[1]) == ["turn_on_spot", "ok", "41.3", "23104.57", "21.205", "1.941", "0.1856", "0.0588",
                                "3.8778", "0.996", "0.053", "1036.0", "-", "-"]  # an ok run: no reason
    failed = lines[2]
    assert _cells(failed)[:13] == ["sway_between_lanes", "failed", "41.3", "23104.57", "21.205", "1.941", "0.1856",
                                   "0.0588", "3.8778", "0.569", "0.053", "1089.6", "2"]
    shown_reason = failed[lines[0].index("reason"):]
    assert shown_reason == short_reason(FAILED_REASON) and len(shown_reason) <= REASON_WIDTH  # cut in the table
    # aligned: every column starts where its header does
    for name in ("coverage_min_frac", "failed_pois", "reason"):
        assert failed[lines[0].index(name) - 2:lines[0].index(name)] == "  "

    write_csv(rows, tmp_path / "sweep.csv")
    with open(tmp_path / "sweep.csv", newline="") as f:
        read = list(csv.DictReader(f))
    assert list(read[0]) == header + ["run_dir"]  # the printed headers, then the run folder
    assert read[1]["reason"] == FAILED_REASON  # whole in the CSV
    assert (read[1]["coverage_min_frac"], read[1]["cross_track_rms_m"], read[1]["mission_end_s"],
            read[1]["failed_pois"], read[1]["yaw_rms_deg"]) == ("0.569", "0.053", "1089.6", "2", "3.8778")
    assert read[0]["failed_pois"] == "-" and read[0]["reason"] == MISSION_OK["reason"]


def test_the_printed_step_table_has_no_mission_columns_and_no_reason_when_every_run_is_ok(tmp_path):
    rows = [row({"vehicle.overrides.net_buoyancy_n": b}, STEP) | {"run_dir": f"runs/s-0{b}"} for b in (0, 20)]
    lines = table(rows).splitlines()
    assert _cells(lines[0]) == ["vehicle.overrides.net_buoyancy_n", "status", "realtime_x", "energy_J",
                                "average_power_W", "heave_rms_m", "yaw_rms_deg", "heave_overshoot_frac",
                                "heave_settling_time_s", "heave_steady_state_error_m", "yaw_overshoot_frac",
                                "yaw_steady_state_error_deg"]
    assert _cells(lines[2]) == ["20", "ok", "212.0", "512.35", "8.539", "0.5554", "0.573", "0.0312", "14.26",
                                "0.0042", "0.0", "1.0"]
    write_csv(rows, tmp_path / "sweep.csv")
    header = (tmp_path / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header == _cells(lines[0]) + ["reason", "run_dir"]
    assert not any(h in header for h in ("coverage_min_frac", "cross_track_rms_m", "mission_end_s", "failed_pois"))


# A plant that became unstable (auvsim.launcher.supervision.plant_exit_reason) and one that ended early
# (the wrap-up's judge): the pointer to the log is at the end.
UNSTABLE = ("the plant's simulation became unstable at t = 0.005 s (MuJoCo: Nan, Inf or huge value in QVEL at DOF "
            "2, the hull's down velocity): the plant stopped (exit 5; see logs/plant.log)")
ENDED = "the plant ended at t = 0 s, before duration_s = 60 s (see logs/plant.log)"


def test_a_cut_reason_keeps_its_pointer_to_the_log():
    """The table once showed `... before duration_s = 60 s (see logs/plan...`: the log's name lost."""
    for reason, width in ((UNSTABLE, REASON_WIDTH), (ENDED, 70)):
        shown = short_reason(reason, width)
        assert len(shown) <= width, shown
        assert shown.endswith("(see logs/plant.log)") and "..." in shown, shown
        assert shown.startswith(reason[:20]), shown
    assert short_reason(UNSTABLE).startswith("the plant's simulation became unstable at t = 0.005 s (MuJoCo: "), \
        short_reason(UNSTABLE)  # the time, and MuJoCo's words begin


def test_a_cut_reason_without_a_log_keeps_its_start_and_its_end():
    shown = short_reason(FAILED_REASON)
    assert len(shown) <= REASON_WIDTH and "..." in shown, shown
    head, tail = shown.split("...")
    assert FAILED_REASON.startswith(head.rstrip()) and FAILED_REASON.endswith(tail.lstrip()), shown
    assert len(head) >= 30 and len(tail) >= 15, shown  # both ends say something
    assert short_reason("short") == "short"
    assert short_reason("x" * REASON_WIDTH) == "x" * REASON_WIDTH


def test_the_whole_reason_is_in_sweep_csv_and_sweep_json(tmp_path):
    metrics = {**STEP, "status": "failed", "reason": UNSTABLE}
    rows = [row({"seed": 1}, metrics) | {"run_dir": "runs/a-00"}]
    assert table(rows).splitlines()[1].endswith("(see logs/plant.log)")
    write_rows(rows, tmp_path / "sweep.csv", tmp_path / "sweep.json")
    assert json.loads((tmp_path / "sweep.json").read_text())[0]["reason"] == UNSTABLE
    with open(tmp_path / "sweep.csv", newline="") as f:
        assert next(csv.DictReader(f))["reason"] == UNSTABLE
