"""The run context: what the launcher's stages share about one run, and nothing else.

Each stage is an object of its own that is handed this context (startup.Handshakes,
supervision.MissionEnd and supervision.Supervision, wrap_up.WrapUp); what only one stage needs
stays in that stage. `Launcher` (run.py) makes the context and the stages and runs them in order.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Optional

from auvsim.launcher.startup import new_run_id
from auvsim.schema import ResolvedScenario, Scenario

if TYPE_CHECKING:
    from auvsim.launcher.procs import Proc
    from auvsim.launcher.run_folder import RunOptions


@dataclass
class RunState:
    """One run (or one run folder being finished): its scenario and options, and what the stages
    learn as it goes."""

    resolved: ResolvedScenario
    options: "RunOptions"
    run_id: int = field(default_factory=new_run_id)  # this run's nonce (docs/external.md, the run id)
    procs: list["Proc"] = field(default_factory=list)  # started so far, in order
    cpus: Optional[set[int]] = None          # lockstep: the CPUs the processes are confined to
    interrupted: Optional[str] = None        # the signal that stopped the run ('SIGINT', 'SIGTERM')
    deadline: float = math.inf               # --wall-timeout-s from the command's start [monotonic s]
    lockstep_participants: list[str] = field(default_factory=list)  # whom the plant waits for (SIM_ACK names)
    bus_info: dict = field(default_factory=dict)  # the run's bus URL and how it was isolated
    done_file: Optional[Path] = None         # the planner writes it when the mission has ended
    cpu_wait_s: Optional[float] = None       # the wait for a free CPU (RunOptions.claim_wait_s) [s]

    @property
    def scenario(self) -> Scenario:
        return self.resolved.scenario

    def wall_limit_text(self) -> str:
        return f"wall-time limit of {self.options.wall_timeout_s:g} s reached (--wall-timeout-s)"
