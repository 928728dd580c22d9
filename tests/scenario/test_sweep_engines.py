"""Sweeps through their engines (the `auvsim sweep` command, short scenarios): -j 1 and -j 2 give
the same table, Ray's local mode too; a failing or timed-out variant does not stop the others;
Ctrl-C cancels a sweep and leaves no process (by pid, process group and network namespace) and
keeps the table of what ran."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml

from conftest import REPO, auvsim_command, wait_for
from process_table import cmdline, descendants, live_processes, now_ticks

BASE = REPO / "scenarios" / "cs3_buoyancy_0.yaml"  # case study 3: a depth step, lockstep at 100 Hz
SWEEP_TIMEOUT_S = 180.0
# Where and how fast a run went: the only columns that may differ between two engines or -j.
HOST_COLUMNS = {"realtime_x", "wall_s", "cpu_wait_s", "host", "run_dir", "log"}


def _sweep_file(tmp_path: Path, body: dict, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump({"base": str(BASE)} | body, sort_keys=False))
    return path


def _run(path: Path, runs: Path, *args: str, timeout_s: float = SWEEP_TIMEOUT_S) -> subprocess.CompletedProcess:
    return subprocess.run([*auvsim_command(), "sweep", str(path), "--runs-dir", str(runs), *args],
                          capture_output=True, text=True, timeout=timeout_s, stdin=subprocess.DEVNULL)


def _rows(runs: Path) -> list[dict]:
    (table,) = runs.glob("*/sweep.json")
    return json.loads(table.read_text())


def _without_host(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in HOST_COLUMNS} for r in rows]


# Two seeds, and a heave RMS limit the 1 s run cannot meet for one of them: the depth step is 1 m
# (cs3_buoyancy_0: from 2 m to 3 m) and a 95 kg vehicle does not cover it in 1 s, so the RMS of
# the depth error over the run is near 1 m, far above 1 mm. The run fails by its success
# criteria after it has run (metrics and all), the other goes on.
SMALL = {"grid": {"duration_s": [1], "success.tracking_rms_max.heave_m": [10.0, 0.001]},
         "replicates": {"count": 1, "seed": 3}}


@pytest.fixture(scope="module")
def small_sweeps(tmp_path_factory) -> tuple[Path, Path, list]:
    """The SMALL sweep file, and its sweep at -j 1 and -j 2 (the Ray test compares with them)."""
    tmp_path = tmp_path_factory.mktemp("small")
    path = _sweep_file(tmp_path, SMALL)
    done = [_run(path, tmp_path / "j1", "-j", "1"), _run(path, tmp_path / "j2", "-j", "2")]
    return path, tmp_path, done


def test_minus_j_1_and_2_give_the_same_table_and_a_failing_variant_stops_none(small_sweeps):
    path, tmp_path, (one, two) = small_sweeps
    for p in (one, two):
        assert p.returncode == 1, p.stderr  # one variant failed
        assert "2/2 done, 1 failed" in p.stderr, p.stderr
    rows_1, rows_2 = _rows(tmp_path / "j1"), _rows(tmp_path / "j2")
    assert _without_host(rows_1) == _without_host(rows_2)
    ok, failed = rows_1
    assert ok["status"] == "ok" and ok["variant"] == 0 and ok["energy_J"] > 0
    assert failed["status"] == "failed" and "success criteria not met" in failed["reason"]
    assert failed["energy_J"] == ok["energy_J"]  # the same run, judged by another limit
    assert ok["seed"] == failed["seed"] and ok["replicate"] == 0
    for r in rows_2:
        assert Path(r["run_dir"], "metrics.json").exists() and Path(r["log"]).name == "bus.lcmlog"
    (csv_file,) = (tmp_path / "j2").glob("*/sweep.csv")
    header = csv_file.read_text().splitlines()[0].split(",")
    assert header[:4] == ["duration_s", "success.tracking_rms_max.heave_m", "variant", "point"]
    assert header[-3:] == ["reason", "run_dir", "log"]
    (summary,) = (tmp_path / "j2").glob("*/summary.json")
    points = json.loads(summary.read_text())
    assert [p["runs"] for p in points] == [1, 1] and points[0]["energy_J_std"] == 0.0


def test_a_run_past_its_wall_time_limit_is_a_row_with_its_reason_and_the_others_run(tmp_path):
    path = _sweep_file(tmp_path, {"grid": {"duration_s": [1, 1800]}, "keep": "metrics", "timeout_s": 4})
    p = _run(path, tmp_path / "runs", "-j", "2")
    assert p.returncode == 1, p.stderr
    short, long = _rows(tmp_path / "runs")
    assert short["status"] == "ok" and Path(short["log"]).name == "bus.thin.lcmlog"
    assert not Path(short["run_dir"], "bus.lcmlog").exists()
    # the thinned log: AUV_STATE every 0.1 s of simulated time (10 Hz, the default rate, from the
    # 100 Hz ticks), the run's own (read_log keeps only the run id's messages), drawable as any log
    from auvbus.eventlog import read_log
    t_us = [m.utime for m in read_log(Path(short["log"]), ["AUV_STATE"])["AUV_STATE"]]
    assert len(t_us) >= 10 and t_us[0] == 0 and all(b - a == 100_000 for a, b in zip(t_us[:-2], t_us[1:-1]))
    assert long["status"] == "failed" and "wall-time limit" in long["reason"], long


def test_ctrl_c_cancels_the_sweep_leaves_no_process_and_keeps_the_table(tmp_path):
    path = _sweep_file(tmp_path, {"grid": {"duration_s": [1800], "seed": [1, 2, 3, 4]}})
    runs = tmp_path / "runs"
    proc = subprocess.Popen([*auvsim_command(), "sweep", str(path), "--runs-dir", str(runs), "-j", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    try:
        wait_for(lambda: len([p for p in runs.glob("*/*/logs/plant.log")
                              if "plant: progress t = " in p.read_text(errors="replace")]) == 2,
                 90.0, "two runs' progress", proc)
        seen = descendants(proc.pid, live_processes())
        snapshot = now_ticks() + 1
        own_netns = os.readlink("/proc/self/ns/net")
        namespaces = {i.netns for i in seen.values() if i.netns != own_netns}
        groups = {i.pgid for i in seen.values()} - {os.getpgid(0)}
        assert len(namespaces) == 2, seen  # each run its own network namespace
        # the two workers' sessions, and the logger, plant, references and autopilot of each run
        assert len(groups) >= 2 + 2 * 4, seen
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 1, err
    assert "interrupted: stopped after 2 of 4 runs" in err, err
    rows = _rows(runs)
    assert [r["variant"] for r in rows] == [0, 1]
    assert all(r["status"] == "failed" and "interrupted by the user (SIGINT)" in r["reason"] for r in rows), rows
    assert all(Path(r["run_dir"], "metrics.json").exists() for r in rows)
    assert len([d for d in runs.glob("*/*-[0-9]*") if d.is_dir()]) == 2  # the last two never started
    deadline = time.monotonic() + 10.0  # the kernel's SIGTERM to orphans (PR_SET_PDEATHSIG) takes a moment
    while True:
        # A process group id or a namespace's inode number is reused once free: a process that
        # started after the snapshot, while the sweep started no run, belongs to someone else.
        alive = {p: i for p, i in live_processes().items() if i.start <= snapshot}
        left = [(p, i) for p, i in alive.items() if p in seen and seen[p].start == i.start]
        in_groups = [(p, i) for p, i in alive.items() if i.pgid in groups]
        in_namespaces = [(p, i) for p, i in alive.items() if i.netns in namespaces]
        if not (left or in_groups or in_namespaces) or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    assert not left, f"processes of the sweep left: {left}"
    assert not in_groups, f"processes left in the runs' process groups: {in_groups}"
    assert not in_namespaces, f"processes left in the runs' network namespaces: {in_namespaces} (ours: {seen})"


@pytest.mark.slow
def test_ray_local_mode_gives_the_process_pools_table(small_sweeps, tmp_path):
    path, pool_runs, (_, pool) = small_sweeps
    env_free = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    proc = subprocess.Popen([*auvsim_command(), "sweep", str(path), "--runs-dir", str(tmp_path / "ray"), "-j", "2",
                             "--engine", "ray"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            stdin=subprocess.DEVNULL, env=env_free | {"RAY_USAGE_STATS_ENABLED": "0"})
    try:
        out, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    ray = subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
    assert pool.returncode == ray.returncode == 1, ray.stderr
    assert "a local Ray started for this sweep on 127.0.0.1" in ray.stderr, ray.stderr
    assert _without_host(_rows(tmp_path / "ray")) == _without_host(_rows(pool_runs / "j2"))
    # the local Ray ended with the sweep: no process of its session (named for the driver's pid) is left
    session = f"_{proc.pid}"
    deadline = time.monotonic() + 10.0
    while True:
        left = [p for p in live_processes() if any(session in part and "session_" in part for part in cmdline(p))]
        if not left or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    assert not left, f"processes of the sweep's Ray left: {left}"


def test_a_lockstep_run_waits_for_a_free_cpu_rather_than_share_one(tmp_path):
    """With every CPU's claim held (here by the test, as by other runs), a run confined to one CPU
    (clock.lockstep_cpus: one) waits in its worker, and starts when a claim is let go."""
    from auvsim.launcher import claim_lockstep_cpu
    path = _sweep_file(tmp_path, {"grid": {"duration_s": [1]}})
    runs = tmp_path / "runs"
    claims = []
    try:
        while True:
            _, claim = claim_lockstep_cpu("one")
            if claim is None:
                break
            claims.append(claim)
        if len(claims) < len(os.sched_getaffinity(0)):
            pytest.skip("another run holds a CPU claim: the wait would end when it lets go, not when we do")
        proc = subprocess.Popen([*auvsim_command(), "sweep", str(path), "--runs-dir", str(runs), "-j", "1"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
        wait_for(lambda: list(runs.glob("*/.control/0.pid")), 60.0, "the worker's pid file", proc)
        held_s = 1.0
        time.sleep(held_s)
        assert not [d for d in runs.glob("*/*") if d.is_dir() and not d.name.startswith(".")], \
            "the run started while every CPU was claimed"
    finally:
        for claim in claims:
            claim.close()
    out, err = proc.communicate(timeout=SWEEP_TIMEOUT_S)
    assert proc.returncode == 0, err
    (row,) = _rows(runs)
    assert row["status"] == "ok" and row["cpu_wait_s"] >= held_s, row
