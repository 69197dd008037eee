"""Batching: how order lines become trips (``orders.batching``), the tote holding ``robots.tote_capacity`` lines.

``line``: one trip per line (a tote of one). ``order``: the lines of one
order together, split into trips of at most the tote by :func:`seed_groups`.
``wave``: lines wait until the next multiple of ``orders.wave_s``; then every
open line is grouped into trips by ``orders.wave_rule`` (``seed``:
:func:`seed_groups`). Only outbound picks are batched: a put-away is a trip
of its own at once. A trip only holds lines bound for one station.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from .tasks import Task, Trip


def seed_groups(tasks: list[Task], capacity: int, access: Callable[[Task], tuple[int, int]],
                distance_to: Callable[[tuple[int, int]], np.ndarray]) -> list[list[Task]]:
    """Nearest-neighbour seed batching of *tasks* (oldest first) into groups of at most *capacity*.

    Each group starts from the oldest line left (its seed) and takes, until it
    is full, the line whose pick cell is nearest (true distance) to any pick
    already in it; the oldest wins ties. Lines bound for different stations
    never share a group.
    """
    groups: list[list[Task]] = []
    by_station: dict[int, list[Task]] = {}
    for task in tasks:
        by_station.setdefault(task.station.id, []).append(task)
    for lines in by_station.values():
        if len(lines) <= capacity:  # one tote takes them all
            groups.append(lines)
            continue
        xs = np.array([access(t)[0] for t in lines])
        ys = np.array([access(t)[1] for t in lines])
        left = np.ones(len(lines), dtype=bool)
        for seed in range(len(lines)):
            if not left[seed]:
                continue
            group, nearest = [], np.full(len(lines), np.inf)
            pick = seed
            while True:
                left[pick] = False
                group.append(lines[pick])
                if len(group) == capacity or not left.any():
                    break
                d = distance_to(access(lines[pick]))[ys, xs].astype(float)
                nearest = np.minimum(nearest, np.where(d < 0, np.inf, d))
                candidates = np.flatnonzero(left)
                pick = int(candidates[np.argmin(nearest[candidates])])
            groups.append(group)
    return groups


class Batcher:
    """Passes trips to *submit* as ``orders.batching`` makes them from the tasks of arriving orders."""

    def __init__(self, world, submit: Callable[[Trip], None]):
        self.world = world
        self.submit = submit
        self.mode = world.config.orders.batching
        self.capacity = world.config.robots.tote_capacity
        self.open: list[Task] = []

    def start(self) -> None:
        """Start the wave process (``wave`` batching only)."""
        if self.mode == "wave":
            self.world.env.process(self._waves())

    def add(self, tasks: list[Task]) -> None:
        """The tasks of one new order: trips now, or (``wave``) at the next wave."""
        if self.mode == "line" or tasks[0].kind != "pick":
            for task in tasks:
                self.submit(Trip([task]))
        elif self.mode == "order":
            self._release(tasks)
        else:
            self.open.extend(tasks)

    def _release(self, tasks: list[Task]) -> None:
        w = self.world
        slots = w.storage.slots
        for group in seed_groups(tasks, self.capacity, lambda t: slots[t.slot].access, w.distances.to):
            self.submit(Trip(group))

    def _waves(self):
        """Process: every ``wave_s``, the open lines go out as trips."""
        env, wave_s = self.world.env, self.world.config.orders.wave_s
        while True:
            yield env.timeout(wave_s)
            tasks, self.open = self.open, []
            if tasks:
                self._release(tasks)
