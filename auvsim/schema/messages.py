"""Error messages of a validation: one line per error naming the file, the field path and what was
expected; an unknown key with the closest allowed ones; an error in a value vehicle.overrides set
names the scenario file."""
from __future__ import annotations

import difflib
import re
import types
import typing
from pathlib import Path
from typing import Annotated, Optional

from pydantic import BaseModel, ValidationError

from auvsim.schema.base import FieldError
from auvsim.schema.scenario import Scenario
from auvsim.schema.vehicle import Thruster


def _allowed_keys(model: type[BaseModel], loc: tuple) -> Optional[list[str]]:
    """The keys a section at `loc` (field names, list indices, dict keys) inside `model` allows,
    or None if that place is not a section of fixed keys."""
    t: object = model
    for part in loc:
        while True:  # unwrap Optional[...], Annotated[...]
            origin = typing.get_origin(t)
            if origin is Annotated:
                t = typing.get_args(t)[0]
            elif origin in (typing.Union, types.UnionType):
                t = next((a for a in typing.get_args(t) if a is not type(None)), None)
            else:
                break
        if isinstance(t, type) and issubclass(t, BaseModel):
            if part not in t.model_fields:
                return None
            t = t.model_fields[part].annotation
        elif typing.get_origin(t) in (list, tuple) and isinstance(part, int):
            t = typing.get_args(t)[0]
        elif typing.get_origin(t) is dict:
            t = typing.get_args(t)[1]
        else:
            return None
    while typing.get_origin(t) in (Annotated, typing.Union, types.UnionType):
        t = next(a for a in typing.get_args(t) if a is not type(None))
    return list(t.model_fields) if isinstance(t, type) and issubclass(t, BaseModel) else None


def _unknown_key(key: object, allowed: Optional[list[str]]) -> str:
    """The message of an unknown key: the closest allowed keys, and all of them when few."""
    msg = "unknown key (not in the schema; check the spelling)"
    if not allowed:
        return msg
    close = difflib.get_close_matches(str(key), allowed, n=3, cutoff=0.6)
    if close:
        msg += "; did you mean " + " or ".join(f"'{k}'" for k in close) + "?"
    if len(allowed) <= 12:
        msg += f" (allowed here: {', '.join(allowed)})"
    return msg


def _in_overrides(overrides: dict, path: str) -> bool:
    """Whether a vehicle field path ("inertia_kgm2.yaw", "thrusters.aft.lag.type") is set by
    `vehicle.overrides`: its keys lead to it, or to a value that replaces the part holding it."""
    node: object = overrides
    for part in path.split("."):
        if not isinstance(node, dict):
            return True  # the overrides give a whole value (a list, a number) that holds this field
        if part not in node:
            return False
        node = node[part]
    return True


def _format(file: Path, error: ValidationError, prefix: str = "", model: type[BaseModel] | None = None,
            overrides: tuple[Path, dict] | None = None) -> str:
    """One line per error: file, field path, what was expected. A model validator's FieldError
    adds its field to the path; pydantic's "Value error, " prefix is dropped. With `overrides`
    (the scenario file and its vehicle.overrides), an error in a field the overrides set names the
    scenario file and the path vehicle.overrides.<field>, and the vehicle file they apply to."""
    lines = []
    for e in error.errors():
        loc = ".".join(str(p) for p in e["loc"] if p not in ("function-after",))
        cause = (e.get("ctx") or {}).get("error")
        msg = str(cause) if e["type"] in ("value_error", "assertion_error") and cause is not None else e["msg"]
        if isinstance(cause, FieldError):
            loc = ".".join(p for p in (loc, cause.path) if p)
        path = ".".join(p for p in (prefix, loc) if p)
        if not path:  # a check across sections that names its field first ("processes.tick_on: ...")
            named = re.match(r"([a-z_]+(?:\.[a-z0-9_]+)*)(:?) ", msg)
            if named and named.group(1).split(".")[0] in (model or Scenario).model_fields:
                path, msg = named.group(1), msg[named.end():] if named.group(2) else msg
            else:
                path = "(top level)"
        if e["type"] == "extra_forbidden":
            raw_loc = tuple(p for p in e["loc"] if p != "function-after")
            base = Thruster if prefix.startswith("thrusters.") else (model or Scenario)
            msg = _unknown_key(raw_loc[-1] if raw_loc else "", _allowed_keys(base, raw_loc[:-1]))
        elif e["type"] == "missing":
            msg = "missing required field"
        elif e["type"] == "finite_number":
            msg = "expected a finite number (.inf and .nan are not allowed)"
        got = f" (got {e['input']!r})" if e["type"] not in ("missing", "extra_forbidden") and \
            not isinstance(e.get("input"), dict) else ""
        if overrides is not None and overrides[1] and _in_overrides(overrides[1], path):
            lines.append(f"{overrides[0]}: field 'vehicle.overrides.{path}': {msg}{got} (merged over the vehicle "
                         f"file {file})")
        elif overrides is not None and overrides[1]:
            lines.append(f"{file} (with vehicle.overrides of {overrides[0]}): field '{path}': {msg}{got}")
        elif overrides is not None:
            lines.append(f"{file} (vehicle.file of {overrides[0]}): field '{path}': {msg}{got}")
        else:
            lines.append(f"{file}: field '{path}': {msg}{got}")
    return "\n".join(lines)
