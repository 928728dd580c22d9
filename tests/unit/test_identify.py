"""The identification's pure core (auvsim/identify/) on synthetic series of the 1-DOF model with
known parameters: the simulation against closed forms, the fit's estimates, intervals and
identifiability report, the thrusters' lag, the velocities from navigation, the overlay.

Synthetic logs are the model M v' = F - d1 v - d2 v|v| - B_net driven by piecewise-constant force,
solved by scipy's DOP853 at a relative tolerance of 1e-11 (an integrator independent of the RK4
under test, 1e-9 of the velocity), sampled at the shipped scenarios' 0.1 s control period, with
seeded Gaussian noise of a DVL's 0.01 m/s where a test says so."""
from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from auvsim.identify.fit import CORRELATION_LIMIT, fit_dof
from auvsim.identify.lag import fit_lags
from auvsim.identify.model import (DOF_INDEX, ThrusterModel, VehicleModel, added_mass_ellipse, added_mass_strip,
                                   quadratic_from_drag_coefficient, simulate_velocity, vehicle_model)
from auvsim.identify.overlay import overlay_mapping
from auvsim.identify.series import LogSeries, NavDelays, coriolis_load, lagged_thrust, nav_velocities

REPO = Path(__file__).resolve().parents[2]
DT_S = 0.1
# The tested Gavia's sway (thesis table 5.5, ellipse column): m + Y_vdot' = 63 + 59.6 kg, Y_v = 12 kg/s,
# Y_v|v| = 123.9 kg/m times the tuner 0.45.
M_SWAY, D1_SWAY, D2_SWAY = 122.6, 12.0, 123.9 * 0.45


def _thruster(name="t", direction=(0.0, 1.0, 0.0), position=(0.0, 0.0, 0.0), lag="none", tau=0.0, wn=0.0, zeta=0.0,
              model="m"):
    return ThrusterModel(name=name, model=model, position_body_m=position, direction_body=direction, curve="linear",
                         forward_max_n=22.0, backward_max_n=22.0, table_points=(), dead_band=0.0, max_thrust_n=0.0,
                         lag_type=lag, time_constant_s=tau, omega_n_rad_s=wn, zeta=zeta)


def _vehicle(thrusters=None, quadratic_sway=D2_SWAY, net_buoyancy_n=0.0) -> VehicleModel:
    return VehicleModel(name="synthetic", mass_kg=63.0, inertia_kgm2=(0.315, 28.5, 28.5),
                        added_mass=(0.05, M_SWAY - 63.0, M_SWAY - 63.0, 0.0, 13.3, 13.3),
                        linear_damping=(9.0, D1_SWAY, D1_SWAY, 1.0, 12.0, 12.0),
                        quadratic_damping=(0.0, quadratic_sway, quadratic_sway, 0.0, 22.5, 22.5),
                        tuner=(0.0, 0.45, 0.45, 1.0, 1.5, 1.5), net_buoyancy_n=net_buoyancy_n,
                        thrusters=tuple(thrusters or (_thruster(),)))


def _truth(t_s, force_n, m, d1, d2, bias=0.0):
    """v(t) of M v' = F + bias - d1 v - d2 v|v| from rest, by DOP853 interval by interval, F held
    over (t_k-1, t_k] at the sample force_n[k] (as AUV_THRUSTER_STATE reports a thruster without lag)."""
    from scipy.integrate import solve_ivp
    v = np.zeros(len(t_s))
    k = 0
    while k < len(t_s) - 1:  # one solve per run of intervals with the same held force
        j = k + 1
        while j < len(t_s) - 1 and force_n[j + 1] == force_n[k + 1]:
            j += 1
        f = force_n[k + 1] + bias
        sol = solve_ivp(lambda _t, x: [(f - d1 * x[0] - d2 * x[0] * abs(x[0])) / m], (t_s[k], t_s[j]), [v[k]],
                        method="DOP853", rtol=1e-11, atol=1e-13, t_eval=t_s[k:j + 1])
        v[k:j + 1] = sol.y[0]
        k = j
    return v


SWAY_THRUSTER = _thruster()
HEAVE_THRUSTER = _thruster(direction=(0.0, 0.0, 1.0))


def _series(t_s, force_n, velocity, dof_index=1) -> LogSeries:
    """A log of one thruster without lag along the DOF (sway or heave) delivering force_n."""
    n = len(t_s)
    nu = np.zeros((n, 6))
    nu[:, dof_index] = velocity
    tau = np.zeros((n, 6))
    tau[:, dof_index] = force_n
    s = LogSeries(source="synthetic", t_s=t_s, nu=nu, velocity_source={}, thrust_n=np.asarray(force_n)[:, None],
                  command=np.zeros((n, 1)), thruster_names=("t",), thrust_measured=True)
    s.tau, s.coupling = tau, np.zeros((n, 6))
    return s


def _steps(levels_n, hold_s):
    """Piecewise-constant force, each level held hold_s; the samples at the steps carry the new level
    (the fit interpolates linearly between samples: a held force is a step between two samples)."""
    t = np.arange(0.0, len(levels_n) * hold_s + DT_S / 2, DT_S)
    f = np.array([levels_n[min(int(x / hold_s + 1e-9), len(levels_n) - 1)] for x in t])
    return t, f


# ----------------------------------------------------------------------------- the model itself

def test_simulation_matches_the_riccati_closed_form():
    """M v' = F - a v - b v|v| from rest: (v - v1)/(v - v2) = (v1/v2) exp(-sqrt(a^2 + 4bF) t / M)
    (docs/physics.md, Closed forms); RK4 over 0.1 s with a time constant of 2 s or more errs below 1e-6 m/s."""
    t = np.arange(0.0, 60.0, DT_S)
    f = np.full_like(t, 22.0)
    v = simulate_velocity(t, f, 0.0, M_SWAY, D1_SWAY, D2_SWAY)
    disc = math.sqrt(D1_SWAY ** 2 + 4 * D2_SWAY * 22.0)
    v1, v2 = (-D1_SWAY + disc) / (2 * D2_SWAY), (-D1_SWAY - disc) / (2 * D2_SWAY)
    q = (v1 / v2) * np.exp(-disc * t / M_SWAY)
    np.testing.assert_allclose(v, (v1 - q * v2) / (1 - q), atol=1e-6)


def test_simulation_matches_the_linear_step_closed_form_with_a_bias():
    """v = (F + bias) / d1 (1 - exp(-d1 t / M)) without quadratic damping."""
    t = np.arange(0.0, 40.0, DT_S)
    v = simulate_velocity(t, np.full_like(t, 10.0), 0.0, 80.0, 9.0, 0.0, bias=-4.0)
    np.testing.assert_allclose(v, 6.0 / 9.0 * (1 - np.exp(-9.0 * t / 80.0)), atol=1e-7)


def test_added_mass_formulas_reproduce_the_reference_values():
    """docs/physics.md's table (the plant's GoogleTest checks the same to 0.1 %): ellipse and strip
    theory for the tested Gavia and the case-study vehicle."""
    x_u, y_v, _, _, _, n_r = added_mass_ellipse(2.3, 0.2, 63.0)
    assert (x_u, y_v, n_r) == pytest.approx((1.047, 60.97, 15.20), rel=1e-3)
    x_u, y_v, _, _, _, n_r = added_mass_ellipse(3.5, 0.2, 95.0)
    assert (x_u, y_v, n_r) == pytest.approx((0.804, 93.42, 55.50), rel=1e-3)
    x_u, y_v, _, _, _, n_r = added_mass_strip(2.3, 0.2, 63.0, 1000.0)
    assert (x_u, y_v, n_r) == pytest.approx((6.30, 72.26, 31.85), rel=1e-3)


def test_quadratic_damping_from_drag_coefficients():
    """eq. 2.29 as docs/physics.md writes it: surge 0.5 rho pi r^2 C_D, sway 0.5 rho L D C_D, yaw rho C_D D L^4 / 128."""
    assert quadratic_from_drag_coefficient("sway", 1.2, 3.5, 0.2, 1000.0) == pytest.approx(420.0)
    assert quadratic_from_drag_coefficient("surge", 0.37, 3.5, 0.2, 1000.0) == pytest.approx(
        0.5 * 1000 * math.pi * 0.01 * 0.37)
    assert quadratic_from_drag_coefficient("yaw", 0.55, 3.5, 0.2, 1000.0) == pytest.approx(
        1000 * 0.55 * 0.2 * 3.5 ** 4 / 128)


def test_vehicle_model_of_the_shipped_case_study_vehicle():
    """Ellipse added mass and C_D quadratic damping times the tuner, as the plant derives them."""
    from auvsim.schema.loading import load_vehicle
    v, thrusters = load_vehicle(REPO / "vehicles" / "case_study.yaml")
    m = vehicle_model(v, thrusters)
    assert m.added_mass[1] == pytest.approx(93.42, rel=1e-3)
    assert m.quadratic_damping[1] == pytest.approx(420.0 * 0.45)
    assert m.total_inertia("yaw") == pytest.approx(97.45 + 55.50, rel=1e-3)


# ----------------------------------------------------------------------------- the fit

def _fit_synthetic(levels, hold_s, noise, seed=1, bias=0.0, dof="sway", quadratic_start=D2_SWAY):
    t, f = _steps(levels, hold_s)
    v = _truth(t, f, M_SWAY, D1_SWAY, D2_SWAY, bias)
    v = v + np.random.default_rng(seed).normal(0.0, noise, len(v)) if noise else v
    s = _series(t, f, v, dof_index=1 if dof == "sway" else 2)
    thruster = SWAY_THRUSTER if dof == "sway" else HEAVE_THRUSTER
    return fit_dof([s], dof, _vehicle(thrusters=(thruster,), quadratic_sway=quadratic_start, net_buoyancy_n=-bias))


# Several sizes both ways, as the shipped identification scenarios (22 N is one Seabotix pair's
# thrust at command 0.5).
LEVELS_N = [13.2, 35.2, -13.0, 22.0, -20.8, -6.5, 0.0]


def test_noise_free_steps_give_the_parameters_back():
    """Without noise the fit's model is the truth's (a held force, RK4 against DOP853): the parameters
    come back to 1e-5."""
    f = _fit_synthetic(LEVELS_N, 20.0, 0.0)
    assert f.value("inertia") == pytest.approx(M_SWAY, rel=1e-5)
    assert f.value("linear") == pytest.approx(D1_SWAY, rel=1e-5)
    assert f.value("quadratic") == pytest.approx(D2_SWAY, rel=1e-5)
    assert not f.not_separated


def test_noisy_steps_give_the_parameters_back_within_5_percent_and_their_intervals():
    """DVL noise 0.01 m/s (white, as the fit assumes): each estimate within 5 % and identified; the
    truth within twice the 95 % interval plus the 0.5 % of the noise-free fit's own error (twice: one
    estimate in twenty falls outside its 95 % interval by chance)."""
    f = _fit_synthetic(LEVELS_N, 20.0, 0.01)
    for name, true in (("inertia", M_SWAY), ("linear", D1_SWAY), ("quadratic", D2_SWAY)):
        e = f.estimates[name]
        assert e.value == pytest.approx(true, rel=0.05), name
        assert e.identified, name
        assert abs(e.value - true) <= 2 * e.ci95, name
    assert f.rms_residual == pytest.approx(0.01, rel=0.1)  # the residual is the noise (2000 samples: 3 % sampling error)


def test_net_buoyancy_in_heave():
    """Heave with 5 N of net buoyancy (B - W > 0: the force is -5 N along z down) comes back within 0.2 N."""
    f = _fit_synthetic(LEVELS_N, 20.0, 0.01, bias=-5.0, dof="heave")
    assert f.value("net_buoyancy_n") == pytest.approx(5.0, abs=0.2)
    assert f.estimates["net_buoyancy_n"].identified
    assert f.value("inertia") == pytest.approx(M_SWAY, rel=0.05)


def test_one_step_size_does_not_separate_linear_from_quadratic_damping():
    """One step size: the logs hold one steady speed, so only d1 v + d2 v^2 at it is known. The fit
    reports the pair as not separated (|correlation| > CORRELATION_LIMIT), holds the quadratic term at
    the starting vehicle's value and marks the linear one as conditional: neither is identified. The
    starting vehicle here has a quadratic term 30 % off, so a confident split would be wrong."""
    f = _fit_synthetic([22.0], 60.0, 0.01, quadratic_start=0.7 * D2_SWAY)
    pairs = {frozenset((a, b)): c for a, b, c in f.not_separated}
    assert abs(pairs[frozenset(("linear", "quadratic"))]) > CORRELATION_LIMIT
    assert f.estimates["quadratic"].fixed and f.estimates["quadratic"].value == pytest.approx(0.7 * D2_SWAY)
    assert f.estimates["linear"].conditional
    assert not f.estimates["linear"].identified and not f.estimates["quadratic"].identified
    overlay, notes = overlay_mapping({"sway": f}, [], _vehicle(quadratic_sway=0.7 * D2_SWAY), {})
    assert "sway" not in overlay.get("damping", {})
    assert "not identified" in notes["damping.sway.linear"]


def test_several_step_sizes_separate_them():
    """The same noise with the shipped schedule's sizes: correlation well inside the limit."""
    f = _fit_synthetic(LEVELS_N, 20.0, 0.01)
    c = f.correlation[f.fitted.index("linear"), f.fitted.index("quadratic")]
    assert abs(c) < CORRELATION_LIMIT


# ----------------------------------------------------------------------------- thrusters' lag

@pytest.mark.parametrize("lag", ["first_order", "second_order"])
def test_lag_comes_back_from_commands_and_measured_thrust(lag):
    """Thrust made by the plant's exact held-input discretisation (lagged_thrust) of a 0.15 s first
    order lag, or table 5.2's second order (omega_n 0.2 rad/s, zeta 1), is fitted back to 1e-4 from a
    vehicle file that says 0.1 s, or 0.3 rad/s and 0.8."""
    t = np.arange(0.0, 120.0, DT_S)
    cmd = np.where((t % 40) < 20, 0.6, -0.3)
    true = _thruster(lag=lag, tau=0.15, wn=0.2, zeta=1.0)
    start = _thruster(lag=lag, tau=0.1, wn=0.3, zeta=0.8)
    thrust = lagged_thrust(true, t, cmd)
    s = _series(t, thrust, np.zeros_like(t))
    s.thrust_n, s.command = thrust[:, None], cmd[:, None]
    lags, notes = fit_lags([s], _vehicle(thrusters=(start,)))
    assert not notes and len(lags) == 1
    want = {"time_constant_s": 0.15} if lag == "first_order" else {"omega_n_rad_s": 0.2, "zeta": 1.0}
    for k, v in want.items():
        assert lags[0].values[k] == pytest.approx(v, rel=1e-4)
    assert lags[0].identified()


def test_first_order_lag_matches_its_closed_form():
    """A step of the static thrust T_s through 1/(T s + 1): T_s (1 - exp(-t/T)) at the samples."""
    t = np.arange(0.0, 2.0, DT_S)
    cmd = np.where(t > 0, 0.5, 0.0)  # applied from the first interval on
    out = lagged_thrust(_thruster(lag="first_order", tau=0.1), t, cmd)
    np.testing.assert_allclose(out, 11.0 * (1 - np.exp(-t / 0.1)), atol=1e-12)


# ----------------------------------------------------------------------------- navigation

def _nav(t_s, north, east, depth, heading, valid):
    return [SimpleNamespace(utime=int(round(t * 1e6)), valid=valid, position_ned=(n, e, d), rpy=(0.0, 0.0, h),
                            velocity_body=(0.0, 0.0, 0.0), angular_velocity_body=(0.0, 0.0, 0.0))
            for t, n, e, d, h in zip(t_s, north, east, depth, heading)]


def test_velocities_from_positions_rotated_into_the_body_frame_and_delayed():
    """No DVL: the body velocity is the Savitzky-Golay derivative of the position, rotated by the
    heading. A hull heading 30 deg moving 0.3 m/s along its sway axis (to its starboard), its
    position reported 0.25 s late: v = 0.3 m/s, u = 0, on time stamps 0.25 s earlier. A quadratic
    track (exact for the order-2 filter) keeps the derivative exact to rounding."""
    t = np.arange(0.0, 20.0, DT_S)
    psi = math.radians(30.0)
    s = 0.3 * t + 0.001 * t ** 2          # along the body's y axis [m]
    north, east = -math.sin(psi) * s, math.cos(psi) * s
    from auvbus.contract import VALID_ATTITUDE, VALID_DEPTH, VALID_POSITION
    nav = _nav(t, north, east, np.full_like(t, 5.0), np.full_like(t, psi),
               valid=VALID_POSITION | VALID_DEPTH | VALID_ATTITUDE)
    vel, source = nav_velocities(nav, NavDelays(position_s=0.25, heading_s=0.25))
    ts, v = vel["sway"]
    np.testing.assert_allclose(ts, t - 0.25)
    np.testing.assert_allclose(v, 0.3 + 0.002 * t, atol=1e-9)
    np.testing.assert_allclose(vel["surge"][1], 0.0, atol=1e-9)
    assert source["sway"] == "differentiated"


def test_coriolis_load_is_the_rigid_body_term():
    """-m (omega x v): a hull turning at r = 0.5 rad/s while surging at 1 m/s feels -m r u in sway."""
    nu = np.array([[1.0, 0.0, 0.0, 0.0, 0.0, 0.5]])
    c = coriolis_load(nu, _vehicle())
    assert c[0, 1] == pytest.approx(-63.0 * 0.5 * 1.0)
    assert c[0, 0] == pytest.approx(0.0)


# ----------------------------------------------------------------------------- the overlay

def _dof_fit(dof, **values):
    from auvsim.identify.fit import DofFit, Estimate
    est = {n: Estimate(n, v, 0.01 * abs(v) if v else 0.01, v, "") for n, v in values.items()}
    return DofFit(dof=dof, estimates=est, correlation=np.eye(len(est)), fitted=list(est),
                  singular_values=np.ones(len(est)), condition=1.0, not_separated=[], rms_residual=0.01, n_samples=100)


def test_overlay_over_a_vehicle_with_formula_added_mass_and_drag_coefficients(tmp_path):
    """The case-study vehicle (ellipse added mass, quadratic damping from C_D): the overlay gives a
    full added-mass table (the formula's values in the DOFs not identified), the quadratic damping as
    'quadratic' over the tuner with the drag coefficient cleared, and a scenario takes it as its
    vehicle.overrides: the resolved vehicle holds the identified values and the rest unchanged."""
    import yaml

    from auvsim.identify.overlay import overlay_yaml
    from auvsim.schema import load_scenario
    from auvsim.schema.loading import load_vehicle
    from auvsim.schema.yaml_files import read_yaml
    path = REPO / "vehicles" / "case_study.yaml"
    v, thrusters = load_vehicle(path)
    model = vehicle_model(v, thrusters)
    fits = {"sway": _dof_fit("sway", inertia=190.0, linear=20.0, quadratic=200.0),
            "heave": _dof_fit("heave", inertia=189.0, linear=19.0, quadratic=195.0, net_buoyancy_n=3.0)}
    overlay, notes = overlay_mapping(fits, [], model, read_yaml(path))
    assert overlay["damping"]["sway"] == {"linear": 20.0, "quadratic": pytest.approx(200.0 / 0.45),
                                          "drag_coefficient": None}
    text = overlay_yaml(overlay, notes, ["test"])
    spec = {"name": "o", "duration_s": 10, "vehicle": {"file": str(path), "overrides": yaml.safe_load(text)},
            "processes": {"commander": "none"}}
    (tmp_path / "o.yaml").write_text(yaml.safe_dump(spec))
    r = load_scenario(tmp_path / "o.yaml")
    resolved = vehicle_model(r.vehicle, r.thrusters)
    assert resolved.total_inertia("sway") == pytest.approx(190.0)
    assert resolved.quadratic_damping[1] == pytest.approx(200.0)
    assert resolved.net_buoyancy_n == pytest.approx(3.0)
    for dof in ("surge", "roll", "pitch", "yaw"):  # as the ellipse formula gave them
        assert resolved.added_mass[DOF_INDEX[dof]] == pytest.approx(model.added_mass[DOF_INDEX[dof]])
    assert resolved.quadratic_damping[5] == pytest.approx(model.quadratic_damping[5])


def test_added_mass_not_resolved_from_the_rigid_mass_is_left_out():
    """The tested Gavia's surge: m + X_udot' = 63.05 kg known to +- 0.05 kg cannot say whether the
    added 0.05 kg is there (table 5.3): the overlay leaves the added mass to the vehicle file."""
    from auvsim.identify.fit import DofFit, Estimate
    f = _dof_fit("surge", inertia=63.0, linear=9.0, quadratic=0.0)
    f.estimates["inertia"] = Estimate("inertia", 63.0, 0.05, 63.0, "kg")
    overlay, notes = overlay_mapping({"surge": f}, [], _vehicle(), {})
    assert "added_mass" not in overlay
    assert "not resolved" in notes["added_mass.surge"]
    assert overlay["damping"]["surge"]["linear"] == 9.0 and "quadratic" not in overlay["damping"]["surge"]


# ----------------------------------------------------------------------------- bad input

def test_cli_refuses_a_missing_log_and_a_log_without_its_vehicle(tmp_path, capsys):
    """Exit 2 with the file and what was expected, before anything is written."""
    from auvsim.cli import main
    out = tmp_path / "o.yaml"
    assert main(["identify", str(tmp_path / "nope.lcmlog"), "-o", str(out)]) == 2
    assert "nope.lcmlog: no such file" in capsys.readouterr().err
    log = tmp_path / "bus.lcmlog"
    log.write_bytes(b"not a log")
    assert main(["identify", str(log), "-o", str(out)]) == 2
    assert "--vehicle FILE" in capsys.readouterr().err
    assert main(["identify", str(log), "-o", str(out), "--vehicle", str(REPO / "vehicles" / "gavia_tested.yaml")]) == 2
    assert "no event of a bus channel in it: expected an LCM event log" in capsys.readouterr().err
    assert main(["identify", str(log), "-o", str(out), "--delay", "sonar=1"]) == 2
    assert "SIGNAL one of position" in capsys.readouterr().err
    assert not out.exists()
