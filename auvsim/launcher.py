"""`auvsim run`: one scenario -> one run folder (SPEC sec. 5).

Order of events: validate (nothing starts on error) -> run folder with the resolved inputs ->
isolate the bus -> start the bus logger and wait until it records -> start the lockstep
participants and wait for their heartbeats -> start the plant -> supervise until the plant
finishes, a process fails, the wall-time limit or Ctrl-C -> stop everything in order (the logger
last, so the log is complete and closed) -> metrics.json and the summary plot.
"""
from __future__ import annotations

import ctypes
import fcntl
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import IO, Optional

import lcm
import yaml

from auv import heartbeat_t
from auvsim import bus as busdef
from auvsim.isolation import isolate
from auvsim.metrics import compute_metrics
from auvsim.plots import summary_plot
from auvsim.schema import ResolvedScenario

REPO = Path(__file__).resolve().parents[1]
PR_SET_PDEATHSIG = 1
MISSION_END_GRACE_S = 10.0  # wall time a plant gets to end by itself after the mission ended


def plant_binary() -> Path:
    return Path(os.environ.get("AUVSIM_PLANT", REPO / "build" / "plant_mujoco" / "plant_mujoco"))


def bus_logger_binary() -> Path:
    return Path(os.environ.get("AUVSIM_BUS_LOGGER", REPO / "build" / "bus_logger" / "bus_logger"))


def _die_with_parent() -> None:
    """In the child before exec: get SIGTERM if the launcher dies, so no process is orphaned."""
    ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def cpu_claim_path(cpu: int) -> Path:
    """The file whose flock claims a CPU for one lockstep run."""
    return Path(tempfile.gettempdir()) / f"auvsim-lockstep-cpu{cpu}.lock"


def claim_lockstep_cpu(setting: str) -> tuple[Optional[set[int]], Optional[IO]]:
    """The CPUs a lockstep run's processes are confined to, and the claim to hold while it runs.
    'one': the highest-numbered CPU this process may use (away from CPU 0, which serves most
    interrupts) that no other run on the machine has claimed (an flock on a file per CPU in the
    temporary directory, released when the holder exits), so runs side by side get a CPU each;
    None (no confinement) for 'any', on a single CPU, or when every CPU is claimed."""
    allowed = os.sched_getaffinity(0)
    if setting != "one" or len(allowed) < 2:
        return None, None
    for cpu in sorted(allowed, reverse=True):
        try:
            claim = open(cpu_claim_path(cpu), "a")
        except OSError:
            continue  # e.g. another user's claim file: not ours to take
        try:
            fcntl.flock(claim, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            claim.close()
            continue
        return {cpu}, claim
    return None, None


@dataclass
class Proc:
    name: str
    argv: list[str]
    log_path: Path
    popen: Optional[subprocess.Popen] = None
    exit_status: Optional[int] = None
    participant: bool = False

    def start(self, env: dict, cpus: Optional[set[int]] = None, batch: bool = False) -> None:
        """Starts the process, confined to `cpus` when given, and as SCHED_BATCH when `batch`
        (no wake-up preemption: a process that wakes another finishes what it is doing first, so a
        tick's messages go out together and are read together). Its threads inherit both."""
        def before_exec() -> None:
            _die_with_parent()
            if cpus:
                os.sched_setaffinity(0, cpus)
            if batch:
                os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))
        with open(self.log_path, "wb") as log:
            try:
                self.popen = subprocess.Popen(self.argv, stdout=log, stderr=subprocess.STDOUT,
                                              stdin=subprocess.DEVNULL, env=env, start_new_session=True,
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


@dataclass
class RunOptions:
    runs_dir: Path = Path("runs")
    lcm_url: Optional[str] = None        # join an existing network instead of isolating
    channel_prefix: str = ""
    wall_timeout_s: float = 3600.0
    quiet: bool = False
    recorder: str = "after"    # after: recording built from the log; live: recorder is a lockstep participant; none
    spawn_viewer: bool = False  # live recorder also streams to a Rerun viewer it spawns (127.0.0.1)


@dataclass
class RunResult:
    run_dir: Path
    status: str
    reason: str
    metrics: dict = field(default_factory=dict)


class Launcher:
    def __init__(self, resolved: ResolvedScenario, options: RunOptions) -> None:
        self.r = resolved
        self.s = resolved.scenario
        self.o = options
        self.procs: list[Proc] = []
        self.cpus: Optional[set[int]] = None  # lockstep: the CPUs the processes are confined to
        self.interrupted = False
        self.heartbeats: dict[str, heartbeat_t] = {}
        self.heartbeat_wall: dict[str, float] = {}  # monotonic time each name was last heard
        self.lockstep_participants: list[str] = []  # whom the plant waits for (SIM_ACK names)
        self.done_file: Optional[Path] = None  # the planner writes it when the mission has ended
        self.mission_end_wall = 0.0            # when the done file was first seen [monotonic s]
        self.mission_end_signalled = False     # the plant was sent SIGTERM after the grace period
        self.mission_end: Optional[dict] = None

    # ------------------------------------------------------------------ run folder
    def _make_run_dir(self) -> Path:
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
        base = self.o.runs_dir / f"{self.s.name}-{stamp}"
        self.o.runs_dir.mkdir(parents=True, exist_ok=True)
        run_dir, n = base, 1
        while True:  # mkdir claims the name atomically: parallel runs of one scenario never share a folder
            try:
                run_dir.mkdir()
                break
            except FileExistsError:
                n += 1
                run_dir = Path(f"{base}-{n}")
        (run_dir / "logs").mkdir()
        return run_dir

    def _write_inputs(self, run_dir: Path) -> None:
        resolved = {"scenario": self.s.model_dump(mode="json"),
                    "vehicle": self.r.vehicle.model_dump(mode="json"),
                    "thrusters_resolved": [t.model_dump(mode="json") for t in self.r.thrusters],
                    "source": {"scenario_file": str(self.r.path), "vehicle_file": str(self.r.vehicle_path)}}
        (run_dir / "scenario.resolved.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False))
        (run_dir / "plant_config.json").write_text(json.dumps(self.r.plant_config(), indent=2))
        if self.s.open_loop is not None:
            ol = {"thrusters": [t.name for t in self.r.thrusters],
                  "schedule": [st.model_dump(mode="json") for st in self.s.open_loop.schedule],
                  "stop_commands_after_s": self.s.open_loop.stop_commands_after_s}
            (run_dir / "open_loop.json").write_text(json.dumps(ol, indent=2))
        if self.s.autopilot is not None:
            ap = {"thrusters": [t.model_dump(mode="json") for t in self.r.thrusters],
                  "autopilot": self.s.autopilot.model_dump(mode="json")}
            (run_dir / "autopilot.json").write_text(json.dumps(ap, indent=2))
        if self.s.references is not None:
            refs = [r.model_dump(mode="json") for r in self.s.references]
            (run_dir / "references.json").write_text(json.dumps(refs, indent=2))
        if self.s.mission is not None:
            (run_dir / "mission.json").write_text(json.dumps(self._mission_json(), indent=2))

    # ------------------------------------------------------------------ processes
    def _processes(self, run_dir: Path, url: str) -> tuple[Proc, list[Proc], Optional[Proc]]:
        bus_args = ["--lcm-url", url, "--channel-prefix", self.o.channel_prefix]
        tick_args = ["--tick-on", self.s.processes.tick_on]  # for the processes that tick
        logs = run_dir / "logs"
        logger = Proc("logger", [str(bus_logger_binary()), "--output", str(run_dir / "bus.lcmlog"), *bus_args],
                      logs / "logger.log", participant=True)
        participants: list[Proc] = []
        if self.s.processes.commander == "open_loop":
            participants.append(Proc("open_loop", [sys.executable, "-m", "open_loop", "--config",
                                                   str(run_dir / "open_loop.json"), *bus_args, *tick_args],
                                     logs / "open_loop.log", participant=True))
        if self.s.processes.references == "scripted":
            participants.append(Proc("references", [sys.executable, "-m", "open_loop.references", "--config",
                                                    str(run_dir / "references.json"), *bus_args, *tick_args],
                                     logs / "references.log", participant=True))
        if self.s.processes.references == "planner":
            self.done_file = run_dir / "mission_done.json"
            participants.append(Proc("planner", [sys.executable, "-m", "mission_planner", "--config",
                                                 str(run_dir / "mission.json"), "--done-file", str(self.done_file),
                                                 *bus_args, *tick_args], logs / "planner.log", participant=True))
        if self.s.processes.commander == "autopilot":
            participants.append(Proc("autopilot", [sys.executable, "-m", "autopilot", "--config",
                                                   str(run_dir / "autopilot.json"), *bus_args, *tick_args],
                                     logs / "autopilot.log", participant=True))
        if self.o.recorder == "live":
            participants.append(Proc("recorder", [sys.executable, "-m", "viz", "--run-dir", str(run_dir), *bus_args,
                                                  *tick_args, *(["--spawn"] if self.o.spawn_viewer else [])],
                                     logs / "recorder.log", participant=True))
        plant = None
        # External lockstep participants (an autopilot or planner of your own) ack under their role name.
        external = [n for n in self.s.processes.external_roles() if n != "plant"]
        lockstep = ([logger.name] + [p.name for p in participants] + external
                    if self.s.clock.mode == "lockstep" else [])
        self.lockstep_participants = lockstep
        if self.s.processes.plant == "internal":
            plant = Proc("plant", [str(plant_binary()), "--config", str(run_dir / "plant_config.json"), *bus_args,
                                   "--participants", ",".join(lockstep), "--write-model", str(run_dir / "model.xml"),
                                   "--write-coefficients", str(run_dir / "coefficients.json"),
                                   "--write-timing", str(run_dir / "timing.json")], logs / "plant.log")
        return logger, participants, plant

    def _on_heartbeat(self, _ch: str, data: bytes) -> None:
        try:
            hb = heartbeat_t.decode(data)
        except Exception:  # noqa: BLE001
            return
        self.heartbeats[hb.name] = hb
        self.heartbeat_wall[hb.name] = time.monotonic()

    def _wait(self, lc: lcm.LCM, cond, timeout_s: float, what: str, tick=None) -> None:
        deadline = time.monotonic() + timeout_s
        while not cond():
            if self.interrupted:
                raise _Abort("interrupted by the user (SIGINT)")
            for p in self.procs:
                if p.poll() is not None:
                    raise _Abort(f"{p.name} exited with status {p.exit_status} while waiting for {what}", p)
            if time.monotonic() > deadline:
                raise _Abort(f"timed out after {timeout_s:.0f} s waiting for {what}")
            if tick:
                tick()
            try:
                lc.handle_timeout(20)
            except OSError:  # a signal interrupted the wait (EINTR): the loop checks it; the deadline bounds it
                continue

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
                raise _Abort("interrupted by the user (SIGINT)")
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
                    raise _Abort(f"{p.name} exited with status {p.exit_status}", p)
            if participants and all(p.poll() is not None for p in participants):
                return False  # they end on the external plant's final tick
            if hb is not None and hb.state == heartbeat_t.STATE_DONE:
                done_since = done_since or now
                if now - done_since > 5.0:
                    return True
            if self.s.processes.tick_on == "nav" and hb is not None and hb.utime * 1e-6 >= self.s.duration_s:
                return True  # no final tick without a clock: the run ends at duration_s of the plant's time
            if self._mission_end_seen(None) and self._mission_end_grace_over():
                return True  # the mission ended and the plant did not end the run
            if now - wall_start > self.o.wall_timeout_s:
                raise _Abort(f"wall-time limit of {self.o.wall_timeout_s:.0f} s reached")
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
        if self.o.quiet:
            return
        d = self.s.duration_s
        rtf = t_sim / wall if wall > 0 else 0.0
        line = f"  t = {t_sim:8.1f} / {d:.0f} s sim  ({100 * t_sim / d:5.1f} %)  {wall:6.1f} s wall  {rtf:7.1f}x real time"
        end = "\n" if final or not sys.stderr.isatty() else "\r"
        print(line, end=end, file=sys.stderr, flush=True)

    # ------------------------------------------------------------------ main
    def run(self) -> RunResult:
        run_dir = self._make_run_dir()
        self._write_inputs(run_dir)
        if self.o.lcm_url:
            url, how = self.o.lcm_url, "joined an existing LCM network"
        else:
            url, how = isolate(busdef.DEFAULT_LCM_URL)
        env = dict(os.environ, LCM_DEFAULT_URL=url, PYTHONUNBUFFERED="1")
        if not self.o.quiet:
            print(f"auvsim: run {self.s.name} -> {run_dir}\n  bus: {url} ({how})", file=sys.stderr)
            if self.o.lcm_url and url.startswith("udpm://") and "recv_buf_size" not in url:
                print(f"  warning: the URL sets no recv_buf_size, so each socket gets the kernel's default "
                      f"receive buffer and a busy run can lose datagrams; ours is {busdef.DEFAULT_LCM_URL}",
                      file=sys.stderr)

        old_int = signal.signal(signal.SIGINT, self._on_sigint)
        old_term = signal.signal(signal.SIGTERM, self._on_sigint)
        lc = lcm.LCM(url)
        lc.subscribe(self.o.channel_prefix + busdef.AUV_HEARTBEAT, self._on_heartbeat)
        logger, participants, plant = self._processes(run_dir, url)
        if not self.o.quiet and self.lockstep_participants:
            print(f"  lockstep participants: {', '.join(self.lockstep_participants)}", file=sys.stderr)
        batch = self.s.clock.mode == "lockstep"  # a lockstep run is a batch computation (see Proc.start)
        cpus, cpu_claim = claim_lockstep_cpu(self.s.clock.lockstep_cpus) if batch else (None, None)
        self.cpus = cpus
        if not self.o.quiet and batch and self.s.clock.lockstep_cpus == "one":
            print(f"  lockstep on CPU {', '.join(map(str, sorted(cpus)))}" if cpus else
                  "  lockstep on any CPU (every CPU is taken by another run)", file=sys.stderr)
        status, reason, failed = "ok", "", None
        wall_start = time.monotonic()
        try:
            self.procs = [logger]
            logger.start(env, cpus, batch)
            probe = self.o.channel_prefix + "AUVSIM_LOGGER_PROBE"
            log_file = run_dir / "bus.lcmlog"
            self._wait(lc, lambda: log_file.exists() and log_file.stat().st_size > 0, 10.0, "the bus logger to record",
                       tick=lambda: lc.publish(probe, b"probe"))
            for p in participants:
                self.procs.append(p)
                p.start(env, cpus, batch)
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
                plant.start(env, cpus, batch)
            wall_start = time.monotonic()
            if plant is None and self._supervise_external_plant(lc, logger, participants):
                # No final tick will come (no clock, or the plant did not end the run): stop them.
                for p in participants:
                    p.stop(signal.SIGTERM)
            # Stop listening: a socket on the bus costs every process a wake-up per message.
            lc = None
            last_progress = 0.0
            while plant is not None:
                if self.interrupted:
                    raise _Abort("interrupted by the user (SIGINT)")
                try:
                    plant.popen.wait(timeout=0.05 if self.done_file is not None else 0.2)
                except subprocess.TimeoutExpired:
                    pass
                if plant.poll() is not None:
                    if plant.exit_status != 0:
                        raise _Abort(f"plant exited with status {plant.exit_status}", plant)
                    break
                self._mission_end_seen(plant)
                now = time.monotonic()
                for p in participants:
                    if p.poll() is not None and p.exit_status != 0:
                        raise _Abort(f"{p.name} exited with status {p.exit_status}", p)
                if logger.poll() is not None:
                    raise _Abort(f"logger exited with status {logger.exit_status}", logger)
                if now - wall_start > self.o.wall_timeout_s:
                    raise _Abort(f"wall-time limit of {self.o.wall_timeout_s:.0f} s reached")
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
                    raise _Abort(f"{p.name} exited with status {p.exit_status}", p)
            if self.done_file is not None:
                status, reason = self._mission_outcome()
        except _Abort as e:
            status, reason, failed = "failed", e.reason, e.proc
        finally:
            wall_time = time.monotonic() - wall_start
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
            signal.signal(signal.SIGINT, old_int)
            signal.signal(signal.SIGTERM, old_term)

        if failed is not None and not self.o.quiet:
            print(f"\nauvsim: {reason}\n--- last lines of {failed.log_path} ---\n{failed.tail()}\n---", file=sys.stderr)
        metrics = self._finish(run_dir, status, reason, wall_time)
        return RunResult(run_dir, metrics.get("status", status), metrics.get("reason", reason), metrics)

    def _on_sigint(self, _sig, _frm) -> None:
        self.interrupted = True

    # ------------------------------------------------------------------ missions
    def _mission_json(self) -> dict:
        """mission.json: what the planner (mission_planner.config.from_json) and the metrics read."""
        return {"mission": self.s.mission.model_dump(mode="json"),
                "seabed_depth_m": self.s.environment.seabed_depth_m, "seed": self.s.seed}

    def _mission_end_seen(self, plant: Optional[Proc]) -> bool:
        """Whether the planner has written its done file. The file appears whole (the planner
        renames it into place) after the planner published its final status; the planner's ack
        of that tick ends the run (sim_ack_t.end_run), so the plant stops by itself on the next
        tick. One that has not stopped 10 s after the file appeared (a plant of your own that
        ignores end_run), or any plant in real-time mode, is stopped with SIGTERM: it publishes a
        final tick, on which every participant ends."""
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

    def _judge(self, metrics: dict) -> tuple[str, str]:
        """Planner timing into metrics; an ok run that misses the scenario's success criteria fails."""
        if self.mission_end is not None and isinstance(metrics.get("mission"), dict):
            for key in ("max_step_ms", "max_planning_step_ms"):
                if key in self.mission_end:
                    metrics["mission"][f"planner_{key}"] = self.mission_end[key]
        if metrics["status"] == "ok" and self.s.success is not None:
            from auvsim.mission_metrics import unmet_criteria
            unmet = unmet_criteria(metrics, self.s.success)
            if unmet:
                metrics["status"] = "failed"
                metrics["reason"] = "success criteria not met: " + "; ".join(unmet)
        return metrics["status"], metrics["reason"]

    def _finish(self, run_dir: Path, status: str, reason: str, wall_time: float) -> dict:
        log = run_dir / "bus.lcmlog"
        m: dict = {}
        if log.exists():
            try:
                hull = self.r.vehicle.hull
                m = compute_metrics(log, self.o.channel_prefix,
                                    mission=self._mission_json() if self.s.mission is not None else None,
                                    mission_outcome=self.mission_end,
                                    seabed={"depth_m": self.s.environment.seabed_depth_m,
                                            "hull_length_m": hull.length_m, "hull_diameter_m": hull.diameter_m})
            except Exception as e:  # noqa: BLE001 - a broken log must not hide the run's status
                m = {"log_error": str(e)}
        sim_time = m.get("sim_time_s", 0.0)
        metrics = {
            "status": status,
            "reason": reason or ("completed" if status == "ok" else ""),
            "scenario": self.s.name,
            "scenario_file": str(self.r.path),
            "seed": self.s.seed,
            "sim_time_s": sim_time,
            "wall_time_s": wall_time,
            "realtime_factor": sim_time / wall_time if wall_time > 0 else 0.0,
            "processes": {p.name: {"exit_status": p.exit_status, "pid": p.popen.pid if p.popen else None}
                          for p in self.procs},
            "cpus": sorted(self.cpus) if self.cpus else "any",  # where the run's processes ran
            "lockstep_participants": self.lockstep_participants,  # the SIM_ACK names the plant waited for
            **{k: v for k, v in m.items() if k != "sim_time_s"},
        }
        timing = run_dir / "timing.json"
        if timing.exists():
            try:
                metrics["clock_timing"] = json.loads(timing.read_text())
            except ValueError:
                pass
        status, reason = self._judge(metrics)
        (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=2))
        if log.exists():
            try:
                summary_plot(log, run_dir / "summary.png", f"{self.s.name}: {self.s.description}",
                             self.o.channel_prefix)
            except Exception as e:  # noqa: BLE001
                print(f"auvsim: summary plot failed: {e}", file=sys.stderr)
        rrd = run_dir / "recording.rrd"
        if log.exists() and self.o.recorder != "none" and not rrd.exists():
            # Recording after the run (or the live recorder did not get to write one): same layout.
            try:
                from viz.replay import build_recording
                build_recording(run_dir, rrd, channel_prefix=self.o.channel_prefix)
            except Exception as e:  # noqa: BLE001
                print(f"auvsim: building the recording from the log failed: {e}", file=sys.stderr)
        if not self.o.quiet:
            self._progress(sim_time, wall_time, final=True)
            e = metrics.get("energy_J", {}).get("total", 0.0)
            print(f"auvsim: {status}{': ' + reason if reason else ''}\n"
                  f"  simulated {sim_time:.1f} s in {wall_time:.1f} s wall ({metrics['realtime_factor']:.0f}x real time), "
                  f"thruster energy {e:.1f} J\n"
                  f"  run folder: {run_dir}" + (f"\n  log: {log}" if log.exists() else "")
                  + f"\n  metrics: {run_dir / 'metrics.json'}"
                  + (f"\n  plot: {run_dir / 'summary.png'}" if (run_dir / "summary.png").exists() else "")
                  + (f"\n  recording: {rrd} (open with: .venv/bin/rerun {rrd})" if rrd.exists() else ""),
                  file=sys.stderr)
        return metrics


def _sim_time_text(utime: int) -> str:
    return f"{utime * 1e-6:.3f} s" if utime >= 0 else "no tick yet"  # heartbeat_t.utime: -1 before the first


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


class _Abort(Exception):
    def __init__(self, reason: str, proc: Optional[Proc] = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.proc = proc
