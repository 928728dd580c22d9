"""The recording's cost beside the run's, for `make bench`: the demo (scenarios/poi_survey.yaml) is
run once through `auvsim run --recorder none --no-plot`, then its recording is built from the
run's bus log (viz.replay.build_recording, what the launcher's wrap-up does) in a fresh Python
process, REPEAT times; and once more recording every message (record_period_s 0: no thinning),
for what the thinning saves. It prints, with the load average at the time:

- the run's wall time (metrics.json wall_time_s: the launcher's, from the start of its processes to
  the end of the run) and its simulated time;
- per build: its wall time and CPU time (the build alone: the process's start and the viewer
  library's import apart, printed beside), the median of the repeats, and the build's share of the
  run's wall time (the target is at most 10 %);
- the recording's size and the rows of the busiest time series;
- the GeoJSON's cost (viz.replay.write_geojson) when the scenario sets mission.origin.

    .venv/bin/python bench/recording.py [SCENARIO] [--repeat N] [--run-dir RUN_DIR]

--run-dir takes an existing run folder instead of running the scenario (its metrics.json gives the
run's wall time). A script that prints figures, not a test: it asserts nothing about them.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PY = sys.executable
AUVSIM = [str(Path(PY).parent / "auvsim")] if (Path(PY).parent / "auvsim").exists() else [PY, "-m", "auvsim.cli"]

BUILD = """
import json, sys, time
w0, c0 = time.perf_counter(), time.process_time()
import viz.replay as replay
from viz.recording import record_period_for
w1, c1 = time.perf_counter(), time.process_time()
period = None if sys.argv[3] == "auto" else float(sys.argv[3])
r = replay.build_recording(sys.argv[1], sys.argv[2], record_period_s=period)
w2, c2 = time.perf_counter(), time.process_time()
geo = None
if sys.argv[4] == "geo":
    g = replay.write_geojson(sys.argv[1], sys.argv[2] + ".geojson")
    if g is not None:
        geo = {"wall_s": time.perf_counter() - w2, "cpu_s": time.process_time() - c2}
print(json.dumps({"import_wall_s": w1 - w0, "import_cpu_s": c1 - c0, "build_wall_s": w2 - w1, "build_cpu_s": c2 - c1,
                  "messages": sum(r.messages.values()), "geojson": geo}))
"""


def build(run_dir: Path, out: Path, period: str, geo: bool) -> dict:
    p = subprocess.run([PY, "-c", BUILD, str(run_dir), str(out), period, "geo" if geo else "-"], cwd=REPO,
                       capture_output=True, text=True, timeout=600, stdin=subprocess.DEVNULL)
    if p.returncode != 0:
        raise SystemExit(f"bench/recording.py: the build failed:\n{p.stderr}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def rows_of(rrd: Path, entity: str = "/plots/position/north/truth") -> int:
    sys.path.insert(0, str(REPO))
    import viz  # noqa: F401  (Rerun analytics off)
    from rerun.chunk import RrdReader
    return sum(c.num_rows for c in RrdReader(str(rrd)).stream() if c.entity_path == entity and not c.is_static)


def main() -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", default=str(REPO / "scenarios" / "poi_survey.yaml"))
    parser.add_argument("--repeat", type=int, default=3, help="builds of the thinned recording (default %(default)s)")
    parser.add_argument("--run-dir", type=Path, help="an existing run folder instead of a new run")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_recording_") as tmp:
        tmp = Path(tmp)
        if args.run_dir is None:
            p = subprocess.run([*AUVSIM, "run", args.scenario, "--runs-dir", str(tmp / "runs"), "--recorder", "none",
                                "--no-plot", "--quiet", "--print-run-dir"], cwd=REPO, capture_output=True, text=True,
                               timeout=1800, stdin=subprocess.DEVNULL)
            if p.returncode != 0 or not p.stdout.strip():
                raise SystemExit(f"bench/recording.py: auvsim run failed ({p.returncode}):\n{p.stderr[-3000:]}")
            run_dir = Path(p.stdout.strip().splitlines()[-1])
        else:
            run_dir = args.run_dir
        metrics = json.loads((run_dir / "metrics.json").read_text())
        run_wall, sim = float(metrics["wall_time_s"]), float(metrics["sim_time_s"])
        load = os.getloadavg()
        thinned = [build(run_dir, tmp / f"thinned{i}.rrd", "auto", geo=(i == 0)) for i in range(max(1, args.repeat))]
        every = build(run_dir, tmp / "every.rrd", "0", geo=False)
        med = {k: statistics.median(b[k] for b in thinned) for k in ("build_wall_s", "build_cpu_s", "import_wall_s")}
        print(f"recording vs run: {Path(args.scenario).name if args.run_dir is None else run_dir.name}, "
              f"{sim:.0f} s simulated; load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
        print(f"  run wall time (metrics.json wall_time_s)      {run_wall:8.2f} s")
        print(f"  recording build, thinned (median of {len(thinned)})      {med['build_wall_s']:8.2f} s wall "
              f"({100 * med['build_wall_s'] / run_wall:.1f} % of the run; target <= 10 %), "
              f"{med['build_cpu_s']:.2f} s CPU; + {med['import_wall_s']:.2f} s importing Rerun")
        print(f"  recording build, every message              {every['build_wall_s']:8.2f} s wall "
              f"({100 * every['build_wall_s'] / run_wall:.1f} % of the run), {every['build_cpu_s']:.2f} s CPU")
        print(f"  recording size: thinned {(tmp / 'thinned0.rrd').stat().st_size / 1e6:.1f} MB, every message "
              f"{(tmp / 'every.rrd').stat().st_size / 1e6:.1f} MB; rows of /plots/position/north/truth: "
              f"{rows_of(tmp / 'thinned0.rrd')} thinned, {rows_of(tmp / 'every.rrd')} every message "
              f"({thinned[0]['messages']} messages in the log's recorded channels)")
        geo = thinned[0]["geojson"]
        if geo is not None:
            print(f"  track.geojson (mission.origin set)           {geo['wall_s']:8.2f} s wall, {geo['cpu_s']:.2f} s CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
