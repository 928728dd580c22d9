"""Start-up: the checks before anything starts (check_run), the CPU claims, the run id, the bus
the launcher joins (a private namespace's agent or DirectBus), and the handshakes: AUVSIM_RUN
announced from before the first process, heartbeats awaited (Handshakes, a stage of its own)."""
from __future__ import annotations

import errno
import fcntl
import math
import os
import stat
import tempfile
import time
from pathlib import Path
from typing import IO, TYPE_CHECKING, Optional

import lcm

from auv import heartbeat_t, nav_t, run_info_t, sim_clock_t
from auvbus.channels import AUVSIM_RUN, DEFAULT_LCM_URL
from auvbus.runid import run_id_accepted
from auvsim.launcher.console import ended_text, interrupted_text
from auvsim.launcher.procs import _Abort
from auvsim.schema import ResolvedScenario

if TYPE_CHECKING:
    from auvsim.launcher.run_folder import RunOptions
    from auvsim.launcher.state import RunState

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

CLAIM_POLL_S = 0.05  # how often a run waiting for a free CPU tries the claims again [s]


def cpu_claim_applies(setting: str) -> bool:
    """Whether claim_lockstep_cpu(setting) takes a claim at all ('one', on more than one CPU)."""
    return setting == "one" and len(os.sched_getaffinity(0)) >= 2


def wait_for_cpu_claim(setting: str, wait_s: float, stop=lambda: None
                       ) -> tuple[Optional[set[int]], Optional[IO], float]:
    """claim_lockstep_cpu, waiting up to `wait_s` for a CPU when every one is claimed (a sweep's
    run waits rather than run unconfined beside another): (cpus, claim, seconds waited). The claim
    is taken as the wait ends, so no other run can take the CPU between. RunRefused when the wait
    runs out; RunCancelled when `stop()` gives a reason (a signal, a cancelled sweep) first."""
    t0 = time.monotonic()
    while True:
        cpus, claim = claim_lockstep_cpu(setting)
        if claim is not None or not cpu_claim_applies(setting):
            return cpus, claim, time.monotonic() - t0
        why = stop()
        if why:
            raise RunCancelled(f"{why} while waiting for a free CPU (clock.lockstep_cpus: one)")
        if time.monotonic() - t0 > wait_s:
            raise RunRefused(f"timed out after {wait_s:g} s waiting for a free CPU (every CPU is claimed by "
                             f"other lockstep runs; clock.lockstep_cpus: one)")
        time.sleep(CLAIM_POLL_S)

def new_run_id() -> int:
    """A random nonzero 63-bit run id (a positive int64), from the operating system's generator."""
    while True:
        run_id = int.from_bytes(os.urandom(8), "big") >> 1
        if run_id:
            return run_id

class RunRefused(ValueError):
    """A run that must not start (bad options for this scenario); nothing was started."""

class RunCancelled(RunRefused):
    """A run stopped before it started (a signal or a cancelled sweep while it waited for a CPU)."""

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


class Handshakes:
    """The launcher's words on the bus before and around the run: AUVSIM_RUN announced, the
    heartbeats and an external plant's clock heard, the waits for them. Its state is what it
    heard; the rest it reads from the run context."""

    def __init__(self, run: "RunState") -> None:
        self.run = run
        self.announcing = True                 # until the run's processes have been stopped
        self.last_announce = -math.inf         # when AUVSIM_RUN was last published [monotonic s]
        self.heartbeats: dict[str, heartbeat_t] = {}
        self.heartbeat_wall: dict[str, float] = {}  # monotonic time each name was last heard
        self.last_clock: Optional[sim_clock_t] = None  # an external plant's last SIM_CLOCK of this run
        self.foreign_clocks = 0                # SIM_CLOCKs of another run id heard (external plant)
        self.nav_utime = -1                    # tick_on nav: the newest AUV_NAV utime heard [us]

    def run_info(self) -> run_info_t:
        """What AUVSIM_RUN says about this run."""
        r, s = self.run, self.run.scenario
        info = run_info_t()
        info.run_id = r.run_id
        info.scenario = Path(r.resolved.path).name
        info.duration_us = round(s.duration_s * 1e6)
        info.control_period_us = round(s.clock.control_period_s * 1e6)
        info.mode = run_info_t.MODE_LOCKSTEP if s.clock.mode == "lockstep" else run_info_t.MODE_REALTIME
        info.participants = list(r.lockstep_participants)
        info.num_participants = len(info.participants)
        return info

    def announce(self, lc, period_s: float = 1.0) -> None:
        """AUVSIM_RUN about once a wall second while the run goes (from before its first process)."""
        now = time.monotonic()
        if self.announcing and now - self.last_announce >= period_s:
            lc.publish(self.run.options.channel_prefix + AUVSIM_RUN, self.run_info().encode())
            self.last_announce = now

    def on_clock(self, _ch: str, data: bytes) -> None:
        """SIM_CLOCK of an external plant: the last one of this run (another run id is not ours)."""
        try:
            clock = sim_clock_t.decode(data)
        except Exception:  # noqa: BLE001
            return
        if run_id_accepted(self.run.run_id, clock.run_id):
            self.last_clock = clock
        else:
            self.foreign_clocks += 1

    def on_nav(self, _ch: str, data: bytes) -> None:
        """AUV_NAV of an external plant without a clock (tick_on nav): the newest utime."""
        try:
            self.nav_utime = max(self.nav_utime, nav_t.decode(data).utime)
        except Exception:  # noqa: BLE001
            return

    def on_heartbeat(self, _ch: str, data: bytes) -> None:
        try:
            hb = heartbeat_t.decode(data)
        except Exception:  # noqa: BLE001
            return
        self.heartbeats[hb.name] = hb
        self.heartbeat_wall[hb.name] = time.monotonic()

    def wait(self, lc, cond, timeout_s: float, what: str, tick=None, poll_ms: int = 20) -> None:
        """Handles the bus until cond() holds; _Abort on a signal, a process that ended, the
        wall-time limit or `timeout_s`."""
        deadline = time.monotonic() + timeout_s
        while not cond():
            if self.run.interrupted:
                raise _Abort(interrupted_text(self.run.interrupted))
            for p in self.run.procs:
                if p.poll() is not None:
                    raise _Abort(f"{p.name} {ended_text(p.exit_status)} while waiting for {what}", p)
            if time.monotonic() > self.run.deadline:
                raise _Abort(self.run.wall_limit_text() + f" while waiting for {what}")
            if time.monotonic() > deadline:
                raise _Abort(f"timed out after {timeout_s:.0f} s waiting for {what}")
            if tick:
                tick()
            self.announce(lc)
            try:
                lc.handle_timeout(poll_ms)
            except OSError:  # a signal interrupted the wait (EINTR): the loop checks it; the deadline bounds it
                continue
