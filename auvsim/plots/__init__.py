"""The pictures of a run folder, from its bus log: summary.png (time series, auvsim.plots.summary)
and plan_view.png (the run seen from above, auvsim.plots.plan_view), written by `summary_plot`
when a run is wrapped up. docs/views.md says what each shows.

`style` (one colour per quantity), `series` and `plan_data` (what is drawn, as pure functions)
import no matplotlib; the drawing modules do, and are imported only to draw."""
from __future__ import annotations

import os
from pathlib import Path

# every channel a picture reads; the commands only from a log without thruster telemetry (the
# summary then plots what was commanded), in a second pass: decoding them costs the other runs
CHANNELS = ["AUV_STATE", "AUV_NAV", "AUV_THRUSTER_STATE", "AUV_AUTOPILOT_STATUS",
            "AUV_MISSION_STATUS", "AUV_MISSION_PLAN", "AUV_POI_DETECTION", "AUV_REFERENCE"]
COMMAND_CHANNEL = "AUV_THRUSTER_CMD"
PLAN_VIEW_PNG = "plan_view.png"


def _replace_atomically(draw, out_png: Path) -> bool:
    """draw(tmp) writes a picture; it then takes its place whole (a skipped or failed drawing
    leaves no half-written file)."""
    tmp = out_png.with_name(f".{out_png.stem}.tmp{os.getpid()}.png")
    try:
        ok = bool(draw(tmp))
        if ok:
            tmp.replace(out_png)
        return ok
    finally:
        tmp.unlink(missing_ok=True)


def summary_plot(log_path: Path, out_png: Path, title: str, channel_prefix: str = "") -> bool:
    """Writes summary.png (`out_png`) and, beside it, plan_view.png when the run moved in the
    horizontal plane or flew a mission; returns False (and writes nothing) when the log holds
    neither vehicle state nor navigation. The run folder (`out_png`'s) supplies the sensor
    resolutions (plant_config.json) and the mission's hidden targets and outcome (mission.json,
    mission_done.json), where it has them."""
    from auvbus.eventlog import read_log
    from auvsim.plots.plan_view import draw_plan_view
    from auvsim.plots.summary import draw_summary, sensor_resolutions

    out_png, run_dir = Path(out_png), Path(out_png).parent
    msgs = read_log(Path(log_path), CHANNELS, channel_prefix)
    if not msgs.get("AUV_THRUSTER_STATE"):
        msgs[COMMAND_CHANNEL] = read_log(Path(log_path), [COMMAND_CHANNEL], channel_prefix).get(COMMAND_CHANNEL, [])
    ok = _replace_atomically(lambda p: draw_summary(msgs, p, title, sensor_resolutions(run_dir)), out_png)
    if ok:
        plan_png = run_dir / PLAN_VIEW_PNG
        if not _replace_atomically(lambda p: draw_plan_view(msgs, p, title, run_dir), plan_png):
            plan_png.unlink(missing_ok=True)  # not one of an earlier drawing of this folder
    return ok
