"""Sweep throughput, for `make bench-sweep`: how many runs a minute a sweep gets through on this
machine, side by side and one at a time.

It runs, through the sweep runner as `auvsim sweep` does (auvsim.batch.runner: a process pool,
no plots, no recordings, each run keeping metrics.json and a thinned log):

1. the fixed cost: N1 runs of case study 1's sway step cut to 1 s (scenarios/cs1_sway_100mm.yaml,
   duration_s 1) at -j 1; the median run's wall time in its worker (`wall_s` of the table), and
   that minus the 1 s of ticks at the speed the 60 s runs below tick at;
2. RUNS runs of the 60 s scenario (100 Hz closed loop) at -j = the CPUs this process may use,
   then at -j 1: the sweep's wall time, runs per minute, the speed-up, and the time 1000 such runs
   would take at that rate.

The runs are replicates of one point (case study 1 has no sensor noise: every run is the same
work). Targets (issue 16, a 2-core machine): fixed cost <= 0.5 s, speed-up >= 1.7, 1000 runs in
under 15 min. The load average is printed beside: other work on the machine slows every figure.

This is a script that prints figures, not a test: it asserts nothing about them.

    python bench/sweep.py [--runs N] [--fixed-runs N1] [--engine pool|ray]
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from auvsim.batch.runner import BatchOptions, run_plan  # noqa: E402
from auvsim.batch.spec import SweepFile, SweepPlan, expand  # noqa: E402
from auvsim.schema import standalone_mapping  # noqa: E402

SCENARIO = REPO / "scenarios" / "cs1_sway_100mm.yaml"


def _sweep(runs_dir: Path, runs: int, duration_s: float, jobs: int, engine: str) -> tuple[float, list[dict]]:
    """(the sweep's wall time [s], its rows) for `runs` replicates of the scenario at `duration_s`."""
    spec = SweepFile.model_validate({"base": str(SCENARIO), "grid": {"duration_s": [duration_s]},
                                     "replicates": {"count": runs, "seed": 1}, "keep": "metrics"})
    plan = SweepPlan(SCENARIO, spec, SCENARIO, expand(standalone_mapping(SCENARIO), spec, "bench_sweep"))
    before = set(runs_dir.glob("*-sweep-*"))
    t0 = time.monotonic()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        code = run_plan(plan, BatchOptions(runs_dir=runs_dir, jobs=jobs, engine=engine, quiet=True), "bench")
    wall = time.monotonic() - t0
    (folder,) = set(runs_dir.glob("*-sweep-*")) - before
    rows = json.loads((folder / "sweep.json").read_text())
    shutil.rmtree(folder, ignore_errors=True)
    failed = [r for r in rows if r["status"] != "ok"]
    if code not in (0, 1) or failed:
        print(f"  warning: {len(failed)} of {len(rows)} runs failed: {failed[0]['reason'] if failed else code}")
    return wall, rows


def _minutes(s: float) -> str:
    return f"{s / 60:.1f} min"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=100, help="runs of the 60 s scenario per -j (default: 100)")
    ap.add_argument("--fixed-runs", type=int, default=10, help="runs of the 1 s scenario (default: 10)")
    ap.add_argument("--engine", choices=("pool", "ray"), default="pool")
    args = ap.parse_args(argv)
    cpus = len(os.sched_getaffinity(0))
    runs_dir = Path(tempfile.mkdtemp(prefix="auvsim-bench-sweep-"))
    try:
        print(f"sweep throughput ({args.engine}, {cpus} CPUs, load average {os.getloadavg()[0]:.2f} at the start)")
        _, fixed_rows = _sweep(runs_dir, args.fixed_runs, 1.0, 1, args.engine)
        results = {}
        for jobs in dict.fromkeys([cpus, 1]):
            wall, rows = _sweep(runs_dir, args.runs, 60.0, jobs, args.engine)
            results[jobs] = (wall, rows)
        busy = lambda r: r["wall_s"] - (r.get("cpu_wait_s") or 0.0)  # noqa: E731 - the run itself, no wait
        one_s = statistics.median(busy(r) for r in fixed_rows)
        per_sim_s = statistics.median((busy(r) - one_s) / 59.0 for r in results[1][1])
        fixed = one_s - per_sim_s * 1.0
        print(f"  1 s scenario in a warm worker: {one_s:.2f} s wall (median of {args.fixed_runs}); fixed cost "
              f"{fixed:.2f} s after its 1 s of ticks ({per_sim_s * 1000:.0f} ms a simulated second)   "
              f"[target <= 0.5 s]")
        rpm = {}
        for jobs, (wall, rows) in results.items():
            rpm[jobs] = len(rows) / wall * 60.0
            run_wall = statistics.median(r["wall_s"] for r in rows)
            waited = sum(r.get("cpu_wait_s") or 0.0 for r in rows)
            print(f"  -j {jobs}: {len(rows)} runs of 60 s in {wall:.1f} s: {rpm[jobs]:.1f} runs/min (median run "
                  f"{run_wall:.2f} s wall, {60.0 / run_wall:.0f}x real time; {waited:.1f} s waited for a free CPU in "
                  f"all); 1000 runs: "
                  f"{_minutes(1000 / rpm[jobs] * 60)}" + ("   [target < 15 min]" if jobs == cpus else ""))
        if cpus > 1:
            print(f"  speed-up -j {cpus} over -j 1: {rpm[cpus] / rpm[1]:.2f}   [target >= 1.7]")
        print(f"  load average at the end {os.getloadavg()[0]:.2f}")
    finally:
        shutil.rmtree(runs_dir, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
