"""Robot motion: a heading, turns on the spot, and the speed profile of a straight run.

A robot faces north (0 degrees, towards decreasing y) when it is placed;
east is 90 (increasing x), south 180, west 270. Before it moves into a cell
in another direction it turns on the spot, ``robots.turn_s`` per 90 degrees
(a U-turn is two turns, clockwise), logging one ``turn`` per 90 degrees as
it starts. With ``robots.accel`` a straight run starts from rest,
accelerates to ``robots.speed`` and brakes to stand at the run's end (a turn
or the goal): the trapezoidal profile, triangular when the run is too short
to reach full speed. The cells are still taken one by one as today: the
move into a run's k-th cell comes when the robot has covered k - 1 cells.
"""
from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple


HEADINGS = {(0, -1): 0, (1, 0): 90, (0, 1): 180, (-1, 0): 270}
"""Degrees of the heading of a one-cell step (dx, dy)."""
START_HEADING = 0
"""Robots face north when they are placed."""


class Motion(NamedTuple):
    """The motion keys of the ``robots`` section."""
    turn_s: float
    accel: float | None
    speed: float

    @classmethod
    def of(cls, robots) -> Motion:
        """The motion of a scenario's ``robots`` section."""
        return cls(robots.turn_s, robots.accel, robots.speed)

    @property
    def restart_s(self) -> float:
        """Seconds a run from rest takes beyond its cells at top speed: ``speed / accel`` (0 at instant speed)."""
        return 0.0 if self.accel is None else self.speed / self.accel

    @property
    def plain(self) -> bool:
        """Free turns and instant speed: today's timing."""
        return self.turn_s == 0 and self.accel is None

    def cell_times(self, n: int) -> tuple[float, ...]:
        """Seconds spent on each cell of a straight run of *n* cells from rest to rest."""
        return run_cell_times(n, self.speed, self.accel)


def covered_at(d: float, n: int, speed: float, accel: float) -> float:
    """Seconds from rest until *d* of a run of *n* cells are covered (the run ends at rest)."""
    reach = speed * speed / (2 * accel)  # cells to full speed
    if n >= 2 * reach:  # trapezoid
        total = n / speed + speed / accel
        if d <= reach:
            return math.sqrt(2 * d / accel)
        if d <= n - reach:
            return speed / accel + (d - reach) / speed
    else:  # triangle: brakes before reaching full speed
        total = 2 * math.sqrt(n / accel)
        if d <= n / 2:
            return math.sqrt(2 * d / accel)
    return total - math.sqrt(2 * (n - d) / accel)


@lru_cache(maxsize=4096)
def run_cell_times(n: int, speed: float, accel: float | None) -> tuple[float, ...]:
    """Seconds on each cell of a straight run of *n* cells (``1 / speed`` each without *accel*)."""
    if accel is None:
        return (1.0 / speed,) * n
    at = [covered_at(d, n, speed, accel) for d in range(n + 1)]
    return tuple(b - a for a, b in zip(at, at[1:]))


def straight_run(path: list, i: int) -> int:
    """How many cells of *path* from ``path[i]`` on continue straight in the direction of ``path[i-1] -> path[i]``."""
    (x0, y0), (x1, y1) = path[i - 1], path[i]
    dx, dy = x1 - x0, y1 - y0
    n = 1
    while i + n < len(path):
        (xa, ya), (xb, yb) = path[i + n - 1], path[i + n]
        if (xb - xa, yb - ya) != (dx, dy):
            break
        n += 1
    return n


def face(robot, cell, motion: Motion):
    """Process: turn *robot* on the spot towards the adjacent *cell*, 90 degrees at a time, logging each ``turn``."""
    (x, y) = robot.cell
    heading = HEADINGS[(cell[0] - x, cell[1] - y)]
    quarters = (heading - robot.heading) // 90 % 4
    if quarters == 0:
        return
    if motion.turn_s == 0:  # turning is free: not logged
        robot.heading = heading
        return
    w = robot.world
    step = -90 if quarters == 3 else 90
    for _ in range(2 if quarters == 2 else 1):
        robot.heading = (robot.heading + step) % 360
        w.log.add(w.env.now, "turn", robot.name, x, y, value=float(robot.heading))
        yield w.env.timeout(motion.turn_s)
