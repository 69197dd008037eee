"""``pibt`` at scale: robot moves per wall second of a whole lifelong run, and peak memory, by fleet size.

Each fleet size runs in a child process of its own (so its peak RSS is its
own): a lifelong run (every robot always has a goal) on a large generated
floor, the robots on random distinct free cells, goals on every cell beside
a rack, free turns (``robots.turn_s=0``) and then the rotation model
(``robots.turn_s=1``, one MAPF_T action a tick). The figure is robot moves
over the wall time of the simulation proper (layout and distance maps built,
processes, kernel, event log; process start and imports excluded), and
over the kernel run alone (``RunResult.run_s``), with and without the
breadth-first searches of new goals' distance maps (``DistanceMaps``, timed
here: on a large floor with every goal new they take most of the time). The cost
per move should stay flat as the fleet grows: one kernel event per tick for
the whole fleet, one compiled call of the PIBT kernel.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import peak_rss_mb, print_figure  # noqa: E402

FLOOR = {"generate": {"rack_rows": 40, "rack_blocks": 30, "rack_length": 10, "rack_depth": 2, "aisle_width": 3,
                      "cross_aisle_width": 2, "front_width": 4, "outbound_stations": 1, "inbound_stations": 0,
                      "station_cells": 1}}
"""368 x 201, 48,834 free cells, 24,000 rack cells: one floor for every fleet size (10,000 robots fill a fifth)"""


def one_run(robots: int, steps: int, turn_s: float) -> dict:
    """Run the lifelong scenario once in this process; its figures."""
    import numpy as np
    import pandas  # noqa: F401  (imports are process start: loaded before the clock starts)
    import scipy.ndimage  # noqa: F401
    import scipy.sparse.csgraph  # noqa: F401

    from warehouse_ops.routing.pibt_core import Scratch, plan_tick
    from warehouse_ops.lifelong import rack_faces
    from warehouse_ops.scenario import scenario_from_dict
    from warehouse_ops.simulation import build_layout, simulate
    one, none = np.zeros(1, np.int64), np.zeros(0, np.int64)
    plan_tick(one, one, one, one, one - 1, np.zeros((1, 5), np.int64), one, one > 0, one > 0, none, 1, 0, False,
              Scratch(1, 1))  # loads the compiled kernel from its cache: process start, too
    with tempfile.TemporaryDirectory() as tmp:
        cells = Path(tmp) / "cells.csv"
        data = {"name": "pibt_scale", "seed": 0, "duration_s": steps, "layout": FLOOR,
                "robots": {"count": robots, "speed": 1.0, "turn_s": turn_s},
                "orders": {"mode": "lifelong"}, "policies": {"routing": "pibt"}}
        t0 = time.perf_counter()
        layout = build_layout(scenario_from_dict(data))
        free = layout.free_cells
        starts = [free[i] for i in np.random.default_rng(0).choice(len(free), robots, replace=False)]
        rows = ["kind,x,y"] + [f"start,{x},{y}" for x, y in starts] + [f"goal,{x},{y}" for x, y in rack_faces(layout)]
        cells.write_text("\n".join(rows) + "\n")
        data["orders"]["lifelong"] = {"cells": str(cells)}
        bfs = _time_distance_maps()
        result = simulate(scenario_from_dict(data), Path(tmp) / "events.parquet", progress=False, layout=layout)
        wall = time.perf_counter() - t0
    moves = result.kpis["travel_cells"]
    return {"robots": robots, "cells": int(layout.free.sum()), "moves": moves, "wall_s": wall,
            "moves_per_s": moves / wall, "run_moves_per_s": moves / result.run_s,
            "bfs_s": bfs[0], "bfs_maps": bfs[1], "own_moves_per_s": moves / (result.run_s - bfs[0]), "goals": result.kpis["goals_reached"], "peak_mb": peak_rss_mb()}


def _time_distance_maps() -> list:
    """[seconds, count] of the distance maps computed from now on in this process (a timer around
    ``DistanceMaps.to`` for maps not yet made: the BFS of each new goal)."""
    from warehouse_ops.distances import DistanceMaps
    spent = [0.0, 0]
    to = DistanceMaps.to

    def timed_to(self, goal):
        if goal in self._trees and self._trees[goal][3] is not None:
            return to(self, goal)
        t0 = time.perf_counter()
        out = to(self, goal)
        spent[0] += time.perf_counter() - t0
        spent[1] += 1
        return out

    DistanceMaps.to = timed_to
    return spent


def child(robots: int, steps: int, turn_s: float) -> dict:
    """:func:`one_run` in a fresh interpreter."""
    out = subprocess.run([sys.executable, __file__, "--child", str(robots), str(steps), str(turn_s)],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100 and 1,000 robots, 64 steps, free turns only")
    ap.add_argument("--full", action="store_true", help="also 10,000 robots")
    ap.add_argument("--steps", type=int, help="simulated steps (default 256, 64 with --quick)")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(one_run(int(args.child[0]), int(args.child[1]), float(args.child[2]))))
        return 0
    sizes = (100, 1_000, 10_000) if args.full else (100, 1_000)
    steps = args.steps or (64 if args.quick else 256)
    for turn_s in (0.0,) if args.quick else (0.0, 1.0):
        for robots in sizes:
            r = child(robots, steps, turn_s)
            print_figure(f"pibt lifelong, {robots:,} robots, turn_s {turn_s:g}", r["moves_per_s"], "robot moves/s",
                         f"{r['moves']:,} moves, {r['goals']:,} goals in {steps} steps on {r['cells']:,} free cells, "
                         f"{r['wall_s']:.1f} s, of which {r['bfs_s']:.1f} s computing {r['bfs_maps']:,} goal distance maps; "
                         f"{r['run_moves_per_s']:,.0f}/s in the kernel run, {r['own_moves_per_s']:,.0f}/s without "
                         f"those maps; "
                         f"peak {r['peak_mb']:,.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
