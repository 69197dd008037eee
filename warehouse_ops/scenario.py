"""The scenario: one validated pydantic model, loaded from YAML with ``--set`` overrides."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, model_validator

from .errors import InputError


class Strict(BaseModel):
    """Base: unknown keys are errors."""
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class GenerateConfig(Strict):
    """Parametric rack-and-aisle warehouse (see ``generate.py``)."""
    rack_rows: int = Field(4, ge=1, description="rows of racks, top to bottom")
    rack_blocks: int = Field(4, ge=1, description="rack blocks per row, left to right")
    rack_length: int = Field(10, ge=1, description="cells per rack block along x")
    rack_depth: Literal[1, 2] = Field(2, description="1 = single rack row, 2 = back-to-back racks")
    aisle_width: int = Field(1, ge=1, description="width of the aisles between rack rows")
    cross_aisle_width: int = Field(1, ge=1, description="width of the cross aisles between rack blocks")
    border_width: int = Field(1, ge=1, description="free cells between the racks and the outer wall")
    station_side: Literal["left", "right", "top", "bottom"] = Field("left", description="wall the outbound stations stand on")
    dock_side: Literal["left", "right", "top", "bottom"] = Field("right", description="wall the inbound docks stand on")
    front_width: int = Field(3, ge=1, description="depth of the open area between stations and racks")
    outbound_stations: int = Field(2, ge=0, description="outbound pick stations")
    inbound_stations: int = Field(1, ge=0, description="inbound docks")
    station_cells: int = Field(2, ge=1, description="hand-over cells per station (its capacity)")
    homes: int = Field(0, ge=0, description="robot home cells in the open front area (0 = one per robot, placed by the simulator)")


class LayoutConfig(Strict):
    """Where the grid comes from: exactly one of ``map``, ``text``, ``generate``."""
    map: str | None = Field(None, description="MovingAI .map or layout-text file, relative to the scenario file")
    text: str | None = Field(None, description="the layout inline, in the project's layout text")
    generate: GenerateConfig | None = Field(None, description="a generated rack-and-aisle warehouse")
    slot_capacity: int = Field(50, ge=1, description="units each storage slot holds")
    outbound_stations: int = Field(2, ge=0, description="outbound stations derived on a MovingAI map")
    inbound_stations: int = Field(1, ge=0, description="inbound docks derived on a MovingAI map")

    @model_validator(mode="after")
    def _one_source(self):
        given = [k for k in ("map", "text", "generate") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of map, text, generate (got {', '.join(given) or 'none'})")
        return self


class StorageConfig(Strict):
    """Initial stock and the SKU catalogue."""
    initial_fill: float = Field(0.5, ge=0, le=1, description="share of total slot capacity filled at t=0")
    skus: int = Field(200, ge=1, description="number of distinct SKUs")
    popularity: Literal["uniform", "zipf"] = Field("zipf", description="SKU demand distribution")
    zipf_s: float = Field(1.0, ge=0, description="Zipf exponent (0 = uniform; about 1 gives 80-20 demand)")


class StationConfig(Strict):
    """Service at the stations."""
    pick_service_s: float = Field(8.0, ge=0, description="mean hand-over time at an outbound station")
    dock_service_s: float = Field(6.0, ge=0, description="mean load time at an inbound dock")
    service_cv: float = Field(0.3, ge=0, description="coefficient of variation of service times (gamma)")


class RobotConfig(Strict):
    """The robot fleet."""
    count: int = Field(10, ge=0, description="number of robots")
    speed: float = Field(1.0, gt=0, description="cells per second")
    pick_s: float = Field(4.0, ge=0, description="time to take units from a slot")
    drop_s: float = Field(4.0, ge=0, description="time to put units into a slot")
    patience_s: float = Field(3.0, gt=0, description="wait for a taken cell before replanning")
    dispatch: Literal["nearest", "fifo"] = Field("nearest", description="task assignment rule")
    station_wip: int = Field(3, ge=1, description="robots heading to one station at most, per hand-over cell")
    return_home: bool = Field(True, description="idle robots drive back to their home cell")


class HumanConfig(Strict):
    """People walking the aisles (obstacles for robots)."""
    count: int = Field(0, ge=0, description="number of humans")
    speed: float = Field(0.8, gt=0, description="cells per second")
    pause_s: tuple[float, float] = Field((2.0, 10.0), description="uniform pause at each waypoint [min, max]")
    patience_s: float = Field(4.0, gt=0, description="wait for a taken cell before choosing a new waypoint")

    @model_validator(mode="after")
    def _pause_order(self):
        lo, hi = self.pause_s
        if lo < 0 or hi < lo:
            raise ValueError("pause_s must be [min, max] with 0 <= min <= max")
        return self


class SafetyConfig(Strict):
    """Protective field around moving robots."""
    protective_distance: int = Field(1, ge=0, description="cells (Chebyshev) around a robot; a human inside is a near miss")


class ProfilePoint(Strict):
    """One point of a rate profile."""
    t_s: float = Field(..., ge=0, description="time within the period")
    factor: float = Field(..., ge=0, description="rate multiplier at t_s (piecewise linear between points)")


class OutboundConfig(Strict):
    """Customer orders: a (thinned) Poisson process."""
    rate_per_hour: float = Field(60.0, ge=0, description="mean orders per hour")
    lines: Literal["b2c", "b2b"] = Field("b2c", description="lines-per-order preset: b2c mean ~1.5, b2b heavy-tailed")
    profile: list[ProfilePoint] = Field(default_factory=list, description="time-varying rate (empty = constant)")
    period_s: float = Field(86400.0, gt=0, description="the profile repeats with this period")

    @model_validator(mode="after")
    def _profile_in_period(self):
        bad = [p.t_s for p in self.profile if p.t_s >= self.period_s]
        if bad:
            raise ValueError(f"profile point t_s {bad[0]} must be below period_s {self.period_s}")
        return self


class InboundConfig(Strict):
    """Deliveries to put away: their own Poisson stream."""
    rate_per_hour: float = Field(20.0, ge=0, description="mean deliveries per hour")
    qty_mean: float = Field(4.0, ge=1, description="mean units per delivery (1 + Poisson)")


class BacklogConfig(Strict):
    """Closed backlog: always this many open orders (capacity tests)."""
    open_orders: int = Field(20, ge=1, description="open orders kept in the system")
    inbound_share: float = Field(0.25, ge=0, le=1, description="share of replacement orders that are deliveries")


class ReplayConfig(Strict):
    """Replay of an order log."""
    file: str = Field(..., description="order log CSV t,order,sku,qty,kind, relative to the scenario file")


class OrdersConfig(Strict):
    """The order streams."""
    mode: Literal["stream", "backlog", "replay"] = Field("stream", description="stream, closed backlog or replay")
    outbound: OutboundConfig = Field(default_factory=OutboundConfig)
    inbound: InboundConfig = Field(default_factory=InboundConfig)
    backlog: BacklogConfig = Field(default_factory=BacklogConfig)
    replay: ReplayConfig | None = None

    @model_validator(mode="after")
    def _replay_file(self):
        if self.mode == "replay" and self.replay is None:
            raise ValueError("mode 'replay' needs replay.file")
        return self


ROUTING = ("astar", "astar-reserve", "dqn", "qtables")
SLOTTING = ("emptiest", "closest-open", "random", "abc", "maxspace-q")


class PolicyConfig(Strict):
    """The decision policies, by name."""
    routing: str = Field("astar", description="routing policy: " + ", ".join(ROUTING))
    slotting: str = Field("emptiest", description="slotting policy: " + ", ".join(SLOTTING))


class Scenario(Strict):
    """A whole simulation set-up."""
    name: str = Field("scenario", description="a short name")
    description: str = Field("", description="what question this scenario answers")
    seed: int = Field(1, ge=0, description="root seed of every random stream")
    duration_s: float = Field(3600.0, gt=0, description="simulated seconds")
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
    _source: str = PrivateAttr("<scenario>")
    _text_line: int = PrivateAttr(0)

    @model_validator(mode="after")
    def _warmup(self):
        if self.warmup_s >= self.duration_s:
            raise ValueError(f"key warmup_s: {self.warmup_s} must be below duration_s ({self.duration_s})")
        return self

    @property
    def base_dir(self) -> str:
        """Folder that relative paths in the scenario are read from."""
        return self._base_dir

    @property
    def source(self) -> str:
        """The file the scenario came from (for messages)."""
        return self._source

    @property
    def layout_text_line(self) -> int:
        """File line of the ``layout.text`` key (0 if unknown): inline layout errors name file lines."""
        return self._text_line

    def path(self, relative: str) -> Path:
        """A path given in the scenario, resolved against its folder."""
        p = Path(relative)
        return p if p.is_absolute() else Path(self.base_dir) / p


def _parse_value(text: str) -> Any:
    """A ``--set`` value: YAML scalar or flow collection."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def apply_overrides(data: dict, overrides: list[str], source: str) -> dict:
    """Apply ``KEY=VALUE`` dotted overrides to raw scenario data."""
    for item in overrides:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--set {item!r}: expected KEY=VALUE, e.g. robots.count=50")
        parts = key.strip().split(".")
        node = data
        for i, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise InputError(f"--set {key}: {'.'.join(parts[:i + 1])} is not a section")
            node = child
        if parts[:2] == ["layout", "map"] or parts[:2] == ["layout", "text"] or parts[:2] == ["layout", "generate"]:
            for other in ("map", "text", "generate"):
                if other != parts[1]:
                    data.get("layout", {}).pop(other, None)
        value = _parse_value(value)
        if parts in (["layout", "map"], ["orders", "replay", "file"]) and isinstance(value, str):
            value = str(Path(value).absolute())  # a path typed on the command line is relative to the cwd
        node[parts[-1]] = value
    return data


def _key_line(text: str, loc: tuple) -> int | None:
    """Line (1-based) of a dotted key in YAML *text*, if it can be found."""
    try:
        node = yaml.compose(text)
    except yaml.YAMLError:
        return None
    line = None
    for part in loc:
        if isinstance(node, yaml.MappingNode):
            hit = next(((k, v) for k, v in node.value if k.value == str(part)), None)
            if hit is None:
                break
            line, node = hit[0].start_mark.line + 1, hit[1]
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int) and part < len(node.value):
            node = node.value[part]
            line = node.start_mark.line + 1
        else:
            break
    return line


def format_validation(err: ValidationError, source: str, text: str = "") -> str:
    """One line per pydantic error: file, line, dotted key, message."""
    out = []
    for e in err.errors():
        loc = tuple(p for p in e["loc"] if not (isinstance(p, str) and p.startswith("function-")))
        key = ".".join(str(p) for p in loc)
        line = _key_line(text, loc) if text else None
        where = f"{source}, line {line}" if line else source
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        out.append(f"{where}: key {key}: {msg}" if key else f"{where}: {msg}")
    return "\n".join(out)


def scenario_from_dict(data: dict, source: str = "<scenario>", base_dir: str = ".", text: str = "") -> Scenario:
    """Validate raw data into a Scenario; errors become InputError."""
    if not isinstance(data, dict):
        raise InputError(f"{source}: a scenario is a YAML mapping of keys, got {type(data).__name__}")
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as err:
        raise InputError(format_validation(err, source, text)) from None
    scenario._base_dir = base_dir
    scenario._source = source
    return scenario


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Read and validate a scenario YAML file, then apply ``--set`` overrides."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise InputError(f"{path}: cannot read the scenario: {err.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f", line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err)
        raise InputError(f"{path}{where}: broken YAML: {problem}") from None
    if data is None:
        raise InputError(f"{path}: the scenario file is empty")
    if overrides:
        if not isinstance(data, dict):
            raise InputError(f"{path}: a scenario is a YAML mapping of keys")
        data = apply_overrides(data, overrides, str(path))
        text = ""  # line numbers no longer match the file
    scenario = scenario_from_dict(data, str(path), str(path.parent), text)
    if text and scenario.layout.text is not None:
        scenario._text_line = _key_line(text, ("layout", "text")) or 0
    return scenario


def dump_scenario(scenario: Scenario) -> str:
    """The fully resolved scenario as YAML (paths made absolute)."""
    data = scenario.model_dump(mode="json", exclude_none=True)
    layout = data["layout"]
    if "map" in layout:
        layout["map"] = str(scenario.path(layout["map"]).resolve())
    if data["orders"].get("replay"):
        data["orders"]["replay"]["file"] = str(scenario.path(data["orders"]["replay"]["file"]).resolve())
    return yaml.safe_dump(data, sort_keys=False)
