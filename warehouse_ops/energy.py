"""The energy model (``robots.battery``): batteries that drain as robots move and idle, and chargers they queue for.

A robot starts full (``capacity``). Each cell it enters costs ``per_cell``,
or ``per_cell_loaded`` while it carries units (from a ``pick`` or ``receive``
to the ``handover`` or ``drop`` that empties it); each second without a task
and off a charger costs ``idle_per_s``. At or below ``low`` (checked after
each task, and by an alarm while it idles), before a task its charge does
not cover (:func:`charge_first`: the task is handed back), or with ``robots.charging:
opportunistic`` also when it becomes idle below ``high`` within
``near_cells`` of a free charger, it leaves the dispatcher's idle robots and
goes to charge: it takes the nearest free charger, or (all taken) stands by
for the first to come free, drives there through the run's router, charges
``charge_per_s`` up to ``high`` and goes back to work. A robot whose charge
reaches 0 logs ``battery_empty`` and stops where it stands, holding its cell
(its task, if it had one, is lost with it). The log carries all of it, so
:mod:`.energy_check` recomputes every charge from the log alone.

Moves are metered by :class:`MeteredTraffic` (the cell layer with one hook
per move) and loads by :class:`LoadWatch` (the robots' own log rows): both
exist only in runs with batteries, so a run without them is untouched.
"""
from __future__ import annotations

import math

import simpy

from .traffic import Traffic

LOADS = {"pick": 1, "receive": 1, "handover": -1, "drop": -1}
"""Events that load (+) or unload (-) a robot by their ``qty``."""
CHARGE = "charge"
"""What an idle robot's inbox gets instead of a task when idling takes its battery down to ``low``."""


def first_of(env: simpy.Environment, *events: simpy.Event | None) -> simpy.Event:
    """A plain event that fires when the first of *events* (None: left out) is processed.

    Not a SimPy Condition: a condition inside another one (``until | nudge``
    as a robot stands by) loses its callbacks when the outer one fires first,
    and would never fire after that.
    """
    first = env.event()

    def fire(_event) -> None:
        if not first.triggered:
            first.succeed()
    for event in events:
        if event is None:
            continue
        if event.callbacks is None:  # processed already
            fire(event)
        else:
            event.callbacks.append(fire)
    return first


class Stranded(Exception):
    """A robot's battery ran flat: it stops where it stands, out of the run."""


class Battery:
    """One robot's charge: drained per cell (more when loaded) and per idle second, filled at a charger."""

    def __init__(self, config, env: simpy.Environment):
        self.config = config
        self.env = env
        self.energy = config.capacity
        """energy at ``since`` (moves since then already taken off)"""
        self.since: float | None = env.now
        """when it last became idle (draining ``idle_per_s``), None on a task or a charger"""
        self.carried = 0
        self.per_cell, self.per_cell_loaded = config.per_cell, config.loaded
        self.plugged: float | None = None
        """when it went on the charger it is on (None: on none)"""

    def level(self) -> float:
        """Energy now (on a charger: what it has put in so far, too)."""
        if self.since is None:
            if self.plugged is not None:
                full = max(self.config.high * self.config.capacity, self.energy)
                return min(full, self.energy + self.config.charge_per_s * (self.env.now - self.plugged))
            return self.energy
        return self.energy - self.config.idle_per_s * (self.env.now - self.since)

    def soc(self) -> float:
        """State of charge now, a share of capacity."""
        return self.level() / self.config.capacity

    def moved(self) -> None:
        """A cell entered: its cost; :class:`Stranded` when that empties the battery."""
        self.energy -= self.per_cell_loaded if self.carried > 0 else self.per_cell
        if (self.energy if self.since is None else self.level()) <= 0:  # on a task (the hot path): no idle drain
            raise Stranded

    def busy(self) -> None:
        """On a task (or a charger): no idle drain."""
        self.energy, self.since = self.level(), None

    def idle(self) -> None:
        """Without a task, off a charger: idle drain from now."""
        self.energy, self.since = self.level(), self.env.now

    def due(self) -> bool:
        """At or below ``low``: time to charge."""
        return self.soc() <= self.config.low

    def to_high_s(self) -> float:
        """Seconds on a charger from now up to ``high`` (0 at or above it)."""
        return max(0.0, self.config.high * self.config.capacity - self.level()) / self.config.charge_per_s

    def seconds_to(self, share: float) -> float:
        """Idle seconds until the charge is down to *share* of capacity (inf without idle drain)."""
        rate = self.config.idle_per_s
        if rate <= 0:
            return math.inf
        return max(0.0, (self.level() - share * self.config.capacity) / rate)

    def alarm(self, share: float) -> simpy.Event | None:
        """An event at the time idling takes the charge down to *share* (None if it never does)."""
        seconds = self.seconds_to(share)
        return None if math.isinf(seconds) else self.env.timeout(seconds)


class MeteredTraffic(Traffic):
    """The cell layer that charges each robot's battery for every cell it enters."""

    def __init__(self, *args, batteries: dict[str, Battery], **kwargs):
        super().__init__(*args, **kwargs)
        self.batteries = batteries

    def _move(self, agent, cell) -> None:
        Traffic._move(self, agent, cell)  # not super(): this runs once per move
        battery = self.batteries.get(agent)
        if battery is not None:
            battery.moved()


class LoadWatch:
    """The event log as the robots see it: a robot's battery learns what it carries from the rows it logs."""

    def __init__(self, log, batteries: dict[str, Battery]):
        self.log = log
        self.batteries = batteries
        self.move = log.move  # the hot path (a row per step) skips __getattr__

    def add(self, t, event, agent=None, x=None, y=None, order=None, slot=None, qty=None, sku=None, kind=None,
            other=None, value=None, role=None) -> None:
        """As :meth:`EventLog.add`; a load or unload moves the logging robot's ``carried``."""
        sign = LOADS.get(event)
        if sign is not None and agent in self.batteries:
            self.batteries[agent].carried += sign * (qty or 0)
        self.log.add(t, event, agent, x, y, order, slot, qty, sku, kind, other, value, role)

    def __getattr__(self, name):
        return getattr(self.log, name)


class Chargers:
    """The run's chargers: one robot each (a capacity-1 SimPy Resource per charger cell); the others queue."""

    def __init__(self, world):
        self.world = world
        self.cells = world.layout.chargers
        self.slots = [simpy.Resource(world.env, 1) for _ in self.cells]
        for x, y in self.cells:
            world.log.add(0.0, "charger", None, x, y)

    def by_distance(self, cell) -> list[tuple[int, int]]:
        """(true path length, charger index) of the chargers reachable from *cell*, nearest first (ties: index)."""
        dist = [int(self.world.distances.to(c)[cell[1], cell[0]]) for c in self.cells]
        return sorted((d, i) for i, d in enumerate(dist) if d >= 0)

    def free_near(self, cell, cells: int) -> bool:
        """Whether a free charger is at most *cells* away from *cell*."""
        return any(self._free(i) for d, i in self.by_distance(cell) if d <= cells)

    def _free(self, i: int) -> bool:
        slot = self.slots[i]
        return slot.count == 0 and not slot.queue

    def request(self, cell) -> tuple[list[int], list]:
        """Ask for the nearest free charger from *cell*, or (all taken) for every reachable one: (indices, requests).

        A request for a free charger is granted at once; of several, the
        first granted is the charger to take (:meth:`granted`).
        """
        order = [i for _, i in self.by_distance(cell)]
        free = [i for i in order if self._free(i)]
        order = free[:1] or order
        return order, [self.slots[i].request() for i in order]

    def granted(self, order: list[int], reqs: list) -> tuple[int, object] | None:
        """The first granted of :meth:`request`'s requests as (index, request), the others withdrawn; None: none yet."""
        chosen = next((k for k, req in enumerate(reqs) if req.triggered), None)
        if chosen is None:
            return None
        self.withdraw(order, reqs, chosen)
        return order[chosen], reqs[chosen]

    def acquire(self, robot):
        """Process: the nearest free charger, else the first of all to come free (standing by meanwhile).

        Returns (index, request); :class:`Stranded` if the idle drain empties
        the battery before one comes free.
        """
        order, reqs = self.request(robot.cell)
        if len(reqs) == 1 and reqs[0].triggered:  # a free one
            yield reqs[0]
            return order[0], reqs[0]
        env = self.world.env
        try:  # it may run flat on its way out of the way, too
            yield from robot.stand_by(first_of(env, *reqs, robot.battery.alarm(0.0)))
        except Stranded:
            self.withdraw(order, reqs, None)
            raise
        got = self.granted(order, reqs)
        if got is None:
            self.withdraw(order, reqs, None)
            raise Stranded
        return got

    def withdraw(self, order: list[int], reqs: list, keep: int | None) -> None:
        """Withdraw every request but *keep*: release those already granted, cancel the others."""
        for k, req in enumerate(reqs):
            if k != keep:
                if req.triggered:
                    self.slots[order[k]].release(req)
                else:
                    req.cancel()


def call_to_charge(robot, get: simpy.Event) -> None:
    """When idling takes *robot* down to ``low`` before *get* brings a task: off the idle robots, and CHARGE instead.

    The call comes through the inbox, as a task would, so a robot standing by
    wakes for it exactly as for a task.
    """
    alarm = robot.battery.alarm(robot.battery.config.low)
    if alarm is None:
        return

    def ring(_event) -> None:
        if not get.triggered:
            robot.world.dispatcher.withdraw(robot)
            robot.inbox.put(CHARGE)
    alarm.callbacks.append(ring)


def wants_charge(robot) -> bool:
    """At or below ``low``; or (opportunistic) below ``high`` with a free charger near."""
    w = robot.world
    battery = robot.battery
    cfg = battery.config
    if battery.due():
        return True
    return w.config.robots.charging == "opportunistic" and battery.soc() < cfg.high and \
        w.chargers.free_near(robot.cell, cfg.near_cells)


def charge_first(robot, route: list, loaded_from: int) -> bool:
    """Whether *robot* goes to charge before a task that drives *route* (its cells in turn, the robot's first).

    The task's need: each leg's true (BFS) length at ``per_cell``, from leg
    *loaded_from* on at ``per_cell_loaded``, then the way from its last cell
    to the nearest charger empty and idle (``idle_per_s`` at top speed), all
    times ``task_margin`` (for waits, detours and replans). It charges first
    when its charge falls short and a charge to ``high`` would cover it (a
    battery too small for the task serves it all the same).
    """
    w = robot.world
    cfg = robot.battery.config
    if cfg.task_margin == 0:
        return False
    distance = w.distances.distance
    cells = [max(0, distance(a, b)) for a, b in zip(route, route[1:])]
    need = sum(n * (cfg.loaded if k >= loaded_from else cfg.per_cell) for k, n in enumerate(cells))
    near = w.chargers.by_distance(route[-1])
    if near:
        need += near[0][0] * (cfg.per_cell + cfg.idle_per_s / w.config.robots.speed)
    return robot.battery.level() < cfg.task_margin * need <= cfg.high * cfg.capacity


def recharge(robot):
    """Process: get a charger, drive there, charge to ``high``, leave it; logs each step with the state of charge."""
    w = robot.world
    log, env, battery = w.log, w.env, robot.battery
    if battery.level() <= 0:
        raise Stranded
    log.add(env.now, "charge_request", robot.name, *robot.cell, value=battery.soc())
    i, req = yield from w.chargers.acquire(robot)
    log.add(env.now, "charge_assigned", robot.name, *robot.cell, value=battery.soc())
    cell = w.chargers.cells[i]
    try:
        yield from robot.travel(cell)
        yield env.timeout(start_charge(battery, log, robot.name, cell))
        end_charge(battery, log, robot.name, cell)
    finally:
        w.chargers.slots[i].release(req)


def start_charge(battery: Battery, log, agent: str, cell) -> float:
    """*agent* is on the charger at *cell*: no idle drain, ``charge_start`` logged; the seconds it charges (to ``high``)."""
    battery.busy()
    log.add(battery.env.now, "charge_start", agent, *cell, value=battery.soc())
    seconds = battery.to_high_s()
    battery.plugged = battery.env.now
    return seconds


def end_charge(battery: Battery, log, agent: str, cell) -> None:
    """:func:`start_charge`'s seconds later: at ``high`` (or above, if it came so), ``charge_end`` logged, idle again."""
    battery.energy, battery.plugged = max(battery.config.high * battery.config.capacity, battery.energy), None
    log.add(battery.env.now, "charge_end", agent, *cell, value=battery.soc())
    battery.idle()


def strand(robot) -> None:
    """*robot* ran flat: log ``battery_empty``; it holds its cell, out of the dispatcher's (and a planner's) reach."""
    w = robot.world
    w.dispatcher.withdraw(robot)
    if robot.release_on_leave is not None and robot.release_on_leave[1] != robot.cell:
        robot.left_cell()  # it ran flat on its first move off a station cell: that cell goes back
    x, y = robot.cell
    w.log.add(w.env.now, "battery_empty", robot.name, x, y, value=robot.battery.soc())
    hold = getattr(w.router, "hold", None)  # reservation planners: it rests there for good
    if hold is not None:
        hold(robot.name, robot.cell, w.clock.tick())
