"""Helpers of the closed-loop scenario tests (test_closed_loop.py): load a shipped scenario,
change it into a test variant (absolute vehicle path, coarser clock, shorter run), run variants
through the real `auvsim run` CLI in parallel, and pull time series out of the run's log."""
from __future__ import annotations

import copy
import json
import math
import os
import subprocess
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Optional

import numpy as np
import yaml

from auvbus.eventlog import read_log
from conftest import auvsim_command, shipped

REPO = Path(__file__).resolve().parents[2]
RUN_TIMEOUT_S = 240.0  # wall-time limit of one `auvsim run` (several run at once on 2 cores)
CHANNELS = ["AUV_STATE", "AUV_THRUSTER_STATE", "AUV_AUTOPILOT_STATUS", "AUV_REFERENCE", "AUV_THRUSTER_CMD",
            "SIM_CLOCK", "SIM_ACK"]




def variant(base: str, name: str, *, duration_s: Optional[float] = None,
            control_period_s: Optional[float] = None, sensor_period_s: Optional[float] = None,
            **changes) -> dict:
    """A test variant of a shipped scenario. `control_period_s` coarsens the clock (the physics
    step stays); `sensor_period_s` sets every configured sensor's sample period (the thesis's
    0.01 s would be finer than the control period: the autopilot sees one sample per tick either
    way). Other keyword arguments are dotted paths with '__' (sensors__heading__delay_s=0.5)."""
    spec = copy.deepcopy(shipped(base))
    spec["name"] = name
    if duration_s is not None:
        spec["duration_s"] = duration_s
    if control_period_s is not None:
        spec.setdefault("clock", {})["control_period_s"] = control_period_s
    if sensor_period_s is not None:
        for sensor in spec.get("sensors", {}).values():
            sensor["sample_period_s"] = sensor_period_s
    for dotted, value in changes.items():
        set_path(spec, dotted.split("__"), value)
    return spec


def set_path(spec: dict, keys: list, value) -> None:
    """spec[k0][k1]...[kn] = value; list indices are given as integers, missing mappings made."""
    node = spec
    for k in keys[:-1]:
        k = int(k) if isinstance(node, list) else k
        node = node[k] if isinstance(node, list) else node.setdefault(k, {})
    last = keys[-1]
    node[int(last) if isinstance(node, list) else last] = value


@dataclass
class Run:
    """A finished `auvsim run`: exit status, output, run folder and its decoded log."""
    name: str
    returncode: int
    stdout: str
    stderr: str
    run_dir: Optional[Path]

    def check(self) -> "Run":
        assert self.returncode == 0 and self.run_dir is not None, (
            f"auvsim run {self.name} exited {self.returncode}\nstdout:\n{self.stdout}\nstderr:\n{self.stderr}")
        return self

    @cached_property
    def metrics(self) -> dict:
        return json.loads((self.run_dir / "metrics.json").read_text())

    @cached_property
    def log(self) -> dict[str, list]:
        return read_log(self.run_dir / "bus.lcmlog", CHANNELS)

    # --- ground truth (AUV_STATE)
    @cached_property
    def t(self) -> np.ndarray:
        return np.array([s.utime * 1e-6 for s in self.log["AUV_STATE"]])

    def position(self, axis: int) -> np.ndarray:
        """True CG position NED [m]: 0 north, 1 east, 2 depth."""
        return np.array([s.position_ned[axis] for s in self.log["AUV_STATE"]])

    @cached_property
    def heading(self) -> np.ndarray:
        """True heading, unwrapped [rad]."""
        return np.unwrap(np.array([s.rpy[2] for s in self.log["AUV_STATE"]]))

    # --- thrusters (AUV_THRUSTER_STATE)
    @cached_property
    def thruster_names(self) -> list[str]:
        return list(self.log["AUV_THRUSTER_STATE"][-1].names)

    @cached_property
    def thruster_t(self) -> np.ndarray:
        return np.array([m.utime * 1e-6 for m in self.log["AUV_THRUSTER_STATE"]])

    def thruster(self, field: str) -> np.ndarray:
        """(ticks, thrusters) array of one AUV_THRUSTER_STATE field (thrust N, power W, ...)."""
        return np.array([getattr(m, field) for m in self.log["AUV_THRUSTER_STATE"]])

    # --- autopilot (AUV_AUTOPILOT_STATUS)
    def status(self, dof: str, field: str) -> tuple[np.ndarray, np.ndarray]:
        """(times, values) of one DOF's autopilot_status_t field while the DOF is enabled."""
        msgs = self.log["AUV_AUTOPILOT_STATUS"]
        i = list(msgs[-1].dof_names).index(dof)
        on = [m for m in msgs if m.enabled[i]]
        return np.array([m.utime * 1e-6 for m in on]), np.array([getattr(m, field)[i] for m in on])


def run_variants(tmp_path: Path, specs: list[dict], workers: Optional[int] = None) -> dict[str, Run]:
    """Writes each spec into tmp_path and runs them all with the real CLI, `workers` at a time
    (default: all at once; each run is on its own bus). Returns runs by name, checked ok."""
    assert len({s["name"] for s in specs}) == len(specs), "scenario names must differ"
    runs_dir = tmp_path / "runs"

    def one(spec: dict) -> Run:
        path = tmp_path / f"{spec['name']}.yaml"
        path.write_text(yaml.safe_dump(spec, sort_keys=False))
        argv = [*auvsim_command(), "run", str(path), "--runs-dir", str(runs_dir), "--quiet", "--print-run-dir"]
        p = subprocess.run(argv, capture_output=True, text=True, timeout=RUN_TIMEOUT_S,
                           stdin=subprocess.DEVNULL, env=dict(os.environ))
        lines = p.stdout.strip().splitlines()
        run_dir = Path(lines[-1]) if lines and Path(lines[-1]).is_dir() else None
        return Run(spec["name"], p.returncode, p.stdout, p.stderr, run_dir).check()

    with ThreadPoolExecutor(max_workers=workers or len(specs)) as pool:
        runs = list(pool.map(one, specs))
    return {r.name: r for r in runs}


def yaw_moment(run: Run, positions_body_m: dict[str, tuple], directions_body: dict[str, tuple]) -> np.ndarray:
    """Yaw moment about the CG of the delivered thrusts [N m] per tick: sum of (r x d)_z T,
    from AUV_THRUSTER_STATE thrusts and the thruster sites the test states."""
    thrust = run.thruster("thrust")
    arm = np.array([np.cross(positions_body_m[n], directions_body[n])[2] for n in run.thruster_names])
    return thrust @ arm


def first_time(t: np.ndarray, condition: np.ndarray) -> float:
    """First time at which a boolean series is true (NaN if never)."""
    idx = np.nonzero(condition)[0]
    return float(t[idx[0]]) if idx.size else math.nan
