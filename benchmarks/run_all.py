"""``make bench``: every benchmark, each printing its figures."""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import astar_speed  # noqa: E402
import dqn_speed  # noqa: E402
import lifelong  # noqa: E402
import pogema_speed  # noqa: E402
import reserve_vs_astar  # noqa: E402
import sim_speed  # noqa: E402
import slotting_speed  # noqa: E402
import sweep_speed  # noqa: E402


BENCHMARKS = (
    ("routing: astar vs plain networkx.astar_path", astar_speed),
    ("routing: dqn decisions for 100 robots at once vs astar", dqn_speed),
    ("simulation: medium.yaml", sim_speed),
    ("simulation vs pogema: medium map, 100 agents", pogema_speed),
    ("routing on a tight floor: astar-reserve vs astar, common random numbers", reserve_vs_astar),
    ("slotting: decision time per slot choice; maxspace-q vs emptiest, common random numbers", slotting_speed),
    ("lifelong MAPF: wfi_warehouse vs published POGEMA results", lifelong),
    ("sweep: medium.yaml over robot counts, serial vs Ray with 2 workers", sweep_speed),
)


def main(argv: list[str] | None = None) -> None:
    quick = ["--quick"] if argv and "--quick" in argv else []
    for title, bench in BENCHMARKS:
        print(f"== {title} ==", flush=True)
        bench.main(quick)


if __name__ == "__main__":
    main(sys.argv[1:])
