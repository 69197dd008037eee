"""The paper's maximum-available-space model (Algorithm 2) as a grid MDP over a layout, and its Q-updates.

One object is carried from a start cell to a storage slot. The states are the
layout's cells, index ``y * width + x``; the actions are north, south, west,
east (:data:`warehouse_ops.layout.NEIGHBOURS`). Action a in cell s leads
towards the neighbour c, and the reward is the value of c (Table III):

* c is free: a move, ``STEP`` (-1, "open path"); the episode goes on in c;
* c is the rack cell of a slot whose access cell is s: the object is stored
  there, reward ``space_reward`` x the slot's free space (the paper: 100 for a
  cell with a hundred free places, 10 for ten); the episode ends. A slot
  without room for the object is an obstacle;
* anything else (a wall, a rack approached from another side than its access
  cell, the edge of the grid): ``WALL`` (-100); the episode ends.

The transitions never change (:class:`SlotGrid`); only the slot rewards do, as
the warehouse fills and empties. The training environment
(``learning/slotting_env.py``) and the simulator's ``maxspace-q`` policy share
this module: the same transitions, the same update rule, the same greedy route.

``GAMMA`` is 1 (the paper gives no discount for Algorithm 2): a route's return
is then the slot's reward minus its moves, exactly "the most space, by the
shortest path", and the Bellman equation has one fixed point (every loop costs
a move, every cell can end its episode), which :func:`settle` reaches exactly.
"""
from __future__ import annotations

import hashlib
from typing import Sequence

import numpy as np

from ..layout import NEIGHBOURS, Slot

MOVE, STORE, BUMP = 0, 1, 2
"""kinds of (state, action): a move, storing the object in a slot, bumping into an obstacle"""
WALL, STEP = -100.0, -1.0
"""rewards of Table III: a wall or obstacle, an open cell"""
GAMMA = 1.0
"""discount of the Q-target r + GAMMA * max_a Q(s', a)"""


class SlotGrid:
    """The fixed transitions of the max-space model on one grid and its slots.

    ``kind[s, a]`` is MOVE, STORE or BUMP; ``next[s, a]`` the state a move
    leads to (-1 otherwise); ``slot[s, a]`` the slot a STORE fills (-1
    otherwise). Blocked cells are states too (every action bumps), so the
    index is always ``y * width + x``.
    """

    def __init__(self, free: np.ndarray, slots: Sequence[Slot]):
        h, w = free.shape
        self.height, self.width = h, w
        self.free = free.copy()
        n = h * w
        self.kind = np.full((n, 4), BUMP, dtype=np.int8)
        self.next = np.full((n, 4), -1, dtype=np.int64)
        self.slot = np.full((n, 4), -1, dtype=np.int64)
        ys, xs = np.nonzero(free)
        self.free_states = ys * w + xs
        for a, (dx, dy) in enumerate(NEIGHBOURS):
            nx, ny = xs + dx, ys + dy
            ok = (nx >= 0) & (nx < w) & (ny >= 0) & (ny < h)
            ok[ok] = free[ny[ok], nx[ok]]
            self.kind[self.free_states[ok], a] = MOVE
            self.next[self.free_states[ok], a] = ny[ok] * w + nx[ok]
        self.access = np.array([s.access[1] * w + s.access[0] for s in slots], dtype=np.int64)
        for i, s in enumerate(slots):
            a = NEIGHBOURS.index((s.rack[0] - s.access[0], s.rack[1] - s.access[1]))
            self.kind[self.access[i], a] = STORE
            self.slot[self.access[i], a] = i
        self.n_slots = len(slots)
        self.hash = grid_hash(free, slots)
        # the parts of a target that never change, for :meth:`targets`
        self._fixed = np.where(self.kind == MOVE, STEP, WALL)
        self._moves = np.where(self.kind == MOVE, GAMMA, 0.0)
        self._next0 = np.maximum(self.next, 0)
        self._has_store = (self.kind == STORE).any(axis=1)

    @property
    def n_states(self) -> int:
        return self.height * self.width

    def state(self, cell: tuple[int, int]) -> int:
        """The state of cell (x, y)."""
        return cell[1] * self.width + cell[0]

    def cell(self, state: int) -> tuple[int, int]:
        """The cell (x, y) of a state."""
        return state % self.width, state // self.width

    def predecessors(self, states: np.ndarray) -> np.ndarray:
        """States with a move into one of *states*, sorted (moves are symmetric: their free neighbours)."""
        nxt = self.next[states].ravel()
        mark = np.zeros(self.n_states, dtype=bool)
        mark[nxt[nxt >= 0]] = True
        return np.flatnonzero(mark)

    def targets(self, states: np.ndarray, v: np.ndarray, slot_reward: np.ndarray) -> np.ndarray:
        """Q-targets of every action of *states*, shape (len(states), 4): r, plus GAMMA * V(s') after a move.

        *v* is max_a Q(s, a) per state; *slot_reward* the reward of storing in
        each slot (see :func:`slot_rewards`).
        """
        target = self._fixed[states] + self._moves[states] * v[self._next0[states]]
        with_store = self._has_store[states]
        if with_store.any():
            slot = self.slot[states[with_store]]
            part = target[with_store]
            part[slot >= 0] = slot_reward[slot[slot >= 0]]
            target[with_store] = part
        return target

    def rollout(self, q: np.ndarray, start: int) -> tuple[list[int], int | None]:
        """The greedy route from *start*: the states visited and the slot it stores in.

        The slot is None when the greedy action bumps or the route comes back
        to a state it visited (it would loop for ever).
        """
        path, seen, s = [start], {start}, start
        while True:
            a = int(np.argmax(q[s]))
            kind = self.kind[s, a]
            if kind == STORE:
                return path, int(self.slot[s, a])
            if kind == BUMP:
                return path, None
            s = int(self.next[s, a])
            if s in seen:
                return path, None
            path.append(s)
            seen.add(s)


def grid_hash(free: np.ndarray, slots: Sequence[Slot]) -> str:
    """SHA-256 of what the transitions depend on: the free grid and each slot's rack and access cell."""
    rows = "\n".join("".join("." if f else "#" for f in row) for row in free)
    racks = ";".join(f"{s.rack[0]},{s.rack[1]}>{s.access[0]},{s.access[1]}" for s in slots)
    return hashlib.sha256(f"{rows}\n{racks}".encode()).hexdigest()


def slot_rewards(free_space: np.ndarray, qty: int, space_reward: float) -> np.ndarray:
    """Reward of storing *qty* units in each slot: *space_reward* x its free space, or WALL if it has no room."""
    free_space = np.asarray(free_space)
    return np.where(free_space >= qty, space_reward * free_space, WALL).astype(np.float64)


def q_update(q: np.ndarray, s, a, reward, s_next, terminated, alpha: float, gamma: float = GAMMA):
    """Algorithm 2's update, in place: Q(s, a) += alpha (target - Q(s, a)); returns target - Q(s, a).

    target = r at a terminal state, else r + gamma max_a' Q(s', a'). Scalars
    or equally long index arrays (one update per entry).
    """
    target = np.where(terminated, reward, reward + gamma * q[s_next].max(axis=-1))
    td = target - q[s, a]
    q[s, a] += alpha * td
    return td


def lower_bound(grid: SlotGrid) -> float:
    """A value no state's Q can be below: bumping after walking every cell (each cell can bump within that)."""
    return WALL + STEP * grid.n_states


def settle(grid: SlotGrid, q: np.ndarray, slot_reward: np.ndarray, states: np.ndarray,
           max_rounds: int | None = None) -> int | None:
    """Q-updates until the table is consistent with *slot_reward*; the rounds it took, or None past *max_rounds*.

    Each round applies Q(s, a) += alpha (target - Q(s, a)) with alpha = 1 to
    every action of the active states at once (the transitions are known and
    deterministic, so there is no noise to average and alpha = 1 is exact:
    deterministic Q-learning, Mitchell 1997, ch. 13); the states whose value
    changed make their predecessors active for the next round. It starts from
    *states* (those whose targets may have changed). From a table at or below
    the fixed point it takes at most one round per move of the longest best
    route; from above it may crawl down, which *max_rounds* cuts short.
    """
    v = q.max(axis=1)
    active = np.unique(states)
    rounds = 0
    while active.size:
        if max_rounds is not None and rounds >= max_rounds:
            return None
        target = grid.targets(active, v, slot_reward)
        q[active] = target
        new = target.max(axis=1)
        moved = new != v[active]
        changed = active[moved]
        v[changed] = new[moved]
        active = grid.predecessors(changed)
        rounds += 1
    return rounds


def sweep(grid: SlotGrid, q: np.ndarray, slot_reward: np.ndarray) -> int:
    """Q-updates in sweeps until the table is consistent with *slot_reward*, from a table at or below the truth;
    the rounds it took.

    The same update with alpha = 1 as :func:`settle`, in Gauss-Seidel order
    (fast sweeping): each round passes along every row left to right and right
    to left, then along every column both ways, and a pass carries a value
    along a whole run of free cells at once (a running maximum, vectorised), so
    a round settles every route with one more turn. From below, values only
    rise, so every pass may keep the better of old and new (GAMMA = 1 and
    STEP = -1 per cell). Then every Q-value is set to its target once.
    """
    free = grid.free
    v = np.where(free.ravel(), np.maximum(q.max(axis=1), _terminal_values(grid, slot_reward)), -np.inf)
    v = v.reshape(free.shape)
    rounds = 0
    while rounds < len(grid.free_states):  # each round settles at least one more cell of every route
        rounds += 1
        old = v
        v = _run_pass(v, free)
        v = _run_pass(v[:, ::-1], free[:, ::-1])[:, ::-1]
        v = _run_pass(v.T, free.T).T
        v = _run_pass(v.T[:, ::-1], free.T[:, ::-1])[:, ::-1].T
        if np.array_equal(v, old):
            break
    v = np.where(free, v, WALL).ravel()  # blocked states only ever bump
    q[:] = grid.targets(np.arange(grid.n_states), v, slot_reward)
    return rounds


def _terminal_values(grid: SlotGrid, slot_reward: np.ndarray) -> np.ndarray:
    """Each state's best target among its actions that end the episode (bump or store); -inf if none."""
    stored = np.append(slot_reward, -np.inf)[grid.slot]
    return np.where(grid.kind == BUMP, WALL, np.where(grid.kind == STORE, stored, -np.inf)).max(axis=1)


def _run_pass(v: np.ndarray, free: np.ndarray) -> np.ndarray:
    """v(x) = max(v(x), v(x') + STEP (x - x')) for x' left of x in the same run of free cells, on every row.

    A running maximum of v(x) - STEP x, kept inside each run by adding an
    offset per run larger than any difference of values (whole numbers, so
    the sums are exact).
    """
    x = np.arange(v.shape[1])
    span = 4.0 * (np.abs(v[free]).max(initial=0.0) + v.shape[1] + 1.0)
    offset = np.cumsum(~free, axis=1) * span
    best = np.maximum.accumulate(np.where(free, v - STEP * x, -np.inf) + offset, axis=1)
    return np.where(free, best - offset + STEP * x, -np.inf)


def basin(grid: SlotGrid, q: np.ndarray, slots: np.ndarray) -> np.ndarray:
    """States whose greedy route (in a consistent table) ends storing in one of *slots*.

    Each state points to where its greedy action leads (a terminal action to
    itself); pointer jumping (``end = end[end]``, log2 of the longest route
    times) finds every route's last state at once.
    """
    rows = np.arange(len(q))
    greedy = q.argmax(axis=1)
    kind = grid.kind[rows, greedy]
    end = np.where(kind == MOVE, grid.next[rows, greedy], rows)
    for _ in range(int(np.ceil(np.log2(max(len(q), 2)))) + 1):
        jumped = end[end]
        if np.array_equal(jumped, end):
            break
        end = jumped
    stored = np.where(kind == STORE, grid.slot[rows, greedy], -1)
    return np.flatnonzero(np.isin(stored[end], slots))
