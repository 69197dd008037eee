"""The A* speed ratio: our ``astar`` router against plain ``networkx.astar_path``.

Both answer the same route queries on the same 161x63 warehouse grid, query by
query in one loop (the order of the two alternates every query), so machine
noise hits both alike; the figure is the ratio of their query rates. Ours is
timed as ``warehouse-ops route`` answers a query (:func:`queries.answer_one`):
the router's plan, the path's validation and the ``optimal`` column from an
independent BFS, all inside the timed region; process start (imports, loading
the compiled BFS once) is not.

Workloads:

1. **warehouse tasks** (headline): starts are random free cells, goals are
   drawn uniformly from a finite pool of slot access cells and station cells
   (every station cell plus randomly chosen access cells, ~200 in all), as a
   simulation issues them. Our router is built once before the loop and its
   distance-map cache starts empty (as does the validation's): every first
   query to a goal pays its BFS inside the timed region.
2. **scen file, cold cache**: the first rows of the MovingAI scenario
   warehouse-10-20-10-2-1-random-1.scen, whose goals are all distinct, so
   every one of our queries pays a BFS (two, with the validation's).

Baseline: ``networkx.astar_path(G, s, g, heuristic=manhattan)`` on
``grid_graph(layout)`` (the same 4-connected graph of free cells). Every query
on which both ran is checked: both paths must have the same length, and ours
must be a valid 4-connected path of free cells (raises otherwise).

Each repeat builds a fresh router (cold cache) and reruns both on the same
queries; the reported figures are medians over repeats.

    python benchmarks/astar_speed.py [--quick]
"""
from __future__ import annotations

import argparse
import gc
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
from warehouse_ops.queries import Query, answer_one, read_scen, valid_path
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


def race(grid, graph, queries, baseline_every=1, clock=time.perf_counter):
    """Time ours on every query and networkx on every *baseline_every*-th, interleaved.

    A fresh router (empty distance cache) is built outside the timed region.
    Returns a dict of times and counts; raises if any checked path disagrees.
    """
    router = AStarRouter(grid, DistanceMaps(grid.free))
    truth = DistanceMaps(grid.free, budget_mb=16)  # route's validation column, as queries.answer makes it

    heuristic = lambda a, b: abs(a[0] - b[0]) + abs(a[1] - b[1])  # noqa: E731  (plain nx A*)
    t_cold = t_warm = t_base = 0.0
    n_cold = n_warm = n_base = 0
    steps = 0
    gc.collect()
    for i, (s, g) in enumerate(queries):
        cold = not router.distances.cached(g)
        run_base = i % baseline_every == 0
        base = None
        if run_base and i % 2:  # alternate who goes first
            t0 = clock()
            base = nx.astar_path(graph, s, g, heuristic=heuristic)
            t_base += clock() - t0
        q = Query(s, g, f"query {i}")
        t0 = clock()
        ours = answer_one(router, grid, truth, q).path
        dt = clock() - t0
        if run_base and not i % 2:
            t0 = clock()
            base = nx.astar_path(graph, s, g, heuristic=heuristic)
            t_base += clock() - t0
        if cold:
            t_cold += dt
            n_cold += 1
        else:
            t_warm += dt
            n_warm += 1
        if ours is None or not valid_path(grid, ours, s, g):
            raise RuntimeError(f"query {i} {s}->{g}: our router returned no valid path: {ours!r}")
        if base is not None:
            n_base += 1
            if len(ours) != len(base):
                raise RuntimeError(f"query {i} {s}->{g}: path lengths differ: ours {len(ours) - 1}, "
                                   f"networkx {len(base) - 1}")
        steps += len(ours) - 1
    t_ours = t_cold + t_warm
    return {"ours_s": t_ours, "base_s": t_base, "n": len(queries), "n_base": n_base,
            "cold": n_cold, "cold_s": t_cold, "warm": n_warm, "warm_s": t_warm,
            "ours_qps": len(queries) / t_ours, "base_qps": n_base / t_base,
            "ratio": (len(queries) / t_ours) / (n_base / t_base),
            "mean_length": steps / len(queries)}


def summarise(runs):
    """Medians over repeats, plus the per-repeat ratios."""
    med = lambda key: statistics.median(r[key] for r in runs)  # noqa: E731
    cold_qps = [r["cold"] / r["cold_s"] for r in runs if r["cold"]]
    warm_qps = [r["warm"] / r["warm_s"] for r in runs if r["warm"]]
    return {"ours_qps": med("ours_qps"), "networkx_qps": med("base_qps"), "ratio": med("ratio"),
            "ratios": [r["ratio"] for r in runs], "queries": runs[0]["n"],
            "baseline_queries": runs[0]["n_base"], "cold_queries": runs[0]["cold"],
            "ours_cold_qps": statistics.median(cold_qps) if cold_qps else None,
            "ours_warm_qps": statistics.median(warm_qps) if warm_qps else None,
            "mean_path_length": runs[0]["mean_length"], "repeats": len(runs),
            }


def report(label, fig, target_note):
    ratio = fig["ratio"]
    spread = (f"; repeats {', '.join(f'{r:.1f}x' for r in fig['ratios'])}"
              if len(fig["ratios"]) > 1 else "")
    print(f"astar speed, {label}: ours {fmt(fig['ours_qps'])} q/s, networkx.astar_path "
          f"{fmt(fig['networkx_qps'])} q/s, ratio {ratio:.1f}x{target_note(ratio)}", flush=True)
    warm = fmt(fig["ours_warm_qps"]) if fig["ours_warm_qps"] else "-"
    cold = fmt(fig["ours_cold_qps"]) if fig["ours_cold_qps"] else "-"
    print(f"  ({fig['queries']:,} queries, networkx on {fig['baseline_queries']:,}, "
          f"{fig['cold_queries']:,} cold BFS; ours warm {warm} q/s, cold {cold} q/s; "
          f"mean path {fig['mean_path_length']:.1f} steps{spread})", flush=True)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a short run (~5 s)")
    ap.add_argument("--tasks", type=int, help="warehouse-task queries (default 2000, quick 400)")
    ap.add_argument("--goals", type=int, help="distinct goal cells (default 200, quick 40)")
    ap.add_argument("--scen-rows", type=int, help="scen rows (default 1000, quick 200)")
    ap.add_argument("--repeats", type=int, help="fresh-cache repeats (default 3, quick 1)")
    ap.add_argument("--baseline-every", type=int, default=1,
                    help="run networkx on every k-th query only (default 1: all)")
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="time each query by the wall clock (default) or this process's CPU time (steadier "
                         "on a machine busy with other work)")
    args = ap.parse_args(argv)
    q = args.quick
    n_tasks = args.tasks or (400 if q else 2000)
    n_goals = args.goals or (40 if q else 200)
    n_scen = args.scen_rows or (200 if q else 1000)
    repeats = args.repeats or (1 if q else 3)
    clock = time.perf_counter if args.clock == "wall" else time.process_time

    t_start = time.perf_counter()
    DistanceMaps(np.ones((1, 1), bool)).to((0, 0))  # load the compiled BFS (process start, as route's)
    rng = np.random.default_rng(args.seed)
    grid, featured, source = load_layouts()
    graph = grid_graph(grid)
    tasks, pool = task_queries(grid, featured, n_tasks, n_goals, rng)
    scen, scen_source = scen_queries(grid, n_scen), SCEN.name

    print(f"astar speed: map {source} ({grid.width}x{grid.height}, {int(grid.free.sum()):,} free cells); "
          f"warehouse tasks: {len(tasks):,} queries to {pool} slot/station cells; "
          f"scen: {len(scen):,} rows of {scen_source}; {repeats} repeat(s), fresh cache each; "
          f"{args.clock} clock", flush=True)

    task_runs, scen_runs = [], []
    for _ in range(repeats):  # alternate the workloads too
        task_runs.append(race(grid, graph, tasks, args.baseline_every, clock))
        scen_runs.append(race(grid, graph, scen, args.baseline_every, clock))
    tasks_fig, scen_fig = summarise(task_runs), summarise(scen_runs)
    tasks_fig["distinct_goals"] = len({g for _, g in tasks})
    scen_fig["distinct_goals"] = len({g for _, g in scen})

    report("warehouse tasks", tasks_fig,
           lambda r: f" (target >= {TARGET:.0f}x)" + ("" if r >= TARGET else " -- BELOW TARGET"))
    report("scen file (cold cache)", scen_fig,
           lambda r: f" (target >= {COLD_TARGET:.0f}x)" + ("" if r >= COLD_TARGET else " -- BELOW TARGET"))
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
