"""Task assignment: pending tasks meet idle robots.

``nearest`` (default): the oldest pending task goes to the idle robot with
the shortest true path to the task's first stop (its slot for a pick, its
dock for a put-away); ties go to the robot idle longest. ``fifo``: the oldest
task goes to the robot idle longest. Assignment runs whenever a task arrives
or a robot becomes idle.

Robots heading to one station are capped (a CONWIP limit) at its hand-over
cells plus its queue cells, at most ``robots.station_wip`` per hand-over
cell: a task whose station is at its cap waits and younger tasks for other
stations go first. Without the cap, a backlog sends every robot to the
stations at once and the crowd blocks their exits.
"""
from __future__ import annotations

import numpy as np

from .tasks import Task


class Dispatcher:
    """Pairs pending tasks with idle robots by a named rule."""

    def __init__(self, world, rule: str = "nearest"):
        self.world = world
        self.rule = rule
        self.pending: list[Task] = []
        self.idle: dict[str, object] = {}
        self.cap = {s.id: s.capacity + len(world.queue_cells[s.id].items) for s in world.layout.stations}
        self.heading = {s.id: 0 for s in world.layout.stations}

    def submit(self, task: Task) -> None:
        """A new task waits for a robot."""
        self.pending.append(task)
        self._assign()

    def robot_idle(self, robot) -> None:
        """A robot is ready for work."""
        self.idle[robot.name] = robot
        self._assign()

    def first_stop(self, task: Task):
        """The cell a robot drives to first for *task*."""
        if task.kind == "pick":
            return self.world.storage.slots[task.slot].access
        return task.station.cells[0]

    def station_served(self, task: Task) -> None:
        """A robot finished its visit to *task*'s station: one more may head there."""
        self.heading[task.station.id] -= 1
        self._assign()

    def _next_task(self) -> Task | None:
        """The oldest pending task whose station is below its cap."""
        for k, task in enumerate(self.pending):
            sid = task.station.id
            if self.heading[sid] < self.cap[sid]:
                return self.pending.pop(k)
        return None

    def _assign(self) -> None:
        while self.pending and self.idle:
            task = self._next_task()
            if task is None:
                return
            self.heading[task.station.id] += 1
            robots = list(self.idle.values())
            robot = robots[0]
            if self.rule == "nearest" and len(robots) > 1:
                dmap = self.world.distances.to(self.first_stop(task))
                position = self.world.traffic.position
                cells = [position[r.name] for r in robots]
                dist = dmap[[y for _, y in cells], [x for x, _ in cells]].astype(np.int64)
                # nearest first, unreachable last; argmin takes the first (idle longest) on ties
                robot = robots[int(np.argmin(np.where(dist < 0, np.iinfo(np.int64).max, dist)))]
            del self.idle[robot.name]
            robot.inbox.put(task)
