"""Batch runs: sweep files, their variants, the engines that run them, their tables (docs/sweeps.md).

    spec.py     the sweep file's schema (cases, grid, samples, replicates, keep, criteria) and
                its expansion into variants; replicate seeds
    runner.py   a sweep from validation to tables: every variant checked before anything starts,
                the runs through an engine with a progress line, Ctrl-C, the tables
    engines.py  the process pool (concurrent.futures) and Ray; run_task, one run in a worker
    results.py  rows, pass/fail over the criteria, the per-point summary over replicates
    thin.py     the thinned bus log a run keeps with `keep: metrics`

`auvsim sweep SCENARIO --set ...` (auvsim/sweep.py, which also holds the metrics columns of a row
and the printed table) runs through the same runner.
"""
from auvsim.batch.spec import SweepFile, SweepPlan, Variant, read_sweep, replicate_seed

__all__ = ["SweepFile", "SweepPlan", "Variant", "read_sweep", "replicate_seed"]
