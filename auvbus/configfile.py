"""A process's JSON config file, read key by key with clear errors. Pure (no LCM).

Every process reads one JSON file that `auvsim run` writes into the run folder (autopilot.json,
mission.json, ...); its config module (e.g. autopilot/config.py) says which keys it holds and in
which units. `ConfigFile` reads such a file (or a part of one) into typed values: a missing key, a
value of the wrong type or an unknown key is a `ConfigError` naming the file, the key's path and
what was expected. Numbers are taken as JSON gives them (a float as written, which is the exact
value the launcher wrote: Python writes the shortest text that reads back to the same float).
"""
from __future__ import annotations

import json
import math
from typing import Any, Optional, Sequence

_MISSING = object()


class ConfigError(ValueError):
    """A config file that cannot be read as its process expects: file, key and what was expected."""


class ConfigFile:
    """One JSON object of a config file: `path` names the file, `where` the object's key path."""

    def __init__(self, data: Any, path: str, where: str = "") -> None:
        self.path = str(path)
        self.where = where
        if not isinstance(data, dict):
            raise ConfigError(f"{self.path}: {where or 'the file'}: expected a JSON object, got {_kind(data)}")
        self.data = data
        self.used: set[str] = set()

    @classmethod
    def read(cls, path: str) -> "ConfigFile":
        try:
            with open(path) as f:
                data = json.load(f)
        except OSError as e:
            raise ConfigError(f"{path}: cannot read the config file: {e.strerror}") from None
        except ValueError as e:
            raise ConfigError(f"{path}: not JSON: {e}") from None
        return cls(data, path)

    # ------------------------------------------------------------------ access
    def key(self, name: str) -> str:
        return f"{self.where}.{name}" if self.where else name

    def error(self, name: str, expected: str, value: Any = _MISSING) -> ConfigError:
        got = "it is missing" if value is _MISSING else f"got {_kind(value)} {value!r}"
        return ConfigError(f"{self.path}: {self.key(name)}: expected {expected}, {got}")

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        self.used.add(name)
        if name in self.data:
            return self.data[name]
        if default is _MISSING:
            raise ConfigError(f"{self.path}: {self.key(name)}: the key is missing")
        return default

    def float(self, name: str, default: Any = _MISSING) -> float:
        """A finite number (an int is taken as the float of equal value)."""
        value = self.raw(name, default)
        if not _is_number(value) or not math.isfinite(value):
            raise self.error(name, "a finite number", value)
        return float(value)

    def optional_float(self, name: str) -> Optional[float]:
        """A finite number or null (absent = null)."""
        value = self.raw(name, None)
        return None if value is None else self.float(name)

    def int(self, name: str, default: Any = _MISSING) -> int:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, "an integer", value)
        return value

    def optional_int(self, name: str) -> Optional[int]:
        value = self.raw(name, None)
        return None if value is None else self.int(name)

    def bool(self, name: str, default: Any = _MISSING) -> bool:
        value = self.raw(name, default)
        if not isinstance(value, bool):
            raise self.error(name, "true or false", value)
        return value

    def str(self, name: str, choices: Optional[Sequence[str]] = None, default: Any = _MISSING) -> str:
        value = self.raw(name, default)
        if not isinstance(value, str) or (choices is not None and value not in choices):
            raise self.error(name, "a string" if choices is None else "one of " + ", ".join(map(repr, choices)),
                             value)
        return value

    def floats(self, name: str, n: Optional[int] = None, default: Any = _MISSING) -> tuple[float, ...]:
        """A list of finite numbers (of length n when given)."""
        value = self.raw(name, default)
        what = "a list of finite numbers" if n is None else f"a list of {n} finite numbers"
        if not isinstance(value, list) or (n is not None and len(value) != n) or \
                not all(_is_number(v) and math.isfinite(v) for v in value):
            raise self.error(name, what, value)
        return tuple(float(v) for v in value)

    def float_map(self, name: str, default: Any = _MISSING) -> dict[str, float]:
        """An object of finite numbers by name, in the file's order."""
        value = self.raw(name, default)
        if not isinstance(value, dict) or not all(_is_number(v) and math.isfinite(v) for v in value.values()):
            raise self.error(name, "an object of finite numbers by name", value)
        return {str(k): float(v) for k, v in value.items()}

    def strings(self, name: str) -> list[str]:
        value = self.raw(name)
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.error(name, "a list of strings", value)
        return list(value)

    def section(self, name: str) -> "ConfigFile":
        value = self.raw(name)
        if not isinstance(value, dict):
            raise self.error(name, "a JSON object", value)
        return ConfigFile(value, self.path, self.key(name))

    def optional_section(self, name: str) -> Optional["ConfigFile"]:
        return None if self.raw(name, None) is None else self.section(name)

    def sections(self, name: str) -> list["ConfigFile"]:
        """A list of JSON objects."""
        value = self.raw(name)
        if not isinstance(value, list):
            raise self.error(name, "a list of JSON objects", value)
        return [ConfigFile(v, self.path, f"{self.key(name)}[{i}]") for i, v in enumerate(value)]

    def done(self) -> None:
        """Refuses keys this object holds that were not read: a misspelt key is an error, not a default."""
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise ConfigError(f"{self.path}: {self.where or 'the file'}: unknown key(s) {', '.join(unknown)}")


def items(path: str, data: Any, where: str) -> list[ConfigFile]:
    """A top-level JSON list of objects (e.g. a schedule file) as ConfigFiles."""
    if not isinstance(data, list):
        raise ConfigError(f"{path}: {where}: expected a JSON list of objects, got {_kind(data)}")
    return [ConfigFile(v, path, f"{where}[{i}]") for i, v in enumerate(data)]


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _kind(value: Any) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null"}.get(
        type(value), "a number" if _is_number(value) else type(value).__name__)
