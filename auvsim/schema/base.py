"""What every section of a scenario or vehicle file is built on: the strict base model (unknown
keys, non-finite numbers and silently coerced values are errors), fixed-length vectors, and the
errors a check raises."""
from __future__ import annotations

import types
import typing
from typing import Annotated

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, ValidationError, ValidationInfo, field_validator


def _numbers(n: int) -> BeforeValidator:
    """A list of exactly n numbers: a shorter or longer one says so (not 'field .2 missing')."""
    def check(v):
        if isinstance(v, (list, tuple)) and len(v) != n:
            raise ValueError(f"expected a list of {n} numbers, this one has {len(v)}")
        return v
    return BeforeValidator(check)


Vec3 = Annotated[tuple[float, float, float], _numbers(3)]
DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")


class FieldError(ValueError):
    """A check across fields of one section, raised by its model validator: `path` is the field
    it is about, relative to that section, so the error names it ("thrusters.aft.model")."""

    def __init__(self, path: str, message: str):
        super().__init__(message)
        self.path = path


def _coerced_scalar(value, annotation) -> tuple[str, str] | None:
    """(path below the field, what is wrong) for a `value` of a field of type `annotation` that
    pydantic's lax mode would silently convert: a quoted number ("60"), a boolean for a number,
    or anything but true/false for a boolean ("yes", 1). Looks into tuples, lists, dicts and
    optionals (the path then names the item: "2", "stern"); None when fine (the type's own
    validation does the rest)."""
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        return _coerced_scalar(value, typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        if value is None:
            return None
        problems = [_coerced_scalar(value, a) for a in typing.get_args(annotation) if a is not type(None)]
        return None if not problems or None in problems else problems[0]
    if annotation is bool:
        return None if isinstance(value, (bool, np.bool_)) else ("", f"expected true or false, not {value!r}")
    if annotation in (int, float):
        if isinstance(value, (bool, np.bool_)):
            return "", f"expected a number, not {str(value).lower()}"
        if isinstance(value, str):
            try:
                float(value)
            except ValueError:
                return "", f"expected a number, not the text {value!r}"
            return "", f"expected a number, not the text {value!r}: remove the quotes"
        return None
    args = typing.get_args(annotation)
    items = []
    if origin in (tuple, list) and isinstance(value, (list, tuple)) and args:
        items = [(str(i), item, args[0] if origin is list or args[-1] is Ellipsis else args[min(i, len(args) - 1)])
                 for i, item in enumerate(value)]
    elif origin is dict and isinstance(value, dict) and len(args) == 2:
        items = [(str(key), item, args[1]) for key, item in value.items()]
    for where, item, item_type in items:
        problem = _coerced_scalar(item, item_type)
        if problem:
            return ".".join(p for p in (where, problem[0]) if p), problem[1]
    return None


class Strict(BaseModel):
    """Base of every file section: unknown keys, non-finite numbers (.inf, .nan) and values of the
    wrong YAML type (a quoted number, "yes" for a boolean) are errors."""
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _no_coercion(cls, value, info: ValidationInfo):
        problem = _coerced_scalar(value, cls.model_fields[info.field_name].annotation)
        if problem:
            raise FieldError(*problem)
        return value



Vec2 = Annotated[tuple[float, float], _numbers(2)]


class ScenarioError(Exception):
    """Bad input: the message names the file, the field path and what was expected."""


class _PathError(Exception):
    def __init__(self, prefix: str, error: ValidationError):
        super().__init__(prefix)
        self.prefix = prefix
        self.error = error
