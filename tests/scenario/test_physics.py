"""The plant against the closed forms of docs/physics.md ("Closed forms the tests check"),
through full `auvsim run` runs. Expected values come from the formulas and the coefficients each
test writes into its scenario, never from program output."""
from __future__ import annotations

import json
import math
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from auvsim.launcher import plant_binary
from auvsim.schema import load_scenario
from conftest import REPO, DOFS, G_M_S2, KnownVehicle, at_times, scenario, series, shipped, undamped

REL = 0.005  # 0.5 % of the respective scale, the default tolerance of these tests
SURGE, SWAY, HEAVE, ROLL, PITCH, YAW = range(6)


def with_dof(values: tuple, **per_dof: float) -> tuple:
    """A per-DOF tuple with some entries replaced by name."""
    out = list(values)
    for name, v in per_dof.items():
        out[DOFS.index(name)] = v
    return tuple(out)


def riccati_step_response(mass: float, force: float, a: float, b: float, t: np.ndarray) -> np.ndarray:
    """Exact solution from rest of M x' = F - a x - b x|x| with F > 0, b > 0 (x stays >= 0):
    with the roots x1 > 0 > x2 of b x^2 + a x - F, (x - x1)/(x - x2) = (x1/x2) exp(-sqrt(a^2 + 4bF) t / M)."""
    disc = math.sqrt(a * a + 4.0 * b * force)
    x1, x2 = (-a + disc) / (2.0 * b), (-a - disc) / (2.0 * b)
    q = (x1 / x2) * np.exp(-disc * t / mass)
    return (x1 - q * x2) / (1.0 - q)


def quadratic_steady_state(force: float, a: float, b: float) -> float:
    return (-a + math.sqrt(a * a + 4.0 * b * force)) / (2.0 * b)


def test_linear_drag_step_in_sway(runner):
    """Both sway thrusters at command c, sway quadratic tuner 0 (the quadratic coefficient is set
    but must not act): v(t) = F/Y_v (1 - exp(-Y_v t / (m + Y_v'))), F = 2 slope c.
    Tolerance 0.5 % of F/Y_v; surge, heave and every rate stay zero (1e-6)."""
    vehicle = KnownVehicle(linear_damping=with_dof(KnownVehicle.linear_damping, sway=40.0),
                           quadratic_damping=with_dof(KnownVehicle.quadratic_damping, sway=123.9),
                           tuner=with_dof(KnownVehicle.tuner, sway=0.0))
    c = 0.5
    force = 2 * vehicle.tunnel_slope_n * c
    y_v, mass = vehicle.linear_damping[SWAY], vehicle.total(SWAY)
    tau = mass / y_v                                  # 3.1 s
    run = runner.run(scenario("sway_linear_step", round(2.5 * tau, 1), vehicle,
                              commands={"sway_fore": c, "sway_aft": c}))

    v_ss = force / y_v
    times = [0.25, 0.5, 1.0, 2.0, 3.0, 5.0, 7.5]
    for t, s in zip(times, at_times(run.states, times)):
        expected = v_ss * (1.0 - math.exp(-t / tau))
        assert s.velocity_body[SWAY] == pytest.approx(expected, abs=REL * v_ss), f"v at t = {t} s"
    for s in run.states:
        assert abs(s.velocity_body[SURGE]) < 1e-6 and abs(s.velocity_body[HEAVE]) < 1e-6
        assert max(abs(w) for w in s.angular_velocity_body) < 1e-6


def test_linear_plus_quadratic_drag_in_surge(runner):
    """Stern thruster with a linear curve, T = slope c: M u' = T - a u - b u|u| with b the
    tuner-scaled quadratic coefficient. The exact Riccati solution over time and
    u_ss = (-a + sqrt(a^2 + 4 b T)) / (2 b) at the end, within 0.5 % of u_ss."""
    vehicle = KnownVehicle(linear_damping=with_dof(KnownVehicle.linear_damping, surge=20.0),
                           quadratic_damping=with_dof(KnownVehicle.quadratic_damping, surge=80.0),
                           tuner=with_dof(KnownVehicle.tuner, surge=0.5))
    c = 0.5
    thrust = vehicle.stern_slope_n * c
    a, b, mass = vehicle.linear_damping[SURGE], vehicle.quadratic_effective(SURGE), vehicle.total(SURGE)
    u_ss = quadratic_steady_state(thrust, a, b)       # 0.65 m/s
    rate = math.sqrt(a * a + 4 * b * thrust) / mass   # 1.04 1/s: exp(-rate t) is the approach
    duration = 10.0 / rate
    run = runner.run(scenario("surge_quadratic_step", round(duration, 1), vehicle, commands={"stern": c}))

    t, u = series(run.states, "velocity_body", SURGE)
    expected = riccati_step_response(mass, thrust, a, b, t)
    worst = np.argmax(np.abs(u - expected))
    assert abs(u[worst] - expected[worst]) <= REL * u_ss, f"u at t = {t[worst]} s: {u[worst]} vs {expected[worst]}"
    assert u[-1] == pytest.approx(u_ss, rel=REL)
    # Checks of the expected curve itself: it passes through the early linear slope T/M.
    assert expected[1] == pytest.approx(thrust / mass * t[1], rel=0.05)
    for s in run.states:
        assert abs(s.velocity_body[SWAY]) < 1e-6 and abs(s.velocity_body[HEAVE]) < 1e-6
        assert max(abs(w) for w in s.angular_velocity_body) < 1e-6


def test_yaw_from_a_differential_sway_pair(runner):
    """Sway pair at +c (fore, x = 0.5 m) and -c (aft, x = -0.7 m), equal slopes: zero net force
    and N = T (x_fore - x_aft). (I_z + N_r') r' = N - N_r r - N_r|r|,eff r|r| (Riccati), checked
    over time on r within 0.5 % of r_ss; the CG does not move (sway and surge speeds < 1e-6)."""
    x_fore, x_aft = 0.5, -0.7
    vehicle = KnownVehicle(thruster_positions_m={"sway_fore": (x_fore, 0.0, 0.0), "sway_aft": (x_aft, 0.0, 0.0)},
                           linear_damping=with_dof(KnownVehicle.linear_damping, yaw=12.0),
                           quadratic_damping=with_dof(KnownVehicle.quadratic_damping, yaw=15.0),
                           tuner=with_dof(KnownVehicle.tuner, yaw=1.5))
    c = 0.5
    thrust = vehicle.tunnel_slope_n * c
    moment = thrust * (x_fore - x_aft)
    a, b, inertia = vehicle.linear_damping[YAW], vehicle.quadratic_effective(YAW), vehicle.total(YAW)
    r_ss = quadratic_steady_state(moment, a, b)        # 0.54 rad/s
    rate = math.sqrt(a * a + 4 * b * moment) / inertia
    run = runner.run(scenario("yaw_differential_pair", round(10.0 / rate, 1), vehicle,
                              commands={"sway_fore": c, "sway_aft": -c}))

    t, r = series(run.states, "angular_velocity_body", 2)
    expected = riccati_step_response(inertia, moment, a, b, t)
    worst = np.argmax(np.abs(r - expected))
    assert abs(r[worst] - expected[worst]) <= REL * r_ss, f"r at t = {t[worst]} s: {r[worst]} vs {expected[worst]}"
    assert r[-1] == pytest.approx(r_ss, rel=REL)
    for s in run.states:
        assert max(abs(x) for x in s.velocity_body) < 1e-6
        assert abs(s.angular_velocity_body[0]) < 1e-6 and abs(s.angular_velocity_body[1]) < 1e-6


@pytest.mark.parametrize("coriolis", [False, True], ids=["no_munk", "munk"])
def test_kinetic_energy_is_conserved_without_damping(runner, coriolis):
    """No damping, CB at CG, neutral buoyancy, no commands, motion in every DOF:
    0.5 sum_i (M_RB,i + M_A,i) nu_i^2 stays constant within 1e-5 (relative) over 20 s, with the
    added-mass Coriolis (Munk) terms off and on (both do no work)."""
    vehicle = undamped(cb_body_m=(0.0, 0.0, 0.0), net_buoyancy_n=0.0, coriolis=coriolis)
    nu0 = (0.3, -0.2, 0.1, 0.05, -0.04, 0.1)
    run = runner.run(scenario(f"energy_{'munk' if coriolis else 'no_munk'}", 20.0, vehicle,
                              initial_state={"position_ned_m": [0.0, 0.0, 25.0],
                                             "velocity_body_m_s": list(nu0[:3]),
                                             "angular_velocity_body_rad_s": list(nu0[3:])}))

    masses = np.array([vehicle.total(i) for i in range(6)])
    nu = np.array([list(s.velocity_body) + list(s.angular_velocity_body) for s in run.states])
    energy = 0.5 * (masses * nu ** 2).sum(axis=1)
    e0 = 0.5 * float((masses * np.array(nu0) ** 2).sum())
    assert energy[0] == pytest.approx(e0, rel=1e-12)
    assert np.max(np.abs(energy - e0)) / e0 < 1e-5
    assert all(s.submerged_fraction == 1.0 for s in run.states)
    # The motion is not trivial: velocity moves between DOFs (with the Munk moment, a lot).
    assert np.max(np.abs(nu - np.array(nu0))) > 0.01


def test_roll_free_decay_period(runner):
    """Initial roll 5 deg, no roll damping, CB above CG by BG: period
    2 pi sqrt((I_x + K_p') / (B BG)) from the zero crossings of roll, within 0.5 %. (The finite
    amplitude lengthens the period by about phi0^2/16 = 0.05 %, inside the tolerance.)"""
    bg = 0.02
    vehicle = KnownVehicle(cb_body_m=(0.0, 0.0, -bg), linear_damping=with_dof(KnownVehicle.linear_damping, roll=0.0))
    period = 2 * math.pi * math.sqrt(vehicle.total(ROLL) / (vehicle.buoyancy_n(G_M_S2) * bg))  # 1.08 s
    run = runner.run(scenario("roll_free_decay", round(8.5 * period, 2), vehicle, control_period_s=0.01,
                              initial_state={"position_ned_m": [0.0, 0.0, 5.0], "rpy_deg": [5.0, 0.0, 0.0]}))

    t, roll = series(run.states, "rpy", 0)
    assert roll[0] == pytest.approx(math.radians(5.0), rel=1e-9)
    down = np.nonzero((roll[:-1] > 0) & (roll[1:] <= 0))[0]      # downward zero crossings
    crossings = t[down] + roll[down] / (roll[down] - roll[down + 1]) * (t[down + 1] - t[down])
    assert len(crossings) >= 8
    measured = (crossings[-1] - crossings[0]) / (len(crossings) - 1)
    assert measured == pytest.approx(period, rel=REL)
    # Undamped: the amplitude holds (within 0.5 % of phi0).
    assert np.max(np.abs(roll[len(roll) // 2:])) == pytest.approx(math.radians(5.0), rel=REL)


def test_positively_buoyant_hull_floats_at_the_surface(runner):
    """Net buoyancy 50 N from 2 m depth: the hull rises and settles, level, with its CG at the depth
    where the wet fraction of the hull ellipsoid is W/B, within 2 mm, and never leaves the water.
    Level, the ellipsoid's dry part is a cap of relative height t = 1 - depth / (D/2), its volume
    fraction t^2 (3 - t) / 4 (the textbook cap volume pi a b h^2 (3c - h) / (3 c^2) over the whole
    4/3 pi a b c), inverted here for the depth."""
    diameter = 0.2  # hull.diameter_m of the vehicle file
    vehicle = KnownVehicle(net_buoyancy_n=50.0, linear_damping=with_dof(KnownVehicle.linear_damping, heave=200.0),
                           quadratic_damping=with_dof(KnownVehicle.quadratic_damping, heave=123.9),
                           tuner=with_dof(KnownVehicle.tuner, heave=0.45))
    run = runner.run(scenario("floats_at_surface", 18.0, vehicle, depth_m=2.0))

    fraction = vehicle.mass_kg * G_M_S2 / vehicle.buoyancy_n(G_M_S2)
    dry_cap = bisect(lambda t: 1.0 - t * t * (3.0 - t) / 4.0 - fraction, 0.0, 2.0)
    depth_eq = diameter / 2 * (1.0 - dry_cap)                   # about 0.066 m: the top is dry
    assert 0.0 < depth_eq < diameter / 2

    t, depth = series(run.states, "position_ned", 2)
    assert depth[0] == pytest.approx(2.0)
    assert min(s.submerged_fraction for s in run.states) > 0.0
    settled = t >= t[-1] - 3.0  # the rise takes ~11 s, the heave oscillation decays at ~0.8/s
    assert np.max(np.abs(depth[settled] - depth_eq)) < 0.002
    assert run.states[-1].submerged_fraction == pytest.approx(fraction, abs=1e-3)


def bisect(f, lo: float, hi: float, tol: float = 1e-13) -> float:
    """Root of f on [lo, hi] (f(lo), f(hi) of opposite signs)."""
    flo = f(lo)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if (f(mid) > 0) == (flo > 0):
            lo, flo = mid, f(mid)
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_constant_current_carries_the_hull(runner):
    """A hull at rest in a constant current of c = 0.2 m/s north, surge damping linear only:
    with a constant current nu_r' = nu', so (m + X_udot') u' = -X_u (u - c) and
    u(t) = c (1 - exp(-X_u t / (m + X_udot'))) over ground. Tolerance 0.5 % of c; the velocity
    relative to the water is u - c; no sway or heave appears."""
    current = 0.2
    vehicle = KnownVehicle(linear_damping=with_dof(KnownVehicle.linear_damping, surge=20.0))
    x_u, mass = vehicle.linear_damping[SURGE], vehicle.total(SURGE)
    tau = mass / x_u                                   # 3.5 s
    spec = scenario("current_drift", round(3 * tau, 1), vehicle)
    spec["environment"]["current_ned_m_s"] = [current, 0.0, 0.0]
    run = runner.run(spec)
    times = [0.5, 1.0, 2.0, 4.0, 8.0]
    for t, s in zip(times, at_times(run.states, times)):
        expected = current * (1.0 - math.exp(-t / tau))
        assert s.velocity_body[SURGE] == pytest.approx(expected, abs=REL * current), f"u at t = {t} s"
        assert s.velocity_water_body[SURGE] == pytest.approx(expected - current, abs=REL * current)
    for s in run.states:
        assert abs(s.velocity_body[SWAY]) < 1e-6 and abs(s.velocity_body[HEAVE]) < 1e-6


def test_open_loop_heave_buoyant_flies_its_whole_table_in_free_water(runner):
    """The shipped heave scenario (table 4.2 thrust values pushing the 5 N buoyant hull down, each
    held 40 s) must fly every experiment of its schedule in free water: the hull never touches the
    seabed (metrics.json seabed_contact) and never breaks the surface, up to the final tick."""
    spec = shipped("open_loop_heave_buoyant")
    run = runner.run(spec, timeout_s=240.0)
    contact = run.metrics["seabed_contact"]
    assert contact["ticks"] == 0, f"on the seabed from t = {contact['first_time_s']} s"
    # The whole schedule was flown: the last entry's start is inside the run, and the log reaches the end.
    last_entry_s = max(step["t_s"] for step in spec["open_loop"]["schedule"])
    assert run.states[-1].utime * 1e-6 == pytest.approx(spec["duration_s"]) and last_entry_s < spec["duration_s"]
    assert all(s.submerged_fraction == 1.0 for s in run.states)


def _memory_kb(pid: int) -> dict:
    """VmLck, VmRSS and VmSize of a process [kB] (/proc/PID/status)."""
    fields = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmLck", "VmRSS", "VmSize"):
            fields[key] = int(value.split()[0])
    return fields


def _realtime_plant_memory_kb(tmp_path: Path, duration_s: float) -> dict:
    """Memory of a real-time plant (10 Hz ticks, no CPU spinner) a second and a half after its start,
    on an in-process bus (memq://: no network at all); killed by its pid afterwards."""
    cfg = load_scenario(REPO / "scenarios" / "open_loop_sway.yaml").plant_config()
    cfg["clock"].update(mode="realtime", control_period_s=0.1, keep_cpu_awake=False)
    cfg["duration_s"] = duration_s
    path = tmp_path / f"plant_config_{duration_s:g}.json"
    path.write_text(json.dumps(cfg))
    plant = subprocess.Popen([str(plant_binary()), "--config", str(path), "--lcm-url", "memq://", "--run-id", "random"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(1.5)
        assert plant.poll() is None, plant.communicate()[1]
        return _memory_kb(plant.pid)
    finally:
        plant.kill()
        plant.wait(timeout=10)


def test_realtime_plant_memory_does_not_grow_with_duration(tmp_path):
    """Nothing a scenario says may make the plant hold (or, as root under mlockall, lock) memory in
    proportion to the run: a real-time plant told to run 1e6 s holds what one told to run 10 s
    holds. Before, it reserved 24 bytes a tick for its timing up front: 240 MB for 1e7 ticks. The
    bound, 8 MB, is far above the difference between two identical processes (under 1 MB: the
    same model and buffers) and far below what a per-tick record of 1e7 ticks takes."""
    short, long_ = _realtime_plant_memory_kb(tmp_path, 10.0), _realtime_plant_memory_kb(tmp_path, 1e6)
    for key in ("VmLck", "VmRSS", "VmSize"):
        assert long_[key] - short[key] < 8 * 1024, f"{key}: {long_[key]} kB against {short[key]} kB"
