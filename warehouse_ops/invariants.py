"""Checks that an event log obeys the CONTRACT's invariants; each returns a list of violations."""
from __future__ import annotations

from itertools import groupby

import numpy as np
import pandas as pd

from .event_catalogue import check_events
from .kpis import sim_end


def holds(df: pd.DataFrame) -> pd.DataFrame:
    """Each cell hold: agent, x, y, start, end (until the agent's next move, or the end)."""
    rows = df[df["event"].isin(["spawn", "move"])][["t", "agent", "x", "y"]].copy()
    rows["agent"] = rows["agent"].astype(str)
    rows["end"] = rows.groupby("agent")["t"].shift(-1).fillna(sim_end(df))
    return rows.rename(columns={"t": "start"}).reset_index(drop=True)


def time_order(df: pd.DataFrame) -> list[str]:
    """``t`` never decreases in row order."""
    bad = np.nonzero(np.diff(df["t"].to_numpy()) < 0)[0]
    return [f"row {i + 1}: t goes back from {df['t'].iat[i]} to {df['t'].iat[i + 1]}" for i in bad[:5]]


def one_agent_per_cell(df: pd.DataFrame) -> list[str]:
    """No two agents hold one cell at overlapping times."""
    h = holds(df).sort_values(["x", "y", "start", "end"], kind="stable")
    h = h[h["end"] > h["start"]]
    prev_end = h.groupby(["x", "y"])["end"].transform(lambda s: s.cummax().shift(1))
    bad = h[h["start"] < prev_end]
    return [f"{r.agent} enters ({r.x}, {r.y}) at {r.start:.3f} while another agent holds it"
            for r in bad.head(5).itertuples()]


def no_swaps(df: pd.DataFrame) -> list[str]:
    """No two agents exchange cells in one move."""
    h = holds(df)
    h["px"] = h.groupby("agent")["x"].shift(1)
    h["py"] = h.groupby("agent")["y"].shift(1)
    m = h.dropna(subset=["px", "py"])
    m = m.astype({"px": int, "py": int, "x": int, "y": int})
    j = m.merge(m, left_on=["start", "x", "y", "px", "py"], right_on=["start", "px", "py", "x", "y"])
    j = j[j["agent_x"] < j["agent_y"]]
    return [f"{r.agent_x} and {r.agent_y} swap cells at {r.start:.3f}" for r in j.head(5).itertuples()]


def unit_moves(df: pd.DataFrame, free: np.ndarray | None = None) -> list[str]:
    """Every move is one 4-connected step (into a free cell, when the grid is given)."""
    h = holds(df)
    dx = h.groupby("agent")["x"].diff().abs()
    dy = h.groupby("agent")["y"].diff().abs()
    moves = h["start"].notna() & dx.notna()
    bad = h[moves & ((dx + dy) != 1)]
    out = [f"{r.agent} jumps to ({r.x}, {r.y}) at {r.start:.3f}" for r in bad.head(5).itertuples()]
    if free is not None:
        xs, ys = h["x"].to_numpy(int), h["y"].to_numpy(int)
        blocked = ~free[ys, xs]
        out += [f"{r.agent} stands on blocked cell ({r.x}, {r.y}) at {r.start:.3f}"
                for r in h[blocked].head(5).itertuples()]
    return out


def slot_bounds(df: pd.DataFrame) -> list[str]:
    """Each slot's fill, and each SKU's units in it, stay within 0..capacity."""
    cap = df[df["event"] == "slot"].set_index(df.loc[df["event"] == "slot", "slot"].astype(str))["qty"]
    ev = df[df["event"].isin(["stock", "drop", "pick"])][["t", "event", "slot", "sku", "qty"]].copy()
    ev["slot"] = ev["slot"].astype(str)
    ev["delta"] = np.where(ev["event"] == "pick", -1, 1) * ev["qty"].astype(int)
    fill = ev.groupby("slot")["delta"].cumsum()
    per_sku = ev.groupby(["slot", ev["sku"].astype(str)])["delta"].cumsum()
    over = fill > ev["slot"].map(cap).astype(int)
    bad = ev[(fill < 0) | over | (per_sku < 0)]
    return [f"slot {r.slot} out of bounds after {r.event} at {r.t:.3f}" for r in bad.head(5).itertuples()]


def orders_once(df: pd.DataFrame) -> list[str]:
    """Each order completes at most once, and after it arrived."""
    arr = df[df["event"] == "order_arrived"].groupby("order", observed=True)["t"].min()
    done = df[df["event"] == "order_completed"]
    out = [f"order {o} completes {n} times" for o, n in done["order"].value_counts().items() if n > 1][:5]
    t_arr = done["order"].astype(object).map(arr.to_dict()).astype(float)
    bad = done[t_arr.isna() | (done["t"] < t_arr)]
    out += [f"order {r.order} completes at {r.t:.3f} before it arrived" for r in bad.head(5).itertuples()]
    return out


def stock_conserved(df: pd.DataFrame) -> list[str]:
    """Units only enter at docks and leave at stations: slots + robots' loads balance per SKU."""
    out = []
    ev = df[df["event"].isin(["stock", "receive", "handover", "pick", "drop"])][["event", "agent", "sku", "qty"]]
    q = ev["qty"].astype(int)
    sku = ev["sku"].astype(str)
    in_slots = (q.where(ev["event"].isin(["stock", "drop"]), 0) - q.where(ev["event"] == "pick", 0)).groupby(sku).sum()
    carried = (q.where(ev["event"].isin(["pick", "receive"]), 0)
               - q.where(ev["event"].isin(["drop", "handover"]), 0))
    load = carried.groupby([ev["agent"].astype(str), sku]).cumsum()
    if (load < 0).any():
        out.append("a robot hands over or drops units it does not carry")
    total = (q.where(ev["event"].isin(["stock", "receive"]), 0) - q.where(ev["event"] == "handover", 0)).groupby(sku).sum()
    balance = total.sub(in_slots, fill_value=0).sub(carried.groupby(sku).sum(), fill_value=0)
    out += [f"sku {s}: {v} units appear or vanish" for s, v in balance[balance != 0].head(5).items()]
    return out


def tasks_end_or_open(df: pd.DataFrame) -> list[str]:
    """Each robot alternates task_assigned / task_done: every task ends, or is its one open task at the end.

    A tote trip assigns its lines at one instant and finishes them at one
    instant: such a run counts as one step, and it ends as many as it began.
    """
    ev = df[df["event"].isin(["task_assigned", "task_done"])][["agent", "event", "t"]]
    out = []
    for agent, g in ev.groupby(ev["agent"].astype(str)):
        steps = [(e, sum(1 for _ in run)) for (e, _), run in groupby(zip(g["event"].astype(str), g["t"]))]
        if any(a[0] == b[0] for a, b in zip(steps, steps[1:])) or (steps and steps[0][0] != "task_assigned") \
                or any(a[1] != b[1] for a, b in zip(steps[::2], steps[1::2])):
            out.append(f"{agent}: tasks do not alternate assigned/done")
    return out[:5]


def check_log(df: pd.DataFrame, free: np.ndarray | None = None, battery=None) -> list[str]:
    """Every invariant of the CONTRACT, and every event as the event catalogue declares it; empty: the log is sound.

    With *battery* (the run's ``robots.battery``), energy is conserved too (:mod:`.energy_check`).
    """
    problems = []
    for check in (check_events, time_order, one_agent_per_cell, no_swaps, slot_bounds, orders_once, stock_conserved,
                  tasks_end_or_open):
        problems += check(df)
    problems += unit_moves(df, free)
    if battery is not None:
        from .energy_check import energy_problems
        problems += energy_problems(df, battery)
    return problems
