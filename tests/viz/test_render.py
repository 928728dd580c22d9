"""Headless render check: rerun-sdk's own viewer (`rerun --headless`, software Vulkan) opens a short
case-study run's recording (viz.screenshot) and draws it: the time cursor sits where it was put, no
view reports an error, the picture is not blank, and the 3D view shows the yellow hull.

Skips when the machine cannot render: no Vulkan loader or driver (Debian: mesa-vulkan-drivers,
Mesa's lavapipe software rasterizer, which pulls in libvulkan1). No X server or Xvfb is needed."""
from __future__ import annotations

import io

import numpy as np
import pytest

from viz_fixtures import run_short_case_study

from viz import screenshot
from viz.recording import COLOR_HULL

SIZE = (1000, 700)
CURSOR_S = 3.0              # within the 5 s short run: the sway pair pushes, the path has begun
RENDER_TIMEOUT_S = 40.0

pytestmark = pytest.mark.timeout(60)


def _rgb(png: bytes) -> np.ndarray:
    Image = pytest.importorskip("PIL.Image", reason="Pillow (comes with matplotlib) decodes the PNGs")
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int16)


def _hull_pixels(rgb: np.ndarray) -> int:
    """Pixels of the hull's yellow (COLOR_HULL, shaded): red and green well above blue."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    assert COLOR_HULL[2] < 0.3 * min(COLOR_HULL[:2])  # the test's notion of the hull colour still holds
    return int(((r > 100) & (g > 80) & (r - b > 70) & (g - b > 55) & (np.abs(r - g) < 70)).sum())


def test_headless_viewer_draws_the_recording(tmp_path):
    reason = screenshot.missing_graphics()
    if reason:
        pytest.skip(f"no headless render here: {reason}")
    run_dir = run_short_case_study(tmp_path)
    shot = screenshot.render(run_dir / "recording.rrd", tmp_path / "viewer.png", time_s=CURSOR_S, size=SIZE,
                             views=["3D"], settle_s=0.0, timeout_s=RENDER_TIMEOUT_S,
                             log_path=tmp_path / "viewer.log")

    assert shot.cursor_s == pytest.approx(CURSOR_S, abs=0.011), "the time cursor is not where it was put"
    assert shot.errors == []

    whole = _rgb(shot.png)
    assert whole.shape[:2] == (SIZE[1], SIZE[0])
    assert (tmp_path / "viewer.png").stat().st_size > 10_000
    assert whole.std() > 10 and len(np.unique(whole.reshape(-1, 3), axis=0)) > 200, "the viewer drew a blank"

    view = _rgb(shot.view_pngs["3D"])
    h, w = view.shape[:2]
    assert h > 200 and w > 300, f"3D view only {w}x{h}"
    assert view.std() > 10 and len(np.unique(view.reshape(-1, 3), axis=0)) > 100, "the 3D view is blank"
    assert _hull_pixels(view) > 0.005 * h * w, "no hull in the 3D view"


def test_missing_graphics_names_the_package(monkeypatch):
    """Without a Vulkan loader the reason says what to install (it is the skip reason above)."""
    def no_vulkan(name, *a, **k):
        raise OSError(f"{name}: cannot open shared object file")
    monkeypatch.setattr(screenshot.ctypes, "CDLL", no_vulkan)
    reason = screenshot.missing_graphics()
    assert reason is not None and "mesa-vulkan-drivers" in reason
