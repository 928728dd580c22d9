"""Headless render check: rerun-sdk's own viewer (`rerun --headless`, software Vulkan) opens a short
case-study run's recording (viz.screenshot) and draws it: the time cursor sits where it was put, no
view reports an error, the picture is not blank, and the 3D view shows the yellow hull where the
vehicle's true pose at that time projects with the camera the test set.

Skips when the machine cannot render: no Vulkan loader or driver (Debian: mesa-vulkan-drivers,
Mesa's lavapipe software rasterizer, which pulls in libvulkan1). No X server or Xvfb is needed."""
from __future__ import annotations

import io
import math

import numpy as np
import pytest

from viz_fixtures import run_short_case_study

from auvbus.eventlog import read_log
from viz import screenshot
from viz.recording import COLOR_HULL, VIEW_3D_NAME

SIZE = (1400, 900)
CURSOR_S = 3.0              # within the 5 s short run: the sway pair pushes, the path has begun
RENDER_TIMEOUT_S = 40.0
HULL_LENGTH_M, HULL_DIAMETER_M = 3.5, 0.2   # vehicles/case_study.yaml

pytestmark = pytest.mark.timeout(60)


def _rgb(png: bytes) -> np.ndarray:
    Image = pytest.importorskip("PIL.Image", reason="Pillow (comes with matplotlib) decodes the PNGs")
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int16)


def _hull_mask(rgb: np.ndarray) -> np.ndarray:
    """Pixels of the hull's yellow (COLOR_HULL, shaded): red and green well above blue."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    assert COLOR_HULL[2] < 0.3 * min(COLOR_HULL[:2])  # the test's notion of the hull colour still holds
    return (r > 100) & (g > 80) & (r - b > 70) & (g - b > 55) & (np.abs(r - g) < 70)


def test_headless_viewer_draws_the_vehicle_where_its_pose_projects(tmp_path):
    reason = screenshot.missing_graphics()
    if reason:
        pytest.skip(f"no headless render here: {reason}")
    run_dir = run_short_case_study(tmp_path)
    states = read_log(run_dir / "bus.lcmlog")["AUV_STATE"]
    pose = next(s for s in reversed(states) if s.utime <= CURSOR_S * 1e6)
    cg = np.asarray(pose.position_ned, dtype=float)
    # The camera: looking at a point 1.2 m north-east of the vehicle from 9 m away, above and to the
    # south-west, so the vehicle is off the view's centre and its place in the picture says
    # something about the projection.
    target = cg + [1.2, 1.2, 0.0]
    direction = np.array([-0.8, -0.6, -1.0]) / math.sqrt(0.64 + 0.36 + 1.0)
    eye = target + 9.0 * direction
    shot = screenshot.render(run_dir / "recording.rrd", tmp_path / "viewer.png", time_s=CURSOR_S, size=SIZE,
                             views=[VIEW_3D_NAME], settle_s=0.0, timeout_s=RENDER_TIMEOUT_S,
                             log_path=tmp_path / "viewer.log", eye_target=(eye.tolist(), target.tolist()))

    assert shot.cursor_s == pytest.approx(CURSOR_S, abs=0.011), "the time cursor is not where it was put"
    assert shot.errors == []

    whole = _rgb(shot.png)
    assert whole.shape[:2] == (SIZE[1], SIZE[0])
    assert (tmp_path / "viewer.png").stat().st_size > 10_000
    assert whole.std() > 10 and len(np.unique(whole.reshape(-1, 3), axis=0)) > 200, "the viewer drew a blank"

    view = _rgb(shot.view_pngs[VIEW_3D_NAME])
    h, w = view.shape[:2]
    assert h > 200 and w > 250, f"3D view only {w}x{h}"
    assert view.std() > 10 and len(np.unique(view.reshape(-1, 3), axis=0)) > 100, "the 3D view is blank"
    mask = _hull_mask(view)
    assert mask.sum() > 0.002 * h * w, "no hull in the 3D view"

    # Where the pose says: the hull's pixels cover the box of the projected hull (an ellipsoid of the
    # hull's length and diameter at the true pose, sampled over its surface), within a few pixels.
    up = [0.0, 0.0, -1.0]
    box = projected_hull_box(cg, pose.quat_wxyz_ned_body, eye, target, up, (w, h))
    ys, xs = np.nonzero(mask)
    drawn = (float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max()))
    tol = 0.02 * w
    assert all(abs(a - b) < tol for a, b in zip(drawn, box)), f"hull drawn over {drawn}, its pose projects to {box}"
    # ... and the vehicle is away from the view's centre, where the camera looks.
    centre = ((box[0] + box[2]) / 2, (box[1] + box[3]) / 2)
    assert math.dist(centre, (w / 2, h / 2)) > 0.15 * w


def projected_hull_box(cg, quat_wxyz, eye, target, up, size) -> tuple[float, float, float, float]:
    """(x min, y min, x max, y max) [px] of the hull's surface points projected into the view."""
    qw, qx, qy, qz = quat_wxyz
    rot = np.array([[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
                    [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
                    [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]])
    u, v = np.meshgrid(np.linspace(0, math.pi, 60), np.linspace(0, 2 * math.pi, 120))
    body = np.stack([HULL_LENGTH_M / 2 * np.cos(u), HULL_DIAMETER_M / 2 * np.sin(u) * np.cos(v),
                     HULL_DIAMETER_M / 2 * np.sin(u) * np.sin(v)], axis=-1).reshape(-1, 3)
    pts = [screenshot.project(cg + rot @ b, eye, target, up, size) for b in body]
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    return min(xs), min(ys), max(xs), max(ys)


@pytest.mark.unit
def test_projection_of_known_points():
    """The pinhole model the test uses: the look target is the view's centre; a point one unit
    to the right at depth d is (h / 2) / (d tan(fov / 2)) pixels to the right of it."""
    eye, target, up, size = [0.0, 0.0, -10.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], (800, 600)
    assert screenshot.project(target, eye, target, up, size) == pytest.approx((400.0, 300.0))
    # looking down +z (NED: from above) with north up: east is to the right
    x, y = screenshot.project([0.0, 1.0, 0.0], eye, target, up, size)
    assert x - 400.0 == pytest.approx(300.0 / (10.0 * math.tan(math.radians(55.0) / 2.0)))
    assert y == pytest.approx(300.0)
    x, y = screenshot.project([1.0, 0.0, 0.0], eye, target, up, size)
    assert x == pytest.approx(400.0) and y < 300.0
    assert screenshot.project([0.0, 0.0, -20.0], eye, target, up, size) is None   # behind the camera


def test_missing_graphics_names_the_package(monkeypatch):
    """Without a Vulkan loader the reason says what to install (it is the skip reason above)."""
    def no_vulkan(name, *a, **k):
        raise OSError(f"{name}: cannot open shared object file")
    monkeypatch.setattr(screenshot.ctypes, "CDLL", no_vulkan)
    reason = screenshot.missing_graphics()
    assert reason is not None and "mesa-vulkan-drivers" in reason
