"""The run's child processes: where the C++ programs are, and `Proc`, one started program with its
log (confined to the run's CPUs, in the run's private bus, ended with the launcher)."""
from __future__ import annotations

import ctypes
import os
import signal
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from auvsim.isolation import RunNamespace

REPO = Path(__file__).resolve().parents[2]

PR_SET_PDEATHSIG = 1

# Every run process is single-threaded by design (a lockstep run's share one CPU), but numpy's
# OpenBLAS starts a thread per CPU when it is imported, for matrix sizes no process of ours has (the
# allocation's are 6 x N): one thread saves 15-55 ms of CPU per process that imports numpy at its
# start (autopilot, mission planner, recorder; medians of 12 imports, 2-core box at load 7-8). A
# value the user's environment sets wins.
SINGLE_THREADED_ENV = {"OPENBLAS_NUM_THREADS": "1"}

def plant_binary() -> Path:
    return Path(os.environ.get("AUVSIM_PLANT", REPO / "build" / "plant_mujoco" / "plant_mujoco"))

def bus_logger_binary() -> Path:
    return Path(os.environ.get("AUVSIM_BUS_LOGGER", REPO / "build" / "bus_logger" / "bus_logger"))

def _die_with_parent() -> None:
    """In the child before exec: get SIGTERM if the launcher dies, so no process is orphaned."""
    ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)

@dataclass
class Proc:
    name: str
    argv: list[str]
    log_path: Path
    popen: Optional[subprocess.Popen] = None
    exit_status: Optional[int] = None
    participant: bool = False

    def start(self, env: dict, cpus: Optional[set[int]] = None, batch: bool = False,
              ns: Optional[RunNamespace] = None) -> None:
        """Starts the process, confined to `cpus` when given, and as SCHED_BATCH when `batch`
        (no wake-up preemption: a process that wakes another finishes what it is doing first, so a
        tick's messages go out together and are read together). Its threads inherit both."""
        def before_exec() -> None:
            _die_with_parent()
            if ns is not None:
                ns.enter()  # the run's private bus (a child of ours is single-threaded here)
            if cpus:
                os.sched_setaffinity(0, cpus)
            if batch:
                os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))
        with open(self.log_path, "wb") as log:
            try:
                self.popen = subprocess.Popen(self.argv, stdout=log, stderr=subprocess.STDOUT,
                                              stdin=subprocess.DEVNULL, env=SINGLE_THREADED_ENV | env,
                                              start_new_session=True,
                                              preexec_fn=before_exec)
            except OSError as e:
                raise _Abort(f"cannot start {self.name} ({self.argv[0]}): {e.strerror}; run `make setup` first")

    def poll(self) -> Optional[int]:
        if self.popen is not None and self.exit_status is None:
            self.exit_status = self.popen.poll()
        return self.exit_status

    def stop(self, sig: int = signal.SIGTERM, grace_s: float = 5.0) -> None:
        if self.popen is None or self.poll() is not None:
            return
        self.popen.send_signal(sig)
        try:
            self.exit_status = self.popen.wait(grace_s)
        except subprocess.TimeoutExpired:
            self.popen.kill()
            self.exit_status = self.popen.wait()

    def tail(self, n: int = 15) -> str:
        try:
            return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-n:])
        except OSError:
            return ""

class _Abort(Exception):
    def __init__(self, reason: str, *procs: Proc) -> None:
        super().__init__(reason)
        self.reason = reason
        self.procs = list(procs)  # whose logs tell more
