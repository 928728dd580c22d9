"""Supervision while the run goes: the plant's exit status in words (which participant missed an
ack), our plant's progress from its log (PlantWatch), an external plant followed by its heartbeats,
the mission's end (the planner's done file) and whether the plant honoured end_run (MissionEnd),
and the loops that follow our plant or an external one (Supervision)."""
from __future__ import annotations

import inspect
import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path
from typing import TYPE_CHECKING, Optional

from auv import heartbeat_t, sim_clock_t
from auvbus.participant import LockstepParticipant
from auvsim.launcher.console import _sim_time_text, ended_text, interrupted_text, print_progress
from auvsim.launcher.procs import Proc, _Abort

if TYPE_CHECKING:
    from auvsim.launcher.startup import Handshakes
    from auvsim.launcher.state import RunState

MISSION_END_GRACE_S = 10.0  # wall time a plant gets to end by itself after the mission ended

# The plant's words when a lockstep participant let a tick's ack wait past clock.ack_timeout_s
# (plant_mujoco/src/node/plant_node.cpp, PlantNode::run; exit status kExitParticipantTimeout).
PLANT_ACK_TIMEOUT_STATUS = 3

# kExitDiverged: MuJoCo found NaN, Inf or a huge value in the positions, velocities or accelerations
# and reset its state; the plant's last line says which, when and at which DOF
# (plant_mujoco/src/hull/hull_sim.cpp, HullSim::step).
PLANT_DIVERGED_STATUS = 5

_UNSTABLE_RE = re.compile(r"the simulation became unstable at t = (?P<t>\S+) s \((?P<what>MuJoCo: [^\n]*?)\);")

_ACK_TIMEOUT_RE = re.compile(r"lockstep participant\(s\)\s+(?P<who>.+?)\s+did not answer tick\s+(?P<tick>\d+)"
                             r"\s+within\s+(?P<secs>[0-9.eE+-]+)\s*s")

def plant_exit_reason(status: int, log_text: str) -> tuple[str, list[str]]:
    """The reason of a run whose plant ended with a non-zero status, and the participants it
    names: for an ack timeout (status 3) the one(s) that did not answer and the tick, read from
    the last such line of the plant's log, so the culprit is named rather than the plant; for an
    unstable simulation (status 5) MuJoCo's warning, the simulated time and the DOF, from the
    plant's last line."""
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
        found = list(_UNSTABLE_RE.finditer(log_text))
        if not found:
            return (f"the plant's simulation became unstable: the plant stopped (exit {status}; its log does not "
                    f"say where; see logs/plant.log)"), []
        m = found[-1]
        return (f"the plant's simulation became unstable at t = {m.group('t')} s ({m.group('what')}): the plant "
                f"stopped (exit {status}; see logs/plant.log)"), []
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


class MissionEnd:
    """The mission's end as the planner tells it (its done file), and whether the plant honoured
    end_run after it: read by the supervision while the run goes and by the wrap-up after it."""

    def __init__(self, run: "RunState") -> None:
        self.run = run
        self.end: Optional[dict] = None        # the done file's content, once read
        self.wall = 0.0                        # when the done file was first seen [monotonic s]
        self.signalled = False                 # the plant was sent SIGTERM after the grace period
        self.ignored_text = ""                 # why an external plant counts as not honouring end_run

    def seen(self, plant: Optional[Proc]) -> bool:
        """Whether the planner has written its done file. The file appears whole (the planner
        renames it into place) after the planner published its final status; the planner's ack
        of that tick ends the run (sim_ack_t.end_run), so our plant stops by itself on the next
        tick. Ours is sent SIGTERM if it has not stopped 10 s of wall time after the file appeared
        (or at once in real-time mode, where no ack carries end_run): it publishes a final tick, on
        which every participant ends. An external plant is never signalled (see ignored)."""
        done_file = self.run.done_file
        if done_file is None:
            return False
        if self.end is None:
            try:
                self.end = json.loads(done_file.read_text())
            except (OSError, ValueError):
                return False
            self.wall = time.monotonic()
        if plant is not None and plant.poll() is None and not self.signalled and self.grace_over():
            plant.popen.send_signal(signal.SIGTERM)
            self.signalled = True
        return True

    def ignored(self, last_clock: Optional[sim_clock_t]) -> bool:
        """An external plant after the mission's end (the planner's ack of tick k carried end_run,
        so tick k + 1 must be the final one): True once a SIM_CLOCK of this run stamped after
        tick k + 1 and not final has come (`last_clock`, the last one heard), or, with no clock to
        judge by (real time, tick_on nav), at once. The run then ends at the mission's end: the
        launcher stops its processes, and the outcome says the plant did not honour end_run
        (self.ignored_text)."""
        if self.ignored_text:
            return True
        s = self.run.scenario
        end_utime = int(self.end.get("utime", -1)) if self.end else -1
        period_us = round(s.clock.control_period_s * 1e6)
        clock = last_clock
        if s.clock.mode == "lockstep" and s.processes.tick_on == "sim_clock":
            late = clock is not None and clock.utime > end_utime + period_us and not clock.final_tick
            if not late and not self.grace_over():
                return False
            self.ignored_text = (f"the external plant did not honour end_run: the mission ended at t = "
                                 f"{end_utime * 1e-6:g} s, so its tick at t = {(end_utime + period_us) * 1e-6:g} s "
                                 f"should have been the final one, but it sent "
                                 + (f"t = {clock.utime * 1e-6:g} s" if clock is not None else "no final tick")
                                 + "; the launcher stopped its processes at the mission's end")
        else:
            self.ignored_text = "mission ended (no clock: the launcher stopped its processes)"
        return True

    def grace_over(self) -> bool:
        """The plant has had its time to end the run after the mission ended (none in real time,
        where there are no acks to carry end_run)."""
        grace_s = MISSION_END_GRACE_S if self.run.scenario.clock.mode == "lockstep" else 0.0
        return time.monotonic() - self.wall >= grace_s

    def outcome(self) -> tuple[str, str]:
        if not self.seen(None):
            return "failed", f"the mission did not end within duration_s = {self.run.scenario.duration_s:g} s"
        end = self.end
        if end.get("failed"):
            return "failed", f"mission failed: {end.get('reason', '')}"
        failed = [p["id"] for p in end.get("pois", []) if p.get("failed")]
        if failed:  # the mission went on without them, but did not do what it was for
            return "failed", (f"mission done, but {len(failed)} of {len(end['pois'])} POIs failed "
                              f"({', '.join(map(str, failed))}): {end.get('reason', '')}")
        return "ok", f"mission done: {end.get('reason', '')}"


class Supervision:
    """Follows a running run: our plant (its exit, its progress from its log, the mission's end),
    or an external plant by its heartbeats; the progress line."""

    def __init__(self, run: "RunState", handshakes: "Handshakes", mission: MissionEnd) -> None:
        self.run = run
        self.handshakes = handshakes
        self.mission = mission

    def progress(self, t_sim: float, wall: float, final: bool = False) -> None:
        if not self.run.options.quiet:
            print_progress(t_sim, wall, self.run.scenario.duration_s, final)

    def follow_plant(self, lc, plant: Proc, logger: Proc, participants: list[Proc], wall_start: float) -> None:
        """Our plant runs: until it ends (normally: return; otherwise _Abort naming the culprit),
        a participant or the logger fails, the plant stalls, the wall-time limit or a signal.
        The launcher no longer listens (a socket on the bus costs every process a wake-up per
        message): the plant's progress comes from its log."""
        r = self.run
        last_progress = 0.0
        watch = PlantWatch(plant, r.scenario.clock.ack_timeout_s)
        while True:
            if r.interrupted:
                raise _Abort(interrupted_text(r.interrupted))
            self.handshakes.announce(lc)
            try:
                plant.popen.wait(timeout=0.05 if r.done_file is not None else 0.2)
            except subprocess.TimeoutExpired:
                pass
            if plant.poll() is not None:
                if plant.exit_status != 0:
                    why, culprits = plant_exit_reason(plant.exit_status, plant.tail(40))
                    raise _Abort(why, *[p for p in participants if p.name in culprits], plant)
                return
            self.mission.seen(plant)
            now = time.monotonic()
            for p in participants:
                if p.poll() is not None and p.exit_status != 0:
                    raise _Abort(f"{p.name} {ended_text(p.exit_status)}", p)
            if logger.poll() is not None:
                raise _Abort(f"logger {ended_text(logger.exit_status)}", logger)
            stalled = watch.stalled(now)
            if stalled:
                raise _Abort(stalled, plant)
            if now > r.deadline:
                raise _Abort(r.wall_limit_text())
            if now - last_progress >= 1.0:
                t_sim = _last_progress(plant.log_path)
                if t_sim is not None:
                    self.progress(t_sim, now - wall_start)
                last_progress = now

    def follow_external_plant(self, lc, logger: Proc, participants: list[Proc]) -> bool:
        """The plant is someone else's: follow its heartbeats until our participants have ended on
        its final tick (False), or until it says it is done, its time reaches duration_s while
        the participants tick on navigation, or the mission has ended (True: they must be
        stopped); fail if it goes silent or one of ours fails."""
        r, s, hs = self.run, self.run.scenario, self.handshakes
        silence_s = s.processes.external_timeout_s
        wall_start = time.monotonic()
        last_beat, last_seen, last_progress = time.monotonic(), None, 0.0
        done_since = None
        while True:
            if r.interrupted:
                raise _Abort(interrupted_text(r.interrupted))
            hs.announce(lc)
            lc.handle_timeout(100)
            now = time.monotonic()
            hb = hs.heartbeats.get("plant")
            # Progress: a running plant's time moves; before it runs, any change of its heartbeat
            # (it may be receiving while it waits to start). Acks alone are no progress: a plant
            # waiting for one keeps receiving the others' repeats.
            progress = None if hb is None else (hb.utime, hb.state) if hb.state == heartbeat_t.STATE_RUNNING \
                else (hb.utime, hb.state, hb.messages_received)
            if progress is not None and progress != last_seen:
                last_seen, last_beat = progress, now
            if now - last_beat > silence_s:
                raise _Abort(self.external_plant_stalled(silence_s, now))
            for p in [logger, *participants]:
                if p.poll() is not None and p.exit_status != 0:
                    raise _Abort(f"{p.name} {ended_text(p.exit_status)}", p)
            if participants and all(p.poll() is not None for p in participants):
                return False  # they end on the external plant's final tick
            if hb is not None and hb.state == heartbeat_t.STATE_DONE:
                done_since = done_since or now
                if now - done_since > 5.0:
                    return True
            if s.processes.tick_on == "nav" and max(hs.nav_utime, hb.utime if hb else -1) >= \
                    round(s.duration_s * 1e6):
                # No final tick without a clock: the run ends at duration_s of the plant's time, as
                # soon as an AUV_NAV (or a heartbeat) stamped there is heard.
                return True
            if self.mission.seen(None) and self.mission.ignored(hs.last_clock):
                return True  # the mission ended and the plant did not end the run: stop ours at its end
            if now > r.deadline:
                raise _Abort(r.wall_limit_text())
            if now - last_progress >= 1.0 and hb is not None:
                self.progress(max(hb.utime, 0) * 1e-6, now - wall_start)
                last_progress = now

    def external_plant_stalled(self, silence_s: float, now: float) -> str:
        """Why the external plant counts as stopped: silent, or heartbeats that show no progress
        (a lockstep plant waiting for an ack); with the participants' last times, so a missing
        ack shows as the one that stayed behind."""
        hs = self.handshakes
        hb, heard = hs.heartbeats.get("plant"), hs.heartbeat_wall.get("plant")
        if hb is None or heard is None or now - heard > silence_s:
            what = f"the external plant sent no heartbeat for {silence_s:.0f} s"
        else:
            what = (f"the external plant made no progress for {silence_s:.0f} s: its heartbeats still come, "
                    f"but its time stays at {_sim_time_text(hb.utime)}")
        others = [f"{name} at {_sim_time_text(hs.heartbeats[name].utime)}" for name in self.run.lockstep_participants
                  if name in hs.heartbeats]
        if others:
            what += f" (last heartbeats: {', '.join(others)}; a lockstep plant waits for every participant's SIM_ACK)"
        return what
