"""summary.png's data: honest ranges (a quantity that moves less than its floor gets a fixed range),
angles without wrap jumps, mission-phase bands, one colour per quantity, curves that coincide,
legends above the data, time in seconds. Numbers come from the geometry of the cases (stated)."""
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

import auv
from auvbus.contract import Phase
from auvsim.plots import style
from auvsim.plots.series import (DEFAULT_FLOORS, FLOOR_RANGE_MULTIPLE, beside, coinciding, floor_for, honest_limits,
                                 phase_runs, status_reference_ned, unwrapped_deg, visible_phases,
                                 wrapped_difference_deg)

CASE_STUDY_THRUSTERS = ("stern", "sway_fore", "sway_aft", "heave_fore", "heave_aft")  # vehicles/case_study.yaml


def test_a_heading_through_180_deg_plots_without_a_jump_and_its_reference_beside_it():
    heading_rad = np.radians([170.0, 179.0, -179.0, -170.0, math.nan, -160.0])
    unwrapped = unwrapped_deg(heading_rad)
    assert np.allclose(unwrapped[[0, 1, 2, 3, 5]], [170.0, 179.0, 181.0, 190.0, 200.0])
    assert math.isnan(unwrapped[4])  # a gap stays a gap
    assert np.all(np.abs(np.diff(unwrapped[[0, 1, 2, 3, 5]])) <= 10.0 + 1e-9)  # steps of the data, no 358 deg jump
    t = np.arange(6.0)
    reference = beside(t, unwrapped, np.array([2.0, 3.0]), np.array([180.0, -180.0]))
    assert np.allclose(reference, [180.0, 180.0])  # +-180 is the same heading: drawn at 180, by 181 and 190


def test_the_wrapped_difference_of_minus_180_and_plus_180_is_zero():
    assert wrapped_difference_deg(-180.0, 180.0) == pytest.approx(0.0)
    assert wrapped_difference_deg(179.0, -179.0) == pytest.approx(-2.0)  # 2 deg the short way round
    assert wrapped_difference_deg(-179.0, 179.0) == pytest.approx(2.0)


def test_a_1e_16_m_signal_gets_the_floor_range_and_a_real_step_its_own():
    north = 1.5e-16 * np.sin(np.linspace(0.0, 6.0, 200))  # cs1_sway_100mm's North: rounding, not motion
    low, high = honest_limits([north], floor_for("m"))
    half = FLOOR_RANGE_MULTIPLE * DEFAULT_FLOORS["m"]  # +-5 mm about the mean
    assert (low, high) == pytest.approx((north.mean() - half, north.mean() + half))
    # with the scenario's 0.1 m position sensor the floor is its resolution: +-0.5 m
    assert honest_limits([north], floor_for("m", 0.1)) == pytest.approx((-0.5, 0.5), abs=1e-12)
    # a 1 m sway step moves by more than any floor: scaled to its data
    assert honest_limits([np.linspace(0.0, 1.0, 50)], floor_for("m", 0.1)) is None
    # the mean is taken over every curve of the panel, NaN gaps left out
    assert honest_limits([np.array([2.0, np.nan]), np.array([2.0])], 1e-3) == pytest.approx((1.995, 2.005))
    assert honest_limits([np.array([np.nan])], 1e-3) is None


def test_floors_are_the_sensor_resolution_else_a_floor_per_unit():
    assert floor_for("m", 0.1) == 0.1
    assert floor_for("m", 0.0) == DEFAULT_FLOORS["m"] == 1e-3  # 1 mm
    assert floor_for("deg", None) == 0.01 and floor_for("m/s") == 1e-3
    from auvsim.plots.summary import panel_floors
    floors = panel_floors({"position": 0.1, "heading": math.radians(0.6), "velocity": 0.0})  # table 6.3 sensors
    assert floors["north"] == floors["east"] == 0.1
    assert floors["heading"] == pytest.approx(0.6)  # the plant's config is in radians, the panel in degrees
    assert floors["velocity"] == 1e-3 and floors["depth"] == 1e-3  # no resolution given: the unit's floor


def test_sensor_resolutions_come_from_the_run_folders_plant_config(tmp_path):
    from auvsim.plots.summary import sensor_resolutions
    (tmp_path / "plant_config.json").write_text(json.dumps(
        {"sensors": {"position": {"resolution": 0.1}, "heading": {"resolution": 0.0104719755}, "depth": {}}}))
    assert sensor_resolutions(tmp_path) == {"position": 0.1, "heading": 0.0104719755}
    assert sensor_resolutions(tmp_path / "missing") == {}


def test_phase_runs_split_a_mission_into_bands():
    t = np.arange(8) * 0.5
    phase = np.array([Phase.DIVE] * 2 + [Phase.SURVEY] * 3 + [Phase.MAPPING] * 2 + [Phase.DONE])
    assert phase_runs(t, phase) == [(0.0, 1.0, Phase.DIVE), (1.0, 2.5, Phase.SURVEY), (2.5, 3.5, Phase.MAPPING),
                                    (3.5, 3.5, Phase.DONE)]
    assert phase_runs(np.zeros(0), np.zeros(0)) == []
    # the phase legend names the bands one can see: not a DONE of no duration at the end, nor one
    # IDLE tick of 0.05 s in a 1000 s mission (under 0.5 % of the time axis)
    assert visible_phases(phase_runs(t, phase)) == [Phase.DIVE, Phase.SURVEY, Phase.MAPPING]
    mission = [(0.0, 0.05, Phase.IDLE), (0.05, 400.0, Phase.SURVEY), (400.0, 1000.0, Phase.MAPPING),
               (1000.0, 1000.0, Phase.DONE)]
    assert visible_phases(mission) == [Phase.SURVEY, Phase.MAPPING]


def test_a_pair_holding_depth_together_is_found_coinciding():
    t = np.linspace(0.0, 10.0, 101)
    fore = 3.0 * np.sin(t)
    curves = {"stern": np.cos(t), "heave_fore": fore, "heave_aft": fore + 1e-4, "sway_fore": fore + 0.5}
    assert coinciding(curves, tolerance=0.01) == {"heave_aft": "heave_fore"}


def test_one_colour_per_quantity_and_the_two_of_a_pair_apart():
    styles = {n: style.thruster_style(n, CASE_STUDY_THRUSTERS) for n in CASE_STUDY_THRUSTERS}
    assert len(set(styles.values())) == len(CASE_STUDY_THRUSTERS)  # every thruster drawn its own way
    assert styles["heave_fore"][0] == styles["heave_aft"][0] == style.DOF_COLOURS["heave"]
    assert styles["heave_fore"][1] != styles["heave_aft"][1]  # distinguishable where the curves coincide
    # a thruster has the colour of the velocity it drives: stern -> u, sway pair -> v, heave pair -> w
    assert styles["stern"][0] == style.VELOCITY_COLOURS["u"]
    assert styles["sway_fore"][0] == style.VELOCITY_COLOURS["v"]
    assert styles["heave_aft"][0] == style.VELOCITY_COLOURS["w"]
    assert len({style.TRUTH, style.MEASURED, style.REFERENCE}) == 3
    flown = (Phase.DIVE, Phase.SURVEY, Phase.TRANSIT, Phase.MAPPING, Phase.END_ACTION)
    colours = [style.phase_colour(p) for p in flown]
    assert len(set(colours)) == len(flown) and style.MEASURED not in colours  # the nav track stays apart
    assert style.SEEN_CELL != style.phase_colour(Phase.MAPPING)  # the mapping track shows on the cells it saw
    assert style.thruster_style("thruster_7", ["thruster_7"])[0] in style.OTHER_THRUSTER_COLOURS


def test_the_horizontal_reference_is_rotated_from_body_to_ned():
    # the autopilot reports surge/sway references on the level axes of its measured heading:
    # heading 90 deg (east), 1 m forward and 2 m to starboard is (north -2, east 1)
    m = SimpleNamespace(utime=1_000_000, dof_names=["surge", "sway", "heave", "yaw"], enabled=[True, True, True, True],
                        reference=[1.0, 2.0, 0.0, 0.0], measured=[0.0, 0.0, 0.0, math.pi / 2])
    t, north, east = status_reference_ned([m])
    assert (t[0], north[0], east[0]) == pytest.approx((1.0, -2.0, 1.0))


# ----------------------------------------------------------------------------- the figure itself

def _state(utime: int, north: float, east: float, heading: float):
    s = auv.vehicle_state_t()
    s.utime = utime
    s.position_ned = [north, east, 2.0]
    s.rpy = [0.0, 0.0, heading]
    s.velocity_body = [0.0, 0.1, 0.0]
    return s


def test_the_summary_figure_draws_rounding_flat_and_labels_time_in_seconds():
    """cs1_sway_100mm in miniature: 1 m of sway east, North 1e-16 m of rounding, the heading across
    +-180 deg; with a mission status the phases are background bands."""
    pytest.importorskip("matplotlib")
    from auvsim.plots.summary import summary_figure
    n = 200
    heading = np.radians(np.linspace(170.0, 190.0, n))
    heading = (heading + math.pi) % (2 * math.pi) - math.pi  # as the bus carries it: (-pi, pi]
    states = [_state(k * 50_000, 1e-16 * (k % 3), k / (n - 1), heading[k]) for k in range(n)]
    statuses = []
    for k in range(n):
        m = auv.mission_status_t()
        m.utime, m.phase = k * 50_000, Phase.SURVEY if k < n // 2 else Phase.MAPPING
        statuses.append(m)
    fig = summary_figure({"AUV_STATE": states, "AUV_MISSION_STATUS": statuses}, "mini", {"position": 0.1})
    try:
        north, east, _, head = fig.axes[0], fig.axes[1], fig.axes[2], fig.axes[3]
        assert north.get_ylim() == pytest.approx((-0.5, 0.5), abs=1e-9)  # 5 floors of the 0.1 m sensor
        assert east.get_ylim()[1] - east.get_ylim()[0] < 1.5  # the 1 m step fills its panel
        fig.canvas.draw()
        assert north.yaxis.get_offset_text().get_text() == ""  # no hidden offset or exponent
        line = head.get_lines()[0].get_ydata()
        assert np.max(np.abs(np.diff(line))) < 1.0  # 20 deg over 200 samples: no 360 deg jump
        assert line[-1] == pytest.approx(190.0)
        assert all(ax.get_xlabel() == "t [s]" for ax in fig.axes[-2:])
        bands = [p for p in north.patches if p.get_alpha() == style.PHASE_BAND_ALPHA]
        assert len(bands) == 2  # SURVEY, then MAPPING
        renderer = fig.canvas.get_renderer()
        for ax in fig.axes:
            legend = ax.get_legend()
            if legend is not None:  # above the data, not on it
                assert legend.get_window_extent(renderer).y0 >= ax.get_window_extent(renderer).y1 - 1.0
    finally:
        import matplotlib.pyplot as plt
        plt.close(fig)


def test_energy_reads_as_people_write_it():
    from auvsim.plots.summary import energy_text
    assert energy_text(81.24) == "81.2 J" and energy_text(23051.2) == "23.1 kJ"


def _lab(hex_colour: str, alpha: float = 1.0) -> tuple[float, float, float]:
    """The colour drawn at `alpha` over white, sRGB -> CIE L*a*b* (D65), the standard formulas."""
    rgb = [255.0 * (1.0 - alpha) + alpha * int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)]

    def lin(u: float) -> float:
        u /= 255.0
        return u / 12.92 if u <= 0.04045 else ((u + 0.055) / 1.055) ** 2.4
    r, g, b = (lin(x) for x in rgb)
    x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047
    y = 0.2126 * r + 0.7152 * g + 0.0722 * b
    z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883

    def f(t: float) -> float:
        return t ** (1 / 3) if t > (6 / 29) ** 3 else t / (3 * (6 / 29) ** 2) + 4 / 29
    return 116 * f(y) - 16, 500 * (f(x) - f(y)), 200 * (f(y) - f(z))


# CIE76: about 2.3 is one just-noticeable difference; 8 is several, told apart at a glance.
DISTINCT_BAND_DELTA_E = 8.0


def test_the_phase_bands_differ_pairwise_as_drawn():
    """The flown phases' background bands, each its colour at PHASE_BAND_ALPHA over white, differ
    pairwise by a CIE76 distance of 8 or more; the old DIVE (sky blue) and SURVEY (blue) bands at
    0.12 differed by about 3."""
    import itertools
    flown = (Phase.DIVE, Phase.SURVEY, Phase.TRANSIT, Phase.MAPPING, Phase.END_ACTION)
    for a, b in itertools.combinations(flown, 2):
        d = math.dist(_lab(style.phase_colour(a), style.PHASE_BAND_ALPHA),
                      _lab(style.phase_colour(b), style.PHASE_BAND_ALPHA))
        assert d >= DISTINCT_BAND_DELTA_E, f"{a.name} and {b.name}: delta E {d:.1f}"
    assert math.dist(_lab(style.SKY_BLUE, 0.12), _lab(style.BLUE, 0.12)) < 4.0  # the notion tells the old pair apart


def _nav_of(states, north_offset_m: float = 0.0):
    from auvbus.contract import VALID_POSITION, VALID_DEPTH, VALID_ATTITUDE
    out = []
    for s in states:
        n = auv.nav_t()
        n.utime = s.utime
        n.valid = VALID_POSITION | VALID_DEPTH | VALID_ATTITUDE
        n.position_ned = [s.position_ned[0] + north_offset_m, s.position_ned[1], s.position_ned[2]]
        n.depth = s.position_ned[2]
        n.rpy = list(s.rpy)
        out.append(n)
    return out


@pytest.mark.parametrize("offset_m, label, line", [(0.0, "measured (= truth)", "--"), (0.5, "measured", "-")])
def test_perfect_sensors_draw_the_measured_curve_over_the_truth_and_say_so(offset_m, label, line):
    """An open-loop run with perfect sensors: the navigation equals the truth and the truth would
    hide it; a navigation 0.5 m off (five times the 0.1 m floor) is drawn as it is."""
    from auvsim.plots.series import on_truth
    from auvsim.plots.summary import summary_figure
    states = [_state(k * 50_000, 0.01 * k, 0.0, 0.0) for k in range(100)]
    fig = summary_figure({"AUV_STATE": states, "AUV_NAV": _nav_of(states, offset_m)}, "mini", {"position": 0.1})
    try:
        north = fig.axes[0]
        (measured,) = [c for c in north.get_lines() if c.get_label().startswith("measured")]
        assert (measured.get_label(), measured.get_linestyle()) == (label, line)
        (truth,) = [c for c in north.get_lines() if c.get_label() == "truth"]
        assert measured.get_zorder() > truth.get_zorder()  # the truth's thicker line does not hide it
    finally:
        import matplotlib.pyplot as plt
        plt.close(fig)
    t = np.linspace(0.0, 1.0, 11)
    assert on_truth(t, t, t[::2] + 0.05, t[::2] + 0.05, 1e-9)       # on the line, between samples
    assert not on_truth(t, t, t, t + 0.01, 0.005)
    assert not on_truth(t, t, np.array([5.0]), np.array([5.0]), 1.0)  # nothing inside the truth's span
