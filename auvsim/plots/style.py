"""One colour per quantity, for every picture of a run (summary.png, plan_view.png and any figure
that compares runs): the same quantity has the same colour in every panel and every figure.

Plain hex strings and matplotlib line-style names, no matplotlib import: importing this module
costs nothing. The palette is Okabe and Ito's eight colours, which stay apart for the common
forms of colour blindness.

- Sources of a signal: the truth (AUV_STATE), the measured navigation (AUV_NAV), the reference
  (what the autopilot was asked for, or the planned legs).
- Degrees of freedom: a body velocity, a rate, a thruster by the DOF it serves. The two thrusters
  of a pair (fore and aft) share their DOF's colour and differ in line style, so curves that
  coincide (heave_fore and heave_aft holding depth) stay both visible.
- Mission phases (mission_status_t.PHASE_*): background bands in time series, the colour of the
  true track in the plan view.
"""
from __future__ import annotations

from auvbus.contract import Phase

BLACK = "#000000"
ORANGE = "#e69f00"
SKY_BLUE = "#56b4e9"
GREEN = "#009e73"
YELLOW = "#f0e442"
BLUE = "#0072b2"
VERMILLION = "#d55e00"
PURPLE = "#cc79a7"
GREY = "#999999"

# sources of a signal
TRUTH = BLUE
MEASURED = ORANGE
REFERENCE = BLACK
REFERENCE_STYLE = "--"

# degrees of freedom (body velocities u, v, w; yaw rate r; the thrusters serving each)
DOF_COLOURS = {"surge": GREEN, "sway": PURPLE, "heave": SKY_BLUE, "yaw": VERMILLION}
VELOCITY_COLOURS = {"u": DOF_COLOURS["surge"], "v": DOF_COLOURS["sway"], "w": DOF_COLOURS["heave"],
                    "r": DOF_COLOURS["yaw"]}
OTHER_THRUSTER_COLOURS = (YELLOW, GREY, BLACK, BLUE, ORANGE)  # thrusters whose name names no DOF

# mission phases: track colours (the bands in time series are these, faint)
PHASE_COLOURS = {
    Phase.IDLE: "#cccccc",
    Phase.DIVE: YELLOW,  # not SKY_BLUE: its faint band beside SURVEY's was another light blue
    Phase.SURVEY: BLUE,
    Phase.TRANSIT: "#666666",
    Phase.MAPPING: GREEN,
    Phase.END_ACTION: PURPLE,
    Phase.DONE: BLACK,
    Phase.FAILED: VERMILLION,
}
# The bands' opacity over white: at 0.2 every two flown phases' bands differ by a CIE76 distance of
# 8 or more (at 0.12, DIVE and SURVEY in two blues differed by 3, about one just-noticeable step).
PHASE_BAND_ALPHA = 0.2
PLANNED = "#bbbbbb"  # the final plan's polyline, dotted

# the plan view
SEEN_CELL = "#b8e6d4"      # a coverage cell the camera saw (pale green: the MAPPING track stays visible on it)
UNSEEN_CELL = VERMILLION   # a cell of a POI rectangle it did not
SURVEY_AREA = BLUE
TARGET_FOUND = BLACK
TARGET_MISSED = VERMILLION
DETECTION = PURPLE
START = YELLOW  # a yellow dot edged black: no cell or target has its colour (the DIVE track, which leaves it, does)
END = BLACK     # a black square edged white

_DOF_WORDS = (("surge", ("surge", "stern", "prop", "main")), ("sway", ("sway", "lateral")),
              ("heave", ("heave", "vert")), ("yaw", ("yaw",)))


def thruster_dof(name: str) -> str | None:
    """The DOF a thruster serves, read from its name (`sway_fore` -> sway, `stern` -> surge)."""
    low = name.lower()
    for dof, words in _DOF_WORDS:
        if any(w in low for w in words):
            return dof
    return None


def thruster_style(name: str, names: tuple[str, ...] | list[str] = ()) -> tuple[str, str]:
    """(colour, line style) of a thruster: its DOF's colour, solid for the fore (or only) one of a
    pair, dashed for the aft one, dotted for a third; a name that names no DOF takes the next of
    OTHER_THRUSTER_COLOURS in the order of `names` (all the vehicle's thrusters)."""
    dof = thruster_dof(name)
    if dof is None:
        others = [n for n in names if thruster_dof(n) is None]
        k = others.index(name) if name in others else 0
        return OTHER_THRUSTER_COLOURS[k % len(OTHER_THRUSTER_COLOURS)], "-"
    low = name.lower()
    if "aft" in low or "rear" in low or "stbd" in low or "starboard" in low:
        return DOF_COLOURS[dof], "--"
    siblings = [n for n in names if thruster_dof(n) == dof]
    if name in siblings and siblings.index(name) >= 2:
        return DOF_COLOURS[dof], ":"
    return DOF_COLOURS[dof], "-"


def phase_name(phase: int) -> str:
    """`MAPPING` for mission_status_t.PHASE_MAPPING; the number for an unknown phase."""
    try:
        return Phase(int(phase)).name
    except ValueError:
        return str(int(phase))


def phase_colour(phase: int) -> str:
    try:
        return PHASE_COLOURS[Phase(int(phase))]
    except ValueError:
        return GREY
