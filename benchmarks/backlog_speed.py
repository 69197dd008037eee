"""Cost per robot move as the backlog grows: an undersized fleet at one arrival rate and at a higher one.

``medium.yaml``'s plain model (free turns, instant speed; as ``sim_speed.py``)
with a small fleet (``--robots``, default 10) for ``--duration`` simulated
seconds (default 2 h), first at ``--rate`` outbound orders per hour, then at the
rate whose excess over what the fleet serves is ten times as large, so the
backlog of waiting orders grows ten times as fast. Figures per run: robot moves
per wall second of the whole ``simulate()`` (set-up, kernel, log, KPIs; process
start, the imports and loading the compiled kernels, excluded by a brief run
first), of the kernel alone, and per CPU second (what a machine busy with other
work does not inflate); the mean backlog (orders arrived and not completed,
averaged over simulated time), and the ratio of the two speeds.
Target: the 10x run at least 1 / 1.5 of the 1x run's speed (flat within 1.5x).

    python benchmarks/backlog_speed.py [--quick]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sim_speed  # noqa: E402
from common import fmt, print_figure  # noqa: E402

TARGET = 1.5


def mean_backlog(frame) -> float:
    """Orders arrived and not yet completed, averaged over simulated time."""
    event = frame["event"].astype(str).to_numpy()
    open_ = np.cumsum(event == "order_arrived") - np.cumsum(event == "order_completed")
    t = frame["t"].to_numpy()
    return float((open_[:-1] * np.diff(t)).sum() / (t[-1] - t[0]))


def run(robots: int, rate: float, duration: float) -> dict:
    """One run of the small fleet at *rate* orders per hour."""
    fig = sim_speed.moves_per_second(duration, robots, (f"orders.outbound.rate_per_hour={rate}",),
                                     keep_frame=True)
    fig["backlog"] = mean_backlog(fig.pop("frame"))
    fig["rate_per_hour"] = rate
    return fig


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a short pass (30 simulated minutes)")
    ap.add_argument("--robots", type=int, default=10)
    ap.add_argument("--rate", type=float, default=550.0, help="the 1x run's outbound orders per hour")
    ap.add_argument("--served", type=float, default=150.0,
                    help="orders per hour the fleet roughly serves (sets the 10x rate)")
    ap.add_argument("--duration", type=float, help="simulated seconds per run (default 7200, quick 1800)")
    args = ap.parse_args(argv)
    duration = args.duration or (1800.0 if args.quick else 7200.0)
    rate10 = args.served + 10 * (args.rate - args.served)
    sim_speed.moves_per_second(60.0, args.robots)  # imports and compiled kernels loaded: process start, not timed
    base, big = run(args.robots, args.rate, duration), run(args.robots, rate10, duration)
    for label, fig in (("1x", base), ("10x", big)):
        print_figure(f"backlog speed, {label} backlog", fig["moves_per_s"], "robot moves/s",
                     f"{args.robots} robots, {fig['rate_per_hour']:,.0f} orders/h, mean backlog "
                     f"{fig['backlog']:,.0f} orders; kernel alone {fmt(fig['run_moves_per_s'])} moves/s, "
                     f"CPU {fmt(fig['cpu_moves_per_s'])} moves per CPU s; {fig['robot_moves']:,} moves")
    growth = big["backlog"] / base["backlog"]
    slowdown = base["moves_per_s"] / big["moves_per_s"]
    cpu_slowdown = base["cpu_moves_per_s"] / big["cpu_moves_per_s"]
    verdict = "" if slowdown <= TARGET else " -- BELOW TARGET"
    print_figure("backlog speed, 1x / 10x moves per wall second", f"{slowdown:.2f}", "",
                 f"backlog grew {growth:.1f}x; per CPU second {cpu_slowdown:.2f}; target <= {TARGET}{verdict}")
    return {"base": base, "big": big, "backlog_growth": growth, "slowdown": slowdown,
            "cpu_slowdown": cpu_slowdown, "target": TARGET, "meets_target": slowdown <= TARGET}


if __name__ == "__main__":
    main()
