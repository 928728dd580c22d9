"""The run folder: its name, the inputs written into it (the resolved scenario, the plant's config,
each process's config through its translator: auvsim/launcher/processes.py), run.json; and what a
run is given (RunOptions) and gives back (RunResult)."""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Optional

import yaml

from auvsim.launcher.processes import PROCESSES
from auvsim.schema import ResolvedScenario

@dataclass
class RunOptions:
    runs_dir: Path = Path("runs")
    lcm_url: Optional[str] = None        # join an existing network instead of isolating
    channel_prefix: str = ""
    wall_timeout_s: float = 3600.0
    quiet: bool = False
    recorder: str = "after"    # after: recording built from the log; live: recorder is a lockstep participant; none
    spawn_viewer: bool = False  # live recorder also streams to a Rerun viewer it spawns (127.0.0.1)
    plots: bool = True         # draw the summary plot after the run (a sweep turns it off unless asked)
    # clock.lockstep_cpus: one with every CPU claimed by other runs: None runs at once on any CPU
    # (said on the console); a number waits up to that long for a free CPU [s] (a sweep's runs), and
    # refuses the run when none comes. The wait is metrics.json's cpu_wait_s.
    claim_wait_s: Optional[float] = None
    stop_file: Optional[Path] = None  # while waiting for a CPU: the run is cancelled once this file exists
    started_file: Optional[Path] = None  # touched when the run starts, its CPU claimed (a sweep's guard counts from it)

@dataclass
class RunResult:
    run_dir: Path
    status: str
    reason: str
    metrics: dict = field(default_factory=dict)


def make_run_dir(runs_dir: Path, name: str) -> Path:
    """runs_dir/<name>-<stamp>[-n] with its logs/ folder, claimed atomically."""
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    base = runs_dir / f"{name}-{stamp}"
    runs_dir.mkdir(parents=True, exist_ok=True)
    run_dir, n = base, 1
    while True:  # mkdir claims the name atomically: parallel runs of one scenario never share a folder
        try:
            run_dir.mkdir()
            break
        except FileExistsError:
            n += 1
            run_dir = Path(f"{base}-{n}")
    (run_dir / "logs").mkdir()
    return run_dir


# libyaml's dumper writes the same text as PyYAML's own (tests/unit/test_launcher_run_folder.py, every
# shipped scenario), about five times faster.
_YAML_DUMPER = yaml.CSafeDumper if getattr(yaml, "__with_libyaml__", False) else yaml.SafeDumper


def resolved_yaml(r: ResolvedScenario) -> str:
    """scenario.resolved.yaml: the resolved scenario, its vehicle and thrusters, where they came from."""
    resolved = {"scenario": r.scenario.model_dump(mode="json"),
                "vehicle": r.vehicle.model_dump(mode="json"),
                "thrusters_resolved": [t.model_dump(mode="json") for t in r.thrusters],
                "source": {"scenario_file": str(r.path), "vehicle_file": str(r.vehicle_path)}}
    return yaml.dump(resolved, Dumper=_YAML_DUMPER, sort_keys=False)


def input_files(r: ResolvedScenario) -> dict[str, str]:
    """The run folder's inputs, name -> text: scenario.resolved.yaml, plant_config.json and the
    config file of every process of the table whose scenario section is there, or that needs none
    (whether or not the run starts it). Pure: the launcher makes them while the run's namespace
    agent starts, and writes them once the folder exists."""
    files = {"scenario.resolved.yaml": resolved_yaml(r), "plant_config.json": json.dumps(r.plant_config(), indent=2)}
    for entry in PROCESSES:
        if entry.config_file is not None and (entry.section is None or getattr(r.scenario, entry.section) is not None):
            files[entry.config_file] = json.dumps(entry.translator(r), indent=2)
    return files


def write_inputs(run_dir: Path, r: ResolvedScenario, files: Optional[dict[str, str]] = None) -> None:
    """Writes the run folder's inputs (input_files; made here unless given)."""
    for name, text in (files if files is not None else input_files(r)).items():
        (run_dir / name).write_text(text)


def write_run_json(run_dir: Path, run_id: int, scenario_file: Path) -> None:
    """run.json: the run id, the scenario file, the launcher's pid and start time."""
    (run_dir / "run.json").write_text(json.dumps({"run_id": run_id, "scenario_file": str(scenario_file),
                                                  "launcher_pid": os.getpid(),
                                                  "started": datetime.now().isoformat(timespec="seconds")},
                                                 indent=2))
