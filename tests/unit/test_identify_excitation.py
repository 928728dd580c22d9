"""The open-loop commander's pseudo-random excitation (open_loop.prbs): the schedule's core, its
config file and its scenario section, and the shipped identification scenarios."""
from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from open_loop.config import read
from open_loop.schedule import CommandSchedule, Prbs, ScheduleStep, prbs_steps

REPO = Path(__file__).resolve().parents[2]
LEVELS = (-0.8, -0.5, 0.5, 0.8)
PAIR = {"sway_fore": 1.0, "sway_aft": -1.0}


def _prbs(seed=1, start=10.0, end=40.0, bit=3.0) -> Prbs:
    return Prbs(start_s=start, end_s=end, bit_period_s=bit, seed=seed, levels=LEVELS, gains=PAIR)


def test_one_step_per_bit_then_back_to_zero():
    """30 s of 3 s bits: 10 drawn levels at 10, 13, ... 37 s, then 0 at 40 s; each thruster gets its gain
    times the level (the differential pair: equal and opposite)."""
    steps = prbs_steps(_prbs())
    assert [s.t_s for s in steps] == pytest.approx([10.0 + 3.0 * k for k in range(10)] + [40.0])
    for s in steps[:-1]:
        assert s.commands["sway_fore"] in LEVELS and s.commands["sway_aft"] == -s.commands["sway_fore"]
    assert steps[-1].commands == {"sway_fore": 0.0, "sway_aft": 0.0}


def test_the_seed_fixes_the_sequence():
    """Python's Mersenne Twister: the same seed draws the same levels (on every machine), another
    seed others; 40 draws from 4 levels take all of them."""
    a = [s.commands["sway_fore"] for s in prbs_steps(_prbs(seed=3, end=130.0))]
    b = [s.commands["sway_fore"] for s in prbs_steps(_prbs(seed=3, end=130.0))]
    c = [s.commands["sway_fore"] for s in prbs_steps(_prbs(seed=4, end=130.0))]
    assert a == b and a != c
    assert set(a[:-1]) == set(LEVELS)


def test_schedule_plays_the_prbs_over_its_steps():
    """Before the window the schedule's step holds, inside it the drawn level, after it 0; a thruster the
    sequence does not drive keeps the schedule's value throughout."""
    names = ["stern", "sway_fore", "sway_aft"]
    sched = CommandSchedule(names, [ScheduleStep(0.0, {"stern": 0.2, "sway_fore": 0.1, "sway_aft": 0.1})],
                            prbs=[_prbs()])
    steps = prbs_steps(_prbs())
    assert sched.commands_at(5.0) == [0.2, 0.1, 0.1]
    fore = steps[1].commands["sway_fore"]
    assert sched.commands_at(14.0) == [0.2, fore, -fore]
    assert sched.commands_at(45.0) == [0.2, 0.0, 0.0]


def test_config_file_reads_the_prbs(tmp_path):
    """open_loop.json's prbs key (what auvsim run writes) becomes the same schedule."""
    cfg = {"thrusters": ["sway_fore", "sway_aft"], "schedule": [{"t_s": 0.0, "commands": {"sway_fore": 0.0}}],
           "stop_commands_after_s": None,
           "prbs": [{"start_s": 10.0, "end_s": 40.0, "bit_period_s": 3.0, "seed": 1, "levels": list(LEVELS),
                     "gains": PAIR}]}
    path = tmp_path / "open_loop.json"
    path.write_text(json.dumps(cfg))
    sched = read(str(path))
    want = CommandSchedule(["sway_fore", "sway_aft"], [ScheduleStep(0.0, {"sway_fore": 0.0})], prbs=[_prbs()])
    for t in (5.0, 11.0, 20.0, 38.0, 41.0):
        assert sched.commands_at(t) == want.commands_at(t)
    cfg["prbs"][0]["seeds"] = 2
    path.write_text(json.dumps(cfg))
    from auvbus.configfile import ConfigError
    with pytest.raises(ConfigError, match="seeds"):
        read(str(path))


def _scenario(tmp_path, prbs: dict) -> Path:
    spec = {"name": "p", "duration_s": 60, "vehicle": {"file": str(REPO / "vehicles" / "gavia_tested.yaml")},
            "processes": {"commander": "open_loop"},
            "open_loop": {"schedule": [{"t_s": 0, "commands": {"sway_fore": 0.0}}], "prbs": [prbs]}}
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


GOOD = {"start_s": 2, "end_s": 50, "bit_period_s": 4, "seed": 1, "levels": [-0.5, 0.5],
        "gains": {"sway_fore": 1, "sway_aft": 1}}


@pytest.mark.parametrize("change, field, words", [
    ({"end_s": 1}, "open_loop.prbs.0.end_s", "after start_s"),
    ({"levels": [0.5, 0.5]}, "open_loop.prbs.0.levels", "two different levels"),
    ({"levels": [0.5, 1.5]}, "open_loop.prbs.0.levels.1", "1"),
    ({"gains": {"sway_middle": 1}}, "open_loop.prbs.0.gains.sway_middle", "unknown thruster"),
])
def test_bad_prbs_is_refused_naming_the_field(tmp_path, change, field, words):
    from auvsim.schema import ScenarioError, load_scenario
    with pytest.raises(ScenarioError) as e:
        load_scenario(_scenario(tmp_path, {**GOOD, **change}))
    assert field in str(e.value) and words in str(e.value)


def test_good_prbs_reaches_the_commander_config(tmp_path):
    from auvsim.launcher.configs import open_loop_json
    from auvsim.schema import load_scenario
    cfg = open_loop_json(load_scenario(_scenario(tmp_path, GOOD)))
    assert cfg["prbs"] == [{**GOOD, "start_s": 2.0, "end_s": 50.0, "bit_period_s": 4.0, "levels": [-0.5, 0.5],
                            "gains": {"sway_fore": 1.0, "sway_aft": 1.0}}]


SHIPPED = sorted(p.stem for p in (REPO / "scenarios").glob("identify_*.yaml"))


def test_one_identification_scenario_per_dof_and_vehicle():
    assert SHIPPED == sorted(f"identify_{d}_{v}" for d in ("surge", "sway", "heave", "yaw")
                             for v in ("gavia", "case_study"))


@pytest.mark.parametrize("name", SHIPPED)
def test_identification_scenarios_step_both_ways_in_several_sizes(name):
    """Thesis tables 4.1-4.3 step one way; these step both ways, at three sizes or more each way, and
    end with a PRBS of the same thrusters: what separates linear from quadratic damping."""
    from auvsim.schema import load_scenario
    r = load_scenario(REPO / "scenarios" / f"{name}.yaml")
    ol = r.scenario.open_loop
    (prbs,) = ol.prbs
    lead = next(iter(prbs.gains))
    levels = {st.commands[lead] for st in ol.schedule}
    assert len({c for c in levels if c > 0}) >= 3 and len({c for c in levels if c < 0}) >= 2
    assert len({c for c in prbs.levels if c > 0}) >= 2 and len({c for c in prbs.levels if c < 0}) >= 2
    assert set(prbs.gains) == set(ol.schedule[-1].commands)
