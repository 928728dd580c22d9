"""The sweep's guard over its runs (no process: the signal it would send is recorded): a run whose
worker outlives the run's wall-time limit by the guard is killed and becomes a failed row; the
limit counts from the run's start, not from its wait for a free CPU."""
from __future__ import annotations

import os
import signal
import socket
import time

from auvsim.batch import engines
from auvsim.batch.engines import PoolEngine, Task

LIMIT_S, GUARD_S = 5.0, 60.0


def _task(tmp_path, index: int) -> Task:
    return Task(index=index, scenario_file="s.yaml", runs_dir=str(tmp_path), control_dir=str(tmp_path),
                recorder="none", plots=False, wall_timeout_s=LIMIT_S, keep="all", log_rate_hz=10.0, claim_cpu=True)


def test_the_guard_kills_only_a_run_past_its_limit_and_the_guard(tmp_path, monkeypatch):
    sent = []
    monkeypatch.setattr(engines, "_signal", lambda pid, sig: sent.append((pid, sig)))
    engine = PoolEngine(2)
    engine.futures = {object(): _task(tmp_path, i) for i in range(3)}
    host = socket.gethostname()
    now = time.time()
    for i, pid in enumerate((101, 102, 103)):
        (tmp_path / f"{i}.pid").write_text(f"{pid} {host}\n")
    # run 0 started LIMIT + GUARD + 1 s ago; run 1 started LIMIT + GUARD - 1 s ago; run 2 still
    # waits for a CPU (no .run file) however long its worker has been there
    for i, age_s in ((0, LIMIT_S + GUARD_S + 1.0), (1, LIMIT_S + GUARD_S - 1.0)):
        (tmp_path / f"{i}.run").touch()
        os.utime(tmp_path / f"{i}.run", (now - age_s, now - age_s))
    os.utime(tmp_path / "2.pid", (now - 10 * GUARD_S, now - 10 * GUARD_S))
    engine._guard(tmp_path, GUARD_S)
    assert sent == [(101, signal.SIGKILL)]
    assert list(engine.killed) == [0] and "timed out" in engine.killed[0] and "was killed" in engine.killed[0]
    engine._guard(tmp_path, GUARD_S)  # once killed, not again
    assert sent == [(101, signal.SIGKILL)]
    # a run of another host (a cluster node) is not signalled from here
    (tmp_path / "1.pid").write_text(f"102 not-{host}\n")
    os.utime(tmp_path / "1.run", (now - 10 * GUARD_S, now - 10 * GUARD_S))
    engine._guard(tmp_path, GUARD_S)
    assert sent == [(101, signal.SIGKILL)]
