"""Exact 4-connected grid distances: BFS trees and maps cached per goal, and path descent.

The BFS is the cold cost of every new goal (a route query, a robot's first trip
to a slot), so numba compiles it; it visits neighbours in ascending cell index
(up, left, right, down), so its tree is the one a breadth-first search of the
grid's sorted adjacency gives.
"""
from __future__ import annotations

from collections import OrderedDict
from functools import cache, lru_cache

import numpy as np

Cell = tuple[int, int]
UNREACHABLE = -1
NO_PARENT = -9999  # the tree's parent of the goal and of unreached cells


def components(free: np.ndarray) -> np.ndarray:
    """Label the 4-connected regions of free cells (0 = blocked)."""
    from scipy import ndimage
    label, _ = ndimage.label(free)
    return label


def moves(free: np.ndarray) -> np.ndarray:
    """Per cell (flat, row-major) the free neighbours as bits: 1 up, 2 left, 4 right, 8 down (0 for blocked cells)."""
    pad = np.pad(free, 1)
    inner = pad[1:-1, 1:-1]
    bits = ((inner & pad[:-2, 1:-1]) * 1 + (inner & pad[1:-1, :-2]) * 2 + (inner & pad[1:-1, 2:]) * 4
            + (inner & pad[2:, 1:-1]) * 8)
    return np.ascontiguousarray(bits, dtype=np.uint8).ravel()


@cache
def _compiled():
    """(:func:`_bfs`, :func:`_walk`) compiled by numba (imported on the first BFS)."""
    from numba import njit
    return njit(cache=True, nogil=True)(_bfs), njit(cache=True, nogil=True)(_walk)


def _bfs(moves, width, goal, parent, dist):  # pragma: no cover  (compiled)
    """Breadth-first from *goal* (-1: none) over the grid of :func:`moves`: fills *parent* (the next cell towards
    the goal) and *dist*; neighbours in ascending index, as a search of the grid's sorted adjacency visits them."""
    parent[:] = NO_PARENT
    dist[:] = UNREACHABLE
    if goal < 0:
        return
    queue = np.empty(moves.size, np.int64)
    queue[0] = goal
    dist[goal] = 0
    head, tail = 0, 1
    while head < tail:
        i = queue[head]
        head += 1
        d = dist[i] + 1
        m = moves[i]
        for bit, j in ((1, i - width), (2, i - 1), (4, i + 1), (8, i + width)):
            if m & bit and dist[j] < 0:
                dist[j] = d
                parent[j] = i
                queue[tail] = j
                tail += 1


def _walk(parent, start, goal):  # pragma: no cover  (compiled)
    """The cell indices from *start* up the tree *parent* to *goal*, both included (empty if none)."""
    n = 1
    i = start
    while i != goal:
        i = parent[i]
        if i < 0:
            return np.empty(0, np.int64)
        n += 1
    out = np.empty(n, np.int64)
    i = start
    for k in range(n):
        out[k] = i
        i = parent[i]
    return out


@lru_cache(maxsize=8)
def cell_table(width: int, height: int) -> tuple[Cell, ...]:
    """Grid index (y * width + x) -> (x, y), one table per grid shape, shared by every DistanceMaps of it."""
    return tuple((i % width, i // width) for i in range(width * height))


class DistanceMaps:
    """Exact BFS shortest-path trees and distance maps to goal cells, kept per goal (LRU).

    A goal's tree gives the next cell towards it from every cell, so a path is
    a walk up the tree; its distance map comes from the same BFS. The cache
    holds at most *budget_mb* of trees and maps (about 6 bytes per grid cell
    and goal on grids under 32,768 cells, 8 above).
    """

    def __init__(self, free: np.ndarray, budget_mb: float = 256.0):
        self.free = free
        self.height, self.width = free.shape
        self._small = np.int16 if free.size < 2**15 else np.int32
        per_goal = free.size * (4 + np.dtype(self._small).itemsize)
        self.max_maps = max(64, int(budget_mb * 2**20 / per_goal))
        self._moves = moves(free)
        self._trees: OrderedDict[Cell, tuple] = OrderedDict()
        self.computed = 0
        self._cell = cell_table(self.width, self.height)

    def _tree(self, goal: Cell) -> tuple:
        """(parents, distance map (height, width))."""
        entry = self._trees.get(goal)
        if entry is not None:
            self._trees.move_to_end(goal)
            return entry
        x, y = goal
        n = self.height * self.width
        parent, dist = np.empty(n, dtype=np.int32), np.empty(n, dtype=self._small)
        inside = 0 <= x < self.width and 0 <= y < self.height and self.free[y, x]
        _compiled()[0](self._moves, self.width, y * self.width + x if inside else -1, parent, dist)
        dist = dist.reshape(self.height, self.width)
        dist.flags.writeable = False
        entry = (parent, dist)
        self._trees[goal] = entry
        self.computed += 1
        if len(self._trees) > self.max_maps:
            self._trees.popitem(last=False)
        return entry

    def cached(self, goal: Cell) -> bool:
        """Whether *goal*'s tree is in the cache (read without touching its LRU order)."""
        return goal in self._trees

    def to(self, goal: Cell) -> np.ndarray:
        """Distance of every cell to *goal*, shape (height, width); -1 unreachable."""
        return self._tree(goal)[1]

    def distance(self, start: Cell, goal: Cell) -> int:
        """Shortest 4-connected length from *start* to *goal*, or -1."""
        return int(self.to(goal)[start[1], start[0]])

    def path(self, start: Cell, goal: Cell) -> list[Cell] | None:
        """A shortest path start..goal (both included), walked up the goal's tree."""
        parent = self._tree(goal)[0]
        w = self.width
        walk = _compiled()[1](parent, start[1] * w + start[0], goal[1] * w + goal[0])
        return list(map(self._cell.__getitem__, walk.tolist())) if len(walk) else None
