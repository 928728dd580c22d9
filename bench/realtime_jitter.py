"""Real-time mode benchmark: plant + scripted references + autopilot at 100 Hz control, paced
to the wall clock, for a chosen duration at real-time factors 1 and 5. Prints the deviation of
the wall-clock control period (p50, p99, max) and the ticks later than a whole period, as the
plant measured them (metrics.json `clock_timing`).

usage: python bench/realtime_jitter.py [DURATION_S [FACTORS]]   (default 600 s of simulated time at 1,5)
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]


def main() -> int:
    duration_s = float(sys.argv[1]) if len(sys.argv) > 1 else 600.0
    tmp = Path(tempfile.mkdtemp(prefix="auvsim-rt-"))
    base = yaml.safe_load((REPO / "scenarios" / "cs1_sway_100mm.yaml").read_text())
    base["vehicle"]["file"] = str(REPO / "vehicles" / "case_study.yaml")
    factors = [float(f) for f in sys.argv[2].split(",")] if len(sys.argv) > 2 else [1.0, 5.0]
    for factor in factors:
        spec = dict(base, name=f"realtime_x{factor:g}", duration_s=duration_s)
        spec["clock"] = dict(base["clock"], mode="realtime", realtime_factor=factor, control_period_s=0.01)
        path = tmp / f"{spec['name']}.yaml"
        path.write_text(yaml.safe_dump(spec))
        print(f"real-time factor {factor:g}: {duration_s:.0f} s simulated, {duration_s / factor:.0f} s wall ...",
              flush=True)
        out = subprocess.run([sys.executable, "-m", "auvsim.cli", "run", str(path), "--runs-dir", str(tmp / "runs"),
                              "--quiet", "--print-run-dir"], capture_output=True, text=True)
        if out.returncode != 0:
            print(out.stderr)
            return 1
        m = json.loads((Path(out.stdout.strip().splitlines()[-1]) / "metrics.json").read_text())
        t = m["clock_timing"]
        d, late, work = t["period_deviation_ms"], t["start_late_ms"], t["tick_work_ms"]
        print(f"  wall period {t['wall_period_ms']:.1f} ms over {t['periods']} periods: deviation p50 {d['p50']:.3f} ms, "
              f"p99 {d['p99']:.3f} ms, max {d['max']:.3f} ms; missed ticks {t['missed_ticks']}; "
              f"achieved {m['realtime_factor']:.3f}x (target: p99 < 1 ms, no missed tick)")
        print(f"  tick start after its instant: p50 {late['p50']:.3f} ms, p99 {late['p99']:.3f} ms, max {late['max']:.3f} ms;"
              f" the loop's own work per tick: p50 {work['p50']:.3f} ms, p99 {work['p99']:.3f} ms, max {work['max']:.3f} ms")
        print(f"  CPU steal by the hypervisor during the run: {t.get('cpu_steal_ms', float('nan')):.0f} ms; "
              f"missed ticks with steal within 60 ms: {t['missed_ticks_with_cpu_steal']} of {t['missed_ticks']}")
        for miss in t["missed_tick_detail"][:10]:
            print(f"    at {miss['wall_since_start_s']:8.2f} s wall: period {miss['period_ms']:.1f} ms, work of the tick "
                  f"before {miss['previous_tick_work_ms']:.3f} ms, steal nearby {miss['cpu_steal_nearby_ms']:.0f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
