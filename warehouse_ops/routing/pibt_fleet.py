"""The ``pibt`` fleet: the travelling robots as arrays, and the one process that moves them all once a tick.

Each tick costs one kernel event for the whole fleet (two when robots
arrived on the last one: their processes take their next goal in between),
processed after every other event of its instant (:func:`last_of_instant`),
one call of the compiled :func:`.pibt_core.plan_tick`, and Python work only
for what changes: the goal distances of a robot that moved or got a new goal,
the cell layer's move of each robot that moves (:meth:`Traffic.step`, which
holds the cells and logs the move), a row per turn.
"""
from __future__ import annotations

import numpy as np
import simpy
from simpy.core import NORMAL

from ..distances import cell_table
from ..energy import Stranded
from .pibt_core import START, TURN_CCW, TURN_CW, WAIT, Scratch, plan_tick


LAST = NORMAL + 1
"""The priority of the fleet's wake-ups: after every other event (NORMAL, URGENT) of the same instant."""


def last_of_instant(env: simpy.Environment, delay: float) -> simpy.Event:
    """An event *delay* s from now, processed after every other event of that instant (a timeout of lower priority)."""
    event = simpy.Event(env)
    event._ok, event._value = True, None  # triggered as Timeout triggers itself; scheduled at LAST instead of NORMAL
    env.schedule(event, LAST, delay)
    return event


class Fleet:
    """The state of every robot of a ``pibt`` run (by slot), and the process that decides each tick."""

    def __init__(self, router, world):
        self.router = router
        self.env, self.clock, self.traffic, self.log = world.env, world.clock, world.traffic, world.log
        self.distances = world.distances
        self.safety_stop = world.config.safety.stop
        self.batteries = world.batteries
        layout = world.layout
        self.width, self.height = layout.width, layout.height
        self.table = cell_table(self.width, self.height)
        robots = router.robots
        n = len(robots)
        self.robots = robots
        self.names = [r.name for r in robots]
        self.pos = np.zeros(n, np.int64)
        self.goal = np.zeros(n, np.int64)
        self.heading = np.zeros(n, np.int64)
        self.lastdir = np.full(n, -1, np.int64)
        self.cand = np.full((n, 5), -1, np.int64)
        self.busy = np.zeros(n, np.int64)
        """the tick from which a robot mid-turn or starting up may decide again"""
        self.stuck = np.zeros(n, np.int64)
        self.shake = np.zeros(n, bool)
        self.tie = router.rng.random(n)
        self.prio = self.tie.copy()
        self.rot = router.rng.integers(4, size=n).astype(np.int64)
        self.maps: list = [None] * n
        self.by_goal: dict[int, list] = {}
        """goal cell index -> [its distance map, how many travelling robots use it]"""
        self.stale: set[int] = set()
        self.guarded: set[int] = set()
        """travelling robots whose trip ends early when its *until* fires"""
        self.travelling: set[str] = set()
        self.stopped: set[str] = set()
        self.arrivals: list = []
        self.scratch = Scratch(self.width * self.height, n, layout.free, router.settings.oncoming_cells)

    def start(self, k: int, robot, goal, arrived, until):
        """Robot *k* travels to *goal* from now on; returns its trip."""
        if k in self.router.trips:  # a trip it left without waiting for its end
            self.stop(k)
        x, y = goal
        trip = (y * self.width + x, arrived, until)
        self.router.trips[k] = trip
        self.travelling.add(robot.name)
        if until is not None:
            self.guarded.add(k)
        cx, cy = robot.cell
        self.pos[k], self.goal[k] = cy * self.width + cx, trip[0]
        self.heading[k] = robot.heading // 90 % 4
        self.lastdir[k] = -1
        self.prio[k], self.stuck[k] = self.tie[k], 0
        self.maps[k] = self._map(trip[0], goal)
        self.stale.add(k)
        return trip

    def stop(self, k: int) -> None:
        """Robot *k* travels no more."""
        del self.router.trips[k]
        self.travelling.discard(self.names[k])
        self.guarded.discard(k)
        self.maps[k] = None
        g = int(self.goal[k])
        entry = self.by_goal[g]
        entry[1] -= 1
        if not entry[1]:
            del self.by_goal[g]

    def _map(self, g: int, goal) -> memoryview:
        """The distance map of goal cell *goal* (index *g*), shared by the robots travelling to it."""
        entry = self.by_goal.get(g)
        if entry is None:  # a memoryview's items are ints: fast to read one by one
            entry = self.by_goal[g] = [memoryview(self.distances.to(goal).ravel()), 0]
        entry[1] += 1
        return entry[0]

    def run(self):
        """Process: decide on every tick, after everything else of that instant (trips handed over on the tick
        count); robots that arrived learn it first, and may hand over their next goal before the decision."""
        env, step_s = self.env, self.clock.step_s
        tick, delay = self.clock.next_tick()
        while True:
            yield last_of_instant(env, delay)
            if self.arrivals:
                arrivals, self.arrivals = self.arrivals, []
                for event in arrivals:
                    event.succeed()
                yield last_of_instant(env, 0.0)
            self.tick(tick)
            tick += 1
            delay = max(0.0, tick * step_s - env.now)

    def tick(self, tick: int) -> None:
        """One decision for every travelling robot, then the moves, turns and start-ups it makes."""
        trips = self.router.trips
        for k in [k for k in self.guarded if trips[k][2].triggered]:
            self.stop(k)
        if self.batteries:  # idle drain can empty a battery while its robot stands
            for k in [k for k in trips if self.batteries[self.names[k]].level() <= 0]:
                self._strand(k)
        if not trips:
            return
        idx = np.fromiter(trips, np.int64, len(trips))
        self.prio[idx] += 1
        order = idx[np.argsort(-self.prio[idx], kind="stable")]
        self._gather(trips)
        router, s = self.router, self.scratch
        fixed = self.busy > tick
        n = plan_tick(order, self.pos, self.goal, self.heading, self.lastdir, self.cand, self.rot, fixed,
                      self.shake, self._blocked(), self.width, router.turn_ticks, router.restart_ticks > 0, s)
        failed = self._commit(s.moves[:n].tolist(), s.nxt)
        action = s.action[order]
        turning = order[(action == TURN_CW) | (action == TURN_CCW)]
        if len(turning):
            self._turn(turning, tick)
        self.busy[order[action == START]] = tick + router.restart_ticks
        waits = order[(action == WAIT) & ~fixed[order]]
        if failed:
            waits = np.concatenate([waits, np.array(failed, np.int64)])
        self.stuck[order[action != WAIT]] = 0
        self.stuck[waits] += 1
        over = waits[self.stuck[waits] >= router.settings.stuck_ticks]
        self.prio[over], self.stuck[over] = -self.prio[over], 0  # robots stuck together swap their order
        self.shake[order] = False
        self.shake[over[s.wanted[over] >= 0]] = True  # stuck before an obstacle: step round it next tick
        self._wanted(order[s.wanted[order] >= 0])

    def _gather(self, trips) -> None:
        """The goal distances of the candidate cells of each robot that moved or got a new goal."""
        w, h, pos, maps = self.width, self.height, self.pos, self.maps
        ks = [k for k in self.stale if k in trips]
        self.stale.clear()
        if not ks:
            return
        rows = []
        for k in ks:
            p, dm = int(pos[k]), maps[k]
            x, y = p % w, p // w
            rows.append((dm[p - w] if y else -1, dm[p + 1] if x < w - 1 else -1,
                         dm[p + w] if y < h - 1 else -1, dm[p - 1] if x else -1, dm[p]))
        self.cand[ks] = rows

    def _blocked(self) -> np.ndarray:
        """Cells no travelling robot may enter: held by other agents, or (with safety stops) near a human."""
        w, travelling = self.width, self.travelling
        cells = [y * w + x for (x, y), a in self.traffic.holder.items() if a not in travelling]
        if self.safety_stop:
            cells += [y * w + x for x, y in self.traffic.guarded() if 0 <= x < w and 0 <= y < self.height]
        return np.array(cells, np.int64)

    def _commit(self, movers: list[int], nxt: np.ndarray) -> list[int]:
        """Move each robot of *movers* (in order) through the cell layer; the ones that could not move."""
        step, table, names, robots = self.traffic.step, self.table, self.names, self.robots
        pos, goal, lastdir, trips, stale = self.pos, self.goal, self.lastdir, self.router.trips, self.stale
        free_turns = self.router.turn_ticks == 0
        failed = []
        for k in movers:
            c = int(nxt[k])
            try:
                moved = step(names[k], table[c])
            except Stranded:  # the battery ran flat on entering the cell
                pos[k] = c
                self._strand(k)
                continue
            if not moved:  # an agent was granted the cell this instant
                lastdir[k] = -1
                failed.append(k)
                continue
            pos[k] = c
            stale.add(k)
            robot = robots[k]
            if free_turns:
                self.heading[k] = lastdir[k]
                robot.heading = int(lastdir[k]) * 90
            if robot.release_on_leave is not None:
                robot.left_cell()
            if c == goal[k]:
                self.arrivals.append(trips[k][1])
                self.stop(k)
        return failed

    def _strand(self, k: int) -> None:
        """Robot *k*'s battery is flat: its trip ends in :class:`Stranded` (its process strands it)."""
        arrived = self.router.trips[k][1]
        self.stop(k)
        arrived.fail(Stranded())

    def _turn(self, turning: np.ndarray, tick: int) -> None:
        """Each robot of *turning* starts a quarter turn now, logged as the simulator logs turns."""
        now, log, action, table = self.env.now, self.log, self.scratch.action, self.table
        for k in turning.tolist():
            h = (self.heading[k] + (1 if action[k] == TURN_CW else -1)) % 4
            self.heading[k] = h
            self.robots[k].heading = int(h) * 90
            x, y = table[self.pos[k]]
            log.add(now, "turn", self.names[k], x, y, value=float(h * 90))
        self.busy[turning] = tick + self.router.turn_ticks

    def _wanted(self, blocked_first: np.ndarray) -> None:
        """Robots whose best cell is held by an agent not travelling, or near a human: nudge or log a safety stop."""
        traffic, table, wanted = self.traffic, self.table, self.scratch.wanted
        stopped = set()
        for k in blocked_first.tolist():
            cell = table[wanted[k]]
            holder = traffic.holder.get(cell)
            if holder is not None:
                traffic.nudge(holder)
                continue
            name = self.names[k]
            stopped.add(name)
            if name not in self.stopped:
                x, y = table[self.pos[k]]
                self.log.add(self.env.now, "safety_stop", name, x, y, other=traffic.nearest_human(cell))
        self.stopped = stopped

