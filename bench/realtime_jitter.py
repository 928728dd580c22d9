"""Real-time mode benchmark: plant + scripted references + autopilot at 100 Hz control, paced
to the wall clock, for a chosen duration at real-time factors 1 and 5. Prints the deviation of
the wall-clock control period (p50, p99, max) and the ticks later than a whole period, as the
plant measured them (metrics.json `clock_timing`).

usage: python bench/realtime_jitter.py [DURATION_S]   (default 600 s of simulated time per factor)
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
    for factor in (1.0, 5.0):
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
        d = t["period_deviation_ms"]
        print(f"  wall period {t['wall_period_ms']:.1f} ms over {t['periods']} periods: deviation p50 {d['p50']:.3f} ms, "
              f"p99 {d['p99']:.3f} ms, max {d['max']:.3f} ms; missed ticks {t['missed_ticks']}; "
              f"achieved {m['realtime_factor']:.3f}x (target: p99 < 1 ms, no missed tick)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
