"""The run's private bus: made for the run's processes, never for the caller (a run started
from Python leaves its caller as it was), also for a non-root user, and never silently replaced
by a shared bus when no namespace can be had."""
from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import pytest
import yaml

import auvsim
from conftest import REPO, auvsim_command, scenario

SHORT = scenario("isolated", 1.0, commands={"stern": 0.2})
N_TICKS = round(1.0 / 0.05) + 1  # duration / control period, the final tick at duration_s included


def _net_ns() -> int:
    return os.stat("/proc/self/ns/net").st_ino


def _tasks() -> set[str]:
    return set(os.listdir("/proc/self/task"))


def test_a_run_from_python_leaves_the_caller_as_it_was(tmp_path):
    """auvsim.run_scenario from a process that already runs threads (numpy's, as a notebook's):
    the run is ok and complete, and afterwards the caller's network namespace (inode), threads,
    signal handlers and folder are those it had, and a listener on its own loopback answers."""
    path = tmp_path / "isolated.yaml"
    path.write_text(yaml.safe_dump(SHORT, sort_keys=False))
    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]
    before = {"net": _net_ns(), "cwd": os.getcwd(),
              "handlers": {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)},
              "threads": set(threading.enumerate())}
    tasks = _tasks()
    try:
        result = auvsim.run_scenario(path, runs_dir=tmp_path / "runs", quiet=True, recorder="none")
        after = {"net": _net_ns(), "cwd": os.getcwd(),
                 "handlers": {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)},
                 "threads": set(threading.enumerate())}
        assert after == before
        # No thread of the kernel's left behind either. Fewer may remain: OpenBLAS stops its pool
        # before every fork (pthread_atfork) and starts it again at its next call.
        assert _tasks() <= tasks
        with socket.create_connection(("127.0.0.1", port), timeout=5.0):
            conn, _ = server.accept()
            conn.close()
    finally:
        server.close()
    assert result.status == "ok", result.reason
    assert result.metrics["sim_time_s"] == pytest.approx(1.0)
    assert (result.run_dir / "metrics.json").exists()
    assert result.metrics["bus"]["isolation"].startswith("private")


def _as(uid: int) -> list[str]:
    return ["setpriv", f"--reuid={uid}", f"--regid={uid}", "--clear-groups"]


def _python_for(uid: int, env: dict) -> list[str]:
    """A command running the project's Python as `uid`, or [] if that user cannot: the venv's
    interpreter may live where only its owner can reach (a pyenv build under /root); a system
    interpreter of the same version with the venv's packages on PYTHONPATH serves then."""
    site = next(Path(sys.prefix).glob("lib/python*/site-packages"))
    candidates = [[sys.executable], [f"/usr/bin/python{sys.version_info.major}.{sys.version_info.minor}"]]
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), str(REPO / "build" / "lcmtypes"), str(site)])
    for python in candidates:
        p = subprocess.run([*_as(uid), *python, "-c", "import numpy, lcm, pydantic, auv, auvsim.launcher, subprocess, sys; "
                                                  "subprocess.run([sys.executable, \"-c\", \"\"], check=True)"],
                           capture_output=True, timeout=60, env=env, cwd="/")
        if p.returncode == 0:
            return python
    return []


@pytest.mark.skipif(os.geteuid() != 0 or shutil.which("setpriv") is None,
                    reason="becoming another (unprivileged) user needs root and setpriv")
def test_a_non_root_user_gets_the_private_namespace():
    """As nobody (uid 65534; no user database is touched: setpriv only changes the ids), from a
    launcher that imports numpy (whose threads made unshare fail before): the run gets its
    private user and network namespace and completes."""
    nobody = 65534
    if subprocess.run([*_as(nobody), "unshare", "--user", "--net", "true"], capture_output=True,
                      timeout=10).returncode != 0:
        pytest.skip("unprivileged user namespaces are disabled on this host")
    base = Path(tempfile.mkdtemp(prefix="auvsim-nonroot-"))
    try:
        for sub in ("runs", "home", "xdg"):
            (base / sub).mkdir(mode=0o700)
        (base / "s.yaml").write_text(yaml.safe_dump(SHORT, sort_keys=False))
        for p in [base, *base.iterdir()]:
            os.chown(p, nobody, nobody)
        env = dict(os.environ, HOME=str(base / "home"), XDG_RUNTIME_DIR=str(base / "xdg"),
                   MPLCONFIGDIR=str(base / "home"))
        python = _python_for(nobody, env)
        if not python:
            pytest.skip("no Python with the project's packages that uid 65534 can run")
        p = subprocess.run([*_as(nobody), *python, "-m", "auvsim.cli", "run", str(base / "s.yaml"),
                            "--runs-dir", str(base / "runs"), "--recorder", "none"], capture_output=True, text=True,
                           timeout=120, env=env, stdin=subprocess.DEVNULL, cwd="/")
        assert p.returncode == 0, p.stderr
        assert "private user and network namespace" in p.stderr, p.stderr
        runs = list((base / "runs").iterdir())
        assert len(runs) == 1
        metrics = runs[0] / "metrics.json"
        assert metrics.stat().st_uid == nobody
        assert json.loads(metrics.read_text())["sim_time_s"] == pytest.approx(1.0)
    finally:
        shutil.rmtree(base, ignore_errors=True)


@pytest.mark.skipif(shutil.which("unshare") is None, reason="needs util-linux unshare")
def test_without_any_namespace_the_run_is_refused_not_degraded(tmp_path):
    """A non-root user who can make no namespace: an outer user namespace allows exactly one more
    (user.max_user_namespaces = 1, its own sysctl), spent on the inner one in which we are uid 1000
    without capabilities. There unshare fails both ways, and the run must be refused with exit 2,
    saying what to do, with no run folder and nothing started."""
    spec = tmp_path / "s.yaml"
    spec.write_text(yaml.safe_dump(SHORT, sort_keys=False))
    runs = tmp_path / "runs"
    inner = " ".join([*auvsim_command(), "run", str(spec), "--runs-dir", str(runs)])
    script = ("echo 1 > /proc/sys/user/max_user_namespaces && "
              f"exec unshare --user --map-user=1000 --map-group=1000 {inner}")
    setup = subprocess.run(["unshare", "--user", "--map-root-user", "sh", "-c",
                            "echo 1 > /proc/sys/user/max_user_namespaces && unshare --user true"],
                           capture_output=True, timeout=10)
    if setup.returncode != 0:
        pytest.skip(f"cannot make the nested user namespaces here: {setup.stderr.decode().strip()}")
    p = subprocess.run(["unshare", "--user", "--map-root-user", "sh", "-c", script], capture_output=True, text=True,
                       timeout=60, stdin=subprocess.DEVNULL, env=dict(os.environ, MPLCONFIGDIR=str(tmp_path)))
    assert p.returncode == 2, p.stderr
    assert "cannot isolate the run's bus" in p.stderr and "--lcm-url" in p.stderr, p.stderr
    assert "user namespaces" in p.stderr and "nothing was started" in p.stderr
    assert not runs.exists() or not any(runs.iterdir())
