"""`auvsim sweep SWEEP_FILE` (read and expand the sweep file) and `auvsim sweep SCENARIO --set ...`
(the grid of the --set values, auvsim.sweep.variants): either then runs through auvsim.batch.runner."""
from __future__ import annotations

import sys
from pathlib import Path

from auvsim.batch.runner import BatchOptions, run_plan
from auvsim.batch.spec import SweepFile, SweepPlan, Variant, read_sweep
from auvsim.schema import ScenarioError, is_vehicle_file, read_yaml
from auvsim.sweep import variants


def run_sweep_file(path: Path, runs_dir: Path, quiet: bool, long_run: bool, batch: dict) -> int:
    try:
        raw = read_yaml(path)
        if "base" not in raw and ("name" in raw or "vehicle" in raw) and not is_vehicle_file(path):
            raise ScenarioError(f"{path}: a scenario, not a sweep file: give it --set PATH=V1,V2,... or write a "
                                f"sweep file naming it in base: (docs/sweeps.md)")
        plan = read_sweep(path)
    except ScenarioError as e:
        print(e, file=sys.stderr)
        print("auvsim: nothing was started", file=sys.stderr)
        return 2
    return run_plan(plan, BatchOptions(runs_dir=runs_dir, quiet=quiet, long_run=long_run, **batch), path.stem)


def run_set_sweep(scenario: Path, sets: list[tuple[str, list]], runs_dir: Path, quiet: bool,
                  long_run: bool = False, **batch) -> int:
    """`auvsim sweep SCENARIO --set ...`: the grid of the --set values, run as a sweep file's grid is
    (auvsim.batch.runner: validated whole first, then through the engine); `batch` takes the other
    auvsim.batch.runner.BatchOptions fields (jobs, engine, ray_address, recorder, plots, timeout_s)."""
    try:
        found = variants(scenario, sets)
    except ValueError as e:
        print(f"auvsim sweep: {e}", file=sys.stderr)
        print("auvsim: nothing was started", file=sys.stderr)
        return 2
    spec = SweepFile.model_construct(description="", base=str(scenario), grid=dict(sets), samples=None,
                                     replicates=None, keep="all", criteria=[], timeout_s=3600.0)
    plan = SweepPlan(scenario, spec, scenario, [Variant(i, i, combo, None, None, data, set_form=True)
                                                for i, (combo, data) in enumerate(found)])
    options = BatchOptions(runs_dir=runs_dir, quiet=quiet, long_run=long_run, **batch)
    return run_plan(plan, options, scenario.stem)
