"""Path queries for ``route``: MovingAI .scen and pairs CSV in, one result per query out."""
from __future__ import annotations

import csv
import itertools
import json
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


@dataclass
class Answer:
    query: Query
    path: list[Cell] | None
    optimal: int
    seconds: float

    @property
    def success(self) -> bool:
        """A path that starts, ends and steps 4-connected through free cells."""
        return self.path is not None

    def row(self) -> dict:
        s, g = self.query.start, self.query.goal
        return {"sx": s[0], "sy": s[1], "gx": g[0], "gy": g[1],
                "length": len(self.path) - 1 if self.path else -1, "optimal": self.optimal,
                "success": self.success, "seconds": f"{self.seconds:.6f}"}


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
    if not path or path[0] != start or path[-1] != goal:
        return False
    xy = np.fromiter(itertools.chain.from_iterable(path), dtype=np.int64, count=2 * len(path))
    return _compiled_steps()(layout.free, xy)


@cache
def _compiled_steps():
    """:func:`_free_unit_steps` compiled by numba (imported on the first check)."""
    from numba import njit
    return njit(cache=True)(_free_unit_steps)


def _free_unit_steps(free, xy):  # pragma: no cover  (compiled)
    """True if the cells ``xy`` (x0, y0, x1, y1, ...) are free cells of *free* and each a unit step from the last."""
    h, w = free.shape
    for k in range(0, xy.size, 2):
        x, y = xy[k], xy[k + 1]
        if not (0 <= x < w and 0 <= y < h and free[y, x]):
            return False
        if k and abs(x - xy[k - 2]) + abs(y - xy[k - 1]) != 1:
            return False
    return True


def answer(router, layout: Layout, queries: list[Query]) -> list[Answer]:
    """Ask *router* every query, timing each; ``optimal`` from an independent BFS."""
    truth = DistanceMaps(layout.free, budget_mb=16)
    return [answer_one(router, layout, truth, q) for q in queries]


def answer_one(router, layout: Layout, truth: DistanceMaps, q: Query) -> Answer:
    """*router*'s timed answer to *q*, its path validated, ``optimal`` from *truth* (a BFS of its own)."""
    t0 = time.perf_counter()
    path = router.plan(q.start, q.goal)
    dt = time.perf_counter() - t0
    if path is not None and not valid_path(layout, path, q.start, q.goal):
        path = None
    return Answer(q, path, truth.distance(q.start, q.goal), dt)


def write_results(answers: list[Answer], out) -> None:
    """The CSV of CONTRACT, one row per query."""
    writer = csv.DictWriter(out, fieldnames=RESULT_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for a in answers:
        writer.writerow(a.row())


def write_paths(answers: list[Answer], out) -> None:
    """One JSON object per query: start, goal, path, success."""
    for a in answers:
        out.write(json.dumps({"start": list(a.query.start), "goal": list(a.query.goal),
                              "path": [list(c) for c in a.path] if a.path else [],
                              "success": a.success}) + "\n")
