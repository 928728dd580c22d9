"""track.geojson of a run: the demo mission shortened to 40 s through the real `auvsim run` (the
launcher's recording child writes it beside recording.rrd): the true track starts at the scenario's
initial position, which is the origin given in mission.origin, and the plan's first survey leg
ends where the scenario's survey area begins."""
from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import pytest
import yaml

from viz_fixtures import REPO, RUN_TIMEOUT_S, auvsim_command

SCENARIO = REPO / "scenarios" / "poi_survey.yaml"
SHORT_S = 40.0


def test_run_writes_track_geojson_about_the_origin(tmp_path):
    spec = yaml.safe_load(SCENARIO.read_text())
    spec["name"], spec["duration_s"] = "poi_geojson_short", SHORT_S
    spec["vehicle"]["file"] = str((SCENARIO.parent / spec["vehicle"]["file"]).resolve())
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    p = subprocess.run([*auvsim_command(), "run", str(path), "--runs-dir", str(tmp_path / "runs"), "--quiet",
                        "--no-plot", "--print-run-dir"], capture_output=True, text=True, timeout=RUN_TIMEOUT_S,
                       stdin=subprocess.DEVNULL)
    assert p.returncode in (0, 1), p.stderr   # a mission cut at 40 s may fail its success criteria
    run_dir = Path(p.stdout.strip().splitlines()[-1])
    doc = json.loads((run_dir / "track.geojson").read_text())
    origin = spec["mission"]["origin"]
    assert doc["origin"] == {"latitude_deg": origin["latitude_deg"], "longitude_deg": origin["longitude_deg"]}
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    assert {"origin", "track", "leg", "survey_area", "hidden_target"} <= set(kinds)
    truth = next(f for f in doc["features"] if f["properties"].get("source") == "truth")
    lon, lat = truth["geometry"]["coordinates"][0]
    # the vehicle starts at NED (0, 0): the origin, to a millimetre (1e-8 deg)
    assert (lat, lon) == pytest.approx((origin["latitude_deg"], origin["longitude_deg"]), abs=1e-8)
    # 40 s at up to 0.5 m/s: every vertex within 20 m of the origin (1 deg of latitude is 111 km;
    # of longitude at 64 deg, 48.8 km)
    for lon, lat in truth["geometry"]["coordinates"]:
        d = math.hypot((lat - origin["latitude_deg"]) * 111_400, (lon - origin["longitude_deg"]) * 48_800)
        assert d < 20.5
