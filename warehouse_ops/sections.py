"""The sections of a scenario (layout, storage, stations, robots, humans, safety, orders, policies): one
pydantic model each, strict and bounded.

Types are strict: ``true`` is not a number and ``"10"`` is not an integer (an
integer is a float); every float is finite; counts, sizes and times are
bounded by :mod:`.limits` (checked before any work they would cause).
"""
from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from . import limits
from .catalogue import DISPATCH, ROUTING, SLOTTING
from .catalogue import settings_model as _settings_model
from .errors import InputError
from .generate import layout_size
from .overrides import KeyedError
from .strict import Limited, Strict

MAX_SEED = 2**63 - 1
"""seeds are stored as int64 in results"""


def _known(registry, name: str) -> str:
    """*name*, checked to be in the catalogue *registry* (an unknown name lists the known ones)."""
    try:
        registry.get(name)
    except InputError as err:
        raise ValueError(str(err)) from None
    return name


def _names(registry) -> str:
    """The built-in names of a catalogue, for field descriptions."""
    return ", ".join(registry.builtin)


def _step(value: float, what: str) -> float:
    """*value* seconds of a repeated step, at least the ``time_step_s`` limit."""
    problem = limits.breach("time_step_s", value)
    if problem:
        raise ValueError(f"{what}{problem}")
    return value


def _speed(value: float) -> float:
    """*value* cells/s, whose move time keeps to ``time_step_s``."""
    _step(1.0 / value, f"{value:g} cells/s is a move every {1.0 / value:g} s: ")
    return value


def _seconds(value: float) -> float:
    """*value* seconds of a repeated step, at least the ``time_step_s`` limit."""
    return _step(value, "")


_speed.limit = _seconds.limit = "time_step_s"  # the docs' scenario reference names it


def Step(inverse: bool = False):
    """An annotation: a repeated step in seconds (or, *inverse*, a speed in cells/s) keeps to ``time_step_s``."""
    return AfterValidator(_speed if inverse else _seconds)


class GenerateConfig(Strict):
    """Parametric rack-and-aisle warehouse (see ``generate.py``)."""
    rack_rows: int = Field(4, ge=1, description="rows of racks, top to bottom")
    rack_blocks: int = Field(4, ge=1, description="rack blocks per row, left to right")
    rack_length: int = Field(10, ge=1, description="cells per rack block along x")
    rack_depth: int = Field(2, ge=1, le=2, description="1 = single rack row, 2 = back-to-back racks")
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
    chargers: int = Field(0, ge=0, description="battery chargers (`C`) along the dock-side wall, evenly spaced, "
                          "clear of the docks (needs front_width >= 2)")

    @model_validator(mode="after")
    def _size(self):
        """The grid it would draw keeps to the ``grid_cells`` limit (checked before drawing it)."""
        width, height = layout_size(self)
        problem = limits.breach("grid_cells", width * height)
        if problem:
            raise ValueError(f"the grid would be {width:,} x {height:,} cells: {problem}")
        return self


class SlotCapacity(Strict):
    """One rack cell whose slot holds another number of units than ``slot_capacity``."""
    x: int = Field(..., ge=0, description="column of the rack cell")
    y: int = Field(..., ge=0, description="row of the rack cell")
    capacity: Annotated[int, Limited("slot_units")] = Field(..., ge=1, description="units this slot holds")


class LayoutConfig(Strict):
    """Where the grid comes from: exactly one of ``map``, ``text``, ``generate``."""
    map: str | None = Field(None, description="MovingAI .map or layout-text file, relative to the scenario file")
    text: str | None = Field(None, description="the layout inline, in the project's layout text")
    generate: GenerateConfig | None = Field(None, description="a generated rack-and-aisle warehouse")
    slot_capacity: Annotated[int, Limited("slot_units")] = Field(50, ge=1, description="units each storage slot holds")
    slot_capacities: list[SlotCapacity] = Field(
        default_factory=list, description="rack cells {x, y, capacity} whose slots hold another number of units "
        "(a cell that is not an R is an error naming the entry, e.g. layout.slot_capacities.1)")
    outbound_stations: int = Field(2, ge=0, description="outbound stations derived on a MovingAI map")
    inbound_stations: int = Field(1, ge=0, description="inbound docks derived on a MovingAI map")
    chargers: int = Field(0, ge=0, description="battery chargers derived on a layout without `C` cells (a MovingAI "
                          "map, say): free cells nearest the map's edge, on open floor, clear of stations, slot "
                          "access cells and each other")

    @model_validator(mode="after")
    def _one_source(self):
        given = [k for k in ("map", "text", "generate") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of map, text, generate (got {', '.join(given) or 'none'})")
        return self


class StorageConfig(Strict):
    """Initial stock and the SKU catalogue."""
    initial_fill: float = Field(0.5, ge=0, le=1, description="share of total slot capacity filled at t=0")
    skus: Annotated[int, Limited("skus")] = Field(200, ge=1, description="number of distinct SKUs")
    popularity: Literal["uniform", "zipf"] = Field("zipf", description="SKU demand distribution")
    zipf_s: float = Field(1.0, ge=0, description="Zipf exponent (0 = uniform; 1 over 200 SKUs puts about "
                          "73% of demand on the top 20%)")


class StationConfig(Strict):
    """Service at the stations."""
    pick_service_s: float = Field(8.0, ge=0, description="mean hand-over time at an outbound station")
    dock_service_s: float = Field(6.0, ge=0, description="mean load time at an inbound dock")
    service_cv: float = Field(0.3, ge=0, le=100, description="coefficient of variation of service times (gamma; 0 = "
                              "fixed)")

    @field_validator("service_cv")
    @classmethod
    def _cv(cls, cv: float) -> float:
        if 0 < cv < 1e-6:
            raise ValueError(f"{cv:g} is too small for a gamma distribution: use 0 for fixed service times")
        return cv


class BatteryConfig(Strict):
    """A robot's battery: what moving and standing by cost, how fast it charges, when it goes to charge."""
    capacity: float = Field(..., gt=0, description="energy a full battery holds (energy units; robots start full)")
    per_cell: float = Field(..., ge=0, description="energy per cell moved empty")
    per_cell_loaded: float | None = Field(None, ge=0, description="energy per cell moved carrying a line (from its "
                                          "pick or receive to its hand-over or drop); none: per_cell")
    idle_per_s: float = Field(0.0, ge=0, description="energy per second without a task and off a charger "
                              "(parked, queueing for a charger, driving to one)")
    charge_per_s: float = Field(..., gt=0, description="energy a charger puts in per second")
    low: float = Field(0.2, ge=0, le=1, description="share of capacity at or below which a robot goes to charge "
                       "(checked after each task, and while it idles)")
    high: float = Field(0.8, gt=0, le=1, description="share of capacity at which a robot leaves the charger")
    near_cells: int = Field(10, ge=0, description="charging opportunistic: an idle robot below high tops up at a "
                            "free charger at most this many cells away")
    task_margin: float = Field(1.25, ge=0, description="before a task a robot charges first (the task goes back to "
                               "the dispatcher) unless its charge covers this many times the task's legs and the way "
                               "on to the nearest charger (true path lengths); 0: no check, it charges only at low")

    @model_validator(mode="after")
    def _shares(self):
        if self.low >= self.high:
            raise KeyedError(("low",), f"must be below high ({self.low:g} >= {self.high:g})")
        return self

    @property
    def loaded(self) -> float:
        """Energy per cell moved carrying a line."""
        return self.per_cell if self.per_cell_loaded is None else self.per_cell_loaded


class RobotConfig(Strict):
    """The robot fleet."""
    count: Annotated[int, Limited("robots")] = Field(10, ge=0, description="number of robots")
    speed: Annotated[float, Step(inverse=True)] = Field(1.0, gt=0, description="cells per second (top speed)")
    turn_s: float = Field(0.0, ge=0, description="seconds per 90-degree turn on the spot (logged `turn`); 0: turns "
                          "are free")
    accel: float | None = Field(None, gt=0, description="cells/s^2: a straight run speeds up from rest to `speed` "
                                "and brakes to stand before a turn or the goal; none: instant speed")
    pick_s: float = Field(4.0, ge=0, description="time to take units from a slot")
    drop_s: float = Field(4.0, ge=0, description="time to put units into a slot")
    patience_s: Annotated[float, Step()] = Field(3.0, gt=0, description="wait for a taken cell before replanning")
    dispatch: str = Field("nearest", description="task assignment rule: " + _names(DISPATCH))
    station_wip: int = Field(3, ge=1, description="robots heading to one station at most, per hand-over cell")
    tote_capacity: int = Field(1, ge=1, description="order lines a robot carries on one trip (its tote); with "
                               "`orders.batching` `order` or `wave` it picks up to this many lines before the "
                               "station. 1: one line per trip")
    return_home: bool = Field(True, description="idle robots drive back to their home cell")
    battery: BatteryConfig | None = Field(None, description="the energy model (needs chargers); none: robots never "
                                          "run flat")
    charging: Literal["threshold", "opportunistic"] = Field(
        "threshold", description="threshold: a robot charges when its battery is at or below low; opportunistic: "
        "also when it idles below high within battery.near_cells of a free charger")

    @field_validator("dispatch")
    @classmethod
    def _dispatch(cls, name: str) -> str:
        return _known(DISPATCH, name)


class HumanZone(Strict):
    """A rectangle of the floor (inclusive cell coordinates) and the humans who keep to it."""
    x0: int = Field(..., ge=0, description="left column")
    y0: int = Field(..., ge=0, description="top row")
    x1: int = Field(..., ge=0, description="right column (inclusive)")
    y1: int = Field(..., ge=0, description="bottom row (inclusive)")
    count: int = Field(1, ge=0, description="humans who walk only within this rectangle")

    @model_validator(mode="after")
    def _corners(self):
        if self.x1 < self.x0 or self.y1 < self.y0:
            raise ValueError(f"need x0 <= x1 and y0 <= y1 (got x {self.x0}..{self.x1}, y {self.y0}..{self.y1})")
        return self


def _limited_len(name: str, items: list) -> list:
    """*items*, whose number keeps to the limit *name*."""
    problem = limits.breach(name, len(items))
    if problem:
        raise ValueError(f"its entries: {problem}")
    return items


def _min_max(value: Any) -> Any:
    """A number means a fixed time: [v, v]."""
    return (value, value) if isinstance(value, (int, float)) and not isinstance(value, bool) else value


def _check_min_max(name: str, pair: tuple[float, float]) -> None:
    lo, hi = pair
    if lo < 0 or hi < lo:
        raise ValueError(f"{name} must be [min, max] with 0 <= min <= max")


class HumanConfig(Strict):
    """People walking the aisles (obstacles for robots)."""
    count: Annotated[int, Limited("humans")] = Field(
        0, ge=0, description="number of humans; with zones, leave it out to take the sum of the zone counts (if "
        "given, it must equal that sum)")
    model: Literal["random", "picker"] = Field(
        "random", description="random: walk between random waypoints; picker: walk to a random slot's access "
        "cell, pause pick_s, walk to a free cell next to a random outbound station, pause pause_s, repeat")
    speed: Annotated[float, Step(inverse=True)] = Field(0.8, gt=0, description="cells per second")
    pause_s: tuple[float, float] = Field((2.0, 10.0), strict=False, description="uniform pause at each waypoint "
                                         "[min, max] (picker: at the station)")
    pick_s: tuple[float, float] = Field((5.0, 15.0), strict=False, description="picker: uniform pause at a pick "
                                        "location [min, max]; a single number means a fixed time")
    patience_s: Annotated[float, Step()] = Field(4.0, gt=0, description="wait for a taken cell before choosing a "
                                                 "new waypoint")
    zones: Annotated[list[HumanZone], AfterValidator(lambda z: _limited_len("zones", z))] = Field(
        default_factory=list, description="rectangles {x0, y0, x1, y1, count}: each zone's humans are placed and "
        "walk only inside it (empty = the whole floor)")

    @field_validator("pick_s", mode="before")
    @classmethod
    def _fixed_pick(cls, value: Any) -> Any:
        """A single number is a fixed pick time."""
        return _min_max(value)

    @model_validator(mode="before")
    @classmethod
    def _count_from_zones(cls, data: Any) -> Any:
        """With zones and no count, count is the sum of the zone counts."""
        zones = data.get("zones") if isinstance(data, dict) else None
        if isinstance(zones, list) and zones and "count" not in data:
            counts = [z.get("count", 1) if isinstance(z, dict) else getattr(z, "count", None) for z in zones]
            if all(isinstance(c, int) and not isinstance(c, bool) for c in counts):
                data = {**data, "count": sum(counts)}  # bad counts: left to the field checks
        return data

    @model_validator(mode="after")
    def _checks(self):
        _check_min_max("pause_s", self.pause_s)
        _check_min_max("pick_s", self.pick_s)
        if self.zones:
            total = sum(z.count for z in self.zones)
            if total != self.count:
                raise ValueError(f"humans.count ({self.count}) must equal the sum of the humans.zones counts "
                                 f"({total}); leave humans.count out to take that sum")
        return self


class SafetyConfig(Strict):
    """Protective field around moving robots.

    The protective distance approximates a robot's stopping envelope,
    r = v * response_s + v**2 / (2 * brake_decel) + margin_cells (cells, v =
    robots.speed in cells/s), rounded up to whole cells; without
    ``brake_decel`` the robots brake at ``robots.accel`` when that is given.
    """
    protective_distance: Annotated[int, Limited("protective_distance")] = Field(
        1, ge=0, description="cells (Chebyshev) around a robot; a human inside is a near miss. It approximates "
        "r = v*response_s + v^2/(2*brake_decel) + margin_cells (v = robots.speed), rounded up: given explicitly it "
        "wins, else it is computed from response_s and brake_decel (or robots.accel) when they are given, else 1")
    response_s: float | None = Field(None, ge=0, description="robot reaction time t_response, s (for the formula)")
    brake_decel: float | None = Field(None, gt=0, description="robot braking deceleration a_brake, cells/s^2 (for the "
                                      "formula; robots.accel when left out and given)")
    margin_cells: float | None = Field(None, ge=0, description="extra margin, cells (for the formula; 0 if left out)")
    stop: bool = Field(False, description="safety stops: a robot does not enter a cell within the protective "
                       "distance of a human; it waits (rechecking) for at most its patience, then moves as usual")
    recheck_s: Annotated[float, Step()] = Field(0.5, gt=0, description="how often a robot in a safety stop looks "
                                                "again, s")

    @model_validator(mode="after")
    def _formula(self):
        """The formula's keys come with response_s (and brake_decel or robots.accel: checked with the robots)."""
        gap = self.formula_gap(brakes=True)
        if gap:
            raise ValueError(gap)
        return self

    def formula_gap(self, brakes: bool) -> str | None:
        """What the formula's keys lack: response_s, and brake_decel unless *brakes* (robots.accel is given); None if nothing."""
        given = [k for k in ("response_s", "brake_decel", "margin_cells") if getattr(self, k) is not None]
        if given and (self.response_s is None or (self.brake_decel is None and not brakes)):
            return (f"the protective-distance formula needs both response_s and brake_decel, or robots.accel for "
                    f"the braking (got {', '.join(given)})")
        return None

    def formula_distance(self, speed: float, accel: float | None = None) -> int | None:
        """Cells of r = v*t_response + v^2/(2*a_brake) + margin, rounded up (a_brake: brake_decel, else *accel*);
        None without the formula's fields."""
        decel = self.brake_decel if self.brake_decel is not None else accel
        if self.response_s is None or decel is None:
            return None
        r = speed * self.response_s + speed ** 2 / (2 * decel) + (self.margin_cells or 0.0)
        problem = limits.breach("protective_distance", r)
        if problem:  # inf included
            raise KeyedError(("safety", "response_s"), f"the formula gives a protective distance of {problem}")
        return int(math.ceil(round(r, 9)))


class ProfilePoint(Strict):
    """One point of a rate profile."""
    t_s: float = Field(..., ge=0, description="time within the period")
    factor: float = Field(..., ge=0, description="rate multiplier at t_s (piecewise linear between points)")


class OutboundConfig(Strict):
    """Customer orders: a (thinned) Poisson process."""
    rate_per_hour: float = Field(60.0, ge=0, description="mean orders per hour")
    lines: Literal["b2c", "b2b"] = Field("b2c", description="lines per order: b2c 1 + Poisson(0.5) (mean 1.5); b2b "
                                                 "heavy-tailed, min(50, 1 + floor(LogNormal(1, 1))) (mean about 4.95, "
                                                 "median 3)")
    profile: list[ProfilePoint] = Field(default_factory=list, description="time-varying rate: points {t_s, factor}, "
                                        "piecewise linear, cyclic over period_s, sampled by thinning (empty = "
                                        "constant)")
    period_s: float = Field(86400.0, gt=0, description="the profile repeats with this period")
    due_s: float | None = Field(None, gt=0, description="each order is due this many seconds after its arrival "
                                "(none = no due times; in replay mode only when the order log has no due column)")

    @model_validator(mode="after")
    def _profile_in_period(self):
        bad = [p.t_s for p in self.profile if p.t_s >= self.period_s]
        if bad:
            raise ValueError(f"profile point t_s {bad[0]} must be below period_s {self.period_s}")
        return self


class InboundConfig(Strict):
    """Deliveries to put away: their own Poisson stream."""
    rate_per_hour: float = Field(20.0, ge=0, description="mean deliveries per hour")
    qty_mean: Annotated[float, Limited("slot_units")] = Field(4.0, ge=1, description="mean units per delivery "
                                                                "(1 + Poisson)")


class BacklogConfig(Strict):
    """Closed backlog: always this many open orders (capacity tests)."""
    open_orders: Annotated[int, Limited("open_orders")] = Field(20, ge=1, description="open orders kept in the system")
    inbound_share: float = Field(0.25, ge=0, le=1, description="share of replacement orders that are deliveries")


class ReplayConfig(Strict):
    """Replay of an order log."""
    file: str = Field(..., description="order log CSV t,order,sku,qty,kind (kind: outbound or inbound; rows "
                      "of one order id are its lines), relative to the scenario file; an optional last column due "
                      "gives an order's absolute due time in s (the same on each of its rows, not before its t; "
                      "empty = none)")


class LifelongConfig(Strict):
    """Lifelong capacity mode (MAPF benchmarks): every robot always has a goal."""
    cells: str | None = Field(None, description="CSV kind,x,y of 'start' and 'goal' cells, relative to the scenario "
                              "file (default: starts = robot homes, goals = free cells beside racks)")
    generator: Literal["random", "pogema"] = Field(
        "random", description="how starts and goals are drawn: random (starts from the run's placement stream, "
        "each goal from the robot's own stream, never the cell it stands on) or pogema (POGEMA's lifelong "
        "generator from the run's seed: robot i starts where POGEMA's agent i starts and chases its goals in "
        "order; see docs/simulation.md)")


class LorrConfig(Strict):
    """League of Robot Runners mode: a LoRR 2023 problem's robots follow its roundrobin task lists."""
    problem: str | None = Field(None, description="the LoRR problem JSON (mapFile, agentFile, taskFile, teamSize, "
                                "...), relative to the scenario file; layout.map must be its map file")


class OrdersConfig(Strict):
    """The order streams."""
    mode: Literal["stream", "backlog", "replay", "lifelong", "lorr"] = Field(
        "stream", description="stream (Poisson), backlog (closed, always open_orders open), replay (an order log), "
        "lifelong (no orders: robots chase random goals), or lorr (no orders: robots follow a LoRR problem's tasks)")
    outbound: OutboundConfig = Field(default_factory=OutboundConfig)
    inbound: InboundConfig = Field(default_factory=InboundConfig)
    backlog: BacklogConfig = Field(default_factory=BacklogConfig)
    replay: ReplayConfig | None = None
    lifelong: LifelongConfig = Field(default_factory=LifelongConfig)
    lorr: LorrConfig = Field(default_factory=LorrConfig)
    batching: Literal["line", "order", "wave"] = Field(
        "line", description="how outbound lines share trips (up to `robots.tote_capacity` lines each): line (one "
        "line per trip), order (the lines of one order together, split when they overflow the tote), or wave "
        "(every `wave_s`, all open lines grouped by `wave_rule`); put-aways always go one per trip")
    wave_s: float | None = Field(None, gt=0, description="seconds between waves (needed by batching `wave`): the "
                                 "lines that arrived since the last wave wait for the next one")
    wave_rule: Literal["seed"] = Field(
        "seed", description="how a wave groups lines into trips: seed (nearest-neighbour seed batching: the "
        "oldest open line seeds a trip, which takes the line nearest to any of its picks until the tote is full)")

    @model_validator(mode="after")
    def _replay_file(self):
        if self.mode == "replay" and self.replay is None:
            raise ValueError("mode 'replay' needs replay.file")
        if self.mode == "lorr" and self.lorr.problem is None:
            raise KeyedError(("lorr", "problem"), "mode 'lorr' needs lorr.problem (a LoRR problem JSON)")
        return self

    @model_validator(mode="after")
    def _wave(self):
        if self.batching == "wave" and self.wave_s is None:
            raise KeyedError(("wave_s",), "batching 'wave' needs wave_s (seconds between waves)")
        return self


class PolicyConfig(Strict):
    """The decision policies, by name (from :mod:`.catalogue`), and the settings of each, by its settings key.

    Any other key is a policy's settings section, ``policies.<settings_key>``
    (``policies.reserve`` for ``astar-reserve``), validated by that policy's
    ``Settings`` model; the sections of the run's own policies are filled in
    with their defaults (so the resolved scenario shows them).
    """
    model_config = ConfigDict(**{**Strict.model_config, "extra": "allow"})
    routing: str = Field("astar", description="routing policy: " + _names(ROUTING))
    slotting: str = Field("emptiest", description="slotting policy: " + _names(SLOTTING))

    @field_validator("routing")
    @classmethod
    def _routing(cls, name: str) -> str:
        return _known(ROUTING, name)

    @field_validator("slotting")
    @classmethod
    def _slotting(cls, name: str) -> str:
        return _known(SLOTTING, name)

    @model_validator(mode="after")
    def _settings(self):
        """Each settings section validated by its policy's model; the run's own policies' sections defaulted."""
        extra = self.model_extra
        for key, value in list(extra.items()):
            model = _settings_model(key)
            if model is None:
                raise KeyedError((key,), "unknown key (neither routing, slotting nor the settings of a policy)")
            try:
                extra[key] = model.model_validate(value)
            except ValidationError as err:
                first = err.errors(include_url=False)[0]
                msg = "unknown key" if first["type"] == "extra_forbidden" else first["msg"].removeprefix("Value error, ")
                raise KeyedError((key, *first["loc"]), msg) from None
        for registry, name in ((ROUTING, self.routing), (SLOTTING, self.slotting)):
            key = registry.settings_key(name)
            model = registry.get(name).Settings
            if key not in extra and model.model_fields:
                extra[key] = model()
        return self

    def settings(self, registry, name: str):
        """The settings of policy *name* of the catalogue *registry* (its defaults when the scenario gives none)."""
        value = self.model_extra.get(registry.settings_key(name))
        return value if value is not None else registry.get(name).Settings()
