"""The human process: random walkers or pickers, each in its area, never pushing into a taken cell.

An *area* is where a group of humans is placed and walks: the whole floor, or
one ``humans.zones`` rectangle (the largest connected piece of its free,
non-station cells, so paths never leave it).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..distances import DistanceMaps, components
from ..errors import InputError
from ..layout import Cell, Layout


@dataclass
class Area:
    """Where some humans stand and walk, and where pickers pick and hand over."""
    key: str
    """scenario key the area comes from (for messages)"""
    count: int
    """humans placed in it"""
    cells: list[Cell]
    """cells humans are placed on and random walkers aim for"""
    distances: DistanceMaps
    """shortest paths over the cells humans may cross"""
    picks: list[Cell]
    """slot access cells (pick locations)"""
    queues: list[list[Cell]]
    """per outbound station: free non-station cells next to it"""


def _picker_targets(layout: Layout, inside) -> tuple[list[Cell], list[list[Cell]]]:
    """Pick locations and, per outbound station, the cells next to it, kept where *inside(cell)*."""
    stations = layout.station_cells
    picks = sorted({s.access for s in layout.slots if s.access not in stations and inside(s.access)},
                   key=lambda c: (c[1], c[0]))
    queues = []
    for station in layout.stations_of("outbound"):
        near = {nb for c in station.cells for nb in layout.neighbours(c) if nb not in stations and inside(nb)}
        if near:
            queues.append(sorted(near, key=lambda c: (c[1], c[0])))
    return picks, queues


def floor_area(layout: Layout, distances: DistanceMaps, count: int) -> Area:
    """The whole floor: walkways if any, else free non-station cells, reachable from the first station."""
    walk = list(layout.walkways) or [c for c in layout.free_cells if c not in layout.station_cells]
    dmap = distances.to(layout.stations[0].cells[0])
    walk = [c for c in walk if dmap[c[1], c[0]] >= 0]
    picks, queues = _picker_targets(layout, lambda c: dmap[c[1], c[0]] >= 0)
    return Area("humans", count, walk, distances, picks, queues)


def zone_area(layout: Layout, distances: DistanceMaps, zone, key: str, source: str) -> Area:
    """One zone rectangle: the largest connected piece of its free non-station cells (walkways if any)."""
    if zone.x1 >= layout.width or zone.y1 >= layout.height:
        raise InputError(f"{source}: key {key}: the rectangle x {zone.x0}..{zone.x1}, y {zone.y0}..{zone.y1} "
                         f"reaches outside the {layout.width}x{layout.height} grid "
                         f"(x 0..{layout.width - 1}, y 0..{layout.height - 1})")
    mask = np.zeros_like(layout.free)
    mask[zone.y0:zone.y1 + 1, zone.x0:zone.x1 + 1] = layout.free[zone.y0:zone.y1 + 1, zone.x0:zone.x1 + 1]
    for x, y in layout.station_cells:
        mask[y, x] = False
    if layout.stations:
        mask &= distances.to(layout.stations[0].cells[0]) >= 0
    walkways = set(layout.walkways)
    label = components(mask)
    pieces: list[list[Cell]] = [[] for _ in range(int(label.max()))]
    for x, y in layout.free_cells:  # row-major, so each piece's cells are in row-major order
        if label[y, x]:
            pieces[label[y, x] - 1].append((x, y))
    walks = [[c for c in p if c in walkways] if walkways else p for p in pieces]
    if not any(walks):
        raise InputError(f"{source}: key {key}: no free cell for humans inside the rectangle "
                         f"x {zone.x0}..{zone.x1}, y {zone.y0}..{zone.y1}")
    best = max(range(len(walks)), key=lambda k: (len(walks[k]), -k))
    piece = set(pieces[best])
    free = np.zeros_like(mask)
    for x, y in piece:
        free[y, x] = True
    picks, queues = _picker_targets(layout, piece.__contains__)
    return Area(key, zone.count, walks[best], DistanceMaps(free), picks, queues)


def human_areas(layout: Layout, distances: DistanceMaps, cfg, source: str) -> list[Area]:
    """The areas of ``humans``: one per zone, else the whole floor; pickers' targets checked."""
    if cfg.zones:
        areas = [zone_area(layout, distances, z, f"humans.zones.{i}", source) for i, z in enumerate(cfg.zones)]
    else:
        areas = [floor_area(layout, distances, cfg.count)]
    if cfg.model == "picker":
        for a in areas:
            if a.count and not (a.picks and a.queues):
                where = "inside the rectangle" if cfg.zones else "on the floor"
                raise InputError(f"{source}: key {a.key if cfg.zones else 'humans.model'}: a picker needs a slot "
                                 f"access cell and a free cell next to an outbound station {where} "
                                 f"(found {len(a.picks)} and {sum(map(len, a.queues))})")
    return areas


class Human:
    """A person on foot: an obstacle that robots wait for, and who waits for robots."""

    def __init__(self, world, index: int, area: Area, waypoints: list[Cell], rng: np.random.Generator):
        self.world = world
        self.name = f"human-{index}"
        self.area = area
        self.waypoints = waypoints
        self.rng = rng

    def run(self):
        """Process: the walk of the configured model."""
        return self.pick_rounds() if self.world.config.humans.model == "picker" else self.wander()

    def wander(self):
        """Process: walk to a waypoint, pause, repeat; re-choose after waiting out the patience."""
        w = self.world
        cfg = w.config.humans
        step_s = 1.0 / cfg.speed
        while True:
            goal = self.waypoints[int(self.rng.integers(len(self.waypoints)))]
            path = self.area.distances.path(w.traffic.position[self.name], goal) or []
            for nxt in path[1:]:
                moved = w.traffic.step(self.name, nxt) or (yield from w.traffic.enter(self.name, nxt, cfg.patience_s))
                if not moved:
                    break
                yield w.env.timeout(step_s)
            yield w.env.timeout(self.pause(cfg.pause_s, step_s))

    def pick_rounds(self):
        """Process: walk to a pick location, pause pick_s, walk next to a station, pause pause_s, repeat."""
        cfg = self.world.config.humans
        step_s = 1.0 / cfg.speed
        while True:
            yield from self.walk_to(self.pick_location, step_s)
            yield self.world.env.timeout(self.pause(cfg.pick_s, step_s))
            yield from self.walk_to(self.station_spot, step_s)
            yield self.world.env.timeout(self.pause(cfg.pause_s, step_s))

    def pick_location(self) -> Cell:
        """A random slot access cell of the area."""
        return self.area.picks[int(self.rng.integers(len(self.area.picks)))]

    def station_spot(self) -> Cell:
        """A random free cell next to a random outbound station."""
        cells = self.area.queues[int(self.rng.integers(len(self.area.queues)))]
        return cells[int(self.rng.integers(len(cells)))]

    def walk_to(self, choose, step_s: float):
        """Process: walk to a target drawn by *choose*; after a blocked move, draw a new one of that kind."""
        w = self.world
        patience = w.config.humans.patience_s
        goal = choose()
        while w.traffic.position[self.name] != goal:
            path = self.area.distances.path(w.traffic.position[self.name], goal)
            if path is None:  # cannot happen inside one area; a guard against a busy loop
                yield w.env.timeout(step_s)
            else:
                for nxt in path[1:]:
                    moved = w.traffic.step(self.name, nxt) or (yield from w.traffic.enter(self.name, nxt, patience))
                    if not moved:
                        break
                    yield w.env.timeout(step_s)
                else:
                    return
            goal = choose()

    def pause(self, bounds: tuple[float, float], step_s: float) -> float:
        """A uniform pause within *bounds* (one step when both are 0)."""
        lo, hi = bounds
        return float(self.rng.uniform(lo, hi)) if hi > 0 else step_s
