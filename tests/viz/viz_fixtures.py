"""Helpers of the recorder tests: a short case-study run through the real `auvsim run`, and the
contents of an .rrd read back with Rerun's own reader (rerun.chunk.RrdReader)."""
from __future__ import annotations

import subprocess
import sys
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import pyarrow as pa
import yaml

import viz  # noqa: F401  (Rerun analytics off before rerun is imported)
from rerun.chunk import RrdReader

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "cs1_sway_100mm.yaml"
SHORT_DURATION_S = 5.0
RUN_TIMEOUT_S = 120.0


def auvsim_command() -> list[str]:
    script = Path(sys.executable).parent / "auvsim"
    return [str(script)] if script.exists() else [sys.executable, "-m", "auvsim.cli"]


def run_short_case_study(tmp: Path) -> Path:
    """cs1_sway_100mm shortened to SHORT_DURATION_S, vehicle file by absolute path; returns the run folder."""
    spec = yaml.safe_load(SCENARIO.read_text())
    spec["name"] = "cs1_viz_short"
    spec["duration_s"] = SHORT_DURATION_S
    spec["vehicle"]["file"] = str((SCENARIO.parent / spec["vehicle"]["file"]).resolve())
    path = tmp / "cs1_viz_short.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    p = subprocess.run([*auvsim_command(), "run", str(path), "--runs-dir", str(tmp / "runs"), "--quiet",
                        "--print-run-dir"], capture_output=True, text=True, timeout=RUN_TIMEOUT_S,
                       stdin=subprocess.DEVNULL)
    lines = p.stdout.strip().splitlines()
    assert p.returncode == 0 and lines and Path(lines[-1]).is_dir(), (
        f"auvsim run exited {p.returncode}\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}")
    return Path(lines[-1])


@dataclass
class Entity:
    static: dict = field(default_factory=dict)   # component -> value (list of instances)
    times_ns: list = field(default_factory=list)  # sim_time of each temporal row, in time order
    columns: dict = field(default_factory=lambda: defaultdict(list))  # component -> per row value or None
    records: list = field(default_factory=list)   # (sim_time, {component: value}) per temporal row, in time order

    @property
    def rows(self) -> int:
        return len(self.times_ns)


def read_rrd(path: Path) -> dict[str, Entity]:
    """Entity path -> its static components and its temporal rows on the sim_time timeline."""
    out: dict[str, Entity] = defaultdict(Entity)
    pending: dict[str, list] = defaultdict(list)
    for chunk in RrdReader(path).stream():
        rb = chunk.to_record_batch()
        names = rb.schema.names
        comps = [n for n in names if ":" in n]
        if chunk.is_static:
            for n in comps:
                out[chunk.entity_path].static[n] = rb.column(names.index(n)).to_pylist()[-1]
            continue
        times = rb.column(names.index("sim_time")).cast(pa.int64()).to_pylist()
        cols = {n: rb.column(names.index(n)).to_pylist() for n in comps}
        pending[chunk.entity_path] += [(t, {n: cols[n][i] for n in comps}) for i, t in enumerate(times)]
    for path_, rows in pending.items():
        rows.sort(key=lambda r: r[0])
        e = out[path_]
        for t, values in rows:
            e.times_ns.append(t)
            e.records.append((t, values))
            for n, v in values.items():
                e.columns[n].append(v)
    return dict(out)


def blueprint_entities(path: Path) -> list[str]:
    reader = RrdReader(path)
    bps = reader.blueprints()
    return sorted({c.entity_path for c in reader.stream(store=bps[0])}) if bps else []
