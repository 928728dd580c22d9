"""plan_view.png: the run seen from above, north up (north on the vertical axis, east to the
right), axes equal, with a scale bar. What is drawn is computed by auvsim.plots.plan_data; the
colours are auvsim.plots.style's. docs/views.md describes the picture."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch, Polygon  # noqa: E402
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar  # noqa: E402

from auvsim.plots import style  # noqa: E402
from auvsim.plots.plan_data import (PlanView, cell_corners_ne, coverage_in_percent, label_side,  # noqa: E402
                                    phase_pieces, phases_on_map, plan_view, scale_bar_m, target_label,
                                    worth_drawing)
from auvsim.plots.series import on_track  # noqa: E402

AXES_MAX_IN = 8.5  # the longer side of the map [in]
AXES_MIN_IN = 4.0  # the shorter side, at least
LEGEND_IN = 3.6  # the legend's column to the right of the map
MARGIN_IN = (0.9, 0.6, 0.5, 0.75)  # left, bottom, gap before the legend, top
DPI = 100
TRACK_LW = 1.8
TARGET_FONT_PT = 7.5
_COVERAGE_CMAP = ListedColormap([style.UNSEEN_CELL, style.SEEN_CELL])


def read_mission(run_dir: Path):
    """(MissionConfig or None, mission_done.json's content or None) of a run folder."""
    mission = outcome = None
    try:
        from mission_planner.config import from_json
        mission = from_json(json.loads((run_dir / "mission.json").read_text()), str(run_dir / "mission.json"))
    except (OSError, ValueError):
        mission = None
    try:
        outcome = json.loads((run_dir / "mission_done.json").read_text())
    except (OSError, ValueError):
        outcome = None
    return mission, outcome


def _en(points_ne: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(east, north): the map's x and y."""
    p = np.asarray(points_ne, dtype=float).reshape(-1, 2)
    return p[:, 1], p[:, 0]


def _extent(view: PlanView) -> tuple[float, float, float, float]:
    """(east min, east max, north min, north max) of everything drawn, padded."""
    pts = [view.track_ne_m, view.nav_ne_m]
    if view.survey_area is not None:
        pts.append(view.survey_area.corners_ned()[:, :2])
    pts += [p.rectangle.corners_ned()[:, :2] for p in view.pois]
    pts += [np.array([t.north_east_m]) for t in view.targets]
    pts += [np.array([d.north_east_m]) for d in view.detections]
    if view.reference_ne_m is not None:
        pts.append(view.reference_ne_m)
    if view.hold_points_ne_m is not None:
        pts.append(view.hold_points_ne_m)
    pts += view.reference_lines
    allp = np.concatenate([np.asarray(p, dtype=float).reshape(-1, 2) for p in pts])
    allp = allp[np.isfinite(allp).all(axis=1)]
    n0, e0 = allp.min(axis=0)
    n1, e1 = allp.max(axis=0)
    pad = max(0.06 * max(n1 - n0, e1 - e0), 0.2)
    return e0 - pad, e1 + pad, n0 - pad, n1 + pad * 1.6  # room at the top for the north arrow


def _figure(extent):
    """A figure whose map has the data's aspect (axes equal: the limits widen the shorter side to
    the box) and a legend column to its right."""
    e0, e1, n0, n1 = extent
    w, h = e1 - e0, n1 - n0
    if h >= w:
        ax_h = AXES_MAX_IN
        ax_w = max(AXES_MAX_IN * w / h, AXES_MIN_IN)
    else:
        ax_w = AXES_MAX_IN
        ax_h = max(AXES_MAX_IN * h / w, AXES_MIN_IN)
    per_in = max(w / ax_w, h / ax_h)  # metres per inch, the same both ways
    ce, cn = 0.5 * (e0 + e1), 0.5 * (n0 + n1)
    left, bottom, gap, top = MARGIN_IN
    fw, fh = left + ax_w + gap + LEGEND_IN, bottom + ax_h + top
    fig = plt.figure(figsize=(fw, fh))
    ax = fig.add_axes((left / fw, bottom / fh, ax_w / fw, ax_h / fh))
    ax.set_xlim(ce - 0.5 * per_in * ax_w, ce + 0.5 * per_in * ax_w)
    ax.set_ylim(cn - 0.5 * per_in * ax_h, cn + 0.5 * per_in * ax_h)
    ax.set_aspect("equal", adjustable="box")
    return fig, ax


@dataclass(frozen=True)
class MapPixels:
    """Where the map landed in the PNG: pixel (column, row from the top) of a (north, east) point."""
    width_px: int
    height_px: int
    axes_px: tuple[int, int, int, int]  # left, top, right, bottom
    east_lim_m: tuple[float, float]
    north_lim_m: tuple[float, float]

    def pixel(self, north_m: float, east_m: float) -> tuple[int, int]:
        left, top, right, bottom = self.axes_px
        x = left + (east_m - self.east_lim_m[0]) / (self.east_lim_m[1] - self.east_lim_m[0]) * (right - left)
        y = bottom - (north_m - self.north_lim_m[0]) / (self.north_lim_m[1] - self.north_lim_m[0]) * (bottom - top)
        return int(round(x)), int(round(y))


def draw_plan_view(msgs: dict, out_png: Path, title: str, run_dir: Optional[Path] = None) -> Optional[MapPixels]:
    """Writes the plan view and returns where its map is in the picture; None (nothing written) for
    a run that neither flew a mission nor moved HORIZONTAL_MOTION_FLOOR_M in the horizontal plane."""
    mission, outcome = read_mission(run_dir) if run_dir is not None else (None, None)
    view = plan_view(msgs, mission, outcome)
    if not worth_drawing(view) or view.start_ne_m is None:
        return None
    fig, ax = _figure(_extent(view))
    handles: list = []

    if view.survey_area is not None:
        corners = view.survey_area.corners_ned()[:, :2]
        ax.add_patch(Polygon(np.column_stack(_en(corners)), closed=True, fill=False, ec=style.SURVEY_AREA,
                             lw=1.2, ls="-", zorder=1))
        if view.swath_width_m:
            for lane in view.survey_lanes:
                _band(ax, lane, view.swath_width_m, style.SURVEY_AREA, 0.07)
        for lane in view.survey_lanes:
            ax.plot(*_en(lane), ":", color=style.SURVEY_AREA, lw=0.9, zorder=2)
        handles.append(Patch(fc=(0.0, 0.447, 0.698, 0.07), ec=style.SURVEY_AREA,
                             label=f"survey area, lanes and swath ({view.swath_width_m:g} m)"))

    for poi in view.pois:
        _poi(ax, poi)
    if view.pois:
        if any(p.grid is not None for p in view.pois):
            handles.append(Patch(fc=style.SEEN_CELL, ec=style.BLACK, lw=0.6,
                                 label="POI rectangle: cells the camera saw"))
            handles.append(Patch(fc=style.UNSEEN_CELL, ec=style.BLACK, lw=0.6, label="cells it did not see"))
        else:
            handles.append(Patch(fc="none", ec=style.BLACK, label="POI rectangle"))
        handles.append(Line2D([], [], color=style.REFERENCE, ls=style.REFERENCE_STYLE, lw=0.9,
                              label="legs flown mapping a POI (plan)"))

    if view.planned_ne_m is not None and len(view.planned_ne_m) > 1:
        ax.plot(*_en(view.planned_ne_m), ":", color=style.PLANNED, lw=1.0, zorder=2)
        handles.append(Line2D([], [], color=style.PLANNED, ls=":", lw=1.0, label="planned path (final plan)"))
    if view.reference_ne_m is not None:
        ax.plot(*_en(view.reference_ne_m), style.REFERENCE_STYLE, color=style.REFERENCE, lw=1.0,
                zorder=6)  # over the track
        handles.append(Line2D([], [], color=style.REFERENCE, ls=style.REFERENCE_STYLE,
                              label="autopilot reference (smoothed)"))
    for line in view.reference_lines:
        ax.plot(*_en(line), "-", color=style.REFERENCE, lw=0.8, alpha=0.6, zorder=4)
    if view.reference_lines:
        handles.append(Line2D([], [], color=style.REFERENCE, lw=0.8, alpha=0.6, label="track-line references"))
    if view.hold_points_ne_m is not None and len(view.hold_points_ne_m):
        ax.plot(*_en(view.hold_points_ne_m), "x", color=style.REFERENCE, ms=10, mew=2.0, zorder=9.5)
        handles.append(Line2D([], [], marker="x", ls="", color=style.REFERENCE, ms=9, mew=2.0,
                              label="hold pose asked for"))

    if len(view.nav_ne_m):
        # where the navigation lies on the true track (perfect sensors, or a delay along straight
        # legs) the true track's line hides it: drawn under it all the same (over it, it would mute
        # the phase colours), the legend says where it is
        line_m = TRACK_LW * _metres_per_point(ax)
        hidden = len(view.truth_ne_m) > 0 and on_track(view.truth_ne_m, view.nav_ne_m, 0.5 * line_m)
        ax.plot(*_en(view.nav_ne_m), "-", color=style.MEASURED, lw=0.8, zorder=3)
        handles.append(Line2D([], [], color=style.MEASURED, lw=0.8, label="navigation track (AUV_NAV)" + (
            "\n(on the true track, under it)" if hidden else "")))
    if len(view.truth_ne_m):
        if view.mission:
            for phase, piece in phase_pieces(view.truth_ne_m, view.truth_phase):
                ax.plot(*_en(piece), "-", color=style.phase_colour(phase), lw=TRACK_LW, zorder=5,
                        solid_capstyle="round")
            for phase in phases_on_map(view):
                name = style.phase_name(phase) if phase >= 0 else "before the mission"
                handles.append(Line2D([], [], color=style.phase_colour(phase), lw=TRACK_LW, label=f"true track: {name}"))
        else:
            ax.plot(*_en(view.truth_ne_m), "-", color=style.TRUTH, lw=TRACK_LW, zorder=5)
            handles.append(Line2D([], [], color=style.TRUTH, lw=TRACK_LW, label="true track (AUV_STATE)"))

    _targets(ax, view, handles)
    s, e = view.start_ne_m, view.end_ne_m
    ax.plot(s[1], s[0], "o", ms=12, mfc=style.START, mec=style.BLACK, mew=1.2, zorder=9)
    ax.plot(e[1], e[0], "s", ms=10, mfc=style.END, mec="white", mew=1.5, zorder=9)
    handles.append(Line2D([], [], marker="o", ls="", ms=10, mfc=style.START, mec=style.BLACK, label="start"))
    handles.append(Line2D([], [], marker="s", ls="", ms=8, mfc=style.END, mec="white", label="end"))

    _decorate(ax, fig, title, view)
    legend_x = 1.0 + MARGIN_IN[2] / _ax_width_in(fig, ax)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(legend_x, 1.0),
              fontsize=8.5, frameon=False, borderaxespad=0.0, handlelength=2.4)
    outcome_text = mission_outcome_text(outcome)
    if outcome_text:  # how the mission ended, under the legend
        ax.text(legend_x, 0.0, outcome_text, transform=ax.transAxes, ha="left", va="bottom", fontsize=8.5,
                wrap=False, color=style.VERMILLION if outcome.get("failed") else style.BLACK)
    fig.savefig(out_png, dpi=DPI)
    w_in, h_in = fig.get_size_inches()
    box = ax.get_position()
    pixels = MapPixels(int(w_in * DPI), int(h_in * DPI),  # as Agg sizes the canvas
                       (int(round(box.x0 * w_in * DPI)), int(round((1 - box.y1) * h_in * DPI)),
                        int(round(box.x1 * w_in * DPI)), int(round((1 - box.y0) * h_in * DPI))),
                       tuple(ax.get_xlim()), tuple(ax.get_ylim()))
    plt.close(fig)
    return pixels


def mission_outcome_text(outcome: Optional[dict], width: int = 44) -> str:
    """How the mission ended (mission_done.json): its phase and time, then the planner's reason,
    wrapped to the legend's column."""
    if not outcome:
        return ""
    import textwrap
    head = f"mission {outcome.get('phase', '?')} at t = {float(outcome.get('time_s', 0.0)):.0f} s"
    reason = coverage_in_percent(str(outcome.get("reason", "")).strip())  # percent, as the map writes it
    return head + ("\n" + textwrap.fill(reason, width) if reason else "")


def _ax_width_in(fig, ax) -> float:
    return ax.get_position().width * fig.get_size_inches()[0]


def _band(ax, segment_ne: np.ndarray, width_m: float, colour: str, alpha: float) -> None:
    """A band of `width_m` centred on a segment (a swath)."""
    a, b = np.asarray(segment_ne, dtype=float)
    d = b - a
    length = float(np.hypot(*d))
    if length <= 0.0:
        return
    across = np.array([-d[1], d[0]]) / length * 0.5 * width_m
    quad = np.array([a + across, b + across, b - across, a - across])
    ax.add_patch(Polygon(np.column_stack(_en(quad)), closed=True, fc=colour, alpha=alpha, lw=0, zorder=0))


def _poi(ax, poi) -> None:
    corners = poi.rectangle.corners_ned()[:, :2]
    if poi.grid is not None:
        north, east = cell_corners_ne(poi.grid)
        ax.pcolormesh(east, north, poi.grid.covered.astype(float), cmap=_COVERAGE_CMAP, vmin=0.0, vmax=1.0,
                      shading="flat", zorder=1, rasterized=True, edgecolors="none")
        unseen = ~poi.grid.covered
        if unseen.any():  # the gaps at full strength: what a newcomer must see first
            masked = np.ma.masked_where(~unseen, np.ones(unseen.shape))
            ax.pcolormesh(east, north, masked, cmap=ListedColormap([style.UNSEEN_CELL]), vmin=0.0, vmax=1.0,
                          shading="flat", zorder=1.5, rasterized=True, edgecolors="none")
    ax.add_patch(Polygon(np.column_stack(_en(corners)), closed=True, fill=False, ec=style.BLACK, lw=0.9, zorder=6))
    for leg in poi.legs:
        ax.plot(*_en(leg), style.REFERENCE_STYLE, color=style.REFERENCE, lw=0.9, zorder=6)
    # the label beside the rectangle's east side, at its north end
    e_max = float(np.max(corners[:, 1]))
    n_max = float(np.max(corners[:, 0]))
    text = f"POI {poi.poi_id}"
    if poi.visit is not None:
        text += f" (visit {poi.visit})"
    if poi.coverage is not None:
        text += f"\n{100.0 * poi.coverage:.1f} % seen"
    if poi.failed:
        text += "\nFAILED"
    ax.annotate(text, (e_max, n_max), xytext=(4, -2), textcoords="offset points", ha="left", va="top",
                fontsize=8, zorder=10, color=style.VERMILLION if poi.failed else style.BLACK,
                bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.8))


def _targets(ax, view: PlanView, handles: list) -> None:
    """Hidden targets (found: a filled star, missed: a cross) with one label each: which POI it
    became, when, and how far from it the detection was reported."""
    kinds = set()
    detection_of = {d.target_id: d for d in view.detections if d.target_id is not None}
    for t in view.targets:
        e, n = t.north_east_m[1], t.north_east_m[0]
        d = detection_of.get(t.target_id)
        if t.found is False:
            ax.plot(e, n, "X", ms=12, mfc=style.TARGET_MISSED, mec="white", mew=1.0, zorder=8)
            kinds.add("missed")
            colour = style.TARGET_MISSED
        else:
            ax.plot(e, n, "*", ms=15, mfc=style.TARGET_FOUND if t.found else "white", mec=style.TARGET_FOUND,
                    mew=1.0, zorder=8)
            kinds.add("found" if t.found else "unknown")
            colour = style.BLACK
        text = target_label(t, d)
        width_m, height_m, gap_m = _text_box_m(ax, text, TARGET_FONT_PT, LABEL_GAP_PT)
        right = label_side(t.north_east_m, view.track_ne_m, width_m, height_m, gap_m,
                           east_limits_m=tuple(ax.get_xlim())) == "right"
        ax.annotate(text, (e, n), xytext=(LABEL_GAP_PT if right else -LABEL_GAP_PT, 0), textcoords="offset points",
                    ha="left" if right else "right", va="center", fontsize=TARGET_FONT_PT, color=colour, zorder=10,
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.85))
    for d in view.detections:
        e, n = d.north_east_m[1], d.north_east_m[0]
        ax.plot(e, n, "P", ms=7, mfc=style.DETECTION, mec="white", mew=0.8, zorder=8.5)
        target = next((t for t in view.targets if t.target_id == d.target_id), None)
        if target is not None:
            ax.plot([target.north_east_m[1], e], [target.north_east_m[0], n], "-", color=style.DETECTION, lw=1.0,
                    zorder=8.4)
        else:  # no target to hang the label on
            ax.annotate(f"POI {d.poi_id} at {d.time_s:.0f} s", (e, n), xytext=(-8, 0), textcoords="offset points",
                        ha="right", va="center", fontsize=7.5, color=style.DETECTION, zorder=10,
                        bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.85))
    if "found" in kinds:
        handles.append(Line2D([], [], marker="*", ls="", ms=12, mfc=style.TARGET_FOUND, mec=style.TARGET_FOUND,
                              label="hidden target, found"))
    if "missed" in kinds:
        handles.append(Line2D([], [], marker="X", ls="", ms=10, mfc=style.TARGET_MISSED, mec="white",
                              label="hidden target, MISSED"))
    if "unknown" in kinds:
        handles.append(Line2D([], [], marker="*", ls="", ms=12, mfc="white", mec=style.TARGET_FOUND,
                              label="hidden target (mission did not end)"))
    if view.detections:
        handles.append(Line2D([], [], marker="P", ls="-", ms=7, color=style.DETECTION, mfc=style.DETECTION,
                              mec="white", label="detection: reported position (line to its target)"))


LABEL_GAP_PT = 8.0  # from a target to its label


def _text_box_m(ax, text: str, fontsize_pt: float, gap_pt: float) -> tuple[float, float, float]:
    """(width, height, gap) of a label box in metres of the map: about 0.55 em a character and
    1.25 em a line."""
    lines = text.split("\n")
    width_pt = max(len(line) for line in lines) * 0.55 * fontsize_pt
    height_pt = len(lines) * 1.25 * fontsize_pt
    m_per_pt = _metres_per_point(ax)
    return width_pt * m_per_pt, height_pt * m_per_pt, gap_pt * m_per_pt


def _metres_per_point(ax) -> float:
    """Metres of the map in a typographic point (1/72 in), at the axes' scale (equal axes)."""
    px_per_pt = ax.figure.dpi / 72.0
    (x0, _), (x1, _) = ax.transData.inverted().transform([(0.0, 0.0), (px_per_pt, px_per_pt)])
    return abs(x1 - x0)


def _decorate(ax, fig, title: str, view: PlanView) -> None:
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.grid(True, alpha=0.25, zorder=0)
    ax.ticklabel_format(useOffset=False, style="plain")
    e0, e1 = ax.get_xlim()
    bar = scale_bar_m(e1 - e0)
    ax.add_artist(AnchoredSizeBar(ax.transData, bar, f"{bar:g} m", loc="lower right", pad=0.4, sep=4,
                                  borderpad=0.6, frameon=True,
                                  size_vertical=(ax.get_ylim()[1] - ax.get_ylim()[0]) * 0.004,
                                  fontproperties={"size": 9}))
    ax.annotate("N", xy=(0.04, 0.985), xytext=(0.04, 0.90), xycoords="axes fraction", ha="center", va="center",
                fontsize=11, fontweight="bold", arrowprops=dict(arrowstyle="-|>", color=style.BLACK, lw=1.5),
                zorder=11)
    summary = []
    if view.targets:
        found = sum(1 for t in view.targets if t.found)
        known = all(t.found is not None for t in view.targets)
        summary.append(f"{found} of {len(view.targets)} hidden targets found" if known
                       else f"{len(view.targets)} hidden targets (outcome not known)")
    if view.pois:
        covs = [p.coverage for p in view.pois if p.coverage is not None]
        if covs:
            summary.append(f"coverage min {100 * min(covs):.1f} %")
    summary.append(f"plan view, north up{' (truth coloured by mission phase)' if view.mission else ''}")
    fig.suptitle(title, fontsize=11, x=0.02, ha="left", y=0.995)
    ax.set_title(" · ".join(summary), fontsize=9, loc="left")
