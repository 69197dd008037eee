"""One ``MAPF_T`` action per robot per tick, read from a run's event log.

A ``move`` at second t is the robot's ``F`` of timestep t (it enters the
cell ahead at the tick's start and holds it to the next tick); a ``turn`` at t
is its ``R`` (the heading after it 90 degrees clockwise of the one before)
or ``C``; any other tick is ``W``. A router that moves off the 1 s tick grid,
sideways, more than one cell or twice in a tick gives no MAPF_T actions: that
is an input error naming the robot and the time, never a silent wrong file.
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..motion import HEADINGS
from .rules import C, F, R, START_ORIENTATION, W, heading_of

KINDS = ("spawn", "move", "turn")
OFF_GRID_S = 1e-6


def ffill(values: np.ndarray, known: np.ndarray) -> np.ndarray:
    """*values* with each unknown entry replaced by the last known one before it (the first must be known)."""
    last = np.maximum.accumulate(np.where(known, np.arange(len(values)), 0))
    return values[last]


def robot_numbers(agents) -> np.ndarray:
    """N of each ``robot-N`` in a column of agent names, -1 for any other agent (read per distinct name)."""
    names = agents.astype("category")
    number = names.cat.categories.astype(str).str.extract(r"^robot-(\d+)$")[0].fillna(-1).astype(np.int64)
    codes = names.cat.codes.to_numpy()
    return np.where(codes >= 0, number.to_numpy()[codes], -1)


def actions_from_log(frame, n: int, steps: int, routing: str = "the router") -> np.ndarray:
    """(robots, timesteps) action codes of ``robot-0`` .. ``robot-{n-1}`` from their spawn, move and turn events."""
    rows = frame[frame["event"].isin(KINDS).to_numpy(bool)]
    robot = robot_numbers(rows["agent"])
    rows, robot = rows[robot >= 0], robot[robot >= 0]
    order = np.argsort(robot, kind="stable")  # the log is in time order: each robot's spawn comes first
    robot = robot[order]
    event = rows["event"].astype(str).to_numpy()[order]
    t = rows["t"].to_numpy(float)[order]
    x, y = (rows[c].to_numpy(np.int64, na_value=-1)[order] for c in ("x", "y"))
    value = rows["value"].to_numpy(float, na_value=np.nan)[order] if "value" in rows else np.full(len(t), np.nan)
    spawn, move, turn = (event == k for k in KINDS)
    acts = move | turn
    tick = np.rint(t).astype(np.int64)

    def refuse(mask, what):
        if mask.any():
            i = int(np.argmax(mask))
            raise InputError(f"routing {routing}: robot-{robot[i]} at t={t[i]:g} s {what}: the LoRR output needs "
                             f"one MAPF_T action (F, R, C or W) per robot per 1 s tick, and this router's moves are not "
                             f"all on that grid: lorr.json is not written")

    refuse(acts & (np.abs(t - tick) > OFF_GRID_S), "moved or turned off the tick grid")
    heading = ffill(np.where(spawn, heading_of(START_ORIENTATION), value), spawn | turn)
    before = np.r_[0, heading[:-1]]
    xs, ys = ffill(x, spawn | move), ffill(y, spawn | move)
    dx, dy = x - np.r_[0, xs[:-1]], y - np.r_[0, ys[:-1]]
    one_cell = np.abs(dx) + np.abs(dy) == 1
    refuse(move & ~one_cell, "moved more than one cell")
    step_heading = np.full(len(t), -1.0)
    for (sx, sy), degrees in HEADINGS.items():
        step_heading[(dx == sx) & (dy == sy)] = degrees
    refuse(move & (step_heading != heading), "moved other than straight ahead")
    quarter = (heading - before) % 360
    refuse(turn & (quarter != 90) & (quarter != 270), "turned other than 90 degrees")
    keys = robot[acts] * (steps + 1) + tick[acts]
    refuse(acts & np.isin(robot * (steps + 1) + tick, keys[np.r_[False, keys[1:] == keys[:-1]]]),
           "acted twice in one tick")
    actions = np.full((n, steps), W, dtype=np.uint8)
    keep = acts & (tick < steps)
    codes = np.where(move, F, np.where(quarter == 90, R, C))
    actions[robot[keep], tick[keep]] = codes[keep]
    return actions
