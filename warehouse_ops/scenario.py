"""The scenario: one validated pydantic model of its sections (:mod:`.sections`), loaded from YAML with
``--set`` overrides; messages name the file line, or the flag, each key came from."""
from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from pydantic import (
    Field,
    PrivateAttr,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from . import limits, yamlfile
from .errors import InputError
from .overrides import (  # noqa: F401
    PATH_KEYS,
    KeyedError,
    Origins,
    apply_overrides,
    format_validation,
    key_lines,
)
from .sections import (  # noqa: F401
    MAX_SEED,
    GenerateConfig,
    HumanConfig,
    LayoutConfig,
    Limited,
    OrdersConfig,
    OutboundConfig,
    PolicyConfig,
    ProfilePoint,
    RobotConfig,
    SafetyConfig,
    StationConfig,
    StorageConfig,  # the sections a user imports from here too, e.g. GenerateConfig
    Strict,
)


class Scenario(Strict):
    """A whole simulation set-up."""
    name: str = Field("scenario", description="a short name")
    description: str = Field("", description="what question this scenario answers")
    seed: int = Field(1, ge=0, le=MAX_SEED, description="root seed of every random stream")
    duration_s: Annotated[float, Limited("duration_s")] = Field(3600.0, gt=0, description="simulated seconds")
    warmup_s: float = Field(0.0, ge=0, description="KPIs ignore what happens before this time")
    layout: LayoutConfig
    storage: StorageConfig = Field(default_factory=StorageConfig)
    stations: StationConfig = Field(default_factory=StationConfig)
    robots: RobotConfig = Field(default_factory=RobotConfig)
    humans: HumanConfig = Field(default_factory=HumanConfig)
    safety: SafetyConfig = Field(default_factory=SafetyConfig)
    orders: OrdersConfig = Field(default_factory=OrdersConfig)
    policies: PolicyConfig = Field(default_factory=PolicyConfig)
    _base_dir: str = PrivateAttr(".")
    _origins: Origins = PrivateAttr(default_factory=Origins)

    @field_validator("warmup_s")
    @classmethod
    def _warmup(cls, warmup: float, info: ValidationInfo) -> float:
        duration = info.data.get("duration_s")
        if duration is not None and warmup >= duration:
            raise ValueError(f"{warmup:g} must be below duration_s ({duration:g})")
        return warmup

    @field_validator("orders")
    @classmethod
    def _expected_orders(cls, orders: OrdersConfig, info: ValidationInfo) -> OrdersConfig:
        """A stream's expected arrivals over the run (at its peak rate) keep to the ``orders`` limit."""
        duration = info.data.get("duration_s")
        if orders.mode != "stream" or duration is None:
            return orders
        out = orders.outbound
        peak = max((p.factor for p in out.profile), default=1.0)
        expected = (out.rate_per_hour * peak + orders.inbound.rate_per_hour) * duration / 3600
        problem = limits.breach("orders", round(expected) if expected < 1e15 else expected)
        if problem:
            raise KeyedError(("outbound", "rate_per_hour"), f"{out.rate_per_hour:g} orders/h (peak factor {peak:g}) "
                             f"and {orders.inbound.rate_per_hour:g} deliveries/h over duration_s {duration:g} s "
                             f"expect {problem}")
        return orders

    @model_validator(mode="after")
    def _protective_distance(self):
        """Without an explicit protective_distance, the formula (when given) sets it; robots.accel brakes if brake_decel is left out."""
        safety = self.safety
        gap = safety.formula_gap(brakes=self.robots.accel is not None)
        if gap:
            raise KeyedError(("safety",), gap)
        r = safety.formula_distance(self.robots.speed, self.robots.accel)
        if r is not None and "protective_distance" not in self.safety.model_fields_set:
            self.safety.protective_distance = r
        return self

    @property
    def base_dir(self) -> str:
        """Folder that relative paths in the scenario are read from."""
        return self._base_dir

    @property
    def source(self) -> str:
        """The file the scenario came from (for messages)."""
        return self._origins.source

    @property
    def origins(self) -> Origins:
        """Where each key came from (a line of the file or a flag), for messages."""
        return self._origins

    def where(self, key: str) -> str:
        """``<file>, line N: key <key>`` (or the flag that set it): how a message names a scenario key."""
        return self._origins.key(key)

    @property
    def layout_text_line(self) -> int:
        """File line of the ``layout.text`` key (0 if unknown or overridden): inline layout errors name file lines."""
        o = self._origins
        return 0 if o._flag(("layout", "text")) else o.lines.get("layout.text", 0)

    def path(self, relative: str) -> Path:
        """A path given in the scenario, resolved against its folder."""
        p = Path(relative)
        return p if p.is_absolute() else Path(self.base_dir) / p


def scenario_from_dict(data: dict, source: str = "<scenario>", base_dir: str = ".",
                       origins: Origins | None = None) -> Scenario:
    """Validate raw data into a Scenario; errors become InputError naming where each key came from."""
    origins = origins or Origins(source)
    if not isinstance(data, dict):
        raise InputError(f"{source}: a scenario is a YAML mapping of keys, got {type(data).__name__}")
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as err:
        raise InputError(format_validation(err, origins)) from None
    scenario._base_dir = base_dir
    scenario._origins = origins
    return scenario


@dataclass(frozen=True)
class ScenarioFile:
    """A scenario file read once: its raw data and the lines of its keys, to validate with any overrides."""
    path: Path
    data: Any
    lines: dict[str, int]

    @classmethod
    def read(cls, path: str | Path) -> "ScenarioFile":
        """Read (but not yet validate) a scenario YAML file."""
        path = Path(path)
        data, node = yamlfile.read(path, "scenario")
        return cls(path, data, key_lines(node))

    def scenario(self, overrides: list[str] | None = None) -> Scenario:
        """The validated scenario with ``--set`` *overrides* applied (messages keep the file's lines)."""
        origins = Origins(str(self.path), self.lines)
        data = self.data
        if overrides:
            if not isinstance(data, dict):
                raise InputError(f"{self.path}: a scenario is a YAML mapping of keys")
            data = apply_overrides(copy.deepcopy(data), overrides, str(self.path), origins)
        return scenario_from_dict(data, str(self.path), str(self.path.parent), origins)


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Read and validate a scenario YAML file, then apply ``--set`` overrides."""
    return ScenarioFile.read(path).scenario(overrides)


def dump_scenario(scenario: Scenario) -> str:
    """The fully resolved scenario as YAML (paths made absolute)."""
    return yamlfile.dump(resolved(scenario), sort_keys=False)


def resolved(scenario: Scenario) -> dict:
    """The fully resolved scenario as plain data (paths made absolute)."""
    data = scenario.model_dump(mode="json", exclude_none=True)
    layout = data["layout"]
    if "map" in layout:
        layout["map"] = str(scenario.path(layout["map"]).resolve())
    if data["orders"].get("lifelong", {}).get("cells"):
        data["orders"]["lifelong"]["cells"] = str(scenario.path(data["orders"]["lifelong"]["cells"]).resolve())
    if data["orders"].get("lorr", {}).get("problem"):
        data["orders"]["lorr"]["problem"] = str(scenario.path(data["orders"]["lorr"]["problem"]).resolve())
    if data["orders"].get("replay"):
        data["orders"]["replay"]["file"] = str(scenario.path(data["orders"]["replay"]["file"]).resolve())
    return data
