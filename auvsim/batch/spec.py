"""The sweep file (docs/sweeps.md): its schema, and its expansion into variants.

A sweep file names a base scenario and what varies: `cases` (named points, each a set of values
that go together), `grid` axes (every combination), `samples` (random or Latin-hypercube points in
ranges, scipy.stats.qmc), `replicates` (the same point again with its own scenario seed).
`read_sweep` reads it within the scenario files' limits (auvsim.schema.read_yaml), validates it
strictly and expands it, raising ScenarioError naming the file, the field path and what was
expected before anything starts; auvsim.batch.runner validates every variant as a scenario.
"""
from __future__ import annotations

import difflib
import itertools
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal, Optional, Union

import numpy as np
from pydantic import Field, PositiveInt, ValidationError, field_validator, model_validator

from auvsim.schema import (EXTENDS_KEY, INT64_MAX, FieldError, Scenario, ScenarioError, Strict, read_yaml,
                           standalone_mapping)
from auvsim.schema.messages import _format

DOTTED_PATTERN = r"^[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*$"  # a scenario field by its dotted path, list entries by index
DottedPath = Annotated[str, Field(pattern=DOTTED_PATTERN)]
Scalar = Union[bool, int, float, str]
MAX_VARIANTS = 100_000  # a sweep file of more runs than this is a typing error (1000 runs of 60 s take ~15 min)
CASE_NAME_MAX = 80  # a case's name is a label (the table, the figures' legends), not a paragraph
SHIPPED_SCENARIOS_DIR = Path(__file__).resolve().parents[2] / "scenarios"  # what a mistyped base: is matched to


def _case_value_problem(value) -> Optional[str]:
    """What is wrong with a case's value, or None: a number, text or boolean, or a list of them."""
    if isinstance(value, (bool, int, float, str)):
        return None
    if isinstance(value, list) and value and all(isinstance(v, (bool, int, float, str)) for v in value):
        return None
    return f"expected a number, text, boolean or a list of them, not {value!r}"


def _overlap(a: str, b: str) -> bool:
    """Two dotted paths that set the same field, or one a field inside the other."""
    return a == b or a.startswith(b + ".") or b.startswith(a + ".")


@dataclass(frozen=True)
class Case:
    """One of a sweep file's `cases`: values that go together (a thruster size and the gain that
    suits it), set in one variant; `name` labels it (the table's case column, the figures)."""
    index: int
    name: Optional[str]
    values: dict

    @staticmethod
    def parse(cases) -> list["Case"]:
        """The `cases` list as Cases; FieldError naming the entry and its key (cases.1.name) with what
        was expected: a mapping of dotted paths to values with an optional name, no two with the same
        name or the same values, no path given twice or inside another."""
        if not isinstance(cases, list):
            raise FieldError("", f"expected a list of cases, each a mapping of dotted paths to values, not {cases!r}")
        if not cases:
            raise FieldError("", "expected at least one case (or no cases: key)")
        out: list[Case] = []
        for i, entry in enumerate(cases):
            if not isinstance(entry, dict):
                raise FieldError(str(i), f"expected a mapping of dotted scenario paths to values, with an optional "
                                         f"name:, not {entry!r}")
            name = entry.get("name")
            if "name" in entry:
                if not isinstance(name, str) or not name.strip() or "\n" in name or len(name) > CASE_NAME_MAX:
                    raise FieldError(f"{i}.name", f"expected a label of one line, 1 to {CASE_NAME_MAX} "
                                                  f"characters, not {name!r}")
                name = name.strip()
            values = {}
            for path, value in entry.items():
                if path == "name":
                    continue
                if not isinstance(path, str) or not re.match(DOTTED_PATTERN, path):
                    raise FieldError(f"{i}.{path}", "expected a dotted scenario path (keys of letters, digits and "
                                                    "_, list entries by index), e.g. autopilot.dofs.sway.kp")
                problem = _case_value_problem(value)
                if problem:
                    raise FieldError(f"{i}.{path}", problem)
                inside = next((p for p in values if _overlap(p, path)), None)
                if inside is not None:
                    raise FieldError(f"{i}.{path}", f"overlaps {inside} of the same case; expected each field "
                                                    f"set once")
                values[path] = value
            if not values and name is None:
                raise FieldError(str(i), "expected a name or at least one dotted path: value")
            for earlier in out:
                if name is not None and earlier.name == name:
                    raise FieldError(f"{i}.name", f"'{name}' is also the name of case {earlier.index}; expected "
                                                  f"a name of its own")
                if earlier.values == values:
                    raise FieldError(str(i), f"sets the same values as case {earlier.index}"
                                             f"{f' ({earlier.name})' if earlier.name else ''}; expected cases "
                                             f"that differ")
            out.append(Case(i, name, values))
        return out


class LinearRange(Strict):
    """`num` values from `start` to `stop`, both included (numpy.linspace)."""
    start: float = Field(description="first value")
    stop: float = Field(description="last value (included)")
    num: PositiveInt = Field(description="how many values")

    def values(self) -> list[float]:
        return [_clean(v) for v in np.linspace(self.start, self.stop, self.num)]


class StepRange(Strict):
    """`start`, `start + step`, ... up to `stop` (included when it falls on a step)."""
    start: float = Field(description="first value")
    stop: float = Field(description="last value, included when start + k step reaches it")
    step: float = Field(description="the spacing; its sign must lead from start to stop")

    @model_validator(mode="after")
    def _leads_to_stop(self):
        if self.step == 0 or (self.stop - self.start) * self.step < 0:
            raise FieldError("step", f"expected a nonzero step leading from start {self.start:g} to stop "
                             f"{self.stop:g}, not {self.step:g}")
        if (self.stop - self.start) / self.step >= MAX_VARIANTS:
            raise FieldError("step", f"{self.step:g} from {self.start:g} to {self.stop:g} makes more than "
                             f"{MAX_VARIANTS} values")
        return self

    def values(self) -> list[float]:
        n = math.floor((self.stop - self.start) / self.step * (1 + 1e-12) + 1e-9)  # a float step landing on stop
        return [_clean(self.start + k * self.step) for k in range(n + 1)]


def _clean(v: float) -> float:
    """A range's value as people write it: 0.30000000000000004 -> 0.3 (12 significant digits)."""
    return float(f"{float(v):.12g}")


class Samples(Strict):
    method: Literal["random", "latin_hypercube"] = Field(
        description="random: uniform in the ranges (numpy's generator); latin_hypercube: one sample per slice "
                    "of every range (scipy.stats.qmc.LatinHypercube)")
    count: PositiveInt = Field(description="how many points")
    seed: int = Field(0, ge=0, description="seed of the sampler: the same seed gives the same points")
    ranges: dict[DottedPath, tuple[float, float]] = Field(
        description="dotted scenario path: [low, high]; each point draws every path in its range", min_length=1)

    @model_validator(mode="after")
    def _ordered(self):
        for path, (low, high) in self.ranges.items():
            if not low < high:
                raise FieldError(f"ranges.{path}", f"expected [low, high] with low < high, not [{low:g}, {high:g}]")
        return self

    def points(self) -> list[dict]:
        """`count` points, each {path: value}, in the order the sampler draws them."""
        paths = list(self.ranges)
        low = np.array([self.ranges[p][0] for p in paths])
        high = np.array([self.ranges[p][1] for p in paths])
        if self.method == "latin_hypercube":
            from scipy.stats import qmc  # only a sweep that samples pays for scipy's import
            unit = qmc.LatinHypercube(d=len(paths), seed=np.random.default_rng(self.seed)).random(self.count)
        else:
            unit = np.random.default_rng(self.seed).random((self.count, len(paths)))
        values = low + unit * (high - low)
        return [{p: _clean(v) for p, v in zip(paths, row)} for row in values]


class Replicates(Strict):
    count: PositiveInt = Field(description="runs per point, each with its own scenario seed")
    seed: int = Field(0, ge=0, description="the sweep's seed: replicate i's scenario seed comes from (seed, i)")


class Criterion(Strict):
    metric: DottedPath = Field(description="a number of metrics.json by its dotted path, e.g. tracking.sway.rms "
                                           "(SI units, angles in rad, as metrics.json has them)")
    min: Optional[float] = Field(None, description="the run passes only if the metric is at least this")
    max: Optional[float] = Field(None, description="the run passes only if the metric is at most this")

    @model_validator(mode="after")
    def _a_bound(self):
        if self.min is None and self.max is None:
            raise ValueError("expected min, max or both")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise ValueError(f"min {self.min:g} is above max {self.max:g}")
        return self


class Keep(Strict):
    what: Literal["all", "metrics"] = Field(
        "all", description="all: the whole run folder; metrics: metrics.json, the inputs, the process logs and "
                           "the bus log thinned to log_rate_hz (bus.thin.lcmlog, which the figures read)")
    log_rate_hz: float = Field(10.0, gt=0, description="keep: metrics: the thinned log's rate per channel [Hz]")


class SweepFile(Strict):
    description: str = Field("", description="what the sweep shows (free text)")
    base: str = Field(description="the scenario every variant starts from, relative to the sweep file")
    grid: dict[DottedPath, Union[list[Scalar], LinearRange, StepRange]] = Field(
        {}, description="dotted scenario path: a list of values, {start, stop, num} or {start, stop, step}; "
                        "every combination of the axes is a point")
    @field_validator("grid", mode="before")
    @classmethod
    def _axes(cls, grid):
        """Each axis as what it is (a list, or a range told by its num or step key), so that an error
        names the axis's own field rather than every shape it could have had."""
        if not isinstance(grid, dict):
            return grid
        out = {}
        for path, axis in grid.items():
            if isinstance(axis, list):
                for i, value in enumerate(axis):
                    if not isinstance(value, (bool, int, float, str)):
                        raise FieldError(f"{path}.{i}", f"expected a number, text or boolean, not {value!r}")
                out[path] = axis
                continue
            if not isinstance(axis, dict) or ("num" in axis) == ("step" in axis):
                raise FieldError(str(path), f"expected a list of values, {{start, stop, num}} or {{start, stop, "
                                            f"step}}, not {axis!r}")
            model = LinearRange if "num" in axis else StepRange
            try:
                out[path] = model.model_validate(axis)
            except ValidationError as e:
                first = e.errors()[0]
                where = ".".join(str(p) for p in first["loc"] if p != "function-after")
                cause = (first.get("ctx") or {}).get("error")
                if isinstance(cause, FieldError):
                    where, message = ".".join(p for p in (where, cause.path) if p), str(cause)
                elif first["type"] == "missing":
                    message = "missing required field"
                elif first["type"] == "extra_forbidden":
                    message = f"unknown key (allowed here: {', '.join(model.model_fields)})"
                else:
                    message = f"{first['msg']} (got {first.get('input')!r})"
                raise FieldError(".".join(p for p in (str(path), where) if p), message) from None
        return out

    cases: list[Case] = Field(
        [], description="named points, each {name: label (optional), dotted scenario path: value, ...}: values that "
                        "go together, set in one variant; crossed with the grid, the samples and the replicates")

    @field_validator("cases", mode="before")
    @classmethod
    def _cases(cls, cases):
        return Case.parse(cases)

    samples: Optional[Samples] = Field(None, description="random or Latin-hypercube points (crossed with the grid)")
    replicates: Optional[Replicates] = Field(None, description="each point this many times, each its own seed")
    keep: Union[Literal["all", "metrics"], Keep] = Field("all", description="what each run keeps: all, metrics, "
                                                                            "or {what, log_rate_hz}")
    criteria: list[Criterion] = Field([], description="pass/fail over metrics.json: a run passes when it ended ok "
                                                      "and meets every criterion (the table's pass column)")
    timeout_s: float = Field(3600.0, gt=0, description="wall-time limit of each run, its wrap-up included [s]")

    @model_validator(mode="after")
    def _consistent(self):
        for path, values in self.grid.items():
            if isinstance(values, list) and not values:
                raise ValueError(f"grid.{path}: expected at least one value")
        sampled = set(self.samples.ranges) if self.samples else set()
        both = sorted(set(self.grid) & sampled)
        if both:
            raise ValueError(f"samples.ranges.{both[0]}: also a grid axis; a path is either swept or sampled")
        for case in self.cases:
            for path in case.values:
                for section, paths in (("grid", self.grid), ("samples.ranges", sampled)):
                    other = next((p for p in paths if _overlap(p, path)), None)
                    if other is not None:
                        raise ValueError(f"cases.{case.index}.{path}: {'also' if other == path else 'overlaps'} "
                                         f"{section}.{other}; expected a path either in the cases or in {section}")
        cased = {p for c in self.cases for p in c.values}
        if self.replicates and "seed" in set(self.grid) | sampled | cased:
            raise ValueError("replicates: the grid, the samples or the cases set `seed`, which replicates give each "
                             "run; expected one or the other")
        if not self.grid and not self.samples and not self.replicates and not self.cases:
            raise ValueError("grid: expected cases, grid, samples or replicates (a sweep of one run is `auvsim run`)")
        return self

    def keep_options(self) -> Keep:
        return self.keep if isinstance(self.keep, Keep) else Keep(what=self.keep)


def replicate_seed(sweep_seed: int, index: int) -> int:
    """The scenario seed of replicate `index`: 63 bits of numpy's SeedSequence(sweep_seed,
    spawn_key=(index,)), the same for every point (the replicates of two points meet the same noise,
    currents and detections, so their differences are the swept values') and on every machine."""
    state = np.random.SeedSequence(sweep_seed, spawn_key=(index,)).generate_state(2, np.uint64)
    return int(state[0]) & INT64_MAX


@dataclass
class Variant:
    """One run of a sweep: its number, its point (replicates of one point share it), the values it
    sets (its case's, swept and sampled), its replicate and seed, its scenario mapping, and its case."""
    index: int
    point: int
    values: dict
    replicate: Optional[int]
    seed: Optional[int]
    data: dict = field(repr=False)
    set_form: bool = False  # made by `auvsim sweep SCENARIO --set ...` (errors name its --set values)
    case: Optional[Case] = None

    @property
    def sets(self) -> dict:
        """Every dotted path this variant sets, the seed of a replicate too."""
        return self.values | ({"seed": self.seed} if self.replicate is not None else {})

    def what(self, full: bool = True) -> str:
        """The variant's values as an error names them, `case 1 (50 mm): k=v ... k=v replicate=0
        seed=...`; not `full` (its scenario's description), a named case's values are its name."""
        short = not full and self.case is not None and self.case.name is not None
        parts = [f"{k}={v}" for k, v in self.values.items() if not (short and k in self.case.values)]
        if self.case is not None:
            parts.insert(0, f"case {self.case.index}{f' ({self.case.name})' if self.case.name else ''}"
                            f"{':' if parts else ''}")
        if self.replicate is not None:
            parts.append(f"replicate={self.replicate} seed={self.seed}")
        return " ".join(parts)

    def columns(self, parameters: list[str]) -> dict:
        """The table's first columns: `case` (its name; null for an unnamed case) when the sweep has
        cases, then the value of every parameter (null where this variant sets none)."""
        return {p: (self.case.name if self.case else None) if p == CASE_COLUMN else self.values.get(p)
                for p in parameters}


CASE_COLUMN = "case"  # the table's column that names a variant's case


def set_path(data: dict, dotted: str, value) -> None:
    """data[k0][k1]... = value (auvsim.sweep's --set rule: missing sections are made, a list entry
    is named by its index); ValueError naming the path otherwise."""
    from auvsim.sweep import _set
    _set(data, dotted, value)


def expand(base: dict, spec: SweepFile, name: str) -> list[Variant]:
    """The variants of `spec` over the scenario mapping `base`, cases outermost, then the grid (its
    first axis outermost), then samples, then replicates; each named <name>-<index> (`name`: the
    sweep's, sweep_name) and described by its values."""
    axes = [(p, v if isinstance(v, list) else v.values()) for p, v in spec.grid.items()]
    grid_points = [dict(zip([p for p, _ in axes], combo)) for combo in itertools.product(*[v for _, v in axes])]
    samples = spec.samples.points() if spec.samples else [{}]
    cases: list[Optional[Case]] = list(spec.cases) or [None]
    points = [(c, (c.values if c else {}) | g | s) for c in cases for g in grid_points for s in samples]
    reps = list(range(spec.replicates.count)) if spec.replicates else [None]
    total = len(points) * len(reps)
    if total > MAX_VARIANTS:
        raise ValueError(f"the sweep makes {total} runs; expected at most {MAX_VARIANTS}")
    width = max(2, len(str(total - 1)))
    out = []
    for p, (case, values) in enumerate(points):
        for r in reps:
            i = len(out)
            seed = replicate_seed(spec.replicates.seed, r) if r is not None else None
            data = json.loads(json.dumps(base))
            for path, value in values.items():
                try:
                    set_path(data, path, value)
                except ValueError as e:
                    section = (f"cases.{case.index}" if case is not None and path in case.values
                               else "grid" if path in spec.grid else "samples.ranges")
                    raise ValueError(f"field '{section}.{path}': {str(e).split(': ', 1)[-1]}") from None
            if seed is not None:
                data["seed"] = seed
            variant = Variant(i, p, values, r, seed, data, case=case)
            data["name"] = f"{name}-{i:0{width}d}"
            data["description"] = f"{base.get('description') or ''} [sweep: {variant.what(full=False)}]".strip()
            out.append(variant)
    return out


@dataclass
class SweepPlan:
    """A sweep file read and expanded: where it is, what it says, its base scenario and variants."""
    path: Path
    spec: SweepFile
    base_path: Path
    variants: list[Variant]

    @property
    def parameters(self) -> list[str]:
        """The table's first columns: with cases `case` and every path a case sets (in the order the
        cases give them), then the grid's paths, then the sampled ones."""
        cases = getattr(self.spec, "cases", None) or []
        cased = [CASE_COLUMN] + list(dict.fromkeys(p for c in cases for p in c.values)) if cases else []
        return cased + list(self.spec.grid) + (list(self.spec.samples.ranges) if self.spec.samples else [])


SCENARIO_KEYS = ("name", "vehicle", EXTENDS_KEY)  # a scenario has these (a variant its extends:), a sweep file none


def sweep_only_keys() -> set[str]:
    """The top-level keys a sweep file may have and a scenario may not (base, grid, cases, ...)."""
    return set(SweepFile.model_fields) - set(Scenario.model_fields)


def is_sweep_mapping(raw) -> bool:
    """Whether a file's top-level mapping is a sweep file's, not a scenario's or a vehicle file's:
    it names a `base:`, or it has none of a scenario's name, vehicle and extends and some key only
    sweep files have (a sweep file whose base: is misspelt is still one). `auvsim sweep FILE` and
    `auvsim validate FILE` both go by this rule."""
    if not isinstance(raw, dict):
        return False
    if "base" in raw:
        return True
    return not any(k in raw for k in SCENARIO_KEYS) and bool(set(raw) & sweep_only_keys())


def sweep_name(path: Path) -> str:
    """The name a sweep file gives its variants (`<name>-<i>`): its stem, made a run's name
    (letters, digits, '_', '.', '-': any other run of characters one '_')."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", path.stem) or "sweep"


def from_here(path: Path) -> str:
    """A path as the user can find it: relative to the current folder when it is under it,
    absolute otherwise; `..` taken out either way."""
    absolute = Path(os.path.abspath(path))
    try:
        return str(absolute.relative_to(Path.cwd()))
    except ValueError:
        return str(absolute)


def _missing_base(path: Path, value: str, base_path: Path) -> str:
    """The error for a base: that is no file: where it was looked for, the shipped scenarios
    nearest its name (as base: would name them from this sweep file), what was expected."""
    names = sorted(p.stem for p in SHIPPED_SCENARIOS_DIR.glob("*.yaml"))
    close = difflib.get_close_matches(Path(value).stem, names, n=3, cutoff=0.6)
    folder = os.path.abspath(path.parent)

    def named(stem: str) -> str:  # relative to the sweep file where the two share more than the root
        target = str(SHIPPED_SCENARIOS_DIR / f"{stem}.yaml")
        return target if os.path.commonpath([target, folder]) == os.sep else os.path.relpath(target, folder)
    mean = ("; did you mean " + " or ".join(f"base: {named(n)}" for n in close) + "?") if close else ""
    return (f"{path}: field 'base': {value!r} is not a file (looked for {from_here(base_path)}){mean}; expected a "
            f"scenario file, relative to the sweep file's folder (the shipped ones are in "
            f"{from_here(SHIPPED_SCENARIOS_DIR)}/)")


def read_sweep(path: Union[str, Path]) -> SweepPlan:
    """The sweep file at `path`, validated and expanded (its variants not yet validated as scenarios:
    auvsim.batch.runner does that with the launcher's checks); ScenarioError naming the file, the field
    path and what was expected."""
    path = Path(path)
    raw = read_yaml(path)
    try:
        spec = SweepFile.model_validate(raw)
    except ValidationError as e:
        raise ScenarioError(_format(path, e, model=SweepFile)) from None
    base_path = (path.parent / spec.base)
    if not base_path.is_file():
        raise ScenarioError(_missing_base(path, spec.base, base_path))
    try:
        base = standalone_mapping(base_path)
    except ScenarioError as e:
        raise ScenarioError(f"{path}: field 'base': the scenario is invalid:\n{e}") from None
    try:
        variants = expand(base, spec, sweep_name(path))
    except ValueError as e:
        raise ScenarioError(f"{path}: {e}") from None
    return SweepPlan(path, spec, base_path, variants)
