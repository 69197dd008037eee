"""`route`: MovingAI .scen and pairs CSV queries, checked against an independent networkx graph.

The .scen last column is an octile length (see data/README.md), so the
4-connected `optimal` is checked against networkx on a grid graph built here
from the raw map text, not against that column.
"""
from __future__ import annotations

import csv
import json
import os
import random
import subprocess
import sys
from pathlib import Path

import helpers
import networkx as nx
import numpy as np
import pytest
from helpers import run_cli

from warehouse_ops.distances import DistanceMaps
from warehouse_ops.layout import parse_layout_text, read_grid
from warehouse_ops.routing.astar import AStarRouter

REPO = Path(__file__).resolve().parents[1]
HEADER = ["sx", "sy", "gx", "gy", "length", "optimal", "success", "seconds"]


def grid_graph(free: np.ndarray) -> nx.Graph:
    """4-connected graph of the free cells; nodes are (x, y) = (column, row)."""
    h, w = free.shape
    g = nx.grid_2d_graph(w, h)  # nodes (i, j) with i < w, j < h
    g.remove_nodes_from([(x, y) for y in range(h) for x in range(w) if not free[y, x]])
    return g


def is_valid_path(free: np.ndarray, path, start, goal) -> bool:
    h, w = free.shape
    if not path or tuple(path[0]) != tuple(start) or tuple(path[-1]) != tuple(goal):
        return False
    if not all(0 <= x < w and 0 <= y < h and free[y, x] for x, y in path):
        return False
    return all(abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1 for a, b in zip(path, path[1:]))


def bad_input(capsys, *argv) -> str:
    err = helpers.bad_input(capsys, *argv)
    assert len(err.strip().splitlines()) == 1, err
    return err


def read_csv(path: Path) -> tuple[list[str], list[dict]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [dict(zip(rows[0], r)) for r in rows[1:]]


# --------------------------------------------------------------------------- .scen on real maps

# map name -> rows to use (None = the whole file)
SCEN_CASES = {"warehouse-10-20-10-2-1": 200, "room-32-32-4": None, "maze-32-32-2": None}


@pytest.mark.parametrize("name", list(SCEN_CASES))
def test_route_scen_is_optimal_and_valid(name, tmp_path, map_path, scen_path, scen_rows, raw_free, capsys):
    limit = SCEN_CASES[name]
    m = map_path(name)
    scen = scen_path(name)
    if limit is not None:  # a truncated copy in tmp_path (the bundled file is never changed)
        lines = scen.read_text().splitlines(keepends=True)
        scen = tmp_path / scen.name
        scen.write_text("".join(lines[:1 + limit]))
    queries = scen_rows(scen)
    out_csv, out_jsonl = tmp_path / "out.csv", tmp_path / "paths.jsonl"
    code, stdout, err = run_cli(capsys, "route", "--map", m, "--scen", scen, "--routing", "astar",
                                "--out", out_csv, "--paths", out_jsonl)
    assert code == 0, err
    n = len(queries)
    assert n == (limit or n) and n > 100
    assert f"{n} queries: {n} solved, {n} optimal" in err

    free = raw_free(m)
    graph = grid_graph(free)
    header, rows = read_csv(out_csv)
    assert header == HEADER
    assert len(rows) == n
    for row, (_, _, sx, sy, gx, gy, _octile) in zip(rows, queries):
        assert (int(row["sx"]), int(row["sy"]), int(row["gx"]), int(row["gy"])) == (sx, sy, gx, gy)
        assert row["success"] == "True"
        assert int(row["length"]) == int(row["optimal"])
        assert int(row["optimal"]) == nx.shortest_path_length(graph, (sx, sy), (gx, gy)), row
        assert float(row["seconds"]) >= 0

    paths = [json.loads(ln) for ln in out_jsonl.read_text().splitlines()]
    assert len(paths) == n
    for obj, row, (_, _, sx, sy, gx, gy, _octile) in zip(paths, rows, queries):
        assert set(obj) == {"start", "goal", "path", "success"}
        assert obj["start"] == [sx, sy] and obj["goal"] == [gx, gy]
        assert obj["success"] is True
        assert is_valid_path(free, obj["path"], (sx, sy), (gx, gy))
        assert len(obj["path"]) - 1 == int(row["length"])


def test_route_optimal_is_not_the_octile_column(tmp_path, map_path, scen_path, scen_rows, capsys):
    """`optimal` is 4-connected: never below the octile length, and above it where a diagonal helps."""
    m = map_path("room-32-32-4")
    scen = scen_path("room-32-32-4")
    out_csv = tmp_path / "out.csv"
    code, _, err = run_cli(capsys, "route", "--map", m, "--scen", scen, "--out", out_csv)
    assert code == 0, err
    _, rows = read_csv(out_csv)
    octile = [q[6] for q in scen_rows(scen)]
    assert all(int(r["optimal"]) >= o - 1e-6 for r, o in zip(rows, octile))
    assert sum(int(r["optimal"]) > o + 1e-6 for r, o in zip(rows, octile)) > len(rows) // 2


# --------------------------------------------------------------------------- pairs CSV

def write_pairs(path: Path, pairs, header: str = "sx,sy,gx,gy") -> Path:
    path.write_text(header + "\n" + "".join(f"{a},{b},{c},{d}\n" for a, b, c, d in pairs))
    return path


def test_route_pairs_csv(tmp_path, map_path, scen_path, scen_rows, raw_free, capsys):
    m = map_path("random-32-32-10")
    queries = scen_rows(scen_path("random-32-32-10"), 40)
    pairs = write_pairs(tmp_path / "pairs.csv", [q[2:6] for q in queries])
    out_csv, out_jsonl = tmp_path / "out.csv", tmp_path / "paths.jsonl"
    code, _, err = run_cli(capsys, "route", "--map", m, "--pairs", pairs, "--out", out_csv, "--paths", out_jsonl)
    assert code == 0, err
    free = raw_free(m)
    graph = grid_graph(free)
    header, rows = read_csv(out_csv)
    assert header == HEADER and len(rows) == 40
    for row, q in zip(rows, queries):
        s, g = q[2:4], q[4:6]
        assert row["success"] == "True"
        assert int(row["length"]) == int(row["optimal"]) == nx.shortest_path_length(graph, s, g)
    for obj, q in zip((json.loads(ln) for ln in out_jsonl.read_text().splitlines()), queries):
        assert is_valid_path(free, obj["path"], q[2:4], q[4:6])


def test_route_pairs_to_stdout_and_a_layout_text_map(tmp_path, capsys):
    layout = tmp_path / "floor.txt"
    layout.write_text("#######\n#P...D#\n#.RRR.#\n#.....#\n#######\n")
    pairs = write_pairs(tmp_path / "pairs.csv", [(1, 1, 5, 3), (3, 1, 3, 3), (1, 3, 1, 3)])
    code, out, err = run_cli(capsys, "route", "--map", layout, "--pairs", pairs)
    assert code == 0, err
    rows = list(csv.DictReader(out.splitlines()))
    assert [int(r["optimal"]) for r in rows] == [6, 6, 0]  # (3, 1) -> (3, 3) goes round the racks
    assert all(r["success"] == "True" and r["length"] == r["optimal"] for r in rows)
    assert "3 queries: 3 solved, 3 optimal" in err


def test_route_unreachable_goal_is_a_failed_query(tmp_path, capsys):
    layout = tmp_path / "split.map"
    layout.write_text("type octile\nheight 3\nwidth 5\nmap\n..@..\n..@..\n..@..\n")
    pairs = write_pairs(tmp_path / "pairs.csv", [(0, 0, 4, 2), (0, 0, 1, 2)])
    out_csv, out_jsonl = tmp_path / "out.csv", tmp_path / "p.jsonl"
    code, _, err = run_cli(capsys, "route", "--map", layout, "--pairs", pairs, "--out", out_csv,
                           "--paths", out_jsonl)
    assert code == 0, err
    _, rows = read_csv(out_csv)
    assert rows[0]["success"] == "False" and rows[0]["optimal"] == "-1"
    assert rows[1]["success"] == "True" and rows[1]["optimal"] == "3"
    first = json.loads(out_jsonl.read_text().splitlines()[0])
    assert first["success"] is False and first["path"] == []


# --------------------------------------------------------------------------- bad queries

@pytest.mark.parametrize("body,line,words", [
    ("sx,sy,gx,gy\n1,1,5,1\n0,0,5,1\n", 3, "start (0, 0) is a blocked cell"),
    ("sx,sy,gx,gy\n1,1,5,1\n1,1,50,1\n", 3, "goal (50, 1) is off the 32x32 map"),
    ("sx,sy,gx,gy\n1,1,5,1\n1,1,5,-1\n", 3, "off the 32x32 map"),
    ("x,y,gx,gy\n1,1,5,1\n", 1, "header must be sx,sy,gx,gy"),
    ("", 1, "header must be sx,sy,gx,gy"),
    ("sx,sy,gx,gy\n1,1,5,a\n", 2, "integers"),
    ("sx,sy,gx,gy\n1,1,1.5,1\n", 2, "integers"),
    ("sx,sy,gx,gy\n1,1,5\n", 2, "expected 4 values"),
])
def test_bad_pairs(tmp_path, map_path, capsys, body, line, words):
    m = map_path("room-32-32-4")
    pairs = tmp_path / "pairs.csv"
    pairs.write_text(body)
    err = bad_input(capsys, "route", "--map", m, "--pairs", pairs, "--out", tmp_path / "out.csv")
    assert f"{pairs}, line {line}: " in err and words in err, err
    assert not (tmp_path / "out.csv").exists()


def test_pairs_with_no_queries(tmp_path, map_path, capsys):
    pairs = write_pairs(tmp_path / "pairs.csv", [])
    err = bad_input(capsys, "route", "--map", map_path("room-32-32-4"), "--pairs", pairs)
    assert str(pairs) in err and "no queries" in err


def _scen_with(tmp_path, scen_path, name: str, row: int, change) -> Path:
    """A copy of the first rows of *name*'s scen with data row *row* (1-based) changed."""
    lines = scen_path(name).read_text().splitlines()[:6]
    fields = lines[row].split("\t")
    lines[row] = "\t".join(change(fields))
    p = tmp_path / "bad.scen"
    p.write_text("\n".join(lines) + "\n")
    return p


def _set(i, v):
    def change(f):
        f = list(f)
        f[i] = v
        return f
    return change


def _blocked_start(f):
    f = list(f)
    f[4], f[5] = "0", "0"  # (0, 0) is '@' on room-32-32-4
    return f


@pytest.mark.parametrize("row,change,words", [
    (3, _blocked_start, "start (0, 0) is a blocked cell"),
    (2, _set(6, "32"), "goal (32, "),
    (2, _set(7, "-1"), "off the 32x32 map"),
    (4, _set(2, "64"), "for a 64x32 map, the map is 32x32"),
    (1, _set(5, "y"), "integers"),
    (1, _set(6, "2.5"), "integers"),
    (5, lambda f: f[:8], "expected 9 fields"),
])
def test_bad_scen(tmp_path, map_path, scen_path, capsys, row, change, words):
    m = map_path("room-32-32-4")
    assert not read_grid(m).free[0, 0]
    p = _scen_with(tmp_path, scen_path, "room-32-32-4", row, change)
    err = bad_input(capsys, "route", "--map", m, "--scen", p, "--out", tmp_path / "o.csv")
    assert f"{p}, line {row + 1}: " in err and words in err, err
    assert not (tmp_path / "o.csv").exists()


def test_bad_scen_header(tmp_path, map_path, capsys):
    p = tmp_path / "bad.scen"
    p.write_text("vers 1\n")
    err = bad_input(capsys, "route", "--map", map_path("room-32-32-4"), "--scen", p)
    assert f"{p}, line 1: " in err and "9 fields" in err


def test_scen_for_another_map(tmp_path, map_path, scen_path, capsys):
    err = bad_input(capsys, "route", "--map", map_path("room-32-32-4"),
                    "--scen", scen_path("warehouse-10-20-10-2-1"))
    assert f"{scen_path('warehouse-10-20-10-2-1')}, line 2: " in err and "161x63" in err


def test_route_bad_map_routing_and_files(tmp_path, map_path, capsys):
    pairs = write_pairs(tmp_path / "pairs.csv", [(1, 1, 2, 1)])
    err = bad_input(capsys, "route", "--map", tmp_path / "nothere.map", "--pairs", pairs)
    assert str(tmp_path / "nothere.map") in err and "cannot read" in err
    err = bad_input(capsys, "route", "--map", map_path("room-32-32-4"), "--pairs", tmp_path / "none.csv")
    assert str(tmp_path / "none.csv") in err
    err = bad_input(capsys, "route", "--map", map_path("room-32-32-4"), "--pairs", pairs, "--routing", "warp")
    assert "warp" in err and "astar" in err
    err = bad_input(capsys, "route", "--map", map_path("room-32-32-4"))
    assert "--scen" in err or "--pairs" in err
    (tmp_path / "ragged.map").write_text("type octile\nheight 2\nwidth 3\nmap\n...\n..\n")
    err = bad_input(capsys, "route", "--map", tmp_path / "ragged.map", "--pairs", pairs)
    assert f"{tmp_path / 'ragged.map'}: line 6" in err


def test_failed_route_keeps_the_earlier_csv(tmp_path, map_path, capsys):
    m = map_path("room-32-32-4")
    out_csv, out_jsonl = tmp_path / "out.csv", tmp_path / "p.jsonl"
    good = write_pairs(tmp_path / "good.csv", [(1, 1, 5, 1)])
    assert run_cli(capsys, "route", "--map", m, "--pairs", good, "--out", out_csv, "--paths", out_jsonl)[0] == 0
    before = (out_csv.read_bytes(), out_jsonl.read_bytes())
    bad = write_pairs(tmp_path / "bad.csv", [(1, 1, 5, 1), (0, 0, 5, 1)])
    bad_input(capsys, "route", "--map", m, "--pairs", bad, "--out", out_csv, "--paths", out_jsonl)
    assert (out_csv.read_bytes(), out_jsonl.read_bytes()) == before


def test_subprocess_bad_pairs_exits_2_without_traceback(tmp_path, map_path):
    pairs = tmp_path / "pairs.csv"
    pairs.write_text("sx,sy,gx,gy\n1,1,x,1\n")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, "-m", "warehouse_ops", "route", "--map", str(map_path("room-32-32-4")),
                           "--pairs", str(pairs)], capture_output=True, text=True, timeout=60, env=env)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines == [f"warehouse-ops: error: {pairs}, line 2: coordinates must be integers"]
    assert proc.stdout == ""


# --------------------------------------------------------------------------- AStarRouter.plan(avoid=...)

def _router(free: np.ndarray, layout=None) -> AStarRouter:
    from warehouse_ops.layout import grid_only
    layout = layout or grid_only(free, "<test>")
    return AStarRouter(layout, DistanceMaps(layout.free))


def test_plan_without_avoid_is_a_shortest_path(map_path, raw_free):
    free = raw_free(map_path("room-32-32-4"))
    router = _router(free)
    graph = grid_graph(free)
    rng = random.Random(1)
    cells = sorted(graph.nodes)
    for _ in range(30):
        s, g = rng.choice(cells), rng.choice(cells)
        path = router.plan(s, g)
        assert is_valid_path(free, path, s, g)
        assert len(path) - 1 == nx.shortest_path_length(graph, s, g)


def test_plan_avoids_cells_and_stays_optimal(map_path, raw_free):
    """Against networkx on the graph minus the avoided cells (random sets, fixed seed)."""
    free = raw_free(map_path("room-32-32-4"))
    router = _router(free)
    graph = grid_graph(free)
    cells = sorted(graph.nodes)
    rng = random.Random(7)
    checked = blocked_off = 0
    for trial in range(120):
        s, g = rng.sample(cells, 2)
        shortest = nx.shortest_path(graph, s, g)
        # avoid cells of the current shortest path (forcing detours) plus random ones
        inner = shortest[1:-1]
        avoid = set(rng.sample(inner, min(len(inner), rng.randint(1, 4)))) if inner else set()
        avoid |= set(rng.sample(cells, rng.randint(0, 40)))
        avoid -= {s, g}
        avoid = frozenset(avoid)
        path = router.plan(s, g, avoid=avoid)
        sub = graph.subgraph(set(cells) - avoid)
        if nx.has_path(sub, s, g):
            assert path is not None, (s, g, trial)
            assert is_valid_path(free, path, s, g)
            assert not set(path) & avoid
            assert len(path) - 1 == nx.shortest_path_length(sub, s, g), (s, g, trial)
            checked += 1
        else:
            assert path is None, (s, g, trial)
            blocked_off += 1
    assert checked > 80


def test_plan_returns_none_when_avoid_cuts_the_goal_off():
    lay = parse_layout_text("#########\n"
                            "#P......#\n"
                            "####.####\n"
                            "#......D#\n"
                            "#########\n")
    router = _router(lay.free, lay)
    start, goal = (1, 1), (7, 3)
    assert len(router.plan(start, goal)) - 1 == 3 + 2 + 3  # east 3, south 2 through (4, 2), east 3
    assert router.plan(start, goal, avoid=frozenset({(4, 2)})) is None
    assert router.plan(start, goal, avoid=frozenset({(2, 1), (3, 1), (5, 1), (6, 3)})) is None
    assert router.plan(start, goal, avoid=frozenset({goal})) is None
    # avoiding a cell off the only corridor still finds the shortest path
    path = router.plan(start, goal, avoid=frozenset({(5, 1), (1, 3)}))
    assert path is not None and len(path) - 1 == 8 and (5, 1) not in path


def test_plan_detour_length_on_a_two_lane_corridor():
    lay = parse_layout_text("########\n"
                            "#P.....#\n"
                            "#.....D#\n"
                            "########\n")
    router = _router(lay.free, lay)
    start, goal = (1, 1), (6, 1)
    assert len(router.plan(start, goal)) - 1 == 5
    # block the top lane in the middle: down, along the bottom, up = 7
    path = router.plan(start, goal, avoid=frozenset({(3, 1)}))
    assert len(path) - 1 == 7 and (3, 1) not in path
    assert is_valid_path(lay.free, path, start, goal)
    # both lanes blocked at x = 3
    assert router.plan(start, goal, avoid=frozenset({(3, 1), (3, 2)})) is None


# --------------------------------------------------------------------------- batched answers

def test_batched_answers_are_the_router_s_own_paths_and_lengths(map_path, raw_free):
    """Queries sharing goals (a goal's queries answered in one search) get exactly the paths ``plan`` gives one
    at a time, and ``optimal`` equals networkx's length, for repeated and single goals alike."""
    from warehouse_ops.queries import Query, answer
    layout = read_grid(map_path("warehouse-10-20-10-2-1"))
    cells = layout.free_cells
    rng = random.Random(5)
    goals = rng.sample(cells, 12)
    queries = [Query(rng.choice(cells), rng.choice(goals[:4]) if k % 3 else rng.choice(goals), f"q{k}")
               for k in range(120)]
    queries.append(Query(goals[0], goals[0], "start is goal"))
    got = answer(AStarRouter(layout, DistanceMaps(layout.free)), layout, queries)
    graph = grid_graph(layout.free)
    one_by_one = AStarRouter(layout, DistanceMaps(layout.free))
    for k, q in enumerate(queries):
        assert got.path(k) == one_by_one.plan(q.start, q.goal)
        assert got.optimal[k] == got.lengths[k] == nx.shortest_path_length(graph, q.start, q.goal)
    assert got.seconds.min() > 0


class _WrongRouter(AStarRouter):
    """Returns a path that jumps a cell, one off the map, or one ending elsewhere."""

    def plan(self, start, goal, avoid=frozenset()):
        path = super().plan(start, goal, avoid)
        return {0: path[:1] + path[2:], 1: [(-1, start[1])] + path, 2: path[:-1]}[start[0] % 3]


def test_validation_catches_a_wrong_router():
    """The validation columns do not trust the router: a broken path is a failed query."""
    from warehouse_ops.queries import Query, answer
    layout = parse_layout_text("#########\n#P......#\n#.......#\n#########\n")
    queries = [Query((x, 1), (7, 2), f"q{x}") for x in (1, 2, 3)]
    got = answer(_WrongRouter(layout, DistanceMaps(layout.free)), layout, queries)
    assert got.success.tolist() == [False, False, False]
    assert got.lengths.tolist() == [-1, -1, -1] and got.optimal.tolist() == [7, 6, 5]


def test_bulk_writers_match_the_csv_and_json_modules(tmp_path):
    """The CSV and JSONL written in bulk are what ``csv`` and ``json.dumps`` write, failed queries included."""
    import io

    from warehouse_ops.queries import RESULT_COLUMNS, Query, answer, write_paths, write_results
    layout = parse_layout_text("#########\n#P..#...#\n#...#...#\n#########\n")
    queries = [Query((1, 1), (3, 2), "a"), Query((1, 1), (6, 1), "b"), Query((5, 2), (5, 2), "c")]
    got = answer(AStarRouter(layout, DistanceMaps(layout.free)), layout, queries)
    out, paths = io.StringIO(), io.StringIO()
    write_results(got, out)
    write_paths(got, paths)
    want = io.StringIO()
    writer = csv.writer(want, lineterminator="\n")
    writer.writerow(RESULT_COLUMNS)
    for k, q in enumerate(queries):
        writer.writerow([*q.start, *q.goal, got.lengths[k], got.optimal[k], bool(got.success[k]),
                         f"{got.seconds[k]:.6f}"])
    assert out.getvalue() == want.getvalue()
    assert paths.getvalue() == "".join(
        json.dumps({"start": list(q.start), "goal": list(q.goal),
                    "path": [list(c) for c in got.path(k)] if got.success[k] else [],
                    "success": bool(got.success[k])}) + "\n" for k, q in enumerate(queries))
    assert got.success.tolist() == [True, False, True] and got.lengths.tolist() == [3, -1, 0]
