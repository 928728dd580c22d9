"""Pure core of the scripted references: which schedule entry holds at a time, and the next tick
on which there is something to publish. No LCM, no I/O."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

REPEAT_US = 1_000_000  # the holding entry is published again once per simulated second [us]
NEVER_SEQ = 2**62      # a tick past the end of any run


@dataclass(frozen=True)
class DofEnables:
    surge: bool = True
    sway: bool = True
    heave: bool = True
    yaw: bool = True


@dataclass(frozen=True)
class ReferenceStep:
    """One entry of the schedule, holding from t_s until the next one's t_s."""

    t_s: float
    mode: str  # one of config.MODES
    pose_ned_m: tuple[float, float, float]
    heading_rad: float
    line_start_ned_m: tuple[float, float, float]
    line_end_ned_m: tuple[float, float, float]
    speed_m_s: float
    heading_policy: str  # one of config.HEADING_POLICIES
    enable: DofEnables


def step_at(steps: list[ReferenceStep], t_s: float) -> Optional[ReferenceStep]:
    """The entry holding at simulated time t_s [s] (the last one whose t_s has come), or None before
    the first."""
    current = None
    for s in steps:
        if t_s + 1e-9 >= s.t_s:
            current = s
    return current


def next_tick(steps: list[ReferenceStep], repeat_utime: Optional[int], seq: int, utime: int,
              control_period_us: int) -> int:
    """The first tick after tick `seq` (at simulated time `utime` [us]) at which `step_at` changes or
    the repeat at `repeat_utime` [us] falls due; ticks are at seq * control_period_us [us]. NEVER_SEQ
    when neither comes; every tick when the ticks have no control period (ticking on navigation)."""
    if control_period_us <= 0:
        return seq + 1
    candidates = [s.t_s for s in steps if s.t_s > utime * 1e-6 + 1e-9]
    seqs = [math.ceil((t_s - 1e-9) * 1e6 / control_period_us) for t_s in candidates]
    if repeat_utime is not None:
        seqs.append(-(-repeat_utime // control_period_us))  # ceil
    return max(min(seqs, default=NEVER_SEQ), seq + 1)
