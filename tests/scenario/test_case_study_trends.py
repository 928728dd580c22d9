"""The trends of the thesis's chapter 6 (Helgason 2012, secs. 6.1-6.4, figs. 6.2-6.6), asserted
on runs of the shipped case-study sweeps (case study 1: sweeps/cs1_sway.yaml, cs1_yaw.yaml, whose
cases pair a thruster size or a lever with its gain; sweeps/cs2_delay.yaml, cs3_buoyancy.yaml,
cs4_reference.yaml), run through `auvsim sweep FILE` and read back with auvsim.compare, as
docs/case_studies.md draws them.

To stay fast each test sweep is the shipped one with the fewest variants that show the trend (both
cases of case study 1; the first and last value of the others' axis), a coarser control period
(0.05 s; 0.02 s for the yaw turn, whose P-only loop at 1.0 m has little phase margin;
tests/scenario/test_closed_loop.py explains why the trends survive it) and a shorter run, both
set by a grid crossed with the cases or the axis; the sensors keep the thesis's 0.01 s samples,
0.25 s delay and 0.1 m / 0.6 deg resolution. Case study 1's cases are also checked against the
scenario files they stand for (scenarios/cs1_sway_50mm.yaml, cs1_yaw_1p0m.yaml, shortened alike):
the same metrics, lockstep runs being deterministic. All sweeps start together and share the
machine's CPUs (each run waits for a CPU no other run has claimed). The figures quoted come from
these runs.
"""
from __future__ import annotations

import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Optional

import numpy as np
import pytest
import yaml

from auvsim.compare.metrics import metric_value
from auvsim.compare.runs import Run, load_runs, value
from auvsim.compare.signals import signal
from conftest import auvsim_command

REPO = Path(__file__).resolve().parents[2]
SWEEP_TIMEOUT_S = 240.0

TSL_50MM_N, TSL_100MM_N = 12.0, 56.0        # rated thrust, sec. 6.1 (vehicles/case_study.yaml)
CS1_KP = {"50mm": 70.0 / 90.0, "100mm": 30.0 / 90.0}  # P = 70 and 30 servo deg/m over 90 deg (cs1_sway_*.yaml)
CS3_KP_N_M = 37.33                          # scenarios/cs3_buoyancy_0.yaml
DEPTH_RESOLUTION_M = 0.1                    # table 6.3


def shipped_subset(tmp: Path, name: str, keep: Optional[list], duration_s: float, control_period_s: float) -> Path:
    """The shipped sweep sweeps/<name>.yaml with its grid axis cut to `keep` (values it has; None
    for a sweep of cases, all of which run), the run shortened and the control period coarsened by
    a grid crossed with it, written to tmp."""
    spec = yaml.safe_load((REPO / "sweeps" / f"{name}.yaml").read_text())
    grid = {}
    if keep is not None:
        (axis, values), = spec["grid"].items()
        assert all(v in values for v in keep), f"{keep} are not all values of {name}'s axis {axis}: {values}"
        grid[axis] = keep
    spec["base"] = str((REPO / "sweeps" / spec["base"]).resolve())
    spec["grid"] = grid | {"duration_s": [duration_s], "clock.control_period_s": [control_period_s]}
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def scenario_sweep(tmp: Path, scenario: str, duration_s: float, control_period_s: float) -> Path:
    """One shipped scenario as a sweep of one point (shortened, coarsened)."""
    path = tmp / f"{scenario}.yaml"
    path.write_text(yaml.safe_dump({"base": str(REPO / "scenarios" / f"{scenario}.yaml"),
                                    "grid": {"duration_s": [duration_s], "clock.control_period_s": [control_period_s]}}))
    return path


def run_sweep(sweep_file: Path) -> list[Run]:
    runs_dir = sweep_file.parent / f"runs-{sweep_file.stem}"
    p = subprocess.run([*auvsim_command(), "sweep", str(sweep_file), "--runs-dir", str(runs_dir), "-j", "2", "--quiet"],
                       capture_output=True, text=True, timeout=SWEEP_TIMEOUT_S, stdin=subprocess.DEVNULL)
    assert p.returncode == 0, f"auvsim sweep {sweep_file} exited {p.returncode}\n{p.stdout}\n{p.stderr}"
    (folder,) = [d for d in runs_dir.iterdir() if (d / "sweep.json").is_file()]
    return load_runs([folder])


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, list[Run]]:
    tmp = tmp_path_factory.mktemp("case_studies")
    files = {
        "cs1_sway": shipped_subset(tmp, "cs1_sway", None, 40.0, 0.05),
        "cs1_yaw": shipped_subset(tmp, "cs1_yaw", None, 15.0, 0.02),
        "cs1_sway_50mm": scenario_sweep(tmp, "cs1_sway_50mm", 40.0, 0.05),
        "cs1_yaw_1p0m": scenario_sweep(tmp, "cs1_yaw_1p0m", 15.0, 0.02),
        "cs2": shipped_subset(tmp, "cs2_delay", [0.25, 1.0], 20.0, 0.05),
        "cs3": shipped_subset(tmp, "cs3_buoyancy", [0.0, 30.0], 40.0, 0.05),
        "cs4": shipped_subset(tmp, "cs4_reference", [10.0, 30.0], 120.0, 0.05),
    }
    with ThreadPoolExecutor(max_workers=4) as pool:
        done = dict(zip(files, pool.map(run_sweep, files.values())))
    return done


def by(runs: list[Run], path: str) -> dict:
    """The runs of a sweep by their value of its axis."""
    return {value(r, path): r for r in runs}


def by_case(runs: list[Run]) -> dict[str, Run]:
    """The runs of a sweep of cases by the case's name (sweep.json's case column)."""
    named = {r.case: r for r in runs}
    assert None not in named and len(named) == len(runs), [r.case for r in runs]
    return named


# metrics.json's keys that say how and where a run went, not what it did (docs/metrics.md)
BOOKKEEPING = ("scenario", "scenario_file", "wall_time_s", "realtime_factor", "cpu_wait_s", "processes", "cpus",
               "run_id")


def test_case_study_1_cases_run_as_the_scenario_files_they_stand_for(runs):
    """sweeps/cs1_sway.yaml's 50 mm case is scenarios/cs1_sway_50mm.yaml and cs1_yaw.yaml's 1.0 m
    case is cs1_yaw_1p0m.yaml (each over its sweep's base, the 100 mm and the 0.5 m scenario):
    lockstep runs of the same inputs are bit-identical, so every number of metrics.json but the
    bookkeeping is equal, not close."""
    pairs = ((by_case(runs["cs1_sway"])["50 mm pair, P = 70"], runs["cs1_sway_50mm"][0]),
             (by_case(runs["cs1_yaw"])["pair 1.0 m from the CG"], runs["cs1_yaw_1p0m"][0]))
    for case, scenario in pairs:
        got = {k: v for k, v in case.metrics.items() if k not in BOOKKEEPING}
        want = {k: v for k, v in scenario.metrics.items() if k not in BOOKKEEPING}
        assert got == want, (case.path, scenario.path)
        assert case.inputs == scenario.inputs, (case.path, scenario.path)


def peak(run: Run, name: str) -> float:
    return float(np.nanmax(signal(run, name)[1]))


def test_case_study_1_the_100mm_pair_moves_alike_on_much_less_power(runs):
    """Sec. 6.1, fig. 6.2: the same 1 m sway with P = 70 on the 50 mm pair and P = 30 on the 100 mm
    pair gives similar responses and similar thrust, the 50 mm pair's peak slightly higher, and
    the 100 mm pair uses a lot less power (10 W against 5 W in the thesis).
    Peak thrust at the initial 1 m error, from the propeller law T = T_max (kp e)^2: 12 N (0.778)^2
    = 7.26 N and 56 N (0.333)^2 = 6.22 N. This run (40 s): peaks 7.26 and 6.22 N; average power
    7.93 and 2.02 W (ratio 3.9); 10-90 % rise time 6.26 and 6.85 s."""
    cs1 = by_case(runs["cs1_sway"])
    small, large = cs1["50 mm pair, P = 70"], cs1["100 mm pair, P = 30"]
    assert peak(small, "thrust_n.sway_fore") == pytest.approx(TSL_50MM_N * CS1_KP["50mm"] ** 2, rel=0.02)
    assert peak(large, "thrust_n.sway_fore") == pytest.approx(TSL_100MM_N * CS1_KP["100mm"] ** 2, rel=0.02)
    power = {k: metric_value(r, "average_power_W.total") for k, r in (("50mm", small), ("100mm", large))}
    assert power["50mm"] > 2.0 * power["100mm"], power
    rise = [metric_value(r, "step_response.sway.rise_time_s") for r in (small, large)]
    assert abs(rise[0] - rise[1]) < 0.2 * max(rise), rise


def test_case_study_1_the_longer_lever_turns_sooner_overshoots_more_and_doubles_the_moment(runs):
    """Sec. 6.1, fig. 6.3: with the same P the pair 1.0 m from the CG turns the 90 deg sooner than
    at 0.5 m, with slightly more overshoot, from a peak moment twice as large (56 N m at 0.5 m: one
    thruster's rated 56 N times the lever, both pushing, 2 x 56 N x 0.5 m), and it takes less
    energy (fig. 6.3d). This run (15 s): rise time 3.63 and 2.39 s; overshoot 0.196 and 0.255;
    peak moment 55.2 and 109.7 N m; energy 1794 and 1450 J."""
    cs1 = by_case(runs["cs1_yaw"])
    short, long_ = cs1["pair 0.5 m from the CG"], cs1["pair 1.0 m from the CG"]
    rise = [metric_value(r, "step_response.yaw.rise_time_s") for r in (short, long_)]
    over = [metric_value(r, "step_response.yaw.overshoot") for r in (short, long_)]
    assert rise[1] < rise[0], rise
    assert over[1] > over[0], over
    moments = [peak(r, "moment_body_n_m.yaw") for r in (short, long_)]
    assert moments[0] == pytest.approx(2 * TSL_100MM_N * 0.5, rel=0.03)  # the lag lowers the peak 1.5-2 %
    assert moments[1] == pytest.approx(2 * moments[0], rel=0.02)
    energy = [metric_value(r, "energy_J.total") for r in (short, long_)]
    assert energy[1] < energy[0], energy


def test_case_study_2_more_feedback_delay_swings_further_about_the_target(runs):
    """Sec. 6.2, fig. 6.4: the same P with a longer feedback delay overshoots more and tracks worse
    (a system with low delay is easier to tune). This run (20 s, delay 0.25 and 1.0 s): overshoot
    0.400 and 0.611 of the 1 m step; tracking RMS 0.401 and 0.532 m; energy 471 and 764 J."""
    cs2 = by(runs["cs2"], "sensors.position.delay_s")
    over = [metric_value(cs2[d], "step_response.sway.overshoot") for d in (0.25, 1.0)]
    rms = [metric_value(cs2[d], "tracking.sway.rms") for d in (0.25, 1.0)]
    assert over[1] > over[0] + 0.1, over
    assert rms[1] > rms[0], rms


def test_case_study_3_more_buoyancy_leaves_the_dive_shallower_and_costs_more_thrust(runs):
    """Sec. 6.3, fig. 6.5: neutral, the pair reaches 1 m; at 30 N net buoyancy it stays near
    0.2 m. A P controller holds where kp times the error balances the buoyancy: 30 N / 37.33 N/m
    = 0.80 m short, so 0.20 m deep, within the depth sensor's 0.1 m resolution (the autopilot
    holds the quantized reading). This run (40 s): depth over the last 5 s 1.09 m (still swinging
    about 1 m) and 0.197 m; average power 12.2 and 82.7 W."""
    cs3 = by(runs["cs3"], "vehicle.net_buoyancy_n")
    t, depth_0 = signal(cs3[0.0], "position_ned_m.down")
    t30, depth_30 = signal(cs3[30.0], "position_ned_m.down")
    final = [float(np.mean(d[tt > tt[-1] - 5.0])) for tt, d in ((t, depth_0), (t30, depth_30))]
    assert final[0] == pytest.approx(1.0, abs=DEPTH_RESOLUTION_M)
    assert final[1] == pytest.approx(1.0 - 30.0 / CS3_KP_N_M, abs=DEPTH_RESOLUTION_M)
    power = [metric_value(cs3[b], "average_power_W.total") for b in (0.0, 30.0)]
    assert power[1] > power[0], power


def test_case_study_4_a_slower_reference_gives_a_slower_surge_with_less_overshoot(runs):
    """Sec. 6.4, fig. 6.6: the 2 m surge through 1/(T s + 1): the larger T, the slower the
    vehicle's speed builds up and the less it overshoots. This run (120 s, T = 10 and 30 s): peak
    surge speed 0.143 and 0.078 m/s; 10-90 % rise time 13.3 and 59.2 s; overshoot 0.319 and 0.007."""
    cs4 = by(runs["cs4"], "autopilot.dofs.surge.reference.time_constant_s")
    speed = [peak(cs4[T], "velocity_body_m_s.surge") for T in (10.0, 30.0)]
    rise = [metric_value(cs4[T], "step_response.surge.rise_time_s") for T in (10.0, 30.0)]
    over = [metric_value(cs4[T], "step_response.surge.overshoot") for T in (10.0, 30.0)]
    assert speed[1] < speed[0], speed
    assert rise[1] > rise[0], rise
    assert over[1] <= over[0], over
