"""Angle wrapping: headings are from north, clockwise, in radians (docs/physics.md, *Frames and units*).

Pure (no LCM): the process cores use it. Typed for mypyc: the autopilot's compiled core calls it
every control period.
"""

import math


def wrap_angle(angle_rad: float) -> float:
    """The angle wrapped into (-pi, pi] [rad]."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped
