"""Exact 4-connected grid distances: BFS maps cached per goal, and path descent."""
from __future__ import annotations

from collections import OrderedDict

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
    data = np.ones(2 * len(r), dtype=np.int8)
    return sparse.csr_matrix((data, (np.concatenate([r, c]), np.concatenate([c, r]))), shape=(h * w, h * w))


class DistanceMaps:
    """Exact BFS distance maps to goal cells, computed once and kept (LRU)."""

    def __init__(self, free: np.ndarray, max_maps: int = 4096):
        self.free = free
        self.height, self.width = free.shape
        self.max_maps = max_maps
        self._csr = grid_csr(free)
        self._maps: OrderedDict[Cell, np.ndarray] = OrderedDict()

    def to(self, goal: Cell) -> np.ndarray:
        """Distance of every cell to *goal*, shape (height, width); -1 unreachable."""
        m = self._maps.get(goal)
        if m is not None:
            self._maps.move_to_end(goal)
            return m
        from scipy.sparse.csgraph import shortest_path
        x, y = goal
        d = shortest_path(self._csr, unweighted=True, indices=y * self.width + x)
        m = np.where(np.isinf(d), UNREACHABLE, d).astype(np.int32).reshape(self.height, self.width)
        if not self.free[y, x]:
            m[:] = UNREACHABLE
        m.flags.writeable = False
        self._maps[goal] = m
        if len(self._maps) > self.max_maps:
            self._maps.popitem(last=False)
        return m

    def distance(self, start: Cell, goal: Cell) -> int:
        """Shortest 4-connected length from *start* to *goal*, or -1."""
        return int(self.to(goal)[start[1], start[0]])

    def path(self, start: Cell, goal: Cell) -> list[Cell] | None:
        """A shortest path start..goal (both included) by descending the goal's map."""
        m = self.to(goal)
        x, y = start
        d = int(m[y, x])
        if d < 0:
            return None
        path = [start]
        h, w = self.height, self.width
        while d > 0:
            for nx, ny in ((x, y - 1), (x, y + 1), (x - 1, y), (x + 1, y)):
                if 0 <= nx < w and 0 <= ny < h and m[ny, nx] == d - 1:
                    x, y, d = nx, ny, d - 1
                    path.append((x, y))
                    break
        return path
