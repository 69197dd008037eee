"""Simulation speed and memory on ``medium.yaml`` (161x63, 100 robots, 10 humans).

Figures:

* robot moves per wall second of the simulation proper (scenario -> SimPy
  processes -> event log on disk), for a window of the shift
  (``--duration``, default 2 simulated hours; ``--full`` = the 8-hour shift);
* robot moves per second of the kernel run at 25, 50, 100 and 150 robots
  (1 simulated hour each): whether the cost per move stays flat as robots grow;
* peak memory (RSS) of a whole ``warehouse-ops run`` of the full 8-hour shift
  with 100 robots, KPIs and report included, measured in a child process.

Each runs the plain model: ``robots.turn_s=0`` and ``robots.accel=null`` (free turns, instant speed) over
the scenario's assumed motion, so the figures stay comparable with those measured before the bundled
scenarios turned and accelerated.
"""
from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import fmt, print_figure  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MEDIUM = ROOT / "scenarios" / "medium.yaml"
SCALING_ROBOTS = (25, 50, 100, 150)
PLAIN = ["robots.turn_s=0", "robots.accel=null"]


def moves_per_second(duration_s: float, robots: int = 100, overrides: tuple[str, ...] = (),
                     keep_frame: bool = False) -> dict:
    """Simulate medium.yaml's plain model (then *overrides*, ``key=value``) for *duration_s*; robot moves per second
    (with the event log's frame as ``frame`` if *keep_frame*)."""
    from warehouse_ops.scenario import load_scenario
    from warehouse_ops.simulation import simulate
    sc = load_scenario(MEDIUM, [f"duration_s={duration_s}", "warmup_s=0", f"robots.count={robots}", *PLAIN,
                                *overrides])
    with tempfile.TemporaryDirectory() as tmp:
        t0, c0 = time.perf_counter(), time.process_time()
        result = simulate(sc, Path(tmp) / "events.parquet", progress=False)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    moves = result.kpis["travel_cells"]
    agent_moves = int((result.frame["event"] == "move").sum())  # robots and humans
    return {"robot_moves": moves, "agent_moves": agent_moves, "wall_s": wall, "moves_per_s": moves / wall,
            "run_s": result.run_s, "run_moves_per_s": moves / result.run_s,
            "cpu_moves_per_s": moves / cpu, "run_cpu_moves_per_s": moves / result.run_cpu_s,
            "run_agent_moves_per_s": agent_moves / result.run_s,
            "events": result.kpis["events"], "events_per_s": result.kpis["events"] / wall,
            "sim_s_per_wall_s": duration_s / wall} | ({"frame": result.frame} if keep_frame else {})


def full_run_peak_mb(duration_s: float | None = None) -> dict:
    """Peak RSS of ``warehouse-ops run medium.yaml`` (whole command) in a child process."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "warehouse_ops", "run", str(MEDIUM), "--out", tmp]
        cmd += [arg for kv in PLAIN for arg in ("--set", kv)]
        if duration_s:
            cmd += ["--duration", str(duration_s)]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        size = (Path(tmp) / "events.parquet").stat().st_size
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return {"peak_rss_mb": peak, "wall_s": wall, "events_parquet_mb": size / 2**20}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=7200.0, help="simulated seconds for the speed figure")
    ap.add_argument("--full", action="store_true", help="speed over the whole 8-hour shift")
    ap.add_argument("--quick", action="store_true", help="short run, no memory figure")
    args = ap.parse_args(argv)
    duration = 28800.0 if args.full else (900.0 if args.quick else args.duration)
    speed = moves_per_second(duration)
    print_figure("simulation speed, medium.yaml 100 robots", speed["moves_per_s"], "robot moves/s",
                 f"{speed['robot_moves']:,} moves, {duration / 3600:g} simulated h in "
                 f"{speed['wall_s']:.1f} s wall (set-up, run, log and KPIs); {speed['events_per_s']:,.0f} "
                 f"log events/s; {speed['sim_s_per_wall_s']:,.0f}x real time")
    print_figure("simulation speed, kernel run alone", speed["run_moves_per_s"], "robot moves/s",
                 f"{speed['run_s']:.1f} s of the {speed['wall_s']:.1f} s: without building the world "
                 f"and computing KPIs, as pogema's figure is env.step alone")
    out = {"speed": speed}
    counts = (25, 50) if args.quick else SCALING_ROBOTS
    scaling = {n: moves_per_second(min(duration, 3600.0), n) for n in counts}
    rates = [r["run_moves_per_s"] for r in scaling.values()]
    print_figure(f"simulation speed as robots grow, kernel run, {min(duration, 3600.0) / 3600:g} simulated h",
                 " / ".join(fmt(x) for x in rates), f"robot moves/s at {' / '.join(map(str, counts))} robots",
                 f"slowest / fastest {min(rates) / max(rates):.2f}")
    out["scaling"] = scaling
    if not args.quick:
        mem = full_run_peak_mb()
        print_figure("peak memory, run medium.yaml (8 h, 100 robots, KPIs + report)", mem["peak_rss_mb"], "MB",
                     f"{mem['wall_s']:.1f} s wall, events.parquet {mem['events_parquet_mb']:.0f} MB; target under 1.5 GB")
        out["memory"] = mem
    return out


if __name__ == "__main__":
    main()
