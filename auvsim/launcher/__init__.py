"""`auvsim run`: one scenario -> one run folder (docs/running.md), in stages, a module each; each
stateful stage is an object of its own, handed the run context (RunState, state.py):

    state.py        RunState: what the stages share about one run (scenario, options, run id,
                    processes, CPUs, deadline, the signal that stopped it, participants, bus)
    startup.py      before anything starts: check_run (RunRefused: nothing was started), the CPU
                    claims, the run id, the bus (a private namespace, or DirectBus on --lcm-url);
                    the handshakes (AUVSIM_RUN, heartbeats awaited: Handshakes)
    run_folder.py   the run folder, the inputs written into it, run.json; RunOptions, RunResult
    processes.py    the process table: role -> process (name, argv, config file and its
                    translator, log, lockstep participant or not); configs.py holds the translators
    procs.py        Proc, one started child process; where the C++ programs are
    supervision.py  while the run goes: exits, stalls (PlantWatch), the mission's end (MissionEnd),
                    our plant or an external one followed (Supervision)
    wrap_up.py      metrics.json, success criteria, plot and recording (child processes side by
                    side: Extras), the wall-time limit; `auvsim finish` (WrapUp)
    console.py      what the launcher prints
    run.py          Launcher, which makes the context and the stages and runs them in order; the
                    namespace agent kept for a process's next run (SpareNamespace)

Order of events: validate (nothing starts on error) -> isolate the bus -> run folder with the
resolved inputs -> start the bus logger and wait until it records -> start the lockstep
participants and wait for their heartbeats -> start the plant -> supervise until the plant
finishes, a process fails, the wall-time limit or Ctrl-C -> stop everything in order (the logger
last, so the log is complete and closed) -> metrics.json, then the summary plot and the recording
from the log side by side (a Ctrl-C or SIGTERM in this wrap-up skips what is left after
metrics.json).
"""
from __future__ import annotations

from auvsim.launcher.console import ended_text, failure_report, interrupted_text, signal_name
from auvsim.launcher.processes import PROCESSES, ProcessEntry, RunContext, run_processes
from auvsim.launcher.procs import REPO, Proc, bus_logger_binary, plant_binary
from auvsim.launcher.run import Launcher
from auvsim.launcher.run_folder import RunOptions, RunResult
from auvsim.launcher.state import RunState
from auvsim.launcher.startup import (ClaimError, DirectBus, RunCancelled, RunRefused, check_run, claim_lockstep_cpu,
                                     cpu_claim_dir, cpu_claim_path, new_run_id, open_cpu_claim, wait_for_cpu_claim)
from auvsim.launcher.supervision import (MISSION_END_GRACE_S, PARTICIPANT_PLANT_SILENCE_S, PLANT_ACK_TIMEOUT_STATUS,
                                         PLANT_DIVERGED_STATUS, PLANT_STALL_S, PlantWatch, plant_exit_reason)
from auvsim.launcher.wrap_up import success_criteria

__all__ = ["Launcher", "RunOptions", "RunResult", "RunRefused", "RunCancelled", "RunState", "check_run", "Proc", "PROCESSES", "ProcessEntry",
           "RunContext", "run_processes", "REPO", "plant_binary", "bus_logger_binary", "ClaimError", "DirectBus",
           "claim_lockstep_cpu", "cpu_claim_dir", "cpu_claim_path", "new_run_id", "open_cpu_claim", "wait_for_cpu_claim",
           "MISSION_END_GRACE_S", "PARTICIPANT_PLANT_SILENCE_S", "PLANT_ACK_TIMEOUT_STATUS", "PLANT_DIVERGED_STATUS",
           "PLANT_STALL_S", "PlantWatch", "plant_exit_reason", "success_criteria", "ended_text", "failure_report",
           "interrupted_text", "signal_name"]
