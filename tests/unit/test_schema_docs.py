"""docs/scenario.md is generated from the schema: it must be what auvsim/schema/docs.py makes now,
and name every key of the scenario and vehicle files with a description."""
from pathlib import Path

from auvsim.schema import Scenario, Vehicle, json_schema
from auvsim.schema.docs import _sections, scenario_markdown

ROOT = Path(__file__).resolve().parents[2]


def test_docs_scenario_md_is_up_to_date():
    assert (ROOT / "docs" / "scenario.md").read_text() == scenario_markdown(), \
        "docs/scenario.md is out of date: run .venv/bin/python scripts/make_scenario_docs.py"


def test_every_key_is_documented_with_a_description():
    text = scenario_markdown()
    for root in (Scenario, Vehicle):
        for model, _ in _sections(root, ""):
            for name, field in model.model_fields.items():
                assert field.description, f"{model.__name__}.{name} has no description"
                assert f"| `{name}` |" in text


def test_the_json_schema_carries_the_descriptions():
    for schema in (json_schema(), Vehicle.model_json_schema()):
        for name, definition in [("top", schema)] + list(schema.get("$defs", {}).items()):
            for key, prop in definition.get("properties", {}).items():
                assert prop.get("description"), f"{name}.{key}"


def test_auvsim_schema_markdown_prints_the_reference(capsys):
    from auvsim.cli import main
    assert main(["schema", "--markdown"]) == 0
    assert capsys.readouterr().out == scenario_markdown()
