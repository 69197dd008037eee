"""Path queries for ``route``: MovingAI .scen and pairs CSV in, one result per query out."""
from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from . import limits
from .distances import DistanceMaps
from .errors import InputError
from .inputfiles import read_input, read_rows
from .layout import Cell, Layout

RESULT_COLUMNS = ("sx", "sy", "gx", "gy", "length", "optimal", "success", "seconds")


@dataclass
class Query:
    start: Cell
    goal: Cell
    where: str  # file and line, for messages


def _query(layout: Layout, start: Cell, goal: Cell, where: str) -> Query:
    """A query whose start and goal are checked to be free cells of the map."""
    _check_cell(layout, start, "start", where)
    _check_cell(layout, goal, "goal", where)
    return Query(start, goal, where)


def _nonempty(queries: list[Query], path: Path) -> list[Query]:
    if not queries:
        raise InputError(f"{path}: no queries")
    return queries


def _check_cell(layout: Layout, cell: Cell, what: str, where: str) -> None:
    if not (0 <= cell[0] < layout.width and 0 <= cell[1] < layout.height):
        raise InputError(f"{where}: {what} ({cell[0]}, {cell[1]}) is off the "
                         f"{layout.width}x{layout.height} map")
    if not layout.is_free(cell):
        raise InputError(f"{where}: {what} ({cell[0]}, {cell[1]}) is a blocked cell")


def read_scen(path: str | Path, layout: Layout) -> list[Query]:
    """Queries of a MovingAI .scen file (its octile optimum is ignored); at most ``queries`` of them."""
    path = Path(path)
    lines = read_input(path, "the scenario file").splitlines()
    limits.check("queries", max(0, len(lines) - 1), f"{path}: queries (one a line after the version line)")
    queries = []
    for n, line in enumerate(lines, 1):
        if not line.strip() or (n == 1 and line.lower().startswith("version")):
            continue
        parts = line.split("\t") if "\t" in line else line.split()
        where = f"{path}, line {n}"
        if len(parts) != 9:
            raise InputError(f"{where}: expected 9 fields (bucket map width height sx sy gx gy optimal), got {len(parts)}")
        try:
            w, h, sx, sy, gx, gy = (int(v) for v in parts[2:8])
        except ValueError:
            raise InputError(f"{where}: width, height and coordinates must be integers") from None
        if (w, h) != (layout.width, layout.height):
            raise InputError(f"{where}: the scenario is for a {w}x{h} map, the map is {layout.width}x{layout.height}")
        queries.append(_query(layout, (sx, sy), (gx, gy), where))
    return _nonempty(queries, path)


def read_pairs(path: str | Path, layout: Layout) -> list[Query]:
    """Queries of a CSV with header ``sx,sy,gx,gy``; at most ``queries`` of them."""
    path = Path(path)
    rows = read_rows(path, "pairs", "queries")
    line, header = next(rows, (1, []))
    if [c.strip() for c in header] != ["sx", "sy", "gx", "gy"]:
        raise InputError(f"{path}, line {line}: the header must be sx,sy,gx,gy")
    queries = []
    for n, row in rows:
        where = f"{path}, line {n}"
        if len(row) != 4:
            raise InputError(f"{where}: expected 4 values, got {len(row)}")
        try:
            sx, sy, gx, gy = (int(v) for v in row)
        except ValueError:
            raise InputError(f"{where}: coordinates must be integers") from None
        queries.append(_query(layout, (sx, sy), (gx, gy), where))
    return _nonempty(queries, path)


def valid_path(layout: Layout, path: list[Cell], start: Cell, goal: Cell) -> bool:
    """True if *path* runs start..goal through free cells in 4-connected unit steps."""
    if not path:
        return False
    flat = _flat(layout, path)
    xy = np.array([[*start, *goal]], dtype=np.int64)
    return bool(_compiled()[0](layout.free, flat, np.zeros(1, np.int64), np.array([flat.size]), xy)[0])


@dataclass
class Answers:
    """The answers to *queries*, columns in query order: every path's cell indices (y * width + x) end to end in
    *cells*, path k from ``begins[k]`` to ``ends[k]`` (an empty path: none); ``success`` from
    :func:`_check_walks`, ``optimal`` from :func:`_check_lengths`, ``seconds`` the router's time for the query."""
    queries: list[Query]
    width: int
    cells: np.ndarray
    begins: np.ndarray
    ends: np.ndarray
    success: np.ndarray
    optimal: np.ndarray
    seconds: np.ndarray

    @property
    def lengths(self) -> np.ndarray:
        """Steps of each successful path, -1 for the others."""
        return np.where(self.success, self.ends - self.begins - 1, -1)

    def path(self, k: int) -> list[Cell] | None:
        """Query *k*'s path as cells, or None."""
        if not self.success[k]:
            return None
        flat = self.cells[self.begins[k]:self.ends[k]]
        return list(zip((flat % self.width).tolist(), (flat // self.width).tolist()))


def answer(router, layout: Layout, queries: list[Query]) -> Answers:
    """Ask *router* every query, timed, then validate each path and take ``optimal`` from a BFS of this module.

    A router whose plan is the walk up a goal's BFS tree (``astar`` when turns are free) answers a goal's queries
    in one search (:meth:`DistanceMaps.walks`); each of them is given an equal share of that search's time.
    """
    w = layout.width
    xy = np.array([(*q.start, *q.goal) for q in queries], dtype=np.int64).reshape(-1, 4)
    starts, goals = xy[:, 1] * w + xy[:, 0], xy[:, 3] * w + xy[:, 2]
    order = np.argsort(goals, kind="stable")
    cuts = np.flatnonzero(np.diff(goals[order])) + 1
    tree = _tree_router(router)
    seconds, parts, where = np.zeros(len(queries)), [], []
    if tree is not None:
        for group in np.split(order, cuts):
            t0 = time.perf_counter()
            parts.append(tree.walks(starts[group], queries[group[0]].goal))
            seconds[group] = (time.perf_counter() - t0) / group.size
            where.append(group)
    else:
        for k, q in enumerate(queries):
            t0 = time.perf_counter()
            path = router.plan(q.start, q.goal)
            seconds[k] = time.perf_counter() - t0
            flat = _flat(layout, path or ())
            parts.append((flat, np.array([flat.size])))
            where.append(np.array([k]))
    cells = np.concatenate([c for c, _ in parts])
    base = np.cumsum([0] + [c.size for c, _ in parts[:-1]])
    joined = np.concatenate([e for _, e in parts]) + np.repeat(base, [e.size for _, e in parts])
    who = np.concatenate(where)
    begins, ends = np.empty(len(queries), np.int64), np.empty(len(queries), np.int64)
    ends[who], begins[who] = joined, np.concatenate(([0], joined[:-1]))
    success = _compiled()[0](layout.free, cells, begins, ends, xy)
    optimal = _compiled()[1](layout.free, xy[order], np.append(cuts, len(queries)))[np.argsort(order)]
    return Answers(queries, w, cells, begins, ends, success, optimal, seconds)


def _flat(layout: Layout, path) -> np.ndarray:
    """The cell indices of *path* (-1 for a cell off the map)."""
    w, h = layout.width, layout.height
    return np.array([y * w + x if 0 <= x < w and 0 <= y < h else -1 for x, y in path], dtype=np.int64)


def _tree_router(router) -> DistanceMaps | None:
    """*router*'s distance maps if its plan is the walk up the goal's BFS tree, else None."""
    from .routing.astar import AStarRouter
    if type(router).plan is AStarRouter.plan and router.costs is None:
        return router.distances
    return None


def write_results(answers: Answers, out) -> None:
    """The CSV of CONTRACT, one row per query."""
    lengths, ok = answers.lengths.tolist(), answers.success.tolist()
    out.write(",".join(RESULT_COLUMNS) + "\n")
    out.write("".join(f"{q.start[0]},{q.start[1]},{q.goal[0]},{q.goal[1]},{n},{o},{s},{t:.6f}\n"
                      for q, n, o, s, t in zip(answers.queries, lengths, answers.optimal.tolist(), ok,
                                               answers.seconds.tolist())))


def write_paths(answers: Answers, out) -> None:
    """One JSON object per query: start, goal, path, success (as ``json.dumps`` writes them)."""
    w = answers.width
    used = np.unique(answers.cells)
    text = dict(zip(used.tolist(), (f"[{x}, {y}]" for x, y in zip((used % w).tolist(), (used // w).tolist()))))
    cells = [text[c] for c in answers.cells.tolist()]
    for q, begin, end, good in zip(answers.queries, answers.begins.tolist(), answers.ends.tolist(),
                                   answers.success.tolist()):
        path = ", ".join(cells[begin:end]) if good else ""
        out.write(f'{{"start": [{q.start[0]}, {q.start[1]}], "goal": [{q.goal[0]}, {q.goal[1]}], '
                  f'"path": [{path}], "success": {"true" if good else "false"}}}\n')


@cache
def _compiled():
    """(:func:`_check_walks`, :func:`_check_lengths`) compiled by numba (imported on the first check)."""
    from numba import njit
    return tuple(njit(cache=True)(f) for f in (_check_walks, _check_lengths))


def _check_walks(free, cells, begins, ends, xy):  # pragma: no cover  (compiled)
    """Per query k (a row sx, sy, gx, gy of *xy*) whether its path ``cells[begins[k]:ends[k]]`` runs from start
    to goal through free cells of *free* in 4-connected unit steps."""
    h, w = free.shape
    ok = np.zeros(ends.size, np.bool_)
    for k in range(ends.size):
        begin, end = begins[k], ends[k]
        good = end > begin
        for at in range(begin, end):
            x, y = cells[at] % w, cells[at] // w
            if not (0 <= cells[at] < h * w and free[y, x]):
                good = False
            elif at == begin:
                good = good and x == xy[k, 0] and y == xy[k, 1]
            else:
                good = good and abs(x - cells[at - 1] % w) + abs(y - cells[at - 1] // w) == 1
        if end > begin:
            last = cells[end - 1]
            good = good and last % w == xy[k, 2] and last // w == xy[k, 3]
        ok[k] = good
    return ok


def _check_lengths(free, xy, cuts):  # pragma: no cover  (compiled)
    """Shortest 4-connected lengths (-1: none) of the queries *xy* (rows sx, sy, gx, gy, sorted by goal, a goal's
    rows ending at each of *cuts*) over *free* framed by a blocked border: a goal asked once by breadth-first
    searches from both ends, a level of the smaller frontier at a time (the first level on which they meet holds
    the shortest); a goal asked more often by one search from it, stopped when it has reached all its starts."""
    h, w = free.shape
    stride = w + 2
    size = (h + 2) * stride
    open_ = np.zeros(size, np.bool_)
    for y in range(h):
        for x in range(w):
            open_[(y + 1) * stride + x + 1] = free[y, x]
    steps = (1, stride, -1, -stride)
    out = np.full(xy.shape[0], -1, np.int64)
    near, far = np.full(size, -1, np.int32), np.full(size, -1, np.int32)  # distance from the goal, the start
    qn, qf = np.empty(size, np.int32), np.empty(size, np.int32)
    begin = 0
    for end in cuts:
        goal = (xy[begin, 3] + 1) * stride + xy[begin, 2] + 1
        near[goal] = 0
        qn[0] = goal
        hn, tn, hf, tf = 0, 1, 0, 0
        single = end - begin == 1
        best, left = -1, 0  # the shortest meeting (one start); the starts not reached yet (several)
        for k in range(begin, end):
            c = (xy[k, 1] + 1) * stride + xy[k, 0] + 1
            if near[c] < 0 and far[c] < 0:
                far[c] = 0
                left += 1
        if single and left:
            qf[0] = (xy[begin, 1] + 1) * stride + xy[begin, 0] + 1
            tf = 1
        while hn < tn and left > 0 and best < 0 and (hf < tf or not single):
            grow_near = not single or tn - hn <= tf - hf
            mine, other, queue = (near, far, qn) if grow_near else (far, near, qf)
            head, tail = (hn, tn) if grow_near else (hf, tf)
            level = tail
            while head < level:
                i = queue[head]
                head += 1
                for step in steps:
                    j = i + step
                    if open_[j] and mine[j] < 0:
                        mine[j] = mine[i] + 1
                        queue[tail] = j
                        tail += 1
                        if not single:
                            left -= far[j] == 0
                        elif other[j] >= 0 and (best < 0 or mine[j] + other[j] < best):
                            best = mine[j] + other[j]
            if grow_near:
                hn, tn = head, tail
            else:
                hf, tf = head, tail
        for k in range(begin, end):
            c = (xy[k, 1] + 1) * stride + xy[k, 0] + 1
            out[k] = best if single and left else near[c]
            far[c] = -1
        for t in range(tn):
            near[qn[t]] = -1
        for t in range(tf):
            far[qf[t]] = -1
        begin = end
    return out
