"""``make bench``: every benchmark, each printing its figures.

Each benchmark runs in a fresh interpreter of its own, so none measures in a
heap or a machine state (threads, caches) that an earlier one left behind,
and one that fails does not stop the others; the exit code says if any did.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

BENCHMARKS = (
    ("routing: route queries vs plain networkx.astar_path", "astar_speed.py"),
    ("routing: turn-aware astar (turn_s = 1) vs free turns, medium.yaml", "turning_speed.py"),
    ("routing: dqn decisions for 100 robots at once vs astar", "dqn_speed.py"),
    ("simulation: medium.yaml", "sim_speed.py"),
    ("simulation: medium.yaml with turning, acceleration, batteries and order batching vs plain",
     "operations_speed.py"),
    ("pick sequencing vs brute force; line vs order vs wave batching", "sequencing.py"),
    ("simulation: cost per robot move with the backlog 1x and 10x", "backlog_speed.py"),
    ("simulation vs pogema: whole runs on two MovingAI warehouse maps, 100 agents", "pogema_speed.py"),
    ("scale curve: 100 to 10,000 robots, order-driven and lifelong, generated floor and warehouse_large",
     "scale_curve.py"),
    ("routing: pibt, lifelong, robot moves per second at 100 and 1,000 robots (and 10,000 with --full)",
     "pibt_scale.py"),
    ("routing on a tight floor: astar-reserve vs astar, common random numbers", "reserve_vs_astar.py"),
    ("slotting: decision time per slot choice; maxspace-q vs emptiest, common random numbers",
     "slotting_speed.py"),
    ("lifelong MAPF: wfi_warehouse vs published POGEMA results, POGEMA's starts and goals", "lifelong.py"),
    ("League of Robot Runners 2023 instances: tasks finished vs the best known, validated", "lorr.py"),
    ("sweep: medium.yaml over robot counts, serial vs Ray with 2 workers", "sweep_speed.py"),
    ("make demo: from a clean policy cache, training included; does its bottom line separate?", "demo_time.py"),
)
# benchmarks with a longer pass: --full (make bench FULL=1) reaches only these
FULL = {"lifelong.py", "scale_curve.py", "pibt_scale.py"}


def main(argv: list[str] | None = None) -> int:
    argv = argv or []
    quick = ["--quick"] if "--quick" in argv else []
    full = "--full" in argv
    failed = []
    for title, script in BENCHMARKS:
        print(f"== {title} ==", flush=True)
        extra = ["--full"] if full and script in FULL else []
        if subprocess.run([sys.executable, str(HERE / script), *quick, *extra]).returncode:
            failed.append(script)
    if failed:
        print(f"benchmarks that failed: {', '.join(failed)}", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
