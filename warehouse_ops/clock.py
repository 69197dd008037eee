"""Robot time in ticks: a tick is one robot move, ``1 / robots.speed`` seconds, counted from t = 0.

Planners that reserve (cell, tick) states and learned policies that decide
once a tick keep their robots on this common grid of ticks.
"""
from __future__ import annotations

import math


def tick_at(now: float, step_s: float) -> int:
    """The first tick at or after *now*; of a duration, the whole ticks it takes (a turn's, a restart's)."""
    return math.ceil(now / step_s - 1e-9)


class Clock:
    """The run's tick grid over its SimPy clock."""

    def __init__(self, env, step_s: float):
        self.env = env
        self.step_s = step_s

    def tick(self) -> int:
        """The first tick at or after now."""
        return tick_at(self.env.now, self.step_s)

    def next_tick(self) -> tuple[int, float]:
        """The first tick at or after now, and the seconds until it (0 on a tick)."""
        tick = tick_at(self.env.now, self.step_s)
        return tick, tick * self.step_s - self.env.now
