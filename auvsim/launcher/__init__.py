"""`auvsim run`: one scenario -> one run folder (SPEC sec. 5).

Order of events: validate (nothing starts on error) -> run folder with the resolved inputs ->
isolate the bus -> start the bus logger and wait until it records -> start the lockstep
participants and wait for their heartbeats -> start the plant -> supervise until the plant
finishes, a process fails, the wall-time limit or Ctrl-C -> stop everything in order (the logger
last, so the log is complete and closed) -> metrics.json, then the summary plot, then the recording
from the log (a Ctrl-C or SIGTERM in this wrap-up skips what is left after metrics.json).
"""
from __future__ import annotations

import ctypes
import errno
import fcntl
import inspect
import json
import math
import os
import re
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import IO, Optional

import lcm
import yaml

from auv import heartbeat_t, nav_t, run_info_t, sim_clock_t
from auvbus.channels import AUV_HEARTBEAT, AUV_NAV, AUVSIM_RUN, DEFAULT_LCM_URL, SIM_CLOCK
from auvbus.participant import LockstepParticipant
from auvbus.runid import RUN_ID_ENV, run_id_accepted
from auvsim.isolation import IsolationUnavailable, RunNamespace
from auvsim.metrics import compute_metrics
from auvsim.plots import summary_plot
from auvsim.launcher.configs import autopilot_json, mission_json, open_loop_json, references_json
from auvsim.schema import ResolvedScenario

REPO = Path(__file__).resolve().parents[2]
PR_SET_PDEATHSIG = 1
MISSION_END_GRACE_S = 10.0  # wall time a plant gets to end by itself after the mission ended


def _write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=2))


def plant_binary() -> Path:
    return Path(os.environ.get("AUVSIM_PLANT", REPO / "build" / "plant_mujoco" / "plant_mujoco"))


def bus_logger_binary() -> Path:
    return Path(os.environ.get("AUVSIM_BUS_LOGGER", REPO / "build" / "bus_logger" / "bus_logger"))


def _die_with_parent() -> None:
    """In the child before exec: get SIGTERM if the launcher dies, so no process is orphaned."""
    ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


class ClaimError(OSError):
    """The folder or file of the CPU claims is not ours: the run must not start."""


def _private_dir(path: Path) -> Path:
    """`path` as a folder only this user can write: created with mode 0700 if missing, else
    checked with lstat (not a symlink, a folder, owned by our effective uid, no group or other
    write); ClaimError naming it and what to do otherwise."""
    try:
        os.mkdir(path, 0o700)
    except FileExistsError:
        pass
    st = os.lstat(path)
    euid = os.geteuid()
    why = ("is a symbolic link" if stat.S_ISLNK(st.st_mode) else
           "is not a folder" if not stat.S_ISDIR(st.st_mode) else
           f"belongs to uid {st.st_uid}, not to you (uid {euid})" if st.st_uid != euid else
           f"is writable by others (mode {stat.S_IMODE(st.st_mode):04o})" if st.st_mode & 0o022 else "")
    if why:
        raise ClaimError(f"{path}: the folder of the CPU claims {why}, so it cannot be trusted; remove it "
                         f"(another user may have planted it) or set XDG_RUNTIME_DIR to a private folder of yours "
                         f"(mode 0700)")
    return path


def cpu_claim_dir() -> Path:
    """Where this user's CPU claims are: $XDG_RUNTIME_DIR/auvsim when XDG_RUNTIME_DIR is a folder
    of ours with mode 0700 (as the login manager makes it), else auvsim-<euid> in the temporary
    directory. Either is made 0700 and checked (_private_dir): only its owner can plant files in it.
    Every run of one user uses the same folder, so concurrent runs see each other's claims."""
    xdg = os.environ.get("XDG_RUNTIME_DIR")
    if xdg and os.path.isabs(xdg):
        try:
            st = os.lstat(xdg)
        except OSError:
            st = None
        if st is not None and stat.S_ISDIR(st.st_mode) and st.st_uid == os.geteuid() and \
                stat.S_IMODE(st.st_mode) & 0o077 == 0:
            return _private_dir(Path(xdg) / "auvsim")
    return _private_dir(Path(tempfile.gettempdir()) / f"auvsim-{os.geteuid()}")


def cpu_claim_path(cpu: int) -> Path:
    """The file whose flock claims a CPU for one run (lockstep processes, or a real-time tick loop)."""
    return cpu_claim_dir() / f"lockstep-cpu{cpu}.lock"


def open_cpu_claim(cpu: int) -> IO:
    """The claim file of `cpu`, opened without following a symbolic link (O_NOFOLLOW) and created
    0600 if missing; ClaimError if what is there is not a regular file of ours."""
    path = cpu_claim_path(cpu)
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o600)
    except OSError as e:
        what = "is a symbolic link" if e.errno == errno.ELOOP else f"cannot be opened ({e.strerror})"
        raise ClaimError(f"{path}: the CPU claim file {what}; remove it (the folder should hold only "
                         f"lockstep-cpu<N>.lock files of your runs)") from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode) or st.st_uid != os.geteuid():
        os.close(fd)
        raise ClaimError(f"{path}: the CPU claim file is not a regular file of yours (uid {st.st_uid}); remove it")
    return os.fdopen(fd, "rb")


def claim_lockstep_cpu(setting: str) -> tuple[Optional[set[int]], Optional[IO]]:
    """The CPUs a lockstep run's processes are confined to (or the one CPU a real-time plant's
    tick loop is pinned to), and the claim to hold while it runs. 'one': the highest-numbered CPU
    this process may use (away from CPU 0, which serves most interrupts) that no other run of this
    user has claimed (an flock on a file per CPU in cpu_claim_dir(), released when the holder
    exits), so runs side by side get a CPU each; None (no confinement) for 'any', on a single CPU,
    or when every CPU is claimed. ClaimError when a claim file or its folder is not ours."""
    allowed = os.sched_getaffinity(0)
    if setting != "one" or len(allowed) < 2:
        return None, None
    for cpu in sorted(allowed, reverse=True):
        claim = open_cpu_claim(cpu)
        try:
            fcntl.flock(claim, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            claim.close()
            continue
        return {cpu}, claim
    return None, None


def new_run_id() -> int:
    """A random nonzero 63-bit run id (a positive int64), from the operating system's generator."""
    while True:
        run_id = int.from_bytes(os.urandom(8), "big") >> 1
        if run_id:
            return run_id


def signal_name(sig: int) -> str:
    """'SIGTERM' for 15; the number for a signal Python does not name."""
    try:
        return signal.Signals(sig).name
    except ValueError:
        return f"signal {sig}"


def ended_text(status: int) -> str:
    """How a child ended, from its Popen return code: 'exited with status 3', or 'was killed by
    SIGKILL' for a negative one (the signal that ended it)."""
    return f"was killed by {signal_name(-status)}" if status < 0 else f"exited with status {status}"


def interrupted_text(sig_name: str) -> str:
    """The reason of a run stopped by a signal to the launcher."""
    if sig_name == "SIGINT":
        return "interrupted by the user (SIGINT)"
    if sig_name == "SIGHUP":
        return "interrupted by SIGHUP (the terminal or session closed)"
    return f"interrupted by {sig_name} (the launcher was asked to stop)"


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


def failure_report(reason: str, procs: list["Proc"]) -> str:
    """What stderr gets about a failed run: the reason and the last lines of each log involved
    ('(its log is empty)' rather than an empty block)."""
    text = f"\nauvsim: {reason}"
    for p in procs:
        tail = p.tail()
        if tail.strip():
            text += f"\n--- last lines of {p.log_path} ---\n{tail}\n---"
        else:
            text += f"\n  {p.name}: {p.log_path} (its log is empty)"
    return text


def success_criteria(success) -> list[str]:
    """The scenario's success criteria as 'field <= / >= limit' texts (auvsim.schema.Success)."""
    out = []
    for key, value in success.model_dump(exclude_none=True).items():
        items = value.items() if isinstance(value, dict) else [(None, value)]
        for sub, limit in items:
            if limit is None:
                continue
            name = key if sub is None else f"{key}.{sub}"
            out.append(f"{name}: {'>=' if key.endswith('_min') else '<='} {limit:g}")
    return out


class RunRefused(ValueError):
    """A run that must not start (bad options for this scenario); nothing was started."""


def check_run(resolved: ResolvedScenario, options: "RunOptions") -> Optional[str]:
    """Why this run cannot work with these options, before anything starts; None if it can."""
    s = resolved.scenario
    roles = [role for role in ("plant", "commander", "references") if getattr(s.processes, role) == "external"]
    if roles and not options.lcm_url:
        listed = ", ".join(f"processes.{r}: external" for r in roles)
        return (f"{resolved.path}: {listed}, but without --lcm-url the run gets a bus of its own in a private "
                f"network namespace, and the external process cannot join it. Give --lcm-url with the URL your "
                f"process uses, e.g. --lcm-url '{DEFAULT_LCM_URL}' (see README: External roles)")
    runs_dir = Path(options.runs_dir)
    if runs_dir.exists() and not runs_dir.is_dir():
        return f"--runs-dir {runs_dir}: is a file, not a folder (give a folder; a missing one is created)"
    existing = runs_dir
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing.exists() and not existing.is_dir():
        return f"--runs-dir {runs_dir}: {existing} is a file, not a folder"
    if existing.is_dir() and not os.access(existing, os.W_OK | os.X_OK):
        return f"--runs-dir {runs_dir}: cannot create folders in {existing} (permission denied)"
    return None


class DirectBus:
    """The launcher's socket on a network it joined (--lcm-url): a listener it can close (a socket
    on the bus costs every process a wake-up per message) and a sender that never listens."""

    def __init__(self, url: str) -> None:
        self.listener: Optional[lcm.LCM] = lcm.LCM(url)
        self.sender = lcm.LCM(url)  # publish only: it never joins the group to receive

    def subscribe(self, channel: str, handler) -> None:
        if self.listener is not None:
            self.listener.subscribe(channel, handler)

    def publish(self, channel: str, data: bytes) -> None:
        self.sender.publish(channel, data)

    def handle_timeout(self, timeout_ms: int) -> int:
        if self.listener is None:
            time.sleep(timeout_ms / 1000.0)
            return 0
        return self.listener.handle_timeout(timeout_ms)

    def stop_listening(self) -> None:
        self.listener = None

    def close(self) -> None:
        self.listener = None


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
            _write_json(run_dir / "open_loop.json", open_loop_json(self.r))
        if self.s.autopilot is not None:
            _write_json(run_dir / "autopilot.json", autopilot_json(self.r))
        if self.s.references is not None:
            _write_json(run_dir / "references.json", references_json(self.r))
        if self.s.mission is not None:
            _write_json(run_dir / "mission.json", self._mission_json())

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
                                                  *tick_args, *(["--spawn"] if self.spawn_viewer else [])],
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

    def run_info(self) -> run_info_t:
        """What AUVSIM_RUN says about this run."""
        info = run_info_t()
        info.run_id = self.run_id
        info.scenario = Path(self.r.path).name
        info.duration_us = round(self.s.duration_s * 1e6)
        info.control_period_us = round(self.s.clock.control_period_s * 1e6)
        info.mode = run_info_t.MODE_LOCKSTEP if self.s.clock.mode == "lockstep" else run_info_t.MODE_REALTIME
        info.participants = list(self.lockstep_participants)
        info.num_participants = len(info.participants)
        return info

    def _announce(self, lc, period_s: float = 1.0) -> None:
        """AUVSIM_RUN about once a wall second while the run goes (from before its first process)."""
        now = time.monotonic()
        if self.announcing and now - self.last_announce >= period_s:
            lc.publish(self.o.channel_prefix + AUVSIM_RUN, self.run_info().encode())
            self.last_announce = now

    def _on_clock(self, _ch: str, data: bytes) -> None:
        """SIM_CLOCK of an external plant: the last one of this run (another run id is not ours)."""
        try:
            clock = sim_clock_t.decode(data)
        except Exception:  # noqa: BLE001
            return
        if run_id_accepted(self.run_id, clock.run_id):
            self.last_clock = clock
        else:
            self.foreign_clocks += 1

    def _on_nav(self, _ch: str, data: bytes) -> None:
        """AUV_NAV of an external plant without a clock (tick_on nav): the newest utime."""
        try:
            self.nav_utime = max(self.nav_utime, nav_t.decode(data).utime)
        except Exception:  # noqa: BLE001
            return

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
                raise _Abort(interrupted_text(self.interrupted))
            for p in self.procs:
                if p.poll() is not None:
                    raise _Abort(f"{p.name} {ended_text(p.exit_status)} while waiting for {what}", p)
            if time.monotonic() > self.deadline:
                raise _Abort(self._wall_limit_text() + f" while waiting for {what}")
            if time.monotonic() > deadline:
                raise _Abort(f"timed out after {timeout_s:.0f} s waiting for {what}")
            if tick:
                tick()
            self._announce(lc)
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
        if self.o.quiet:
            return
        d = self.s.duration_s
        rtf = t_sim / wall if wall > 0 else 0.0
        line = f"  t = {t_sim:8.1f} / {d:.0f} s sim  ({100 * t_sim / d:5.1f} %)  {wall:6.1f} s wall  {rtf:7.1f}x real time"
        end = "\n" if final or not sys.stderr.isatty() else "\r"
        print(line, end=end, file=sys.stderr, flush=True)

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
            run_dir = self._make_run_dir()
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
        self._write_inputs(run_dir)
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
        logger, participants, plant = self._processes(run_dir, url)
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
        (run_dir / "run.json").write_text(json.dumps({"run_id": self.run_id, "scenario_file": str(self.r.path),
                                                      "launcher_pid": os.getpid(),
                                                      "started": datetime.now().isoformat(timespec="seconds")},
                                                     indent=2))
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
            metrics = self._finish(run_dir, status, reason, wall_time)
        finally:
            self.wrap_up = "done"
            if handlers:
                signal.signal(signal.SIGINT, old_int)
                signal.signal(signal.SIGTERM, old_term)
                signal.signal(signal.SIGHUP, old_hup)
        return RunResult(run_dir, metrics.get("status", status), metrics.get("reason", reason), metrics)

    # ------------------------------------------------------------------ auvsim finish
    @classmethod
    def for_folder(cls, run_dir: Path, options: "RunOptions") -> "Launcher":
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
        self.finishing = True
        try:
            info = json.loads((run_dir / "run.json").read_text())
            self.run_id = int(info["run_id"])
        except (OSError, ValueError, KeyError, TypeError):
            self.run_id = 0  # a folder of a launcher before run.json: the log's own id is used
        if self.s.processes.references == "planner":
            self.done_file = run_dir / "mission_done.json"
            self._mission_end_seen(None)
        return self

    def finish_folder(self, run_dir: Path, plot: bool = True) -> RunResult:
        """metrics.json (then the plot and the recording) of a run folder, from its log."""
        log = run_dir / "bus.lcmlog"
        if not log.exists():
            raise RunRefused(f"{run_dir}: holds no bus.lcmlog: nothing to finish from")
        self.finish_dir = run_dir
        started = run_dir / "run.json" if (run_dir / "run.json").exists() else run_dir / "scenario.resolved.yaml"
        wall_time = max(log.stat().st_mtime - started.stat().st_mtime, 0.0)  # about: start to the log's last write
        metrics = self._finish(run_dir, "failed", "", wall_time, plot)
        return RunResult(run_dir, metrics["status"], metrics["reason"], metrics)

    def _log_outcome(self, m: dict) -> tuple[str, str]:
        """auvsim finish: how the run ended, as far as its log tells. Normally: a final tick at
        duration_s (or the mission ended); otherwise it did not end normally (the launcher died)."""
        try:
            from auvbus.eventlog import read_log
            clocks = read_log(self.finish_dir / "bus.lcmlog", ["SIM_CLOCK"], self.o.channel_prefix,
                              run_id=self.run_id or None).get("SIM_CLOCK", [])
        except Exception:  # noqa: BLE001
            clocks = []
        final = next((c for c in reversed(clocks) if c.final_tick), None)
        sim_time = m.get("sim_time_s", 0.0)
        note = "finished from its log by `auvsim finish`"
        if self.done_file is not None and self.mission_end is not None:
            status, reason = self._mission_outcome()
            return status, f"{reason} ({note})"
        if final is not None and final.utime >= round(self.s.duration_s * 1e6) - round(
                0.5 * self.s.clock.control_period_s * 1e6):
            return "ok", f"completed ({note}; the processes' exit statuses are not known)"
        if final is not None:
            return "failed", (f"the run did not end normally: its final tick came at t = {final.utime * 1e-6:g} s, "
                              f"before duration_s = {self.s.duration_s:g} s ({note})")
        return "failed", (f"the run did not end normally: its log has no final tick and ends at t = {sim_time:g} s "
                          f"of {self.s.duration_s:g} s (the launcher was killed, or the machine stopped?) ({note})")

    def _wall_limit_text(self) -> str:
        return f"wall-time limit of {self.o.wall_timeout_s:g} s reached (--wall-timeout-s)"

    def _on_alarm(self, _sig, _frm) -> None:
        """SIGALRM at the wall-time limit in the wrap-up: it interrupts the metrics being computed
        (metrics.json is then written without them) and skips the plot and the recording."""
        if self.wrap_up == "done":
            return
        if self.wrap_up == "metrics" and self.computing:
            raise _WallTimeout()
        if self.skip_signal is None:
            self.skip_signal = "wall-time limit"
        if self.wrap_up == "extras":
            raise _SkipRest(self.skip_signal)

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

    # ------------------------------------------------------------------ missions
    def _mission_json(self) -> dict:
        """mission.json: what the planner (mission_planner.config) and the metrics read."""
        return mission_json(self.r)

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

    def _judge(self, metrics: dict) -> tuple[str, str]:
        """Planner timing into metrics; an ok run that misses the scenario's success criteria fails."""
        if self.mission_end is not None and isinstance(metrics.get("mission"), dict):
            for key in ("max_step_ms", "max_planning_step_ms"):
                if key in self.mission_end:
                    metrics["mission"][f"planner_{key}"] = self.mission_end[key]
        period_s = self.s.clock.control_period_s
        ended = metrics.get("sim_time_s", 0.0)
        if self.s.processes.plant == "external" and self.last_clock is not None and self.last_clock.final_tick:
            ended = self.last_clock.utime * 1e-6  # its final tick, as heard on the bus
        if (metrics["status"] == "ok" and self.done_file is None and not self.finishing
                and ended < self.s.duration_s - 0.5 * period_s):
            # A plant runs to duration_s (its final tick at utime = duration_s) unless a mission
            # ends the run: ours, and an external one too.
            metrics["status"] = "failed"
            if self.s.processes.plant == "internal":
                metrics["reason"] = (f"the plant ended at t = {ended:g} s, before duration_s "
                                     f"= {self.s.duration_s:g} s (see logs/plant.log)")
            else:
                metrics["reason"] = (f"the external plant ended at t = {ended:g} s, before the expected end at "
                                     f"duration_s = {self.s.duration_s:g} s (its final tick must be at utime = "
                                     f"duration_s; README: External roles)")
        if self.s.success is not None:
            checked = success_criteria(self.s.success)
            if metrics["status"] != "ok":
                metrics["success"] = {"checked": [], "unmet": [], "criteria": checked,
                                      "not_checked": "the run failed before its success criteria could count"}
                return metrics["status"], metrics["reason"]
            from auvsim.mission_metrics import unmet_criteria
            unmet = unmet_criteria(metrics, self.s.success)
            metrics["success"] = {"checked": checked, "unmet": unmet, "met": not unmet}
            if unmet:
                metrics["status"] = "failed"
                metrics["reason"] = "success criteria not met: " + "; ".join(unmet)
        return metrics["status"], metrics["reason"]

    def _finish(self, run_dir: Path, status: str, reason: str, wall_time: float,
                plot: bool = True) -> dict:
        """The wrap-up after the run: metrics.json, then the summary plot, then the recording
        from the log; a signal skips what is left after metrics.json (see _on_signal), and so
        does the wall-time limit, which also cuts the metrics short (metrics.json is then written
        with the run's outcome, marked wall_timeout, and `auvsim finish` can compute the rest)."""
        timer = threading.current_thread() is threading.main_thread() and math.isfinite(self.deadline)
        if timer:
            old_alarm = signal.signal(signal.SIGALRM, self._on_alarm)
            signal.setitimer(signal.ITIMER_REAL, max(self.deadline - time.monotonic(), 1e-3))
        try:
            return self._wrap_up(run_dir, status, reason, wall_time, plot)
        finally:
            if timer:
                signal.setitimer(signal.ITIMER_REAL, 0.0)
                signal.signal(signal.SIGALRM, old_alarm)

    def _wrap_up(self, run_dir: Path, status: str, reason: str, wall_time: float, plot: bool) -> dict:
        log = run_dir / "bus.lcmlog"
        rrd = run_dir / "recording.rrd"
        build_rrd = log.exists() and self.o.recorder != "none" and not rrd.exists()
        plot = plot and log.exists()
        if not self.o.quiet:
            extras = (["plot"] if plot else []) + (["recording"] if build_rrd else [])
            print(f"auvsim: {'finishing the run folder' if self.finishing else 'the run has ended'}; writing metrics"
                  + (f", {' and '.join(extras)} (Ctrl-C skips the {' and '.join(extras)})" if extras else ""),
                  file=sys.stderr, flush=True)
        m: dict = {}
        timed_out = False
        if log.exists():
            try:
                hull = self.r.vehicle.hull
                self.computing = True
                if time.monotonic() >= self.deadline:
                    raise _WallTimeout()
                m = compute_metrics(log, self.o.channel_prefix,
                                    mission=self._mission_json() if self.s.mission is not None else None,
                                    mission_outcome=self.mission_end,
                                    seabed={"depth_m": self.s.environment.seabed_depth_m,
                                            "hull_length_m": hull.length_m, "hull_diameter_m": hull.diameter_m})
            except _WallTimeout:
                timed_out, m = True, {}
            except Exception as e:  # noqa: BLE001 - a broken log must not hide the run's status
                m = {"log_error": str(e)}
            finally:
                self.computing = False
        if self.finishing:
            status, reason = self._log_outcome(m)
        if timed_out:  # no metrics from the log: the simulated time from our plant's last progress line
            plant = next((p for p in self.procs if p.name == "plant"), None)
            t_sim = _last_progress(plant.log_path) if plant is not None else None
            if t_sim is not None:
                m["sim_time_s"] = t_sim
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
            "bus": self.bus_info,  # the URL and how the run's bus was isolated
            "run_id": self.run_id,  # the nonce every message of the run carries (run.json has it too)
            **{k: v for k, v in m.items() if k != "sim_time_s"},
        }
        if self.finishing:
            metrics["finished_by"] = "auvsim finish"  # from the folder, after the launcher had gone
        if timed_out:
            metrics["wall_timeout"] = {"limit_s": self.o.wall_timeout_s, "reached_in": "metrics",
                                       "note": "metrics not computed from the log: run `auvsim finish RUN_DIR`"}
            if metrics["status"] == "ok":  # a run whose metrics were not computed cannot be judged
                metrics["status"] = "failed"
                metrics["reason"] = (f"{self._wall_limit_text()} while the metrics were computed (the run itself "
                                     f"had ended: {metrics['reason']})")
            if not self.o.quiet:
                print(f"auvsim: {self._wall_limit_text()} while computing the metrics: metrics.json holds the run's "
                      f"outcome only; `auvsim finish {run_dir}` computes the rest", file=sys.stderr)
        timing = run_dir / "timing.json"
        if timing.exists():
            try:
                metrics["clock_timing"] = json.loads(timing.read_text())
            except ValueError:
                pass
        status, reason = (metrics["status"], metrics["reason"]) if timed_out else self._judge(metrics)
        tmp = run_dir / "metrics.json.tmp"
        tmp.write_text(json.dumps(metrics, indent=2))
        tmp.replace(run_dir / "metrics.json")  # whole or not at all
        pending = (["summary plot"] if plot else []) + (["recording"] if build_rrd else [])
        try:
            self.wrap_up = "extras"
            if self.skip_signal is not None or timed_out:
                raise _SkipRest(self.skip_signal or "wall-time limit")
            if plot:
                try:
                    title = f"{self.s.name}: {self.s.description}" if self.s.description else self.s.name
                    summary_plot(log, run_dir / "summary.png", title, self.o.channel_prefix)
                except Exception as e:  # noqa: BLE001
                    print(f"auvsim: summary plot failed: {e}", file=sys.stderr)
                pending.remove("summary plot")
            if build_rrd:
                # Recording after the run (or the live recorder did not get to write one): same layout.
                from viz.replay import ReplayInputError, build_recording
                try:
                    build_recording(run_dir, rrd, channel_prefix=self.o.channel_prefix)
                except ReplayInputError as e:
                    if e.exit_code == 1:  # the run ended before the plant published anything
                        print("auvsim: no recording: the log holds none of the recorded channels (the run ended "
                              "before the plant published)", file=sys.stderr)
                    else:
                        print(f"auvsim: building the recording from the log failed: {e}", file=sys.stderr)
                except Exception as e:  # noqa: BLE001
                    print(f"auvsim: building the recording from the log failed: {e}", file=sys.stderr)
                pending.remove("recording")
        except _SkipRest as e:
            self.wrap_up = "done"  # no further signal interrupts the clean-up below
            self.skip_signal = self.skip_signal or str(e)
            for part, path in (("summary plot", run_dir / "summary.png"), ("recording", rrd)):
                if part in pending:
                    path.unlink(missing_ok=True)  # a partial file is no file
            if pending:
                print(f"auvsim: {self.skip_signal}: skipped the {' and '.join(pending)}; metrics.json is "
                      + ("written (the run's outcome, no metrics from the log)" if timed_out else "complete"),
                      file=sys.stderr)
                metrics["skipped"] = {"parts": pending, "by": self.skip_signal}  # said in metrics.json too
                if self.skip_signal == "wall-time limit" and "wall_timeout" not in metrics:
                    metrics["wall_timeout"] = {"limit_s": self.o.wall_timeout_s, "reached_in": "extras"}
                tmp.write_text(json.dumps(metrics, indent=2))
                tmp.replace(run_dir / "metrics.json")
        finally:
            self.wrap_up = "done"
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
    def __init__(self, reason: str, *procs: Proc) -> None:
        super().__init__(reason)
        self.reason = reason
        self.procs = list(procs)  # whose logs tell more


class _WallTimeout(BaseException):
    """Raised by the SIGALRM handler while the metrics are computed past the wall-time limit."""


class _SkipRest(BaseException):
    """Raised by the signal handler in the plot and recording part of the wrap-up: skip the rest.
    Not an Exception, so no `except Exception` on the way swallows it."""
