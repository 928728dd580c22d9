"""`auvsim identify` on logs of our own plant: the shipped excitation scenarios, flown with their
sensors (table 6.3's position, depth and heading; a DVL with 0.01 m/s and a gyro with 0.2 deg/s of
white noise), give back the coefficients the plant used; a held-out log is predicted as well as
by the true vehicle; a one-step-size log is reported as not separating the damping terms.

The true values are the plant's own (`coefficients.json` of each run: what it derived from the
vehicle file, quadratic damping times its tuner; the net buoyancy as buoyancy minus weight).

Tolerance 5 % (issue 18): the fit's model is the plant's decoupled equation; what is left is the
DVL's noise (the 95 % intervals the fit reports are 0.1-3.5 % of the values for these logs) and
the thrust between the 0.1 s samples, which the fit rebuilds from the lag (0.1-0.5 % on the
inertia). The five runs (about 700 s simulated) go two at a time, 20-40 s of wall time.
"""
from __future__ import annotations

import copy
import json
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import yaml

from auvsim.identify.fit import CORRELATION_LIMIT, prediction_error
from auvsim.identify.logs import find_log, read_series, run_delays, run_vehicle
from auvsim.identify.run import identify
from conftest import REPO, auvsim_command, shipped

TOL = 0.05
DOF_INDEX = {"surge": 0, "sway": 1, "heave": 2, "yaw": 5}


def _run(path: Path, runs_dir: Path) -> Path:
    p = subprocess.run([*auvsim_command(), "run", str(path), "--runs-dir", str(runs_dir), "--quiet",
                        "--print-run-dir", "--recorder", "none"], capture_output=True, text=True, timeout=180,
                       stdin=subprocess.DEVNULL)
    assert p.returncode == 0, f"auvsim run {path} exited {p.returncode}\n{p.stderr}"
    return Path(p.stdout.strip().splitlines()[-1])


def _held_out_sway() -> dict:
    """The sway excitation's PRBS alone with another seed: a log the fit has not seen."""
    spec = shipped("identify_sway_gavia")
    spec["name"] = "held_out_sway"
    spec["duration_s"] = 62
    spec["open_loop"]["schedule"] = [{"t_s": 0, "commands": {"sway_fore": 0.0, "sway_aft": 0.0}}]
    spec["open_loop"]["prbs"][0].update(start_s=2, end_s=62, seed=7)
    return spec


def _one_step_sway() -> dict:
    """Table 4.2's 0.5 alone, held 38 s: one speed."""
    spec = shipped("identify_sway_gavia")
    spec["name"] = "one_step_sway"
    spec["duration_s"] = 40
    spec["open_loop"]["schedule"] = [{"t_s": 0, "commands": {"sway_fore": 0.0, "sway_aft": 0.0}},
                                     {"t_s": 2, "commands": {"sway_fore": 0.5, "sway_aft": 0.5}}]
    spec["open_loop"]["prbs"] = []
    return spec


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("identify")
    files = {name: REPO / "scenarios" / f"{name}.yaml"
             for name in ("identify_sway_gavia", "identify_heave_gavia", "identify_yaw_case_study")}
    for spec in (_held_out_sway(), _one_step_sway()):
        path = tmp / f"{spec['name']}.yaml"
        path.write_text(yaml.safe_dump(spec, sort_keys=False))
        files[spec["name"]] = path
    with ThreadPoolExecutor(max_workers=2) as pool:
        folders = list(pool.map(lambda p: _run(p, tmp / "runs"), files.values()))
    return dict(zip(files, folders))


def _true(run: Path, dof: str) -> dict[str, float]:
    c = json.loads((run / "coefficients.json").read_text())
    i = DOF_INDEX[dof]
    rigid = c["mass_kg"] if i < 3 else c["inertia_kgm2"][i - 3]
    out = {"inertia": rigid + c["added_mass"][i], "linear": c["linear_damping"][i],
           "quadratic": c["quadratic_damping"][i] * c["quadratic_tuner"][i], "added_mass": c["added_mass"][i]}
    if dof == "heave":
        out["net_buoyancy_n"] = c["buoyancy_full_n"] - c["weight_n"]
    return out


def _check_within_tolerance(run: Path, dof: str) -> None:
    result = identify([str(run)])
    f = result.fits[dof]
    true = _true(run, dof)
    rigid = true["inertia"] - true["added_mass"]
    for name, e in f.estimates.items():
        assert e.identified, f"{dof} {name}: {e.value} +- {e.ci95} not identified"
        assert e.value == pytest.approx(true[name], rel=TOL), f"{dof} {name}"
    # The added mass (the inertia less the rigid mass the vehicle file gives) within 5 % of itself.
    assert f.value("inertia") - rigid == pytest.approx(true["added_mass"], rel=TOL)
    assert not f.not_separated
    assert set(result.fits) == {dof}, "only the DOF the log excites is fitted"


def test_gavia_sway_within_5_percent(runs):
    _check_within_tolerance(runs["identify_sway_gavia"], "sway")


def test_gavia_heave_and_net_buoyancy_within_5_percent(runs):
    """5 N buoyant (the scenario's override): the net buoyancy is identified with the heave terms."""
    _check_within_tolerance(runs["identify_heave_gavia"], "heave")


def test_case_study_yaw_within_5_percent(runs):
    """The case-study vehicle: ellipse added mass, quadratic damping from C_D 0.55 (docs/physics.md)."""
    _check_within_tolerance(runs["identify_yaw_case_study"], "yaw")


def test_thruster_lag_is_identified(runs):
    """The Seabotix pair's first-order lag (0.1 s in the vehicle file) from its measured thrust: the
    plant advances it exactly for a held command, as the fit's regression assumes, so 1e-6."""
    result = identify([str(runs["identify_sway_gavia"])])
    (lag,) = [g for g in result.lags if g.group == "seabotix_btd150"]
    assert lag.values["time_constant_s"] == pytest.approx(0.1, rel=1e-6)


def test_held_out_log_is_predicted_as_well_as_by_the_true_vehicle(runs):
    """Identified from the sway excitation, started from the wrong vehicle (the case-study vehicle's
    sway terms: 188 kg, 18.3 kg/s, 189 kg/m): on the held-out PRBS log the identified model's RMS
    error is at most 2 % above the true vehicle's. Both errors are the DVL's 0.01 m/s noise plus the
    model's own error added in quadrature, so 2 % allows a model error of 0.2 x 0.01 m/s. The starting
    vehicle is at least twice as far off."""
    fit_run, held = runs["identify_sway_gavia"], runs["held_out_sway"]
    result = identify([str(fit_run)], vehicle_path=str(REPO / "vehicles" / "case_study.yaml"),
                      validate_args=(str(held),))
    (val,) = [v for v in result.validations if v.dof == "sway"]
    true_vehicle, _ = run_vehicle(held)
    held_series = read_series(find_log(held), true_vehicle, run_delays(held))
    rms_true, _ = prediction_error([held_series], "sway", true_vehicle.true_parameters("sway"), true_vehicle)
    assert val.rms_identified <= 1.02 * rms_true
    assert val.rms_start >= 2.0 * val.rms_identified
    assert rms_true == pytest.approx(0.01, rel=0.15)  # the noise: 600 samples, about 6 % sampling error


def test_one_step_log_is_reported_as_not_separating_the_damping(runs):
    """One step size: linear and quadratic damping correlate beyond the limit; the quadratic term is
    held at the starting vehicle's value (here the case-study vehicle's, wrong by a factor 3.4) and
    neither goes into the overlay, while the inertia, which the transient gives, does."""
    result = identify([str(runs["one_step_sway"])], vehicle_path=str(REPO / "vehicles" / "case_study.yaml"))
    f = result.fits["sway"]
    corr = {frozenset((a, b)): c for a, b, c in f.not_separated}
    assert abs(corr[frozenset(("linear", "quadratic"))]) > CORRELATION_LIMIT
    assert f.estimates["quadratic"].fixed and not f.estimates["linear"].identified
    assert "sway" not in result.overlay.get("damping", {})


def test_cli_writes_an_overlay_a_scenario_takes(runs, tmp_path):
    """`auvsim identify` end to end: exit 0, the overlay, the plots; a scenario with the overlay as its
    vehicle.overrides validates and its resolved vehicle carries the identified values."""
    out = tmp_path / "gavia_identified.yaml"
    p = subprocess.run([*auvsim_command(), "identify", str(runs["identify_sway_gavia"]), "-o", str(out),
                        "--validate", str(runs["held_out_sway"]), "--report", str(tmp_path / "report.json")],
                       capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "gavia_identified_sway.png").stat().st_size > 10_000
    overlay = yaml.safe_load(out.read_text())
    report = json.loads((tmp_path / "report.json").read_text())
    est = report["dofs"]["sway"]["estimates"]
    assert overlay["damping"]["sway"]["linear"] == pytest.approx(est["linear"]["value"], rel=1e-5)
    assert overlay["damping"]["sway"]["quadratic"] * 0.45 == pytest.approx(est["quadratic"]["value"], rel=1e-5)
    spec = copy.deepcopy(shipped("identify_sway_gavia"))
    spec["vehicle"]["overrides"] = overlay
    scenario = tmp_path / "with_overlay.yaml"
    scenario.write_text(yaml.safe_dump(spec, sort_keys=False))
    from auvsim.schema import load_scenario
    r = load_scenario(scenario)
    assert r.vehicle.damping.sway.linear == pytest.approx(est["linear"]["value"], rel=1e-5)
    assert r.vehicle.added_mass.table.sway == pytest.approx(est["inertia"]["value"] - 63.0, rel=1e-5)
    assert np.isfinite(report["validation"][0]["rms_identified"])


def test_log_of_commands_alone_gives_the_coefficients_and_the_lag(runs, tmp_path):
    """A real vehicle's log through the links: AUV_NAV and AUV_THRUSTER_CMD only, off a run folder.
    The thrust is the commands through the vehicle file's curve (the plant's, exact), and the
    Seabotix pair's first-order lag is fitted with the sway trajectory from a vehicle file that says
    0.3 s: back to the plant's 0.1 s within twice its 95 % interval, which is within a fifth of it
    (a 0.1 s lag against a 2-10 s sway time constant is seen only in each step's first tenths of a
    second), and the sway coefficients within 5 %."""
    import lcm
    from auvsim.schema.yaml_files import read_yaml
    src = runs["identify_sway_gavia"] / "bus.lcmlog"
    log = tmp_path / "link.lcmlog"
    inp, out = lcm.EventLog(str(src), "r"), lcm.EventLog(str(log), "w", overwrite=True)
    for e in inp:
        if e.channel in ("AUV_NAV", "AUV_THRUSTER_CMD"):
            out.write_event(e.timestamp, e.channel, e.data)
    inp.close()
    out.close()
    vehicle = read_yaml(REPO / "vehicles" / "gavia_tested.yaml")
    vehicle["thruster_models"]["seabotix_btd150"]["lag"]["time_constant_s"] = 0.3
    vfile = tmp_path / "gavia_slow_lag.yaml"
    vfile.write_text(yaml.safe_dump(vehicle, sort_keys=False))
    result = identify([str(log)], vehicle_path=str(vfile))
    f = result.fits["sway"]
    true = _true(runs["identify_sway_gavia"], "sway")
    for name in ("inertia", "linear", "quadratic"):
        assert f.value(name) == pytest.approx(true[name], rel=TOL), name
    lag = f.estimates["lag_time_constant_s"]
    assert abs(lag.value - 0.1) <= 2 * lag.ci95 and lag.ci95 <= 0.02
    assert result.overlay["thruster_models"]["seabotix_btd150"]["lag"]["time_constant_s"] == pytest.approx(lag.value)


def test_position_only_navigation_within_5_percent(runs):
    """Without the DVL (--differentiate): the velocity is the filtered derivative of table 6.3's
    position (0.1 m quantizer, 0.25 s delay, which the run's sensors give): the sway coefficients
    within 5 % still (the quantizer's error over a 1.5 s window is about 0.01 m/s, as the DVL's)."""
    run = runs["identify_sway_gavia"]
    result = identify([str(run)], differentiate=True)
    f = result.fits["sway"]
    true = _true(run, "sway")
    assert f.velocity_sources == ["differentiated"]
    for name in ("inertia", "linear", "quadratic"):
        assert f.value(name) == pytest.approx(true[name], rel=TOL), name
