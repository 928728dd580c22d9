"""The scenario's `references` section: a scripted schedule of autopilot references
(autopilot_reference_t), each from its time t_s on."""
from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, NonNegativeFloat, model_validator

from auvsim.schema.base import FieldError, Strict, Vec3


class DofEnables(Strict):
    surge: bool = Field(True, description="control surge (false: no surge demand, the DOF is left free)")
    sway: bool = Field(True, description="control sway")
    heave: bool = Field(True, description="control heave (depth)")
    yaw: bool = Field(True, description="control yaw (heading)")


REFERENCE_MODE_FIELDS = ("pose_ned_m", "heading_deg", "line_start_ned_m", "line_end_ned_m", "speed_m_s",
                         "heading_policy")  # what each reference mode reads (ReferenceStep._line)


class ReferenceStep(Strict):
    """One entry of a scripted reference schedule (autopilot_reference_t), from t_s on."""
    t_s: NonNegativeFloat = Field(
        description="simulated time from which this reference holds [s], before duration_s")
    mode: Literal["idle", "hold_pose", "track_line", "surge_speed"] = Field(
        description="idle: no control; hold_pose: hold pose_ned_m and heading_deg; track_line: follow the line "
                    "from line_start_ned_m to line_end_ned_m at speed_m_s; surge_speed: hold speed_m_s along body "
                    "x at the depth pose_ned_m[2] and heading_deg")
    pose_ned_m: Vec3 = Field((0.0, 0.0, 0.0), description="hold_pose: north, east, depth; surge_speed: [2] depth")
    heading_deg: Annotated[float, Field(ge=-360.0, le=360.0)] = Field(
        0.0, description="heading to hold, from north clockwise [deg], -360 to 360 (hold_pose, surge_speed, "
                         "track_line with heading_policy hold)")
    line_start_ned_m: Vec3 = Field(
        (0.0, 0.0, 0.0), description="track_line: start of the line (north, east, down) in the NED world frame [m]")
    line_end_ned_m: Vec3 = Field(
        (0.0, 0.0, 0.0), description="track_line: end of the line (north, east, down) [m]; its horizontal length "
                                     "must be non-zero")
    speed_m_s: float = Field(
        0.0, description="track_line: speed of the target point along the line (> 0); surge_speed: speed through "
                         "the water along body x, negative astern [m/s]")
    heading_policy: Literal["hold", "along_line"] = Field(
        "hold", description="track_line: hold heading_deg, or point along the line (along_line)")
    enable: DofEnables = Field(
        DofEnables(), description="which DOFs the autopilot controls for this reference (all by default)")

    @model_validator(mode="after")
    def _line(self) -> "ReferenceStep":
        # What autopilot/core/guidance.py does with a line: it moves a target point from
        # line_start_ned_m towards line_end_ned_m at max(speed_m_s, 0), and a line shorter than
        # 1e-6 m horizontally has no direction (it holds line_end_ned_m, along_line falls back to
        # heading_deg). surge_speed takes any finite speed (negative: astern).
        used = {"idle": set(), "hold_pose": {"pose_ned_m", "heading_deg"},
                "track_line": {"line_start_ned_m", "line_end_ned_m", "speed_m_s", "heading_policy", "heading_deg"},
                "surge_speed": {"pose_ned_m", "heading_deg", "speed_m_s"}}[self.mode]
        # A field counts as given when it differs from its default: a dump of a valid entry
        # (references.json, which the scripted references read back) holds every field.
        unused = sorted(f for f in set(REFERENCE_MODE_FIELDS) - used
                        if getattr(self, f) != type(self).model_fields[f].default)
        if unused:
            raise FieldError(unused[0], f"mode {self.mode} does not use {', '.join(unused)} (it uses "
                                        f"{', '.join(sorted(used)) or 'none of the pose, line or speed fields'}); "
                                        f"remove it or choose the mode that does")
        if self.mode != "track_line":
            return self
        if not self.speed_m_s > 0.0:
            raise FieldError("speed_m_s", f"track_line needs a speed > 0 (got {self.speed_m_s:g}): the autopilot "
                                          f"moves its target along the line at this speed and treats a negative one "
                                          f"as 0, so the target would stay where the vehicle joins the line")
        (n0, e0, _), (n1, e1, _) = self.line_start_ned_m, self.line_end_ned_m
        if math.hypot(n1 - n0, e1 - e0) <= 1e-6:
            raise FieldError("line_end_ned_m", "track_line needs a line of non-zero horizontal length: "
                                               "line_start_ned_m and line_end_ned_m have the same north and east, so "
                                               "the line has no direction (the autopilot would just hold "
                                               "line_end_ned_m); use mode hold_pose to hold a point or change depth")
        return self
