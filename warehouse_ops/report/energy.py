"""Run report data of the energy model: fleet availability and each robot's state of charge over time."""
from __future__ import annotations

import numpy as np
import pandas as pd

from warehouse_ops.energy_check import charge_levels
from warehouse_ops.event_catalogue import ROBOT
from warehouse_ops.eventlog import role_mask

AWAY = {"charge_request": 1, "charge_end": 0, "battery_empty": 2}
"""What a robot is after each of these events: 0 at work, 1 charging (on its way, queueing or plugged in), 2 stranded"""


def availability_frame(events: pd.DataFrame) -> pd.DataFrame:
    """Robots available over time (not charging, not stranded): t, available, charging, stranded (a step each change)."""
    robot = role_mask(events, ROBOT)
    n = int(((events["event"] == "spawn").to_numpy(bool) & robot).sum())
    rows = events[events["event"].isin(list(AWAY)).to_numpy(bool) & robot][["t", "event", "agent"]]
    state = rows["event"].astype(str).map(AWAY).to_numpy()
    before = pd.Series(state, index=rows.index).groupby(rows["agent"].astype(str)).shift(1).fillna(0).to_numpy()
    steps = pd.DataFrame({"t": rows["t"].to_numpy(float),
                          "charging": (state == 1).astype(int) - (before == 1),
                          "stranded": (state == 2).astype(int) - (before == 2)})
    out = steps.groupby("t", sort=True).sum().cumsum().reset_index()
    out = pd.concat([pd.DataFrame({"t": [0.0], "charging": [0], "stranded": [0]}), out], ignore_index=True)
    out["available"] = n - out["charging"] - out["stranded"]
    return out[["t", "available", "charging", "stranded"]]


def charge_frame(events: pd.DataFrame, battery, end_s: float, points: int = 300) -> pd.DataFrame:
    """Each robot's state of charge (0..1) on a grid of *points* times: t, robot, soc (recomputed from the log)."""
    levels = charge_levels(events, battery)
    grid = np.linspace(0.0, end_s, points)
    out = []
    for robot, g in levels.groupby("agent", sort=True):
        at = np.searchsorted(g["t"].to_numpy(), grid, side="right") - 1
        soc = g["energy"].to_numpy()[np.maximum(at, 0)] / battery.capacity
        out.append(pd.DataFrame({"t": grid, "robot": robot, "soc": soc}))
    return pd.concat(out, ignore_index=True) if out else pd.DataFrame(columns=["t", "robot", "soc"])
