"""Scenario overlays (`extends:`): every shipped scenario resolves to what it resolved to before the
variants were rewritten as overlays of their base files.

tests/data/resolved_scenarios.json was made once, from the full scenario files as they were before
the conversion (each scenario's model_dump, its vehicle's and its merged thrusters', the vehicle
file it names). It is the proof of the conversion, not a golden output of the code: a change to
the schema that changes a resolved value (a new default) changes it on purpose, with the files.
"""
import json
from pathlib import Path

import pytest

from auvsim.schema import load_scenario

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = json.loads((ROOT / "tests" / "data" / "resolved_scenarios.json").read_text())["scenarios"]


def _resolved(name: str) -> dict:
    r = load_scenario(ROOT / "scenarios" / name)
    return json.loads(json.dumps({
        "vehicle_path": str(Path(r.vehicle_path).resolve().relative_to(ROOT)),
        "scenario": r.scenario.model_dump(mode="json"),
        "vehicle": r.vehicle.model_dump(mode="json"),
        "thrusters": [t.model_dump(mode="json") for t in r.thrusters],
    }))


def test_reference_lists_every_shipped_scenario():
    assert sorted(REFERENCE) == sorted(p.name for p in (ROOT / "scenarios").glob("*.yaml"))


@pytest.mark.parametrize("name", sorted(REFERENCE))
def test_shipped_scenario_resolves_as_before(name):
    assert _resolved(name) == REFERENCE[name]


# ------------------------------------------------------------------------------ extends: itself

from auvsim.schema import MAX_EXTENDS, MAX_FILE_BYTES, ScenarioError, json_schema  # noqa: E402

BASE = f"""\
name: base
duration_s: 10
vehicle: {{file: {ROOT / 'vehicles' / 'gavia_tested.yaml'}}}
processes: {{commander: autopilot, references: scripted_references}}
sensors:
  position: {{delay_s: 0.25, resolution_m: 0.1}}
autopilot:
  dofs:
    sway: {{kp: 30.0, kd: 60.0}}
references:
  - {{t_s: 0.0, mode: hold_pose, pose_ned_m: [0.0, 0.0, 1.0]}}
  - {{t_s: 2.0, mode: hold_pose, pose_ned_m: [0.0, 1.0, 1.0]}}
"""


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_a_variant_merges_mappings_and_replaces_lists(tmp_path):
    _write(tmp_path, "base.yaml", BASE)
    variant = _write(tmp_path, "variant.yaml", "extends: base.yaml\nname: variant\n"
                     "sensors: {position: {delay_s: 0.5}}\n"
                     "references:\n  - {t_s: 0.0, mode: hold_pose, pose_ned_m: [0.0, 2.0, 1.0]}\n")
    s = load_scenario(variant).scenario
    assert s.name == "variant" and s.duration_s == 10.0
    assert s.sensors.position.delay_s == 0.5 and s.sensors.position.resolution_m == 0.1  # merged key by key
    assert s.autopilot.dofs.sway.kp == 30.0                                               # inherited
    assert [r.pose_ned_m for r in s.references] == [(0.0, 2.0, 1.0)]                      # the list replaced whole


def test_a_chain_of_variants_resolves_base_first(tmp_path):
    _write(tmp_path, "base.yaml", BASE)
    _write(tmp_path, "mid/mid.yaml", "extends: ../base.yaml\nname: mid\nautopilot: {dofs: {sway: {kp: 40.0}}}\n")
    top = _write(tmp_path, "top.yaml", "extends: mid/mid.yaml\nname: top\nautopilot: {dofs: {sway: {kd: 80.0}}}\n")
    s = load_scenario(top).scenario
    assert (s.name, s.autopilot.dofs.sway.kp, s.autopilot.dofs.sway.kd) == ("top", 40.0, 80.0)


def test_a_cycle_is_refused_naming_the_chain(tmp_path):
    _write(tmp_path, "a.yaml", "extends: b.yaml\nname: a\n")
    _write(tmp_path, "b.yaml", "extends: a.yaml\nname: b\n")
    with pytest.raises(ScenarioError) as e:
        load_scenario(tmp_path / "a.yaml")
    assert f"{tmp_path / 'b.yaml'}: field 'extends': 'a.yaml'" in str(e.value)
    assert "already in the chain" in str(e.value)
    _write(tmp_path, "self.yaml", "extends: self.yaml\nname: s\n")
    with pytest.raises(ScenarioError, match="field 'extends'.*already in the chain"):
        load_scenario(tmp_path / "self.yaml")


def test_a_chain_deeper_than_the_limit_is_refused(tmp_path):
    _write(tmp_path, "f0.yaml", BASE)
    for i in range(1, MAX_EXTENDS + 1):
        _write(tmp_path, f"f{i}.yaml", f"extends: f{i - 1}.yaml\nname: f{i}\n")
    load_scenario(tmp_path / f"f{MAX_EXTENDS - 1}.yaml")  # MAX_EXTENDS files: fine
    with pytest.raises(ScenarioError, match=f"more than {MAX_EXTENDS} files"):
        load_scenario(tmp_path / f"f{MAX_EXTENDS}.yaml")


@pytest.mark.parametrize("value, expected", [
    ("missing.yaml", "missing.yaml'.*cannot read: No such file"),
    ("base.txt", "expected the path of the scenario file this one varies"),
    ("[base.yaml]", "expected the path of the scenario file this one varies"),
])
def test_a_bad_extends_names_the_field(tmp_path, value, expected):
    _write(tmp_path, "base.txt", BASE)
    variant = _write(tmp_path, "variant.yaml", f"extends: {value}\nname: v\n")
    with pytest.raises(ScenarioError, match=f"^{variant}: field 'extends': .*{expected}"):
        load_scenario(variant)


def test_a_vehicle_file_is_no_base(tmp_path):
    variant = _write(tmp_path, "variant.yaml", f"extends: {ROOT / 'vehicles' / 'gavia_tested.yaml'}\nname: v\n")
    with pytest.raises(ScenarioError, match="is a vehicle file, not a scenario"):
        load_scenario(variant)


@pytest.mark.parametrize("text, expected", [
    (BASE + "name: twice\n", "key 'name' is given twice"),
    (BASE.replace("name: base", "name: ba\x00se"), "NUL"),
    ("a: &a [1, 2]\n" + "".join(f"b{i}: &b{i} [*{'a' if i == 0 else f'b{i - 1}'}, *{'a' if i == 0 else f'b{i - 1}'}]\n"
                                for i in range(20)), "aliases expand to more than"),
    ("a: " + "[" * 60 + "]" * 60 + "\n", "nested deeper than"),
    ("#" * (MAX_FILE_BYTES + 1), "is more than the 1 MiB"),
])
def test_each_file_of_a_chain_is_read_within_the_limits(tmp_path, text, expected):
    _write(tmp_path, "base.yaml", text)
    variant = _write(tmp_path, "variant.yaml", "extends: base.yaml\nname: v\n")
    with pytest.raises(ScenarioError, match=f"^{variant}: field 'extends': 'base.yaml' .*{expected}"):
        load_scenario(variant)


def test_an_error_names_the_file_a_value_comes_from(tmp_path):
    _write(tmp_path, "base.yaml", BASE.replace("kp: 30.0", "kp: -1.0"))
    variant = _write(tmp_path, "variant.yaml", "extends: base.yaml\nname: v\nsensors: {position: {delay_s: -2}}\n")
    with pytest.raises(ScenarioError) as e:
        load_scenario(variant)
    lines = str(e.value).splitlines()
    assert any(line.startswith(f"{tmp_path / 'base.yaml'}: field 'autopilot.dofs.sway.kp' (extended by {variant}): ")
               for line in lines), lines
    assert any(line.startswith(f"{variant}: field 'sensors.position.delay_s': ") for line in lines), lines


def test_a_check_after_validation_names_the_base_for_an_inherited_value(tmp_path):
    # the hull check runs on the resolved scenario: its field is the base's
    _write(tmp_path, "base.yaml", BASE + "initial_state: {position_ned_m: [0.0, 0.0, -5.0]}\n")
    variant = _write(tmp_path, "variant.yaml", "extends: base.yaml\nname: v\n")
    with pytest.raises(ScenarioError, match=rf"^{tmp_path / 'base.yaml'}: field 'initial_state.position_ned_m' "
                                            rf"\(extended by {variant}\): at depth -5 m"):
        load_scenario(variant)


def test_an_inherited_vehicle_file_is_found_from_the_base_s_folder(tmp_path):
    _write(tmp_path, "vehicles/v.yaml", (ROOT / "vehicles" / "gavia_tested.yaml").read_text())
    _write(tmp_path, "base/base.yaml", BASE.replace(str(ROOT / "vehicles" / "gavia_tested.yaml"), "../vehicles/v.yaml"))
    variant = _write(tmp_path, "variant.yaml", "extends: base/base.yaml\nname: v\n")
    assert load_scenario(variant).vehicle_path == tmp_path / "base" / "../vehicles/v.yaml"


def test_the_json_schema_takes_extends_and_asks_a_variant_for_nothing():
    schema = json_schema()
    assert "extends" in schema["properties"] and "required" not in schema
    assert schema["if"] == {"not": {"required": ["extends"]}}
    assert set(schema["then"]["required"]) == {"name", "duration_s", "vehicle"}
