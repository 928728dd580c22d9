"""Headless mission runs through the real `auvsim run` CLI (planner + autopilot + plant + logger,
isolated bus, lockstep): the shipped demo poi_survey.yaml, its 0.1 m/s cross-current variant, a
variant of poi_survey_known.yaml with an unreachable point and one whose dive cannot finish.
The four runs go in parallel (ThreadPoolExecutor, one bus each), once per module.

Coverage is recomputed here from the TRUE trajectory, independently of auvsim/metrics.py: the
AUV_STATE poses of the ticks whose AUV_MISSION_STATUS phase is MAPPING mark a core CoverageGrid
of each rectangle of the final AUV_MISSION_PLAN, the camera footprint sized at the true altitude
(seabed depth - true depth) with the scenario's fields of view, oriented by the true heading.

Tolerances (stated):
- demo: the mission ends DONE, every rectangle's true coverage >= 0.95 (issue), and metrics.json's
  coverage agrees with the recomputation within 0.01 (same algorithm, separate code);
- demo: cross-track RMS of the true position on the mapping lanes <= 0.15 m (measured ~0.05 m;
  the lanes' footprints overlap by 2.4 m, the outer edges have no margin, 0.15 m RMS keeps the
  edge loss under 2 x 0.15 / 4 m = 7.5 % even if it were all inward); no sample beyond 0.6 m
  (a lane may start up to the 0.5 m arrival tolerance off);
- demo: per POI energy > 0 J and equal (1 J) to the rise of the plant's thruster energy over the
  mapping interval, mapping time 100 ... 600 s (nominal 2 x 59 s of lanes plus turns), time spent
  >= mapping time; the sum of the POI energies below the run's total;
- demo: three detections at the hidden targets (no position noise: within 0.01 m), planning in
  under a second (slowest planning step), the run ended by the planner within 30 s of simulated
  time after the mission's end;
- cross current 0.1 m/s: DONE, true coverage >= 0.90 per rectangle (issue);
- unreachable point: only that POI fails, with its reason (its transit leg timed out), the other
  is mapped (>= 0.95), the mission ends DONE, and the run fails (exit 1) with a reason naming the
  failed POI and why (a mission that left a point unmapped did not do its job);
- a mission that fails (the dive times out) fails the run with the planner's reason.
"""
from __future__ import annotations

import copy
import json
import math
import subprocess
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Optional

import numpy as np
import pytest
import yaml

from auvbus.eventlog import raw_channel, read_log
from conftest import auvsim_command, shipped
from auvsim.schema import ScenarioError, load_scenario
from mission_planner.core import CoverageGrid, Rectangle

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = REPO / "scenarios"
RUN_TIMEOUT_S = 300.0  # wall time of one `auvsim run` while four share two cores
PHASE_MAPPING, PHASE_DONE, PHASE_FAILED = 4, 6, 7
CHANNELS = ["AUV_STATE", "AUV_THRUSTER_STATE", "AUV_MISSION_PLAN", "AUV_MISSION_STATUS", "AUV_POI_DETECTION",
            "SIM_CLOCK", "SIM_ACK"]


@dataclass
class Run:
    name: str
    spec: dict
    returncode: int
    stderr: str
    run_dir: Optional[Path]

    @cached_property
    def metrics(self) -> dict:
        return json.loads((self.run_dir / "metrics.json").read_text())

    @cached_property
    def log(self) -> dict:
        return read_log(self.run_dir / "bus.lcmlog", CHANNELS)

    @property
    def final_status(self):
        return self.log["AUV_MISSION_STATUS"][-1]

    @property
    def poi_metrics(self) -> dict[int, dict]:
        return {p["id"]: p for p in self.metrics["pois"]}


def _run(tmp: Path, spec: dict) -> Run:
    path = tmp / f"{spec['name']}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    argv = [*auvsim_command(), "run", str(path), "--runs-dir", str(tmp / "runs"), "--quiet", "--print-run-dir",
            "--recorder", "none"]
    p = subprocess.run(argv, capture_output=True, text=True, timeout=RUN_TIMEOUT_S, stdin=subprocess.DEVNULL)
    lines = p.stdout.strip().splitlines()
    run_dir = Path(lines[-1]) if lines and Path(lines[-1]).is_dir() else None
    return Run(spec["name"], spec, p.returncode, p.stderr, run_dir)


def unreachable_spec() -> dict:
    """poi_survey_known with one point mapped and one 210 m away; every leg gets 100 s."""
    spec = copy.deepcopy(shipped("poi_survey_known"))
    spec["name"] = "mission_unreachable"
    spec["duration_s"] = 1200
    spec.pop("success")  # the failed point alone must fail the run
    m = spec["mission"]
    m["pois"] = [{"id": 0, "position_ne_m": [15.0, -4.0]}, {"id": 7, "position_ne_m": [150.0, 150.0]}]
    m["leg_timeout"] = {"fixed_s": 100.0, "scale": 0.0}  # lanes take ~70 s, the far transit ~420 s
    return spec


def dive_fails_spec() -> dict:
    spec = copy.deepcopy(shipped("poi_survey_known"))
    spec["name"] = "mission_dive_fails"
    spec["duration_s"] = 120
    spec["mission"]["leg_timeout"] = {"fixed_s": 2.0, "scale": 0.0}  # a 2 m dive cannot take 2 s
    return spec


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Run]:
    tmp = tmp_path_factory.mktemp("missions")
    demo, current = shipped("poi_survey"), shipped("poi_survey_current")
    again = dict(copy.deepcopy(demo), name="poi_survey_again")  # the same scenario and seed, side by side
    specs = [demo, again, current, unreachable_spec(), dive_fails_spec()]
    with ThreadPoolExecutor(max_workers=len(specs)) as pool:
        done = list(pool.map(lambda s: _run(tmp, s), specs))
    return {r.name: r for r in done}


# ------------------------------------------------------------------------- recomputation

def true_coverage(run: Run) -> dict[int, float]:
    """Coverage of each planned rectangle by the camera along the true trajectory, MAPPING ticks."""
    mission, seabed = run.spec["mission"], run.spec["environment"]["seabed_depth_m"]
    cam = mission["camera"]
    altitude = cam["altitude_m"] if cam.get("altitude_m") is not None else seabed - cam["depth_m"]
    max_altitude = cam.get("max_altitude_m") or 1.25 * altitude
    mapping = {s.utime for s in run.log["AUV_MISSION_STATUS"] if s.phase == PHASE_MAPPING}
    poses = [s for s in run.log["AUV_STATE"] if s.utime in mapping]
    pos = np.array([s.position_ned for s in poses]).reshape(-1, 3)
    heading = np.array([s.rpy[2] for s in poses])
    alt = seabed - pos[:, 2]
    seen = (alt > 0.0) & (alt <= max_altitude)
    along = 2.0 * alt[seen] * math.tan(math.radians(cam["fov_along_deg"]) / 2.0)
    across = 2.0 * alt[seen] * math.tan(math.radians(cam["fov_across_deg"]) / 2.0)
    plan = run.log["AUV_MISSION_PLAN"][-1]
    out = {}
    for i, c, length, width, h in zip(plan.poi_id, plan.poi_center_ned, plan.poi_length, plan.poi_width,
                                     plan.poi_heading):
        grid = CoverageGrid(Rectangle(tuple(c), length, width, h), cam.get("cell_size_m"))
        out[int(i)] = grid.add_poses(pos[seen], heading[seen], along, across)
    return out


def lane_cross_track(run: Run) -> np.ndarray:
    """Distance of the true position from the mapping lane being flown, every lane tick [m]."""
    states = {s.utime: s for s in run.log["AUV_STATE"]}
    plans = run.log["AUV_MISSION_PLAN"]
    errors = []
    for st in run.log["AUV_MISSION_STATUS"]:
        if st.phase != PHASE_MAPPING or st.current_leg < 1 or st.utime not in states:
            continue
        plan = [p for p in plans if p.utime <= st.utime][-1]
        k = st.current_leg
        a, b = np.array(plan.waypoints_ned[k - 1][:2]), np.array(plan.waypoints_ned[k][:2])
        length = float(np.linalg.norm(b - a))
        if plan.leg_poi[k] < 0 or length < 1.0:
            continue  # a turn on the spot
        j = list(plan.poi_id).index(plan.leg_poi[k])
        direction = math.atan2(b[1] - a[1], b[0] - a[0])
        if abs(math.sin(direction - plan.poi_heading[j])) > math.sin(math.radians(10.0)):
            continue  # a transfer between lanes (across the rectangle)
        u = (b - a) / length
        d = np.array(states[st.utime].position_ned[:2]) - a
        errors.append(u[0] * d[1] - u[1] * d[0])
    return np.array(errors)


def check_ok(run: Run) -> None:
    assert run.returncode == 0 and run.run_dir is not None, (
        f"{run.name}: exit {run.returncode}\n{run.stderr[-3000:]}")
    assert run.metrics["status"] == "ok", run.metrics["reason"]


# ------------------------------------------------------------------------- the demo

@pytest.mark.slow  # needs the five missions of `runs`
def test_demo_mission_completes_with_coverage(runs):
    run = runs["poi_survey"]
    check_ok(run)
    last = run.final_status
    assert last.done and not last.failed and last.phase == PHASE_DONE
    assert last.num_pois == 3 and not any(last.poi_failed)
    assert run.metrics["mission"]["phase"] == "DONE"
    assert run.metrics["reason"].startswith("mission done: 3 of 3 POIs mapped")
    coverage = true_coverage(run)
    assert sorted(coverage) == [0, 1, 2]
    for i, c in coverage.items():
        assert c >= 0.95, f"POI {i}: true coverage {c:.3f}"
        assert abs(run.poi_metrics[i]["coverage"] - c) <= 0.01
        assert run.poi_metrics[i]["coverage_source"] == "truth"
    assert run.metrics["coverage_min"] == pytest.approx(min(run.poi_metrics[i]["coverage"] for i in coverage))


@pytest.mark.slow  # needs the five missions of `runs`
def test_demo_cross_track_on_mapping_lanes(runs):
    run = runs["poi_survey"]
    check_ok(run)
    errors = lane_cross_track(run)
    assert errors.size > 1000  # 6 lanes of ~70 s at 20 Hz
    rms = float(np.sqrt(np.mean(errors ** 2)))
    assert rms <= 0.15, f"cross-track RMS {rms:.3f} m"
    assert float(np.max(np.abs(errors))) <= 0.6
    reported = run.metrics["mapping_cross_track"]
    assert reported["rms_m"] == pytest.approx(rms, abs=0.01)
    assert reported["rms_m"] <= 0.15


@pytest.mark.slow  # needs the five missions of `runs`
def test_demo_energy_and_time_per_poi(runs):
    run = runs["poi_survey"]
    check_ok(run)
    thr = run.log["AUV_THRUSTER_STATE"]
    energy = {m.utime: m.energy_total for m in thr}
    statuses = run.log["AUV_MISSION_STATUS"]
    for i, p in run.poi_metrics.items():
        assert p["energy_J"] > 0.0 and p["energy_J"] == pytest.approx(p["energy_J_planner"], abs=1.0)
        ticks = [k for k, s in enumerate(statuses) if s.phase == PHASE_MAPPING and s.current_poi == i]
        start, end = statuses[ticks[0]].utime, statuses[ticks[-1] + 1].utime
        assert p["energy_J"] == pytest.approx(energy[end] - energy[start], abs=1.0)
        assert p["mapping_time_s"] == pytest.approx((end - start) * 1e-6, abs=1e-6)
        assert 100.0 <= p["mapping_time_s"] <= 600.0
        assert p["time_spent_s"] >= p["mapping_time_s"]
        assert p["rectangle"]["length_m"] == 20.0 and p["rectangle"]["width_m"] == 4.0
    assert sum(p["energy_J"] for p in run.poi_metrics.values()) < run.metrics["energy_J"]["total"]
    # the planner's per-tick status carries the same energies
    assert list(run.final_status.poi_energy) == pytest.approx(
        [run.poi_metrics[i]["energy_J_planner"] for i in run.final_status.poi_id])


@pytest.mark.slow  # needs the five missions of `runs`
def test_demo_detections_planning_time_and_end_of_run(runs):
    run = runs["poi_survey"]
    check_ok(run)
    targets = [t["position_ne_m"] for t in run.spec["mission"]["hidden_targets"]]
    detections = run.log["AUV_POI_DETECTION"]
    assert sorted(d.poi_id for d in detections) == [0, 1, 2]
    for d in detections:
        assert min(math.dist(d.position_ned[:2], t) for t in targets) <= 0.01
    assert run.metrics["mission"]["planner_max_planning_step_ms"] < 1000.0
    # the planner ended the run in its ack of the done tick (sim_ack_t.end_run): the plant's
    # final tick is the next one, so the run ends at the same simulated time every time
    done = json.loads((run.run_dir / "mission_done.json").read_text())
    assert done["done"] and not done["failed"] and done["phase"] == "DONE"
    end_s = run.metrics["mission"]["end_time_s"]
    assert end_s == pytest.approx(done["time_s"])
    done_tick = next(s.utime for s in run.log["AUV_MISSION_STATUS"] if s.done)
    assert done_tick == done["utime"]
    assert [a.seq for a in run.log["SIM_ACK"] if a.participant == "mission_planner" and a.end_run] == \
        [done_tick // run.log["SIM_CLOCK"][0].control_period_us]
    final = run.log["SIM_CLOCK"][-1]
    assert final.final_tick and final.utime == done_tick + final.control_period_us
    assert run.metrics["sim_time_s"] == pytest.approx(final.utime * 1e-6) and end_s < run.spec["duration_s"]
    assert all(p["exit_status"] == 0 for p in run.metrics["processes"].values())


@pytest.mark.slow  # needs the five missions of `runs`
def test_the_demo_runs_the_same_twice(runs):
    """Determinism of a whole mission, run side by side: the same ground truth, navigation,
    commands, references and mission status byte for byte (but for the run id each run draws), to
    the same final tick (the planner ends the run in simulated time, sim_ack_t.end_run)."""
    a, b = runs["poi_survey"], runs["poi_survey_again"]
    check_ok(a)
    check_ok(b)
    for ch in ("AUV_STATE", "AUV_NAV", "AUV_THRUSTER_CMD", "AUV_REFERENCE", "AUV_MISSION_STATUS"):
        raw_a = raw_channel(a.run_dir / "bus.lcmlog", ch, clear_run_id=True)
        raw_b = raw_channel(b.run_dir / "bus.lcmlog", ch, clear_run_id=True)
        assert raw_a and raw_a == raw_b, ch
    ids = {raw_channel(r.run_dir / "bus.lcmlog", "AUV_THRUSTER_CMD")[0] != raw_a[0] for r in (a, b)}
    assert ids == {True}, "the commands carry a run id (nonzero), cleared for the comparison"
    assert a.metrics["sim_time_s"] == b.metrics["sim_time_s"]


# ------------------------------------------------------------------------- variants

@pytest.mark.slow  # needs the five missions of `runs`
def test_cross_current_keeps_coverage(runs):
    run = runs["poi_survey_current"]
    check_ok(run)
    assert run.final_status.phase == PHASE_DONE and not any(run.final_status.poi_failed)
    coverage = true_coverage(run)
    assert len(coverage) == 3
    for i, c in coverage.items():
        assert c >= 0.90, f"POI {i}: true coverage {c:.3f} with the current"


@pytest.mark.slow  # needs the five missions of `runs`
def test_unreachable_point_fails_alone_with_reason(runs):
    run = runs["mission_unreachable"]
    assert run.returncode == 1 and run.run_dir is not None, f"exit {run.returncode}\n{run.stderr[-3000:]}"
    assert run.metrics["status"] == "failed"
    last = run.final_status
    assert last.done and not last.failed and last.phase == PHASE_DONE
    failed = dict(zip(last.poi_id, last.poi_failed))
    assert failed == {0: False, 7: True}
    far = run.poi_metrics[7]
    assert far["failed"] and far["reason"].startswith("POI 7: transit leg") and "timed out" in far["reason"]
    assert far["coverage"] == 0.0 and far["mapping_time_s"] == 0.0 and far["energy_J"] == 0.0
    assert not run.poi_metrics[0]["failed"] and run.poi_metrics[0]["reason"] == ""
    assert true_coverage(run)[0] >= 0.95
    assert run.metrics["coverage_min_mapped"] >= 0.95 and run.metrics["coverage_min"] == 0.0
    assert "failed POIs [7]" in last.reason and "POI 7: transit leg" in last.reason
    assert run.metrics["reason"].startswith("mission done, but 1 of 2 POIs failed (7): 1 of 2 POIs mapped")
    assert "POI 7: transit leg" in run.metrics["reason"]


@pytest.mark.slow  # needs the five missions of `runs`
def test_failed_mission_fails_the_run(runs):
    run = runs["mission_dive_fails"]
    assert run.returncode == 1 and run.run_dir is not None
    assert run.metrics["status"] == "failed"
    assert run.metrics["reason"].startswith("mission failed: dive:") and "timed out" in run.metrics["reason"]
    assert run.final_status.phase == PHASE_FAILED and run.final_status.failed
    assert run.metrics["sim_time_s"] < 60.0  # ended by the planner, not by duration_s


# ------------------------------------------------------------------------- bad mission input

def _bad(tmp_path: Path, change) -> str:
    spec = shipped("poi_survey")
    change(spec)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(spec))
    with pytest.raises(ScenarioError) as e:
        load_scenario(path)
    return str(e.value)


@pytest.mark.parametrize("change, expected", [
    (lambda s: s.pop("mission"), "no 'mission' section"),
    (lambda s: s["mission"].pop("survey"), "hidden_targets need a survey"),
    (lambda s: s["mission"]["rectangle"].update(width_m=0.0), "mission.rectangle.width_m"),
    (lambda s: s["mission"]["survey"]["area"].update(length_m=0.0), "mission.survey.area.length_m"),
    (lambda s: s["mission"]["camera"].update(depth_m=5.0), "exactly one of altitude_m and depth_m"),
    (lambda s: s["mission"]["transit"].update(depth_m=9.0), "must be above the seabed"),
    (lambda s: s["mission"]["camera"].update(fov_across_deg=180.0), "mission.camera.fov_across_deg"),
    (lambda s: s["mission"]["lanes"].update(policy="zigzag"), "mission.lanes.policy"),
    (lambda s: s["mission"]["tolerances"].update(heading_rad=0.1), "unknown key"),
    (lambda s: s["mission"]["hidden_targets"].append({"id": 0, "position_ne_m": [1.0, 1.0]}), "ids must be unique"),
    (lambda s: s["processes"].update(references="scripted_references"), "'references' schedule"),
    (lambda s: s["processes"].update(commander="none"), "needs processes.commander"),
])
def test_bad_mission_sections_are_rejected(tmp_path, change, expected):
    assert expected in _bad(tmp_path, change)


def test_mission_section_maps_onto_the_core_config():
    from auvsim.launcher.configs import mission_json
    from mission_planner.config import from_json
    r = load_scenario(SCENARIOS / "poi_survey.yaml")
    cfg = from_json(mission_json(r))
    assert cfg.transit_depth_m == 3.0 and cfg.transit_speed_m_s == 0.5
    assert cfg.mapping.mapping_altitude_m == 2.5 and cfg.mapping.mapping_depth_m == 5.5
    assert cfg.mapping.lane_policy.value == "turn_on_spot"
    assert cfg.tolerances.heading_rad == pytest.approx(math.radians(3.0))
    assert cfg.survey.area.length_m == 40.0 and cfg.survey.area.center_ned_m == (25.0, 0.0, 8.0)
    assert cfg.detection_model.seed == r.scenario.seed and cfg.detection_model.swath_width_m == 8.0
    assert [t.target_id for t in cfg.hidden_targets] == [0, 1, 2]
    assert cfg.hidden_targets[0].position_ned_m == (15.0, -4.0, 8.0)
    for name in ("poi_survey_known", "poi_survey_current", "poi_survey_50mm", "poi_survey_gavia"):
        s = load_scenario(SCENARIOS / f"{name}.yaml").scenario
        assert s.processes.references == "mission_planner" and s.mission is not None
