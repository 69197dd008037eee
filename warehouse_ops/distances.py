"""Exact 4-connected grid distances: BFS maps cached per goal, and path descent."""
from __future__ import annotations

from collections import OrderedDict
from functools import lru_cache

import numpy as np

Cell = tuple[int, int]
UNREACHABLE = -1


def components(free: np.ndarray) -> np.ndarray:
    """Label the 4-connected regions of free cells (0 = blocked)."""
    from scipy import ndimage
    label, _ = ndimage.label(free)
    return label


def grid_csr(free: np.ndarray):
    """Sparse adjacency matrix of the free cells (index = y * width + x)."""
    from scipy import sparse
    h, w = free.shape
    idx = np.arange(h * w).reshape(h, w)
    rows, cols = [], []
    right = free[:, :-1] & free[:, 1:]
    down = free[:-1, :] & free[1:, :]
    rows += [idx[:, :-1][right], idx[:-1, :][down]]
    cols += [idx[:, 1:][right], idx[1:, :][down]]
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    data = np.ones(2 * len(r), dtype=np.float64)
    return sparse.csr_matrix((data, (np.concatenate([r, c]), np.concatenate([c, r]))), shape=(h * w, h * w))


def bfs_levels(order: np.ndarray, pred: np.ndarray, n: int) -> np.ndarray:
    """Distances from a BFS order and its predecessors (-1 where unreached).

    In BFS order each level is the run of the previous level's children, so
    with ``children[p]`` = how many nodes have their parent at a position
    <= p, the level starting at b is followed by one starting at
    1 + children[b - 1]. One lookup per level.
    """
    m = len(order)
    pos = np.empty(n, dtype=np.int64)
    pos[order] = np.arange(m)
    children = memoryview(np.cumsum(np.bincount(pos[pred[order[1:]]], minlength=m)))
    bounds = [0, 1]
    while bounds[-1] < m:
        bounds.append(1 + children[bounds[-1] - 1])
    sizes = np.diff(bounds)
    dist = np.full(n, UNREACHABLE, dtype=np.int32)
    dist[order] = np.repeat(np.arange(len(sizes), dtype=np.int32), sizes)
    return dist


@lru_cache(maxsize=8)
def cell_table(width: int, height: int) -> tuple[Cell, ...]:
    """Grid index (y * width + x) -> (x, y), one table per grid shape, shared by every DistanceMaps of it."""
    return tuple((i % width, i // width) for i in range(width * height))


class DistanceMaps:
    """Exact BFS shortest-path trees and distance maps to goal cells, kept per goal (LRU).

    A goal's tree gives the next cell towards it from every cell, so a path is
    a walk up the tree; its distance map is derived from the same BFS when a
    distance is asked for. The cache holds at most *budget_mb* of trees and
    maps (about 6 bytes per grid cell and goal).
    """

    def __init__(self, free: np.ndarray, budget_mb: float = 256.0):
        self.free = free
        self.height, self.width = free.shape
        self.max_maps = max(64, int(budget_mb * 2**20 / (6 * free.size)))
        self._csr = grid_csr(free)
        self._trees: OrderedDict[Cell, tuple] = OrderedDict()
        self.computed = 0
        self._cell = cell_table(self.width, self.height)

    def _tree(self, goal: Cell) -> tuple:
        """(BFS order, predecessors, predecessors as a memoryview, distance map or None)."""
        entry = self._trees.get(goal)
        if entry is not None:
            self._trees.move_to_end(goal)
            return entry
        from scipy.sparse.csgraph import breadth_first_order
        x, y = goal
        n = self.height * self.width
        if not (0 <= x < self.width and 0 <= y < self.height) or not self.free[y, x]:
            order, pred = np.array([], dtype=np.int32), np.full(n, -9999, dtype=np.int32)
        else:
            order, pred = breadth_first_order(self._csr, y * self.width + x, directed=True,
                                              return_predecessors=True)
            pred = pred.astype(np.int32)
        entry = [order, pred, memoryview(pred), None]
        self._trees[goal] = entry
        self.computed += 1
        if len(self._trees) > self.max_maps:
            self._trees.popitem(last=False)
        return entry

    def to(self, goal: Cell) -> np.ndarray:
        """Distance of every cell to *goal*, shape (height, width); -1 unreachable."""
        entry = self._tree(goal)
        if entry[3] is None:
            if entry[0] is not None and len(entry[0]):
                dist = bfs_levels(entry[0], entry[1], self.height * self.width)
            else:
                dist = np.full(self.height * self.width, UNREACHABLE, dtype=np.int32)
            small = np.int16 if self.free.size < 2**15 else np.int32
            dist = dist.astype(small).reshape(self.height, self.width)
            dist.flags.writeable = False
            entry[3] = dist
            entry[0] = None  # the BFS order is only needed for the distances
        return entry[3]

    def distance(self, start: Cell, goal: Cell) -> int:
        """Shortest 4-connected length from *start* to *goal*, or -1."""
        return int(self.to(goal)[start[1], start[0]])

    def path(self, start: Cell, goal: Cell) -> list[Cell] | None:
        """A shortest path start..goal (both included), walked up the goal's tree."""
        _, _, nxt, _ = self._tree(goal)
        w, cell = self.width, self._cell
        i, end = start[1] * w + start[0], goal[1] * w + goal[0]
        if i != end and nxt[i] < 0:
            return None
        path = [start]
        while i != end:
            i = nxt[i]
            path.append(cell[i])
        return path
