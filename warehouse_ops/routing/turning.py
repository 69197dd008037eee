"""Turn-aware A* over (cell, heading) states: paths of least travel time when turning costs time.

A state is a cell and the heading the robot arrived with (0..3 quarters:
north, east, south, west). Moving one cell costs ``1 / robots.speed`` (a
cell at top speed); moving in a new direction first costs ``robots.turn_s``
per 90 degrees (a U-turn two) and, with ``robots.accel``, ``speed / accel``
more: a run that stops and starts again from rest takes ``n / speed +
speed / accel`` for its n cells (the trapezoid's time; short runs that never
reach top speed take less, so with acceleration the cost is an upper bound
per run, the approximation this planner makes). The first run counts that
restart too, so without acceleration, or with runs long enough to reach top
speed, a path's cost is exactly the time the simulator takes to drive it
(:func:`path_cost`).

The heuristic is the goal's exact BFS distance times ``1 / speed`` plus a
lower bound on the turns still to make: the goal lies in one or two of the
four directions, and every one of them not yet faced costs at least one
quarter turn, two for the opposite one. It is consistent, so A* expands
each state once and returns a path of least cost.

The search is the hot loop of every re-plan, so numba compiles it (cached
on disk beside the module; the first run of a fresh checkout compiles it
in about 2 s, later processes load it in about 0.5 s). Its per-state arrays
are made once per grid size and reused, each entry valid only for the
search that wrote it.
"""
from __future__ import annotations

import heapq
from typing import NamedTuple

from functools import cache

import numpy as np

from ..distances import cell_table
from ..layout import Cell
from ..motion import HEADINGS, Motion

STEPS = ((0, -1), (1, 0), (0, 1), (-1, 0))
"""(dx, dy) of heading 0..3 (north, east, south, west)."""
FREE = -1
"""The start heading of a query that does not know the robot's heading: its first turn is free."""


class TurnCosts(NamedTuple):
    """Seconds the turn-aware planner charges."""
    step_s: float
    turn_s: float
    restart_s: float

    @classmethod
    def of(cls, motion: Motion) -> TurnCosts:
        """The costs of a scenario's motion: a cell at top speed, a quarter turn, a restart from rest."""
        return cls(1.0 / motion.speed, motion.turn_s, motion.restart_s)


def quarters(a: int, b: int) -> int:
    """Quarter turns from heading *a* to heading *b* (0, 1 or 2); none from :data:`FREE`."""
    if a == FREE:
        return 0
    d = (b - a) % 4
    return 2 if d == 2 else d and 1


def quarter_of(heading_deg: int | None) -> int:
    """Heading in degrees (``robot.heading``) as 0..3, or :data:`FREE` for None."""
    return FREE if heading_deg is None else heading_deg // 90 % 4


def turns_left(h: int, dx: int, dy: int) -> int:
    """A lower bound on the quarter turns from heading *h* to reach a goal *dx*, *dy* away."""
    need = []
    if dx:
        need.append(1 if dx > 0 else 3)
    if dy:
        need.append(2 if dy > 0 else 0)
    if not need:
        return 0
    if len(need) == 1:
        return quarters(h, need[0])
    return 1 + min(quarters(h, need[0]), quarters(h, need[1]))




def path_cost(path: list[Cell], heading_deg: int | None, costs: TurnCosts) -> float:
    """The planner's cost of driving *path* from *heading_deg* (the simulated time of it, see the module)."""
    total, h = 0.0, quarter_of(heading_deg)
    for k, ((x0, y0), (x1, y1)) in enumerate(zip(path, path[1:])):
        d = HEADINGS[(x1 - x0, y1 - y0)] // 90
        total += costs.step_s
        if d != h or k == 0:  # a new run (the first one too) starts from rest
            total += quarters(h, d) * costs.turn_s + costs.restart_s
        h = d
    return total


def plan_turning(free: np.ndarray, dmap: np.ndarray, start: Cell, goal: Cell, heading_deg: int | None,
                 costs: TurnCosts, avoid: frozenset[Cell] = frozenset()) -> list[Cell] | None:
    """A least-cost path *start*..*goal* not entering *avoid*, starting with *heading_deg* (None: any)."""
    height, width = free.shape
    if dmap[start[1], start[0]] < 0:
        return None
    blocked = np.fromiter((y * width + x for x, y in avoid), dtype=np.int64, count=len(avoid)) if avoid else _NONE
    cells = _compiled_search()(free.ravel().view(np.uint8), dmap.ravel(), width, start[1] * width + start[0],
                               quarter_of(heading_deg), goal[1] * width + goal[0], blocked, *map(float, costs),
                               _TURNS_LEFT, _QUARTERS, *_scratch(free.size))
    if not len(cells):
        return None
    table = cell_table(width, height)
    return [table[i] for i in cells.tolist()]


_NONE = np.zeros(0, dtype=np.int64)
"""No cell to avoid."""
_TURNS_LEFT = np.array([[[turns_left(h, sx, sy) for sy in (-1, 0, 1)] for sx in (-1, 0, 1)] for h in (0, 1, 2, 3, FREE)],
                       dtype=np.int64)
""":func:`turns_left` by heading (index 4: :data:`FREE`) and the signs of dx, dy plus one."""
_QUARTERS = np.array([[quarters(a, b) for b in range(4)] for a in (0, 1, 2, 3, FREE)], dtype=np.int64)
""":func:`quarters` from heading *a* (index 4: :data:`FREE`) to *b*."""


_SCRATCH: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}


def _scratch(cells: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The search's per-state arrays for a grid of *cells* (best cost, parent, the search that set them, that
    search's number), made once and reused: a search reads a state's entries only if it set them itself."""
    if cells not in _SCRATCH:
        states = 4 * cells + 1
        _SCRATCH[cells] = (np.zeros(states), np.zeros(states, np.int64), np.zeros(states, np.int64),
                           np.zeros(1, np.int64))
    return _SCRATCH[cells]


@cache
def _compiled_search():
    """:func:`_search` compiled by numba (imported here, so runs with free turns do not load it)."""
    from numba import njit
    return njit(cache=True)(_search)


def _search(open_, dist, width, s0, h0, goal_i, blocked, step_s, turn_s, restart_s, turns, quarter,
            best, parent, stamp, searches):  # pragma: no cover
    """A* over states ``cell * 4 + heading`` (compiled: the hot loop of a re-plan); the path's cell indices."""
    n = open_.size
    height = n // width
    gx, gy = goal_i % width, goal_i // width
    searches[0] += 1
    me = searches[0]
    root = 4 * n  # the start state; its heading is h0 (4: FREE)
    hs = 4 if h0 < 0 else h0
    best[root], parent[root], stamp[root] = 0.0, -1, me
    sx, sy = gx - s0 % width, gy - s0 // width
    heap = [(dist[s0] * step_s + turns[hs, (sx > 0) - (sx < 0) + 1, (sy > 0) - (sy < 0) + 1] * turn_s, 0.0, root)]
    while heap:
        _, neg_g, state = heapq.heappop(heap)
        g = -neg_g
        if g > best[state]:
            continue
        if state == root:
            i, h = s0, hs
        else:
            i, h = state // 4, state % 4
        if i == goal_i:
            length, at = 1, state
            while at != root:
                length, at = length + 1, parent[at]
            out = np.empty(length, dtype=np.int64)
            for k in range(length - 1, -1, -1):
                out[k] = s0 if state == root else state // 4
                state = parent[state]
            return out
        x, y = i % width, i // width
        for d in range(4):
            nx_ = x + (d == 1) - (d == 3)
            ny = y + (d == 2) - (d == 0)
            if nx_ < 0 or nx_ >= width or ny < 0 or ny >= height:
                continue
            j = ny * width + nx_
            if open_[j] == 0 or dist[j] < 0:
                continue
            hit = False
            for b in blocked:
                if b == j:
                    hit = True
                    break
            if hit:
                continue
            cost = g + step_s
            if d != h or state == root:
                cost += quarter[h, d] * turn_s + restart_s
            nxt = j * 4 + d
            if stamp[nxt] == me and best[nxt] <= cost:
                continue
            best[nxt], parent[nxt], stamp[nxt] = cost, state, me
            sx, sy = gx - nx_, gy - ny
            f = cost + dist[j] * step_s + turns[d, (sx > 0) - (sx < 0) + 1, (sy > 0) - (sy < 0) + 1] * turn_s
            heapq.heappush(heap, (f, -cost, nxt))
    return np.empty(0, dtype=np.int64)
