"""`auvsim sweep SWEEP_FILE` (read and expand the sweep file) and `auvsim sweep SCENARIO --set ...`
(the grid of the --set values, auvsim.sweep.variants): either then runs through auvsim.batch.runner.
`auvsim validate SWEEP_FILE` checks a sweep file as `auvsim sweep` does before its first run."""
from __future__ import annotations

import sys
from pathlib import Path

from auvsim.batch.engines import default_jobs
from auvsim.batch.runner import BatchOptions, check_plan, describe, run_plan
from auvsim.batch.spec import SweepFile, SweepPlan, Variant, from_here, is_sweep_mapping, read_sweep
from auvsim.schema import ScenarioError, is_vehicle_file, read_yaml
from auvsim.sweep import variants


def read_sweep_file(path: Path) -> SweepPlan:
    """The sweep file at `path` read and expanded (read_sweep), or ScenarioError: for a file that is
    a scenario or a vehicle file by is_sweep_mapping, saying what to do with it."""
    raw = read_yaml(path)
    if not is_sweep_mapping(raw):
        if is_vehicle_file(path):
            raise ScenarioError(f"{path}: a vehicle file, not a sweep file: a sweep file names a scenario in base: "
                                f"(docs/sweeps.md), and the scenario names the vehicle in vehicle.file")
        raise ScenarioError(f"{path}: a scenario, not a sweep file (which names its scenario in base:): give it --set "
                            f"PATH=V1,V2,... or write a sweep file naming it in base: (docs/sweeps.md)")
    return read_sweep(path)


def validate_sweep_file(path: Path, options: BatchOptions) -> str:
    """`auvsim validate` of a sweep file: what `auvsim sweep` checks before its first run, with
    these options (auvsim.batch.runner.check_plan; nothing started, no folder made), and the line
    that says it is ok: how many variants of which scenario, what they would take."""
    plan = read_sweep_file(path)
    checked = check_plan(plan, options, plan.spec.keep_options())
    jobs = options.jobs if options.jobs is not None else default_jobs()
    n = len(checked)
    takes = describe(checked, jobs, "pool").split(", ", 1)[1]  # "<n> runs, " said already
    return f"{path}: ok (sweep file: {n} variant{'s' if n != 1 else ''} of {from_here(plan.base_path)}; {takes})"


def run_sweep_file(path: Path, runs_dir: Path, quiet: bool, long_run: bool, batch: dict) -> int:
    try:
        plan = read_sweep_file(path)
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
