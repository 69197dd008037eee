"""The cost of the operations model: ``medium.yaml`` with turning, acceleration, batteries and order batching.

Both sides simulate the same scenario, window and seed in this process, in
alternated runs (plain, full, plain, full, ...); the figure is the ratio of
their medians. Each side counts robot moves (``travel_cells``) per second
of the whole simulation (scenario to event log on disk, KPIs included) and
of the kernel run alone, in wall seconds (what a user waits) and in CPU
seconds of this process (what other work on a shared machine does not
inflate; on a quiet machine the two agree). Target: the full model keeps at
least 70% of the plain model's moves per second.
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import print_figure  # noqa: E402
from sim_speed import moves_per_second  # noqa: E402

OPERATIONS = (
    "robots.turn_s=1", "robots.accel=1",
    "robots.battery.capacity=2000", "robots.battery.per_cell=1", "robots.battery.per_cell_loaded=1.5",
    "robots.battery.idle_per_s=0.05", "robots.battery.charge_per_s=2", "robots.battery.low=0.2",
    "robots.battery.high=0.9", "layout.generate.chargers=12",
    "orders.batching=order", "robots.tote_capacity=4",
)
"""What the full model adds to medium.yaml: assumptions of a mid-size goods-to-person robot (docs/simulation.md)."""
TARGET = 0.70


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3600.0, help="simulated seconds of each run")
    ap.add_argument("--repeats", type=int, default=3, help="alternated runs of each side")
    ap.add_argument("--quick", action="store_true", help="a short window, one run of each side")
    args = ap.parse_args(argv)
    duration, repeats = (1200.0, 1) if args.quick else (args.duration, args.repeats)
    moves_per_second(60.0, overrides=OPERATIONS)  # untimed: imports and caches warm before either side is timed
    plain, full = [], []
    for _ in range(repeats):
        plain.append(moves_per_second(duration))  # sim_speed.PLAIN: free turns, instant speed, no battery, line batching
        full.append(moves_per_second(duration, overrides=OPERATIONS))
    out = {}
    for what, key in (("whole simulation, wall", "moves_per_s"), ("whole simulation, CPU", "cpu_moves_per_s"),
                      ("kernel run, wall", "run_moves_per_s"), ("kernel run, CPU", "run_cpu_moves_per_s")):
        p = statistics.median(r[key] for r in plain)
        f = statistics.median(r[key] for r in full)
        out[key] = {"plain": p, "full": f, "ratio": f / p}
        print_figure(f"operations model vs plain, medium.yaml 100 robots, {what}", 100 * f / p, "% of plain moves/s",
                     f"{f:,.0f} vs {p:,.0f} robot moves per {what.split(', ')[1]} second, median of {repeats} "
                     f"alternated runs of {duration / 3600:g} simulated h; target at least {TARGET:.0%}")
    moves = statistics.median(r["robot_moves"] for r in full), statistics.median(r["robot_moves"] for r in plain)
    print_figure("robot moves in the window, full vs plain", f"{moves[0]:,.0f} vs {moves[1]:,.0f}", "moves",
                 "order batching carries up to 4 lines a trip, so the full model moves less for the same orders")
    return out


if __name__ == "__main__":
    main()
