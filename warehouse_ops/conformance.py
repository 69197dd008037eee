"""The conformance suite: what every registered routing and slotting policy must do (as PettingZoo's ``api_test``).

:func:`check` runs these on one policy and returns the problems found (an
empty list: it conforms):

* ``docstring``: the class docstring has the fixed sections of
  :data:`warehouse_ops.policy.SECTIONS`;
* ``settings``: its ``Settings`` model is closed (unknown keys are errors),
  every field has a default and a description, and its settings key leads
  back to it; an unknown key under ``policies.<settings_key>`` is an input
  error naming that key (exit 2); a learned policy built without a trained
  folder is an input error, not a crash;
* ``paths`` (routing): every path ``plan`` returns runs from the start in
  4-connected steps or waits through free cells, never enters the cell it
  was asked to avoid, and ends at the goal (a :class:`~.routing.timed.TimedRouter`
  plan may stop short: it covers a window);
* ``slots`` (slotting): every slot ``choose`` returns is reachable and has room;
* ``run``: a run of the case's scenario (with humans) keeps every invariant
  of :func:`warehouse_ops.invariants.check_log`, its robots move and orders
  complete;
* ``determinism``: a second run at the same seed logs the same events.

A :class:`Case` says where to check: by default the suite's own small floor
with robots and humans (:data:`FLOOR`); a learned policy names a scenario
fitting its trained folder. Run it on a policy of your own package with
``python -m warehouse_ops.conformance routing NAME [--scenario FILE] [--policy DIR]``.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

from .catalogue import CATALOGUES, settings_model
from .distances import DistanceMaps
from .errors import InputError
from .eventlog import EventLog
from .invariants import check_log
from .layout import Cell, Layout
from .policy import SECTIONS, sections
from .routing.timed import TimedRouter
from .scenario import Scenario, ScenarioFile
from .simulation import build_layout, simulate
from .world import World

FLOOR_LAYOUT = """\
##############
#P..........D#
#P..........D#
#..RRRR.RRRR.#
#............#
#..RRRR.RRRR.#
#............#
#HHHH........#
##############
"""

FLOOR = {
    "name": "conformance", "seed": 7, "duration_s": 300,
    "layout": {"text": FLOOR_LAYOUT, "slot_capacity": 10},
    "storage": {"skus": 20},
    "robots": {"count": 4},
    "humans": {"count": 2},
    "orders": {"outbound": {"rate_per_hour": 240}, "inbound": {"rate_per_hour": 120}},
}
"""the default scenario: a 14 x 9 floor, 16 slots, 4 robots, 2 humans, orders in and out"""

KINDS = ("routing", "slotting")
MAX_EVENTS = 2_000_000
"""kernel events a 300 s check run may take at most (more is a hang)"""


@dataclass(frozen=True)
class Case:
    """Where a policy is checked: a scenario file (None: :data:`FLOOR`) and the trained folder it needs."""
    scenario: str | Path | None = None
    policy_dir: str | Path | None = None
    duration_s: float = 300.0


def case_scenario(case: Case, kind: str, name: str, sets: tuple[str, ...] = ()) -> Scenario:
    """The case's scenario run by policy *name* of *kind* for the case's duration, with *sets* applied."""
    overrides = [f"policies.{kind}={name}", f"duration_s={case.duration_s:g}", "warmup_s=0", *sets]
    if case.scenario is None:
        return ScenarioFile(Path("<conformance floor>"), FLOOR, {}).scenario(overrides)
    return ScenarioFile.read(case.scenario).scenario(overrides)


def check(kind: str, name: str, case: Case = Case()) -> list[str]:
    """Every problem of policy *name* of *kind* (``routing`` or ``slotting``) on *case*; empty: it conforms."""
    cls = CATALOGUES[kind].get(name)
    problems = [*docstring(cls), *settings(kind, name, case)]
    scenario = case_scenario(case, kind, name)
    layout = build_layout(scenario)
    dirs = {kind: str(case.policy_dir)} if case.policy_dir is not None else {}
    problems += paths(name, layout, dirs) if kind == "routing" else slots(scenario, layout, dirs)
    return problems + runs(scenario, layout, dirs)


def docstring(cls: type) -> list[str]:
    """The fixed sections its docstring lacks or leaves empty."""
    found = sections(cls)
    return [f"docstring: no '## {s}' section" if s not in found else f"docstring: the '## {s}' section is empty"
            for s in SECTIONS if not found.get(s)]


def settings(kind: str, name: str, case: Case) -> list[str]:
    """What is wrong with its settings model, how bad settings are refused, and building it untrained."""
    registry = CATALOGUES[kind]
    cls = registry.get(name)
    key = registry.settings_key(name)
    model = cls.Settings
    problems = []
    if model.model_config.get("extra") != "forbid":
        problems.append("settings: the Settings model must forbid unknown keys (derive from warehouse_ops.strict.Strict)")
    for field, info in model.model_fields.items():
        if info.is_required() or not info.description:
            problems.append(f"settings: field {field} needs a default and a description")
    if key in KINDS or settings_model(key) is not model:
        problems.append(f"settings: key policies.{key} does not lead back to this policy's Settings model")
    bad = f"policies.{key}.not_a_setting"
    try:
        case_scenario(case, kind, name, (f"{bad}=1",))
        problems.append(f"settings: {bad}=1 was accepted")
    except InputError as err:
        if bad not in str(err):
            problems.append(f"settings: the message for {bad}=1 does not name the key: {err}")
    if cls.trained_by is not None:
        problems += _untrained(kind, name, case)
    return problems


def _untrained(kind: str, name: str, case: Case) -> list[str]:
    """A learned policy built without its trained folder must be an input error."""
    scenario = case_scenario(case, kind, name)
    try:
        World(scenario, build_layout(scenario), EventLog(), {})
    except InputError:
        return []
    return ["settings: built without --policy DIR, it did not say it needs one (an InputError)"]


def paths(name: str, layout: Layout, dirs: dict[str, str]) -> list[str]:
    """Plans between spread-out pairs of free cells, and around an avoided cell, each checked."""
    distances = DistanceMaps(layout.free)
    cells = layout.free_cells
    pairs = [(cells[i], cells[-1 - i]) for i in range(0, len(cells) // 2, max(1, len(cells) // 16))]
    problems = []
    for start, goal in pairs:
        router = CATALOGUES["routing"].make(name, layout, distances, dirs.get("routing"))
        problems += _path_problems(router, layout, start, goal, frozenset())
        shortest = distances.path(start, goal)
        if shortest and len(shortest) > 2:
            router = CATALOGUES["routing"].make(name, layout, distances, dirs.get("routing"))
            problems += _path_problems(router, layout, start, goal, frozenset([shortest[len(shortest) // 2]]))
    return problems[:5]


def _path_problems(router, layout: Layout, start: Cell, goal: Cell, avoid: frozenset[Cell]) -> list[str]:
    path = router.plan(start, goal, avoid)
    if path is None:
        return []
    what = f"paths: plan({start}, {goal}, avoid={sorted(avoid)})"
    if not path or path[0] != start:
        return [f"{what} does not start at the start"]
    steps = zip(path, path[1:])
    if not all(layout.is_free(c) for c in path) or any(abs(a[0] - b[0]) + abs(a[1] - b[1]) > 1 for a, b in steps):
        return [f"{what} leaves the free cells or jumps"]
    if avoid & set(path[1:]) - {goal}:
        return [f"{what} enters an avoided cell"]
    if path[-1] != goal and not isinstance(router, TimedRouter):
        return [f"{what} does not end at the goal"]
    return []


def slots(scenario: Scenario, layout: Layout, dirs: dict[str, str]) -> list[str]:
    """The slot of put-aways of each SKU class and size from each dock, checked to be reachable with room."""
    world = World(scenario, layout, EventLog(), dirs)
    world.start()
    storage, policy = world.storage, world.slotter
    docks = [c for s in layout.stations_of("inbound") for c in s.cells] or layout.free_cells[:1]
    problems = []
    for origin in docks:
        reach = storage.distances_from(world.distances.to(origin))
        for sku in world.catalogue.ids[:: max(1, len(world.catalogue.ids) // 4)]:
            for qty in (1, 3, max(s.capacity for s in storage.slots)):
                slot = policy.choose(sku, qty, origin)
                if slot is None:
                    continue
                if not (isinstance(slot, int) and 0 <= slot < len(storage.slots)):
                    problems.append(f"slots: choose({sku!r}, {qty}, {origin}) = {slot!r}, not a slot index")
                elif storage.free_space()[slot] < qty or reach[slot] < 0:
                    problems.append(f"slots: choose({sku!r}, {qty}, {origin}) = {slot}: full or unreachable")
    return problems[:5]


def runs(scenario: Scenario, layout: Layout, dirs: dict[str, str]) -> list[str]:
    """A run keeps the log's invariants, moves robots and completes orders; a second run logs the same."""
    first = simulate(scenario, policy_dirs=dirs, progress=False, layout=layout, max_events=MAX_EVENTS)
    problems = [f"run: {p}" for p in check_log(first.frame, layout.free, scenario.robots.battery)]
    k = first.kpis
    if k["travel_cells"] == 0:
        problems.append("run: no robot moved")
    if scenario.orders.mode != "lifelong" and k["orders_completed"] == 0:
        problems.append("run: no order completed")
    again = simulate(scenario, policy_dirs=dirs, progress=False, layout=layout, max_events=MAX_EVENTS)
    if not again.frame.equals(first.frame):
        problems.append("determinism: a second run at the same seed logged other events")
    return problems


def main(argv: list[str] | None = None) -> int:
    """``python -m warehouse_ops.conformance KIND NAME``: print the problems; exit 0 (conforms), 1, or 2 (bad input)."""
    ap = argparse.ArgumentParser(prog="python -m warehouse_ops.conformance", description=__doc__.splitlines()[0])
    ap.add_argument("kind", choices=KINDS)
    ap.add_argument("name", help="the policy's catalogue name")
    ap.add_argument("--scenario", help="scenario file to check on (default: the suite's small floor)")
    ap.add_argument("--policy", metavar="DIR", help="the trained folder a learned policy needs")
    args = ap.parse_args(argv)
    try:
        problems = check(args.kind, args.name, Case(args.scenario, args.policy))
    except InputError as err:
        print(f"conformance: error: {err}", file=sys.stderr)
        return 2
    for p in problems:
        print(p)
    print(f"{args.kind} {args.name}: {'conforms' if not problems else f'{len(problems)} problems'}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
