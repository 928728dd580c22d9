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
