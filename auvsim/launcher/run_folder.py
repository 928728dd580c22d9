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


def write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=2))


def write_inputs(run_dir: Path, r: ResolvedScenario) -> None:
    """scenario.resolved.yaml, plant_config.json and the config file of every process of the
    table whose scenario section is there (whether or not the run starts it)."""
    resolved = {"scenario": r.scenario.model_dump(mode="json"),
                "vehicle": r.vehicle.model_dump(mode="json"),
                "thrusters_resolved": [t.model_dump(mode="json") for t in r.thrusters],
                "source": {"scenario_file": str(r.path), "vehicle_file": str(r.vehicle_path)}}
    (run_dir / "scenario.resolved.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False))
    (run_dir / "plant_config.json").write_text(json.dumps(r.plant_config(), indent=2))
    for entry in PROCESSES:
        if entry.config_file is not None and getattr(r.scenario, entry.section) is not None:
            write_json(run_dir / entry.config_file, entry.translator(r))


def write_run_json(run_dir: Path, run_id: int, scenario_file: Path) -> None:
    """run.json: the run id, the scenario file, the launcher's pid and start time."""
    (run_dir / "run.json").write_text(json.dumps({"run_id": run_id, "scenario_file": str(scenario_file),
                                                  "launcher_pid": os.getpid(),
                                                  "started": datetime.now().isoformat(timespec="seconds")},
                                                 indent=2))
