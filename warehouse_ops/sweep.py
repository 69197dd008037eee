"""What-if sweeps: the sweep file, and its grid of points (scenario x parameters x policies x seeds).

A sweep file names one or more base scenarios (relative to the sweep file),
the scenario keys to vary (``parameters``: a list of values, or a range
``{start, stop, step}`` with *stop* included when the steps land on it),
the routing and slotting policies and the seeds. Every combination is a
point: the base scenario with ``set``, ``duration_s``, the command line's
``--set``, then the point's own values applied as ``--set`` overrides, so it
is validated like ``run --set`` would validate it. Running the points is
``sweep_run.py``'s job.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

from pydantic import BeforeValidator, Field, ValidationError, field_validator, model_validator

from . import limits, yamlfile
from .catalogue import check_policy_names
from .errors import InputError, shown
from .outputs import default_out, slug
from .overrides import PATH_KEYS, Flagged, Origins, format_validation, key_lines
from .scenario import ScenarioFile, resolved
from .sections import MAX_SEED, Limited, Strict
from .yamlfile import yaml_value

META_KEY = b"warehouse_ops.sweep"
"""Key of the sweep's description in its ``results.parquet`` metadata (written by ``sweep_run``, read by the report)."""
RESERVED = {"seed": "seeds", "policies.routing": "policies.routing", "policies.slotting": "policies.slotting"}
"""Scenario keys a sweep varies with its own keys (parameter key -> the sweep key to use)."""


def range_values(start: float, stop: float, step: float) -> list[float | int]:
    """start, start + step, ... up to stop (included when a step lands on it); ints if all three are."""
    if not all(math.isfinite(v) for v in (start, stop, step)):
        raise ValueError(f"start, stop and step must be finite numbers (got {start}, {stop}, {step})")
    if step <= 0:
        raise ValueError(f"step must be above 0 (got {step})")
    if stop < start:
        raise ValueError(f"stop ({stop}) must not be below start ({start})")
    steps = (stop - start) / step + 1e-9
    problem = limits.breach("sweep_points", steps + 1 if math.isfinite(steps) else math.inf)
    if problem:
        raise ValueError(f"the range's values: {problem}")
    n = int(math.floor(steps)) + 1
    if all(isinstance(v, int) for v in (start, stop, step)):
        return [start + i * step for i in range(n)]
    return [round(start + i * step, 12) for i in range(n)]


def _values(raw: Any) -> list[Any]:
    """A list of values, or a range ``{start, stop, step}`` expanded to one; non-empty, no repeats."""
    if isinstance(raw, dict):
        keys = set(raw)
        if keys != {"start", "stop", "step"}:
            raise ValueError(f"a range is {{start, stop, step}} (got keys {', '.join(sorted(map(str, keys)))})")
        bounds = [raw[k] for k in ("start", "stop", "step")]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in bounds):
            raise ValueError("start, stop and step of a range must be numbers")
        return range_values(*bounds)
    if not isinstance(raw, list):
        raise ValueError(f"give a list of values or a range {{start, stop, step}} (got {shown(raw)})")
    if not raw:
        raise ValueError("needs at least one value")
    problem = limits.breach("sweep_points", len(raw))
    if problem:
        raise ValueError(f"the list's values: {problem}")
    seen: set[str] = set()
    for v in raw:
        text = yaml_value(v)
        if text in seen:
            raise ValueError(f"value {shown(v)} is listed twice")
        seen.add(text)
    return raw


Values = Annotated[list[Any], BeforeValidator(_values)]


class SweepPolicies(Strict):
    """Policies to run every point with (left out: the scenario's own)."""
    routing: Values | None = Field(None, description="routing policies, e.g. [astar, astar-reserve]")
    slotting: Values | None = Field(None, description="slotting policies, e.g. [emptiest, abc]")

    @field_validator("routing", "slotting")
    @classmethod
    def _names(cls, names):
        bad = [n for n in names or [] if not isinstance(n, str)]
        if bad:
            raise ValueError(f"policies are named by text (got {shown(bad[0])})")
        return names


class SweepTarget(Strict):
    """A service level the sweep sizes for: the smallest point whose mean *kpi* meets it."""
    kpi: str = Field(..., description="a KPI of the catalogue, e.g. on_time_rate")
    at_least: float | None = Field(None, description="the mean over the seeds must be at or above this")
    at_most: float | None = Field(None, description="the mean over the seeds must be at or below this")

    @field_validator("kpi")
    @classmethod
    def _known_kpi(cls, name: str) -> str:
        from .kpi_catalogue import CATALOGUE
        if name not in CATALOGUE:
            raise ValueError(f"unknown KPI {shown(name)} (see the KPI reference in the docs)")
        return name

    @model_validator(mode="after")
    def _one_bound(self):
        if (self.at_least is None) == (self.at_most is None):
            raise ValueError("give exactly one of at_least or at_most")
        return self

    def met(self, value: float) -> bool:
        """Whether a mean *value* meets the target (NaN never does)."""
        if not math.isfinite(value):
            return False
        return value >= self.at_least if self.at_least is not None else value <= self.at_most

    def words(self) -> str:
        """'at or above 0.95'."""
        return f"at or above {self.at_least:g}" if self.at_least is not None else f"at or below {self.at_most:g}"


class SweepFile(Strict):
    """A sweep: base scenarios, the keys to vary, policies and seeds."""
    name: str | None = Field(None, description="a short name (default: the sweep file's name)")
    description: str = Field("", description="what question this sweep answers")
    scenario: str | list[str] = Field(..., description="base scenario file(s), relative to the sweep file")
    parameters: dict[str, Values] = Field(default_factory=dict,
                                          description="scenario key -> values (a list or {start, stop, step})")
    policies: SweepPolicies = Field(default_factory=SweepPolicies)
    seeds: Values | None = Field(None, description="root seeds (default: the scenario's seed)")
    duration_s: Annotated[float, Limited("duration_s")] | None = Field(None, gt=0, description="simulated seconds "
                                                                        "of every point")
    set: dict[str, Any] = Field(default_factory=dict, description="scenario key -> value, fixed for every point")
    point_reports: bool = Field(False, description="write each point's report.html (about 4 MB each)")
    target: SweepTarget | None = Field(None, description="a service level to size for: the report names, per "
                                       "series, the smallest point (first parameter first) whose mean meets it")

    @field_validator("scenario")
    @classmethod
    def _some_scenario(cls, scenario):
        if not scenario:
            raise ValueError("give a scenario file, or a list of at least one")
        return scenario

    @field_validator("seeds")
    @classmethod
    def _int_seeds(cls, seeds):
        bad = [s for s in seeds or [] if not isinstance(s, int) or isinstance(s, bool) or not 0 <= s <= MAX_SEED]
        if bad:
            raise ValueError(f"seeds are integers from 0 to 2**63 - 1 (got {shown(bad[0])})")
        return seeds

    @field_validator("parameters")
    @classmethod
    def _own_keys(cls, parameters):
        for key in parameters:
            if key in RESERVED:
                raise ValueError(f"vary {key} with the sweep's key {RESERVED[key]}, not as a parameter")
        return parameters

    @property
    def scenarios(self) -> list[str]:
        """The base scenario paths as given."""
        return [self.scenario] if isinstance(self.scenario, str) else list(self.scenario)


@dataclass
class Point:
    """One grid point: a base scenario with overrides, and what identifies it in the results."""
    index: int
    id: str
    base: str
    overrides: list[str]
    scenario: str
    routing: str
    slotting: str
    seed: int
    parameters: dict[str, Any]

    def meta(self) -> dict:
        """What ``point.json`` records and the results' leading columns hold."""
        return {"id": self.id, "scenario": self.scenario, "routing": self.routing, "slotting": self.slotting,
                "seed": self.seed, "parameters": self.parameters}


@dataclass
class Sweep:
    """A validated sweep file and its grid of points, in grid order."""
    source: Path
    config: SweepFile
    points: list[Point]
    sets: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.config.name or self.source.stem

    @property
    def parameters(self) -> list[str]:
        return list(self.config.parameters)

    @property
    def default_out(self) -> Path:
        """``reports/sweep-<name>``, the name made safe as one folder name."""
        return default_out("sweep", self.name)


def _absolute(key: str, value: Any, folder: Path) -> Any:
    """A path value given in the sweep file, made absolute from the sweep file's folder."""
    if key in PATH_KEYS and isinstance(value, str) and not Path(value).is_absolute():
        return str((folder / value).absolute())
    return value


def point_id(scenario, parameters: dict[str, Any]) -> str:
    """``<scenario>-<routing>-<slotting>-seed<N>-<k=v>...-<hash>``; the hash is of the resolved scenario."""
    digest = hashlib.sha256(json.dumps(resolved(scenario), sort_keys=True).encode()).hexdigest()[:10]
    parts = [scenario.name, scenario.policies.routing, scenario.policies.slotting, f"seed{scenario.seed}"]
    parts += [f"{k}={v}" for k, v in parameters.items()]
    return f"{slug('-'.join(map(str, parts)))}-{digest}"


def load_sweep_file(path: Path) -> tuple[SweepFile, Origins]:
    """The validated sweep file and the lines of its keys."""
    data, node = yamlfile.read(path, "sweep")
    origins = Origins(str(path), key_lines(node))
    if not isinstance(data, dict):
        raise InputError(f"{path}: a sweep is a YAML mapping of keys, got {type(data).__name__}")
    try:
        return SweepFile.model_validate(data), origins
    except ValidationError as err:
        raise InputError(format_validation(err, origins)) from None


def _check_size(config: SweepFile, path: Path) -> None:
    """The grid's number of points keeps to the ``sweep_points`` limit (checked before any point is built)."""
    sizes = [len(config.scenarios), len(config.policies.routing or [1]), len(config.policies.slotting or [1]),
             len(config.seeds or [1])] + [len(v) for v in config.parameters.values()]
    limits.check("sweep_points", math.prod(sizes),
                 f"{path}: the grid's points ({' x '.join(map(str, sizes))}: scenarios x routing x slotting x "
                 f"seeds x each parameter's values)")


def _check_policies(config: SweepFile, path: Path, origins: Origins) -> None:
    """Every policy name the sweep file gives exists (exit 2 naming the sweep key otherwise)."""
    for decision in ("routing", "slotting"):
        for i, name in enumerate(getattr(config.policies, decision) or []):
            try:
                check_policy_names(*((name, None) if decision == "routing" else (None, name)))
            except InputError as err:
                raise InputError(f"{origins.where(('policies', decision, i))}: key policies.{decision}: "
                                 f"{err}") from None


def load_sweep(path: str | Path, sets: list[str] | None = None) -> Sweep:
    """Read and validate a sweep file and every point of its grid; ``--set`` *sets* apply to every point."""
    path = Path(path)
    config, origins = load_sweep_file(path)
    _check_size(config, path)
    sets = list(sets or [])
    clash = sorted({s.partition("=")[0].strip() for s in sets} & set(config.parameters))
    if clash:
        raise InputError(f"--set {clash[0]}: {path} varies this key (parameters.{clash[0]}); change it there")
    _check_policies(config, path, origins)
    folder = path.parent
    fixed = [_override(f"set.{k}", k, _absolute(k, v, folder)) for k, v in config.set.items()]
    if config.duration_s is not None:
        fixed.append(_override("duration_s", "duration_s", config.duration_s))
    points: list[Point] = []
    names: dict[str, str] = {}
    for i, rel in enumerate(config.scenarios):
        base = (folder / rel).absolute()
        where = origins.where(("scenario", *([i] if isinstance(config.scenario, list) else [])))
        try:
            file = ScenarioFile.read(base)
            scenario = file.scenario(fixed + sets)
        except InputError as err:
            raise InputError(f"{where}: key scenario: {err}") from None
        if scenario.name in names:
            raise InputError(f"{where}: key scenario: {rel} and {names[scenario.name]} are both named "
                             f"{scenario.name!r}; the results tell scenarios apart by name")
        names[scenario.name] = rel
        _check_each_value(config, path, origins, file, fixed + sets)
        points += _grid(config, path, file, fixed + sets, scenario, len(points))
    _check_unique(points, path)
    for routing, slotting, base in sorted({(p.routing, p.slotting, p.base) for p in points}):
        check_policy_names(routing, slotting, base)
    return Sweep(path, config, points, sets)


def _override(sweep_key: str, key: str, value: Any) -> Flagged:
    """The override ``key=value`` that the sweep's *sweep_key* gives: messages name that sweep key."""
    return Flagged(f"{key}={yaml_value(value)}", f"sweep key {sweep_key}")


def _check_each_value(config: SweepFile, path: Path, origins: Origins, file: ScenarioFile, common: list[str]) -> None:
    """Each parameter value alone on the base scenario: a bad key or value names its sweep line."""
    for key, values in config.parameters.items():
        for j, value in enumerate(values):
            try:
                file.scenario(common + [_override(f"parameters.{key}", key, _absolute(key, value, path.parent))])
            except InputError as err:
                raise InputError(f"{origins.where(('parameters', key, j))}: key parameters.{key} "
                                 f"(value {shown(value)}): {err}") from None


def _grid(config: SweepFile, path: Path, file: ScenarioFile, common: list[str], scenario, start: int) -> list[Point]:
    """Every point of one base scenario: parameters x routing x slotting x seeds, in that nesting."""
    keys = list(config.parameters)
    routings = config.policies.routing or [scenario.policies.routing]
    slottings = config.policies.slotting or [scenario.policies.slotting]
    seeds = config.seeds or [scenario.seed]
    points = []
    combos = itertools.product(itertools.product(*config.parameters.values()), routings, slottings, seeds)
    for values, routing, slotting, seed in combos:
        params = dict(zip(keys, values))
        overrides = common + [_override(f"parameters.{k}", k, _absolute(k, v, path.parent))
                              for k, v in params.items()] + [
            _override("policies.routing", "policies.routing", routing),
            _override("policies.slotting", "policies.slotting", slotting), _override("seeds", "seed", seed)]
        try:
            sc = file.scenario(overrides)
        except InputError as err:
            where = ", ".join(f"{k}={shown(v)}" for k, v in params.items())
            raise InputError(f"{path}: point ({where}, {routing}, {slotting}, seed {seed}): {err}") from None
        points.append(Point(start + len(points), point_id(sc, params), str(file.path), overrides, sc.name,
                            routing, slotting, seed, params))
    return points


def _check_unique(points: list[Point], path: Path) -> None:
    """Two points that resolve to the same scenario would share one folder."""
    seen: dict[str, Point] = {}
    for p in points:
        if p.id in seen:
            raise InputError(f"{path}: two points are the same scenario ({shown(seen[p.id].parameters)} and "
                             f"{shown(p.parameters)}, {p.routing}, {p.slotting}, seed {p.seed}); drop one value")
        seen[p.id] = p
