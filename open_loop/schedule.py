"""Pure core of the open-loop commander: which commands hold at a given time."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional


@dataclass(frozen=True)
class ScheduleStep:
    t_s: float                   # time from which the commands hold [s]
    commands: dict[str, float]   # thruster name -> normalized command [-1, 1]


class CommandSchedule:
    """Piecewise-constant commands: each step sets the thrusters it names from its t_s on;
    thrusters it does not name keep their value; all thrusters start at 0."""

    def __init__(self, thruster_names: list[str], steps: list[ScheduleStep],
                 stop_commands_after_s: Optional[float] = None) -> None:
        self.names = list(thruster_names)
        self.steps = sorted(steps, key=lambda s: s.t_s)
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
