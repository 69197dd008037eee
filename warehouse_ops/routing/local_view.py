"""What a robot sees around itself: the state encoding of the ``qtables`` policy.

A robot looks at its four neighbours (north, south, west, east). Each is one
of nine codes:

* 0: blocked (a wall, a rack or off the grid);
* 1..8 = 1 + 2 * occupancy + descends, where *descends* is 1 when the cell is
  one step nearer the goal (its BFS distance is smaller) and *occupancy* is
  0 free, 1 free but within one cell (Chebyshev) of a human, 2 held by a
  robot, 3 held by a human.

The four codes are then turned and mirrored into one canonical orientation
(the smallest of the 8 symmetries of the square), so a lesson learnt heading
east holds heading north, and on any map: the view names no cell, goal or
map. Actions are relative to that orientation (the paper's "front, back,
left, right", plus wait): action j moves to the neighbour that the
canonical view lists j-th, action ``WAIT`` stays.

    state, frame = encode(free, dist, holder, humans, near, cell)
    nxt = target(cell, action, frame)
"""
from __future__ import annotations

import numpy as np

from ..layout import NEIGHBOURS, Cell

NAME = "local-view-v1"
CODES = 9
N_STATES = CODES ** len(NEIGHBOURS)
WAIT = len(NEIGHBOURS)
N_ACTIONS = WAIT + 1
ACTIONS = ("first", "second", "third", "fourth", "wait")
NEAR_RADIUS = 1
FREE, NEAR_HUMAN, ROBOT, HUMAN = range(4)


def _symmetries() -> list[tuple[int, ...]]:
    """The 8 symmetries of the square as permutations of the directions (north, south, west, east)."""
    turn = (2, 3, 1, 0)  # after a quarter turn, direction j shows what direction turn[j] showed
    mirror = (0, 1, 3, 2)  # west and east swapped
    group, frontier = {(0, 1, 2, 3)}, [(0, 1, 2, 3)]
    while frontier:
        p = frontier.pop()
        for g in (turn, mirror):
            q = tuple(p[g[j]] for j in range(4))
            if q not in group:
                group.add(q)
                frontier.append(q)
    return sorted(group)


FRAMES = tuple(_symmetries())


def _canonical_table() -> tuple[np.ndarray, np.ndarray]:
    """For every raw view id: its canonical state id and the frame (index into FRAMES) that gives it."""
    state = np.empty(N_STATES, np.int32)
    frame = np.empty(N_STATES, np.int8)
    for raw in range(N_STATES):
        codes = decode(raw)
        best = min((tuple(codes[p[j]] for j in range(4)), k) for k, p in enumerate(FRAMES))
        state[raw], frame[raw] = view_id(best[0]), best[1]
    return state, frame


def view_id(codes) -> int:
    """The id of four neighbour codes (base 9, north first)."""
    n, s, w, e = codes
    return ((n * CODES + s) * CODES + w) * CODES + e


def decode(state: int) -> tuple[int, int, int, int]:
    """The four neighbour codes of a view id."""
    out = []
    for _ in range(4):
        state, c = divmod(state, CODES)
        out.append(c)
    return tuple(reversed(out))


_CANON, _FRAME = _canonical_table()
CANONICAL_STATES = frozenset(int(s) for s in np.unique(_CANON))


def near_cells(holder: dict[Cell, str], humans: set[str]) -> set[Cell]:
    """Cells within NEAR_RADIUS (Chebyshev) of a human."""
    r = NEAR_RADIUS
    out: set[Cell] = set()
    for (x, y), agent in holder.items():
        if agent in humans:
            out.update((x + dx, y + dy) for dy in range(-r, r + 1) for dx in range(-r, r + 1))
    return out


def neighbour_codes(free: np.ndarray, dist: np.ndarray, holder: dict[Cell, str], humans: set[str],
                    near: set[Cell], cell: Cell) -> tuple[int, int, int, int]:
    """The raw code of each neighbour of *cell* (north, south, west, east); *dist* = the goal's BFS map."""
    h, w = free.shape
    x, y = cell
    here = dist[y, x]
    codes = []
    for dx, dy in NEIGHBOURS:
        nx, ny = x + dx, y + dy
        if not (0 <= nx < w and 0 <= ny < h) or not free[ny, nx]:
            codes.append(0)
            continue
        d = dist[ny, nx]
        descends = 1 if 0 <= d < here else 0
        other = holder.get((nx, ny))
        occupancy = (HUMAN if other in humans else ROBOT) if other is not None else \
            NEAR_HUMAN if (nx, ny) in near else FREE
        codes.append(1 + 2 * occupancy + descends)
    return tuple(codes)


def encode(free: np.ndarray, dist: np.ndarray, holder: dict[Cell, str], humans: set[str],
           near: set[Cell], cell: Cell) -> tuple[int, int]:
    """(canonical state id, frame index) of the robot at *cell*."""
    raw = view_id(neighbour_codes(free, dist, holder, humans, near, cell))
    return int(_CANON[raw]), int(_FRAME[raw])


def target(cell: Cell, action: int, frame: int) -> Cell:
    """The cell that canonical *action* leads to from *cell* in *frame* (WAIT: *cell* itself)."""
    if action == WAIT:
        return cell
    dx, dy = NEIGHBOURS[FRAMES[frame][action]]
    return cell[0] + dx, cell[1] + dy


def describe() -> dict:
    """The encoding, for ``policy.json``: a policy works only with the encoding it was trained on."""
    return {"name": NAME, "n_states": N_STATES, "n_actions": N_ACTIONS, "actions": list(ACTIONS),
            "near_radius": NEAR_RADIUS,
            "neighbour_code": "0 blocked; 1 + 2*occupancy + descends (occupancy 0 free, 1 near a human, "
                              "2 robot, 3 human; descends 1 = one step nearer the goal)",
            "orientation": "canonical: the smallest of the 8 turns and mirrors of (north, south, west, east)"}
