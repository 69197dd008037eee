"""A run folder: every file of CONTRACT's ``run`` (events, KPIs, resolved scenario, metadata, map, slots, report)."""
from __future__ import annotations

import platform
import sys
from pathlib import Path

from . import __version__
from .kpis import slot_fill
from .outputs import write_json
from .scenario import dump_scenario
from .simulation import simulate


def write_run(scenario, layout, folder: Path, dirs: dict[str, str] | None = None, report: bool = True,
              progress: bool | None = None):
    """Simulate into *folder*: events, KPIs, resolved scenario, run metadata, map, slots, report.

    *progress*: simulated time done (default on: a bar on a terminal, plain lines in a log).
    """
    result = simulate(scenario, folder / "events.parquet", dirs, progress=progress, layout=layout)
    events = result.events()
    write_json(folder / "kpis.json", result.kpis)
    (folder / "scenario.yaml").write_text(dump_scenario(scenario))
    write_json(folder / "run.json", {
        "version": __version__, "seed": scenario.seed, "scenario": scenario.name,
        "routing": scenario.policies.routing, "slotting": scenario.policies.slotting,
        "policy_dirs": dirs or {}, "wall_time_s": result.wall_time_s,
        "python": platform.python_version(), "command": " ".join(sys.argv),
    })
    (folder / "layout.map").write_text(layout.to_movingai())
    fill = slot_fill(events)
    fill[["slot", "x", "y", "capacity", "fill_start", "fill_end"]].to_csv(folder / "slots.csv", index=False)
    if report:
        from .report import write_run_report
        from .report.landmarks import landmarks
        meta = {"scenario": scenario.name, "seed": scenario.seed, "routing": scenario.policies.routing,
                "slotting": scenario.policies.slotting, "version": __version__,
                "wall_time_s": result.wall_time_s, "sim_time_s": scenario.duration_s,
                "robots": scenario.robots.count, "humans": scenario.humans.count}
        write_run_report(folder / "report.html", events, result.kpis, layout.free, meta, scenario.warmup_s,
                         landmarks(layout), scenario.robots.battery)
    return result
