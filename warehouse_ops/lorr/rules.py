"""The ``MAPF_T`` action model of LoRR 2023, the orientation mapping, and the replay that checks and scores.

Each timestep every robot does one action: ``F`` (one cell forward in its
orientation), ``R`` (turn 90 degrees clockwise), ``C`` (counter-clockwise)
or ``W`` (wait); ``T`` is an implicit wait (the planner was late). As the
start kit's ``ActionModelWithRotate::is_valid`` checks, in agent order, the
first agent whose forward move leaves the map or enters an obstacle
("unallowed move"), ends where an earlier agent ends ("vertex conflict") or
swaps cells with an earlier agent ("edge conflict") makes the timestep
invalid: that timestep every robot waits. After the actions, a robot standing
on its task's location finishes it and gets the next (``roundrobin``: robot i's
k-th task is line ``k * teamSize + i`` of the task file, read cyclically).
Task ids count assignments in order: at timestep 0 robot i gets task i; later
ones go to the robots that finished, in agent order.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .problem import Problem

SYMBOLS = "FRCW"
"""Action codes 0..3; a code of 4 is an unknown action."""
F, R, C, W, UNKNOWN = range(5)
LETTERS = "ESWN"
"""LoRR orientations 0..3: east, south, west, north."""
HEADINGS = (90, 180, 270, 0)
"""Our heading in degrees (0 north, 90 east, clockwise) of each LoRR orientation."""
START_ORIENTATION = 0
"""LoRR robots start facing east."""
DROW = np.array([0, 1, 0, -1])
DCOL = np.array([1, 0, -1, 0])


def heading_of(orientation: int) -> int:
    """Our heading in degrees of a LoRR *orientation* (0 east, 1 south, 2 west, 3 north)."""
    return HEADINGS[orientation]


def orientation_of(heading: float) -> int:
    """The LoRR orientation of our *heading* in degrees (a multiple of 90)."""
    return HEADINGS.index(int(round(heading)) % 360)


@dataclass
class Replay:
    """What replaying actions gives: tasks finished, errors, and the output's task events and task list."""
    finished: int = 0
    errors: list = field(default_factory=list)
    """[agent, other agent or -1, timestep, message] of each invalid timestep (the start kit's ``errors``)"""
    events: list = field(default_factory=list)
    """per agent, [task id, timestep, "assigned" | "finished"] in order (the start kit's ``events``)"""
    tasks: list = field(default_factory=list)
    """[task id, row, column] of every task assigned (the start kit's ``tasks``)"""
    finishes: list = field(default_factory=list)
    """(agent, timestep) of each task finished, in order"""


def first_error(problem: Problem, row, col, ori, act) -> tuple[int, int, str] | None:
    """(agent, other agent or -1, message) of the first invalid action of one timestep, or None."""
    n, h, w = len(act), problem.height, problem.width
    ids = np.arange(n)
    fw = act == F
    nrow, ncol = row + DROW[ori] * fw, col + DCOL[ori] * fw
    unknown = act >= UNKNOWN
    off = (nrow < 0) | (nrow >= h) | (ncol < 0) | (ncol >= w)
    off[~off] = ~problem.free[nrow[~off], ncol[~off]]
    flagged: list[tuple[int, int, str]] = []
    if unknown.any() or off.any():
        i = int(np.argmax(unknown | off))
        flagged.append((i, -1, "unknown action" if unknown[i] else "unallowed move"))
        nrow, ncol = np.where(off, row, nrow), np.where(off, col, ncol)  # checked further as a wait
    nxt, prev = nrow * w + ncol, row * w + col
    if np.bincount(nxt, minlength=h * w).max() > 1:
        order = np.argsort(nxt, kind="stable")
        same = np.flatnonzero(np.r_[False, nxt[order][1:] == nxt[order][:-1]])
        starts = np.ones(n, dtype=bool)
        starts[same] = False
        head = order[np.maximum.accumulate(np.where(starts, np.arange(n), 0))]
        p = same[np.argmin(order[same])]
        flagged.append((int(order[p]), int(head[p]), "vertex conflict"))
    who = np.full(h * w, -1, dtype=np.int64)
    who[prev] = ids
    moved = np.flatnonzero(nxt != prev)
    j = who[nxt[moved]]
    swap = (j >= 0) & (j < moved)
    swap[swap] = nxt[j[swap]] == prev[moved[swap]]
    if swap.any():
        k = int(np.argmax(swap))
        flagged.append((int(moved[k]), int(j[k]), "edge conflict"))
    return min(flagged, key=lambda f: f[0]) if flagged else None


def replay(problem: Problem, actions: np.ndarray, orientations: np.ndarray | None = None) -> Replay:
    """Run (agents, timesteps) action codes from the problem's starts; count tasks as the start kit does."""
    n, steps = actions.shape
    width = problem.width
    row, col = problem.starts // width, problem.starts % width
    ori = np.full(n, START_ORIENTATION) if orientations is None else np.asarray(orientations).copy()
    counter = np.zeros(n, dtype=np.int64)
    out = Replay(events=[[] for _ in range(n)])
    next_id = 0

    def assign(agents, t):
        nonlocal next_id
        goal[agents] = problem.tasks[(counter[agents] * n + agents) % len(problem.tasks)]
        for a in agents.tolist():
            out.events[a].append([next_id, t, "assigned"])
            out.tasks.append([next_id, int(goal[a]) // width, int(goal[a]) % width])
            task_of[a] = next_id
            next_id += 1
        counter[agents] += 1

    goal = np.empty(n, dtype=np.int64)
    task_of = np.empty(n, dtype=np.int64)
    assign(np.arange(n), 0)
    for t in range(steps):
        act = actions[:, t]
        error = first_error(problem, row, col, ori, act)
        if error is not None:
            a, b, message = error
            out.errors.append([a, b, t + 1, message])
        else:
            fw = act == F
            row, col = row + DROW[ori] * fw, col + DCOL[ori] * fw
            ori = (ori + (act == R) - (act == C)) % 4
        done = np.flatnonzero(row * width + col == goal)
        if len(done):
            for a in done.tolist():
                out.events[a].append([int(task_of[a]), t + 1, "finished"])
                out.finishes.append((a, t + 1))
            out.finished += len(done)
            assign(done, t + 1)
    return out
