"""Energy conservation in the event log: every robot's charge recomputed from its rows alone.

A robot starts full at its ``spawn``. Between two of its rows it drains
``idle_per_s`` while it has no task (outside ``task_assigned`` ..
``task_done``) and is off a charger, and gains ``charge_per_s`` on one
(``charge_start`` .. ``charge_end``); each ``move`` costs ``per_cell``, or
``per_cell_loaded`` while it carries units (its ``pick`` and ``receive``
quantities less its ``handover`` and ``drop`` ones, above 0). The charge must
never be below 0 at a row before the robot's ``battery_empty`` (if any), and
the state of charge its energy rows log (``value``) must be the recomputed one.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from .energy import LOADS
from .event_catalogue import ROBOT
from .eventlog import role_mask

TOLERANCE = 1e-6
"""of capacity: how far a logged state of charge may be from the recomputed one"""
LOGGED = ("charge_request", "charge_assigned", "charge_start", "charge_end", "battery_empty")
"""The events that log a robot's state of charge in ``value``."""


def _state(events: pd.Series, on: str, off: str, start: float) -> np.ndarray:
    """1 while the state *on* .. *off* holds, 0 otherwise, in effect from each row to the next (start: *start*)."""
    flag = pd.Series(np.where(events == on, 1.0, np.where(events == off, 0.0, np.nan)), index=events.index)
    return flag.ffill().fillna(start).to_numpy()


def charge_levels(df: pd.DataFrame, battery) -> pd.DataFrame:
    """Each robot row with its recomputed ``energy`` after it: t, event, agent, value, energy."""
    rows = df.loc[role_mask(df, ROBOT), ["t", "event", "agent", "qty", "value"]].copy()
    rows["event"] = rows["event"].astype(str)
    rows["agent"] = rows["agent"].astype(str)
    out = []
    for _, g in rows.groupby("agent", sort=True):
        ev = g["event"]
        dt = g["t"].diff().fillna(0.0).to_numpy()
        busy = _state(ev, "task_assigned", "task_done", 0.0)
        plugged = _state(ev, "charge_start", "charge_end", 0.0)
        before = np.concatenate([[0.0], busy[:-1]]), np.concatenate([[0.0], plugged[:-1]])
        sign = ev.map(LOADS).fillna(0).to_numpy()
        carried = np.cumsum(sign * g["qty"].fillna(0).to_numpy(float))
        move = (ev == "move").to_numpy()
        cost = np.where(move, np.where(carried > 0, battery.loaded, battery.per_cell), 0.0)
        busy_before, plugged_before = before
        delta = (plugged_before * battery.charge_per_s
                 - (1 - plugged_before) * (1 - busy_before) * battery.idle_per_s) * dt - cost
        out.append(g.assign(energy=battery.capacity + np.cumsum(delta)))
    return pd.concat(out) if out else rows.assign(energy=pd.Series(dtype=float))


def energy_problems(df: pd.DataFrame, battery) -> list[str]:
    """Where a robot's recomputed charge goes below 0 before its ``battery_empty``, or differs from a logged one."""
    levels = charge_levels(df, battery)
    problems = []
    empty = levels[levels["event"] == "battery_empty"].groupby("agent")["t"].min()
    cutoff = levels["agent"].map(empty.to_dict()).astype(float).fillna(np.inf)
    below = levels[(levels["energy"] < -TOLERANCE * battery.capacity) & (levels["t"] < cutoff)]
    problems += [f"{r.agent}: charge {r.energy:.6g} below 0 after {r.event} at {r.t:.3f} without a battery_empty"
                 for r in below.head(5).itertuples()]
    logged = levels[levels["event"].isin(LOGGED)]
    off = logged[(logged["value"] - logged["energy"] / battery.capacity).abs() > TOLERANCE]
    problems += [f"{r.agent}: {r.event} at {r.t:.3f} logs a state of charge {r.value:.6g}, the log gives "
                 f"{r.energy / battery.capacity:.6g}" for r in off.head(5).itertuples()]
    return problems
