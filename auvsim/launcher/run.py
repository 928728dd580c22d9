"""Launcher: one scenario -> one run folder, stage after stage (auvsim/launcher/__init__.py lists
the stages and their modules): refuse or claim (startup), the run folder (run_folder), the
processes of the table (processes), start them in order and meet them (startup's Handshakes),
supervise (supervision), stop in order, wrap up (wrap_up)."""
from __future__ import annotations

import atexit
import json
import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import IO, Optional

import yaml

from auvbus.channels import AUV_HEARTBEAT, AUV_NAV, DEFAULT_LCM_URL, SIM_CLOCK
from auvbus.runid import RUN_ID_ENV
from auvsim.isolation import IsolationUnavailable, RunNamespace
from auvsim.launcher.console import auvsim_command, ended_text, failure_report, signal_name
from auvsim.launcher.processes import DONE_FILE, RunContext, run_processes
from auvsim.launcher.procs import _Abort
from auvsim.launcher.run_folder import RunOptions, RunResult, input_files, make_run_dir, write_inputs, write_run_json
from auvsim.launcher.startup import (ClaimError, DirectBus, Handshakes, RunRefused, check_run, claim_lockstep_cpu,
                                     wait_for_cpu_claim)
from auvsim.launcher.state import RunState
from auvsim.launcher.supervision import MissionEnd, Supervision
from auvsim.launcher.wrap_up import WrapUp
from auvsim.schema import ResolvedScenario


class SpareNamespace:
    """The next run's namespace agent, for a process that runs scenarios one after another (a
    sweep's worker): from a process's second run on, the agent of its next run is started while a
    run goes, so it is ready when that run begins (a fresh namespace each run all the same: a spare
    is never one a run has used). A single run (`auvsim run`) never gets one. The spare ends with
    the process (atexit; and it dies with its parent)."""

    KEEP_AFTER_RUNS = 2

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._spare: Optional[RunNamespace] = None
        self._runs = 0
        self._atexit = False

    def take(self, url: str) -> Optional[RunNamespace]:
        """The spare agent for `url` (it may still be starting), or None."""
        with self._lock:
            ns, self._spare = self._spare, None
        if ns is not None and (ns.url != url or not ns.alive()):
            ns.close()
            return None
        return ns

    def ready(self, ns: RunNamespace) -> RunNamespace:
        """`ns` once ready; a spare that failed (it dies with the thread that started it) is
        replaced by a new agent, which raises IsolationUnavailable if that fails too."""
        try:
            ns.wait_ready()
            return ns
        except IsolationUnavailable:
            if ns.ready or self._runs < self.KEEP_AFTER_RUNS:
                raise
            return RunNamespace(ns.url)

    def ran(self) -> None:
        """A run with a namespace of its own has ended."""
        with self._lock:
            self._runs += 1

    def prepare(self, url: str) -> None:
        """A run is under way (its processes have met): from a process's second run on, the next
        run's agent starts now, while this run goes, so it is ready when the next run begins."""
        with self._lock:
            if self._runs + 1 < self.KEEP_AFTER_RUNS or self._spare is not None:
                return
            try:
                self._spare = RunNamespace(url, wait=False)
            except OSError:
                return  # no spare: the next run starts its own agent (and says why if it cannot)
            if not self._atexit:
                atexit.register(self.close)
                self._atexit = True

    def offer(self, ns: RunNamespace) -> None:
        """`ns` (an agent started early by a caller that knows a run is coming: `auvsim run`
        starts it while it validates the scenario) is the next run's."""
        with self._lock:
            old, self._spare = self._spare, ns
            if not self._atexit:
                atexit.register(self.close)
                self._atexit = True
        if old is not None:
            old.close()

    def close(self) -> None:
        with self._lock:
            ns, self._spare = self._spare, None
        if ns is not None:
            ns.close()


_SPARE = SpareNamespace()


def offer_namespace(ns: RunNamespace) -> None:
    """The next run of this process takes `ns`, an agent started early (SpareNamespace.offer)."""
    _SPARE.offer(ns)


def close_spare_namespace() -> None:
    """Ends the agent kept for a next run, if any (a run that was refused did not take it)."""
    _SPARE.close()


class Launcher:
    """One run of one scenario (run) or the wrap-up of a run folder (for_folder, finish_folder):
    the run context (RunState) and the stages that share it, run in order."""

    def __init__(self, resolved: ResolvedScenario, options: RunOptions) -> None:
        self.r = resolved
        self.s = resolved.scenario
        self.o = options
        self.state = RunState(resolved, options)
        self.handshakes = Handshakes(self.state)
        self.mission = MissionEnd(self.state)
        self.supervision = Supervision(self.state, self.handshakes, self.mission)
        self.wrap = WrapUp(self.state, self.mission, self.handshakes)
        self.spawn_viewer = options.spawn_viewer  # run(): off where no viewer can open
        self.ns: Optional[RunNamespace] = None     # the run's private namespaces (None with --lcm-url)

    @property
    def run_id(self) -> int:
        return self.state.run_id

    @classmethod
    def for_folder(cls, run_dir: Path, options: RunOptions) -> "Launcher":
        """A launcher for a run folder whose launcher did not finish it (killed, say): the resolved
        scenario kept in the folder, its run id, its mission's end (if the planner wrote one)."""
        from auvsim.schema import Scenario, Thruster, Vehicle
        try:
            d = yaml.safe_load((run_dir / "scenario.resolved.yaml").read_text())
            resolved = ResolvedScenario(path=Path(d["source"]["scenario_file"]),
                                        scenario=Scenario.model_validate(d["scenario"]),
                                        vehicle_path=Path(d["source"]["vehicle_file"]),
                                        vehicle=Vehicle.model_validate(d["vehicle"]),
                                        thrusters=[Thruster.model_validate(t) for t in d["thrusters_resolved"]])
        except (OSError, ValueError, KeyError, TypeError, yaml.YAMLError) as e:
            raise RunRefused(f"{run_dir}: not a run folder auvsim can finish: its scenario.resolved.yaml "
                             f"cannot be read ({e})") from None
        self = cls(resolved, options)
        self.wrap = WrapUp(self.state, self.mission)  # nothing was heard on a bus
        self.wrap.finishing = True
        try:
            info = json.loads((run_dir / "run.json").read_text())
            self.state.run_id = int(info["run_id"])
        except (OSError, ValueError, KeyError, TypeError):
            self.state.run_id = 0  # a folder of a launcher before run.json: the log's own id is used
        if self.s.processes.references == "mission_planner":
            self.state.done_file = run_dir / DONE_FILE
            self.mission.seen(None)
        return self

    def finish_folder(self, run_dir: Path, plot: bool = True) -> RunResult:
        """metrics.json (then the plot and the recording) of a run folder, from its log."""
        return self.wrap.finish_folder(run_dir, plot)

    # ------------------------------------------------------------------ main
    def run(self) -> RunResult:
        """Runs the scenario; RunRefused (nothing started) when check_run finds a problem."""
        st = self.state
        problem = check_run(self.r, self.o)
        if problem:
            raise RunRefused(problem)
        batch = self.s.clock.mode == "lockstep"  # a lockstep run is a batch computation (see Proc.start)
        try:
            cpus, cpu_claim = self._claim_cpu() if batch else (None, None)
            loop_cpus: Optional[set[int]] = None
            if self.s.processes.plant == "internal" and not batch and self.s.clock.keep_cpu_awake:
                loop_cpus, cpu_claim = claim_lockstep_cpu("one")
        except ClaimError as e:
            raise RunRefused(str(e)) from None
        st.cpus = cpus
        st.deadline = time.monotonic() + self.o.wall_timeout_s  # the whole command from here, wrap-up included
        if self.o.started_file is not None:
            try:
                self.o.started_file.touch()
            except OSError:
                pass
        # The bus: a private namespace made for the run's children (never this process: the
        # caller stays where it is), or the network the user asked to join. Before the run folder,
        # so a refusal leaves nothing behind.
        # The namespace agent starts while the run folder's inputs are made.
        ns: Optional[RunNamespace] = None
        try:
            if self.o.lcm_url:
                url, how = self.o.lcm_url, "joined an existing LCM network"
                bus = DirectBus(url)
                files = input_files(self.r)
            else:
                ns = _SPARE.take(DEFAULT_LCM_URL) or RunNamespace(DEFAULT_LCM_URL, wait=False)
                try:
                    files = input_files(self.r)
                    ns = _SPARE.ready(ns)
                except BaseException:
                    ns.close()
                    raise
                url, how, bus = ns.url, ns.how, ns
        except IsolationUnavailable as e:
            if cpu_claim is not None:
                cpu_claim.close()
            raise RunRefused(f"cannot isolate the run's bus: {e}") from None
        except BaseException:
            if cpu_claim is not None:
                cpu_claim.close()
            raise
        try:
            run_dir = make_run_dir(self.o.runs_dir, self.s.name)
        except OSError as e:
            if cpu_claim is not None:
                cpu_claim.close()
            bus.close()
            raise RunRefused(f"--runs-dir {self.o.runs_dir}: cannot create the run folder: {e}") from None
        try:
            return self._run(run_dir, files, bus, ns, url, how, cpus, cpu_claim, loop_cpus)
        finally:
            if cpu_claim is not None:
                cpu_claim.close()  # the CPU is free for the next run
            bus.close()
            if ns is not None:
                _SPARE.ran()

    def _claim_cpu(self) -> tuple[Optional[set[int]], Optional[IO]]:
        """A lockstep run's CPU claim (claim_lockstep_cpu); with RunOptions.claim_wait_s, the wait for
        a free CPU (a signal or the stop file cancels it: RunCancelled), its length in cpu_wait_s."""
        setting = self.s.clock.lockstep_cpus
        if self.o.claim_wait_s is None:
            return claim_lockstep_cpu(setting)
        st, stop_file = self.state, self.o.stop_file

        def stop() -> Optional[str]:
            if st.interrupted:
                return f"interrupted ({st.interrupted})"
            return "cancelled" if stop_file is not None and stop_file.exists() else None

        handlers = threading.current_thread() is threading.main_thread()
        if handlers:
            old = {sig: signal.signal(sig, self._on_signal) for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
        try:
            cpus, claim, st.cpu_wait_s = wait_for_cpu_claim(setting, self.o.claim_wait_s, stop)
        finally:
            if handlers:
                for sig, handler in old.items():
                    signal.signal(sig, handler)
        return cpus, claim

    def _run(self, run_dir: Path, files: dict[str, str], lc, ns: Optional[RunNamespace], url: str, how: str,
             cpus: Optional[set[int]], cpu_claim: Optional[IO], loop_cpus: Optional[set[int]]) -> RunResult:
        batch = self.s.clock.mode == "lockstep"
        st, hs = self.state, self.handshakes
        write_inputs(run_dir, self.r, files)
        self.spawn_viewer = self.o.spawn_viewer
        if self.o.spawn_viewer and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            # The viewer would die at once: warn, and record to the file only.
            print(f"auvsim: warning: --spawn-viewer, but neither DISPLAY nor WAYLAND_DISPLAY is set, so no viewer "
                  f"can open here; the run goes on with the live recorder, which writes "
                  f"{run_dir / 'recording.rrd'} (watch it afterwards: {auvsim_command()} view {run_dir} --web)",
                  file=sys.stderr)
            self.spawn_viewer = False
        self.ns = ns
        self.state.bus_info = {"url": url, "isolation": how}
        env = dict(os.environ, LCM_DEFAULT_URL=url, PYTHONUNBUFFERED="1", **{RUN_ID_ENV: str(self.state.run_id)})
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
        lc.subscribe(self.o.channel_prefix + AUV_HEARTBEAT, hs.on_heartbeat)
        if self.s.processes.plant == "external":
            lc.subscribe(self.o.channel_prefix + SIM_CLOCK, hs.on_clock)
            if self.s.processes.tick_on == "nav":  # the run's time is the navigation's
                lc.subscribe(self.o.channel_prefix + AUV_NAV, hs.on_nav)
        logger, participants, plant, st.lockstep_participants = run_processes(
            RunContext(self.s, run_dir, self.o.recorder, self.spawn_viewer), url, self.o.channel_prefix)
        if any(p.name == "mission_planner" for p in participants):
            st.done_file = run_dir / DONE_FILE
        if not self.o.quiet and st.lockstep_participants:
            print(f"  lockstep participants: {', '.join(st.lockstep_participants)}", file=sys.stderr)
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
        write_run_json(run_dir, self.state.run_id, self.r.path)
        hs.announce(lc)  # before any process starts: a plant of one's own may be waiting for it
        try:
            st.procs = [logger]
            logger.start(env, cpus, batch, self.ns)
            self.wrap.warm(run_dir)  # the plot's and the recording's imports, while the run's processes start
            # The logger records once it has subscribed, which it has before its first heartbeat; it
            # writes the file in chunks (every 0.1 s), so a probe in the file is the slower sign.
            probe = self.o.channel_prefix + "AUVSIM_LOGGER_PROBE"
            log_file = run_dir / "bus.lcmlog"
            hs.wait(lc, lambda: logger.name in hs.heartbeats or (log_file.exists() and log_file.stat().st_size > 0),
                    10.0, "the bus logger to record", tick=lambda: lc.publish(probe, b"probe"))
            hs.announce(lc, period_s=0.0)  # once more, now that the log records it
            for p in participants:
                st.procs.append(p)
                p.start(env, cpus, batch, self.ns)
            hs.wait(lc, lambda: all(p.name in hs.heartbeats for p in participants), 30.0,
                    "the heartbeats of " + (", ".join(p.name for p in participants) or "no one"))
            external = self.s.processes.external_roles()
            if external:
                if not self.o.quiet:
                    print(f"  waiting for the external {', '.join(external)} (AUV_HEARTBEAT with that name)",
                          file=sys.stderr)
                local = "ttl=0" in url or "ttl=" not in url  # LCM's default TTL is 0 as well
                hs.wait(lc, lambda: all(n in hs.heartbeats for n in external),
                        self.s.processes.external_timeout_s,
                        "the heartbeat of the external " + ", ".join(external) + " (see README: external roles"
                        + ("; the URL's ttl=0 keeps the bus on this host: another host needs ttl=1" if local else "")
                        + ")")
            if plant is not None:
                st.procs.append(plant)
                plant.start(env, cpus, batch, self.ns)
            if ns is not None:
                _SPARE.prepare(url)  # a process running scenarios one after another: the next run's agent
            wall_start = time.monotonic()
            if plant is None and self.supervision.follow_external_plant(lc, logger, participants):
                # No final tick will come (no clock, or the plant did not end the run): stop them.
                for p in participants:
                    p.stop(signal.SIGTERM)
            # Stop listening: a socket on the bus costs every process a wake-up per message.
            lc.stop_listening()
            if plant is not None:
                self.supervision.follow_plant(lc, plant, logger, participants, wall_start)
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
            if st.done_file is not None:
                status, reason = self.mission.outcome()
                if self.mission.ignored_text and self.s.clock.mode == "lockstep" and \
                        self.s.processes.tick_on == "sim_clock":
                    status, reason = "failed", f"{self.mission.ignored_text} ({reason})"
        except _Abort as e:
            status, reason, failed = "failed", e.reason, e.procs
        finally:
            # The wrap-up from here on: a signal no longer stops the run, it skips the plot and
            # the recording (see _on_signal), and only once metrics.json is written. One that came
            # after the plant had ended, while the participants ended, did not stop the run either:
            # it counts as the first signal of the wrap-up.
            self.wrap.phase = "metrics"
            if st.interrupted and status == "ok" and self.wrap.skip_signal is None:
                self.wrap.skip_signal = st.interrupted
            wall_time = time.monotonic() - wall_start
            hs.announcing = False  # the run has ended: no more AUVSIM_RUN
            # The plant first: on SIGTERM it publishes a final tick, on which the participants end
            # by themselves; whoever is still there after a grace period is stopped; the logger last.
            if plant is not None:
                plant.stop(signal.SIGTERM)
            grace_end = time.monotonic() + 3.0
            while any(p.poll() is None for p in participants) and time.monotonic() < grace_end:
                time.sleep(0.02)
            for p in reversed(st.procs):
                if p is not logger:
                    p.stop(signal.SIGTERM)
            logger.stop(signal.SIGINT)
            if cpu_claim is not None:
                cpu_claim.close()  # the CPU is free for the next run
            lc.close()  # the namespace agent ends with the run's processes

        try:
            if failed and not self.o.quiet:
                print(failure_report(reason, failed), file=sys.stderr)
            metrics = self.wrap.finish(run_dir, status, reason, wall_time, self.o.plots)
        finally:
            self.wrap.phase = "done"
            if handlers:
                signal.signal(signal.SIGINT, old_int)
                signal.signal(signal.SIGTERM, old_term)
                signal.signal(signal.SIGHUP, old_hup)
        return RunResult(run_dir, metrics.get("status", status), metrics.get("reason", reason), metrics)

    def _on_signal(self, sig, _frm) -> None:
        """SIGINT / SIGTERM / SIGHUP. While the run goes: stop it (the loops check the run's
        `interrupted`). In the wrap-up: WrapUp.on_signal (the first one skips what is left after
        metrics.json)."""
        name = signal_name(sig)
        if not self.wrap.phase:
            self.state.interrupted = self.state.interrupted or name
            return
        self.wrap.on_signal(name)
