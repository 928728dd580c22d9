"""The end of a run: --wall-timeout-s bounds the whole command (the wrap-up included), and
`auvsim finish` makes metrics.json of a folder whose launcher was killed."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import auvsim_command, scenario, wait_for

# A lockstep open loop at 100 Hz runs about 40-100x real time here, so a 3600 s scenario outlasts
# every limit below; its log grows by about 100 ticks a wall second, whose metrics, plot and
# recording take longer than the run did (measured: a 5 s limit, 186 s simulated, the command
# ended after 17 s before the limit covered the wrap-up).
LONG = scenario("long_run", 3600.0, commands={"stern": 0.2}, control_period_s=0.01)


def test_the_wall_time_limit_covers_the_wrap_up(runner):
    """A run stopped by --wall-timeout-s: the command ends soon after the limit, metrics.json is
    written first and says the limit was reached, the plot and the recording are skipped with a
    message. Allowance over the limit: the interpreter's start before the limit counts (about
    1-2 s here under load), stopping the processes (the participants' 3 s grace at most, the
    plant's final tick), the minimal metrics.json: 6 s in all."""
    limit_s = 8.0
    path = runner.write(LONG)
    started = time.monotonic()
    p = subprocess.run([*auvsim_command(), "run", str(path), "--runs-dir", str(runner.runs_dir), "--print-run-dir",
                        "--wall-timeout-s", str(limit_s)], capture_output=True, text=True, timeout=120,
                       stdin=subprocess.DEVNULL)
    took = time.monotonic() - started
    assert p.returncode == 1, p.stderr
    run_dir = Path(p.stdout.strip().splitlines()[-1])
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["status"] == "failed" and "wall-time limit of 8 s reached" in metrics["reason"]
    assert metrics["wall_timeout"]["limit_s"] == limit_s
    assert "auvsim finish" in p.stderr and "skipped" in p.stderr, p.stderr
    assert not (run_dir / "summary.png").exists() and not (run_dir / "recording.rrd").exists()
    assert took < limit_s + 6.0, f"the command took {took:.1f} s with a {limit_s:g} s limit"


def _children_of(run_dir: Path) -> list[int]:
    """Pids of processes whose command line names the run folder (the run's children)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cmd = (entry / "cmdline").read_bytes()
                state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
            except OSError:
                continue
            if str(run_dir).encode() in cmd and state != "Z":
                pids.append(int(entry.name))
    return pids


def test_auvsim_finish_gives_metrics_of_a_run_whose_launcher_was_killed(runner):
    """SIGKILL of the launcher mid-run (by its pid): its children stop by themselves (parent-death
    signal), no metrics.json is left; `auvsim finish RUN_DIR` writes it from the log, marked as
    not ended normally, with the simulated time the log reached."""
    proc = subprocess.Popen(runner.argv(runner.write(LONG)), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL)
    try:
        log = wait_for(lambda: next((p for p in runner.runs_dir.glob("*/logs/plant.log")
                                     if p.read_text(errors="replace").count("plant: progress t = ") >= 2), None),
                       60.0, "two progress lines of the plant", proc)
        os.kill(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    run_dir = log.parent.parent
    wait_for(lambda: not _children_of(run_dir), 10.0, "the end of the run's children")
    assert not (run_dir / "metrics.json").exists()
    p = subprocess.run([*auvsim_command(), "finish", str(run_dir), "--no-recording"], capture_output=True, text=True,
                       timeout=120, stdin=subprocess.DEVNULL)
    assert p.returncode == 1, p.stderr  # the run did not end normally: not ok
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["status"] == "failed" and "did not end normally" in metrics["reason"], metrics["reason"]
    assert metrics["finished_by"] == "auvsim finish"
    assert metrics["run_id"] == json.loads((run_dir / "run.json").read_text())["run_id"]
    assert 0.0 < metrics["sim_time_s"] < 3600.0
    assert metrics["energy_J"]["total"] > 0.0
    assert (run_dir / "summary.png").exists() and not (run_dir / "recording.rrd").exists()


def test_auvsim_finish_of_a_finished_run_gives_the_same_metrics(runner):
    run = runner.run(scenario("finish_again", 2.0, commands={"stern": 0.2}))
    before = run.metrics
    (run.run_dir / "metrics.json").unlink()
    p = subprocess.run([*auvsim_command(), "finish", str(run.run_dir), "--quiet"], capture_output=True, text=True,
                       timeout=120, stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stderr
    after = json.loads((run.run_dir / "metrics.json").read_text())
    assert after["status"] == "ok" and "auvsim finish" in after["reason"]
    for key in ("sim_time_s", "energy_J", "run_id", "seed"):
        assert after[key] == before[key], key


def test_auvsim_finish_of_a_folder_that_is_no_run_folder_exits_2(tmp_path):
    p = subprocess.run([*auvsim_command(), "finish", str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "scenario.resolved.yaml" in p.stderr
