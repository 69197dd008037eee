"""``pibt`` at scale: robot moves per wall second of a whole lifelong run, and peak memory, by fleet size.

Each fleet size runs in a child process of its own (so its peak RSS is its
own): a lifelong run (every robot always has a goal) on a large generated
floor, the robots on random distinct free cells, goals on every cell beside
a rack, free turns (``robots.turn_s=0``) and then the rotation model
(``robots.turn_s=1``, one MAPF_T action a tick). The figure is robot moves
over the wall time of the simulation proper (layout and distance maps built,
processes, kernel, event log; process start and imports excluded), and
over the kernel run alone (``RunResult.run_s``). The cost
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

FLOORS = {  # rack rows x blocks of 10 cells, 3-wide aisles: room for the fleet on the aisles
    100: (10, 8), 1_000: (20, 16), 10_000: (60, 36),
}


def floor(robots: int) -> dict:
    """The generated floor for a fleet of *robots* (the smallest of :data:`FLOORS` that fits it)."""
    rows, blocks = next(v for n, v in sorted(FLOORS.items()) if n >= robots)
    return {"generate": {"rack_rows": rows, "rack_blocks": blocks, "rack_length": 10, "rack_depth": 2,
                         "aisle_width": 3, "cross_aisle_width": 2, "front_width": 4,
                         "outbound_stations": 1, "inbound_stations": 0, "station_cells": 1}}


def one_run(robots: int, steps: int, turn_s: float) -> dict:
    """Run the lifelong scenario once in this process; its figures."""
    import numpy as np

    from warehouse_ops.lifelong import rack_faces
    from warehouse_ops.scenario import scenario_from_dict
    from warehouse_ops.simulation import build_layout, simulate
    with tempfile.TemporaryDirectory() as tmp:
        cells = Path(tmp) / "cells.csv"
        data = {"name": "pibt_scale", "seed": 0, "duration_s": steps, "layout": floor(robots),
                "robots": {"count": robots, "speed": 1.0, "turn_s": turn_s},
                "orders": {"mode": "lifelong"}, "policies": {"routing": "pibt"}}
        t0 = time.perf_counter()
        layout = build_layout(scenario_from_dict(data))
        free = layout.free_cells
        starts = [free[i] for i in np.random.default_rng(0).choice(len(free), robots, replace=False)]
        rows = ["kind,x,y"] + [f"start,{x},{y}" for x, y in starts] + [f"goal,{x},{y}" for x, y in rack_faces(layout)]
        cells.write_text("\n".join(rows) + "\n")
        data["orders"]["lifelong"] = {"cells": str(cells)}
        result = simulate(scenario_from_dict(data), Path(tmp) / "events.parquet", progress=False, layout=layout)
        wall = time.perf_counter() - t0
    moves = result.kpis["travel_cells"]
    return {"robots": robots, "cells": int(layout.free.sum()), "moves": moves, "wall_s": wall,
            "moves_per_s": moves / wall, "run_moves_per_s": moves / result.run_s, "goals": result.kpis["goals_reached"], "peak_mb": peak_rss_mb()}


def child(robots: int, steps: int, turn_s: float) -> dict:
    """:func:`one_run` in a fresh interpreter."""
    out = subprocess.run([sys.executable, __file__, "--child", str(robots), str(steps), str(turn_s)],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100 and 1,000 robots, 64 steps, free turns only")
    ap.add_argument("--full", action="store_true", help="also 10,000 robots")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(one_run(int(args.child[0]), int(args.child[1]), float(args.child[2]))))
        return 0
    sizes = (100, 1_000, 10_000) if args.full else (100, 1_000)
    steps = 64 if args.quick else 256
    for turn_s in (0.0,) if args.quick else (0.0, 1.0):
        for robots in sizes:
            r = child(robots, steps, turn_s)
            print_figure(f"pibt lifelong, {robots:,} robots, turn_s {turn_s:g}", r["moves_per_s"], "robot moves/s",
                         f"{r['moves']:,} moves, {r['goals']:,} goals in {steps} steps on {r['cells']:,} free cells, "
                         f"{r['wall_s']:.1f} s; {r['run_moves_per_s']:,.0f}/s in the kernel run; "
                         f"peak {r['peak_mb']:,.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
