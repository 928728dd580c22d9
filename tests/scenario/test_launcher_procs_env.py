"""A run's processes start single-threaded: numpy's OpenBLAS is told to start no thread pool
(OPENBLAS_NUM_THREADS=1, auvsim.launcher.procs), unless the user's environment says otherwise."""
from __future__ import annotations

import os
import sys

import pytest

from auvsim.launcher.procs import Proc

# A child that imports numpy (OpenBLAS starts its threads then) and prints its thread count.
CHILD = ("import numpy\n"
         "print([l.split()[1] for l in open('/proc/self/status') if l.startswith('Threads:')][0])")


def _threads(tmp_path, env: dict) -> int:
    p = Proc("probe", [sys.executable, "-c", CHILD], tmp_path / "probe.log")
    p.start(env)
    assert p.popen.wait(60) == 0, p.tail()
    return int(p.log_path.read_text().split()[-1])


def test_a_run_process_imports_numpy_without_a_blas_thread_pool(tmp_path):
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one CPU: OpenBLAS starts no pool anyway")
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    assert _threads(tmp_path, env) == 1  # the main thread only
    # the user's own setting wins: OpenBLAS then runs its main thread and one worker
    assert _threads(tmp_path, env | {"OPENBLAS_NUM_THREADS": "2"}) == 2
