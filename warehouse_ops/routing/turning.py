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
"""
from __future__ import annotations

import heapq
from typing import NamedTuple

import numpy as np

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
        restart = 0.0 if motion.accel is None else motion.speed / motion.accel
        return cls(1.0 / motion.speed, motion.turn_s, restart)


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


TURNS_LEFT = {(h, sx, sy): turns_left(h, sx, sy) for h in (FREE, 0, 1, 2, 3) for sx in (-1, 0, 1) for sy in (-1, 0, 1)}
""":func:`turns_left` by heading and the signs of dx, dy (the search's hot path looks it up)."""
QUARTERS = {(a, b): quarters(a, b) for a in (FREE, 0, 1, 2, 3) for b in range(4)}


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
    dist = memoryview(np.ascontiguousarray(dmap).ravel())
    open_ = memoryview(free.ravel().view(np.uint8))
    gx, gy = goal
    goal_i = gy * width + gx
    if dist[start[1] * width + start[0]] < 0:
        return None
    blocked = {y * width + x for x, y in avoid}
    step_s, turn_s, restart_s = costs
    h0 = quarter_of(heading_deg)
    s0 = start[1] * width + start[0]
    best = {(s0, h0): 0.0}
    parent = {(s0, h0): None}
    heap = [(dist[s0] * step_s + turns_left(h0, gx - start[0], gy - start[1]) * turn_s, 0.0, s0, h0)]
    turns, quarter = TURNS_LEFT, QUARTERS
    inf = float("inf")
    while heap:
        _, neg_g, i, h = heapq.heappop(heap)
        state, g = (i, h), -neg_g
        if g > best[state]:  # popped before at a lower cost (the heuristic is consistent)
            continue
        if i == goal_i:
            return _unwind(parent, state, width)
        x, y = i % width, i // width
        for d, (dx, dy) in enumerate(STEPS):
            nx_, ny = x + dx, y + dy
            if not (0 <= nx_ < width and 0 <= ny < height):
                continue
            j = ny * width + nx_
            if not open_[j] or j in blocked or dist[j] < 0:
                continue
            cost = g + step_s
            if d != h or g == 0.0:
                cost += quarter[h, d] * turn_s + restart_s
            nxt = (j, d)
            if best.get(nxt, inf) <= cost:
                continue
            best[nxt] = cost
            parent[nxt] = state
            sx, sy = gx - nx_, gy - ny
            f = cost + dist[j] * step_s + turns[d, (sx > 0) - (sx < 0), (sy > 0) - (sy < 0)] * turn_s
            heapq.heappush(heap, (f, -cost, j, d))
    return None


def _unwind(parent: dict, state, width: int) -> list[Cell]:
    out = []
    while state is not None:
        i = state[0]
        out.append((i % width, i // width))
        state = parent[state]
    return out[::-1]
