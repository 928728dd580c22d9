"""The scenario file reference (docs/scenario.md), generated from the models: every key of a
scenario file and of a vehicle file with its type, default and description (its unit and frame).
`scripts/make_scenario_docs.py` writes it and `auvsim schema --markdown` prints it; a test fails
when docs/scenario.md differs from what this module makes."""
from __future__ import annotations

import types
import typing
from typing import Annotated, Literal

import annotated_types
from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from auvsim.schema.loading import EXTENDS_KEY, MAX_EXTENDS
from auvsim.schema.scenario import Scenario
from auvsim.schema.vehicle import Vehicle
from auvsim.schema.yaml_files import MAX_ALIAS_NODES, MAX_FILE_BYTES, MAX_NESTING

INTRO = f"""\
# Scenario and vehicle files

<!-- Generated from the schema (auvsim/schema/) by scripts/make_scenario_docs.py: do not edit by
hand; run `.venv/bin/python scripts/make_scenario_docs.py` after changing a field. A test fails
when this file is out of date. -->

A run is described by a **scenario file** (`scenarios/*.yaml`), which names a **vehicle file**
(`vehicles/*.yaml`). Both are YAML; every key is listed below with its type, its default and what
it means. Units are SI and are carried in the key names (`_m`, `_s`, `_deg`, `_n`, `_kg_m3`);
positions and velocities in the world are in the NED frame (north, east, down; depth positive
down, origin at the simulation's origin on the surface), those of the vehicle in the body FRD
frame (x forward, y starboard, z down, origin at the centre of gravity). Unknown keys are errors,
and so are values of the wrong YAML type (a quoted number, `yes` for a boolean) and `.inf` /
`.nan`.

Check a file without running it: `auvsim validate FILE` (a scenario or a vehicle file). Every
error names the file, the field path and what was expected.

## In an editor

`auvsim schema > scenario.schema.json` writes the JSON Schema of scenario files and
`auvsim schema --vehicle > vehicle.schema.json` that of vehicle files; they carry the
descriptions below. An editor with the YAML language server (VS Code's YAML extension, Neovim's
yamlls, ...) then completes keys, shows these descriptions and marks unknown keys if the file's
first line names the schema:

```yaml
# yaml-language-server: $schema=../scenario.schema.json
```

(the path is relative to the YAML file; `vehicle.schema.json` for a vehicle file). The editor
checks types and ranges; `auvsim validate` also makes the checks across fields and files (the
vehicle's thrusters, a depth below the seabed, a speed beyond the vehicle's top speed).

## Variants: `{EXTENDS_KEY}:`

A scenario that differs from another in a few values states only those:

```yaml
extends: poi_survey.yaml        # relative to this file's folder
name: poi_survey_current
environment:
  current_ned_m_s: [0.0, 0.1, 0.0]
```

The base file is read first and this file's mapping is merged over it: **mappings merge key by
key** (here `environment` keeps the base's `seabed_depth_m`), while **any other value replaces
the base's whole**, a list included (a variant's `references` or `mission.pois` is the whole
list, not an addition to the base's). `null` removes an optional section (`mission: {{survey:
null}}`). A base may itself extend another, up to {MAX_EXTENDS} files in a chain; a chain that
comes back to one of its files is refused. `vehicle.file` is relative to the file that gives it.
Each file of a chain is read with the limits below, and an error names the file a value comes
from: `base.yaml: field 'autopilot.dofs.sway.kp' (extended by variant.yaml): ...` for an inherited
value, the variant itself for a value it sets. A run folder's `scenario.resolved.yaml` holds the
whole resolved scenario, whatever it extends.

## Limits of a file

A scenario or vehicle file is a regular file of at most {MAX_FILE_BYTES} bytes (1 MiB), UTF-8
text without NUL bytes or other control characters, with mappings and lists nested at most
{MAX_NESTING} levels deep, aliases adding at most {MAX_ALIAS_NODES} nodes, no key given twice in a
mapping and a mapping at the top level. A vehicle file must be named `*.yaml` or `*.yml`.
"""

_DOC_SECTIONS = ((Scenario, "Scenario file", "the keys of `scenarios/*.yaml`, from the top level down"),
                 (Vehicle, "Vehicle file", "the keys of `vehicles/*.yaml`; a scenario's `vehicle.overrides` "
                                           "takes the same keys (merged over the file: it may change a "
                                           "thruster, not add one)"))


def _unwrap(annotation):
    """(the type without Annotated and Optional, its constraints, whether None is allowed)."""
    constraints: list = []
    optional = False
    while True:
        origin = typing.get_origin(annotation)
        if origin is Annotated:
            args = typing.get_args(annotation)
            annotation = args[0]
            for meta in args[1:]:
                constraints += list(getattr(meta, "metadata", [])) if isinstance(meta, FieldInfo) else [meta]
        elif origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(annotation) if a is not type(None)]
            optional = optional or len(args) < len(typing.get_args(annotation))
            annotation = args[0]
        else:
            return annotation, constraints, optional


def _range(constraints: list) -> str:
    parts = []
    for c in constraints:
        for cls, attr, symbol in ((annotated_types.Gt, "gt", ">"), (annotated_types.Ge, "ge", ">="),
                                  (annotated_types.Lt, "lt", "<"), (annotated_types.Le, "le", "<=")):
            if isinstance(c, cls):
                parts.append(f"{symbol} {getattr(c, attr):g}")
        if isinstance(c, annotated_types.MinLen):
            parts.append(f"at least {c.min_length}")
    return ", ".join(parts)


def _type_name(annotation, constraints: list = ()) -> str:
    t, inner, _ = _unwrap(annotation)
    constraints = list(constraints) + inner
    origin = typing.get_origin(t)
    bounds = _range(constraints)
    if isinstance(t, type) and issubclass(t, BaseModel):
        return "mapping"
    if origin is Literal:
        return "one of " + ", ".join(f"`{a}`" for a in typing.get_args(t))
    if origin is tuple:
        args = typing.get_args(t)
        return f"[{len(args)} numbers]" if all(_unwrap(a)[0] in (int, float) for a in args) else "list"
    if origin is list:
        item = _type_name(typing.get_args(t)[0])
        return f"list of {item}" + (f" ({bounds})" if bounds else "")
    if origin is dict:
        return f"mapping of name to {_type_name(typing.get_args(t)[1])}"
    name = {float: "number", int: "integer", bool: "true / false", str: "text", dict: "mapping"}.get(t, str(t))
    return f"{name} {bounds}" if bounds else name


def _default(field: FieldInfo) -> str:
    if field.is_required():
        return "required"
    value = field.default
    if value is PydanticUndefined:
        return ""
    if value is None:
        return "none"
    if isinstance(value, BaseModel):
        return "(its defaults)"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, tuple):
        return "`[" + ", ".join(f"{v:g}" for v in value) + "]`"
    if isinstance(value, float):
        return f"`{value:g}`"
    if isinstance(value, (dict, list)) and not value:
        return "`{}`" if isinstance(value, dict) else "`[]`"
    return f"`{value}`"


def _models_in(annotation) -> list[type[BaseModel]]:
    t = _unwrap(annotation)[0]
    if isinstance(t, type) and issubclass(t, BaseModel):
        return [t]
    return [m for a in typing.get_args(t) for m in _models_in(a)]


def _sections(root: type[BaseModel], root_path: str) -> list[tuple[type[BaseModel], list[str]]]:
    """Each model under root, in the order first met depth-first, with the key paths it is at."""
    order: list[type[BaseModel]] = []
    paths: dict[type[BaseModel], list[str]] = {}

    def walk(model: type[BaseModel], path: str) -> None:
        if model not in paths:
            order.append(model)
            paths[model] = []
        paths[model].append(path)
        for name, field in model.model_fields.items():
            t = _unwrap(field.annotation)[0]
            origin = typing.get_origin(t)
            suffix = ".N" if origin in (list,) else ".NAME" if origin is dict else ""
            for sub in _models_in(field.annotation):
                walk(sub, f"{path}.{name}{suffix}" if path else f"{name}{suffix}")

    walk(root, root_path)
    return [(m, paths[m]) for m in order]


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _table(model: type[BaseModel]) -> list[str]:
    lines = ["| key | type | default | meaning |", "| --- | --- | --- | --- |"]
    for name, field in model.model_fields.items():
        lines.append(f"| `{name}` | {_cell(_type_name(field.annotation, field.metadata))} | "
                     f"{_cell(_default(field))} | {_cell(field.description or '')} |")
    return lines


def scenario_markdown() -> str:
    """docs/scenario.md: the scenario and vehicle file reference."""
    out = [INTRO]
    for root, title, what in _DOC_SECTIONS:
        out += [f"## {title}", "", f"All {what}.", ""]
        for model, paths in _sections(root, ""):
            shown = ", ".join(f"`{p}`" for p in paths) if paths != [""] else f"Top level of a {title.lower()}"
            out += [f"### {shown}", ""]
            doc = (model.__doc__ or "").strip()
            if doc and not doc.startswith(("!!! ", "Usage docs")) and model.__doc__ != BaseModel.__doc__:
                out += [" ".join(doc.split()), ""]
            out += _table(model) + [""]
    return "\n".join(out).rstrip() + "\n"
