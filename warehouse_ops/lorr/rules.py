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


def step_table(problem: Problem) -> np.ndarray:
    """(cells, 4) location one cell ahead of each location in each orientation; -1 off the map or blocked."""
    h, w = problem.height, problem.width
    row, col = np.divmod(np.arange(h * w), w)
    table = np.full((h * w, 4), -1, dtype=np.int64)
    for o in range(4):
        r, c = row + DROW[o], col + DCOL[o]
        inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
        ok = inside.copy()
        ok[inside] = problem.free[r[inside], c[inside]]
        table[ok, o] = (r * w + c)[ok]
    return table


class Checker:
    """Checks one timestep's actions as the start kit does, with scratch arrays kept between timesteps."""

    def __init__(self, problem: Problem, n: int):
        self.table = step_table(problem)
        self.ids = np.arange(n)
        self.last = np.zeros(problem.height * problem.width, dtype=np.int64)
        """cell -> the last agent written there (read only where that agent is known to be)"""

    def first_error(self, loc: np.ndarray, ori: np.ndarray, act: np.ndarray) -> tuple[int, int, str] | None:
        """(agent, other agent or -1, message) of the first invalid action, in agent order, or None."""
        ids, last = self.ids, self.last
        fw = act == F
        ahead = self.table[loc, ori]
        unknown = act >= UNKNOWN
        off = fw & (ahead < 0)
        flagged: list[tuple[int, int, str]] = []
        if unknown.any() or off.any():
            i = int(np.argmax(unknown | off))
            flagged.append((i, -1, "unknown action" if unknown[i] else "unallowed move"))
            fw &= ~off  # checked further as a wait
        nxt = np.where(fw, ahead, loc)
        last[nxt] = ids
        if (last[nxt] != ids).any():  # two agents end on one cell
            order = np.argsort(nxt, kind="stable")
            same = np.flatnonzero(np.r_[False, nxt[order][1:] == nxt[order][:-1]])
            heads = np.ones(len(ids), dtype=bool)
            heads[same] = False
            head = order[np.maximum.accumulate(np.where(heads, np.arange(len(ids)), 0))]
            p = same[np.argmin(order[same])]
            flagged.append((int(order[p]), int(head[p]), "vertex conflict"))
        movers = np.flatnonzero(fw)
        if len(movers):
            last[loc] = ids
            j = last[nxt[movers]]  # the agent standing where each mover goes, if any
            swap = (loc[j] == nxt[movers]) & (nxt[j] == loc[movers]) & (j < movers)
            if swap.any():
                k = int(np.argmax(swap))
                flagged.append((int(movers[k]), int(j[k]), "edge conflict"))
        return min(flagged, key=lambda f: f[0]) if flagged else None


def replay(problem: Problem, actions: np.ndarray, orientations: np.ndarray | None = None) -> Replay:
    """Run (agents, timesteps) action codes from the problem's starts; count tasks as the start kit does."""
    n, steps = actions.shape
    width = problem.width
    by_step = np.ascontiguousarray(actions.T)
    loc = problem.starts.copy()
    ori = np.full(n, START_ORIENTATION) if orientations is None else np.asarray(orientations).copy()
    checker = Checker(problem, n)
    counter = np.zeros(n, dtype=np.int64)
    goal = np.empty(n, dtype=np.int64)
    task_of = np.empty(n, dtype=np.int64)
    out = Replay(events=[[] for _ in range(n)])
    next_id = 0

    def assign(agents, t):
        nonlocal next_id
        goal[agents] = problem.tasks[(counter[agents] * n + agents) % len(problem.tasks)]
        task_of[agents] = np.arange(next_id, next_id + len(agents))
        for a, task, g in zip(agents.tolist(), task_of[agents].tolist(), goal[agents].tolist()):
            out.events[a].append([task, t, "assigned"])
            out.tasks.append([task, g // width, g % width])
        next_id += len(agents)
        counter[agents] += 1

    assign(np.arange(n), 0)
    for t in range(steps):
        act = by_step[t]
        error = checker.first_error(loc, ori, act)
        if error is not None:
            a, b, message = error
            out.errors.append([a, b, t + 1, message])
        else:
            fw = act == F
            loc = np.where(fw, checker.table[loc, ori], loc)
            ori = (ori + (act == R) - (act == C)) % 4
        done = np.flatnonzero(loc == goal)
        if len(done):
            for a, task in zip(done.tolist(), task_of[done].tolist()):
                out.events[a].append([task, t + 1, "finished"])
                out.finishes.append((a, t + 1))
            out.finished += len(done)
            assign(done, t + 1)
    return out
