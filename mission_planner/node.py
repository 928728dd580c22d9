"""The mission planner on the bus, once per SIM_CLOCK tick as a lockstep participant.

In: AUV_NAV (measured navigation, never AUV_STATE) and AUV_THRUSTER_STATE (energy_total, for the
energy per rectangle). Both come from the plant, which publishes them before the tick's
SIM_CLOCK, so the newest of each is this tick's (the plant's same-tick inputs are allowed; the
planner reads nothing another lockstep participant publishes).
Out, before the tick's ack: AUV_REFERENCE (when it changes and once per simulated second),
AUV_MISSION_PLAN (when the plan changes), AUV_POI_DETECTION (per detection), AUV_MISSION_STATUS
(every tick).

Invalid input is dropped, counted in the heartbeat's messages_invalid, and the last valid one
kept (docs/bus.md, *Invalid input*): an AUV_NAV with a NaN/Inf value (as the autopilot), an
AUV_THRUSTER_STATE whose energy_total is NaN/Inf or negative. The AUV_REFERENCE it publishes
carries the run id.

End of the mission: on the tick the core reports DONE or FAILED the node publishes that tick's
final status, then writes `done_file` (JSON: outcome, reason, per-POI results) atomically (a
temporary file renamed into place), then acks with end_run set: the plant makes the next tick
the final one, so every run of a scenario ends at the same simulated time. The status message
is on the bus before the file exists, so it is in the log; the launcher reads the file for the
outcome.
"""
from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Optional

from auv import (autopilot_reference_t, mission_plan_t, mission_status_t, nav_t, poi_detection_t,
                 sim_clock_t, thruster_state_t)
from auvbus.channels import (AUV_MISSION_PLAN, AUV_MISSION_STATUS, AUV_NAV, AUV_POI_DETECTION, AUV_REFERENCE,
                             AUV_THRUSTER_STATE, BusConfig)
from auvbus.participant import LockstepParticipant
from auvbus.angles import wrap_angle
from auvbus.contract import VALID_ALL, Phase
from auvbus.values import Nav, Reference
from mission_planner.core import MissionPlanner, Output, Plan, PoiDetection

REFERENCE_REPEAT_US = 1_000_000  # the reference is re-sent at least once per simulated second


def nav_valid(m: nav_t) -> bool:
    """Whether every value of the message is finite: the autopilot drops a message with any NaN/Inf
    (autopilot/node.py), and the planner drops the same ones."""
    return all(math.isfinite(v) for v in (*m.position_ned, m.depth, m.altitude, *m.rpy, *m.velocity_body,
                                          *m.angular_velocity_body))


def nav_from_msg(m: nav_t) -> Optional[Nav]:
    """nav_t -> the core's Nav; None when a value is NaN or infinite."""
    if not nav_valid(m):
        return None
    return Nav(time_s=m.utime * 1e-6,
               position_ned_m=(float(m.position_ned[0]), float(m.position_ned[1]), float(m.position_ned[2])),
               depth_m=float(m.depth), rpy_rad=(float(m.rpy[0]), float(m.rpy[1]), float(m.rpy[2])),
               velocity_body_m_s=(float(m.velocity_body[0]), float(m.velocity_body[1]), float(m.velocity_body[2])),
               angular_velocity_body_rad_s=(float(m.angular_velocity_body[0]), float(m.angular_velocity_body[1]),
                                            float(m.angular_velocity_body[2])),
               valid=int(m.valid) & VALID_ALL, altitude_m=float(m.altitude))


def reference_msg(ref: Reference, utime: int) -> autopilot_reference_t:
    m = autopilot_reference_t()
    m.utime = utime
    m.mode = int(ref.mode)
    m.pose_ned = [float(v) for v in ref.pose_ned_m]
    m.heading = float(ref.heading_rad)
    m.line_start_ned = [float(v) for v in ref.line_start_ned_m]
    m.line_end_ned = [float(v) for v in ref.line_end_ned_m]
    m.speed = float(ref.speed_m_s)
    m.heading_policy = int(ref.heading_policy)
    m.enable_surge, m.enable_sway = bool(ref.enable_surge), bool(ref.enable_sway)
    m.enable_heave, m.enable_yaw = bool(ref.enable_heave), bool(ref.enable_yaw)
    return m


def plan_msg(plan: Plan, utime: int) -> mission_plan_t:
    """mission_plan_t; each rectangle with poi_length along poi_heading, the long side."""
    m = mission_plan_t()
    m.utime = utime
    m.num_waypoints = len(plan.waypoints_ned_m)
    m.waypoints_ned = [[float(c) for c in w] for w in plan.waypoints_ned_m]
    m.leg_poi = [int(i) for i in plan.leg_poi]
    m.num_pois = len(plan.poi_ids)
    m.poi_id = [int(i) for i in plan.poi_ids]
    m.poi_center_ned = [[float(c) for c in r.center_ned_m] for r in plan.poi_rectangles]
    m.poi_length, m.poi_width, m.poi_heading = [], [], []
    for r in plan.poi_rectangles:
        if r.length_m >= r.width_m:
            length, width, heading = r.length_m, r.width_m, r.heading_rad
        else:
            length, width, heading = r.width_m, r.length_m, wrap_angle(r.heading_rad + math.pi / 2.0)
        m.poi_length.append(float(length))
        m.poi_width.append(float(width))
        m.poi_heading.append(float(heading))
    return m


def status_reason(out: Output) -> str:
    """The core's reason (a summary when done) followed by why each failed POI failed."""
    parts = [out.reason] if out.reason else []
    parts += [p.reason for p in out.pois if p.failed and p.reason]
    return "; ".join(parts)


def status_msg(out: Output, utime: int) -> mission_status_t:
    m = mission_status_t()
    m.utime = utime
    m.phase = int(out.phase)
    m.current_poi = int(out.current_poi)
    m.current_leg = int(out.current_leg)
    m.num_pois = len(out.pois)
    m.poi_id = [int(p.poi_id) for p in out.pois]
    m.poi_coverage = [float(p.coverage) for p in out.pois]
    m.poi_energy = [float(p.energy_j) for p in out.pois]
    m.poi_failed = [bool(p.failed) for p in out.pois]
    m.done = bool(out.done)
    m.failed = bool(out.failed)
    m.reason = status_reason(out)
    return m


def detection_msg(d: PoiDetection) -> poi_detection_t:
    m = poi_detection_t()
    m.utime = int(round(d.time_s * 1e6))
    m.poi_id = int(d.poi_id)
    m.position_ned = [float(c) for c in d.position_ned_m]
    return m


def outcome(out: Output, utime: int, timing: dict) -> dict:
    """The done file's content."""
    return {
        "utime": utime, "time_s": utime * 1e-6, "phase": out.phase.name, "done": out.done,
        "failed": out.failed, "reason": status_reason(out),
        "pois": [{"id": p.poi_id, "state": p.state.value, "position_ned_m": list(p.position_ned_m),
                  "coverage": p.coverage, "energy_J": p.energy_j, "mapping_time_s": p.mapping_time_s,
                  "failed": p.failed, "reason": p.reason, "detected": p.detected, "target_id": p.target_id}
                 for p in out.pois],
        "visit_order": list(out.plan.visit_order),
        **timing,
    }


def write_atomically(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(data, indent=2))
    os.replace(tmp, path)


class MissionPlannerNode:
    def __init__(self, name: str, bus: BusConfig, planner: MissionPlanner,
                 done_file: Optional[Path] = None) -> None:
        self.planner = planner
        self.done_file = done_file
        self.participant = LockstepParticipant(name, bus, self.on_tick)
        self.nav: Optional[Nav] = None          # the plant's: the newest is this tick's
        self.energy_j: Optional[float] = None   # the plant's AUV_THRUSTER_STATE.energy_total, same tick
        self.last_reference: Optional[tuple] = None
        self.last_reference_utime = -10**15
        self.ended = False
        self.max_step_s = 0.0
        self.max_planning_s = 0.0  # the slowest step that (re)planned
        self.participant.subscribe(AUV_NAV, nav_t, self.on_nav)
        self.participant.subscribe(AUV_THRUSTER_STATE, thruster_state_t, self.on_thrusters)

    def on_nav(self, m: nav_t) -> None:
        nav = nav_from_msg(m)
        if nav is None:
            self.participant.counters.invalid += 1
            return  # the last valid one stays
        self.nav = nav

    def on_thrusters(self, m: thruster_state_t) -> None:
        if not math.isfinite(m.energy_total) or m.energy_total < 0.0:
            self.participant.counters.invalid += 1
            return  # the last valid energy stays
        self.energy_j = float(m.energy_total)

    def on_tick(self, clock: sim_clock_t) -> None:
        if self.nav is None:  # nothing measured yet: nothing to plan from
            return
        t0 = time.perf_counter()
        out = self.planner.step(clock.utime * 1e-6, self.nav, self.energy_j)
        took = time.perf_counter() - t0
        self.max_step_s = max(self.max_step_s, took)
        if out.plan_changed:
            self.max_planning_s = max(self.max_planning_s, took)
            print(f"planner: t = {clock.utime * 1e-6:.2f} s plan of {len(out.plan.waypoints_ned_m)} waypoints, "
                  f"{len(out.plan.poi_ids)} POIs, visit order {list(out.plan.visit_order)} in "
                  f"{took * 1e3:.1f} ms", file=sys.stderr)
            self.participant.publish(AUV_MISSION_PLAN, plan_msg(out.plan, clock.utime))
        for d in out.new_detections:
            print(f"planner: t = {d.time_s:.2f} s detected POI {d.poi_id} at "
                  f"({d.position_ned_m[0]:.2f}, {d.position_ned_m[1]:.2f}) m", file=sys.stderr)
            self.participant.publish(AUV_POI_DETECTION, detection_msg(d))
        ref = reference_msg(out.reference, clock.utime)
        ref.run_id = self.participant.run_id
        key = (ref.mode, tuple(ref.pose_ned), ref.heading, tuple(ref.line_start_ned), tuple(ref.line_end_ned),
               ref.speed, ref.heading_policy, ref.enable_surge, ref.enable_sway, ref.enable_heave, ref.enable_yaw)
        if key != self.last_reference or clock.utime - self.last_reference_utime >= REFERENCE_REPEAT_US:
            self.participant.publish(AUV_REFERENCE, ref)
            self.last_reference, self.last_reference_utime = key, clock.utime
        self.participant.publish(AUV_MISSION_STATUS, status_msg(out, clock.utime))
        self.participant.status_text = out.phase.name
        if out.done and not self.ended:
            self.ended = True
            print(f"planner: t = {clock.utime * 1e-6:.2f} s mission {out.phase.name}: {status_reason(out)}; "
                  f"slowest step {self.max_step_s * 1e3:.1f} ms, slowest planning step "
                  f"{self.max_planning_s * 1e3:.1f} ms", file=sys.stderr)
            if self.done_file is not None:
                write_atomically(self.done_file, outcome(out, clock.utime, {
                    "max_step_ms": self.max_step_s * 1e3, "max_planning_step_ms": self.max_planning_s * 1e3}))
            self.participant.end_run()

    @property
    def phase(self) -> Phase:
        return self.planner.phase

    def run(self) -> int:
        return self.participant.run()
