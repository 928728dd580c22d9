"""Running a sweep: every variant validated (as a scenario and as the launcher would take it) and
the whole sweep's size checked before anything starts; then the runs through an engine, gathered
as they finish with a progress line; then the tables (docs/sweeps.md)."""
from __future__ import annotations

import json
import shutil
import signal
import sys
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Optional

import yaml

from auvsim.batch.engines import Task, default_jobs, make_engine, note
from auvsim.batch.results import failed_row, summary, sweep_row, write_rows
from auvsim.batch.spec import Criterion, Keep, SweepPlan, Variant
from auvsim.schema import ResolvedScenario, ScenarioError, _duration, _size, estimate_run
from auvsim.sweep import _unique_dir, check_mappings, set_name, sweep_size_problem, table

GUARD_S = 60.0        # a run's worker may outlive its wall-time limit by this before it is killed
CANCEL_GRACE_S = 30.0  # after Ctrl-C, how long the running runs get to stop and write their metrics


@dataclass
class BatchOptions:
    runs_dir: Path = Path("runs")
    jobs: Optional[int] = None          # default: the CPUs this process may use
    engine: str = "pool"                 # pool | ray
    ray_address: Optional[str] = None
    recorder: str = "none"
    plots: bool = False
    quiet: bool = False
    long_run: bool = False
    timeout_s: Optional[float] = None    # default: the sweep file's timeout_s (3600 s)


def _named(plan_name: str, v: Variant) -> str:
    """How an error names a variant: the sweep file, the variant's number and values; for the --set
    form the scenario and its --set values, as the command line gave them."""
    if v.set_form:
        return set_name(Path(plan_name), v.values)
    what = v.what()
    return f"{plan_name} (variant {v.index}: {what})" if what else f"{plan_name} (variant {v.index})"


def check_all(variants: list[Variant], plan_name: str, runs_dir: Path, quiet: bool
              ) -> list[tuple[Variant, ResolvedScenario]]:
    """Every variant loaded as a scenario and checked as the launcher checks a run (check_run);
    ScenarioError naming the sweep and the variant's values at the first bad one."""
    from auvsim.launcher import RunOptions, check_run
    options = RunOptions(runs_dir=runs_dir, quiet=quiet)
    resolved = check_mappings([(_named(plan_name, v), v.data) for v in variants], lambda r: check_run(r, options))
    return list(zip(variants, resolved))


def size_problem(checked: list[tuple[Variant, ResolvedScenario]], runs_dir: Path, long_run: bool, keep: Keep,
                 jobs: int, plan_name: str) -> Optional[str]:
    """auvsim.sweep.sweep_size_problem for what the runs keep: whole logs, or with keep: metrics the
    thinned logs (log_rate_hz of the control rate) and the whole logs of the runs going at once."""
    if keep.what == "all":
        kept, at_once = None, 0
    else:
        def kept(r: ResolvedScenario) -> float:
            return min(1.0, keep.log_rate_hz * r.scenario.clock.control_period_s)
        at_once = min(jobs, len(checked))
    return sweep_size_problem([(v.values, v.data, r) for v, r in checked], runs_dir, long_run,
                              named=lambda i: _named(plan_name, checked[i][0]), kept=kept, at_once=at_once)


def describe(checked: list[tuple[Variant, ResolvedScenario]], jobs: int, engine: str) -> str:
    estimates = [estimate_run(r) for _, r in checked]
    lo, hi = (sum(e.wall_s[i] for e in estimates) / max(1, min(jobs, len(estimates))) for i in (0, 1))
    simulated = sum(e.duration_s for e in estimates)
    wall = _duration(lo) if lo == hi else f"{_duration(lo)} to {_duration(hi)}"
    return (f"{len(checked)} runs, {_duration(simulated)} simulated, about {_size(sum(e.log_bytes for e in estimates))} "
            f"of bus logs, {wall} of wall time at -j {jobs} ({engine}; fixed costs not included)")


class Progress:
    """done/total, failed, elapsed and ETA on stderr: one line rewritten on a terminal, a line per run
    otherwise."""

    def __init__(self, total: int, quiet: bool) -> None:
        self.total, self.quiet = total, quiet
        self.done = self.failed = 0
        self.t0 = time.monotonic()
        self.tty = sys.stderr.isatty()

    def update(self, ok: bool) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        if self.quiet:
            return
        elapsed = time.monotonic() - self.t0
        eta = elapsed / self.done * (self.total - self.done)
        line = (f"auvsim sweep: {self.done}/{self.total} done, {self.failed} failed, {_duration(elapsed)} elapsed, "
                f"ETA {_duration(eta) if self.done < self.total else '-'}")
        print(("\r" + line + "\033[K") if self.tty else line, end="" if self.tty else "\n", file=sys.stderr,
              flush=True)

    def end(self) -> None:
        if self.tty and not self.quiet and self.done:
            print(file=sys.stderr)


def check_plan(plan: SweepPlan, options: BatchOptions, keep: Keep) -> list[tuple[Variant, ResolvedScenario]]:
    """What a sweep checks before it starts anything (`auvsim validate` checks a sweep file so too):
    the options, every variant as a scenario and as the launcher would take it (check_all), and the
    size of every run and of them all where the sweep's folder goes (size_problem); ScenarioError
    at the first problem. Starts nothing and makes no folder."""
    jobs = options.jobs if options.jobs is not None else default_jobs()
    timeout_s = options.timeout_s if options.timeout_s is not None else plan.spec.timeout_s
    if options.engine not in ("pool", "ray"):
        raise ScenarioError(f"auvsim sweep: --engine {options.engine}: expected pool or ray")
    if jobs < 1:
        raise ScenarioError(f"auvsim sweep: -j {jobs}: expected at least 1")
    if not timeout_s > 0:
        raise ScenarioError(f"auvsim sweep: --timeout-s {timeout_s:g}: expected a wall-time limit above 0 s")
    checked = check_all(plan.variants, str(plan.path), options.runs_dir, options.quiet)
    problem = size_problem(checked, options.runs_dir, options.long_run, keep, jobs, str(plan.path))
    if problem:
        raise ScenarioError(f"auvsim sweep: {problem}")
    return checked


def run_plan(plan: SweepPlan, options: BatchOptions, stem: str, criteria: Optional[list[Criterion]] = None,
             keep: Optional[Keep] = None) -> int:
    """Runs a sweep; exit status 0 every run ok (and passed, with criteria), 1 some did not or the
    sweep was stopped, 2 bad input (nothing started)."""
    criteria = plan.spec.criteria if criteria is None else criteria
    keep = keep or plan.spec.keep_options()
    jobs = options.jobs if options.jobs is not None else default_jobs()
    timeout_s = options.timeout_s if options.timeout_s is not None else plan.spec.timeout_s
    try:
        checked = check_plan(plan, options, keep)
    except ScenarioError as e:
        print(e, file=sys.stderr)
        print("auvsim: nothing was started", file=sys.stderr)
        return 2
    from auvbus.channels import DEFAULT_LCM_URL
    from auvsim.isolation import IsolationUnavailable, RunNamespace
    try:  # each run gets a private bus (docs/running.md, *The private bus*); a host that gives none runs no variant
        RunNamespace(DEFAULT_LCM_URL).close()
    except IsolationUnavailable as e:
        print(f"auvsim sweep: cannot isolate the runs' bus: {e}", file=sys.stderr)
        print("auvsim: nothing was started", file=sys.stderr)
        return 2
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    out_dir = _unique_dir(options.runs_dir, f"{stem}-sweep-{stamp}").resolve()  # a worker's folder may differ
    control = out_dir / ".control"
    control.mkdir()
    set_form = bool(plan.variants) and plan.variants[0].set_form
    if set_form:  # the sweep file the --set values make, to run it again
        (out_dir / "sweep.yaml").write_text(yaml.safe_dump(
            {"base": str(plan.base_path.resolve()), "grid": {k: list(v) for k, v in plan.spec.grid.items()}},
            sort_keys=False))
    else:
        shutil.copyfile(plan.path, out_dir / "sweep.yaml")
    mission = any(r.scenario.processes.references == "mission_planner" for _, r in checked)
    tasks, by_index = [], {}
    for v, r in checked:
        path = out_dir / f"{v.data['name']}.yaml"
        path.write_text(yaml.safe_dump(v.data, sort_keys=False))
        s = r.scenario
        tasks.append(Task(index=v.index, scenario_file=str(path), runs_dir=str(out_dir), control_dir=str(control),
                          recorder=options.recorder, plots=options.plots, wall_timeout_s=timeout_s, keep=keep.what,
                          log_rate_hz=keep.log_rate_hz,
                          claim_cpu=s.clock.mode == "lockstep" and s.clock.lockstep_cpus == "one",
                          resolved=r.model_copy(update={"path": path})))
        by_index[v.index] = v
    (out_dir / "sweep_info.json").write_text(json.dumps({
        "sweep_file": None if set_form else str(plan.path), "base": str(plan.base_path), "description": plan.spec.description,
        "parameters": plan.parameters,
        "cases": [{"name": c.name, "values": c.values} for c in plan.spec.cases] if plan.spec.cases else None,
        "replicates": plan.spec.replicates.model_dump() if plan.spec.replicates else None,
        "keep": keep.model_dump(), "criteria": [c.model_dump() for c in criteria], "runs": len(tasks),
        "jobs": jobs, "engine": options.engine, "timeout_s": timeout_s,
        "started": datetime.now().isoformat(timespec="seconds")}, indent=2))
    rows: dict[int, dict] = {}
    stopped = ""
    progress = Progress(len(tasks), options.quiet)

    def add(result: dict) -> None:
        if result.get("cancelled"):  # never started: no row
            return
        v = by_index[result["index"]]
        extra = {"wall_s": result.get("wall_s"), "cpu_wait_s": result.get("cpu_wait_s"), "host": result.get("host"),
                 "run_dir": result.get("run_dir"),
                 "log": result.get("log")}
        if result.get("metrics"):
            rows[v.index] = sweep_row(v, result["metrics"], criteria, mission, extra, plan.parameters)
        else:
            rows[v.index] = failed_row(v, result.get("reason") or "no result", criteria, mission, extra,
                                       plan.parameters)
        progress.update(rows[v.index]["status"] == "ok")

    def on_term(_sig, _frm):
        raise KeyboardInterrupt

    old_term = signal.signal(signal.SIGTERM, on_term)
    engine = None
    try:
        engine = make_engine(options.engine, jobs, options.ray_address)
        if not options.quiet or any(estimate_run(r).long for _, r in checked):  # a long one is always said
            note(f"{describe(checked, jobs, engine.describe())}; {out_dir}")
        engine.submit_all(tasks)
        for result in engine.results(control, GUARD_S):
            add(result)
        engine.close()
    except KeyboardInterrupt:
        stopped = "interrupted"
        progress.end()
        if engine is not None:
            note(f"interrupted: cancelling the runs not finished (up to {CANCEL_GRACE_S:.0f} s for the running ones "
                 f"to stop and write their metrics)")
            try:
                for result in engine.cancel(control, CANCEL_GRACE_S):
                    if result["index"] not in rows:
                        add(result)
            except KeyboardInterrupt:  # a second Ctrl-C: no more waiting
                progress.end()
                note("interrupted again: killing the runs still going (no metrics for them)")
                engine.close(kill=True)
    finally:
        signal.signal(signal.SIGTERM, old_term)
        progress.end()
    ordered = [rows[i] for i in sorted(rows)]
    if stopped:
        note(f"{stopped}: stopped after {len(ordered)} of {len(tasks)} runs; the table has those")
    write_rows(ordered, out_dir / "sweep.csv", out_dir / "sweep.json")
    if plan.spec.replicates and ordered:
        points = summary(ordered, plan.parameters)
        write_rows(points, out_dir / "summary.csv", out_dir / "summary.json")
    shutil.rmtree(control, ignore_errors=True)
    if ordered:  # the printed table: no host or log, nor a column no row has a value in (pass without criteria)
        empty = {k for k in ordered[0] if all(r.get(k) is None for r in ordered) and k != "reason"}
        print(table([{k: v for k, v in r.items() if k not in {"host", "log"} | empty} for r in ordered]))
    note(str(out_dir / "sweep.csv"))
    bad = stopped or any(r["status"] != "ok" or r.get("pass") is False for r in ordered)
    return 1 if bad else 0

