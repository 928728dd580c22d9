"""kill -9 of the launcher of a run going inside a sweep's worker (the worker runs the launcher
in its own process): nothing of that run is left, checked by pid, by process group and by
network namespace; the sweep goes on and the run is a failed row."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import yaml

from conftest import REPO, auvsim_command, wait_for
from process_table import descendants, live_processes

BASE = REPO / "scenarios" / "cs3_buoyancy_0.yaml"  # lockstep at 100 Hz
LEFT_WAIT_S = 10.0  # the kernel's signals to the run's processes take a moment to be acted on


def test_kill_9_of_a_running_runs_launcher_in_a_sweep_worker_leaves_nothing_of_the_run(tmp_path):
    sweep = tmp_path / "s.yaml"  # the first run goes for 30 min of simulated time: it is killed first
    sweep.write_text(yaml.safe_dump({"base": str(BASE), "grid": {"duration_s": [1800, 1]}}, sort_keys=False))
    runs = tmp_path / "runs"
    proc = subprocess.Popen([*auvsim_command(), "sweep", str(sweep), "--runs-dir", str(runs), "-j", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    try:
        wait_for(lambda: any("plant: progress t = " in p.read_text(errors="replace")
                             for p in runs.glob("*/*/logs/plant.log")), 90.0, "the first run's progress", proc)
        (pid_file,) = runs.glob("*/.control/0.pid")
        launcher = int(pid_file.read_text().split()[0])  # the worker, which runs the run's launcher
        procs = live_processes()
        run = descendants(launcher, procs)
        own_netns = os.readlink("/proc/self/ns/net")
        namespaces = {i.netns for i in run.values() if i.netns != own_netns}
        groups = {i.pgid for i in run.values()} - {procs[launcher].pgid, os.getpgid(0)}
        assert len(namespaces) == 1, run  # the run's network namespace
        assert len(run) >= 5, run  # at least its agent, logger, plant, references and autopilot
        os.kill(launcher, signal.SIGKILL)
        deadline = time.monotonic() + LEFT_WAIT_S
        while True:
            now = live_processes()  # a pid, group or namespace inode reused by a process started since is not ours
            left = [p for p, info in run.items() if p in now and now[p].start == info.start]
            in_groups = [p for p, info in now.items() if info.pgid in groups and p not in run]
            in_namespaces = [p for p, info in now.items() if info.netns in namespaces]
            if not (left or in_groups or in_namespaces) or time.monotonic() > deadline:
                break
            time.sleep(0.1)
        assert not left, f"processes of the killed run left: {[(p, now[p]) for p in left]}"
        assert not in_groups, f"processes left in the run's process groups: {in_groups}"
        assert not in_namespaces, f"processes left in the run's network namespace: {in_namespaces}"
        out, err = proc.communicate(timeout=120)  # the sweep goes on: the second run
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 1, err
    (table,) = runs.glob("*/sweep.json")
    killed, short = json.loads(table.read_text())
    assert killed["status"] == "failed" and "died while the run went" in killed["reason"], killed
    assert short["status"] == "ok", short  # the sweep went on
    assert len([d for d in runs.glob("*/*") if d.is_dir() and not d.name.startswith(".")]) == 2  # not run again
