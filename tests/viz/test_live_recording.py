"""The live recorder (`auvsim run --recorder live`, python -m viz) draws what the replay of the same
run's log draws: the demo mission cut to 40 s recorded live, then its bus.lcmlog replayed into a
second file; both have the same entities with the same components (hidden targets, the survey area
and swath, the /geo entities of mission.origin), and the same blueprint: the top-down camera over
the mission and the Map tab. The live recorder's vehicle comes from recorder.json, the replay's
from scenario.resolved.yaml. The run leaves track.geojson all the same."""
from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import pytest
import yaml
from rerun.chunk import RrdReader

from viz_fixtures import REPO, RUN_TIMEOUT_S, auvsim_command, read_rrd

SCENARIO = REPO / "scenarios" / "poi_survey.yaml"
SHORT_S = 40.0


# components that hold the blueprint's random ids (of views, containers, visualizer instructions)
ID_COMPONENTS = ("ActiveVisualizers:instruction_ids", "ViewportBlueprint:root_container", "ContainerBlueprint:contents")


def _blueprint(path: Path) -> dict:
    """Per blueprint entity, without the views' random ids: its components' values, in a sorted
    list of their texts (the order of the views' chunks is not the layout)."""
    reader = RrdReader(path)
    out: dict = {}
    for chunk in reader.stream(store=reader.blueprints()[0]):
        rb = chunk.to_record_batch()
        parts = chunk.entity_path.split("/")
        key = "/".join(p for p in parts if len(p) != 36)   # a uuid is 36 characters
        for name in rb.schema.names:
            if ":" in name and name not in ID_COMPONENTS:
                out.setdefault(key, {}).setdefault(name, []).extend(rb.column(rb.schema.names.index(name)).to_pylist())
    return {k: {n: sorted(map(str, v)) for n, v in comps.items()} for k, comps in out.items()}


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("live")
    spec = yaml.safe_load(SCENARIO.read_text())
    spec["name"], spec["duration_s"] = "poi_live_short", SHORT_S
    spec["vehicle"]["file"] = str((SCENARIO.parent / spec["vehicle"]["file"]).resolve())
    path = tmp / "short.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    p = subprocess.run([*auvsim_command(), "run", str(path), "--runs-dir", str(tmp / "runs"), "--quiet", "--no-plot",
                        "--recorder", "live", "--print-run-dir"], capture_output=True, text=True,
                       timeout=RUN_TIMEOUT_S, stdin=subprocess.DEVNULL)
    assert p.returncode in (0, 1), p.stderr   # a mission cut at 40 s fails its success criteria
    run_dir = Path(p.stdout.strip().splitlines()[-1])
    replay = tmp / "replay.rrd"
    r = subprocess.run([*auvsim_command(), "replay", str(run_dir), "--out", str(replay)], capture_output=True,
                       text=True, timeout=RUN_TIMEOUT_S, stdin=subprocess.DEVNULL)
    assert r.returncode == 0, r.stderr
    return spec, run_dir / "recording.rrd", replay


def test_a_live_recorded_run_with_an_origin_leaves_track_geojson(recordings):
    """The live recorder writes the recording; the wrap-up's recording child still writes
    track.geojson from the log: the true track starts at the origin (the vehicle starts at NED
    (0, 0)), to 1e-8 deg (about a millimetre)."""
    spec, live_rrd, _replay = recordings
    doc = json.loads((live_rrd.parent / "track.geojson").read_text())
    truth = next(f for f in doc["features"] if f["properties"].get("source") == "truth")
    lon, lat = truth["geometry"]["coordinates"][0]
    origin = spec["mission"]["origin"]
    assert (lat, lon) == pytest.approx((origin["latitude_deg"], origin["longitude_deg"]), abs=1e-8)


def test_the_live_recording_has_the_replays_entities_and_components(recordings):
    spec, live_rrd, replay_rrd = recordings
    live, replay = read_rrd(live_rrd), read_rrd(replay_rrd)
    assert {"/mission/targets", "/mission/survey/area", "/mission/survey/swath", "/geo/track/truth",
            "/geo/track/nav", "/geo/mission/targets", "/geo/mission/survey_area", "/geo/vehicle"} <= set(replay)
    assert sorted(live) == sorted(replay)
    for path in replay:
        assert set(live[path].static) == set(replay[path].static), path
        assert set(live[path].columns) == set(replay[path].columns), path
    # the targets of the scenario, at its (north, east) on the seabed
    targets = live["/mission/targets"].records[0][1]
    seabed = spec["environment"]["seabed_depth_m"]
    want = [[t["position_ne_m"][0], t["position_ne_m"][1], seabed - 0.05] for t in spec["mission"]["hidden_targets"]]
    got = next(v for k, v in targets.items() if k.endswith("positions") or k.endswith("Position3D"))
    assert [c for p in got for c in p] == pytest.approx([c for p in want for c in p], abs=1e-5)   # float32


def test_the_live_recordings_blueprint_is_the_replays(recordings):
    spec, live_rrd, replay_rrd = recordings
    live, replay = _blueprint(live_rrd), _blueprint(replay_rrd)
    eye = [v for k, v in live.items() if k.endswith("EyeControls3D")]
    assert len(eye) == 1, sorted(live)   # the top-down view's camera (the 3D view's is the viewer's own)
    # the mission's extent: the start (0, 0), the targets and the survey area's corners (its centre
    # +- half its length north and half its width east): north 0 .. 45, east -10 .. 10; the camera
    # above its centre, high enough for a 55 deg field of view to hold the larger side and 5 m on each side
    area = spec["mission"]["survey"]["area"]
    norths = [0.0, *(t["position_ne_m"][0] for t in spec["mission"]["hidden_targets"]),
              area["center_ne_m"][0] - area["length_m"] / 2, area["center_ne_m"][0] + area["length_m"] / 2]
    easts = [0.0, *(t["position_ne_m"][1] for t in spec["mission"]["hidden_targets"]),
             area["center_ne_m"][1] - area["width_m"] / 2, area["center_ne_m"][1] + area["width_m"] / 2]
    span = max(max(norths) - min(norths), max(easts) - min(easts)) + 10.0
    seabed = spec["environment"]["seabed_depth_m"]
    height = span / (2.0 * math.tan(math.radians(55.0) / 2.0))
    centre = [(max(norths) + min(norths)) / 2, (max(easts) + min(easts)) / 2]
    (controls,) = eye
    position = json.loads(controls["EyeControls3D:position"][0])[0]
    target = json.loads(controls["EyeControls3D:look_target"][0])[0]
    assert position == pytest.approx([*centre, seabed - height], abs=1e-3)
    assert target == pytest.approx([*centre, seabed], abs=1e-3)
    assert "['Map']" in live["/view"]["ViewBlueprint:class_identifier"]   # mission.origin: the Map tab
    assert live == replay
