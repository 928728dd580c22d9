"""Each process's own config file (docs/layout.md, "How to add a process"): the launcher's
translators (auvsim/launcher/configs.py) turn a resolved scenario into the JSON a process's
config module reads without the scenario schema; the numbers survive the file exactly, the
units are converted once, and a bad file is refused naming the file, the key and what was
expected."""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

import autopilot.config
import mission_planner.config
import open_loop.config
import scripted_references.config
from auvbus.configfile import ConfigError, ConfigFile
from auvsim.launcher.configs import autopilot_json, mission_json, open_loop_json, references_json
from auvsim.schema import load_scenario

REPO = Path(__file__).resolve().parents[2]
SHIPPED = sorted((REPO / "scenarios").glob("*.yaml"))

READERS = {  # scenario section -> (translator, the process's reader)
    "autopilot": (autopilot_json, autopilot.config.autopilot_config),
    "mission": (mission_json, mission_planner.config.mission_config),
    "open_loop": (open_loop_json, lambda c: vars(open_loop.config.command_schedule(c))),
    "references": (references_json, scripted_references.config.reference_steps),
}


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_every_shipped_scenario_reaches_its_processes_through_the_file_unchanged(path):
    r = load_scenario(path)
    read = 0
    for section, (translate, reader) in READERS.items():
        if getattr(r.scenario, section) is None:
            continue
        data = translate(r)
        through_file = json.loads(json.dumps(data, indent=2))
        assert through_file == data  # every float as the launcher computed it
        assert repr(reader(ConfigFile(through_file, f"{section}.json"))) == repr(reader(ConfigFile(data, "x")))
        read += 1
    assert read >= 1


def test_the_references_heading_is_converted_once_as_the_publisher_did():
    r = load_scenario(REPO / "scenarios" / "closed_loop_yaw.yaml")
    steps = scripted_references.config.reference_steps(ConfigFile(references_json(r), "references.json"))
    assert [s.heading_rad for s in steps] == [math.radians(s.heading_deg) for s in r.scenario.references]
    assert any(s.heading_rad != 0.0 for s in steps)


def test_the_mission_angles_are_radians_and_points_on_the_seabed():
    r = load_scenario(REPO / "scenarios" / "poi_survey.yaml")
    cfg = mission_planner.config.mission_config(ConfigFile(mission_json(r), "mission.json"))
    m = r.scenario.mission
    assert cfg.tolerances.heading_rad == math.radians(m.tolerances.heading_deg)
    assert cfg.mapping.rectangle_heading_rad == math.radians(m.rectangle.heading_deg)
    assert all(t.position_ned_m[2] == r.scenario.environment.seabed_depth_m for t in cfg.hidden_targets)


def _autopilot_data() -> dict:
    return autopilot_json(load_scenario(REPO / "scenarios" / "closed_loop_sway.yaml"))


@pytest.mark.parametrize("change, message", [
    (lambda d: d.pop("nav_timeout_s"), "autopilot.json: nav_timeout_s: the key is missing"),
    (lambda d: d.update(nav_timeout_s="1"), "autopilot.json: nav_timeout_s: expected a finite number, got a string '1'"),
    (lambda d: d["dofs"]["sway"].update(kp=True), "autopilot.json: dofs.sway.kp: expected a finite number"),
    (lambda d: d["dofs"]["yaw"]["reference"].update(kind="third_order"),
     "dofs.yaw.reference.kind: expected one of 'second_order', 'first_order', 'step'"),
    (lambda d: d["dofs"]["heave"].update(kp_deg=1.0), "autopilot.json: dofs.heave: unknown key(s) kp_deg"),
    (lambda d: d.update(output="torque"), "output: expected one of 'force', 'command'"),
    (lambda d: d.update(thrusters={}), "thrusters: expected a list of thruster objects"),
])
def test_a_bad_config_file_names_the_file_the_key_and_what_was_expected(tmp_path, change, message):
    data = _autopilot_data()
    change(data)
    path = tmp_path / "autopilot.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ConfigError) as e:
        autopilot.config.read(str(path))
    assert str(e.value).startswith(str(tmp_path)) and message in str(e.value), str(e.value)


def test_a_file_that_is_not_json_or_not_there_is_refused_by_name(tmp_path):
    bad = tmp_path / "references.json"
    bad.write_text("[{")
    with pytest.raises(ConfigError, match="references.json: not JSON"):
        scripted_references.config.read(str(bad))
    with pytest.raises(ConfigError, match="missing.json: cannot read the config file"):
        open_loop.config.read(str(tmp_path / "missing.json"))
    bad.write_text("[]")
    with pytest.raises(ConfigError, match="references.json: the file: expected a JSON object, got a list"):
        scripted_references.config.read(str(bad))
