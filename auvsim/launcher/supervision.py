"""Supervision while the run goes: the plant's exit status in words (which participant missed an
ack), our plant's progress from its log (PlantWatch), an external plant followed by its heartbeats,
the mission's end (the planner's done file) and whether the plant honoured end_run
(Supervision, a part of Launcher)."""
from __future__ import annotations

import inspect
import json
import os
import re
import signal
import time
from pathlib import Path
from typing import Optional

import lcm

from auv import heartbeat_t
from auvbus.participant import LockstepParticipant
from auvsim.launcher.console import _sim_time_text, ended_text, interrupted_text, print_progress
from auvsim.launcher.procs import Proc, _Abort

MISSION_END_GRACE_S = 10.0  # wall time a plant gets to end by itself after the mission ended

# The plant's words when a lockstep participant let a tick's ack wait past clock.ack_timeout_s
# (plant_mujoco/src/node/plant_node.cpp, PlantNode::run; exit status kExitParticipantTimeout).
PLANT_ACK_TIMEOUT_STATUS = 3

PLANT_DIVERGED_STATUS = 5  # kExitDiverged: MuJoCo found NaN/Inf in the accelerations

_DIVERGED_RE = re.compile(r"plant_mujoco: (?P<what>the simulation diverged[^\n]*)")

_ACK_TIMEOUT_RE = re.compile(r"lockstep participant\(s\)\s+(?P<who>.+?)\s+did not answer tick\s+(?P<tick>\d+)"
                             r"\s+within\s+(?P<secs>[0-9.eE+-]+)\s*s")

def plant_exit_reason(status: int, log_text: str) -> tuple[str, list[str]]:
    """The reason of a run whose plant ended with a non-zero status, and the participants it
    names: for an ack timeout (status 3) the one(s) that did not answer and the tick, read from
    the last such line of the plant's log, so the culprit is named rather than the plant."""
    if status == PLANT_ACK_TIMEOUT_STATUS:
        matches = list(_ACK_TIMEOUT_RE.finditer(log_text))
        if matches:
            m = matches[-1]
            who = [w.strip() for w in m.group("who").split(",") if w.strip()]
            try:
                secs = f"{float(m.group('secs')):g}"
            except ValueError:
                secs = m.group("secs")
            return (f"{', '.join(who)} did not answer tick {m.group('tick')} within {secs} s: "
                    f"the plant stopped the run (exit {status})"), who
        return (f"a lockstep participant did not answer a tick in time: the plant stopped the run "
                f"(exit {status}; its log does not say which participant)"), []
    if status == PLANT_DIVERGED_STATUS:
        found = list(_DIVERGED_RE.finditer(log_text))
        what = found[-1].group("what") if found else "the simulation diverged"
        return f"{what} (the plant stopped: exit {status})", []
    return f"plant {ended_text(status)}", []

# A participant gives up when it has heard no SIM_CLOCK for this long (auvbus.participant,
# LockstepParticipant; the plant sends a waiting tick's clock again every second, so only a plant
# that does not run at all stays silent so long) and exits 3, blaming itself.
PARTICIPANT_PLANT_SILENCE_S = float(inspect.signature(LockstepParticipant.__init__)
                                    .parameters["plant_silence_timeout_s"].default)

# Our plant writes a progress line to its log every wall second, while it ticks and while it waits
# for an ack (plant_mujoco/src/node/plant_node.cpp, maybeHeartbeat). Its log silent for a third of
# the participants' timeout (10 s: ten missed lines) means it is not running; named then, 20 s
# before a participant's own timeout would name the participant instead.
PLANT_STALL_S = PARTICIPANT_PLANT_SILENCE_S / 3

def _process_state(pid: int) -> str:
    """The kernel's one-letter state of a process ('T' stopped, 'R', 'S', ...); '' if unknown."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return ""

class PlantWatch:
    """Progress of our own plant, from its log (the launcher does not listen to the bus while it
    runs, which would cost every process a wake-up per message): the plant is named when its log
    has not grown for PLANT_STALL_S of wall time. Before its first progress line (start-up, the
    wait for the participants' heartbeats, bounded by clock.ack_timeout_s) it gets that bound and
    5 s more, at most just under the participants' timeout."""

    def __init__(self, plant: Proc, ack_timeout_s: float) -> None:
        self.plant = plant
        self.size = -1
        self.changed = time.monotonic()
        self.started = False
        self.startup_s = min(max(PLANT_STALL_S, ack_timeout_s + 5.0), PARTICIPANT_PLANT_SILENCE_S - 5.0)

    def stalled(self, now: float) -> Optional[str]:
        try:
            size = self.plant.log_path.stat().st_size
        except OSError:
            size = self.size
        if size != self.size:
            self.size, self.changed = size, now
            if not self.started:
                self.started = _last_progress(self.plant.log_path) is not None
            return None
        limit = PLANT_STALL_S if self.started else self.startup_s
        if now - self.changed < limit:
            return None
        state = _process_state(self.plant.popen.pid)
        t_sim = _last_progress(self.plant.log_path)
        why = ("its process is stopped (state T: SIGSTOP or a debugger?)" if state in ("T", "t") else
               f"stopped? its process state is {state or 'unknown'}")
        at = f" at t = {t_sim:g} s" if t_sim is not None else " before its first tick"
        return (f"the plant made no progress for {now - self.changed:.0f} s{at} ({why}; it logs a progress line "
                f"every wall second)")

def _last_progress(log_path: Path) -> Optional[float]:
    """Simulation time of the plant's last 'progress' line in its log."""
    try:
        with open(log_path, "rb") as f:
            f.seek(0, os.SEEK_END)
            f.seek(max(0, f.tell() - 2048))
            tail = f.read().decode(errors="replace")
    except OSError:
        return None
    for line in reversed(tail.splitlines()):
        if line.startswith("plant: progress t = "):
            try:
                return float(line.split("=")[1].split()[0])
            except (IndexError, ValueError):
                return None
    return None


class Supervision:
    """Launcher's part that follows a running run: an external plant, the progress line, the
    mission's end."""

    def _supervise_external_plant(self, lc: lcm.LCM, logger: Proc, participants: list[Proc]) -> bool:
        """The plant is someone else's: follow its heartbeats until our participants have ended on
        its final tick (False), or until it says it is done, its time reaches duration_s while
        the participants tick on navigation, or the mission has ended (True: they must be
        stopped); fail if it goes silent or one of ours fails."""
        silence_s = self.s.processes.external_timeout_s
        wall_start = time.monotonic()
        last_beat, last_seen, last_progress = time.monotonic(), None, 0.0
        done_since = None
        while True:
            if self.interrupted:
                raise _Abort(interrupted_text(self.interrupted))
            self._announce(lc)
            lc.handle_timeout(100)
            now = time.monotonic()
            hb = self.heartbeats.get("plant")
            # Progress: a running plant's time moves; before it runs, any change of its heartbeat
            # (it may be receiving while it waits to start). Acks alone are no progress: a plant
            # waiting for one keeps receiving the others' repeats.
            progress = None if hb is None else (hb.utime, hb.state) if hb.state == heartbeat_t.STATE_RUNNING \
                else (hb.utime, hb.state, hb.messages_received)
            if progress is not None and progress != last_seen:
                last_seen, last_beat = progress, now
            if now - last_beat > silence_s:
                raise _Abort(self._external_plant_stalled(silence_s, now))
            for p in [logger, *participants]:
                if p.poll() is not None and p.exit_status != 0:
                    raise _Abort(f"{p.name} {ended_text(p.exit_status)}", p)
            if participants and all(p.poll() is not None for p in participants):
                return False  # they end on the external plant's final tick
            if hb is not None and hb.state == heartbeat_t.STATE_DONE:
                done_since = done_since or now
                if now - done_since > 5.0:
                    return True
            if self.s.processes.tick_on == "nav" and max(self.nav_utime, hb.utime if hb else -1) >= \
                    round(self.s.duration_s * 1e6):
                # No final tick without a clock: the run ends at duration_s of the plant's time, as
                # soon as an AUV_NAV (or a heartbeat) stamped there is heard.
                return True
            if self._mission_end_seen(None) and self._end_run_ignored():
                return True  # the mission ended and the plant did not end the run: stop ours at its end
            if now > self.deadline:
                raise _Abort(self._wall_limit_text())
            if now - last_progress >= 1.0 and hb is not None:
                self._progress(max(hb.utime, 0) * 1e-6, now - wall_start)
                last_progress = now

    def _external_plant_stalled(self, silence_s: float, now: float) -> str:
        """Why the external plant counts as stopped: silent, or heartbeats that show no progress
        (a lockstep plant waiting for an ack); with the participants' last times, so a missing
        ack shows as the one that stayed behind."""
        hb, heard = self.heartbeats.get("plant"), self.heartbeat_wall.get("plant")
        if hb is None or heard is None or now - heard > silence_s:
            what = f"the external plant sent no heartbeat for {silence_s:.0f} s"
        else:
            what = (f"the external plant made no progress for {silence_s:.0f} s: its heartbeats still come, "
                    f"but its time stays at {_sim_time_text(hb.utime)}")
        others = [f"{name} at {_sim_time_text(self.heartbeats[name].utime)}" for name in self.lockstep_participants
                  if name in self.heartbeats]
        if others:
            what += f" (last heartbeats: {', '.join(others)}; a lockstep plant waits for every participant's SIM_ACK)"
        return what

    def _progress(self, t_sim: float, wall: float, final: bool = False) -> None:
        if not self.o.quiet:
            print_progress(t_sim, wall, self.s.duration_s, final)

    def _mission_end_seen(self, plant: Optional[Proc]) -> bool:
        """Whether the planner has written its done file. The file appears whole (the planner
        renames it into place) after the planner published its final status; the planner's ack
        of that tick ends the run (sim_ack_t.end_run), so our plant stops by itself on the next
        tick. Ours is sent SIGTERM if it has not stopped 10 s of wall time after the file appeared
        (or at once in real-time mode, where no ack carries end_run): it publishes a final tick, on
        which every participant ends. An external plant is never signalled (see _end_run_ignored)."""
        if self.done_file is None:
            return False
        if self.mission_end is None:
            try:
                self.mission_end = json.loads(self.done_file.read_text())
            except (OSError, ValueError):
                return False
            self.mission_end_wall = time.monotonic()
        if plant is not None and plant.poll() is None and not self.mission_end_signalled and \
                self._mission_end_grace_over():
            plant.popen.send_signal(signal.SIGTERM)
            self.mission_end_signalled = True
        return True

    def _end_run_ignored(self) -> bool:
        """An external plant after the mission's end (the planner's ack of tick k carried end_run,
        so tick k + 1 must be the final one): True once a SIM_CLOCK of this run stamped after
        tick k + 1 and not final has come, or, with no clock to judge by (real time, tick_on
        nav), at once. The run then ends at the mission's end: the launcher stops its processes,
        and the outcome says the plant did not honour end_run (self.end_run_ignored)."""
        if self.end_run_ignored:
            return True
        end_utime = int(self.mission_end.get("utime", -1)) if self.mission_end else -1
        period_us = round(self.s.clock.control_period_s * 1e6)
        clock = self.last_clock
        if self.s.clock.mode == "lockstep" and self.s.processes.tick_on == "sim_clock":
            late = clock is not None and clock.utime > end_utime + period_us and not clock.final_tick
            if not late and not self._mission_end_grace_over():
                return False
            self.end_run_ignored = (f"the external plant did not honour end_run: the mission ended at t = "
                                    f"{end_utime * 1e-6:g} s, so its tick at t = {(end_utime + period_us) * 1e-6:g} s "
                                    f"should have been the final one, but it sent "
                                    + (f"t = {clock.utime * 1e-6:g} s" if clock is not None else "no final tick")
                                    + "; the launcher stopped its processes at the mission's end")
        else:
            self.end_run_ignored = "mission ended (no clock: the launcher stopped its processes)"
        return True

    def _mission_end_grace_over(self) -> bool:
        """The plant has had its time to end the run after the mission ended (none in real time,
        where there are no acks to carry end_run)."""
        grace_s = MISSION_END_GRACE_S if self.s.clock.mode == "lockstep" else 0.0
        return time.monotonic() - self.mission_end_wall >= grace_s

    def _mission_outcome(self) -> tuple[str, str]:
        if not self._mission_end_seen(None):
            return "failed", f"the mission did not end within duration_s = {self.s.duration_s:g} s"
        end = self.mission_end
        if end.get("failed"):
            return "failed", f"mission failed: {end.get('reason', '')}"
        failed = [p["id"] for p in end.get("pois", []) if p.get("failed")]
        if failed:  # the mission went on without them, but did not do what it was for
            return "failed", (f"mission done, but {len(failed)} of {len(end['pois'])} POIs failed "
                              f"({', '.join(map(str, failed))}): {end.get('reason', '')}")
        return "ok", f"mission done: {end.get('reason', '')}"
