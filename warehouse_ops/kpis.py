"""KPIs as pure functions of the event log's DataFrame: the measures they share, and ``compute_kpis``.

What each KPI is, and how it is computed from :class:`Measured`, is its entry
in :mod:`.kpi_catalogue`. Robots are the agents whose ``role`` is ``robot``.
``warmup_s`` cuts what happens before it: orders count when they arrive after
the warm-up, time-based KPIs use the window [warmup_s, end].
"""
from __future__ import annotations

from functools import cached_property

import numpy as np
import pandas as pd

from .event_catalogue import ROBOT
from .eventlog import role_mask
from .kpi_catalogue import CATALOGUE


def _events(df: pd.DataFrame, name: str) -> pd.DataFrame:
    return df[df["event"] == name]


def sim_end(df: pd.DataFrame) -> float:
    """End of the simulated time: the ``end`` event, else the last event."""
    end = _events(df, "end")
    return float(end["t"].iloc[-1]) if len(end) else float(df["t"].max() if len(df) else 0.0)


def cycle_times(df: pd.DataFrame, warmup_s: float = 0.0) -> pd.DataFrame:
    """Completed orders that arrived after the warm-up: order, kind, arrived, completed, cycle_s."""
    arr = _events(df, "order_arrived")[["order", "kind", "t"]].rename(columns={"t": "arrived"})
    done = _events(df, "order_completed")[["order", "t"]].rename(columns={"t": "completed"})
    out = arr.merge(done, on="order", how="inner")
    out = out[out["arrived"] >= warmup_s]
    out["cycle_s"] = out["completed"] - out["arrived"]
    return out.reset_index(drop=True)


def due_outcomes(df: pd.DataFrame, warmup_s: float = 0.0) -> pd.DataFrame:
    """The orders that arrived after the warm-up and were due by the end: order, due, completed, on_time, lateness_s.

    The due time is ``order_arrived``'s ``value``; ``completed`` is NaN for an
    order still open at the end. ``on_time``: completed by its due time.
    ``lateness_s`` = max(0, completion - due), an open order counted to the end.
    """
    end = sim_end(df)
    arr = _events(df, "order_arrived")
    arr = arr[(arr["t"] >= warmup_s) & arr["value"].notna() & (arr["value"] <= end)]
    out = arr[["order", "value"]].rename(columns={"value": "due"}).astype({"due": float})
    done = _events(df, "order_completed")[["order", "t"]].rename(columns={"t": "completed"})
    out = out.merge(done, on="order", how="left")
    out["on_time"] = (out["completed"] <= out["due"]).to_numpy(bool)
    out["lateness_s"] = (out["completed"].fillna(end) - out["due"]).clip(lower=0.0)
    return out.reset_index(drop=True)


PASSIVE = ("near_miss",)
"""Events logged under an agent that it does not do (a human's step into its field): they end no state."""


def agent_durations(df: pd.DataFrame, event: str) -> pd.DataFrame:
    """Each *event* row of an agent with the time until that agent's next own event (``duration``).

    Rows of ``PASSIVE`` events do not count as the next event, so a near miss
    logged while a robot waits does not cut its wait short.
    """
    rows = df[df["agent"].notna()][["t", "event", "agent", "x", "y", "role"]]
    rows = rows[~rows["event"].isin(PASSIVE)]
    nxt = rows.groupby("agent", observed=True)["t"].shift(-1)
    end = sim_end(df)
    out = rows.assign(duration=nxt.fillna(end) - rows["t"])
    return out[out["event"] == event]


def robot_seconds_in(df: pd.DataFrame, event: str, warmup_s: float = 0.0) -> float:
    """Robot seconds from each *event* row to that robot's next own event, within [warmup_s, end]."""
    rows = agent_durations(df[df["t"] >= 0], event)
    rows = rows[role_mask(rows, ROBOT)]
    start = rows["t"].clip(lower=warmup_s)
    return float((rows["t"] + rows["duration"]).clip(lower=warmup_s).sub(start).sum())


def robot_busy_s(df: pd.DataFrame, warmup_s: float = 0.0) -> pd.Series:
    """Seconds each robot spent on tasks (task_assigned to task_done) after the warm-up."""
    return robot_seconds_between(df, "task_assigned", "task_done", warmup_s)


def robot_seconds_between(df: pd.DataFrame, first: str, last: str, warmup_s: float = 0.0) -> pd.Series:
    """Seconds each robot spent from a *first* row to its next *last* row (or the end), after the warm-up."""
    end = sim_end(df)
    robot = role_mask(df, ROBOT)
    ev = df[df["event"].isin([first, last]).to_numpy(bool) & robot]
    busy: dict[str, float] = {}
    for agent, g in ev.groupby("agent", observed=True):
        total, start = 0.0, None
        for t, e in zip(g["t"].to_numpy(), g["event"].to_numpy()):
            if e == first and start is None:
                start = t
            elif e == last and start is not None:
                total += max(0.0, t - max(start, warmup_s))
                start = None
        if start is not None:
            total += max(0.0, end - max(start, warmup_s))
        busy[str(agent)] = total
    robots = df.loc[(df["event"] == "spawn").to_numpy(bool) & robot, "agent"].astype(str)
    return pd.Series({r: busy.get(r, 0.0) for r in robots}, dtype=float)


def slot_fill(df: pd.DataFrame) -> pd.DataFrame:
    """Per slot: capacity, fill at the start, fill at the end."""
    slots = _events(df, "slot")[["slot", "qty", "x", "y"]].rename(columns={"qty": "capacity"})
    slots["slot"] = slots["slot"].astype(str)
    def per_slot(event: str) -> pd.Series:
        e = _events(df, event)
        return e.groupby(e["slot"].astype(str))["qty"].sum()
    start = per_slot("stock")
    delta = per_slot("drop").sub(per_slot("pick"), fill_value=0)
    slots["fill_start"] = slots["slot"].map(start.to_dict()).astype(float).fillna(0).astype(int)
    slots["fill_end"] = (slots["fill_start"] + slots["slot"].map(delta.to_dict()).astype(float).fillna(0)).astype(int)
    return slots.reset_index(drop=True)


def robot_legs(df: pd.DataFrame, start: pd.Series, end: pd.Series, warmup_s: float = 0.0) -> pd.DataFrame:
    """Each robot's legs from a row where *start* holds to its next row where *end* holds: t, seconds, moves.

    *start* and *end* are boolean masks over *df*'s rows; legs that start
    before the warm-up, or have not ended by the end of the log, are left out.
    """
    robot = role_mask(df, ROBOT)
    rows = df.loc[robot, ["t", "agent"]].assign(
        agent=lambda d: d["agent"].astype(str), pos=np.flatnonzero(robot),
        moves=(df.loc[robot, "event"] == "move").groupby(df.loc[robot, "agent"].astype(str)).cumsum())
    starts = rows[start.to_numpy(bool)[robot]]
    ends = rows[end.to_numpy(bool)[robot]].rename(columns={"t": "t_end", "moves": "moves_end"})
    legs = pd.merge_asof(starts.sort_values("pos"), ends.sort_values("pos"), on="pos", by="agent",
                         direction="forward", allow_exact_matches=False).dropna(subset=["t_end"])
    legs = legs[legs["t"] >= warmup_s]
    return pd.DataFrame({"t": legs["t"].to_numpy(), "seconds": (legs["t_end"] - legs["t"]).to_numpy(),
                         "moves": (legs["moves_end"] - legs["moves"]).to_numpy().astype(np.int64)})


def trip_starts(df: pd.DataFrame) -> pd.Series:
    """The rows that start a pick trip: a robot's first ``task_assigned`` (kind pick) of the lines it takes at once.

    A tote trip logs one ``task_assigned`` per line, all at one instant; a
    line-by-line run has one per trip.
    """
    kind = df["kind"].astype("string").fillna("")
    assigned = (df["event"] == "task_assigned").to_numpy(bool) & role_mask(df, ROBOT)
    rows = df.loc[assigned, ["t", "agent"]]
    again = rows.groupby(rows["agent"].astype(str))["t"].shift() == rows["t"]
    first = pd.Series(False, index=df.index)
    first.loc[rows.index] = ~again.to_numpy(bool)
    return first & (kind == "pick")


def slotting_kpis(df: pd.DataFrame, fill: pd.DataFrame, warmup_s: float = 0.0) -> dict:
    """What slotting decides: the put-away carry (dock to slot), later picking travel, storage balance.

    A put-away's carry runs from its ``receive`` at the dock to its ``drop``
    in the slot; a pick trip (one line, or a tote of them) from its first
    ``task_assigned`` to its ``task_done`` (after the hand-over at the station). The balance is the standard
    deviation of the slots' fill shares (fill / capacity) at the end.
    """
    kind = df["kind"].astype("string").fillna("")
    carry = robot_legs(df, df["event"] == "receive", df["event"] == "drop", warmup_s)
    picks = robot_legs(df, trip_starts(df), (df["event"] == "task_done") & (kind == "pick"), warmup_s)
    share = fill["fill_end"] / fill["capacity"].where(fill["capacity"] > 0)

    def mean(s: pd.Series) -> float:
        return float(s.mean()) if len(s) else float("nan")
    return {
        "putaways": int(len(carry)),
        "putaway_travel_cells": mean(carry["moves"]),
        "putaway_time_s": mean(carry["seconds"]),
        "pick_travel_cells": mean(picks["moves"]),
        "fill_spread": float(share.std(ddof=0)) if share.notna().any() else float("nan"),
    }


class Measured:
    """The events DataFrame over the window [warmup_s, end], with what several KPIs share computed once."""

    def __init__(self, df: pd.DataFrame, warmup_s: float = 0.0, wall_time_s: float | None = None):
        self.df, self.warmup_s, self.wall_time_s = df, warmup_s, wall_time_s
        self.end = sim_end(df)
        self.span = max(self.end - warmup_s, 1e-9)
        """the window's length, s"""
        self.robot = role_mask(df, ROBOT)
        self.after = (df["t"] >= warmup_s).to_numpy(bool)

    def count(self, event: str, robots: bool = False) -> int:
        """Rows of *event* in the window (of robots only, with *robots*)."""
        rows = (self.df["event"] == event).to_numpy(bool) & self.after
        return int((rows & self.robot if robots else rows).sum())

    def units(self, event: str) -> int:
        """The ``qty`` of the *event* rows in the window, summed."""
        return int(self.df.loc[(self.df["event"] == event).to_numpy(bool) & self.after, "qty"].sum())

    def seconds_in(self, event: str) -> float:
        """Robot seconds from each *event* row to that robot's next own event, within the window."""
        return robot_seconds_in(self.df, event, self.warmup_s)

    @cached_property
    def cycles(self) -> pd.DataFrame:
        """The completed orders that arrived in the window, with their cycle times (:func:`cycle_times`)."""
        return cycle_times(self.df, self.warmup_s)

    @cached_property
    def dues(self) -> pd.DataFrame:
        """The orders that arrived in the window and were due by its end, and how late (:func:`due_outcomes`)."""
        return due_outcomes(self.df, self.warmup_s)

    @cached_property
    def robots(self) -> int:
        """Robots spawned."""
        return int(((self.df["event"] == "spawn").to_numpy(bool) & self.robot).sum())

    @cached_property
    def busy(self) -> pd.Series:
        """Seconds on tasks per robot (:func:`robot_busy_s`)."""
        return robot_busy_s(self.df, self.warmup_s)

    @cached_property
    def charging(self) -> pd.Series:
        """Seconds on a charger per robot (charge_start to charge_end)."""
        return robot_seconds_between(self.df, "charge_start", "charge_end", self.warmup_s)

    @cached_property
    def charger_waits(self) -> pd.Series:
        """Seconds queueing for a charger per robot (charge_request to charge_assigned)."""
        return robot_seconds_between(self.df, "charge_request", "charge_assigned", self.warmup_s)

    @cached_property
    def chargers(self) -> int:
        """Chargers in the layout."""
        return int((self.df["event"] == "charger").sum())

    @cached_property
    def separations(self) -> pd.Series:
        """The robot-human separation of each near miss in the window."""
        return self.df.loc[(self.df["event"] == "near_miss").to_numpy(bool) & self.after, "value"].astype(float)

    @cached_property
    def trips(self) -> int:
        """Pick trips started in the window (:func:`trip_starts`)."""
        return int((trip_starts(self.df).to_numpy(bool) & self.after).sum())

    @cached_property
    def pick_lines(self) -> int:
        """Outbound lines robots took on in the window (``task_assigned`` of kind pick)."""
        kind = self.df["kind"].astype("string").fillna("")
        return int((((self.df["event"] == "task_assigned") & (kind == "pick")).to_numpy(bool) & self.after).sum())

    @cached_property
    def lines(self) -> int:
        """Order lines robots finished in the window: hand-overs and put-away drops."""
        return self.count("handover", robots=True) + self.count("drop", robots=True)

    @cached_property
    def fill(self) -> pd.DataFrame:
        """Each slot's capacity and fill at the start and the end (:func:`slot_fill`)."""
        return slot_fill(self.df)

    @cached_property
    def capacity(self) -> int:
        """All slots' capacity."""
        return int(self.fill["capacity"].sum())

    @cached_property
    def slotting(self) -> dict:
        """The slotting KPIs (:func:`slotting_kpis`)."""
        return slotting_kpis(self.df, self.fill, self.warmup_s)


def compute_kpis(df: pd.DataFrame, warmup_s: float = 0.0, wall_time_s: float | None = None) -> dict:
    """Every KPI of the catalogue (:mod:`.kpi_catalogue`), by name, from the events DataFrame."""
    measured = Measured(df, warmup_s, wall_time_s)
    return {name: kpi.compute(measured) for name, kpi in CATALOGUE.items()}
