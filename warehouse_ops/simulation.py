"""One run: scenario -> layout and streams -> SimPy processes -> event log -> KPIs."""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from .errors import InputError
from .eventlog import EventLog, read_events, read_metadata, to_frame
from .kpis import compute_kpis
from .layout import Layout, parse_layout_text, read_layout_file, with_slot_capacities
from .scenario import Scenario
from .world import World


def build_layout(scenario: Scenario) -> Layout:
    """The scenario's grid, from a map file, inline text or the generator, with its slot capacities."""
    cfg = scenario.layout
    if scenario.orders.mode == "lorr":
        from .lorr.problem import problem_layout
        return problem_layout(scenario)
    if cfg.map is not None:
        layout = read_layout_file(scenario.path(cfg.map), slot_capacity=cfg.slot_capacity,
                                  outbound_stations=cfg.outbound_stations,
                                  inbound_stations=cfg.inbound_stations, chargers=cfg.chargers)
    elif cfg.text is not None:
        layout = parse_layout_text(cfg.text, f"{scenario.source}: layout.text", slot_capacity=cfg.slot_capacity,
                                   line_offset=scenario.layout_text_line, chargers=cfg.chargers)
    else:
        from .generate import generate_layout_text
        layout = parse_layout_text(generate_layout_text(cfg.generate, scenario.where),
                                   f"{scenario.source}: layout.generate", slot_capacity=cfg.slot_capacity,
                                   chargers=cfg.chargers)
    if not cfg.slot_capacities:
        return layout
    return with_slot_capacities(layout, [(c.x, c.y, c.capacity) for c in cfg.slot_capacities], scenario.where)


@dataclass
class RunResult:
    """What a run leaves behind."""
    layout: Layout
    world: World
    kpis: dict
    wall_time_s: float
    events_path: Path | None
    frame: pd.DataFrame
    run_s: float = 0.0  # wall seconds of the kernel run alone (no set-up, no KPIs)
    run_cpu_s: float = 0.0  # CPU seconds of this process in the kernel run (what a busy machine does not inflate)

    def events(self) -> pd.DataFrame:
        """The event log as a DataFrame (read once, when the run ended)."""
        return self.frame


def _progress(world: World, duration: float, what: str):
    """Process: progress over simulated time (a bar on a terminal, plain lines in a log)."""
    from .progress import bar
    shown = bar(round(duration), "sim s", what)
    step = max(duration / 200.0, 1.0)
    while world.env.now + step <= duration:
        yield world.env.timeout(step)
        shown.update(round(world.env.now) - shown.n)
    shown.close()


def run_until(env, until: float, max_events: int | None = None) -> None:
    """``env.run(until)``, or step by step with a budget: more than *max_events* is a hang."""
    if max_events is None:
        env.run(until=until)
        return
    for _ in range(max_events):
        if env.peek() >= until:  # as env.run(until): events at *until* are not processed
            return
        env.step()
    raise RuntimeError(f"more than {max_events} events before t={until}: the run hangs")


def simulate(scenario: Scenario, events_path: str | Path | None = None,
             policy_dirs: dict[str, str] | None = None, progress: bool | None = None,
             layout: Layout | None = None, max_events: int | None = None) -> RunResult:
    """Run *scenario* for its duration; the log goes to *events_path* (or memory).

    *progress* (default on) shows simulated time done, see :mod:`.progress`.
    *max_events* bounds the kernel events (a guard for tests: no run may hang).
    """
    layout = layout or build_layout(scenario)
    if scenario.robots.count and not layout.stations:
        raise InputError(f"{layout.source}: the layout has no station")
    log = EventLog(events_path)
    started = time.perf_counter()
    try:
        world = World(scenario, layout, log, policy_dirs)
        world.start()
    except ValueError as err:
        raise InputError(f"{scenario.source}: {err}") from None
    if progress is not False:
        world.env.process(_progress(world, scenario.duration_s, f"simulating {scenario.name}"))
    kernel_started, kernel_cpu = time.perf_counter(), time.process_time()
    run_until(world.env, scenario.duration_s, max_events)
    run_s, run_cpu_s = time.perf_counter() - kernel_started, time.process_time() - kernel_cpu
    log.add(scenario.duration_s, "end")
    wall = time.perf_counter() - started
    log.metadata["wall_time_s"] = repr(wall)
    log.metadata["seed"] = str(scenario.seed)
    log.close()
    frame = read_events(events_path) if events_path else to_frame(log.table())
    kpis = compute_kpis(frame, scenario.warmup_s, wall)
    return RunResult(layout, world, kpis, wall, Path(events_path) if events_path else None, frame, run_s, run_cpu_s)


def kpis_from_log(path: str | Path, warmup_s: float = 0.0) -> dict:
    """Recompute the KPIs of a finished run from its ``events.parquet`` alone."""
    wall = read_metadata(path).get("wall_time_s")
    return compute_kpis(read_events(path), warmup_s, float(wall) if wall else None)
