"""Pure core of the open-loop commander: which commands hold at a given time, and the seeded
pseudo-random excitation (`prbs_steps`) an identification log is flown with."""
from __future__ import annotations

import random
from dataclasses import dataclass
from typing import Optional, Sequence


@dataclass(frozen=True)
class ScheduleStep:
    t_s: float                   # time from which the commands hold [s]
    commands: dict[str, float]   # thruster name -> normalized command [-1, 1]


@dataclass(frozen=True)
class Prbs:
    """A pseudo-random level sequence: from start_s to end_s, every bit_period_s a level drawn from
    `levels` (uniformly, by Python's seeded Mersenne Twister: the same seed gives the same sequence
    on every machine), sent to each thruster times its gain; at end_s the thrusters it drives go
    back to 0. Two levels make a random binary sequence; more make a multi-level one, whose several
    amplitudes separate linear from quadratic damping."""
    start_s: float
    end_s: float
    bit_period_s: float
    seed: int
    levels: tuple[float, ...]
    gains: dict[str, float]      # thruster name -> gain [-1, 1] (a differential pair: +1 and -1)


def prbs_steps(p: Prbs) -> list[ScheduleStep]:
    """The schedule steps of a PRBS: one per bit (a drawn level that repeats still gets its step)
    and the return to 0 at end_s."""
    if p.bit_period_s <= 0.0 or p.end_s <= p.start_s:
        raise ValueError(f"prbs needs bit_period_s > 0 and end_s > start_s (got {p.bit_period_s:g} s, "
                         f"{p.start_s:g} s to {p.end_s:g} s)")
    rng = random.Random(p.seed)
    steps = []
    k = 0
    while True:
        t = p.start_s + k * p.bit_period_s
        if t >= p.end_s - 1e-9:
            break
        level = rng.choice(p.levels)
        steps.append(ScheduleStep(t, {n: max(-1.0, min(1.0, g * level)) for n, g in p.gains.items()}))
        k += 1
    steps.append(ScheduleStep(p.end_s, {n: 0.0 for n in p.gains}))
    return steps


class CommandSchedule:
    """Piecewise-constant commands: each step sets the thrusters it names from its t_s on;
    thrusters it does not name keep their value; all thrusters start at 0."""

    def __init__(self, thruster_names: list[str], steps: list[ScheduleStep],
                 stop_commands_after_s: Optional[float] = None, prbs: Sequence[Prbs] = ()) -> None:
        """`prbs`: pseudo-random sequences played over the steps (at an equal time a PRBS step
        comes after the schedule's, so inside its window it sets the thrusters it drives)."""
        self.names = list(thruster_names)
        generated = [st for p in prbs for st in prbs_steps(p)]
        self.steps = sorted(list(steps) + generated, key=lambda s: s.t_s)
        self.stop_commands_after_s = stop_commands_after_s
        # Cumulative command vector after each step.
        self._vectors: list[tuple[float, list[float]]] = []
        current = {n: 0.0 for n in self.names}
        for step in self.steps:
            unknown = set(step.commands) - set(self.names)
            if unknown:
                raise ValueError(f"unknown thrusters in schedule: {sorted(unknown)}")
            current.update(step.commands)
            self._vectors.append((step.t_s, [current[n] for n in self.names]))

    def commands_at(self, t_s: float) -> Optional[list[float]]:
        """Commands holding at t_s (one per thruster, in `names` order), or None when the
        schedule has stopped publishing (fault injection for watchdog tests)."""
        if self.stop_commands_after_s is not None and t_s >= self.stop_commands_after_s - 1e-9:
            return None
        result = [0.0] * len(self.names)
        for t0, vec in self._vectors:
            if t_s + 1e-9 >= t0:
                result = vec
            else:
                break
        return list(result)
