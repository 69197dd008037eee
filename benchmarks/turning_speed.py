"""Turn-aware ``astar``: route queries per second on medium.yaml's floor, turn_s = 0 against turn_s = 1.

The same warehouse-task queries (random free starts and start headings,
goals from the slot access and station cells) are answered by one
``astar`` router with free turns (its exact-BFS path descent) and by one
that plans over (cell, heading) states with ``robots.turn_s = 1``; the two
alternate query by query, after a warm-up that fills both distance caches
and loads the compiled search (numba: about 0.5 s once per process from its
disk cache, 2 s to compile in a fresh checkout), so only the search is timed. Every turn-aware path is checked: valid, and
no dearer (in travel time) than the fewest-cells path.
Half the queries avoid a cell (a re-plan around a blocker).

    python benchmarks/turning_speed.py [--quick]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

try:
    from benchmarks.common import fmt, print_figure
except ImportError:  # run as a script
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from common import fmt, print_figure

from warehouse_ops.distances import DistanceMaps
from warehouse_ops.motion import Motion
from warehouse_ops.queries import valid_path
from warehouse_ops.routing.astar import AStarRouter
from warehouse_ops.routing.turning import TurnCosts, path_cost
from warehouse_ops.scenario import load_scenario
from warehouse_ops.simulation import build_layout

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "medium.yaml"


def queries(layout, distances, n, rng):
    """*n* (start, goal, heading, avoid) tuples; every second one avoids the first cell of its shortest path."""
    goals = sorted(layout.access_cells | set(layout.station_cells), key=lambda c: (c[1], c[0]))
    starts = sorted(layout.free_cells, key=lambda c: (c[1], c[0]))
    out = []
    while len(out) < n:
        s, g = starts[rng.integers(len(starts))], goals[rng.integers(len(goals))]
        path = distances.path(s, g)
        if s == g or path is None:
            continue
        avoid = frozenset([path[1]]) if len(out) % 2 and len(path) > 2 else frozenset()
        out.append((s, g, int(rng.integers(4)) * 90, avoid))
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a short run")
    ap.add_argument("--queries", type=int, help="queries (default 2000, quick 300)")
    args = ap.parse_args(argv)
    n = args.queries or (300 if args.quick else 2000)
    sc = load_scenario(SCENARIO)
    layout = build_layout(sc)
    plain = AStarRouter(layout, DistanceMaps(layout.free))
    turning = AStarRouter(layout, plain.distances)
    costs = TurnCosts.of(Motion(1.0, None, sc.robots.speed))
    turning.costs = costs
    qs = queries(layout, plain.distances, n, np.random.default_rng(7))
    for s, g, _, _ in qs:
        plain.distances.to(g)  # warm: BFS maps outside the timed loop
    turning.plan(*qs[0][:2], heading=qs[0][2])  # and the compiled search loaded
    t_plain = t_turn = 0.0
    saved = 0.0
    clock = time.perf_counter
    for s, g, h, avoid in qs:
        t0 = clock()
        a = plain.plan(s, g, avoid)
        t1 = clock()
        b = turning.plan(s, g, avoid, heading=h)
        t2 = clock()
        t_plain += t1 - t0
        t_turn += t2 - t1
        if b is None or not valid_path(layout, b, s, g) or avoid.intersection(b[1:-1]):
            raise RuntimeError(f"{s}->{g}: no valid turn-aware path: {b!r}")
        ca, cb = path_cost(a, h, costs), path_cost(b, h, costs)
        if cb > ca + 1e-9:
            raise RuntimeError(f"{s}->{g}: the turn-aware path costs {cb} s, the shortest one {ca} s")
        saved += ca - cb
    qps_plain, qps_turn = n / t_plain, n / t_turn
    print(f"turning speed: medium.yaml ({layout.width}x{layout.height}), {n:,} queries (half re-plans), warm cache",
          flush=True)
    print_figure("astar queries/s, turn_s = 0 (BFS descent)", qps_plain, "q/s")
    print_figure("astar queries/s, turn_s = 1 (cell, heading) A*", qps_turn, "q/s",
                 f"{fmt(qps_turn / qps_plain)}x the free-turn rate")
    print_figure("travel time saved per query by planning turns", saved / n, "s")
    return {"qps_plain": qps_plain, "qps_turning": qps_turn, "saved_s": saved / n}


if __name__ == "__main__":
    main()
