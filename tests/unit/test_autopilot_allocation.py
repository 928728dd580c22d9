"""Thrust allocation and static thrust curves, for the Gavia test rig (thesis ch. 5, vehicle
file gavia_tested.yaml) and the case-study vehicle of thesis sec. 6.1 (TSL 100 mm, 56 N tunnel
thruster pairs at 0.5 m or 1.0 m from the CG, Gavia stern propeller)."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from autopilot.core.allocation import CONTROLLED_AXES, Allocator, Thruster, configuration_matrix

REPO = Path(__file__).resolve().parents[2]
X, Y, Z, K, M, N = range(6)


def gavia_tested() -> list[dict]:
    """Thrusters of vehicles/gavia_tested.yaml with their model fields merged in."""
    vehicle = yaml.safe_load((REPO / "vehicles" / "gavia_tested.yaml").read_text())
    return [
        {"name": name, **vehicle["thruster_models"][spec["model"]], **spec}
        for name, spec in vehicle["thrusters"].items()
    ]


def case_study(arm_m: float) -> list[dict]:
    """Sec. 6.1: one horizontal pair (sway and yaw) and one vertical pair (heave and pitch) of
    TSL 100 mm thrusters (56 N rated) at +-arm_m, and the Gavia stern propeller."""
    tsl = {"curve": "linear", "forward_max_n": 56.0, "backward_max_n": 56.0}
    stern = {"curve": "quadratic", "forward_max_n": 60.0, "backward_max_n": 30.0}

    def at(name, x_m, direction, model):
        return {"name": name, "position_body_m": [x_m, 0.0, 0.0], "direction_body": direction, **model}

    return [
        at("stern", -1.75, [1.0, 0.0, 0.0], stern),
        at("sway_fore", arm_m, [0.0, 1.0, 0.0], tsl),
        at("sway_aft", -arm_m, [0.0, 1.0, 0.0], tsl),
        at("heave_fore", arm_m, [0.0, 0.0, 1.0], tsl),
        at("heave_aft", -arm_m, [0.0, 0.0, 1.0], tsl),
    ]


VEHICLES = {
    "gavia_tested": gavia_tested(),
    "case_study_0.5m": case_study(0.5),
    "case_study_1.0m": case_study(1.0),
}


def allocator(specs: list[dict]) -> Allocator:
    return Allocator([Thruster.from_dict(s) for s in specs])


def wrench(x=0.0, y=0.0, z=0.0, n=0.0) -> np.ndarray:
    return np.array([x, y, z, 0.0, 0.0, n])


def test_configuration_matrix_is_direction_over_moment_about_the_cg():
    """Column = [d; r x d]: +y at x = 0.6 gives Y = 1, N = +0.6 (bow to starboard); +z at
    x = 0.6 gives Z = 1, M = -0.6 (bow up); the stern propeller on the x axis gives X only."""
    thrusters = [Thruster.from_dict(s) for s in VEHICLES["gavia_tested"]]
    b = configuration_matrix(thrusters)
    expected = {
        "stern": [1, 0, 0, 0, 0, 0],
        "sway_fore": [0, 1, 0, 0, 0, 0.6],
        "sway_aft": [0, 1, 0, 0, 0, -0.6],
        "heave_fore": [0, 0, 1, 0, -0.6, 0],
        "heave_aft": [0, 0, 1, 0, 0.6, 0],
    }
    assert b.shape == (6, 5)
    for column, thruster in zip(b.T, thrusters):
        np.testing.assert_allclose(column, expected[thruster.name], atol=1e-15)


def test_pitch_is_kept_near_zero_and_roll_is_not_for_thrusters_on_the_x_axis():
    """Thrusters on the body x axis excite pitch (vertical ones), never roll."""
    alloc = allocator(VEHICLES["gavia_tested"])
    assert alloc.controlled_axes == (X, Y, Z, N) and alloc.passive_axes == (M,)


@pytest.mark.parametrize("name", VEHICLES)
def test_inside_saturation_the_demand_is_reproduced_exactly(name):
    """|X|, |Y|, |Z| <= 5 N and |N| <= 2 N m are within every thruster's limits for these
    vehicles, so B T = tau on the controlled DOFs and roll and pitch stay zero (1e-9)."""
    alloc = allocator(VEHICLES[name])
    rng = np.random.default_rng(7)
    for _ in range(200):
        demand = wrench(*rng.uniform(-5.0, 5.0, 3), rng.uniform(-2.0, 2.0))
        result = alloc.allocate(demand)
        achieved = alloc.matrix @ result.thrust_n
        controlled = list(CONTROLLED_AXES)
        np.testing.assert_allclose(achieved[controlled], demand[controlled], atol=1e-9)
        np.testing.assert_allclose(achieved[[K, M]], 0.0, atol=1e-9)
        assert result.scale == 1.0
        assert not any(result.saturated)
        assert all(abs(c) < 1.0 for c in result.commands.values())


@pytest.mark.parametrize("name", VEHICLES)
def test_outside_saturation_the_wrench_is_parallel_to_the_demand_and_one_command_is_full(name):
    """Demands of 200-800 N: the delivered wrench is s tau with 0 < s < 1 (direction kept,
    1e-9 relative), roll and pitch zero, the largest |command| exactly 1 and every DOF with a
    demand flagged saturated."""
    alloc = allocator(VEHICLES[name])
    rng = np.random.default_rng(11)
    for _ in range(100):
        demand = wrench(*(rng.choice([-1.0, 1.0], 4) * rng.uniform(200.0, 800.0, 4)))
        result = alloc.allocate(demand)
        achieved = alloc.matrix @ result.thrust_n
        assert 0.0 < result.scale < 1.0
        size = np.abs(demand).max()
        np.testing.assert_allclose(achieved, result.scale * demand, atol=1e-9 * size)
        assert max(abs(c) for c in result.commands.values()) == pytest.approx(1.0, abs=1e-12)
        assert all(result.saturated)


@pytest.mark.parametrize("arm_m", [0.5, 1.0])
def test_yaw_only_uses_the_horizontal_pair_equal_and_opposite(arm_m):
    """Yaw moment N with zero sway: T_fore = -T_aft = N / (2 arm), moment 2 T arm (1e-9)."""
    alloc = allocator(case_study(arm_m))
    result = alloc.allocate(wrench(n=20.0))
    thrust = dict(zip([t.name for t in alloc.thrusters], result.thrust_n))
    assert thrust["sway_fore"] == pytest.approx(-thrust["sway_aft"], abs=1e-9)
    assert 2.0 * thrust["sway_fore"] * arm_m == pytest.approx(20.0, abs=1e-9)
    for other in ("stern", "heave_fore", "heave_aft"):
        assert thrust[other] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("arm_m", [0.5, 1.0])
def test_peak_yaw_moment_is_twice_the_rated_thrust_times_the_arm(arm_m):
    """Sec. 6.1: two 56 N thrusters at 0.5 m give 56 N m at most; at 1.0 m twice that."""
    result = allocator(case_study(arm_m)).allocate(wrench(n=1000.0))
    assert result.achieved_wrench[N] == pytest.approx(2.0 * 56.0 * arm_m, abs=1e-9)
    assert result.saturated == (False, False, False, True)
    assert result.commands["sway_fore"] == pytest.approx(1.0, abs=1e-12)
    assert result.commands["sway_aft"] == pytest.approx(-1.0, abs=1e-12)


@pytest.mark.parametrize("name", VEHICLES)
def test_heave_only_drives_the_vertical_pair_equally_so_pitch_is_zero(name):
    alloc = allocator(VEHICLES[name])
    result = alloc.allocate(wrench(z=10.0))
    thrust = dict(zip([t.name for t in alloc.thrusters], result.thrust_n))
    assert thrust["heave_fore"] == pytest.approx(5.0, abs=1e-9)
    assert thrust["heave_aft"] == pytest.approx(5.0, abs=1e-9)
    assert result.achieved_wrench[M] == pytest.approx(0.0, abs=1e-9)


def test_roll_and_pitch_entries_of_the_demand_are_ignored():
    alloc = allocator(VEHICLES["gavia_tested"])
    result = alloc.allocate([0.0, 0.0, 4.0, 3.0, 7.0, 0.0])
    assert result.achieved_wrench[M] == pytest.approx(0.0, abs=1e-9)
    assert result.achieved_wrench[Z] == pytest.approx(4.0, abs=1e-9)


CURVES = [
    {"curve": "linear", "forward_max_n": 22.0, "backward_max_n": 13.0, "dead_band": 0.0},
    {"curve": "linear", "forward_max_n": 22.0, "backward_max_n": 13.0, "dead_band": 0.1},
    {"curve": "quadratic", "forward_max_n": 60.0, "backward_max_n": 30.0, "dead_band": 0.05},
    {"curve": "table", "forward_max_n": 20.0, "backward_max_n": 10.0, "dead_band": 0.08,
     "table_points": [[-1.0, -10.0], [-0.5, -3.0], [0.0, 0.0], [0.3, 2.0], [1.0, 20.0]]},
]


def thruster(curve: dict, **overrides) -> Thruster:
    return Thruster.from_dict({"name": "t", "position_body_m": [0, 0, 0],
                               "direction_body": [0, 1, 0], **curve, **overrides})


@pytest.mark.parametrize("curve", CURVES, ids=lambda c: f"{c['curve']}-db{c['dead_band']}")
def test_inverse_thrust_curve_round_trips(curve):
    """thrust(command(T)) = T over the deliverable range, and command(thrust(c)) = c outside
    the dead band (1e-9)."""
    t = thruster(curve)
    low_n, high_n = t.thrust_limits_n
    for thrust_n in np.linspace(low_n, high_n, 401):
        assert t.thrust_n(t.command(thrust_n)) == pytest.approx(thrust_n, abs=1e-9)
    for command in np.linspace(-1.0, 1.0, 401):
        if abs(command) > curve["dead_band"]:
            assert t.command(t.thrust_n(command)) == pytest.approx(command, abs=1e-9)


@pytest.mark.parametrize("curve", CURVES, ids=lambda c: f"{c['curve']}-db{c['dead_band']}")
def test_full_commands_give_the_forward_and_backward_maxima(curve):
    t = thruster(curve)
    forward_n, backward_n = curve["forward_max_n"], curve["backward_max_n"]
    if curve["curve"] == "table":
        forward_n, backward_n = curve["table_points"][-1][1], -curve["table_points"][0][1]
    assert t.thrust_n(1.0) == pytest.approx(forward_n, abs=1e-12)
    assert t.thrust_n(-1.0) == pytest.approx(-backward_n, abs=1e-12)
    assert t.command(forward_n) == pytest.approx(1.0, abs=1e-12)
    assert t.command(-backward_n) == pytest.approx(-1.0, abs=1e-12)


def test_dead_band_gives_zero_thrust_and_the_curve_is_continuous_at_its_edge():
    t = thruster(CURVES[1])  # linear, dead band 0.1, 22 N forward
    assert t.thrust_n(0.099) == 0.0
    assert t.thrust_n(-0.099) == 0.0
    # slope outside the dead band: 22 N / 0.9 per unit command
    assert t.thrust_n(0.1 + 1e-6) == pytest.approx(22.0 * 1e-6 / 0.9, abs=1e-12)
    assert t.thrust_n(0.55) == pytest.approx(11.0, abs=1e-12)  # half of c_eff range


def test_max_thrust_saturates_the_curve_and_the_allocation_limits():
    t = thruster(CURVES[0], max_thrust_n=15.0)
    assert t.thrust_limits_n == (-13.0, 15.0)
    assert t.command(15.0) == pytest.approx(15.0 / 22.0, abs=1e-12)
    assert t.command(40.0) == pytest.approx(15.0 / 22.0, abs=1e-12)


def over_actuated() -> list[dict]:
    """Three +y thrusters at x = +1, 0, -1; the middle one is small (5 N): B has a null space."""
    big = {"curve": "linear", "forward_max_n": 20.0, "backward_max_n": 20.0}
    small = {"curve": "linear", "forward_max_n": 5.0, "backward_max_n": 5.0}
    return [
        {"name": "fore", "position_body_m": [1.0, 0, 0], "direction_body": [0, 1, 0], **big},
        {"name": "mid", "position_body_m": [0.0, 0, 0], "direction_body": [0, 1, 0], **small},
        {"name": "aft", "position_body_m": [-1.0, 0, 0], "direction_body": [0, 1, 0], **big},
    ]


def test_redistribution_in_the_null_space_delivers_what_the_pseudo_inverse_cannot():
    """Y = 25 N: the pseudo-inverse asks 25/3 N of each, more than the middle one's 5 N; fixing
    it at 5 N and giving 10 N to each of the others delivers the demand exactly."""
    alloc = allocator(over_actuated())
    assert alloc.has_null_space
    result = alloc.allocate(wrench(y=25.0))
    np.testing.assert_allclose(result.thrust_n, [10.0, 5.0, 10.0], atol=1e-9)
    assert result.scale == 1.0
    assert not any(result.saturated)


def test_redistribution_then_scaling_keeps_direction_and_beats_plain_scaling():
    """Y = 60 N, N = 10 N m exceeds 45 N of sway: the delivered wrench is s tau with s at least
    the plain pseudo-inverse's scale, and at most 45 / 60."""
    alloc = allocator(over_actuated())
    demand = wrench(y=60.0, n=10.0)
    result = alloc.allocate(demand)
    plain = np.array([60.0 / 3 + 5.0, 60.0 / 3, 60.0 / 3 - 5.0])  # [Y/3 + N/2, Y/3, Y/3 - N/2]
    plain_scale = min(20.0 / plain[0], 5.0 / plain[1])
    np.testing.assert_allclose(result.achieved_wrench, result.scale * demand, atol=1e-9)
    assert plain_scale - 1e-12 <= result.scale <= 45.0 / 60.0 + 1e-12
    assert result.scale > plain_scale + 0.1  # redistribution did buy authority


@pytest.mark.parametrize("bad", [
    {"direction_body": [0.0, 2.0, 0.0]},
    {"forward_max_n": 0.0},
    {"dead_band": 1.0},
    {"curve": "table", "table_points": [[-1.0, -5.0], [0.0, 1.0], [1.0, 5.0]]},
    {"curve": "table", "table_points": [[-1.0, -5.0], [0.5, 0.0], [0.0, 0.0], [1.0, 5.0]]},
])
def test_invalid_thrusters_are_rejected(bad):
    with pytest.raises(ValueError):
        thruster({**CURVES[0], **bad})


def test_a_lateral_pair_below_the_cg_delivers_the_full_sway_force_and_leaves_roll_to_the_hull():
    """Roll is second to the controlled DOFs: a pair 0.08 m below the CG cannot give sway without
    roll (K = -z Y), so the sway force is delivered in full, not flagged saturated, and the roll
    moment is what it must be; a least-squares compromise would fall short by z^2 / (1 + z^2)."""
    tsl = {"curve": "linear", "forward_max_n": 56.0, "backward_max_n": 56.0}
    specs = [{"name": name, "position_body_m": [x_m, 0.0, 0.08], "direction_body": [0.0, 1.0, 0.0], **tsl}
             for name, x_m in (("sway_fore", 0.5), ("sway_aft", -0.5))]
    alloc = allocator(specs)
    assert alloc.passive_axes == (K,)
    result = alloc.allocate(wrench(y=10.0, n=1.0))
    assert result.achieved_wrench[Y] == pytest.approx(10.0, abs=1e-9)
    assert result.achieved_wrench[N] == pytest.approx(1.0, abs=1e-9)
    assert result.achieved_wrench[K] == pytest.approx(-0.08 * 10.0, abs=1e-9)
    assert result.saturated == (False, False, False, False)


def test_roll_is_cancelled_in_the_null_space_when_a_second_pair_can_do_it():
    """Two lateral pairs, one 0.1 m above and one 0.1 m below the CG: sway and yaw leave a null
    space in which the roll of the sway force is cancelled, so roll stays zero (equal split)."""
    tsl = {"curve": "linear", "forward_max_n": 56.0, "backward_max_n": 56.0}
    specs = [{"name": f"{name}_{level}", "position_body_m": [x_m, 0.0, z_m], "direction_body": [0.0, 1.0, 0.0],
              **tsl}
             for name, x_m in (("fore", 0.5), ("aft", -0.5)) for level, z_m in (("up", -0.1), ("down", 0.1))]
    result = allocator(specs).allocate(wrench(y=8.0))
    np.testing.assert_allclose(result.achieved_wrench, [0.0, 8.0, 0.0, 0.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(result.thrust_n, 2.0, atol=1e-9)


def uneven_vertical_pair() -> list[dict]:
    tsl = {"curve": "linear", "forward_max_n": 56.0, "backward_max_n": 56.0}
    return [{"name": name, "position_body_m": [x_m, 0.0, 0.0], "direction_body": [0.0, 0.0, 1.0], **tsl}
            for name, x_m in (("heave_fore", 0.5), ("heave_aft", -0.3))]


def test_an_uneven_vertical_pair_gives_heave_without_pitch_while_it_can_and_heave_first_beyond():
    """Vertical thrusters at x = 0.5 and -0.3 m, 56 N each. Zero pitch needs 0.5 T_f = 0.3 T_a:
    60 N of heave is 22.5 + 37.5 N with no pitch. At 100 N the aft one would need 62.5 N: heave
    comes first, so it is held at 56 N and the fore one gives the other 44 N, leaving a pitch
    moment M = -(0.5 x 44 - 0.3 x 56) = -5.2 N m (z force at +x pitches the bow up: M = -x Z)."""
    alloc = allocator(uneven_vertical_pair())
    level = alloc.allocate(wrench(z=60.0))
    np.testing.assert_allclose(level.thrust_n, [22.5, 37.5], atol=1e-9)
    assert level.achieved_wrench[M] == pytest.approx(0.0, abs=1e-9)
    beyond = alloc.allocate(wrench(z=100.0))
    np.testing.assert_allclose(beyond.thrust_n, [44.0, 56.0], atol=1e-6)
    assert beyond.achieved_wrench[Z] == pytest.approx(100.0, abs=1e-6) and not any(beyond.saturated)
    assert beyond.achieved_wrench[M] == pytest.approx(-5.2, abs=1e-6)


def test_a_pair_at_its_limits_together_scales_without_a_redistribution_search():
    """The case-study vertical pair at 150 N of heave (it gives 112 N): both thrusters saturate
    together, so redistribution cannot do better than scaling (112 / 150); the allocation finds
    that out with two redistribution attempts (the whole demand, then just beyond the plain
    fraction) instead of a 50-step bisection, which cost 1.8 ms per control period."""
    alloc = allocator(VEHICLES["case_study_0.5m"])
    result = alloc.allocate(wrench(z=150.0))
    assert result.scale == pytest.approx(112.0 / 150.0, abs=1e-12) and result.saturated[2]
    assert alloc.redistributions == 2
