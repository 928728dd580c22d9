"""Launcher: one scenario -> one run folder, stage after stage (auvsim/launcher/__init__.py lists
the stages and their modules): refuse or claim (startup), the run folder (run_folder), the
processes of the table (processes), start them in order and meet them (startup's Handshakes),
supervise (supervision), stop in order, wrap up (wrap_up)."""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import IO, Optional

from auv import heartbeat_t, sim_clock_t
from auvbus.channels import AUV_HEARTBEAT, AUV_NAV, DEFAULT_LCM_URL, SIM_CLOCK
from auvbus.runid import RUN_ID_ENV
from auvsim.isolation import IsolationUnavailable, RunNamespace
from auvsim.launcher.console import ended_text, failure_report, interrupted_text, signal_name
from auvsim.launcher.processes import DONE_FILE, RunContext, run_processes
from auvsim.launcher.procs import Proc, _Abort
from auvsim.launcher.run_folder import RunOptions, RunResult, make_run_dir, write_inputs, write_run_json
from auvsim.launcher.startup import ClaimError, DirectBus, Handshakes, RunRefused, check_run, claim_lockstep_cpu, new_run_id
from auvsim.launcher.supervision import PlantWatch, Supervision, _last_progress, plant_exit_reason
from auvsim.launcher.wrap_up import WrapUp, _SkipRest
from auvsim.schema import ResolvedScenario


class Launcher(Handshakes, Supervision, WrapUp):
    """One run of one scenario (run) or the wrap-up of a run folder (for_folder, finish_folder)."""

    def __init__(self, resolved: ResolvedScenario, options: RunOptions) -> None:
        self.r = resolved
        self.s = resolved.scenario
        self.o = options
        self.procs: list[Proc] = []
        self.cpus: Optional[set[int]] = None  # lockstep: the CPUs the processes are confined to
        self.interrupted: Optional[str] = None  # the signal that stopped the run ('SIGINT', 'SIGTERM')
        self.spawn_viewer = options.spawn_viewer  # run(): off where no viewer can open
        self.wrap_up = ""                         # "" running; "metrics", "extras", "done": after the run
        self.deadline = math.inf                  # --wall-timeout-s from the command's start [monotonic s]
        self.computing = False                    # in compute_metrics: the wall-time limit interrupts it
        self.finishing = False                    # `auvsim finish`: no live run, only its folder
        self.skip_signal: Optional[str] = None    # the signal that cut the wrap-up short
        self.ns: Optional[RunNamespace] = None     # the run's private namespaces (None with --lcm-url)
        self.bus_info: dict = {}
        self.run_id = new_run_id()             # this run's nonce (README: External roles, the run id)
        self.last_announce = -math.inf         # when AUVSIM_RUN was last published [monotonic s]
        self.announcing = True                 # until the run's processes have been stopped
        self.last_clock: Optional[sim_clock_t] = None  # an external plant's last SIM_CLOCK of this run
        self.foreign_clocks = 0                # SIM_CLOCKs of another run id heard (external plant)
        self.end_run_ignored = ""              # why an external plant counts as not honouring end_run
        self.nav_utime = -1                    # tick_on nav: the newest AUV_NAV utime heard [us]
        self.heartbeats: dict[str, heartbeat_t] = {}
        self.heartbeat_wall: dict[str, float] = {}  # monotonic time each name was last heard
        self.lockstep_participants: list[str] = []  # whom the plant waits for (SIM_ACK names)
        self.done_file: Optional[Path] = None  # the planner writes it when the mission has ended
        self.mission_end_wall = 0.0            # when the done file was first seen [monotonic s]
        self.mission_end_signalled = False     # the plant was sent SIGTERM after the grace period
        self.mission_end: Optional[dict] = None

    # ------------------------------------------------------------------ main
    def run(self) -> RunResult:
        """Runs the scenario; RunRefused (nothing started) when check_run finds a problem."""
        self.deadline = time.monotonic() + self.o.wall_timeout_s  # the whole command, wrap-up included
        problem = check_run(self.r, self.o)
        if problem:
            raise RunRefused(problem)
        batch = self.s.clock.mode == "lockstep"  # a lockstep run is a batch computation (see Proc.start)
        try:
            cpus, cpu_claim = claim_lockstep_cpu(self.s.clock.lockstep_cpus) if batch else (None, None)
            loop_cpus: Optional[set[int]] = None
            if self.s.processes.plant == "internal" and not batch and self.s.clock.keep_cpu_awake:
                loop_cpus, cpu_claim = claim_lockstep_cpu("one")
        except ClaimError as e:
            raise RunRefused(str(e)) from None
        self.cpus = cpus
        # The bus: a private namespace made for the run's children (never this process: the
        # caller stays where it is), or the network the user asked to join. Before the run folder,
        # so a refusal leaves nothing behind.
        ns: Optional[RunNamespace] = None
        try:
            if self.o.lcm_url:
                url, how = self.o.lcm_url, "joined an existing LCM network"
                bus = DirectBus(url)
            else:
                ns = RunNamespace(DEFAULT_LCM_URL)
                url, how, bus = ns.url, ns.how, ns
        except IsolationUnavailable as e:
            if cpu_claim is not None:
                cpu_claim.close()
            raise RunRefused(f"cannot isolate the run's bus: {e}") from None
        try:
            run_dir = make_run_dir(self.o.runs_dir, self.s.name)
        except OSError as e:
            if cpu_claim is not None:
                cpu_claim.close()
            bus.close()
            raise RunRefused(f"--runs-dir {self.o.runs_dir}: cannot create the run folder: {e}") from None
        try:
            return self._run(run_dir, bus, ns, url, how, cpus, cpu_claim, loop_cpus)
        finally:
            if cpu_claim is not None:
                cpu_claim.close()  # the CPU is free for the next run
            bus.close()

    def _run(self, run_dir: Path, lc, ns: Optional[RunNamespace], url: str, how: str, cpus: Optional[set[int]],
             cpu_claim: Optional[IO], loop_cpus: Optional[set[int]]) -> RunResult:
        batch = self.s.clock.mode == "lockstep"
        write_inputs(run_dir, self.r)
        self.spawn_viewer = self.o.spawn_viewer
        if self.o.spawn_viewer and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            # The viewer would die at once: warn, and record to the file only.
            print(f"auvsim: warning: --spawn-viewer, but neither DISPLAY nor WAYLAND_DISPLAY is set, so no viewer "
                  f"can open here; the run goes on with the live recorder, which writes "
                  f"{run_dir / 'recording.rrd'} (open it where there is a display: rerun FILE)", file=sys.stderr)
            self.spawn_viewer = False
        self.ns = ns
        self.bus_info = {"url": url, "isolation": how}
        env = dict(os.environ, LCM_DEFAULT_URL=url, PYTHONUNBUFFERED="1", **{RUN_ID_ENV: str(self.run_id)})
        if not self.o.quiet:
            print(f"auvsim: run {self.s.name} -> {run_dir}\n  bus: {url} ({how})", file=sys.stderr)
            if self.o.lcm_url and url.startswith("udpm://") and "recv_buf_size" not in url:
                print(f"  warning: the URL sets no recv_buf_size, so each socket gets the kernel's default "
                      f"receive buffer and a busy run can lose datagrams; ours is {DEFAULT_LCM_URL}",
                      file=sys.stderr)

        handlers = threading.current_thread() is threading.main_thread()  # signal handlers: main thread only
        if handlers:
            old_int = signal.signal(signal.SIGINT, self._on_signal)
            old_term = signal.signal(signal.SIGTERM, self._on_signal)
            old_hup = signal.signal(signal.SIGHUP, self._on_signal)  # a closed terminal: as SIGTERM
        lc.subscribe(self.o.channel_prefix + AUV_HEARTBEAT, self._on_heartbeat)
        if self.s.processes.plant == "external":
            lc.subscribe(self.o.channel_prefix + SIM_CLOCK, self._on_clock)
            if self.s.processes.tick_on == "nav":  # the run's time is the navigation's
                lc.subscribe(self.o.channel_prefix + AUV_NAV, self._on_nav)
        logger, participants, plant, self.lockstep_participants = run_processes(
            RunContext(self.s, run_dir, self.o.recorder, self.spawn_viewer), url, self.o.channel_prefix)
        if any(p.name == "mission_planner" for p in participants):
            self.done_file = run_dir / DONE_FILE
        if not self.o.quiet and self.lockstep_participants:
            print(f"  lockstep participants: {', '.join(self.lockstep_participants)}", file=sys.stderr)
        if plant is not None and not batch and self.s.clock.keep_cpu_awake:
            # Real time: the CPU the plant pins its tick loop to and keeps awake, not another run's.
            plant.argv += ["--loop-cpu", str(min(loop_cpus)) if loop_cpus else "none"]
            if not loop_cpus and not self.o.quiet:
                print("  real time: every CPU is claimed by another run, so the tick loop is not pinned",
                      file=sys.stderr)
        if not self.o.quiet and batch and self.s.clock.lockstep_cpus == "one":
            print(f"  lockstep on CPU {', '.join(map(str, sorted(cpus)))}" if cpus else
                  "  lockstep on any CPU (every CPU is taken by another run)", file=sys.stderr)
        status, reason, failed = "ok", "", []
        wall_start = time.monotonic()
        write_run_json(run_dir, self.run_id, self.r.path)
        self._announce(lc)  # before any process starts: a plant of one's own may be waiting for it
        try:
            self.procs = [logger]
            logger.start(env, cpus, batch, self.ns)
            probe = self.o.channel_prefix + "AUVSIM_LOGGER_PROBE"
            log_file = run_dir / "bus.lcmlog"
            self._wait(lc, lambda: log_file.exists() and log_file.stat().st_size > 0, 10.0, "the bus logger to record",
                       tick=lambda: lc.publish(probe, b"probe"))
            self._announce(lc, period_s=0.0)  # once more, now that the log records it
            for p in participants:
                self.procs.append(p)
                p.start(env, cpus, batch, self.ns)
            self._wait(lc, lambda: all(p.name in self.heartbeats for p in participants), 30.0,
                       "the heartbeats of " + (", ".join(p.name for p in participants) or "no one"))
            external = self.s.processes.external_roles()
            if external:
                if not self.o.quiet:
                    print(f"  waiting for the external {', '.join(external)} (AUV_HEARTBEAT with that name)",
                          file=sys.stderr)
                local = "ttl=0" in url or "ttl=" not in url  # LCM's default TTL is 0 as well
                self._wait(lc, lambda: all(n in self.heartbeats for n in external),
                           self.s.processes.external_timeout_s,
                           "the heartbeat of the external " + ", ".join(external) + " (see README: external roles"
                           + ("; the URL's ttl=0 keeps the bus on this host: another host needs ttl=1" if local else "")
                           + ")")
            if plant is not None:
                self.procs.append(plant)
                plant.start(env, cpus, batch, self.ns)
            wall_start = time.monotonic()
            if plant is None and self._supervise_external_plant(lc, logger, participants):
                # No final tick will come (no clock, or the plant did not end the run): stop them.
                for p in participants:
                    p.stop(signal.SIGTERM)
            # Stop listening: a socket on the bus costs every process a wake-up per message.
            lc.stop_listening()
            last_progress = 0.0
            watch = PlantWatch(plant, self.s.clock.ack_timeout_s) if plant is not None else None
            while plant is not None:
                if self.interrupted:
                    raise _Abort(interrupted_text(self.interrupted))
                self._announce(lc)
                try:
                    plant.popen.wait(timeout=0.05 if self.done_file is not None else 0.2)
                except subprocess.TimeoutExpired:
                    pass
                if plant.poll() is not None:
                    if plant.exit_status != 0:
                        why, culprits = plant_exit_reason(plant.exit_status, plant.tail(40))
                        raise _Abort(why, *[p for p in participants if p.name in culprits], plant)
                    break
                self._mission_end_seen(plant)
                now = time.monotonic()
                for p in participants:
                    if p.poll() is not None and p.exit_status != 0:
                        raise _Abort(f"{p.name} {ended_text(p.exit_status)}", p)
                if logger.poll() is not None:
                    raise _Abort(f"logger {ended_text(logger.exit_status)}", logger)
                stalled = watch.stalled(now)
                if stalled:
                    raise _Abort(stalled, plant)
                if now > self.deadline:
                    raise _Abort(self._wall_limit_text())
                if now - last_progress >= 1.0:
                    t_sim = _last_progress(plant.log_path)
                    if t_sim is not None:
                        self._progress(t_sim, now - wall_start)
                    last_progress = now
            # The plant finished: participants end on the final tick by themselves.
            deadline = time.monotonic() + 10.0
            while any(p.poll() is None for p in participants) and time.monotonic() < deadline:
                time.sleep(0.02)
            for p in participants:
                if p.poll() is None:
                    p.stop()
                    raise _Abort(f"{p.name} did not exit after the final tick", p)
                if p.exit_status != 0:
                    raise _Abort(f"{p.name} {ended_text(p.exit_status)}", p)
            if self.done_file is not None:
                status, reason = self._mission_outcome()
                if self.end_run_ignored and self.s.clock.mode == "lockstep" and \
                        self.s.processes.tick_on == "sim_clock":
                    status, reason = "failed", f"{self.end_run_ignored} ({reason})"
        except _Abort as e:
            status, reason, failed = "failed", e.reason, e.procs
        finally:
            # The wrap-up from here on: a signal no longer stops the run, it skips the plot and
            # the recording (see _on_signal), and only once metrics.json is written. One that came
            # after the plant had ended, while the participants ended, did not stop the run either:
            # it counts as the first signal of the wrap-up.
            self.wrap_up = "metrics"
            if self.interrupted and status == "ok" and self.skip_signal is None:
                self.skip_signal = self.interrupted
            wall_time = time.monotonic() - wall_start
            self.announcing = False  # the run has ended: no more AUVSIM_RUN
            # The plant first: on SIGTERM it publishes a final tick, on which the participants end
            # by themselves; whoever is still there after a grace period is stopped; the logger last.
            if plant is not None:
                plant.stop(signal.SIGTERM)
            grace_end = time.monotonic() + 3.0
            while any(p.poll() is None for p in participants) and time.monotonic() < grace_end:
                time.sleep(0.02)
            for p in reversed(self.procs):
                if p is not logger:
                    p.stop(signal.SIGTERM)
            logger.stop(signal.SIGINT)
            if cpu_claim is not None:
                cpu_claim.close()  # the CPU is free for the next run
            lc.close()  # the namespace agent ends with the run's processes

        try:
            if failed and not self.o.quiet:
                print(failure_report(reason, failed), file=sys.stderr)
            metrics = self._finish(run_dir, status, reason, wall_time, self.o.plots)
        finally:
            self.wrap_up = "done"
            if handlers:
                signal.signal(signal.SIGINT, old_int)
                signal.signal(signal.SIGTERM, old_term)
                signal.signal(signal.SIGHUP, old_hup)
        return RunResult(run_dir, metrics.get("status", status), metrics.get("reason", reason), metrics)

    def _on_signal(self, sig, _frm) -> None:
        """SIGINT / SIGTERM. While the run goes: stop it (the loops check self.interrupted).
        In the wrap-up: the first one skips what is left after metrics.json: deferred while the
        metrics are computed and written, at once (_SkipRest) in the plot and the recording."""
        name = signal_name(sig)
        if not self.wrap_up:
            self.interrupted = self.interrupted or name
            return
        if self.wrap_up == "done" or self.skip_signal is not None:
            return
        self.skip_signal = name
        if not self.o.quiet:  # os.write: no re-entry into sys.stderr's buffer from a handler
            os.write(2, (f"\nauvsim: {name}: " + ("skipping the rest of the wrap-up (metrics.json is written)"
                                                  if self.wrap_up == "extras" else
                                                  "writing metrics.json first, then skipping the plot and the "
                                                  "recording") + "\n").encode())
        if self.wrap_up == "extras":
            raise _SkipRest(name)
