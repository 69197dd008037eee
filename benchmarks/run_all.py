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


def main(argv: list[str] | None = None) -> None:
    quick = ["--quick"] if argv and "--quick" in argv else []
    print("== routing: astar vs plain networkx.astar_path ==", flush=True)
    astar_speed.main(quick)
    print("== routing: dqn decisions for 100 robots at once vs astar ==", flush=True)
    dqn_speed.main(quick)
    print("== simulation: medium.yaml ==", flush=True)
    sim_speed.main(quick)
    print("== simulation vs pogema: medium map, 100 agents ==", flush=True)
    pogema_speed.main(quick)
    print("== routing on a tight floor: astar-reserve vs astar, common random numbers ==", flush=True)
    reserve_vs_astar.main(quick)
    print("== slotting: decision time per slot choice; maxspace-q vs emptiest, common random numbers ==", flush=True)
    slotting_speed.main(quick)
    print("== lifelong MAPF: wfi_warehouse vs published POGEMA results ==", flush=True)
    lifelong.main(quick)
    print("== sweep: medium.yaml over robot counts, serial vs Ray with 2 workers ==", flush=True)
    sweep_speed.main(quick)


if __name__ == "__main__":
    main(sys.argv[1:])
