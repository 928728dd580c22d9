"""Angle helpers shared by the core: headings are from north, clockwise, in radians."""

import math


def wrap_angle(angle_rad: float) -> float:
    """The angle wrapped into (-pi, pi] [rad]."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped
