"""Cost per robot move as the backlog grows tenfold: a small fleet with 100 and then 1,000 orders always open.

``medium.yaml``'s floor and plain model (free turns, instant speed; as
``sim_speed.py``) with a small fleet (``--robots``, default 20) in backlog mode
(``orders.mode: backlog``: a completed order is replaced at once, so the
backlog stays at ``--open`` orders; default 100, then ten times as many) for
``--duration`` simulated seconds (default 2 h). The fleet's work per move is
the same in both runs (the same floor and order mix); only the set of waiting
tasks the dispatcher chooses from is ten times larger. Figures per run: robot
moves per wall second of the whole ``simulate()`` (set-up, kernel, log, KPIs;
process start, the imports and loading the compiled kernels, excluded by a
brief run first), of the kernel alone, and per CPU second (what a machine busy
with other work does not inflate). Target: the 10x run at least 1 / 1.5 of the
1x run's speed (flat within 1.5x).

    python benchmarks/backlog_speed.py [--quick]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sim_speed  # noqa: E402
from common import fmt, print_figure  # noqa: E402

TARGET = 1.5


def run(robots: int, open_orders: int, duration: float) -> dict:
    """One run of the small fleet with *open_orders* always open."""
    fig = sim_speed.moves_per_second(duration, robots, ("orders.mode=backlog",
                                                        f"orders.backlog.open_orders={open_orders}"))
    fig["open_orders"] = open_orders
    return fig


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a short pass (30 simulated minutes)")
    ap.add_argument("--robots", type=int, default=20)
    ap.add_argument("--open", type=int, default=100, help="the 1x run's open orders")
    ap.add_argument("--duration", type=float, help="simulated seconds per run (default 7200, quick 1800)")
    args = ap.parse_args(argv)
    duration = args.duration or (1800.0 if args.quick else 7200.0)
    sim_speed.moves_per_second(60.0, args.robots)  # imports and compiled kernels loaded: process start, not timed
    base, big = run(args.robots, args.open, duration), run(args.robots, 10 * args.open, duration)
    for label, fig in (("1x", base), ("10x", big)):
        print_figure(f"backlog speed, {label} backlog", fig["moves_per_s"], "robot moves/s",
                     f"{args.robots} robots, {fig['open_orders']:,} orders open; kernel alone "
                     f"{fmt(fig['run_moves_per_s'])} moves/s, {fmt(fig['cpu_moves_per_s'])} moves per CPU s; "
                     f"{fig['robot_moves']:,} moves")
    slowdown = base["moves_per_s"] / big["moves_per_s"]
    cpu_slowdown = base["cpu_moves_per_s"] / big["cpu_moves_per_s"]
    verdict = "" if slowdown <= TARGET else " -- BELOW TARGET"
    print_figure("backlog speed, 1x / 10x moves per wall second", f"{slowdown:.2f}", "",
                 f"per CPU second {cpu_slowdown:.2f}; target <= {TARGET}{verdict}")
    return {"base": base, "big": big, "slowdown": slowdown,
            "cpu_slowdown": cpu_slowdown, "target": TARGET, "meets_target": slowdown <= TARGET}


if __name__ == "__main__":
    main()
