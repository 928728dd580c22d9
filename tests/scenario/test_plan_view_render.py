"""plan_view.png of a short mission run: `auvsim run` writes it beside summary.png, and its pixels
show what the run did where it did it (the start marker at the start, the found and the missed
target at theirs, the cells the camera saw inside the rectangle, the mapping track's colour).
When the entry point draws no plan view (a run that stays in place): tests/unit/test_plan_view.py."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from auvsim.plots import CHANNELS, style

from conftest import Run, shipped

matplotlib = pytest.importorskip("matplotlib")
from matplotlib.image import imread  # noqa: E402

FOUND_NE_M = (8.0, 1.0)    # in the survey lane's 8 m swath (east 0 +- 4 m): found
MISSED_NE_M = (8.0, 7.0)   # 7 m abeam of the only lane: outside the swath, never found
COLOUR_TOLERANCE = 0.09    # per channel, of 1: antialiasing and the alpha of the pale fills


def _short_mission() -> dict:
    """The demo shrunk to one survey lane (a 10 x 8 m area, swath 8 m) and one 4 x 2 m rectangle."""
    spec = shipped("poi_survey")
    spec["name"] = "plan_view_short"
    spec["description"] = ("the demo shrunk: one survey lane, 2 hidden targets (one out of the swath), "
                           "one 4 x 2 m rectangle")
    spec["duration_s"] = 600.0
    spec["mission"]["survey"]["area"] = {"center_ne_m": [8.0, 0.0], "length_m": 10.0, "width_m": 8.0,
                                         "heading_deg": 0.0}
    spec["mission"]["hidden_targets"] = [{"id": 0, "position_ne_m": list(FOUND_NE_M)},
                                         {"id": 1, "position_ne_m": list(MISSED_NE_M)}]
    spec["mission"]["rectangle"] = {"length_m": 4.0, "width_m": 2.0, "heading_deg": 0.0}
    # start at the transit depth and map there (seabed 2.5 m below it, the camera's altitude): no dives
    spec["initial_state"]["position_ned_m"] = [0.0, 0.0, spec["mission"]["transit"]["depth_m"]]
    mission = spec["mission"]
    spec["environment"]["seabed_depth_m"] = mission["transit"]["depth_m"] + mission["camera"]["altitude_m"]
    spec.pop("success", None)
    return spec


def _run(runner, spec: dict, timeout_s: float = 200.0) -> Run:
    """`auvsim run` without the recording (the pictures are what is tested), to exit status 0."""
    import subprocess
    path = runner.write(spec)
    p = subprocess.run([*runner.argv(path), "--recorder", "none"], capture_output=True, text=True,
                       timeout=timeout_s, stdin=subprocess.DEVNULL)
    lines = p.stdout.strip().splitlines()
    assert p.returncode == 0 and lines and Path(lines[-1]).is_dir(), f"exit {p.returncode}\n{p.stderr}"
    return Run(p.returncode, p.stdout, p.stderr, Path(lines[-1]))


def _rgb(hex_colour: str) -> np.ndarray:
    return np.array([int(hex_colour[i:i + 2], 16) / 255.0 for i in (1, 3, 5)])


def _near(img: np.ndarray, colour: str) -> np.ndarray:
    return np.all(np.abs(img[..., :3] - _rgb(colour)) <= COLOUR_TOLERANCE, axis=-1)


def _around(mask: np.ndarray, pixel: tuple[int, int], radius: int) -> bool:
    x, y = pixel
    return bool(mask[max(y - radius, 0):y + radius + 1, max(x - radius, 0):x + radius + 1].any())


def test_a_short_mission_leaves_a_plan_view_whose_pixels_show_the_mission(runner, tmp_path):
    run = _run(runner, _short_mission())
    png = run.run_dir / "plan_view.png"
    assert png.exists() and (run.run_dir / "summary.png").exists()
    outcome = run.metrics["mission"]
    assert outcome["undetected_targets"] == [1] and [d["target_id"] for d in outcome["detections"]] == [0]

    # the same drawing again, to learn where its map landed in the picture (it is deterministic)
    from auvbus.eventlog import read_log
    from auvsim.plots.plan_view import draw_plan_view
    msgs = read_log(run.log_path, CHANNELS)
    title = "plan_view_short: " + run.metrics.get("scenario", "")
    where = draw_plan_view(msgs, tmp_path / "again.png", title, run.run_dir)
    assert where is not None
    img = imread(str(png))
    assert img.shape[:2] == (where.height_px, where.width_px)

    left, top, right, bottom = where.axes_px
    inside = img[top:bottom, left:right, :3]
    assert len(np.unique((inside * 255).astype(np.uint8).reshape(-1, 3), axis=0)) > 50  # not blank
    assert _near(inside, style.phase_colour(4)).sum() > 100  # the MAPPING track, in its colour
    assert _near(inside, style.phase_colour(2)).sum() > 100  # the SURVEY track

    start = msgs["AUV_STATE"][0].position_ned
    assert _around(_near(img, style.START), where.pixel(start[0], start[1]), 3)
    assert _around(_near(img, style.TARGET_MISSED), where.pixel(*MISSED_NE_M), 4)
    assert _around(_near(img, style.TARGET_FOUND), where.pixel(*FOUND_NE_M), 4)

    rect = msgs["AUV_MISSION_PLAN"][-1]
    n, e = rect.poi_center_ned[0][:2]
    (x0, y0), (x1, y1) = where.pixel(n + 1.8, e - 0.9), where.pixel(n - 1.8, e + 0.9)  # inside its 4 x 2 m
    box = img[y0:y1, x0:x1]
    seen = _near(box, style.SEEN_CELL).mean()
    coverage = run.metrics["pois"][0]["coverage"]
    assert coverage > 0.9 and seen > 0.3  # most of the box pale green (the track and the legs cross it)
    assert _near(box, style.UNSEEN_CELL).mean() <= 1.0 - coverage + 0.05
