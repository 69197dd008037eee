"""The A* speed ratio: ``warehouse-ops route``'s work against plain ``networkx.astar_path``.

Both answer the same route queries on the same 161x63 warehouse grid in one run. Two measures:

1. **whole query set** (the headline, as the issue counts it): ours is what
   ``route`` does after process start, on the queries already read: a fresh
   ``astar`` router (empty distance cache), :func:`queries.answer` (a goal's
   queries in one compiled search, the paths' validation and the ``optimal``
   column from a search of its own) and the CSV written to memory; the JSONL
   of paths is timed apart. networkx's is ``astar_path`` over the same
   queries one after the other. The two sides alternate which goes first
   from repeat to repeat. Process start (imports, loading the compiled
   kernels once) is not counted on either side.
2. **one query per call**: ours is :func:`queries.answer` on a one-query list
   (a fresh router per repeat, then warm per goal as the cache fills, plan,
   validation and ``optimal`` per query), networkx between our queries (the
   order of the two alternates every query), so machine noise hits both alike.

Workloads:

- **warehouse tasks**: starts are random free cells, goals are drawn
  uniformly from a finite pool of slot access cells and station cells (every
  station cell plus randomly chosen access cells, ~200 in all), as a
  simulation issues them.
- **scen file, cold**: the first rows of the MovingAI scenario
  warehouse-10-20-10-2-1-random-1.scen, whose goals are all distinct, so
  every query pays its searches.

Baseline: ``networkx.astar_path(G, s, g, heuristic=manhattan)`` on
``grid_graph(layout)`` (the same 4-connected graph of free cells). Every
query is checked: ours must succeed, be as long as networkx's path and as its
``optimal`` column (raises otherwise). Figures are medians over repeats.

    python benchmarks/astar_speed.py [--quick] [--clock cpu]
"""
from __future__ import annotations

import argparse
import gc
import io
import statistics
import sys
import time
from pathlib import Path

import networkx as nx
import numpy as np

try:
    from benchmarks.common import fmt, peak_rss_mb, print_figure
except ImportError:  # run as a script: benchmarks/ is sys.path[0], or not importable as a package
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from common import fmt, peak_rss_mb, print_figure

from warehouse_ops.distances import DistanceMaps, components
from warehouse_ops.layout import parse_movingai, read_grid
from warehouse_ops.queries import Query, answer, read_scen, write_paths, write_results
from warehouse_ops.routing.astar import AStarRouter, grid_graph

DATA = Path(__file__).resolve().parents[1] / "data"  # bundled: see data/README.md
MAP = DATA / "maps" / "warehouse-10-20-10-2-1.map"
SCEN = DATA / "scen" / "warehouse-10-20-10-2-1-random-1.scen"
TARGET = 50.0  # warehouse tasks: ours must answer >= 50x as many queries per second
COLD_TARGET = 20.0  # cold scen pairs: >= 20x


def load_layouts():
    """(routing grid, layout whose slots/stations give the goal pool, description)."""
    grid = read_grid(MAP)
    featured = parse_movingai(MAP.read_text(), str(MAP), slot_capacity=50,
                              outbound_stations=4, inbound_stations=2)
    if not np.array_equal(grid.free, featured.free):
        # derive_features blocks free pockets cut off from the main region;
        # route on that grid so every start can reach every goal.
        grid = featured
    return grid, featured, MAP.name


def region_cells(layout, cell):
    """Free cells in the 4-connected region of *cell*, row-major."""
    label = components(layout.free)
    ys, xs = np.nonzero(label == label[cell[1], cell[0]])
    return list(zip(xs.tolist(), ys.tolist())), label


def task_queries(grid, featured, n, n_goals, rng):
    """*n* (start, goal) pairs: random free starts, goals from a pool of slot/station cells."""
    stations = sorted(featured.station_cells, key=lambda c: (c[1], c[0]))
    access = sorted(featured.access_cells - set(stations), key=lambda c: (c[1], c[0]))
    k = min(len(access), max(0, n_goals - len(stations)))
    pool = stations + [access[i] for i in sorted(rng.choice(len(access), size=k, replace=False))]
    starts, label = region_cells(grid, pool[0])
    region = label[pool[0][1], pool[0][0]]
    if any(label[g[1], g[0]] != region for g in pool):
        raise RuntimeError("goal pool is not one connected region of the routing grid")
    queries = []
    while len(queries) < n:
        s = starts[rng.integers(len(starts))]
        g = pool[rng.integers(len(pool))]
        if s != g:
            queries.append((s, g))
    return queries, len(pool)


def scen_queries(grid, n):
    """The (start, goal) pairs of the first *n* rows of the .scen file."""
    return [(q.start, q.goal) for q in read_scen(SCEN, grid)[:n]]


def manhattan(a, b):
    return abs(a[0] - b[0]) + abs(a[1] - b[1])


def route_work(grid, pairs, clock):
    """``route``'s work on *pairs*: (seconds for the CSV, seconds for the JSONL, the answers)."""
    queries = [Query(s, g, f"query {i}") for i, (s, g) in enumerate(pairs)]
    gc.collect()
    t0 = clock()
    answers = answer(AStarRouter(grid, DistanceMaps(grid.free)), grid, queries)
    write_results(answers, io.StringIO())
    t1 = clock()
    write_paths(answers, io.StringIO())
    return t1 - t0, clock() - t1, answers


def networkx_work(graph, pairs, clock):
    """(seconds, path lengths) of ``networkx.astar_path`` on every pair in turn."""
    gc.collect()
    t0 = clock()
    paths = [nx.astar_path(graph, s, g, heuristic=manhattan) for s, g in pairs]
    return clock() - t0, [len(p) - 1 for p in paths]


def check(answers, lengths, label):
    """Raise unless every answer succeeded, as long as networkx's and as its ``optimal`` column."""
    ours = answers.lengths.tolist()
    for i, (a, b, o) in enumerate(zip(ours, lengths, answers.optimal.tolist())):
        if not (a == b == o):
            raise RuntimeError(f"{label} query {i}: ours {a} (optimal column {o}), networkx {b}")


def whole(grid, graph, pairs, first_ours, clock, label):
    """Both sides on the whole query set, ours first if *first_ours*."""
    if first_ours:
        ours_s, paths_s, answers = route_work(grid, pairs, clock)
        base_s, lengths = networkx_work(graph, pairs, clock)
    else:
        base_s, lengths = networkx_work(graph, pairs, clock)
        ours_s, paths_s, answers = route_work(grid, pairs, clock)
    check(answers, lengths, label)
    n = len(pairs)
    return {"ours_qps": n / ours_s, "with_paths_qps": n / (ours_s + paths_s), "base_qps": n / base_s,
            "ratio": base_s / ours_s, "ratio_with_paths": base_s / (ours_s + paths_s),
            "mean_length": sum(lengths) / n}


def per_query(grid, graph, pairs, clock, label):
    """Ours one query per :func:`answer` call, networkx between (alternating who goes first)."""
    router = AStarRouter(grid, DistanceMaps(grid.free))
    t_ours = t_base = 0.0
    gc.collect()
    for i, (s, g) in enumerate(pairs):
        q = [Query(s, g, f"query {i}")]
        if i % 2:
            t0 = clock()
            base = nx.astar_path(graph, s, g, heuristic=manhattan)
            t_base += clock() - t0
        t0 = clock()
        got = answer(router, grid, q)
        t_ours += clock() - t0
        if not i % 2:
            t0 = clock()
            base = nx.astar_path(graph, s, g, heuristic=manhattan)
            t_base += clock() - t0
        check(got, [len(base) - 1], f"{label} (one per call)")
    n = len(pairs)
    return {"ours_qps": n / t_ours, "base_qps": n / t_base, "ratio": t_base / t_ours}


def summarise(runs):
    """Medians over repeats (and the per-repeat ratios)."""
    fig = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    fig["ratios"] = [r["ratio"] for r in runs]
    return fig


def report(label, whole_fig, one_fig, n, target):
    spread = ", ".join(f"{r:.1f}x" for r in whole_fig["ratios"])
    below = "" if whole_fig["ratio"] >= target else " -- BELOW TARGET"
    print(f"astar speed, {label}: route {fmt(whole_fig['ours_qps'])} q/s, networkx.astar_path "
          f"{fmt(whole_fig['base_qps'])} q/s, ratio {whole_fig['ratio']:.1f}x (target >= {target:.0f}x){below}",
          flush=True)
    print(f"  ({n:,} queries, mean path {whole_fig['mean_length']:.1f} steps; repeats {spread}; with the JSONL "
          f"of paths {fmt(whole_fig['with_paths_qps'])} q/s, {whole_fig['ratio_with_paths']:.1f}x; one query per "
          f"call {fmt(one_fig['ours_qps'])} vs {fmt(one_fig['base_qps'])} q/s, {one_fig['ratio']:.1f}x)",
          flush=True)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a short run (~5 s)")
    ap.add_argument("--tasks", type=int, help="warehouse-task queries (default 2000, quick 400)")
    ap.add_argument("--goals", type=int, help="distinct goal cells (default 200, quick 40)")
    ap.add_argument("--scen-rows", type=int, help="scen rows (default 1000, quick 200)")
    ap.add_argument("--repeats", type=int, help="repeats, each on fresh caches (default 3, quick 1)")
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="time by the wall clock (default) or this process's CPU time (steadier on a machine "
                         "busy with other work)")
    args = ap.parse_args(argv)
    q = args.quick
    n_tasks = args.tasks or (400 if q else 2000)
    n_goals = args.goals or (40 if q else 200)
    n_scen = args.scen_rows or (200 if q else 1000)
    repeats = args.repeats or (1 if q else 3)
    clock = time.perf_counter if args.clock == "wall" else time.process_time

    t_start = time.perf_counter()
    rng = np.random.default_rng(args.seed)
    grid, featured, source = load_layouts()
    graph = grid_graph(grid)
    tasks, pool = task_queries(grid, featured, n_tasks, n_goals, rng)
    scen, scen_source = scen_queries(grid, n_scen), SCEN.name
    route_work(grid, tasks[:2] + scen[:1], clock)  # load the compiled kernels (process start, not counted)

    print(f"astar speed: map {source} ({grid.width}x{grid.height}, {int(grid.free.sum()):,} free cells); "
          f"warehouse tasks: {len(tasks):,} queries to {pool} slot/station cells; "
          f"scen: {len(scen):,} rows of {scen_source}; {repeats} repeat(s), fresh caches each; "
          f"{args.clock} clock", flush=True)

    figs = {}
    for key, pairs in (("warehouse_tasks", tasks), ("scen_cold", scen)):
        runs = [whole(grid, graph, pairs, r % 2 == 0, clock, key) for r in range(repeats)]
        ones = [per_query(grid, graph, pairs, clock, key) for _ in range(repeats)]
        figs[key] = {**summarise(runs), "one_per_call": summarise(ones), "queries": len(pairs),
                     "distinct_goals": len({g for _, g in pairs})}
    tasks_fig, scen_fig = figs["warehouse_tasks"], figs["scen_cold"]
    report("warehouse tasks", tasks_fig, tasks_fig["one_per_call"], len(tasks), TARGET)
    report("scen file (cold)", scen_fig, scen_fig["one_per_call"], len(scen), COLD_TARGET)
    seconds = time.perf_counter() - t_start
    rss = peak_rss_mb()
    print_figure("astar speed, peak RSS", rss, "MB")
    print_figure("astar speed, wall time", seconds, "s")
    return {"map": source, "width": grid.width, "height": grid.height, "target_ratio": TARGET,
            "warehouse_tasks": tasks_fig, "scen_cold": scen_fig, "scen_source": scen_source,
            "ratio": tasks_fig["ratio"], "cold_target_ratio": COLD_TARGET, "clock": args.clock,
            "meets_target": tasks_fig["ratio"] >= TARGET and scen_fig["ratio"] >= COLD_TARGET,
            "peak_rss_mb": rss, "seconds": seconds}


if __name__ == "__main__":
    main()
