"""The KPI catalogue: one entry per KPI, from which ``kpis.json``, the verdicts, the reports and the docs come.

An entry (as POGEMA's metrics are) says what the KPI is called, its unit, what
it means in one sentence, which way is better (``higher``, ``lower``, or
``none``: then a verdict says only higher or lower), whether it is a headline
KPI (a row of the compare report's verdict table) or a compute cost (the
simulator's own running time: shown apart, never judged better or worse), a
plain note for readers, what it means when every replication has the same
value (``pinned``), the short lists it also shows in (``VIEWS``) and how it
is computed: a function of :class:`warehouse_ops.kpis.Measured`, the events
DataFrame with what several KPIs share computed once. Adding a KPI is adding an entry; ``kpis.json``
holds the entries in this order. Every KPI is measured over the window
[``warmup_s``, end].
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

if TYPE_CHECKING:  # the type only: kpis computes the KPIs from this catalogue
    from .kpis import Measured

HIGHER, LOWER, NONE = "higher", "lower", "none"
DIRECTIONS = (HIGHER, LOWER, NONE)
DIRECTION_WORDS = {HIGHER: "higher is better", LOWER: "lower is better", NONE: "neither direction is better"}

VIEWS = {
    "terminal": "the lines `compare` prints",
    "bars": "the compare report's bar charts",
    "sweep": "the sweep report's curves",
    "sweep_table": "the sweep report's table",
}
"""The short lists of KPIs, with where they show (every KPI is in kpis.json, summary.csv and the run report)."""


@dataclass(frozen=True)
class KPI:
    """One KPI: what it is, which way is better, and how it is computed from the event log."""
    name: str
    """its key in kpis.json and column in kpis.csv"""
    unit: str
    """what it counts or measures in (``share``: a fraction, shown as percent)"""
    meaning: str
    """what it says, in one plain sentence"""
    direction: str
    """``higher`` or ``lower`` is better, or ``none``"""
    compute: Callable[[Measured], float | int]
    """its value from the measured log"""
    headline: bool = False
    """a row of the compare report's verdict table"""
    views: tuple[str, ...] = ()
    """the short lists of ``VIEWS`` it also shows in"""
    compute_cost: bool = False
    """a measure of the simulator, not of the warehouse: the reports' compute-cost section, no verdict"""
    note: str = ""
    """a plain explanation the reports show beside the meaning"""
    pinned: str = ""
    """what it means when every replication of every policy has the same value"""


def _catalogue(*kpis: KPI) -> dict[str, KPI]:
    """The entries by name; a name given twice, a direction or view that does not exist, is a mistake here."""
    out: dict[str, KPI] = {}
    for k in kpis:
        if k.name in out or k.direction not in DIRECTIONS or not set(k.views) <= set(VIEWS) or \
                (k.compute_cost and (k.headline or k.direction != NONE)):
            raise ValueError(f"KPI {k.name!r}: given twice, an unknown direction or view, or a judged compute cost")
        out[k.name] = k
    return out


def _mean(values) -> float:
    return float(values.mean()) if len(values) else math.nan


CATALOGUE: dict[str, KPI] = _catalogue(
    KPI("orders_arrived", "orders", "Outbound orders and inbound deliveries that arrived in the window.", NONE,
        lambda m: m.count("order_arrived")),
    KPI("orders_completed", "orders", "Orders and deliveries that arrived in the window and were completed by the "
        "end.", HIGHER, lambda m: int(len(m.cycles)), headline=True),
    KPI("outbound_completed", "orders", "Completed outbound orders.", HIGHER,
        lambda m: int((m.cycles["kind"] == "outbound").sum())),
    KPI("inbound_completed", "orders", "Completed inbound deliveries.", HIGHER,
        lambda m: int((m.cycles["kind"] == "inbound").sum())),
    KPI("throughput_per_hour", "orders/h", "Completed orders per hour of the window.", HIGHER,
        lambda m: float(len(m.cycles) / m.span * 3600.0), headline=True,
        views=("terminal", "bars", "sweep", "sweep_table")),
    KPI("cycle_time_mean_s", "s", "Mean time from an order's arrival to its completion.", LOWER,
        lambda m: _mean(m.cycles["cycle_s"]), headline=True, views=("terminal", "bars", "sweep", "sweep_table")),
    KPI("cycle_time_p95_s", "s", "95th percentile of the cycle time.", LOWER,
        lambda m: float(np.percentile(m.cycles["cycle_s"], 95)) if len(m.cycles) else math.nan, headline=True,
        views=("terminal", "bars", "sweep", "sweep_table")),
    KPI("on_time_rate", "share", "Of the orders that arrived in the window and were due by its end, the share "
        "completed by their due time (one still open counts as late); empty without due times.", HIGHER,
        lambda m: _mean(m.dues["on_time"]), headline=True, views=("bars", "sweep", "sweep_table"),
        note="An order's due time is its order_arrived value (orders.outbound.due_s after arrival, or a "
        "replay's due column); orders due after the end are left out, done or not; an order whose every line "
        "stocked out never completes, so it counts as late."),
    KPI("lateness_mean_s", "s", "Mean lateness, max(0, completion - due), over the orders of on_time_rate; an "
        "order still open at the end counts to the end (so it is a lower bound).", LOWER,
        lambda m: _mean(m.dues["lateness_s"]), headline=True, views=("bars", "sweep")),
    KPI("lateness_p95_s", "s", "95th percentile of that lateness (linear interpolation, as numpy).", LOWER,
        lambda m: float(np.percentile(m.dues["lateness_s"], 95)) if len(m.dues) else math.nan, views=("bars",)),
    KPI("robot_utilization", "share", "Share of robot time spent on tasks, from assignment to done.", NONE,
        lambda m: float(m.busy.sum() / (m.robots * m.span)) if m.robots else 0.0, headline=True,
        views=("bars", "sweep", "sweep_table")),
    KPI("travel_cells", "cells", "Cells moved by all robots.", LOWER,
        lambda m: m.count("move", robots=True), headline=True, views=("bars",)),
    KPI("wait_s", "s", "Robot seconds spent waiting in place, from each wait to the robot's next own event.", LOWER,
        lambda m: m.seconds_in("wait"), headline=True, views=("terminal", "bars", "sweep")),
    KPI("blocked_moves", "moves", "Robot moves refused: the patience ran out, or a learned policy chose a taken "
        "cell.", LOWER, lambda m: m.count("blocked", robots=True), headline=True, views=("bars", "sweep")),
    KPI("near_misses", "encounters", "Times a robot came within the protective distance of a human.", LOWER,
        lambda m: m.count("near_miss"), headline=True, views=("terminal", "bars", "sweep")),
    KPI("near_miss_min_cells", "cells", "Smallest robot-human separation (Chebyshev) at the start of a near miss; "
        "empty without near misses.", HIGHER, lambda m: float(m.separations.min()) if len(m.separations)
        else math.nan, headline=True,
        pinned="Pinned by the protective distance: a near miss starts as a robot steps, one cell at a time, to "
        "within that distance of a human, so the smallest separation is the distance itself."),
    KPI("near_miss_mean_cells", "cells", "Mean robot-human separation (Chebyshev) at the start of a near miss; "
        "empty without near misses.", HIGHER, lambda m: _mean(m.separations)),
    KPI("safety_stops", "stops", "Times a robot stopped before a cell within the protective distance of a human.",
        LOWER, lambda m: m.count("safety_stop", robots=True), headline=True, views=("sweep",)),
    KPI("safety_stop_s", "s", "Robot seconds spent in safety stops.", LOWER, lambda m: m.seconds_in("safety_stop")),
    KPI("deadlocks", "cycles", "Wait-for cycles detected (and broken).", LOWER, lambda m: m.count("deadlock"),
        headline=True, views=("bars", "sweep", "sweep_table"),
        note="A cycle is a ring of robots each waiting for a cell the next one holds, so none could move; the "
        "robot that finds it steps aside; a ring still there (or formed again) after twice the robots' patience "
        "counts again."),
    KPI("policy_fallbacks", "trips", "Trips a learned routing policy did not finish within its step budget, "
        "finished by astar.", LOWER, lambda m: m.count("policy_fallback")),
    KPI("stockouts", "lines", "Order lines that found too little stock.", LOWER, lambda m: m.count("stockout"),
        headline=True, views=("sweep",)),
    KPI("putaways_rejected", "lines", "Delivery lines turned away for want of a slot with room.", LOWER,
        lambda m: m.count("putaway_rejected"), headline=True, views=("sweep",)),
    KPI("units_picked", "units", "Units taken from slots.", HIGHER, lambda m: m.units("pick")),
    KPI("units_stored", "units", "Units put into slots.", HIGHER, lambda m: m.units("drop")),
    KPI("storage_utilization", "share", "Stock at the end as a share of all slot capacity.", NONE,
        lambda m: float(m.fill["fill_end"].sum() / m.capacity) if m.capacity else 0.0, headline=True),
    KPI("putaways", "put-aways", "Put-aways carried from a dock to their slot.", NONE,
        lambda m: m.slotting["putaways"]),
    KPI("putaway_travel_cells", "cells", "Mean robot moves per put-away, from the dock (receive) to the slot (drop).",
        LOWER, lambda m: m.slotting["putaway_travel_cells"]),
    KPI("putaway_time_s", "s", "Mean time per put-away from the dock (receive) to the slot (drop, included).",
        LOWER, lambda m: m.slotting["putaway_time_s"]),
    KPI("pick_travel_cells", "cells", "Mean robot moves per pick trip (one line, or a tote of lines), from its "
        "assignment to the hand-over.", LOWER, lambda m: m.slotting["pick_travel_cells"]),
    KPI("lines_delivered", "lines", "Order lines finished: outbound lines handed over at a station, inbound lines "
        "put away in a slot.", HIGHER, lambda m: m.lines, views=("sweep",)),
    KPI("travel_per_line", "cells", "Cells moved by all robots per order line finished (lines_delivered), empty "
        "runs and put-aways included: what batching saves.", LOWER,
        lambda m: m.count("move", robots=True) / m.lines if m.lines else math.nan, headline=True,
        views=("bars", "sweep", "sweep_table")),
    KPI("lines_per_trip", "lines", "Mean outbound lines per pick trip (1 without batching, at most "
        "robots.tote_capacity).", NONE, lambda m: m.pick_lines / m.trips if m.trips else math.nan,
        views=("sweep",)),
    KPI("fill_spread", "share", "Standard deviation of the slots' fill shares at the end (0: every slot equally "
        "full).", NONE, lambda m: m.slotting["fill_spread"]),
    KPI("goals_reached", "goals", "Lifelong mode: goals the robots reached (goals per step = this / steps).",
        HIGHER, lambda m: m.count("goal_reached"), headline=True, views=("sweep", "sweep_table")),
    KPI("charging_s", "s", "Robot seconds on a charger (charge_start to charge_end); empty without chargers.",
        NONE, lambda m: float(m.charging.sum()) if m.chargers else math.nan, views=("bars", "sweep")),
    KPI("charger_utilization", "share", "Share of charger time in use: charging_s over chargers x the window; "
        "empty without chargers.", NONE,
        lambda m: float(m.charging.sum() / (m.chargers * m.span)) if m.chargers else math.nan,
        views=("bars", "sweep", "sweep_table")),
    KPI("charger_wait_s", "s", "Robot seconds queueing for a charger, from charge_request until a charger is "
        "theirs (charge_assigned); empty without chargers.", LOWER,
        lambda m: float(m.charger_waits.sum()) if m.chargers else math.nan, headline=True,
        views=("bars", "sweep", "sweep_table")),
    KPI("battery_empty", "robots", "Robots whose battery ran flat (battery_empty): stranded, out of the run; a "
        "sane battery policy keeps it 0; empty without chargers.", LOWER,
        lambda m: m.count("battery_empty") if m.chargers else math.nan, headline=True,
        views=("bars", "sweep", "sweep_table"),
        note="A stranded robot holds its cell to the end and its task is lost with it."),
    KPI("robots", "robots", "Robots in the run.", NONE, lambda m: m.robots),
    KPI("sim_time_s", "s", "Simulated time at the end of the run.", NONE, lambda m: m.end),
    KPI("wall_time_s", "s", "Real (compute) time the run took, from the log's metadata: not a warehouse KPI.", NONE,
        lambda m: float(m.wall_time_s) if m.wall_time_s is not None else math.nan, compute_cost=True),
    KPI("events", "rows", "Rows in the event log.", NONE, lambda m: int(len(m.df))),
)
"""Every KPI, by name, in the order of kpis.json and the reports."""


def unit(name: str) -> str:
    """The unit of *name*, or "" when it has no entry."""
    kpi = CATALOGUE.get(name)
    return kpi.unit if kpi else ""


def direction(name: str) -> str:
    """Which way *name* is better: ``higher``, ``lower``, or ``none`` (also when it has no entry)."""
    kpi = CATALOGUE.get(name)
    return kpi.direction if kpi else NONE


def headline() -> list[str]:
    """The headline KPIs (the compare report's verdict table), in catalogue order."""
    return [k.name for k in CATALOGUE.values() if k.headline]


def compute_costs() -> list[str]:
    """The compute-cost KPIs (the simulator's running time), in catalogue order."""
    return [k.name for k in CATALOGUE.values() if k.compute_cost]


def judged(name: str) -> bool:
    """Whether a verdict may call *name* better or worse than the baseline (compute costs are not judged)."""
    kpi = CATALOGUE.get(name)
    return not (kpi and kpi.compute_cost)


def shown_in(view: str) -> list[str]:
    """The KPIs of one of ``VIEWS``, in catalogue order."""
    if view not in VIEWS:
        raise KeyError(f"no KPI view {view!r}: one of {', '.join(VIEWS)}")
    return [k.name for k in CATALOGUE.values() if view in k.views]


def markdown_table() -> str:
    """The KPI reference as a Markdown table: key, unit, meaning, good direction, headline (or compute cost)."""
    lines = ["| KPI | unit | meaning | better | headline |", "|---|---|---|---|---|"]
    for k in CATALOGUE.values():
        role = "yes" if k.headline else "compute cost" if k.compute_cost else ""
        lines.append(f"| `{k.name}` | {k.unit} | {k.meaning} | {k.direction} | {role} |")
    return "\n".join(lines) + "\n"
