"""The run's log as metrics read it (auvbus.eventlog.read_log, auvsim.metrics.compute_metrics): messages
of the wrong shape, with NaN/Inf, or of another run id, as a broken or hostile sender on a shared
bus may publish (issue 14 item 15), are skipped and counted, and the rest gives the run's figures.
The logs are written by hand with LCM's event log writer: no simulation."""
from __future__ import annotations

import math
from pathlib import Path

import lcm
import pytest

from auv import autopilot_reference_t, autopilot_status_t, mission_status_t, sim_clock_t, thruster_state_t
from auvbus.eventlog import read_log
from auvsim.metrics import compute_metrics

RUN, OTHER = 4242, 777
NAMES = ["stern", "sway_fore", "sway_aft", "heave_fore", "heave_aft"]
PERIOD_US = 100_000
TICKS = 11  # t = 0 ... 1 s
POWER_W = 2.0  # every thruster, constant: energy_J = POWER_W * t


def clock(seq: int, run_id: int = RUN) -> sim_clock_t:
    c = sim_clock_t()
    c.utime, c.seq, c.run_id, c.control_period_us, c.mode = seq * PERIOD_US, seq, run_id, PERIOD_US, 0
    return c


def thrusters(seq: int, names=NAMES, thrust: float = 1.0) -> thruster_state_t:
    t = seq * PERIOD_US * 1e-6
    m = thruster_state_t()
    m.utime, m.num_thrusters, m.names = seq * PERIOD_US, len(names), list(names)
    m.command_applied = [0.1] * len(names)
    m.thrust = [thrust] * len(names)
    m.shaft_speed = [0.0] * len(names)
    m.power = [POWER_W] * len(names)
    m.energy = [POWER_W * t] * len(names)
    m.energy_total = POWER_W * t * len(names)
    return m


def status(seq: int, dofs=("surge", "sway", "heave", "yaw"), error: float = 0.1) -> autopilot_status_t:
    m = autopilot_status_t()
    m.utime, m.num_dofs, m.dof_names = seq * PERIOD_US, len(dofs), list(dofs)
    m.enabled, m.saturated = [True] * len(dofs), [False] * len(dofs)
    m.reference = m.reference_rate = m.measured = m.demand = [0.0] * len(dofs)
    m.error = [error] * len(dofs)
    m.fault, m.fault_text = 0, ""
    return m


def reference(utime: int, run_id: int = RUN, east: float = 1.0, mode: int = 1, speed: float = 0.0):
    m = autopilot_reference_t()
    m.utime, m.run_id, m.mode, m.speed = utime, run_id, mode, speed
    m.pose_ned, m.heading, m.line_start_ned, m.line_end_ned = [0.0, east, 2.0], 0.0, [0.0] * 3, [0.0] * 3
    m.enable_surge = m.enable_sway = m.enable_heave = m.enable_yaw = True
    return m


def write_log(path: Path, events: list[tuple[str, object]]) -> Path:
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for k, (channel, msg) in enumerate(events):
        log.write_event(k, channel, msg.encode())
    log.close()
    return path


def run_events(extra_at: dict[int, list[tuple[str, object]]]) -> list:
    events = []
    for k in range(TICKS):
        events += [("AUV_THRUSTER_STATE", thrusters(k)), ("AUV_AUTOPILOT_STATUS", status(k)), ("SIM_CLOCK", clock(k))]
        if k == 0:
            events.append(("AUV_REFERENCE", reference(0)))
        events += extra_at.get(k, [])
    return events


def test_a_thruster_state_of_one_thruster_instead_of_five_is_skipped_and_counted(tmp_path):
    """Item 15: one decodable AUV_THRUSTER_STATE with 1 thruster made the metrics fail
    (`inhomogeneous shape`). The figures are then those of the run's own messages: average power
    POWER_W per thruster, peak thrust 1 N (the intruder claims 50 N)."""
    log = write_log(tmp_path / "bus.lcmlog", run_events({5: [("AUV_THRUSTER_STATE", thrusters(5, ["x"], 50.0))],
                                                         10: [("AUV_THRUSTER_STATE", thrusters(10, ["x"], 50.0))]}))
    m = compute_metrics(log)
    assert set(m["peak_thrust_N"]) == set(NAMES)
    assert m["peak_thrust_N"]["stern"] == 1.0
    assert m["average_power_W"]["per_thruster"]["stern"] == pytest.approx(POWER_W, rel=1e-12)
    skipped = m["log_messages_skipped"]["AUV_THRUSTER_STATE"]
    assert sum(skipped.values()) == 2 and "names other than the run's 5" in next(iter(skipped))


def test_an_autopilot_status_of_other_dofs_or_with_a_nan_is_skipped(tmp_path):
    log = write_log(tmp_path / "bus.lcmlog", run_events({3: [("AUV_AUTOPILOT_STATUS", status(3, ("surge",), 9.0))],
                                                         4: [("AUV_AUTOPILOT_STATUS", status(4, error=math.nan))]}))
    m = compute_metrics(log)
    assert m["tracking"]["sway"]["rms"] == pytest.approx(0.1, rel=1e-12)  # the intruders' 9.0 and NaN left out
    assert m["log_messages_skipped"]["AUV_AUTOPILOT_STATUS"] == {"names other than the run's 4 (surge, sway, heave, yaw)": 1,
                                                                 "a NaN or infinite value": 1}


def test_references_and_clocks_of_another_run_id_are_skipped(tmp_path):
    """The run's id is that of most SIM_CLOCKs; a forged clock and a reference of another run do not
    count: 11 ticks, and the final reference (east 1 m) is the run's, not the intruder's 5 m."""
    log = write_log(tmp_path / "bus.lcmlog", run_events({
        2: [("SIM_CLOCK", clock(99, OTHER))], 6: [("AUV_REFERENCE", reference(600_000, OTHER, east=5.0))]}))
    m = compute_metrics(log)
    assert m["ticks"] == TICKS
    refs = read_log(log, ["AUV_REFERENCE"])["AUV_REFERENCE"]
    assert [r.pose_ned[1] for r in refs] == [1.0]
    assert m["log_messages_skipped"]["SIM_CLOCK"] == {"another run id": 1}
    assert m["log_messages_skipped"]["AUV_REFERENCE"] == {"another run id": 1}


def test_out_of_range_references_are_skipped(tmp_path):
    log = write_log(tmp_path / "bus.lcmlog", run_events({
        1: [("AUV_REFERENCE", reference(100_000, mode=9))], 2: [("AUV_REFERENCE", reference(200_000, speed=-1.0))]}))
    skipped: dict = {}
    refs = read_log(log, ["AUV_REFERENCE"], skipped=skipped)["AUV_REFERENCE"]
    assert len(refs) == 1
    assert skipped == {"AUV_REFERENCE": {"unknown mode 9": 1, "a negative speed": 1}}


def test_untagged_references_are_skipped(tmp_path):
    """run id 0 is no run's (docs/bus.md, *Run id*): the reference of the run stays, the untagged one goes."""
    log = write_log(tmp_path / "bus.lcmlog", run_events({3: [("AUV_REFERENCE", reference(300_000, run_id=0))]}))
    skipped: dict = {}
    assert len(read_log(log, ["AUV_REFERENCE"], skipped=skipped)["AUV_REFERENCE"]) == 1
    assert sum(skipped["AUV_REFERENCE"].values()) == 1, skipped


def test_a_mission_status_whose_pois_are_not_the_runs_is_skipped(tmp_path):
    def ms(seq: int, ids) -> mission_status_t:
        m = mission_status_t()
        m.utime, m.phase, m.current_poi, m.current_leg = seq * PERIOD_US, mission_status_t.PHASE_SURVEY, -1, -1
        m.num_pois, m.poi_id = len(ids), list(ids)
        m.poi_coverage, m.poi_energy, m.poi_failed = [0.0] * len(ids), [0.0] * len(ids), [False] * len(ids)
        m.done, m.failed, m.reason = False, False, ""
        return m
    # the planner's own: no POI, then POI 0 detected, then POI 1; an intruder lists 7 and 8
    events = [("AUV_MISSION_STATUS", ms(k, [] if k < 3 else [0] if k < 6 else [0, 1])) for k in range(10)]
    events.insert(7, ("AUV_MISSION_STATUS", ms(7, [7, 8])))
    skipped: dict = {}
    got = read_log(write_log(tmp_path / "bus.lcmlog", events), ["AUV_MISSION_STATUS"],
                   skipped=skipped)["AUV_MISSION_STATUS"]
    assert len(got) == 10 and all(set(m.poi_id) <= {0, 1} for m in got)
    assert skipped == {"AUV_MISSION_STATUS": {"POI ids not nested with the run's": 1}}
