"""A run's recording rendered by the real Rerun viewer, headless, to a PNG (README screenshot, render check).

`render(rrd, out_png)` starts the viewer binary of rerun-sdk as `rerun --headless` (no window and no
X server: an offscreen egui harness; wgpu still needs a Vulkan adapter, e.g. Mesa's lavapipe
software rasterizer from Debian's mesa-vulkan-drivers), listening on 127.0.0.1 only, on a free
port, with the .rrd on its command line. It then drives it through `rerun.experimental.ViewerClient`:
waits until the file is loaded, edits the recording's blueprint for the picture (the 3D view's camera
following the vehicle, blueprint, selection and top panels hidden, time panel collapsed to
its bar), moves the time cursor to `time_s` and pauses, takes the screenshot, and ends the viewer
(its own process group, by pid). The waits for the viewer to listen and to load are bounded by
`timeout_s`; each ViewerClient call after that by 15 s (its own bound).

    python -m viz.screenshot RUN_DIR_OR_RRD --out docs/recording.png --time 450 --size 1600x900

docs/make_screenshot.sh makes the README's picture with it; tests/viz/test_render.py checks with it
that the viewer draws a recording.

`missing_graphics()` says why this machine cannot render (no Vulkan loader or driver), or None.
The blueprint edits leave the recording file untouched: they live in the viewer's memory only.
"""
from __future__ import annotations

import argparse
import ctypes
import glob
import io
import math
import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field

import numpy as np
from pathlib import Path
from typing import Optional, Sequence

from viz import _analytics
from viz.recording import FOV_Y_RAD, TIMELINE, VIEW_3D_NAME, VehicleInfo

LOOPBACK = "127.0.0.1"
ICD_DIRS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d")
# Camera direction from the vehicle: from the south-west and above (NED: -x south, -y west, -z up),
# and its distance in hull lengths: the camera follows the vehicle, whatever the mission's size.
EYE_DIRECTION = (-0.8, -0.6, -1.0)
EYE_DISTANCE = 3.0


def missing_graphics() -> Optional[str]:
    """Why the headless viewer cannot render here (None when a Vulkan loader and a driver are present)."""
    try:
        ctypes.CDLL("libvulkan.so.1")
    except OSError:
        return "no Vulkan loader (libvulkan.so.1; Debian: apt-get install mesa-vulkan-drivers)"
    if not os.environ.get("VK_ICD_FILENAMES") and not os.environ.get("VK_DRIVER_FILES") and \
            not any(glob.glob(os.path.join(d, "*.json")) for d in ICD_DIRS):
        return "no Vulkan driver (ICD) installed (Debian: apt-get install mesa-vulkan-drivers for lavapipe)"
    if _analytics.rerun_cli() is None:
        return "the rerun viewer binary (package rerun_cli of rerun-sdk) is not installed"
    return None


@dataclass
class Shot:
    """What `render` saw."""
    png: bytes                              # the whole viewer
    view_pngs: dict = field(default_factory=dict)   # name or class asked for -> PNG of that view alone
    errors: list = field(default_factory=list)      # "view: summary" of every error a view reported
    time_s: float = 0.0                     # where the cursor was asked to be
    eye: Optional[list] = None              # the 3D view's camera position and look target (NED) [m]
    target: Optional[list] = None
    cursor_s: Optional[float] = None        # where the viewer says it was, on sim_time


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((LOOPBACK, 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.2)
        return s.connect_ex((LOOPBACK, port)) == 0


def vehicle_path(rrd: Path, until_s: float) -> list[tuple[float, float, float]]:
    """Positions of /auv/body (NED) up to `until_s` of sim_time, read from the file."""
    from rerun.chunk import RrdReader
    limit_us = until_s * 1e6
    rows = []
    for chunk in RrdReader(str(rrd)).stream():
        if chunk.entity_path != "/auv/body" or chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        names = rb.schema.names
        if "Transform3D:translation" not in names or TIMELINE not in names:
            continue
        times = rb.column(names.index(TIMELINE)).to_pylist()
        values = rb.column(names.index("Transform3D:translation")).to_pylist()
        for t, v in zip(times, values):
            us = t / 1000 if isinstance(t, int) else t.total_seconds() * 1e6  # duration: ns or timedelta
            if v and us <= limit_us:
                rows.append((us, tuple(map(float, v[0]))))
    rows.sort()
    return [p for _, p in rows]


def camera(path: Sequence[tuple[float, float, float]], vehicle: VehicleInfo, distance_factor: float = EYE_DISTANCE,
           direction: Sequence[float] = EYE_DIRECTION) -> tuple[list[float], list[float]]:
    """(eye position, look target): the vehicle where the path so far ends (its start without a
    path), seen from `direction` (NED, from the vehicle towards the eye), `distance_factor` hull
    lengths away."""
    target = list(map(float, path[-1])) if path else list(vehicle.initial_position_ned_m)
    n = math.sqrt(sum(c * c for c in direction))
    eye = [t + distance_factor * vehicle.length_m * c / n for t, c in zip(target, direction)]
    return eye, target


def project(point: Sequence[float], eye: Sequence[float], target: Sequence[float], up: Sequence[float],
            size: tuple[int, int], fov_y_rad: float = FOV_Y_RAD) -> Optional[tuple[float, float]]:
    """Pixel (x right, y down, from the view's top-left corner) of a world point in a view of
    `size` (width, height) whose perspective camera sits at `eye`, looks at `target` with `up`
    towards the top of the view and sees fov_y_rad from its bottom to its top (the Rerun
    viewer's 3D camera); None behind the camera."""
    e, f = np.asarray(eye, float), np.asarray(target, float) - np.asarray(eye, float)
    f /= np.linalg.norm(f)
    right = np.cross(f, np.asarray(up, float))
    right /= np.linalg.norm(right)
    true_up = np.cross(right, f)
    v = np.asarray(point, float) - e
    depth = float(v @ f)
    if depth <= 0.0:
        return None
    w, h = size
    scale = 0.5 * h / math.tan(fov_y_rad / 2.0)   # pixels per unit of (offset / depth)
    return 0.5 * w + scale * float(v @ right) / depth, 0.5 * h - scale * float(v @ true_up) / depth


def screenshot_blueprint(bp: dict, eye: Sequence[float], target: Sequence[float],
                         tab: Optional[str] = None, view: str = VIEW_3D_NAME) -> dict:
    """The viewer's blueprint (ViewerClient.get_blueprint form) with the camera of the 3D view
    named `view` set (up is the surface), the blueprint, selection and top panels out of the way,
    the time panel collapsed to its bar, `tab` shown. Other 3D views (the top-down one) keep theirs."""
    bp = dict(bp)
    views3d = [(path, a["ViewBlueprint"]) for path, a in bp.items()
               if a.get("ViewBlueprint", {}).get("class_identifier") == "3D"]
    named = [path for path, v in views3d if v.get("display_name") == view]
    for path in named or [p for p, _ in views3d[:1]]:
        bp[f"{path}/EyeControls3D"] = {"EyeControls3D": {
            "kind": "Orbital", "position": list(map(float, eye)), "look_target": list(map(float, target)),
            "eye_up": [0.0, 0.0, -1.0]}}
    for panel in ("blueprint_panel", "selection_panel", "top_panel"):
        bp[f"/{panel}"] = {"PanelBlueprint": {"state": "Hidden"}}
    time_panel = dict(bp.get("/time_panel", {}).get("TimePanelBlueprint", {}))
    time_panel.update(state="Collapsed", timeline=TIMELINE)
    bp["/time_panel"] = {"TimePanelBlueprint": time_panel}
    if tab is not None:
        names = {p: a.get("ContainerBlueprint", {}).get("display_name") for p, a in bp.items()}
        for path, archetypes in bp.items():
            box = archetypes.get("ContainerBlueprint", {})
            if box.get("container_kind") == "Tabs":
                for child in box.get("contents", []):
                    if names.get(child) == tab:
                        box["active_tab"] = child
    return bp


def _viewer_env() -> dict:
    env = dict(os.environ)
    env.pop("FORCE_RERUN_ANALYTICS", None)
    env.setdefault("WGPU_BACKEND", "vulkan")
    return env


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)  # its own session: the viewer and nothing else
        except ProcessLookupError:
            pass
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)


def render(rrd: Path, out_png: Optional[Path] = None, *, time_s: Optional[float] = None,
           size: tuple[int, int] = (1400, 900), tab: Optional[str] = None, views: Sequence[str] = (),
           distance_factor: float = EYE_DISTANCE, eye_direction: Sequence[float] = EYE_DIRECTION,
           settle_s: float = 10.0, timeout_s: float = 60.0, log_path: Optional[Path] = None,
           eye_target: Optional[tuple[Sequence[float], Sequence[float]]] = None) -> Shot:
    """Renders `rrd` in a headless viewer at `time_s` (default: 40 % into the run); writes `out_png`
    if given. `views`: views to capture alone as well, each a view's name or class (e.g. "3D").
    The 3D view's camera follows the vehicle (`camera`), or sits at `eye_target` (eye, look target).
    `settle_s`: the viewer's least age at the final screenshot, so that its start-up notices
    (software rasterizer, adapter, "headless viewer running"), shown for a few seconds, are gone.
    RuntimeError when the viewer cannot start, load or answer within `timeout_s`."""
    _analytics.disable()
    from rerun.experimental import ViewerClient

    rrd = Path(rrd).resolve()
    if not rrd.is_file():
        raise RuntimeError(f"{rrd}: no such recording")
    reason = missing_graphics()
    if reason:
        raise RuntimeError(reason)
    started = time.monotonic()
    deadline = started + timeout_s
    port = _free_port()
    log = open(log_path, "wb") if log_path is not None else subprocess.DEVNULL
    cmd = [str(_analytics.rerun_cli()), "--headless", "--bind", LOOPBACK, "--port", str(port),
           "--window-size", f"{size[0]}x{size[1]}", "--hide-welcome-screen", str(rrd)]
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True, env=_viewer_env())
    where = f" (see {log_path})" if log_path is not None else ""
    try:
        while not _listening(port):
            if proc.poll() is not None:
                raise RuntimeError(f"the viewer exited with status {proc.returncode}{where}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"the viewer did not listen on {LOOPBACK}:{port} in {timeout_s:.0f} s{where}")
            time.sleep(0.1)
        client = ViewerClient(f"rerun+http://{LOOPBACK}:{port}/proxy")
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"the viewer exited with status {proc.returncode}{where}")
            state = client.get_state()
            timelines = [t for r in state.recordings for t in r.timelines if t.name == TIMELINE]
            if not state.loading and timelines and state.views:
                break
            if time.monotonic() > deadline:
                raise RuntimeError(f"the viewer did not finish loading {rrd} in {timeout_s:.0f} s{where}")
            time.sleep(0.2)
        start_s, end_s = (timelines[0].start or 0) / 1e9, (timelines[0].end or 0) / 1e9
        t = start_s + 0.4 * (end_s - start_s) if time_s is None else min(max(time_s, start_s), end_s)

        eye, target = eye_target if eye_target is not None else \
            camera(vehicle_path(rrd, t), VehicleInfo.from_run_dir(rrd.parent), distance_factor, eye_direction)
        client.set_blueprint(screenshot_blueprint(client.get_blueprint(of="recording").blueprint, eye, target, tab),
                             of="recording")
        client.set_time(TIMELINE, duration=t, play_state="paused")
        client.take_screenshot(max_size=64)  # one painted frame with the new blueprint and time first
        while time.monotonic() - started < settle_s and time.monotonic() < deadline:
            time.sleep(0.5)
            client.take_screenshot(max_size=64)  # frames keep going while the notices time out
        png = client.take_screenshot()
        state = client.get_state()
        shot = Shot(png=png, time_s=t, eye=list(eye), target=list(target), errors=[f"{v.name}: {r.summary}" for v in state.views for r in v.reports
                                               if r.severity == "error"])
        active = [r for r in state.recordings
                  if r.store_id == state.active_recording and r.current_timeline == TIMELINE]
        if active and active[0].current_time is not None:
            shot.cursor_s = active[0].current_time / 1e9
        for name in views:
            ids = [v.view_id for v in state.views if name in (v.name, v.view_class)]
            if not ids:
                raise RuntimeError(f"no view named {name!r} (views: {[v.name for v in state.views]})")
            shot.view_pngs[name] = client.take_screenshot(ids[0])
    finally:
        _stop(proc)
        if log_path is not None:
            log.close()
    if out_png is not None:
        Path(out_png).parent.mkdir(parents=True, exist_ok=True)
        Path(out_png).write_bytes(_optimized(png))
    return shot


def _optimized(png: bytes) -> bytes:
    """Losslessly recompressed when Pillow is there (it is, with matplotlib); else as the viewer wrote it."""
    try:
        from PIL import Image
    except ImportError:
        return png
    buf = io.BytesIO()
    Image.open(io.BytesIO(png)).save(buf, format="PNG", optimize=True)
    return buf.getvalue() if buf.tell() < len(png) else png


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m viz.screenshot", description=__doc__.split("\n\n")[0])
    parser.add_argument("recording", type=Path, help="a run folder (its recording.rrd) or an .rrd file")
    parser.add_argument("--out", type=Path, required=True, help="PNG to write")
    parser.add_argument("--time", type=float, dest="time_s", help="sim_time of the cursor [s] (default: 40 %% in)")
    parser.add_argument("--size", default="1400x900", help="viewer size in points, WxH (default %(default)s)")
    parser.add_argument("--tab", help="tab of the plot panels to show (e.g. Pose, Autopilot, Thrusters)")
    parser.add_argument("--distance", type=float, default=EYE_DISTANCE,
                        help="camera distance from the vehicle, in hull lengths (default %(default)s)")
    parser.add_argument("--eye-direction", default=",".join(f"{c:g}" for c in EYE_DIRECTION),
                        help="camera direction from the scene centre, NED x,y,z (default %(default)s)")
    parser.add_argument("--timeout", type=float, default=90.0,
                        help="bound on the viewer's start and load [s] (default %(default)s)")
    parser.add_argument("--log", type=Path, help="file for the viewer's own output")
    args = parser.parse_args(argv)
    rrd = args.recording / "recording.rrd" if args.recording.is_dir() else args.recording
    try:
        w, h = (int(x) for x in args.size.lower().split("x"))
    except ValueError:
        parser.error(f"--size {args.size}: expected WxH, e.g. 1400x900")
    try:
        eye_direction = tuple(float(c) for c in args.eye_direction.split(","))
    except ValueError:
        eye_direction = ()
    if len(eye_direction) != 3 or not any(eye_direction):
        parser.error(f"--eye-direction {args.eye_direction}: expected x,y,z, not all zero")
    try:
        shot = render(rrd, args.out, time_s=args.time_s, size=(w, h), tab=args.tab, distance_factor=args.distance,
                      eye_direction=eye_direction, timeout_s=args.timeout, log_path=args.log)
    except RuntimeError as e:
        print(f"viz.screenshot: {e}", file=sys.stderr)
        return 1
    for e in shot.errors:
        print(f"viz.screenshot: the viewer reports an error in view {e}", file=sys.stderr)
    print(f"{args.out}: {args.out.stat().st_size} bytes, sim_time {shot.time_s:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
