"""The event catalogue: the columns of the event log, and every event the simulator logs with the columns it fills.

Every row has ``t`` and ``event``; ``role`` comes with ``agent`` (the event
log fills it in from the agent's ``spawn``). A new event is one entry in
``EVENTS``, a new column one in ``LOG_COLUMNS``: ``check_events`` (part of
``invariants.check_log``; the event log runs it on every row group in strict
mode, which the tests turn on) finds events that are not catalogued and
columns an event fills without declaring them.

Energy (``robots.battery``) is in the log without columns of its own: a
robot's moves are its ``move`` rows; it is loaded while the ``qty`` of its
``pick`` and ``receive`` rows exceeds that of its ``handover`` and ``drop``
rows; it idles outside ``task_assigned`` .. ``task_done`` and charges from
``charge_start`` to ``charge_end``. With the battery's parameters that is
enough to recompute its charge (:mod:`warehouse_ops.energy_check`). ``markdown_table`` and
``columns_table`` render the reference for the docs.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import pyarrow as pa

if TYPE_CHECKING:  # the type only: the catalogue does not need pandas to load
    import pandas as pd


@dataclass(frozen=True)
class Column:
    """One column of ``events.parquet``."""
    name: str
    type: pa.DataType
    meaning: str


LOG_COLUMNS = (
    Column("t", pa.float64(), "simulated seconds since the start, non-decreasing in row order"),
    Column("event", pa.dictionary(pa.int8(), pa.string()), "what happened: one of the events below"),
    Column("agent", pa.dictionary(pa.int32(), pa.string()),
           "the agent it happened to (`robot-N`, `human-N`); empty for events of the warehouse"),
    Column("x", pa.int32(), "column of the agent's cell after the event (of the slot's access cell for `slot` "
           "and `stock`)"),
    Column("y", pa.int32(), "row of that cell, (0, 0) top-left"),
    Column("order", pa.string(), "the outbound order or inbound delivery"),
    Column("slot", pa.dictionary(pa.int32(), pa.string()), "the storage slot"),
    Column("qty", pa.int32(), "units (a slot's capacity for `slot`, the number of lines for `order_arrived`)"),
    Column("sku", pa.dictionary(pa.int32(), pa.string()), "the stock-keeping unit"),
    Column("kind", pa.dictionary(pa.int8(), pa.string()),
           "the order kind (`outbound`, `inbound`), or the task kind (`pick`, `putaway`)"),
    Column("other", pa.dictionary(pa.int32(), pa.string()), "the agent that held a wanted cell, the human of a "
           "near miss or safety stop, or the rest of a deadlock cycle"),
    Column("value", pa.float64(), "a number some events carry: the separation of a near miss (cells), the "
           "length of a deadlock cycle, the new heading of a turn (degrees), the due time of an order (s), a robot's state of charge (0..1)"),
    Column("role", pa.dictionary(pa.int8(), pa.string()),
           "the agent's role, `robot` or `human`: given on its `spawn`, filled in on every row of the agent"),
)
"""The columns of the event log, in order (CONTRACT's first, then ours)."""

SCHEMA = pa.schema([(c.name, c.type) for c in LOG_COLUMNS])
COLUMNS = tuple(SCHEMA.names)
ROLES = ("robot", "human")
"""The roles an agent can have (the ``role`` column)."""
ROBOT, HUMAN = ROLES


@dataclass(frozen=True)
class Event:
    """One kind of row in the event log."""
    name: str
    """the ``event`` column's value"""
    meaning: str
    """what happened, in one plain sentence"""
    columns: tuple[str, ...] = ()
    """the columns it may fill besides ``t`` and ``event`` (``role`` comes with ``agent``)"""

    def allowed(self) -> frozenset[str]:
        """Every column a row of this event may fill."""
        return frozenset(("t", "event") + self.columns + (("role",) if "agent" in self.columns else ()))


AGENT = ("agent", "x", "y")
"""An event of an agent at its cell."""

def _catalogue(*events: Event) -> dict[str, Event]:
    """The events by name; a name given twice, or an undeclared column, is a mistake in this file."""
    out: dict[str, Event] = {}
    for e in events:
        unknown = set(e.columns) - set(COLUMNS)
        if e.name in out or unknown:
            raise ValueError(f"event {e.name!r}: given twice or fills unknown columns {sorted(unknown)}")
        out[e.name] = e
    return out


EVENTS: dict[str, Event] = _catalogue(
    Event("spawn", "An agent is placed at (x, y); `role` says whether it is a robot or a human.", AGENT),
    Event("move", "An agent enters (x, y); it holds that cell until its next move.", AGENT),
    Event("turn", "A robot starts a 90-degree turn on the spot at (x, y); `value` is its new heading in degrees "
          "(0 north = decreasing y, 90 east, 180 south, 270 west); only with `robots.turn_s` > 0.", AGENT + ("value",)),
    Event("wait", "An agent waits for a taken cell (`other` holds it) or for a station cell.",
          AGENT + ("order", "other")),
    Event("blocked", "A move was refused: the patience ran out, or a learned policy chose a taken cell.",
          AGENT + ("other",)),
    Event("replan", "A robot plans again around the cell it could not enter (`other` holds it).",
          AGENT + ("other",)),
    Event("deadlock", "A wait-for cycle was detected (`other` = the rest of it, `value` = its length); "
          "the back-off move follows.", AGENT + ("other", "value")),
    Event("policy_fallback", "A learned routing policy ran out of its step budget; `astar` drives the rest "
          "of the trip.", AGENT),
    Event("safety_stop", "A robot stops before a cell within the protective distance of a human (`other`); "
          "only with `safety.stop`.", AGENT + ("other",)),
    Event("near_miss", "A robot and a human (`other`) come within the protective distance, once per "
          "encounter; `value` is their separation in cells.", AGENT + ("other", "value")),
    Event("slot", "A storage slot exists (at t = 0); `qty` is its capacity.", ("x", "y", "slot", "qty")),
    Event("stock", "A slot's initial stock: `qty` units of `sku` (at t = 0).", ("x", "y", "slot", "qty", "sku")),
    Event("order_arrived", "An outbound order or inbound delivery enters the system; `qty` is its number "
          "of lines, `value` its due time (absolute, s; empty when it has none).", ("order", "kind", "qty", "value")),
    Event("order_completed", "An order or delivery leaves the system, done.", ("order", "kind")),
    Event("stockout", "An order line found too little stock: `qty` units of `sku` are missing.",
          ("order", "sku", "qty")),
    Event("putaway_rejected", "A delivery line found no slot with room: its `qty` units of `sku` are turned "
          "away.", ("order", "sku", "qty")),
    Event("task_assigned", "A robot takes a task (`kind` pick or putaway) for `order`: `qty` units of `sku` "
          "at `slot`. A tote trip logs one per line, at one instant, in the order it will pick them.",
          AGENT + ("order", "slot", "qty", "sku", "kind")),
    Event("pick", "A robot takes `qty` units of `sku` from `slot`.", AGENT + ("order", "slot", "qty", "sku")),
    Event("handover", "A robot hands a line's units over at an outbound station (a tote: one per line, at one "
          "instant).", AGENT + ("order", "qty", "sku")),
    Event("receive", "A robot is loaded with a delivery's units at an inbound dock.", AGENT + ("order", "qty", "sku")),
    Event("drop", "A robot puts `qty` units of `sku` into `slot`.", AGENT + ("order", "slot", "qty", "sku")),
    Event("task_done", "A robot finishes its task (a tote trip: one per line, at one instant).",
          AGENT + ("order", "kind")),
    Event("goal_reached", "Lifelong mode: a robot reaches its goal cell.", AGENT),
    Event("charger", "A battery charger exists at (x, y) (at t = 0).", ("x", "y")),
    Event("charge_request", "A robot needs a charger (`robots.battery`): it leaves the idle robots; `value` is its "
          "state of charge (0..1).", AGENT + ("value",)),
    Event("charge_assigned", "A charger is the robot's (at once if one is free, else when the first comes free); "
          "it drives there; `value` is its state of charge.", AGENT + ("value",)),
    Event("charge_start", "A robot starts charging on the charger at (x, y); `value` is its state of charge.",
          AGENT + ("value",)),
    Event("charge_end", "A robot is charged (to `robots.battery.high`) and leaves the charger; `value` is its state "
          "of charge.", AGENT + ("value",)),
    Event("battery_empty", "A robot's battery ran flat: it holds (x, y) and is out of the run; `value` is its state "
          "of charge (0, or just below after its last move).", AGENT + ("value",)),
    Event("end", "The end of simulated time."),
)
"""Every event the simulator logs, by name."""


def check_events(df: pd.DataFrame) -> list[str]:
    """Events of an event DataFrame that are not catalogued, or fill columns they do not declare."""
    if df.empty:
        return []
    names = df["event"].astype(str)
    used = df.notna().groupby(names.to_numpy(), sort=True).any()
    problems = []
    for name, row in used.iterrows():
        event = EVENTS.get(name)
        if event is None:
            problems.append(f"event {name!r} is not in the event catalogue")
            continue
        extra = sorted(set(row.index[row.to_numpy(bool)]) - event.allowed())
        if extra:
            problems.append(f"event {name!r} fills {', '.join(extra)}, which it does not declare")
    return problems


def markdown_table() -> str:
    """The events as a Markdown table: name, meaning, the columns it fills."""
    lines = ["| event | meaning | columns |", "|---|---|---|"]
    for e in EVENTS.values():
        columns = ", ".join(f"`{c}`" for c in e.columns) or "–"
        lines.append(f"| `{e.name}` | {e.meaning} | {columns} |")
    return "\n".join(lines) + "\n"


TYPE_NAMES = {"double": "float64"}
"""Arrow's names that the docs write as numpy's."""


def columns_table() -> str:
    """The columns of ``events.parquet`` as a Markdown table: name, type, meaning."""
    lines = ["| column | type | meaning |", "|---|---|---|"]
    for c in LOG_COLUMNS:
        kind = "string (dictionary)" if pa.types.is_dictionary(c.type) else TYPE_NAMES.get(str(c.type), str(c.type))
        lines.append(f"| `{c.name}` | {kind} | {c.meaning} |")
    return "\n".join(lines) + "\n"
