"""The human process: walk between random waypoints, pause, never push into a taken cell."""
from __future__ import annotations

import numpy as np

from ..layout import Cell


class Human:
    """A person on foot: an obstacle that robots wait for, and who waits for robots."""

    def __init__(self, world, index: int, waypoints: list[Cell], rng: np.random.Generator):
        self.world = world
        self.name = f"human-{index}"
        self.waypoints = waypoints
        self.rng = rng

    def run(self):
        """Process: walk to a waypoint, pause, repeat; re-choose after waiting out the patience."""
        w = self.world
        cfg = w.config.humans
        step_s = 1.0 / cfg.speed
        while True:
            goal = self.waypoints[int(self.rng.integers(len(self.waypoints)))]
            path = w.distances.path(w.traffic.position[self.name], goal) or []
            for nxt in path[1:]:
                moved = yield from w.traffic.enter(self.name, nxt, cfg.patience_s)
                if not moved:
                    break
                yield w.env.timeout(step_s)
            lo, hi = cfg.pause_s
            yield w.env.timeout(float(self.rng.uniform(lo, hi)) if hi > 0 else step_s)
