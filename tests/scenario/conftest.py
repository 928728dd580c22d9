"""Helpers of the headless scenario tests: a vehicle whose every coefficient the test knows, a
scenario writer, and a runner that drives the real `auvsim run` CLI and decodes the run's log."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Optional

import numpy as np
import pytest
import yaml

from auvbus.eventlog import raw_channel, read_log

REPO = Path(__file__).resolve().parents[2]
VEHICLE_FILE = REPO / "vehicles" / "gavia_tested.yaml"
DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")

RHO_KG_M3 = 1000.0
G_M_S2 = 9.81
RUN_TIMEOUT_S = 120.0  # wall-time limit of one `auvsim run` subprocess


def shipped(name: str) -> dict:
    """A shipped scenario (scenarios/<name>.yaml) as a mapping that stands on its own: the files it
    extends merged in, its vehicle path made absolute (auvsim.schema.standalone_mapping)."""
    from auvsim.schema import standalone_mapping
    return standalone_mapping(REPO / "scenarios" / f"{name}.yaml")


def auvsim_command() -> list[str]:
    """The `auvsim` entry point of the interpreter running the tests (the project's venv)."""
    script = Path(sys.executable).parent / "auvsim"
    return [str(script)] if script.exists() else [sys.executable, "-m", "auvsim.cli"]


# ----------------------------------------------------------------------------- the vehicle

@dataclass(frozen=True)
class KnownVehicle:
    """Every physical coefficient a test relies on, written as vehicle.overrides of
    gavia_tested.yaml so nothing is taken from the file's defaults. Per-DOF tuples are in SNAME
    order (surge, sway, heave, roll, pitch, yaw). Thrusters: linear curves with equal forward and
    backward slopes (T = slope * c), no lag, no dead band, no saturation."""
    mass_kg: float = 63.0
    inertia_kgm2: tuple[float, float, float] = (0.315, 28.5, 28.5)       # I_x, I_y, I_z
    added_mass: tuple[float, ...] = (6.3, 59.6, 59.6, 0.05, 13.3, 13.3)  # |X_udot| ... |N_rdot|
    coriolis: bool = False
    linear_damping: tuple[float, ...] = (9.0, 12.0, 12.0, 1.0, 12.0, 12.0)
    quadratic_damping: tuple[float, ...] = (0.0,) * 6
    tuner: tuple[float, ...] = (1.0,) * 6
    cb_body_m: tuple[float, float, float] = (0.0, 0.0, -0.02)
    net_buoyancy_n: float = 0.0
    tunnel_slope_n: float = 22.0   # Seabotix pairs: thrust at command +1 (and -1, reversed) [N]
    stern_slope_n: float = 60.0    # stern propeller [N]
    thruster_positions_m: dict = field(default_factory=dict)  # thruster name -> body position override

    def rigid(self, i: int) -> float:
        """M_RB,i: the mass for DOFs 0-2, the principal inertia for 3-5."""
        return self.mass_kg if i < 3 else self.inertia_kgm2[i - 3]

    def total(self, i: int) -> float:
        """M_RB,i + M_A,i."""
        return self.rigid(i) + self.added_mass[i]

    def quadratic_effective(self, i: int) -> float:
        """Tuner-scaled quadratic damping coefficient of DOF i (thesis sec. 3.4.4)."""
        return self.tuner[i] * self.quadratic_damping[i]

    def buoyancy_n(self, g: float = G_M_S2) -> float:
        """B = W + (B - W) when fully submerged [N]."""
        return self.mass_kg * g + self.net_buoyancy_n

    def overrides(self) -> dict:
        def thruster_model(slope: float) -> dict:
            return {"curve": "linear", "forward_max_n": slope, "backward_max_n": slope, "dead_band": 0.0,
                    "max_thrust_n": 0.0, "lag": {"type": "none"}}

        out = {
            "mass_kg": self.mass_kg,
            "inertia_kgm2": dict(zip(("roll", "pitch", "yaw"), self.inertia_kgm2)),
            "centre_of_buoyancy_body_m": list(self.cb_body_m),
            "net_buoyancy_n": self.net_buoyancy_n,
            "added_mass": {"method": "table", "coriolis": self.coriolis,
                           "table": dict(zip(DOFS, self.added_mass))},
            "damping": {d: {"linear": self.linear_damping[i], "quadratic": self.quadratic_damping[i],
                            "tuner": self.tuner[i]} for i, d in enumerate(DOFS)},
            "thruster_models": {"seabotix_btd150": thruster_model(self.tunnel_slope_n),
                                "gavia_stern": thruster_model(self.stern_slope_n)},
        }
        if self.thruster_positions_m:
            out["thrusters"] = {n: {"position_body_m": list(p)} for n, p in self.thruster_positions_m.items()}
        return out


def undamped(**kw) -> KnownVehicle:
    """A KnownVehicle with every damping coefficient zero."""
    return KnownVehicle(linear_damping=(0.0,) * 6, quadratic_damping=(0.0,) * 6, tuner=(0.0,) * 6, **kw)


# ----------------------------------------------------------------------------- scenarios

def scenario(name: str, duration_s: float, vehicle: Optional[KnownVehicle] = KnownVehicle(), *,
             commands: Optional[dict[str, float]] = None, control_period_s: float = 0.05,
             physics_timestep_s: float = 0.005, depth_m: float = 5.0, **sections) -> dict:
    """A scenario mapping: the repo's test vehicle by absolute path with `vehicle.overrides`,
    explicit environment, ideal sensors (the schema's default), lockstep clock. `commands`
    (thruster -> command held from t = 0) selects the open-loop commander, else no commander.
    Extra keyword arguments are top-level sections and replace the defaults."""
    spec: dict = {
        "name": name,
        "seed": 1,
        "duration_s": duration_s,
        "vehicle": {"file": str(VEHICLE_FILE), "overrides": vehicle.overrides() if vehicle else {}},
        "environment": {"water_density_kg_m3": RHO_KG_M3, "gravity_m_s2": G_M_S2, "seabed_depth_m": 50.0},
        "initial_state": {"position_ned_m": [0.0, 0.0, depth_m]},
        "clock": {"mode": "lockstep", "control_period_s": control_period_s,
                  "physics_timestep_s": physics_timestep_s, "integrator": "RK4"},
    }
    if commands is not None:
        spec["processes"] = {"commander": "open_loop"}
        spec["open_loop"] = {"schedule": [{"t_s": 0.0, "commands": dict(commands)}]}
    else:
        spec["processes"] = {"commander": "none"}
    spec.update(sections)
    return spec


@dataclass
class Run:
    """A finished `auvsim run`: exit status, output, run folder and its decoded log."""
    returncode: int
    stdout: str
    stderr: str
    run_dir: Optional[Path]

    @cached_property
    def log_path(self) -> Path:
        return self.run_dir / "bus.lcmlog"

    @cached_property
    def log(self) -> dict[str, list]:
        return read_log(self.log_path)

    @cached_property
    def metrics(self) -> dict:
        return json.loads((self.run_dir / "metrics.json").read_text())

    @property
    def states(self) -> list:
        return self.log["AUV_STATE"]

    def raw(self, channel: str) -> list[bytes]:
        return raw_channel(self.log_path, channel)

    def child_pids(self) -> dict[str, int]:
        return {name: p["pid"] for name, p in self.metrics["processes"].items() if p["pid"] is not None}


class ScenarioRunner:
    """Writes scenario files into the test's tmp_path and runs them with the real CLI."""

    def __init__(self, tmp_path: Path) -> None:
        self.tmp_path = tmp_path
        self.runs_dir = tmp_path / "runs"

    def write(self, spec: dict, filename: Optional[str] = None) -> Path:
        path = self.tmp_path / (filename or f"{spec.get('name', 'scenario')}.yaml")
        path.write_text(yaml.safe_dump(spec, sort_keys=False))
        return path

    def argv(self, path: Path) -> list[str]:
        return [*auvsim_command(), "run", str(path), "--runs-dir", str(self.runs_dir), "--quiet", "--print-run-dir"]

    def run_file(self, path: Path, timeout_s: float = RUN_TIMEOUT_S) -> Run:
        p = subprocess.run(self.argv(path), capture_output=True, text=True, timeout=timeout_s,
                           stdin=subprocess.DEVNULL)
        lines = p.stdout.strip().splitlines()
        run_dir = Path(lines[-1]) if lines and Path(lines[-1]).is_dir() else None
        return Run(p.returncode, p.stdout, p.stderr, run_dir)

    def run(self, spec: dict, timeout_s: float = RUN_TIMEOUT_S) -> Run:
        """Runs one scenario; fails the test unless the run finished with exit status 0."""
        run = self.run_file(self.write(spec), timeout_s)
        assert run.returncode == 0 and run.run_dir is not None, (
            f"auvsim run {spec.get('name')} exited {run.returncode}\nstdout:\n{run.stdout}\nstderr:\n{run.stderr}")
        return run

    def run_files(self, paths: list[Path], timeout_s: float = RUN_TIMEOUT_S) -> list[Run]:
        """Runs several scenario files at once (each run has its own bus), each to exit status 0."""
        with ThreadPoolExecutor(max_workers=len(paths)) as pool:
            runs = list(pool.map(lambda p: self.run_file(p, timeout_s), paths))
        for path, run in zip(paths, runs):
            assert run.returncode == 0 and run.run_dir is not None, (
                f"auvsim run {path} exited {run.returncode}\nstderr:\n{run.stderr}")
        return runs

    def interrupt(self, spec: dict, deadline_s: float = 60.0, exit_timeout_s: float = 30.0) -> tuple[Run, float]:
        """Starts a run, waits (bounded) until the plant's log shows progress, sends SIGINT to the
        launcher as Ctrl-C would, and waits (bounded) for it to exit. Returns the run and the
        wall time from SIGINT to exit [s]."""
        proc = subprocess.Popen(self.argv(self.write(spec)), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                stdin=subprocess.DEVNULL, text=True)
        try:
            plant_log = wait_for(lambda: next((p for p in self.runs_dir.glob("*/logs/plant.log")
                                               if "plant: progress t = " in p.read_text(errors="replace")), None),
                                 deadline_s, "the plant's progress line", proc)
            sent = time.monotonic()
            proc.send_signal(signal.SIGINT)
            out, err = proc.communicate(timeout=exit_timeout_s)
            took = time.monotonic() - sent
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
        return Run(proc.returncode, out, err, plant_log.parent.parent), took


@pytest.fixture
def runner(tmp_path: Path) -> ScenarioRunner:
    return ScenarioRunner(tmp_path)


# ----------------------------------------------------------------------------- log access

def series(states: list, attr: str, index: int):
    """(times [s], values) of one component of an AUV_STATE field."""
    t = np.array([s.utime * 1e-6 for s in states])
    x = np.array([getattr(s, attr)[index] for s in states])
    return t, x


def at_times(states: list, times_s: list[float]) -> list:
    """The AUV_STATE messages stamped at the given simulation times (exact control ticks)."""
    by_utime = {s.utime: s for s in states}
    out = []
    for t in times_s:
        key = round(t * 1e6)
        assert key in by_utime, f"no AUV_STATE at t = {t} s"
        out.append(by_utime[key])
    return out


def wait_for(probe, deadline_s: float, what: str, proc: Optional[subprocess.Popen] = None):
    """Polls `probe()` until it returns something truthy; fails after deadline_s or if `proc` exits."""
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        found = probe()
        if found:
            return found
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"the launcher exited ({proc.returncode}) before {what} appeared")
        time.sleep(0.05)
    pytest.fail(f"no {what} within {deadline_s} s")


PROGRAMS = {"plant": "plant_mujoco", "logger": "bus_logger", "open_loop": "open_loop"}  # child -> its argv


def process_left(pid: int, program: str) -> Optional[str]:
    """None if no process of ours is left at pid; else what is there. A pid reused by an
    unrelated program counts as gone; a zombie or a live process running `program` does not."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        pass
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return None  # exited in between
    state = stat.rsplit(")", 1)[1].split()[0]
    if state == "Z":
        return f"zombie (state Z): {stat.strip()}"
    if program in cmdline:
        return f"alive (state {state}): {cmdline}"
    return None
