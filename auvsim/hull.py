"""Hull geometry shared by the scenario checks and the run metrics: the hull is an ellipsoid with
semi-axes L/2, D/2, D/2 along body x y z (FRD), centred on the CG, as the plant's MJCF draws it."""
from __future__ import annotations

import math
from collections.abc import Sequence


def hull_bottom_depth_m(position_ned_m: Sequence[float], rpy_rad: Sequence[float], length_m: float,
                        diameter_m: float) -> float:
    """Depth of the lowest point of the hull: the CG depth plus the ellipsoid's half extent along
    the world z axis, sqrt(sum_i (R_zi a_i)^2), with R_z the last row of the body-to-NED rotation
    (ZYX Euler: roll, pitch, yaw)."""
    roll, pitch = rpy_rad[0], rpy_rad[1]
    r_z = (-math.sin(pitch), math.cos(pitch) * math.sin(roll), math.cos(pitch) * math.cos(roll))
    semi = (0.5 * length_m, 0.5 * diameter_m, 0.5 * diameter_m)
    return float(position_ned_m[2]) + math.sqrt(sum((r * a) ** 2 for r, a in zip(r_z, semi)))


def hull_volume_m3(length_m: float, diameter_m: float) -> float:
    """Volume of the hull ellipsoid: pi/6 L D^2."""
    return math.pi / 6.0 * length_m * diameter_m ** 2


def cylinder_volume_m3(length_m: float, diameter_m: float) -> float:
    """Volume of the circular cylinder around the hull (L long, D across): pi/4 L D^2, an upper
    bound of any hull of that length and diameter."""
    return math.pi / 4.0 * length_m * diameter_m ** 2
