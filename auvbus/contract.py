"""The constants of the bus contract, taken from the generated LCM types (lcmtypes/*.lcm): the
nav_t validity bits, the autopilot_reference_t modes and heading policies, the mission phases.

Nothing else in the tree types these numbers: import them from here (or from the generated
types). Pure (the generated types import no LCM): the process cores use it. Typed for mypyc: the
autopilot's compiled core tests the bits every control period (module constants are Final).
"""

from enum import IntEnum, IntFlag
from typing import Final

from auv import autopilot_reference_t, mission_status_t, nav_t  # type: ignore[import-untyped]  # generated, untyped

# nav_t.VALID_*: which fields of a navigation message hold a measurement.
VALID_POSITION: Final[int] = int(nav_t.VALID_POSITION)  # position_ned[0..1] (north, east)
VALID_DEPTH: Final[int] = int(nav_t.VALID_DEPTH)  # depth and position_ned[2]
VALID_ALTITUDE: Final[int] = int(nav_t.VALID_ALTITUDE)  # altitude above the seabed
VALID_ATTITUDE: Final[int] = int(nav_t.VALID_ATTITUDE)  # rpy (the heading at least)
VALID_VELOCITY: Final[int] = int(nav_t.VALID_VELOCITY)  # velocity_body (DVL)
VALID_ANGULAR_VELOCITY: Final[int] = int(nav_t.VALID_ANGULAR_VELOCITY)  # angular_velocity_body (gyro)
VALID_ALL: Final[int] = (VALID_POSITION | VALID_DEPTH | VALID_ALTITUDE | VALID_ATTITUDE | VALID_VELOCITY
                         | VALID_ANGULAR_VELOCITY)  # every bit nav_t defines


class NavValid(IntFlag):
    """nav_t.VALID_* as flags (their names, for messages)."""

    POSITION = VALID_POSITION
    DEPTH = VALID_DEPTH
    ALTITUDE = VALID_ALTITUDE
    ATTITUDE = VALID_ATTITUDE
    VELOCITY = VALID_VELOCITY
    ANGULAR_VELOCITY = VALID_ANGULAR_VELOCITY
    ALL = VALID_ALL


class Mode(IntEnum):
    """autopilot_reference_t.MODE_*"""

    IDLE = autopilot_reference_t.MODE_IDLE  # all thrusters zero
    HOLD_POSE = autopilot_reference_t.MODE_HOLD_POSE  # hold pose_ned and heading
    TRACK_LINE = autopilot_reference_t.MODE_TRACK_LINE  # follow line_start_ned -> line_end_ned at speed
    SURGE_SPEED = autopilot_reference_t.MODE_SURGE_SPEED  # hold surge speed, depth pose_ned[2], heading


class HeadingPolicy(IntEnum):
    """autopilot_reference_t.HEADING_*"""

    HOLD = autopilot_reference_t.HEADING_HOLD  # keep the reference heading while tracking the line
    ALONG_LINE = autopilot_reference_t.HEADING_ALONG_LINE  # point the bow along the line


class Phase(IntEnum):
    """mission_status_t.PHASE_*"""

    IDLE = mission_status_t.PHASE_IDLE
    DIVE = mission_status_t.PHASE_DIVE
    SURVEY = mission_status_t.PHASE_SURVEY
    TRANSIT = mission_status_t.PHASE_TRANSIT
    MAPPING = mission_status_t.PHASE_MAPPING
    END_ACTION = mission_status_t.PHASE_END_ACTION
    DONE = mission_status_t.PHASE_DONE
    FAILED = mission_status_t.PHASE_FAILED
