"""auvsim.compare: run and sweep folders, what differs between variants and how a variant is
labelled, the signals read from a bus log, the metrics and their replicate spread, and the
figures and errors of `auvsim compare`. The run folders are written here: a scenario.resolved.yaml
with only the keys a test needs, a metrics.json and an event log of messages made in the test
(no process, no bus)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import lcm
import numpy as np
import pytest
import yaml

import auv
from auvsim.cli import main as auvsim_main
from auvsim.compare.figures import make_figures, point_stats
from auvsim.compare.metrics import display_unit, metric_value
from auvsim.compare.runs import CompareError, label, load_runs, param_title, resolve_param, variants, varying
from auvsim.compare.signals import signal

# The horizontal pair of the case-study vehicle (vehicles/case_study.yaml): 0.5 m fore and aft of
# the CG, pushing to starboard.
PAIR = [{"name": "sway_fore", "position_body_m": [0.5, 0.0, 0.0], "direction_body": [0.0, 1.0, 0.0]},
        {"name": "sway_aft", "position_body_m": [-0.5, 0.0, 0.0], "direction_body": [0.0, 1.0, 0.0]}]


def resolved(buoyancy_n: float = 0.0, kp: float = 0.33, seed: int = 1, name: str = "cs", models=("tsl_100mm",) * 2,
             fore_x_m: float = 0.5) -> dict:
    return {"scenario": {"name": name, "description": "d", "seed": seed, "duration_s": 60.0,
                         "vehicle": {"file": "v.yaml", "overrides": {"net_buoyancy_n": buoyancy_n}},
                         "autopilot": {"dofs": {"sway": {"kp": kp}}},
                         "references": [{"t_s": 0.0, "pose_ned_m": [0.0, 1.0, 2.0]}]},
            "vehicle": {"name": "case_study", "net_buoyancy_n": buoyancy_n,
                        "thrusters": {"sway_fore": {"model": models[0], "position_body_m": [fore_x_m, 0.0, 0.0]},
                                      "sway_aft": {"model": models[1], "position_body_m": [-0.5, 0.0, 0.0]}}},
            "thrusters_resolved": PAIR}


def write_run(folder: Path, inputs: dict, metrics: dict | None = None, events: list | None = None) -> Path:
    folder.mkdir(parents=True)
    (folder / "scenario.resolved.yaml").write_text(yaml.safe_dump(inputs, sort_keys=False))
    if metrics is not None:
        (folder / "metrics.json").write_text(json.dumps(metrics))
    if events is not None:
        log = lcm.EventLog(str(folder / "bus.lcmlog"), "w", overwrite=True)
        for k, (channel, msg) in enumerate(events):
            log.write_event(k, channel, msg.encode())
        log.close()
    return folder


def state(t_s: float, east_m: float, yaw_rad: float) -> auv.vehicle_state_t:
    m = auv.vehicle_state_t()
    m.utime = int(round(t_s * 1e6))
    m.position_ned = [0.0, east_m, 2.0]
    m.quat_wxyz_ned_body = [1.0, 0.0, 0.0, 0.0]
    m.rpy = [0.0, 0.0, yaw_rad]
    return m


def thrusters(t_s: float, fore_n: float, aft_n: float, power_w: tuple[float, float]) -> auv.thruster_state_t:
    m = auv.thruster_state_t()
    m.utime = int(round(t_s * 1e6))
    m.num_thrusters = 2
    m.names = ["sway_fore", "sway_aft"]
    m.command_applied = [0.0, 0.0]
    m.thrust = [fore_n, aft_n]
    m.shaft_speed = [0.0, 0.0]
    m.power = list(power_w)
    m.energy = [0.0, 0.0]
    m.last_command_utime = -1
    return m


def nav(t_s: float, east_m: float, valid: int) -> auv.nav_t:
    m = auv.nav_t()
    m.utime = int(round(t_s * 1e6))
    m.valid = valid
    m.position_ned = [0.0, east_m, 2.0]
    return m


# ----------------------------------------------------------------------------- what differs

def test_the_parameter_that_differs_names_each_variant_with_its_unit(tmp_path):
    runs = load_runs([write_run(tmp_path / f"b{b}", resolved(buoyancy_n=b)) for b in (0.0, 10.0, 30.0)])
    # The override and the merged vehicle both hold it; the merged vehicle's value is the parameter.
    assert varying(runs) == ["vehicle.net_buoyancy_n"]
    assert [label(r, varying(runs)) for r in runs] == ["net buoyancy 0 N", "net buoyancy 10 N", "net buoyancy 30 N"]


def test_a_pair_given_the_same_model_is_one_parameter(tmp_path):
    """Case study 1's two sizes set both thrusters of the pair (and the gain): the pair's model is
    one parameter, `vehicle.thrusters.{sway_fore,sway_aft}.model`; the gain's one-word key takes its
    section's name."""
    runs = load_runs([write_run(tmp_path / "a", resolved(kp=0.333, models=("tsl_100mm",) * 2)),
                      write_run(tmp_path / "b", resolved(kp=0.778, models=("tsl_50mm",) * 2))])
    assert varying(runs) == ["autopilot.dofs.sway.kp", "vehicle.thrusters.{sway_fore,sway_aft}.model"]
    assert label(runs[1], varying(runs)) == "sway kp 0.778, thrusters model tsl_50mm"
    assert resolve_param(runs, "model") == "vehicle.thrusters.{sway_fore,sway_aft}.model"


def test_thrusters_given_different_values_stay_apart(tmp_path):
    runs = load_runs([write_run(tmp_path / "a", resolved(models=("tsl_100mm", "tsl_100mm"))),
                      write_run(tmp_path / "b", resolved(models=("tsl_50mm", "tsl_100mm")))])
    assert varying(runs) == ["vehicle.thrusters.sway_fore.model"]


def test_a_vector_element_is_named_by_its_axis():
    assert param_title("references.0.pose_ned_m.1") == ("references pose east", "m")
    assert param_title("vehicle.thrusters.sway_fore.position_body_m.0") == ("sway fore position x", "m")
    assert param_title("autopilot.computational_delay.horizontal_s") == ("computational delay horizontal", "s")
    assert param_title("autopilot.dofs.surge.reference.time_constant_s") == ("time constant", "s")


def test_runs_that_differ_only_in_their_seed_are_replicates_of_one_variant(tmp_path):
    folders = [write_run(tmp_path / f"b{b}-r{s}", resolved(buoyancy_n=b, seed=s)) for b in (0.0, 20.0) for s in (1, 2, 3)]
    runs = load_runs(folders)
    assert varying(runs) == ["vehicle.net_buoyancy_n"]
    groups = variants(runs, varying(runs))
    assert [(key, len(members)) for key, members in groups] == [((0.0,), 3), ((20.0,), 3)]


def test_against_takes_the_set_path_or_the_end_of_one(tmp_path):
    runs = load_runs([write_run(tmp_path / f"b{b}", resolved(buoyancy_n=b, kp=0.1 + b)) for b in (0.0, 10.0)])
    assert resolve_param(runs, "vehicle.overrides.net_buoyancy_n") == "vehicle.net_buoyancy_n"
    assert resolve_param(runs, "net_buoyancy_n") == "vehicle.net_buoyancy_n"
    assert resolve_param(runs, "kp") == "autopilot.dofs.sway.kp"
    with pytest.raises(CompareError, match="--against time_constant_s: is not one of them; the parameters that "
                                           "differ between these runs: autopilot.dofs.sway.kp, vehicle.net_buoyancy_n"):
        resolve_param(runs, "time_constant_s")


# ----------------------------------------------------------------------------- folders

def test_a_sweep_folder_gives_its_rows_runs_in_its_order_even_when_moved(tmp_path):
    sweep = tmp_path / "moved-sweep"
    dirs = [write_run(sweep / f"run-{i}", resolved(buoyancy_n=b)) for i, b in enumerate((30.0, 0.0))]
    # sweep.json as `auvsim sweep` writes it, with the folders where they were before the move
    rows = [{"vehicle.overrides.net_buoyancy_n": b, "status": "ok", "run_dir": f"/elsewhere/{d.name}"}
            for d, b in zip(dirs, (30.0, 0.0))]
    (sweep / "sweep.json").write_text(json.dumps(rows))
    runs = load_runs([sweep])
    assert [r.path for r in runs] == dirs and all(r.sweep == sweep for r in runs)


def test_a_folder_that_is_neither_is_named(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(CompareError, match=r"empty: neither a run folder \(no scenario.resolved.yaml\) nor a sweep"):
        load_runs([tmp_path / "empty"])
    with pytest.raises(CompareError, match="nowhere: no such folder; expected a run folder or a sweep folder"):
        load_runs([tmp_path / "nowhere"])
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "scenario.resolved.yaml").write_text("- a list\n")
    with pytest.raises(CompareError, match="expected a resolved scenario"):
        load_runs([bad])


# ----------------------------------------------------------------------------- signals

def test_signals_are_read_from_the_log_by_quantity_and_frame(tmp_path):
    # Yaw crosses +-180 deg: 179 deg, then -179 deg is 181 deg unwrapped.
    events = [("AUV_STATE", state(0.0, 0.0, math.radians(179.0))), ("AUV_STATE", state(0.01, 0.5, math.radians(-179.0))),
              ("AUV_THRUSTER_STATE", thrusters(0.0, 10.0, -10.0, (3.0, 4.0)))]
    run = load_runs([write_run(tmp_path / "r", resolved(), events=events)])[0]
    t, east = signal(run, "position_ned_m.east")
    assert t.tolist() == [0.0, 0.01] and east.tolist() == [0.0, 0.5]
    assert signal(run, "attitude_ned_deg.yaw")[1] == pytest.approx([179.0, 181.0])
    assert signal(run, "power_w.total")[1].tolist() == [7.0]
    # The pair's moment about the CG: r x F per thruster, (0.5, 0, 0) x (0, 10, 0) + (-0.5, 0, 0) x (0, -10, 0)
    # = 5 + 5 = 10 N m about z; its sway force cancels.
    assert signal(run, "moment_body_n_m.yaw")[1].tolist() == [10.0]
    assert signal(run, "force_body_n.sway")[1].tolist() == [0.0]


def test_measured_signals_leave_a_gap_where_the_valid_bit_is_clear(tmp_path):
    events = [("AUV_NAV", nav(0.0, 0.2, auv.nav_t.VALID_POSITION)), ("AUV_NAV", nav(0.01, 0.3, auv.nav_t.VALID_DEPTH))]
    run = load_runs([write_run(tmp_path / "r", resolved(), events=events)])[0]
    east = signal(run, "nav.position_ned_m.east")[1]
    assert east[0] == 0.2 and math.isnan(east[1])


def test_an_unknown_signal_lists_the_known_ones(tmp_path):
    run = load_runs([write_run(tmp_path / "r", resolved(), events=[])])[0]
    with pytest.raises(CompareError, match=r"unknown signal 'sway'; known signals of .*: position_ned_m\.\{north, east, "
                                           r"down\}.*thrust_n\.\{sway_fore, sway_aft\}"):
        signal(run, "sway")


def test_a_log_without_the_channel_is_named(tmp_path):
    run = load_runs([write_run(tmp_path / "r", resolved(), events=[("AUV_STATE", state(0.0, 0.0, 0.0))])])[0]
    with pytest.raises(CompareError, match="bus.lcmlog: no AUV_THRUSTER_STATE message to draw thrust_n.sway_fore from"):
        signal(run, "thrust_n.sway_fore")


# ----------------------------------------------------------------------------- metrics

def test_metrics_carry_their_units_and_angles_are_shown_in_degrees(tmp_path):
    metrics = {"energy_J": {"total": 300.0}, "step_response": {"yaw": {"overshoot": 0.1, "steady_state_error": math.pi / 180,
                                                                        "rise_time_s": 4.0, "unit": "rad"}}}
    run = load_runs([write_run(tmp_path / "r", resolved(), metrics=metrics)])[0]
    assert display_unit(run, "energy_J.total") == "J"
    assert display_unit(run, "step_response.yaw.overshoot") == "fraction"
    assert display_unit(run, "step_response.yaw.rise_time_s") == "s"
    assert display_unit(run, "step_response.yaw.steady_state_error") == "deg"
    assert metric_value(run, "step_response.yaw.steady_state_error") == pytest.approx(1.0)


def test_the_replicate_spread_is_the_mean_and_the_5_to_95_percent_band():
    # numpy's linear percentiles of 1 ... 5: the 5th at 1 + 0.05 * 4 = 1.2, the 95th at 1 + 0.95 * 4 = 4.8
    mean, lo, hi = point_stats(np.array([5.0, 1.0, 3.0, 2.0, 4.0]))
    assert (mean, lo, hi) == pytest.approx((3.0, 1.2, 4.8))
    assert point_stats(np.array([7.0])) == pytest.approx((7.0, 7.0, 7.0))


# ----------------------------------------------------------------------------- figures and the command

def _two_variants(tmp_path: Path) -> list[Path]:
    out = []
    for b, power in ((0.0, (1.0, 1.0)), (30.0, (8.0, 8.0))):
        events = [("AUV_STATE", state(t, 0.1 * t, 0.0)) for t in (0.0, 1.0, 2.0)] + \
                 [("AUV_THRUSTER_STATE", thrusters(t, 1.0, 1.0, power)) for t in (0.0, 1.0, 2.0)]
        out.append(write_run(tmp_path / f"b{b:g}", resolved(buoyancy_n=b),
                             metrics={"average_power_W": {"total": sum(power)}}, events=events))
    return out


def test_make_figures_writes_one_picture_per_signal_and_metric(tmp_path):
    written = make_figures(_two_variants(tmp_path), tmp_path / "fig", signals=["position_ned_m.east", "power_w.total"],
                           metrics=["average_power_W.total"])
    assert [p.name for p in written] == ["position_ned_m.east.png", "power_w.total.png",
                                         "average_power_W.total-vs-net_buoyancy_n.png"]
    assert all(p.stat().st_size > 10_000 for p in written)
    panels = make_figures(_two_variants(tmp_path / "again"), tmp_path / "fig", signals=["position_ned_m.east"],
                          metrics=["average_power_W.total"], panels="both")
    assert [p.name for p in panels] == ["both.png"]


def test_a_bad_name_writes_nothing(tmp_path):
    with pytest.raises(CompareError, match="unknown metric 'power'; the numbers these runs' metrics.json hold: "
                                           "average_power_W.total"):
        make_figures(_two_variants(tmp_path), tmp_path / "fig", signals=["position_ned_m.east"], metrics=["power"])
    assert not (tmp_path / "fig").exists()


def test_the_command_exits_2_naming_what_is_wrong(tmp_path, capsys):
    folders = [str(p) for p in _two_variants(tmp_path)]
    assert auvsim_main(["compare", *folders, "--signal", "depth", "-o", str(tmp_path / "fig")]) == 2
    assert "auvsim compare: unknown signal 'depth'; known signals: position_ned_m.{north, east, down}" in \
        capsys.readouterr().err
    assert auvsim_main(["compare", *folders, "--metric", "average_power_W.total", "--against", "kp",
                        "-o", str(tmp_path / "fig")]) == 2
    assert "--against kp: is not one of them" in capsys.readouterr().err
    assert auvsim_main(["compare", *folders, "--signal", "position_ned_m.east", "-o", str(tmp_path / "fig")]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "fig" / "position_ned_m.east.png")


def test_a_metric_against_a_parameter_draws_the_replicates_mean_and_band(tmp_path):
    """Three replicates per point (the same inputs, seeds 1-3); average power 1, 2, 3 W at 0 N and
    4, 6, 8 W at 30 N: means 2 and 6 W; numpy's linear 5th/95th percentiles of (a, b, c) are
    a + 0.1 (b - a) and b + 0.9 (c - b): 1.1 / 2.9 W and 4.2 / 7.8 W."""
    import matplotlib.pyplot as plt
    from auvsim.compare.figures import plot_metric
    folders = [write_run(tmp_path / f"b{b:g}-s{seed}", resolved(buoyancy_n=b, seed=seed),
                         metrics={"average_power_W": {"total": p}})
               for b, powers in ((0.0, (1.0, 2.0, 3.0)), (30.0, (4.0, 6.0, 8.0))) for seed, p in zip((1, 2, 3), powers)]
    runs = load_runs(folders)
    fig, ax = plt.subplots()
    try:
        plot_metric(runs, "average_power_W.total", "net_buoyancy_n", ax)
        mean_line = ax.lines[0]
        assert mean_line.get_xdata().tolist() == [0.0, 30.0]
        assert mean_line.get_ydata().tolist() == pytest.approx([2.0, 6.0])
        (band,) = ax.collections
        ys = band.get_paths()[0].vertices[:, 1]
        assert min(ys) == pytest.approx(1.1) and max(ys) == pytest.approx(7.8)
        assert {round(y, 6) for y in ys} >= {1.1, 2.9, 4.2, 7.8}
        assert ax.get_xlabel() == "net buoyancy [N]" and ax.get_ylabel() == "average power total [W]"
    finally:
        plt.close(fig)


# ----------------------------------------------------------------------------- what a new user reads

def _depth_events(depth_m: float) -> list:
    out = []
    for t in (0.0, 1.0, 2.0):
        m = state(t, 0.0, 0.0)
        m.position_ned = [0.0, 0.0, depth_m * t / 2.0]
        out.append(("AUV_STATE", m))
    return out


def _other_scenario(depth_m: float = 2.0) -> dict:
    """A run of another scenario file: four inputs differ from resolved()'s (duration, seabed depth,
    the sway gain, the buoyancy), five with another reference depth."""
    data = resolved(buoyancy_n=5.0, kp=0.9, name="open_loop_sway")
    data["scenario"]["duration_s"] = 360.0
    data["scenario"]["environment"] = {"seabed_depth_m": 20.0}
    data["scenario"]["references"][0]["pose_ned_m"] = [0.0, 1.0, depth_m]
    return data


def test_runs_of_different_scenarios_are_named_by_scenario_with_the_legend_beside_the_data(tmp_path):
    """More than three parameters differ: each curve is its scenario's name (two runs of one
    scenario told apart by their folder's stamp), the title says what differs, the legend lies
    right of the axes and matplotlib warns of nothing."""
    import warnings
    import matplotlib.pyplot as plt
    from auvsim.compare.figures import plot_signal, _title
    folders = [write_run(tmp_path / "open_loop_sway-20260101-120000", _other_scenario(), events=_depth_events(2.0)),
               write_run(tmp_path / "cs-20260101-130000", resolved(), events=_depth_events(2.0)),
               write_run(tmp_path / "cs-20260102-090000", resolved(kp=0.5), events=_depth_events(2.0))]
    runs = load_runs(folders)
    assert len(varying(runs)) > 3
    fig, ax = plt.subplots(figsize=(9, 4.5), layout="constrained")
    try:
        plot_signal(runs, "position_ned_m.east", ax)
        assert [t.get_text() for t in ax.get_legend().get_texts()] == [
            "open_loop_sway", "cs (20260101-130000)", "cs (20260102-090000)"]
        title = _title(runs)
        # four parameters: the reference's depth is 2 m in all three runs
        assert title == "open_loop_sway vs cs\n4 parameters differ: duration, sway kp, seabed depth, net buoyancy"
        ax.set_title(title)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            fig.savefig(tmp_path / "f.png")
        legend_box = ax.get_legend().get_window_extent()
        assert legend_box.x0 >= ax.get_window_extent().x1  # beside the data, not over it
        assert legend_box.x1 <= fig.bbox.x1 + 1.0            # and inside the picture
    finally:
        plt.close(fig)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (path,) = make_figures(folders, tmp_path / "fig", signals=["position_ned_m.east"])
    assert path.is_file()


def test_a_sweeps_title_is_its_description(tmp_path):
    sweep = tmp_path / "cs3-20260101-120000"
    for b in (0.0, 10.0):
        write_run(sweep / f"b{b:g}", resolved(buoyancy_n=b), events=_depth_events(2.0))
    (sweep / "sweep.yaml").write_text("description: Case study 3, net buoyancy 0 and 10 N\nbase: x.yaml\n")
    from auvsim.compare.figures import _title
    runs = load_runs([sweep])
    assert _title(runs) == "Case study 3, net buoyancy 0 and 10 N"
    assert label(runs[1], varying(runs)) == "net buoyancy 10 N"  # one sweep's variants keep their parameter


def test_depth_grows_downwards_with_the_shared_target(tmp_path):
    """Both runs hold the reference depth 2 m (references.0.pose_ned_m.2 of resolved()): the depth
    axis is inverted and a line marks 2 m; runs of different targets get no line."""
    import matplotlib.pyplot as plt
    from auvsim.compare.figures import plot_signal
    same = load_runs([write_run(tmp_path / f"b{b:g}", resolved(buoyancy_n=b), events=_depth_events(2.0))
                      for b in (0.0, 10.0)])
    fig, ax = plt.subplots()
    try:
        plot_signal(same, "position_ned_m.down", ax)
        assert ax.yaxis_inverted() and ax.get_ylabel() == "true depth (NED down) [m]"
        target = [line for line in ax.lines if line.get_label() == "target depth 2 m"]
        assert len(target) == 1 and list(target[0].get_ydata()) == [2.0, 2.0]
    finally:
        plt.close(fig)
    apart = load_runs([write_run(tmp_path / "d2", resolved(), events=_depth_events(2.0)),
                       write_run(tmp_path / "d5", _other_scenario(depth_m=5.0), events=_depth_events(5.0))])
    fig, ax = plt.subplots()
    try:
        plot_signal(apart, "position_ned_m.down", ax)
        assert ax.yaxis_inverted()
        assert not [line for line in ax.lines if line.get_label().startswith("target depth")]
    finally:
        plt.close(fig)


def test_a_name_in_the_wrong_letter_case_gets_a_did_you_mean(tmp_path):
    """energy_j.total is the signal's spelling, energy_J.total the metric's (docs/metrics.md)."""
    folders = _two_variants(tmp_path)
    with pytest.raises(CompareError, match=r"unknown metric 'average_power_w.total' \(did you mean "
                                           r"'average_power_W.total'\?\); the numbers"):
        make_figures(folders, tmp_path / "fig", metrics=["average_power_w.total"])
    with pytest.raises(CompareError, match=r"unknown signal 'Position_NED_m.east' \(did you mean "
                                           r"'position_ned_m.east'\?\); known signals"):
        make_figures(folders, tmp_path / "fig", signals=["Position_NED_m.east"])
    with pytest.raises(CompareError, match=r"unknown signal 'depth'; known signals"):  # nothing close: no guess
        make_figures(folders, tmp_path / "fig", signals=["depth"])


def test_a_sweeps_named_cases_keep_their_names_however_much_differs(tmp_path):
    """Case study 1's cases set the thruster models and the gain; with the duration and the
    buoyancy also differing (four parameters) each case is still named by its name."""
    from auvsim.compare.figures import by_scenario
    sweep = tmp_path / "cs1"
    rows = []
    for case, data in (("50 mm pair, P = 70", _other_scenario()), ("100 mm pair, P = 30", resolved())):
        folder = write_run(sweep / case.replace(" ", "_").replace(",", ""), data)
        rows.append({"run_dir": str(folder), "case": case})
    (sweep / "sweep.json").write_text(json.dumps(rows))
    runs = load_runs([sweep])
    assert len(varying(runs)) > 3 and not by_scenario(runs, varying(runs))
