"""Sweep files in-process (no run): the schema's errors name the file, the field path and what was
expected and start nothing; ranges, samples and replicates expand as documented (docs/sweeps.md);
replicate seeds are fixed by (sweep seed, replicate index); criteria and the per-point summary;
the thinned log keeps what the figures read."""
from __future__ import annotations

import json
import math
from pathlib import Path

import lcm
import numpy as np
import pytest
import yaml

from auv import nav_t, sim_ack_t, sim_clock_t
from auvsim.batch.results import judge, summary
from auvsim.batch.spec import Criterion, read_sweep, replicate_seed
from auvsim.batch.thin import thin_log
from auvsim.schema import ScenarioError

REPO = Path(__file__).resolve().parents[2]
BASE = REPO / "scenarios" / "cs3_buoyancy_0.yaml"


def _write(tmp_path: Path, body: dict, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump({"base": str(BASE)} | body, sort_keys=False))
    return path


def _error(path: Path) -> str:
    with pytest.raises(ScenarioError) as e:
        read_sweep(path)
    return str(e.value)


@pytest.mark.parametrize("body, field, expected", [
    ({"grid": {"seed": [1]}, "gird": {}}, "gird", "unknown key"),
    ({"grid": {"seed": []}}, "grid.seed", "at least one value"),
    ({"grid": {"duration_s": {"start": 1, "stop": 3}}}, "grid.duration_s'", "expected a list of values, {start"),
    ({"grid": {"duration_s": {"start": 1, "stop": 3, "num": "3"}}}, "grid.duration_s.num'", "remove the quotes"),
    ({"grid": {"duration_s": {"start": 1, "stop": 3, "step": -1}}}, "grid.duration_s.step'", "leading from start"),
    ({"grid": {"duration_s": [[1]]}}, "grid.duration_s.0'", "expected a number, text or boolean"),
    ({"samples": {"method": "sobol", "count": 2, "ranges": {"seed": [0, 1]}}}, "samples.method", "random"),
    ({"samples": {"method": "random", "count": 2, "ranges": {"duration_s": [3, 1]}}},
     "samples.ranges.duration_s'", "low < high"),
    ({"replicates": {"count": 0}}, "replicates.count", "greater than 0"),
    ({"grid": {"seed": [1, 2]}, "replicates": {"count": 2}}, "replicates", "one or the other"),
    ({"grid": {"seed": [1]}, "criteria": [{"metric": "energy_J.total"}]}, "criteria.0", "min, max or both"),
    ({"grid": {"seed": [1]}, "keep": "everything"}, "keep", "all"),
    ({"grid": {"seed": [1]}, "timeout_s": "10"}, "timeout_s", "remove the quotes"),
    ({"description": "nothing varies"}, "grid", "expected cases, grid, samples or replicates"),
    ({"grid": {"duration_s.x": [1]}}, "grid.duration_s.x", "'duration_s' is not a section"),
])
def test_a_bad_sweep_file_is_refused_naming_the_file_and_the_field(tmp_path, body, field, expected):
    path = _write(tmp_path, body)
    message = _error(path)
    assert message.startswith(f"{path}: ") and f"'{field}" in message and expected in message, message


def test_a_missing_base_is_named_with_where_it_was_looked_for(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("base: nowhere.yaml\ngrid: {seed: [1]}\n")
    message = _error(path)
    assert "field 'base'" in message and str(tmp_path / "nowhere.yaml") in message, message


def test_a_mistyped_base_is_named_resolved_from_here_with_the_nearest_shipped_scenarios(tmp_path, monkeypatch):
    """The path the sweep looked for, relative to the current folder (not the sweep file's
    unresolved `../`), and the shipped scenarios nearest the name, as base: would give them."""
    sweeps = tmp_path / "sweeps"
    sweeps.mkdir()
    path = sweeps / "s.yaml"
    path.write_text("base: ../scenarios/cs3_buoyancy_O.yaml\ngrid: {seed: [1]}\n")  # a letter O for the zero
    monkeypatch.chdir(tmp_path)
    message = _error(Path("sweeps/s.yaml"))
    assert "(looked for scenarios/cs3_buoyancy_O.yaml)" in message, message
    # the nearest first, as base: would name it from the sweep file's folder
    assert "did you mean base: " in message, message
    first = message.split("did you mean base: ", 1)[1].split(" ", 1)[0].rstrip("?;")
    assert (sweeps / first).resolve() == REPO / "scenarios" / "cs3_buoyancy_0.yaml", message


def test_the_file_limits_of_scenarios_hold_for_sweep_files(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("base: a.yaml\nbase: b.yaml\n")
    assert "given twice" in _error(path)
    path.write_text("grid: " + "[" * 60 + "]" * 60 + "\n")
    assert "nested" in _error(path) or "levels" in _error(path)


def test_ranges_expand_as_linspace_and_steps_with_both_ends():
    from auvsim.batch.spec import LinearRange, StepRange
    assert LinearRange(start=0.0, stop=30.0, num=4).values() == [0.0, 10.0, 20.0, 30.0]
    # 0.25 + 3 * 0.25 lands on 1.0 in exact arithmetic; the float sum must not drop it
    assert StepRange(start=0.25, stop=1.0, step=0.25).values() == [0.25, 0.5, 0.75, 1.0]
    assert StepRange(start=0.1, stop=0.3, step=0.1).values() == [0.1, 0.2, 0.3]
    assert StepRange(start=1.0, stop=0.0, step=-0.5).values() == [1.0, 0.5, 0.0]


def test_grid_samples_and_replicates_make_every_combination_in_order(tmp_path):
    path = _write(tmp_path, {
        "grid": {"duration_s": [1, 2], "vehicle.overrides.net_buoyancy_n": {"start": 0, "stop": 10, "num": 2}},
        "samples": {"method": "latin_hypercube", "count": 3, "seed": 5,
                    "ranges": {"autopilot.dofs.heave.kp": [10.0, 20.0]}},
        "replicates": {"count": 2, "seed": 9}})
    plan = read_sweep(path)
    assert len(plan.variants) == 2 * 2 * 3 * 2
    assert plan.parameters == ["duration_s", "vehicle.overrides.net_buoyancy_n", "autopilot.dofs.heave.kp"]
    first = plan.variants[0]
    assert (first.index, first.point, first.replicate) == (0, 0, 0)
    assert [v.point for v in plan.variants[:4]] == [0, 0, 1, 1]
    assert [v.replicate for v in plan.variants[:4]] == [0, 1, 0, 1]
    # the grid's first axis is outermost
    assert [v.values["duration_s"] for v in plan.variants] == [1] * 12 + [2] * 12
    for v in plan.variants:
        assert v.data["duration_s"] == v.values["duration_s"]
        assert v.data["vehicle"]["overrides"]["net_buoyancy_n"] == v.values["vehicle.overrides.net_buoyancy_n"]
        assert v.data["autopilot"]["dofs"]["heave"]["kp"] == v.values["autopilot.dofs.heave.kp"]
        assert v.data["seed"] == v.seed == replicate_seed(9, v.replicate)
        assert v.data["name"] == f"s-{v.index:02d}"  # after the sweep file (s.yaml), not its base
        assert Path(v.data["vehicle"]["file"]).is_absolute()
    # Latin hypercube: each of the 3 points in its own third of [10, 20]
    kps = sorted({v.values["autopilot.dofs.heave.kp"] for v in plan.variants})
    assert len(kps) == 3 and all(10 + 10 * k / 3 <= kp < 10 + 10 * (k + 1) / 3 for k, kp in enumerate(kps))
    # the same file gives the same sweep
    again = read_sweep(path)
    assert [(v.values, v.seed) for v in again.variants] == [(v.values, v.seed) for v in plan.variants]


def test_random_samples_are_uniform_in_their_ranges_and_fixed_by_their_seed(tmp_path):
    body = {"samples": {"method": "random", "count": 200, "seed": 1, "ranges": {"duration_s": [1.0, 3.0]}}}
    values = [v.values["duration_s"] for v in read_sweep(_write(tmp_path, body)).variants]
    assert all(1.0 <= x <= 3.0 for x in values)
    # uniform on [1, 3]: mean 2, standard error 2 / sqrt(12 * 200) = 0.041; 5 standard errors
    assert abs(np.mean(values) - 2.0) < 5 * 2 / math.sqrt(12 * 200)
    body["samples"]["seed"] = 2
    assert [v.values["duration_s"] for v in read_sweep(_write(tmp_path, body)).variants] != values


def test_replicate_seeds_differ_fit_the_plant_and_do_not_depend_on_anything_but_seed_and_index():
    seeds = [replicate_seed(16, i) for i in range(100)]
    assert len(set(seeds)) == 100 and all(0 <= s <= 2**63 - 1 for s in seeds)
    assert seeds[:3] == [replicate_seed(16, i) for i in range(3)]  # no hidden state between calls
    assert replicate_seed(17, 0) != seeds[0]
    # SeedSequence's own output, so another implementation can reproduce a table's seeds
    assert seeds[0] == int(np.random.SeedSequence(16, spawn_key=(0,)).generate_state(2, np.uint64)[0]) & (2**63 - 1)


def test_a_variant_the_scenario_schema_refuses_is_named_by_the_sweep_file_and_its_values(tmp_path):
    from auvsim.batch.runner import check_all
    plan = read_sweep(_write(tmp_path, {"grid": {"vehicle.overrides.net_buoyancy_n": [0, "abc"]}}))
    with pytest.raises(ScenarioError) as e:
        check_all(plan.variants, str(plan.path), tmp_path / "runs", quiet=True)
    named = f"{plan.path} (variant 1: vehicle.overrides.net_buoyancy_n=abc)"
    assert f"{named} is invalid" in str(e.value) and "auvsim-sweep-" not in str(e.value), e.value
    assert not (tmp_path / "runs").exists()


def test_criteria_pass_only_an_ok_run_within_every_bound():
    criteria = [Criterion(metric="tracking.heave.rms", max=0.1), Criterion(metric="energy_J.total", min=1.0)]
    ok = {"status": "ok", "tracking": {"heave": {"rms": 0.05}}, "energy_J": {"total": 3.0}}
    assert judge(ok, criteria) == (True, "")
    assert judge(ok, []) == (None, "")
    high = ok | {"tracking": {"heave": {"rms": 0.2}}}
    assert judge(high, criteria) == (False, "tracking.heave.rms 0.2 > max 0.1")
    assert judge(ok | {"status": "failed"}, criteria)[0] is False
    passed, unmet = judge({"status": "ok", "energy_J": {"total": 3.0}}, criteria)
    assert passed is False and "tracking.heave.rms: no number" in unmet


def test_the_summary_gives_each_points_statistics_over_its_ok_replicates():
    rows = [{"kp": 1, "point": 0, "replicate": r, "seed": r, "status": "ok", "pass": True, "x_m": x}
            for r, x in enumerate([1.0, 2.0, 3.0, 4.0])]
    rows += [{"kp": 2, "point": 1, "replicate": 0, "seed": 0, "status": "ok", "pass": False, "x_m": 7.0},
             {"kp": 2, "point": 1, "replicate": 1, "seed": 1, "status": "failed", "pass": False, "x_m": 100.0}]
    first, second = summary(rows, ["kp"])
    # 1, 2, 3, 4: mean 2.5, sample std sqrt(5/3), linear percentiles 1.15, 2.5, 3.85
    assert first["kp"] == 1 and first["runs"] == 4 and first["runs_ok"] == 4 and first["pass_frac"] == 1.0
    assert first["x_m_mean"] == 2.5 and first["x_m_std"] == pytest.approx(math.sqrt(5 / 3), abs=1e-6)
    assert (first["x_m_p5"], first["x_m_p50"], first["x_m_p95"]) == pytest.approx((1.15, 2.5, 3.85))
    # the failed run's value is left out; one ok run has std 0
    assert second["runs_ok"] == 1 and second["x_m_mean"] == 7.0 and second["x_m_std"] == 0.0
    assert second["pass_frac"] == 0.0 and "seed_mean" not in second and "replicate_mean" not in second


def _log(path: Path, ticks: int, period_us: int) -> None:
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for k in range(ticks):
        clock, ack, nav = sim_clock_t(), sim_ack_t(), nav_t()
        clock.utime = ack.utime = nav.utime = k * period_us
        clock.seq = ack.seq = k
        clock.run_id = ack.run_id = 7
        for ch, msg in (("SIM_CLOCK", clock), ("SIM_ACK", ack), ("AUV_NAV", nav)):
            log.write_event(k, ch, msg.encode())
    log.close()


def test_the_thinned_log_keeps_each_channel_at_its_rate_and_its_last_message(tmp_path):
    from auvbus.eventlog import read_log
    src, dst = tmp_path / "bus.lcmlog", tmp_path / "bus.thin.lcmlog"
    _log(src, ticks=1001, period_us=10_000)  # 10 s at 100 Hz, t = 0 ... 10.00 s
    read, written = thin_log(src, dst, rate_hz=10.0)
    msgs = read_log(dst, ["SIM_CLOCK", "AUV_NAV", "SIM_ACK"])
    assert read == 3 * 1001 and not msgs.get("SIM_ACK")
    for ch in ("SIM_CLOCK", "AUV_NAV"):
        t = [m.utime for m in msgs[ch]]
        assert t == list(range(0, 10_000_001, 100_000))  # every 0.1 s of simulated time, the last tick too
    assert written == 2 * 101
    # a last message between two slots is kept as well
    _log(src, ticks=1006, period_us=10_000)
    thin_log(src, dst, rate_hz=10.0)
    assert read_log(dst, ["AUV_NAV"])["AUV_NAV"][-1].utime == 10_050_000


def test_auvsim_sweep_with_a_bad_file_exits_2_and_starts_nothing(tmp_path, capsys):
    """Through the command, in-process: the unit lane's guard fails the test if anything starts a
    process or opens a bus; no sweep folder is made."""
    from auvsim.cli import main
    runs = tmp_path / "runs"
    bad = _write(tmp_path, {"grid": {"autopilot.dofs.heave.kp": [60, "sixty"]}})
    assert main(["sweep", str(bad), "--runs-dir", str(runs)]) == 2
    err = capsys.readouterr().err
    assert f"{bad} (variant 1: autopilot.dofs.heave.kp=sixty) is invalid" in err, err
    assert "nothing was started" in err and not runs.exists()
    # a scenario given without --set is told what to do
    assert main(["sweep", str(BASE), "--runs-dir", str(runs)]) == 2
    assert "a scenario, not a sweep file" in capsys.readouterr().err and not runs.exists()
    # -j 0 is refused before anything starts
    good = _write(tmp_path, {"grid": {"duration_s": [1]}}, "good.yaml")
    assert main(["sweep", str(good), "--runs-dir", str(runs), "-j", "0"]) == 2
    assert "-j 0: expected at least 1" in capsys.readouterr().err and not runs.exists()
    assert main(["sweep", str(good), "--runs-dir", str(runs), "--timeout-s", "0"]) == 2
    assert "--timeout-s 0: expected" in capsys.readouterr().err and not runs.exists()


def test_keep_metrics_counts_the_thinned_logs_and_the_whole_logs_of_the_runs_going_at_once(tmp_path, monkeypatch):
    from auvsim import sweep
    from auvsim.batch.runner import check_all, size_problem
    from auvsim.schema import estimate_run
    plan = read_sweep(_write(tmp_path, {"grid": {"duration_s": [2]}, "replicates": {"count": 10, "seed": 1}}))
    checked = check_all(plan.variants, str(plan.path), tmp_path / "runs", quiet=True)
    one = estimate_run(checked[0][1]).log_bytes
    # room for 4 whole logs: 10 runs keeping all do not fit; keeping a 10 Hz log of a 100 Hz run
    # (a tenth) they keep 10 x 0.1 = 1 log, plus 2 whole logs while 2 run at once: 3 logs fit
    monkeypatch.setattr(sweep, "free_bytes_at", lambda folder: (int(one * 4), Path(folder)))
    problem = size_problem(checked, tmp_path / "runs", False, plan.spec.keep_options(), 2, str(plan.path))
    assert problem is not None and "10 runs keep bus logs" in problem, problem
    from auvsim.batch.spec import Keep
    assert checked[0][1].scenario.clock.control_period_s == 0.01
    assert size_problem(checked, tmp_path / "runs", False, Keep(what="metrics"), 2, str(plan.path)) is None
    # 4 at once: 1 + 4 whole logs do not fit in 4
    assert size_problem(checked, tmp_path / "runs", False, Keep(what="metrics"), 4, str(plan.path)) is not None


# ----------------------------------------------------------------------------- cases

@pytest.mark.parametrize("body, field, expected", [
    ({"cases": {"light": {"duration_s": 1}}}, "cases'", "expected a list of cases"),
    ({"cases": []}, "cases'", "at least one case"),
    ({"cases": [{}]}, "cases.0'", "expected a name or at least one dotted path"),
    ({"cases": ["duration_s=1"]}, "cases.0'", "expected a mapping of dotted scenario paths"),
    ({"cases": [{"name": "", "duration_s": 1}]}, "cases.0.name'", "a label of one line"),
    ({"cases": [{"name": 3, "duration_s": 1}]}, "cases.0.name'", "a label of one line"),
    ({"cases": [{"name": "a", "duration_s": 1}, {"name": "a", "duration_s": 2}]},
     "cases.1.name'", "'a' is also the name of case 0"),
    # 1 and 1.0 are the same duration: the same run twice
    ({"cases": [{"name": "a", "duration_s": 1}, {"name": "b", "duration_s": 1.0}]},
     "cases.1'", "sets the same values as case 0 (a)"),
    ({"cases": [{"duration s": 1}]}, "cases.0.duration s'", "expected a dotted scenario path"),
    ({"cases": [{"duration_s": None}]}, "cases.0.duration_s'", "expected a number, text, boolean or a list"),
    ({"cases": [{"autopilot": {"dofs": {}}}]}, "cases.0.autopilot'", "expected a number, text, boolean or a list"),
    ({"cases": [{"initial_state.position_ned_m": [0, 0, 1], "initial_state.position_ned_m.2": 2}]},
     "cases.0.initial_state.position_ned_m.2'", "overlaps initial_state.position_ned_m of the same case"),
    ({"cases": [{"duration_s": 1}], "grid": {"duration_s": [2]}}, "cases.0.duration_s'", "also grid.duration_s"),
    ({"cases": [{"initial_state.position_ned_m.2": 1.0}], "grid": {"initial_state.position_ned_m": [[0, 0, 2]]}},
     "grid.initial_state.position_ned_m.0'", "expected a number, text or boolean"),
    ({"cases": [{"initial_state.position_ned_m.2": 1.0}], "grid": {"initial_state": ["x"]}},
     "cases.0.initial_state.position_ned_m.2'", "overlaps grid.initial_state"),
    ({"cases": [{"duration_s": 1}], "samples": {"method": "random", "count": 2, "ranges": {"duration_s": [1, 2]}}},
     "cases.0.duration_s'", "also samples.ranges.duration_s"),
    ({"cases": [{"seed": 3}], "replicates": {"count": 2}}, "replicates", "one or the other"),
    ({"cases": [{"duration_s.x": 1}]}, "cases.0.duration_s.x", "'duration_s' is not a section"),
])
def test_a_bad_case_is_refused_naming_the_file_the_case_and_its_field(tmp_path, body, field, expected):
    path = _write(tmp_path, body)
    message = _error(path)
    assert message.startswith(f"{path}: ") and f"'{field}" in message and expected in message, message


CASES = [{"name": "neutral", "vehicle.overrides.net_buoyancy_n": 0.0},
         {"name": "buoyant, stiffer", "vehicle.overrides.net_buoyancy_n": 30.0, "autopilot.dofs.heave.kp": 40.0},
         {"vehicle.overrides.net_buoyancy_n": 10.0}]


def test_cases_are_crossed_with_the_grid_and_the_replicates_cases_outermost(tmp_path):
    plan = read_sweep(_write(tmp_path, {"cases": CASES, "grid": {"duration_s": [1, 2]},
                                        "replicates": {"count": 2, "seed": 4}}))
    assert len(plan.variants) == 3 * 2 * 2
    assert plan.parameters == ["case", "vehicle.overrides.net_buoyancy_n", "autopilot.dofs.heave.kp", "duration_s"]
    assert [v.case.index for v in plan.variants] == [0] * 4 + [1] * 4 + [2] * 4
    assert [v.values["duration_s"] for v in plan.variants[:4]] == [1, 1, 2, 2]
    assert [v.point for v in plan.variants] == [0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5]
    for v in plan.variants:
        case = CASES[v.case.index]
        assert v.data["vehicle"]["overrides"]["net_buoyancy_n"] == case["vehicle.overrides.net_buoyancy_n"]
        # the base's heave gain unless the case sets its own
        assert v.data["autopilot"]["dofs"]["heave"]["kp"] == case.get("autopilot.dofs.heave.kp", 37.33)
        assert v.data["duration_s"] == v.values["duration_s"] and v.data["seed"] == replicate_seed(4, v.replicate)
    # the table's first columns: the case's name (null unnamed) and every parameter (null where not set)
    first, unnamed = plan.variants[0], plan.variants[-1]
    assert first.columns(plan.parameters) == {"case": "neutral", "vehicle.overrides.net_buoyancy_n": 0.0,
                                              "autopilot.dofs.heave.kp": None, "duration_s": 1}
    assert unnamed.columns(plan.parameters)["case"] is None
    # a named case is described by its name; an error names its values too
    assert first.data["description"].endswith("[sweep: case 0 (neutral): duration_s=1 replicate=0 seed="
                                              f"{replicate_seed(4, 0)}]"), first.data["description"]
    assert unnamed.what().startswith("case 2: vehicle.overrides.net_buoyancy_n=10.0 duration_s=2")


def test_cases_alone_make_a_sweep_and_a_case_may_be_the_base_as_it_is(tmp_path):
    plan = read_sweep(_write(tmp_path, {"cases": [{"name": "as it is"},
                                                  {"name": "buoyant", "vehicle.overrides.net_buoyancy_n": 30.0},
                                                  {"name": "deeper", "initial_state.position_ned_m": [0.0, 0.0, 3.0]}]}))
    from auvsim.schema import standalone_mapping
    assert [v.case.name for v in plan.variants] == ["as it is", "buoyant", "deeper"]
    assert plan.variants[2].data["initial_state"]["position_ned_m"] == [0.0, 0.0, 3.0]  # a vector as a whole
    base = standalone_mapping(BASE)
    def inputs(data: dict) -> dict:
        return {k: v for k, v in data.items() if k not in ("name", "description")}
    assert plan.variants[0].values == {} and inputs(plan.variants[0].data) == inputs(base)
    assert plan.variants[1].data["vehicle"]["overrides"]["net_buoyancy_n"] == 30.0


def test_a_case_the_scenario_schema_refuses_is_named_by_its_number_name_and_values(tmp_path):
    from auvsim.batch.runner import check_all
    plan = read_sweep(_write(tmp_path, {"cases": [{"name": "fine", "autopilot.dofs.heave.kp": 30.0},
                                                  {"name": "typo", "autopilot.dofs.heave.kq": 30.0}]}))
    with pytest.raises(ScenarioError) as e:
        check_all(plan.variants, str(plan.path), tmp_path / "runs", quiet=True)
    message = str(e.value)
    assert f"{plan.path} (variant 1: case 1 (typo): autopilot.dofs.heave.kq=30.0) is invalid" in message, message
    assert "'autopilot.dofs.heave.kq'" in message and "unknown key" in message, message


def test_a_row_has_the_case_and_its_values_in_the_sweeps_columns():
    from auvsim.batch.results import sweep_row, summary
    plan_parameters = ["case", "a.x_m", "b.y_s"]
    from auvsim.batch.spec import Case, Variant
    one = Variant(0, 0, {"a.x_m": 1.0}, None, None, {}, case=Case(0, "first", {"a.x_m": 1.0}))
    two = Variant(1, 1, {"a.x_m": 2.0, "b.y_s": 3.0}, None, None, {}, case=Case(1, None, {"a.x_m": 2.0, "b.y_s": 3.0}))
    metrics = {"status": "ok", "energy_J": {"total": 5.0}, "reason": "completed"}
    rows = [sweep_row(v, metrics, [], False, {}, plan_parameters) for v in (one, two)]
    assert list(rows[0])[:6] == ["case", "a.x_m", "b.y_s", "variant", "point", "replicate"]
    assert (rows[0]["case"], rows[0]["b.y_s"], rows[1]["case"], rows[1]["b.y_s"]) == ("first", None, None, 3.0)
    assert [s["case"] for s in summary(rows, plan_parameters)] == ["first", None]


# The shipped case study 1 sweeps stand for the scenario files scenarios/cs1_*.yaml: the case with
# the name given runs the scenario file given (the same inputs; lockstep makes the same run of them).
CS1 = {"cs1_sway": {"50 mm pair, P = 70": "cs1_sway_50mm", "100 mm pair, P = 30": "cs1_sway_100mm"},
       "cs1_yaw": {"pair 0.5 m from the CG": "cs1_yaw_0p5m", "pair 1.0 m from the CG": "cs1_yaw_1p0m"}}


@pytest.mark.parametrize("sweep", sorted(CS1))
def test_case_study_1s_sweeps_give_the_inputs_of_its_scenario_files(tmp_path, sweep):
    from auvsim.schema import load_scenario
    plan = read_sweep(REPO / "sweeps" / f"{sweep}.yaml")
    assert [v.case.name for v in plan.variants] == list(CS1[sweep])

    def inputs(r) -> dict:
        scenario = r.scenario.model_dump(exclude={"name", "description", "vehicle"})
        return {"scenario": scenario, "vehicle": r.vehicle.model_dump(),
                "thrusters": [t.model_dump() for t in r.thrusters], "plant": r.plant_config()}

    for v in plan.variants:
        path = tmp_path / f"{v.data['name']}.yaml"
        path.write_text(yaml.safe_dump(v.data, sort_keys=False))
        scenario_file = REPO / "scenarios" / f"{CS1[sweep][v.case.name]}.yaml"
        assert inputs(load_scenario(path)) == inputs(load_scenario(scenario_file)), (v.case.name, scenario_file)
    # and the cases differ from each other (the comparison is not of one run with itself)
    a, b = (tmp_path / f"{v.data['name']}.yaml" for v in plan.variants)
    assert inputs(load_scenario(a)) != inputs(load_scenario(b))


def _fake_run(folder: Path, kp: float, duration_s: float) -> None:
    folder.mkdir(parents=True)
    (folder / "scenario.resolved.yaml").write_text(yaml.safe_dump(
        {"scenario": {"name": folder.name, "duration_s": duration_s, "autopilot": {"dofs": {"sway": {"kp": kp}}}},
         "vehicle": {"thrusters": {"sway_fore": {"model": "tsl_50mm" if kp > 0.5 else "tsl_100mm"}}}}))


def test_compare_labels_a_sweeps_cases_by_their_names_and_what_does_not_go_with_them(tmp_path):
    from auvsim.compare.runs import case_labels, label, load_runs, varying
    sweep = tmp_path / "sweep"
    rows = []
    for i, (case, kp, duration) in enumerate([("50 mm", 0.78, 10.0), ("50 mm", 0.78, 20.0),
                                              ("100 mm", 0.33, 10.0), ("100 mm", 0.33, 20.0)]):
        _fake_run(sweep / f"run-{i}", kp, duration)
        rows.append({"case": case, "variant": i, "run_dir": str(sweep / f"run-{i}")})
    (sweep / "sweep.json").write_text(json.dumps(rows))
    runs = load_runs([sweep])
    assert [r.case for r in runs] == ["50 mm", "50 mm", "100 mm", "100 mm"]
    params = varying(runs)
    # the gain and the model go with the case; the duration, a grid crossed with it, does not
    assert case_labels(runs, params) == {str(r.path): f"{r.case}, {label(r, ['duration_s'])}" for r in runs}
    assert case_labels(runs, params)[str(runs[1].path)] == "50 mm, duration 20 s"
    # the cases alone: their names
    alone = [r for r in runs if r.inputs["duration_s"] == 10.0]
    assert case_labels(alone, varying(alone)) == {str(alone[0].path): "50 mm", str(alone[1].path): "100 mm"}
    # a run folder given alone has no case
    (single,) = load_runs([sweep / "run-0"])
    assert single.case is None and case_labels([single], []) == {}


# ----------------------------------------------------------------------------- auvsim validate, the names

def _cli(*args) -> tuple[int, str, str]:
    """`auvsim ARGS` in this process (the unit lane's guard fails the test if it starts anything)."""
    import contextlib
    import io
    from auvsim.cli import main
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def test_sweep_files_scenarios_and_vehicles_are_told_apart_by_one_rule():
    from auvsim.batch.spec import is_sweep_mapping
    from auvsim.schema import read_yaml
    sweeps, scenarios = sorted((REPO / "sweeps").glob("*.yaml")), sorted((REPO / "scenarios").glob("*.yaml"))
    assert sweeps and scenarios
    assert all(is_sweep_mapping(read_yaml(p)) for p in sweeps)
    assert not any(is_sweep_mapping(read_yaml(p)) for p in scenarios + sorted((REPO / "vehicles").glob("*.yaml")))
    # a broken sweep file is still one: base: misspelt, or a scenario key in it
    assert is_sweep_mapping({"bsae": "x.yaml", "grid": {"seed": [1]}})
    assert is_sweep_mapping({"base": "x.yaml", "name": "x"})
    assert not is_sweep_mapping({"name": "x", "duration_s": 1.0, "timeout_s": 3})  # a scenario with a typo


def test_validate_checks_a_good_sweep_file_whole_and_says_how_many_variants(tmp_path):
    runs = tmp_path / "runs"
    # sweeps/cs3_buoyancy.yaml's grid: net buoyancy 0, 10, 20 and 30 N, four variants
    code, out, err = _cli("validate", REPO / "sweeps" / "cs3_buoyancy.yaml", "--runs-dir", runs)
    assert code == 0, err
    assert "sweeps/cs3_buoyancy.yaml: ok (sweep file: 4 variants of" in out and "field" not in err, (out, err)
    assert not runs.exists()


@pytest.mark.parametrize("body, expected", [
    ({"grid": {"seed": [1]}, "gird": {}}, "field 'gird': unknown key"),
    ({"grid": {"autopilot.dofs.heave.kp": [60, "sixty"]}}, "(variant 1: autopilot.dofs.heave.kp=sixty) is invalid"),
    # 25 h simulated: beyond the day a run may take without --long-run
    ({"grid": {"duration_s": [90000.0]}}, "without --long-run"),
])
def test_validate_refuses_a_bad_sweep_file_as_the_sweep_would(tmp_path, body, expected):
    runs = tmp_path / "runs"
    path = _write(tmp_path, body)
    code, out, err = _cli("validate", path, "--runs-dir", runs)
    assert code == 2 and expected in err and f"{path}: ok" not in out, (out, err)
    assert "field 'name': missing" not in err and "Traceback" not in err, err  # not read as a scenario
    assert not runs.exists()


def test_validate_long_run_lets_a_long_sweep_through_as_the_sweep_would(tmp_path):
    path = _write(tmp_path, {"grid": {"duration_s": [90000.0]}})
    code, out, err = _cli("validate", path, "--runs-dir", tmp_path / "runs", "--long-run")
    assert code == 0 and f"{path}: ok (sweep file: 1 variant of" in out, (out, err)


def test_variants_are_named_after_the_sweep_file(tmp_path):
    plan = read_sweep(REPO / "sweeps" / "cs3_buoyancy.yaml")
    # the file's grid is net buoyancy 0, 10, 20, 30 N: the 30 N run is the sweep's variant 3
    assert [v.data["name"] for v in plan.variants] == [f"cs3_buoyancy-{i:02d}" for i in range(4)]
    assert plan.variants[3].values == {"vehicle.overrides.net_buoyancy_n": 30.0}
    # a stem a run's name cannot carry (a space) is made one: letters, digits, '_', '.', '-'
    odd = read_sweep(_write(tmp_path, {"grid": {"seed": [1, 2]}}, "buoyancy sweep (2).yaml"))
    assert [v.data["name"] for v in odd.variants] == ["buoyancy_sweep_2_-00", "buoyancy_sweep_2_-01"]


def test_every_subcommand_says_what_it_does_in_its_help(capsys):
    """`auvsim CMD --help` of each subcommand has a description beyond its usage and options."""
    from auvsim.cli import main
    with pytest.raises(SystemExit):
        main(["--help"])
    commands = capsys.readouterr().out.split("{", 1)[1].split("}", 1)[0].split(",")
    assert "schema" in commands and "validate" in commands, commands
    for command in commands:
        with pytest.raises(SystemExit):
            main([command, "--help"])
        usage, rest = capsys.readouterr().out.split("\n\n", 1)
        assert not rest.lstrip().startswith(("positional arguments:", "options:")), (command, rest[:200])
