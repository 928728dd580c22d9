"""Closed-loop scenarios (thesis sec. 4.3.2 and chapter 6) through the real `auvsim run`: the
autopilot, the scripted references and the MuJoCo plant on an isolated bus.

Every run is a variant of a shipped scenario (scenarios/*.yaml, thesis settings and gains, the
conversion explained at the top of each file), written to tmp_path with an absolute vehicle
path. To keep the file fast, variants coarsen the control period from the thesis's 0.01 s
(table 6.3) to 0.05 s (sway, heave, surge: closed loops at or below 1 rad/s, where a 0.05 s
zero-order hold adds 0.025 s of delay to the 0.25-0.4 s of sensor delay) or 0.02 s (yaw, whose
P-only loop at 1.0 m has almost no phase margin), and shorten the runs; each test says so. The
sensors keep their 0.01 s sample period: the autopilot sees the newest sample each tick.
Responses are judged on ground truth (AUV_STATE); the autopilot sees only the delayed,
quantized navigation. All runs start together (module fixture) and run four at a time.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from auvbus.eventlog import read_log
from auvsim.step_response import average_power, energy, overshoot, settling_time, steady_state_error
from closed_loop_support import first_time, run_variants, shipped, variant, yaw_moment

SWAY_POSITION_RESOLUTION_M = 0.1  # thesis table 6.3 (and the Gavia scenario): position quantizer
TSL_100MM_N = 56.0                # rated (= maximum) thrust of the TSL 100 mm, sec. 6.1 / case_study.yaml
TSL_50MM_N = 12.0                 # ... of the TSL 50 mm
TSL_RATED_W = {"50mm": 100.0, "100mm": 300.0}  # rated electrical power, sec. 6.1 (100 W / 12 N, 300 W / 56 N)
TSL_RATED_N = {"50mm": TSL_50MM_N, "100mm": TSL_100MM_N}
CS1_SERVO_P = {"50mm": 70.0, "100mm": 30.0}    # sec. 6.1: servo degrees per metre of sway error, P only
SEABOTIX_BACKWARD_N = 13.0        # gavia_tested.yaml ASSUMPTION: Seabotix backward slope
CS3_KP_N_M = 37.33                # cs3_buoyancy_*.yaml
CS3_HIGH_KP_N_M = 186.67          # sec. 6.3's text, P = 150: 150 * 2 * 56 / 90
CS_MASS_HEAVE_KG = 95.0 + 93.42   # m + Z_wdot' of the case-study vehicle (ellipse; docs/physics.md, Added mass)

# The horizontal pair of each vehicle as the test states it (vehicle files and scenario overrides):
# (position_body_m, direction_body) per thruster; thrusters not listed add no yaw moment here.
Y = (0.0, 1.0, 0.0)
Z = (0.0, 0.0, 1.0)
X = (1.0, 0.0, 0.0)


def sites(lever_m: float, heave_lever_m: float, stern_x_m: float) -> tuple[dict, dict]:
    positions = {"sway_fore": (lever_m, 0.0, 0.0), "sway_aft": (-lever_m, 0.0, 0.0),
                 "heave_fore": (heave_lever_m, 0.0, 0.0), "heave_aft": (-heave_lever_m, 0.0, 0.0),
                 "stern": (stern_x_m, 0.0, 0.0)}
    directions = {"sway_fore": Y, "sway_aft": Y, "heave_fore": Z, "heave_aft": Z, "stern": X}
    return positions, directions


def scaled_yaw_kp(base: str, factor: float) -> float:
    return shipped(base)["autopilot"]["dofs"]["yaw"]["kp"] * factor


REFERENCE_SCHEDULE = ((0.0, 0.3), (2.345, 0.6), (7.5, 0.2))  # (t_s, east_m); 2.345 s is between ticks


def specs() -> list[dict]:
    sway = dict(control_period_s=0.05)
    yaw = dict(control_period_s=0.02)
    heave = dict(control_period_s=0.05)
    return [
        # Gavia closed loop (table 4.4 exp. 4, table 4.5 exp. 3)
        variant("closed_loop_sway", "gavia_sway", duration_s=60, **sway),
        variant("closed_loop_sway", "reference_schedule", duration_s=10, references=[
            {"t_s": t_s, "mode": "hold_pose", "pose_ned_m": [0.0, east_m, 2.0], "heading_deg": 0,
             "enable": {"surge": False, "sway": True, "heave": False, "yaw": False}}
            for t_s, east_m in REFERENCE_SCHEDULE]),
        variant("closed_loop_yaw", "gavia_yaw", duration_s=45, **yaw),
        # case study 1: thruster size (sway) and placement (yaw)
        variant("cs1_sway_100mm", "sway_100mm", duration_s=40, **sway),
        variant("cs1_sway_50mm", "sway_50mm", duration_s=40, **sway),
        variant("cs1_yaw_0p5m", "yaw_0p5m", duration_s=15, **yaw),
        variant("cs1_yaw_1p0m", "yaw_1p0m", duration_s=15, **yaw),
        # the same turn with a compass and no attitude sensor (the thesis's Gavia link: heading only)
        variant("cs1_yaw_1p0m", "yaw_1p0m_compass", duration_s=15, **yaw, sensors__attitude__enabled=False),
        # the same turns with twice the P (P = 2): the pair stays saturated for over a second
        variant("cs1_yaw_0p5m", "yaw_0p5m_sat", duration_s=5, **yaw,
                autopilot__dofs__yaw__kp=scaled_yaw_kp("cs1_yaw_0p5m", 2.0)),
        variant("cs1_yaw_1p0m", "yaw_1p0m_sat", duration_s=5, **yaw,
                autopilot__dofs__yaw__kp=scaled_yaw_kp("cs1_yaw_1p0m", 2.0)),
        # case study 2: feedback delay 0.25 ... 1.0 s
        *[variant(f"cs2_delay_{d}", f"delay_{d}", duration_s=20, **sway) for d in ("0p25", "0p50", "0p75", "1p00")],
        # case study 3: net buoyancy 0 ... 30 N, P only
        *[variant(f"cs3_buoyancy_{b}", f"buoyancy_{b}", duration_s=60, **heave) for b in (0, 10, 20, 30)],
        # ... and the pair's capacity, 2 x 56 N = 112 N, at the text's P = 150 (saturating) plus
        # a D term (150 N s/m) that removes the delay-driven limit cycle of that gain
        *[variant("cs3_buoyancy_0", f"capacity_{b}", duration_s=30, control_period_s=0.02,
                  vehicle__overrides__net_buoyancy_n=float(b),
                  autopilot__dofs__heave={"kp": CS3_HIGH_KP_N_M, "kd": 150.0}) for b in (100, 120)],
        # case study 4: first-order references T = 10, 20, 30 s and the plain step
        *[variant(f"cs4_surge_T{t}", f"surge_T{t}", duration_s=120, **sway) for t in (10, 20, 30)],
        variant("cs4_surge_T10", "surge_step", duration_s=120, **sway,
                autopilot__dofs__surge__reference={"kind": "step"}),
    ]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return run_variants(tmp_path_factory.mktemp("closed_loop"), specs(), workers=4)


# ------------------------------------------------------------------------ settling in bands

def test_gavia_sway_settles_within_the_sensor_resolution(runs):
    """Table 4.4 exp. 4 (kp 19.56 N/m, kd 9.78 N s/m, 0.4 s delay), 0.8 m step: the true sway
    position enters and stays in 0.8 +/- 0.1 m (the position resolution) within 40 s.
    Where 40 s comes from: the linearized loop, M = m + Y_vdot' = 122.6 kg, omega_n =
    sqrt(kp/M) = 0.40 rad/s, the delay acting as a damping of -kp*delay (first-order Pade), so
    zeta = (Y_v + kd - kp*0.4) / (2 sqrt(kp M)) = 0.143; the envelope 0.8 exp(-zeta omega_n t) /
    sqrt(1 - zeta^2) falls to 0.1 m at 36.7 s (quadratic drag only shortens it), rounded up.
    At rest the measured position must read 0.8 m (zero error, zero rate), and the quantizer
    rounds, so the true steady-state error is within half the resolution: 0.05 m. The gains
    were chosen to overshoot (sec. 4.3.2): the linear estimate exp(-zeta pi / sqrt(1 - zeta^2))
    is 63 %, quadratic drag lowers it; the test asks for more than 10 %."""
    run = runs["gavia_sway"]
    east = run.position(1)
    ts = settling_time(run.t, east, 0.8, band_abs=SWAY_POSITION_RESOLUTION_M)
    assert ts <= 40.0, f"settling into +/-0.1 m took {ts} s (NaN: not settled in 60 s)"
    assert overshoot(run.t, east, 0.8) > 0.1
    assert abs(steady_state_error(run.t, east, 0.8, window_s=10.0)) <= SWAY_POSITION_RESOLUTION_M / 2


def test_a_compass_without_an_attitude_sensor_still_steers(runs):
    """sensors.attitude.enabled false: AUV_NAV's attitude is valid from the heading alone (roll
    and pitch 0), so yaw is controlled and raises no FAULT_NAV_INVALID once the first delayed
    heading arrives, and the turn is the one with the attitude sensor: a level hull turning
    about its vertical axis has roll and pitch near 0 anyway (true heading within 0.5 deg)."""
    compass, ahrs = runs["yaw_1p0m_compass"], runs["yaw_1p0m"]
    delay_s = shipped("cs1_yaw_1p0m")["sensors"]["heading"]["delay_s"]
    statuses = [m for m in compass.log["AUV_AUTOPILOT_STATUS"] if m.utime * 1e-6 > delay_s + 1e-9]
    assert statuses and all(m.fault == 0 for m in statuses), {m.fault_text for m in statuses}
    assert all(m.enabled[list(m.dof_names).index("yaw")] for m in statuses)
    navs = read_log(compass.run_dir / "bus.lcmlog", ["AUV_NAV"])["AUV_NAV"]
    assert navs
    assert all(n.rpy[0] == 0.0 and n.rpy[1] == 0.0 for n in navs)
    assert np.max(np.abs(compass.heading - ahrs.heading)) < math.radians(0.5)
    assert compass.heading[-1] == pytest.approx(ahrs.heading[-1], abs=math.radians(0.5))


def test_gavia_yaw_settles_and_saturates_at_the_backward_thrust(runs):
    """Table 4.5 exp. 3 (kp 33.61 N m/rad, kd 6.72 N m s/rad, 0.35 s delay), 40 deg step.
    Settling: true heading within 40 +/- 4 deg (10 % of the step) by 30 s. Linear estimate:
    I_z + N_rdot' = 41.8 kg m^2, omega_n = 0.897 rad/s, zeta = (N_r + kd - kp*0.35) /
    (2 sqrt(kp I)) = 0.093, envelope 40 exp(-zeta omega_n t) = 4 deg at 27.6 s, rounded up to
    30 s. Saturation: the pulling thruster gives at most 13 N and the sway force is held at zero,
    so the peak moment is 2 x 13 N x 0.6 m = 15.6 N m, within 1 %: the demand is saturated from
    0.35 s (the sensor delay) to about 1.9 s, and the 0.1 s thruster lag is within 1 % of its
    step after 0.46 s."""
    run = runs["gavia_yaw"]
    ts = settling_time(run.t, run.heading, math.radians(40.0), band_abs=math.radians(4.0))
    assert ts <= 30.0, f"settling into +/-4 deg took {ts} s"
    positions, directions = sites(0.6, 0.6, -1.15)
    peak = yaw_moment(run, positions, directions).max()
    assert peak == pytest.approx(2 * SEABOTIX_BACKWARD_N * 0.6, rel=0.01)


# ------------------------------------------------------------ allocation through the plant

@pytest.mark.parametrize("lever_m", [0.5, 1.0])
def test_peak_yaw_moment_is_twice_rated_thrust_times_lever(runs, lever_m):
    """Sec. 6.1 / fig. 6.3b: with the pair saturated (P = 2: the demand exceeds the pair's
    moment from 0.25 s, the sensor delay, until the error falls below 45 deg, after 2.5 s or
    more) the moment of the delivered thrusts (AUV_THRUSTER_STATE) about the CG equals
    2 x 56 N x lever: 56 N m at 0.5 m, 112 N m at 1.0 m, within 1 % (the 0.15 s thruster lag is
    within 1 % of its step after 0.69 s); the pair's sway force stays zero (1e-6 N) throughout,
    the allocator's constraint."""
    run = runs[f"yaw_{'0p5' if lever_m == 0.5 else '1p0'}m_sat"]
    positions, directions = sites(lever_m, 0.5, -1.75)
    moment = yaw_moment(run, positions, directions)
    assert moment.max() == pytest.approx(2 * TSL_100MM_N * lever_m, rel=0.01)
    thrust = run.thruster("thrust")
    names = run.thruster_names
    sway_force = thrust[:, names.index("sway_fore")] + thrust[:, names.index("sway_aft")]
    assert np.abs(sway_force).max() < 1e-6


# ------------------------------------------------------------------- the thesis's findings

def test_100mm_thrusters_use_less_power_than_50mm_for_the_same_sway_step(runs):
    """Sec. 6.1, fig. 6.2d: 1 m sway, P = 30 on the 100 mm pair and P = 70 on the 50 mm pair
    (servo degrees per metre, command output): both do the step (reach 0.9 m within 15 s, about
    twice the slower pair's 10-90 % rise time in the shipped runs, 6.9 s), and over the same 40 s the
    100 mm pair's average electrical power (from the power telemetry) is the lower. The energy
    integrated from the power samples matches the plant's energy counter within 1 % (the
    counter integrates every physics step, the samples are 0.05 s apart)."""
    averages = {}
    for size in ("100mm", "50mm"):
        run = runs[f"sway_{size}"]
        assert first_time(run.t, run.position(1) >= 0.9) <= 15.0, size
        power = run.thruster("power")
        averages[size] = average_power(run.thruster_t, power)
        assert energy(run.thruster_t, power) == pytest.approx(run.metrics["energy_J"]["total"], rel=0.01)
    assert averages["100mm"] < averages["50mm"], averages


def test_case_study_1_pairs_give_similar_peak_thrust_the_50mm_pair_slightly_more(runs):
    """Sec. 6.1, fig. 6.2b: P = 70 (50 mm) and P = 30 (100 mm) servo degrees per metre, 1 m step:
    "similar [thrust] even though the smaller thrusters are of slightly more peak value". The
    servo command goes to the thrusters as it is (autopilot.output: command, sec. 3.4.2) and a
    propeller's thrust grows with the square of its command (case_study.yaml), so the 1 m error
    gives each thruster T_max (P / 90)^2: 12 N (7/9)^2 = 7.26 N and 56 N (1/3)^2 = 6.22 N, a
    ratio of 1.17. Both pairs hold that command until the measured position leaves 0 m, i.e. until
    the true one passes half the 0.1 m resolution (about 1.2 s at the 0.07 m/s^2 the pair gives
    188 kg of hull and added mass, plus the 0.25 s sensor delay), by when the 0.1 s and 0.15 s
    thrust lags are within exp(-1.3/0.15) = 2e-4 of their step: the peak is that static thrust
    within 1e-3. (With a force-valued PID and a thrust linear in the command, as before, the
    same P gave 9.33 N against 18.67 N: the 50 mm pair half the force.)"""
    peaks = {}
    for size in ("50mm", "100mm"):
        run = runs[f"sway_{size}"]
        thrust = run.thruster("thrust")
        names = run.thruster_names
        expected_n = TSL_RATED_N[size] * (CS1_SERVO_P[size] / 90.0) ** 2
        for name in ("sway_fore", "sway_aft"):
            assert thrust[:, names.index(name)].max() == pytest.approx(expected_n, rel=1e-3), (size, name)
        peaks[size] = thrust[:, names.index("sway_fore")].max()
    assert 1.0 < peaks["50mm"] / peaks["100mm"] == pytest.approx(7.0 ** 2 * 12.0 / (9.0 * 56.0), rel=2e-3)


def test_case_study_1_power_ratio_of_the_50mm_to_the_100mm_pair(runs):
    """Sec. 6.1, fig. 6.2d reports average power 10 W (50 mm) against 5 W (100 mm), a ratio of 2.
    With the plant's momentum-theory power, P = P_rated |T / T_rated|^1.5 (docs/physics.md,
    Thrusters), that ratio cannot come out next to fig. 6.2b's thrusts: at equal thrust the ratio
    is (100 W / 300 W) (56 N / 12 N)^1.5 = 3.36, and the 50 mm pair pushes a little harder, not less; at equal error
    (commands in the ratio 7/3, power P_rated |c|^3) it would be 4.24, and as the 50 mm pair closes
    the error a little faster the run lies between the two. The thesis's 2 is what a power
    proportional to thrust (P_rated |T| / T_rated, 8.3 W/N against 5.4 W/N) gives for these thrust
    histories: between 1.56 (equal thrust) and 1.81 (equal error) by the same argument. Both are
    averaged over the same 40 s from the thrust and power telemetry; docs/autopilot.md (Case study 1:
    the command law and power) says why the plant keeps the momentum law."""
    momentum, proportional = {}, {}
    for size in ("50mm", "100mm"):
        run = runs[f"sway_{size}"]
        t = run.thruster_t
        momentum[size] = average_power(t, run.thruster("power"))
        proportional[size] = average_power(t, np.abs(run.thruster("thrust")) * TSL_RATED_W[size] / TSL_RATED_N[size])
    same_thrust = (TSL_RATED_W["50mm"] / TSL_RATED_W["100mm"]) * (TSL_100MM_N / TSL_50MM_N) ** 1.5
    same_error = (TSL_RATED_W["50mm"] / TSL_RATED_W["100mm"]) * (CS1_SERVO_P["50mm"] / CS1_SERVO_P["100mm"]) ** 3
    assert same_thrust < momentum["50mm"] / momentum["100mm"] < same_error, momentum
    low = (TSL_RATED_W["50mm"] / TSL_50MM_N) / (TSL_RATED_W["100mm"] / TSL_100MM_N)
    high = low * (TSL_50MM_N / TSL_100MM_N) * (CS1_SERVO_P["50mm"] / CS1_SERVO_P["100mm"]) ** 2
    assert low < proportional["50mm"] / proportional["100mm"] < high, proportional


def test_one_metre_lever_reaches_90_deg_sooner_with_equal_gains(runs):
    """Sec. 6.1, fig. 6.3a and d: the same P = 1 (servo deg per heading deg) at 0.5 m and 1.0 m:
    the 1.0 m pair (twice the moment per servo degree) reaches 90 deg first, overshoots more,
    and uses less average electrical power over the same 15 s."""
    t90, peaks, power = {}, {}, {}
    for lever in ("0p5", "1p0"):
        run = runs[f"yaw_{lever}m"]
        t90[lever] = first_time(run.t, run.heading >= math.pi / 2)
        peaks[lever] = overshoot(run.t, run.heading, math.pi / 2)
        power[lever] = average_power(run.thruster_t, run.thruster("power"))
    assert t90["1p0"] < t90["0p5"], t90
    assert peaks["1p0"] > peaks["0p5"], peaks
    assert power["1p0"] < power["0p5"], power


def test_more_feedback_delay_gives_more_overshoot(runs):
    """Sec. 6.2, fig. 6.4: case study 1's sway step with 0.25, 0.5, 0.75 and 1.0 s of feedback
    delay (0.25 s sensor + computational delay): the overshoot of the true position grows
    strictly with the delay (the first peak, at about 8 s, lies inside the 20 s runs)."""
    delays = ("0p25", "0p50", "0p75", "1p00")
    values = [overshoot(runs[f"delay_{d}"].t, runs[f"delay_{d}"].position(1), 1.0) for d in delays]
    assert all(b > a for a, b in zip(values, values[1:])), dict(zip(delays, values))


def test_depth_shortfall_grows_with_net_buoyancy_as_buoyancy_over_kp(runs):
    """Sec. 6.3, fig. 6.5: dive to 1 m with P only (kp 37.33 N/m) and net buoyancy 0, 10, 20,
    30 N. A P controller holds the buoyancy with a steady error (B - W) / kp: 0, 0.27, 0.54,
    0.80 m (the last one is the thesis's "only 20 cm" at 30 N). Measured as the mean true depth
    over the last 14 s of 60 s, one period 2 pi / sqrt(kp / (m + Z_wdot')) of the remaining
    oscillation; tolerance 0.05 m, half the depth resolution (the loop rests on a quantized
    depth that is within 0.05 m of the true one)."""
    period_s = 2 * math.pi / math.sqrt(CS3_KP_N_M / CS_MASS_HEAVE_KG)
    shortfall = {}
    for b in (0, 10, 20, 30):
        run = runs[f"buoyancy_{b}"]
        shortfall[b] = steady_state_error(run.t, run.position(2), 1.0, window_s=period_s)
        assert shortfall[b] == pytest.approx(b / CS3_KP_N_M, abs=0.05), b
    values = list(shortfall.values())
    assert all(b > a for a, b in zip(values, values[1:])), shortfall


def test_dive_fails_once_buoyancy_exceeds_the_vertical_pairs_capacity(runs):
    """The vertical 100 mm pair pushes at most 2 x 56 N = 112 N. At the text's P = 150 (186.67
    N/m, saturating at 0.9 m of error): with 100 N net buoyancy the vehicle dives to the P
    equilibrium 1 - 100/186.67 = 0.46 m (mean true depth of the last 10 s, tolerance 0.1 m: the
    depth resolution); with 120 N both thrusters stay saturated (>= 99 % of 56 N over the last
    10 s) and the vehicle never gets below 0.5 m (half-way) and ends in the surface region: mean
    depth of the last 10 s within one hull diameter (0.2 m) of the surface, so the dive fails."""
    ok = runs["capacity_100"]
    depth = ok.position(2)
    assert np.mean(depth[ok.t >= 20.0]) == pytest.approx(1.0 - 100.0 / CS3_HIGH_KP_N_M, abs=0.1)

    fail = runs["capacity_120"]
    depth = fail.position(2)
    names = fail.thruster_names
    thrust = fail.thruster("thrust")[fail.thruster_t >= 20.0]
    for n in ("heave_fore", "heave_aft"):
        assert thrust[:, names.index(n)].min() >= 0.99 * TSL_100MM_N, n
    assert depth.max() < 0.5
    assert np.mean(depth[fail.t >= 20.0]) < 0.2


def test_slower_first_order_references_give_less_overshoot(runs):
    """Sec. 6.4, fig. 6.6: 2 m surge with the stern propeller (kp 2 N/m, kd 15 N s/m): the plain
    step overshoots the most, then 1/(10 s + 1), 1/(20 s + 1), 1/(30 s + 1), strictly less each
    (true position against the final 2 m over 120 s)."""
    names = ("surge_step", "surge_T10", "surge_T20", "surge_T30")
    values = [overshoot(runs[n].t, runs[n].position(0), 2.0) for n in names]
    assert all(b < a for a, b in zip(values, values[1:])), dict(zip(names, values))


# ----------------------------------------------------------------------------- metrics.json

def test_metrics_step_response_is_the_true_motion_against_the_reference_target(runs):
    """metrics.json's step_response (auvsim.metrics), enabled DOF only: the true sway position
    (AUV_STATE east; heading target 0, so starboard = east) against the reference's 0.8 m,
    from the reference's first publication (t = 0); its overshoot is not a multiple of the
    0.1 m sensor resolution, which shows it is not the measurement."""
    run = runs["gavia_sway"]
    entry = run.metrics["step_response"]
    assert set(entry) == {"sway"}
    assert entry["sway"]["target"] == pytest.approx(0.8, abs=1e-12) and entry["sway"]["unit"] == "m"
    assert entry["sway"]["overshoot"] == pytest.approx(overshoot(run.t, run.position(1), 0.8), abs=1e-12)
    steps = entry["sway"]["overshoot"] * 0.8 / SWAY_POSITION_RESOLUTION_M
    assert abs(steps - round(steps)) > 1e-6


def test_metrics_step_response_is_the_last_reference_change_from_where_it_began(runs):
    """With a schedule (0.3 m, then 0.6 m at 2.345 s, then 0.2 m at 7.5 s), the step is the last
    change: from the true east position at its publication (the tick at 7.5 s; the once-a-second
    repeats of the same reference do not restart it) to 0.2 m."""
    run = runs["reference_schedule"]
    entry = run.metrics["step_response"]["sway"]
    published_us = min(r.utime for r in run.log["AUV_REFERENCE"] if abs(r.pose_ned[1] - 0.2) < 1e-12)
    assert published_us == 7_500_000
    first = next(i for i, s in enumerate(run.log["AUV_STATE"]) if s.utime >= published_us)
    assert entry["start"] == pytest.approx(run.position(1)[first], abs=1e-12)
    assert entry["target"] == pytest.approx(0.2, abs=1e-12)


def test_metrics_step_response_measured_entry_matches_the_autopilot_status(runs):
    """step_response_measured: the same from AUV_AUTOPILOT_STATUS, target = the last reference,
    overshoot of the measured sway position (quantized to 0.1 m, so a multiple of 0.1 m / 0.8 m
    up to rounding, 1e-9)."""
    run = runs["gavia_sway"]
    entry = run.metrics["step_response_measured"]
    assert set(entry) == {"sway"}
    t, measured = run.status("sway", "measured")
    _, reference = run.status("sway", "reference")
    assert entry["sway"]["target"] == pytest.approx(reference[-1], abs=1e-12)
    assert entry["sway"]["overshoot"] == pytest.approx(overshoot(t, measured, reference[-1]), abs=1e-12)
    steps = entry["sway"]["overshoot"] * 0.8 / SWAY_POSITION_RESOLUTION_M
    assert steps == pytest.approx(round(steps), abs=1e-9)


def test_scripted_references_answer_only_the_ticks_they_publish_on(runs):
    """sim_ack_t.next_seq: the scripted references publish at each schedule change (the first
    tick at or after its t_s) and once per simulated second, say in every ack which tick that
    is next, and ack only those ticks and the final one; the plant does not wait for them in
    between, and the run is still complete (a command for every tick) and on schedule."""
    run = runs["reference_schedule"]
    clocks = run.log["SIM_CLOCK"]
    period_us = clocks[0].control_period_us
    published = [r.utime // period_us for r in run.log["AUV_REFERENCE"]]
    acked = [a.seq for a in run.log["SIM_ACK"] if a.participant == "scripted_references"]
    assert acked == sorted(set(published) | {clocks[-1].seq})
    changes = [math.ceil(t_s * 1e6 / period_us) for t_s, _ in REFERENCE_SCHEDULE]  # 0, 235, 750
    assert set(changes) <= set(published)
    assert max(b - a for a, b in zip(published, published[1:])) <= 1_000_000 // period_us  # the repeat
    assert len(published) <= 10 + len(REFERENCE_SCHEDULE)  # 10 s: once a second plus the changes
    by_tick = {r.utime // period_us: r.pose_ned[1] for r in run.log["AUV_REFERENCE"]}
    assert [by_tick[c] for c in changes] == [east for _, east in REFERENCE_SCHEDULE]
    # Every tick in the log once (the plant sends a tick again when an ack is 1 s late: that is a
    # copy, not a tick), and one command per tick.
    ticks = sorted({c.seq for c in clocks})
    assert ticks == list(range(round(10.0 * 1e6 / period_us) + 1))
    assert [c.seq for c in run.log["AUV_THRUSTER_CMD"]] == ticks
