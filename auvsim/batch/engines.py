"""Where a sweep's runs go: a process pool on this machine (concurrent.futures), or Ray tasks on a
cluster or a local Ray. Either way one run is one call of `run_task` in a worker process, which
calls auvsim.run_scenario; the run keeps its isolation (its own network namespace; its processes
die with the worker: PR_SET_PDEATHSIG) and its wall-time limit (RunOptions.wall_timeout_s).

Cancelling (Ctrl-C, or a run past its limit and a grace): the sweep writes CANCEL in its control
folder, so a worker starts no further run, and sends SIGINT to the worker of every running run
(its pid is in the control folder while it runs): the run's launcher stops its processes in order
and writes metrics.json as on a Ctrl-C of `auvsim run`, and the worker returns that row. A worker still there after the grace gets
SIGKILL, and the run's processes SIGTERM from the kernel with it.
"""
from __future__ import annotations

import os
import signal
import socket
import sys
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Optional

CANCEL_FILE = "CANCEL"


@dataclass
class Task:
    """One run, as a worker gets it (plain values: it crosses to another process or machine)."""
    index: int
    scenario_file: str
    runs_dir: str
    control_dir: str
    recorder: str
    plots: bool
    wall_timeout_s: float
    keep: str
    log_rate_hz: float
    claim_cpu: bool       # a lockstep run confined to one CPU: wait until one is free (claim_lockstep_cpu)
    own_process: bool = False  # run it in a process of its own (main thread: the launcher's signal handlers)
    resolved: Optional[object] = None  # the variant already validated (auvsim.schema.ResolvedScenario), its
    #                                    path scenario_file's: the worker runs it without reading the file again


# ----------------------------------------------------------------------------- in the worker

def _warm() -> None:
    """A pool worker's start: a session of its own (a Ctrl-C at the terminal reaches the sweep,
    which cancels in order, not every worker at once) and the launcher and schema imported once."""
    os.setsid()
    import ctypes
    ctypes.CDLL(None).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG: the worker ends when the pool's server does
    import auvsim.launcher  # noqa: F401
    import auvsim.metrics  # noqa: F401
    import auvsim.schema  # noqa: F401


def _in_own_process(task: Task) -> dict:
    """run_task in a child process of its own session (`python -m auvsim.batch.engines TASK`), whose
    main thread runs the launcher with its signal handlers: a Ray task runs off its worker's main
    thread, where the launcher can install none, and Ray's own end a run without its metrics. The
    child writes its pid file, so a cancel's SIGINT reaches its launcher; it ends with its parent."""
    import dataclasses
    import json
    import subprocess
    control = Path(task.control_dir)
    if not control.is_dir():  # a cluster node without the sweep's folder: a control folder of its own
        import tempfile
        control = Path(tempfile.mkdtemp(prefix="auvsim-sweep-task-"))
    result_file = control / f"{task.index}.result.json"
    child = subprocess.Popen([sys.executable, "-m", "auvsim.batch.engines",
                              json.dumps(dataclasses.asdict(dataclasses.replace(task, resolved=None))
                                         | {"own_process": False, "control_dir": str(control)})],
                             stdin=subprocess.DEVNULL, start_new_session=True, preexec_fn=_die_with_parent)
    try:
        code = child.wait()
    finally:
        if child.poll() is None:  # this worker is being stopped: take the run down with it
            child.kill()
            child.wait()
    try:
        return json.loads(result_file.read_text())
    except (OSError, ValueError):
        return {"index": task.index, "status": "failed", "host": socket.gethostname(),
                "reason": f"the run's process ended with status {code} and no result"}
    finally:
        result_file.unlink(missing_ok=True)


def _die_with_parent() -> None:
    """In the run's process before exec: SIGTERM when its parent ends (PR_SET_PDEATHSIG), and the
    signals a Ray worker's threads block or ignore given back (a mask and SIG_IGN outlive exec), so
    a cancel's SIGINT reaches the launcher and the launcher's SIGTERM its processes."""
    import ctypes
    ctypes.CDLL(None).prctl(1, signal.SIGTERM)
    signal.pthread_sigmask(signal.SIG_SETMASK, [])
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)


def run_task(task: Task) -> dict:
    """Runs one variant; returns {index, status, reason, metrics, run_dir, log, host, wall_s (from the
    call, the wait for a CPU included), cpu_wait_s (that wait; lockstep runs on one CPU)}. Never
    raises for a run that fails: a refused or broken run is a result with its reason."""
    if task.own_process:
        return _in_own_process(task)
    t0 = time.monotonic()
    host = socket.gethostname()
    control = Path(task.control_dir)
    out = {"index": task.index, "status": "failed", "reason": "", "metrics": {}, "run_dir": None, "log": None,
           "host": host, "wall_s": 0.0}
    if (control / CANCEL_FILE).exists():  # the pool had queued it before the sweep was cancelled
        return out | {"reason": "cancelled before it started", "cancelled": True}
    pid_file = control / f"{task.index}.pid"
    try:
        pid_file.write_text(f"{os.getpid()} {host}\n")  # how a cancel finds this run's worker
    except OSError:  # no control folder here (a cluster node without the sweep's folder): no signal, ray.cancel
        pass
    try:
        import auvsim
        from auvsim.launcher import RunCancelled, RunRefused
        from auvsim.schema import ScenarioError
        try:  # the run's own limit, and the sweep's guard (the .run file), count from its claim of a CPU,
            #    which it waits for up to that limit
            result = auvsim.run_scenario(task.resolved or task.scenario_file, runs_dir=task.runs_dir, quiet=True,
                                         recorder=task.recorder, plots=task.plots, wall_timeout_s=task.wall_timeout_s,
                                         claim_wait_s=task.wall_timeout_s if task.claim_cpu else None,
                                         stop_file=control / CANCEL_FILE, started_file=control / f"{task.index}.run")
        except RunCancelled:  # a cancel while it waited for a CPU: it never started
            return out | {"reason": "cancelled before it started", "cancelled": True,
                          "wall_s": round(time.monotonic() - t0, 3)}
        except (RunRefused, ScenarioError) as e:
            return out | {"reason": f"refused: {e}", "wall_s": round(time.monotonic() - t0, 3)}
        if "cpu_wait_s" in result.metrics:
            out["cpu_wait_s"] = result.metrics["cpu_wait_s"]
        log = Path(result.run_dir) / "bus.lcmlog"
        if task.keep == "metrics" and log.exists():
            from auvsim.batch.thin import THIN_LOG, thin_log
            thin_log(log, log.with_name(THIN_LOG), task.log_rate_hz)
            log.unlink()
            log = log.with_name(THIN_LOG)
        return out | {"status": result.status, "reason": result.reason, "metrics": result.metrics,
                      "run_dir": str(result.run_dir), "log": str(log) if log.exists() else None,
                      "wall_s": round(time.monotonic() - t0, 3)}
    except Exception as e:  # noqa: BLE001 - one broken run must not take the sweep down
        return out | {"reason": f"{type(e).__name__}: {e}", "wall_s": round(time.monotonic() - t0, 3)}
    finally:
        pid_file.unlink(missing_ok=True)
        (control / f"{task.index}.run").unlink(missing_ok=True)


# ----------------------------------------------------------------------------- in the sweep

def running_pids(control: Path) -> dict[int, int]:
    """{task index: worker pid} of the runs going on this host now."""
    host = socket.gethostname()
    out = {}
    for f in control.glob("*.pid"):
        try:
            pid, where = f.read_text().split()
            if where == host:
                out[int(f.stem)] = int(pid)
        except (OSError, ValueError):
            continue
    return out


def run_started(control: Path, index: int) -> Optional[float]:
    """When run `index` started after its wait for a CPU [time.time() s], or None if it has not."""
    try:
        return (control / f"{index}.run").stat().st_mtime
    except OSError:
        return None


def _signal(pid: int, sig: int) -> None:
    try:
        os.kill(pid, sig)
    except ProcessLookupError:
        pass


class PoolEngine:
    """`jobs` worker processes of concurrent.futures on this machine."""

    name = "process pool"

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs
        self.pool: Optional[ProcessPoolExecutor] = None
        self.futures: dict[Future, Task] = {}
        self.killed: dict[int, str] = {}   # task index: why its worker was killed

    def _new_pool(self) -> ProcessPoolExecutor:
        import multiprocessing
        # forkserver: workers that start clean (not copies of a sweep with threads and open sockets),
        # forked from a server that has imported the launcher once
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(["auvsim.launcher", "auvsim.metrics", "auvsim.batch.engines"])
        return ProcessPoolExecutor(self.jobs, mp_context=context, initializer=_warm)

    def describe(self) -> str:
        return f"{self.jobs} worker process{'es' if self.jobs != 1 else ''} on this machine"

    def submit_all(self, tasks: list[Task]) -> None:
        self.pool = self._new_pool()
        self.futures = {self.pool.submit(run_task, t): t for t in tasks}

    def results(self, control: Path, guard_s: float) -> Iterator[dict]:
        """Each result as it comes; a worker past its run's limit plus `guard_s` is killed, its run a
        failed row; when that breaks the pool, the runs it held that were not killed go to a new one."""
        while self.futures:
            done, _ = wait(list(self.futures), timeout=0.25, return_when=FIRST_COMPLETED)
            broken = []
            for f in done:
                task = self.futures.pop(f)
                try:
                    yield f.result()
                except BrokenProcessPool:
                    broken.append(task)
                except Exception as e:  # noqa: BLE001
                    yield {"index": task.index, "status": "failed", "reason": f"{type(e).__name__}: {e}"}
            if broken:
                yield from self._after_break(broken, control)
            self._guard(control, guard_s)

    def _after_break(self, broken: list[Task], control: Path) -> Iterator[dict]:
        """A killed worker breaks the whole pool: the killed run is a row, the others run again. A
        run whose worker died while it ran (its pid file is left: the guard's kill, or a kill -9 or
        the OOM killer from outside) is a failed row too, never run again."""
        pending = broken + list(self.futures.values())
        self.futures.clear()
        self.pool.shutdown(wait=True, cancel_futures=True)
        died = running_pids(control)
        again = []
        for t in pending:
            if t.index in self.killed:
                yield {"index": t.index, "status": "failed", "reason": self.killed[t.index]}
            elif t.index in died:
                (control / f"{t.index}.pid").unlink(missing_ok=True)
                (control / f"{t.index}.run").unlink(missing_ok=True)
                yield {"index": t.index, "status": "failed", "host": socket.gethostname(),
                       "reason": f"its worker (pid {died[t.index]}) died while the run went (killed from outside?); "
                                 f"the run's processes ended with it"}
            else:
                again.append(t)
        if again:
            self.pool = self._new_pool()
            self.futures = {self.pool.submit(run_task, t): t for t in again}

    def _guard(self, control: Path, guard_s: float) -> None:
        now = time.time()
        for index, pid in running_pids(control).items():
            started = run_started(control, index)
            task = next((t for t in self.futures.values() if t.index == index), None)
            if started is not None and task is not None and index not in self.killed and \
                    now - started > task.wall_timeout_s + guard_s:
                self.killed[index] = (f"timed out: its worker was still running {now - started:.0f} s after it "
                                      f"started (limit {task.wall_timeout_s:g} s + {guard_s:g} s), and was killed")
                _signal(pid, signal.SIGKILL)

    def cancel(self, control: Path, grace_s: float) -> Iterator[dict]:
        """Stops the sweep: nothing new starts, running runs get SIGINT (their launchers stop them and
        write their metrics), their results are gathered for `grace_s`; then SIGKILL."""
        (control / CANCEL_FILE).touch()
        for f in list(self.futures):
            if f.cancel():
                self.futures.pop(f)
        for pid in running_pids(control).values():
            _signal(pid, signal.SIGINT)  # as a Ctrl-C to `auvsim run`: "interrupted by the user (SIGINT)"
        deadline = time.monotonic() + grace_s
        while self.futures and time.monotonic() < deadline:
            done, _ = wait(list(self.futures), timeout=0.25, return_when=FIRST_COMPLETED)
            for f in done:
                task = self.futures.pop(f)
                try:
                    yield f.result()
                except Exception:  # noqa: BLE001 - cancelled or broken: no row for it
                    continue
        self.close(kill=True)

    def close(self, kill: bool = False) -> None:
        if self.pool is None:
            return
        if kill:
            for p in list(getattr(self.pool, "_processes", {}).values()):  # the pool's workers, by pid
                _signal(p.pid, signal.SIGKILL)
        self.pool.shutdown(wait=True, cancel_futures=True)
        self.pool = None


class RayEngine:
    """One Ray task per run, on the cluster at `address` (or RAY_ADDRESS), or on a local Ray this
    sweep starts (127.0.0.1, no dashboard, usage statistics off) when there is no address."""

    name = "ray"

    def __init__(self, jobs: int, address: Optional[str]) -> None:
        os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
        self.address = address or os.environ.get("RAY_ADDRESS") or None
        if not self.address:
            # A single-node Ray: its node address is the loopback one (ray_constants.ENABLE_RAY_CLUSTER
            # off), which its servers bind to; read when ray is imported. ray.init's _node_ip_address
            # turns 127.0.0.1 into the machine's reachable address.
            os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
        import ray
        self.ray = ray
        self.jobs = jobs
        if self.address:
            ray.init(address=self.address, log_to_driver=False, logging_level="WARNING")
            self.how = f"the Ray cluster at {self.address}"
        else:
            ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False, logging_level="WARNING")
            self.how = f"a local Ray started for this sweep on 127.0.0.1 ({jobs} CPUs, no dashboard)"
        self.remote = ray.remote(num_cpus=1, max_retries=0)(run_task)
        self.refs: dict = {}
        self.killed: dict[int, str] = {}

    def describe(self) -> str:
        return self.how

    def submit_all(self, tasks: list[Task]) -> None:
        import dataclasses
        self.refs = {self.remote.remote(dataclasses.replace(t, own_process=True)): t for t in tasks}

    def _get(self, ref, task: Task) -> Optional[dict]:
        try:
            return self.ray.get(ref)
        except Exception as e:  # noqa: BLE001 - a task that died or was cancelled
            if task.index in self.killed:
                return {"index": task.index, "status": "failed", "reason": self.killed[task.index]}
            return {"index": task.index, "status": "failed", "reason": f"ray: {type(e).__name__}: {e}"}

    def results(self, control: Path, guard_s: float) -> Iterator[dict]:
        while self.refs:
            done, _ = self.ray.wait(list(self.refs), num_returns=1, timeout=0.25)
            for ref in done:
                yield self._get(ref, self.refs.pop(ref))
            now = time.time()
            running = running_pids(control)
            for ref, task in self.refs.items():
                if task.index in running:
                    started = run_started(control, task.index)
                    if started is not None and task.index not in self.killed and \
                            now - started > task.wall_timeout_s + guard_s:
                        self.killed[task.index] = (f"timed out: its Ray task was still running {now - started:.0f} s "
                                                   f"after it started (limit {task.wall_timeout_s:g} s + "
                                                   f"{guard_s:g} s), and was cancelled")
                        self.ray.cancel(ref, force=True)

    def cancel(self, control: Path, grace_s: float) -> Iterator[dict]:
        (control / CANCEL_FILE).touch()
        running = running_pids(control)
        for ref, task in list(self.refs.items()):
            if task.index not in running:
                self.ray.cancel(ref, force=False)  # not started: it never will
        for pid in running.values():
            _signal(pid, signal.SIGINT)
        deadline = time.monotonic() + grace_s
        while self.refs and time.monotonic() < deadline:
            done, _ = self.ray.wait(list(self.refs), num_returns=1, timeout=0.25)
            for ref in done:
                task = self.refs.pop(ref)
                try:
                    yield self.ray.get(ref)
                except Exception:  # noqa: BLE001 - cancelled: no row
                    continue
        for ref in self.refs:
            self.ray.cancel(ref, force=True)
        self.refs.clear()
        self.close()

    def close(self, kill: bool = False) -> None:
        if self.ray.is_initialized():
            self.ray.shutdown()


def make_engine(name: str, jobs: int, ray_address: Optional[str]):
    if name == "ray":
        return RayEngine(jobs, ray_address)
    return PoolEngine(jobs)


def default_jobs() -> int:
    """The CPUs this process may use."""
    return len(os.sched_getaffinity(0))


def note(text: str) -> None:
    print(f"auvsim sweep: {text}", file=sys.stderr, flush=True)


def _main(argv: list[str]) -> int:
    """A run in a process of its own (_in_own_process): the task as JSON; the result to
    <control>/<index>.result.json."""
    import json
    task = Task(**json.loads(argv[0]))
    result = run_task(task)
    path = Path(task.control_dir) / f"{task.index}.result.json"
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(result))
    tmp.replace(path)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
