"""Loading a scenario: the file, the vehicle file it names (a path, or a shipped vehicle's name),
its vehicle.overrides, validation and the feasibility checks; a vehicle file alone; the JSON
Schema for editors."""
from __future__ import annotations

import difflib
import os
import stat
from pathlib import Path
from typing import Optional

from pydantic import ValidationError

from auvsim.schema.base import ScenarioError, _PathError
from auvsim.schema.feasibility import _check_actuated, _check_hull_placement, _check_speeds
from auvsim.schema.messages import _format, _in_overrides
from auvsim.schema.scenario import ResolvedScenario, Scenario
from auvsim.schema.vehicle import Thruster, Vehicle
from auvsim.schema.yaml_files import _file_kind, _parse_yaml, _Refused, deep_merge, read_yaml


# Shipped vehicle files: `vehicle.file` may name one without a path (see vehicle_candidates).
SHIPPED_VEHICLES_DIR = Path(__file__).resolve().parents[2] / "vehicles"
VEHICLE_SUFFIXES = (".yaml", ".yml")


def shipped_vehicles() -> list[str]:
    """The names of the shipped vehicle files (vehicles/*.yaml without the suffix)."""
    return sorted(p.stem for p in SHIPPED_VEHICLES_DIR.glob("*.yaml"))


def vehicle_candidates(scenario_path: Path, value: str) -> list[Path]:
    """Where `vehicle.file: value` of the scenario at scenario_path is looked for, in order. A path
    (with a '/') is taken relative to the scenario file's folder (absolute as given): one place.
    A bare name is looked for next to the scenario first, then among the shipped vehicles
    (vehicles/), with '.yaml' added unless it ends in .yaml or .yml: `gavia_tested` and
    `gavia_tested.yaml` name vehicles/gavia_tested.yaml wherever the scenario is."""
    if "/" in value:
        return [scenario_path.parent / value]
    name = value if value.endswith(VEHICLE_SUFFIXES) else value + ".yaml"
    return [scenario_path.parent / name, SHIPPED_VEHICLES_DIR / name]


def find_vehicle_file(scenario_path: Path, value: str) -> Optional[Path]:
    """The first of vehicle_candidates that exists (None if none does): what load_scenario reads."""
    return next((p for p in vehicle_candidates(scenario_path, value) if os.path.lexists(p)), None)


def _read_vehicle_file(path: Path, value: str, relative_to: Optional[Path] = None) -> tuple[Path, dict]:
    """(the vehicle file a scenario names, its mapping); ScenarioError naming the scenario, the field
    vehicle.file, the value and the resolved path. The file must exist, be a regular file (a FIFO
    would block the read, a device is no file) and be named *.yaml or *.yml (so that no path, a
    typo or a hostile scenario's, makes a run as root read a system file such as /etc/shadow): all
    checked by stat and name before the file is opened. `relative_to`: the scenario file whose folder
    a relative value is taken in (default `path`; a base file for an inherited vehicle.file)."""
    candidates = vehicle_candidates(relative_to or path, value)
    found = find_vehicle_file(relative_to or path, value)
    field = f"{path}: field 'vehicle.file': '{value}'"
    if found is None:
        if len(candidates) == 1:
            where = str(candidates[0].resolve())
        else:
            where = "looked for as " + ", then ".join(str(c) for c in candidates)
        names = shipped_vehicles()
        close = difflib.get_close_matches(Path(value).stem, names, n=1, cutoff=0.6)
        mean = f"; did you mean '{close[0]}'?" if close else ""
        example = "gavia_tested" if "gavia_tested" in names else (names[0] if names else "NAME")
        raise ScenarioError(f"{field} ({where}): no such file{mean}; expected a vehicle file: a path relative to "
                            f"the scenario file's folder, or the name of a shipped vehicle; the shipped vehicles "
                            f"({SHIPPED_VEHICLES_DIR}): {', '.join(names)} (name one without a path, e.g. "
                            f"vehicle.file: {example})")
    field = f"{field} ({found.resolve()})"
    try:
        mode = os.stat(found).st_mode
    except OSError as e:  # a dangling symlink, a folder on the way not searchable
        raise ScenarioError(f"{field}: cannot read: {e.strerror}") from None
    if stat.S_ISDIR(mode):
        raise ScenarioError(f"{field}: is a folder, not a vehicle file (expected one like vehicles/*.yaml)")
    if not stat.S_ISREG(mode):
        raise ScenarioError(f"{field}: is {_file_kind(mode)}, not a regular file: expected a vehicle file "
                            f"(vehicles/*.yaml)")
    if not found.name.endswith(VEHICLE_SUFFIXES):
        raise ScenarioError(f"{field}: not a vehicle file: expected a file named *.yaml or *.yml (like "
                            f"vehicles/*.yaml); the file was not read")
    try:
        data = _parse_yaml(found)
    except _Refused as e:
        raise ScenarioError(f"{field}: {e.message}") from None
    if not _vehicle_keys(data):
        raise ScenarioError(f"{field}: is a scenario, not a vehicle file (expected one like vehicles/*.yaml: hull, "
                            f"mass_kg, thrusters, ...)")
    return found, data


# A scenario may be a variant of another: `extends: base.yaml` (a path relative to the variant's
# folder) takes the base file's mapping and deep-merges the variant's over it: mappings merge key by
# key, any other value (a number, a text, a list) replaces the base's whole. A base may extend
# another; a chain is at most MAX_EXTENDS files deep and may not come back to a file of its own.
# Each file of a chain is read with the limits of read_yaml (size, nesting, aliases, NUL bytes).
EXTENDS_KEY = "extends"
MAX_EXTENDS = 8


class ScenarioChain:
    """A scenario file and the files it extends: `files` from the base to the file loaded, each with
    its own mapping (without `extends:`); `merged` the mapping they make together."""

    def __init__(self, files: list[tuple[Path, dict]]):
        self.files = files
        self.path = files[-1][0]
        merged: dict = {}
        for _, data in files:
            merged = deep_merge(merged, data)
        self.merged = merged

    def origin(self, field: str) -> Path:
        """The file that gives the value of a field path ("mission.camera.depth_m", "references.2.t_s"):
        the last of the chain that sets it (or a list or value holding it); the file loaded for a field
        no file sets (a default, a missing field)."""
        for file, data in reversed(self.files):
            if _in_overrides(data, field):
                return file
        return self.path

    def attribute(self, message: str) -> str:
        """A message's lines of the form "<file loaded>: field 'x': ..." name instead the file the
        value of x comes from, when that is a base file ("<base>: field 'x' (extended by <file>): ...")."""
        if len(self.files) == 1:
            return message
        prefix = f"{self.path}: field '"
        lines = []
        for line in message.split("\n"):
            if line.startswith(prefix):
                field = line[len(prefix):].split("'", 1)[0]
                origin = self.origin(field)
                if origin != self.path:
                    line = f"{origin}: field '{field}' (extended by {self.path})" + line[len(prefix) + len(field) + 1:]
            lines.append(line)
        return "\n".join(lines)


def read_scenario_chain(path: str | Path) -> ScenarioChain:
    """A scenario file and the chain of files it `extends:`; ScenarioError naming the file and the
    field 'extends' for a base that is missing, not a *.yaml or *.yml file, a vehicle file, a file
    already in the chain (a cycle) or one more than MAX_EXTENDS files deep."""
    path = Path(path)
    files: list[tuple[Path, dict]] = []
    seen: list[Path] = []
    current, data = path, read_yaml(path)
    while True:
        data = dict(data)
        value = data.pop(EXTENDS_KEY, None)
        files.append((current, data))
        seen.append(current.resolve())
        if value is None:
            break
        field = f"{current}: field '{EXTENDS_KEY}'"
        if not isinstance(value, str) or not value.endswith(VEHICLE_SUFFIXES):
            raise ScenarioError(f"{field}: expected the path of the scenario file this one varies (*.yaml or "
                                f"*.yml, relative to this file's folder), not {value!r}")
        base = current.parent / value
        if base.resolve() in seen:
            cycle = " -> ".join(str(f) for f, _ in files) + f" -> {base}"
            raise ScenarioError(f"{field}: '{value}' ({base}) is already in the chain of files it extends "
                                f"({cycle}): a file may not extend itself, directly or through others")
        if len(files) >= MAX_EXTENDS:
            raise ScenarioError(f"{field}: '{value}' would make a chain of more than {MAX_EXTENDS} files "
                                f"({' -> '.join(str(f) for f, _ in files)} -> {base}): expected at most "
                                f"{MAX_EXTENDS}")
        try:
            data = _parse_yaml(base)
        except _Refused as e:
            raise ScenarioError(f"{field}: '{value}' ({base}): {e.message}") from None
        if _vehicle_keys(data):
            raise ScenarioError(f"{field}: '{value}' ({base}) is a vehicle file, not a scenario: 'extends' names "
                                f"the scenario this one varies (a vehicle goes in vehicle.file)")
        current = base
    files.reverse()
    return ScenarioChain(files)


def standalone_mapping(path: str | Path) -> dict:
    """A scenario file as one mapping that stands on its own, wherever it is written: the files it
    extends merged in (as the loader merges them) and vehicle.file made an absolute path, found from
    the folder of the file that names it (a shipped vehicle's bare name too). For variants written
    elsewhere: sweeps, tests."""
    chain = read_scenario_chain(path)
    data = chain.merged
    vehicle = data.get("vehicle")
    if isinstance(vehicle, dict) and isinstance(vehicle.get("file"), str):
        named_in = chain.origin("vehicle.file")  # a base file's folder for an inherited vehicle.file
        found = find_vehicle_file(named_in, vehicle["file"])
        vehicle["file"] = str((found or named_in.parent / vehicle["file"]).resolve())
    return data


def load_scenario(path: str | Path) -> ResolvedScenario:
    """Reads and validates a scenario (with the files it extends) and its vehicle; raises
    ScenarioError on any bad input, naming the file each wrong value comes from."""
    chain = read_scenario_chain(path)
    try:
        return _load_resolved(chain)
    except ScenarioError as e:
        raise ScenarioError(chain.attribute(str(e))) from None


def _load_resolved(chain: ScenarioChain) -> ResolvedScenario:
    path, raw = chain.path, chain.merged
    try:
        scenario = Scenario.model_validate(raw)
    except ValidationError as e:
        raise ScenarioError(_format(path, e)) from None

    # vehicle.file is relative to the file that names it (a base file for an inherited one)
    vehicle_path, vfile = _read_vehicle_file(path, scenario.vehicle.file, chain.origin("vehicle.file"))
    over, known = scenario.vehicle.overrides.get("thrusters"), vfile.get("thrusters")
    if isinstance(over, dict) and isinstance(known, dict):
        for name in over:
            if name not in known:  # the overrides change the vehicle's thrusters, they do not add any
                raise ScenarioError(f"{path}: field 'vehicle.overrides.thrusters.{name}': unknown thruster; the "
                                    f"vehicle ({vehicle_path}) has {', '.join(map(str, known))}")
    vraw = deep_merge(vfile, scenario.vehicle.overrides)
    over = (path, scenario.vehicle.overrides)
    try:
        vehicle = Vehicle.model_validate(vraw, context={
            "water_density_kg_m3": scenario.environment.water_density_kg_m3,
            "gravity_m_s2": scenario.environment.gravity_m_s2})
        thrusters = vehicle.resolved_thrusters()
    except ValidationError as e:
        raise ScenarioError(_format(vehicle_path, e, model=Vehicle, overrides=over)) from None
    except _PathError as e:
        raise ScenarioError(_format(vehicle_path, e.error, e.prefix, overrides=over)) from None

    if scenario.autopilot is not None:
        _check_actuated(path, vehicle_path, scenario.autopilot, thrusters)
    _check_hull_placement(path, scenario, vehicle)
    _check_speeds(path, scenario, vehicle, thrusters)
    names = {t.name for t in thrusters}
    if scenario.open_loop is not None:
        for i, step in enumerate(scenario.open_loop.schedule):
            for n in step.commands:
                if n not in names:
                    raise ScenarioError(f"{path}: field 'open_loop.schedule.{i}.commands.{n}': unknown thruster; "
                                        f"expected one of {', '.join(sorted(names))}")
        for i, prbs in enumerate(scenario.open_loop.prbs):
            for n in prbs.gains:
                if n not in names:
                    raise ScenarioError(f"{path}: field 'open_loop.prbs.{i}.gains.{n}': unknown thruster; "
                                        f"expected one of {', '.join(sorted(names))}")
    return ResolvedScenario(path=path, scenario=scenario, vehicle_path=vehicle_path, vehicle=vehicle,
                            thrusters=thrusters)


def load_vehicle(path: str | Path) -> tuple[Vehicle, list[Thruster]]:
    """Reads and validates a vehicle file alone; raises ScenarioError on any bad input."""
    path = Path(path)
    try:
        vehicle = Vehicle.model_validate(read_yaml(path))
        return vehicle, vehicle.resolved_thrusters()
    except ValidationError as e:
        raise ScenarioError(_format(path, e, model=Vehicle)) from None
    except _PathError as e:
        raise ScenarioError(_format(path, e.error, e.prefix)) from None


def is_vehicle_file(path: str | Path) -> bool:
    """Whether a file's top-level keys fit a vehicle file better than a scenario (ties: a scenario)."""
    return _vehicle_keys(read_yaml(Path(path)))


def _vehicle_keys(data: dict) -> bool:
    """Whether a file's mapping has more of a vehicle file's top-level keys than of a scenario's."""
    keys = set(data)
    common = Vehicle.model_fields.keys() & Scenario.model_fields.keys()  # name, description
    return len(keys & (Vehicle.model_fields.keys() - common)) > len(keys & (Scenario.model_fields.keys() - common))


def json_schema() -> dict:
    """JSON Schema of scenario files, for editors: a file with `extends:` (a variant) need not
    repeat the keys its base gives."""
    schema = Scenario.model_json_schema()
    required = schema.pop("required", [])
    schema["properties"][EXTENDS_KEY] = {
        "type": "string", "title": "Extends",
        "description": "path of the scenario file this one varies, relative to this file's folder: its values "
                       "are taken, and this file's merged over them (mappings key by key, a list replaced whole)"}
    schema["if"] = {"not": {"required": [EXTENDS_KEY]}}
    schema["then"] = {"required": required}
    return schema
