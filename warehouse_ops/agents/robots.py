"""The robot process: take a task, travel, pick or put, hand over, go home."""
from __future__ import annotations

import numpy as np
import simpy

from ..energy import CHARGE, Battery, Stranded, call_to_charge, charge_first, recharge, strand, wants_charge
from ..layout import Cell
from ..motion import START_HEADING, Motion, face
from ..sequencing import sequence
from ..tasks import Task, Trip


class Robot:
    """One robot: its name, home cell, inbox of tasks and own random stream."""

    def __init__(self, world, index: int, home: Cell, rng: np.random.Generator):
        self.world = world
        self.name = f"robot-{index}"
        self.home = home
        self.rng = rng
        self.inbox = simpy.Store(world.env)
        self.release_on_leave: tuple[simpy.Store, Cell] | None = None
        self.heading = START_HEADING
        battery = world.config.robots.battery
        self.battery = Battery(battery, world.env) if battery is not None else None

    @property
    def cell(self) -> Cell:
        return self.world.traffic.position[self.name]

    def run(self):
        """Process: serve tasks forever (with a battery: charge when it runs low, stop when it runs flat)."""
        try:
            yield from self.work()
        except Stranded:
            strand(self)

    def work(self):
        """Process: take a task, serve it, again; with a battery, go to charge between tasks when it is due,
        and before a task its charge does not cover (the task goes back to the dispatcher)."""
        w = self.world
        battery = self.battery
        while True:
            if battery is not None and wants_charge(self):
                yield from recharge(self)
                continue
            w.dispatcher.robot_idle(self)
            get = self.inbox.get()
            if battery is not None:
                call_to_charge(self, get)
            yield from self.stand_by(get)
            task = yield get
            if task is CHARGE:  # it idled down to low
                continue
            tasks = self.plan(task)
            if battery is not None:
                if charge_first(self, self.route(task, tasks), loaded_from=1):
                    self.hand_back(task)
                    yield from recharge(self)
                    continue
                battery.busy()
            yield from self.serve(task, tasks)
            if battery is not None:
                battery.idle()

    def stand_by(self, until: simpy.Event):
        """Process: stand idle until *until* fires: parked out of the way, making way for anyone who asks."""
        w = self.world
        while not until.triggered:
            if self.needs_to_park():
                yield from self.travel(self.home, until=until)
                continue
            nudge = w.traffic.park(self.name)
            yield until | nudge
            w.traffic.unpark(self.name)
            if not until.triggered:
                yield from self.step_aside(until=until)

    def needs_to_park(self) -> bool:
        """Idle robots go home (always when they stand on a station, slot access cell or charger)."""
        cell = self.cell
        if cell == self.home:
            return False
        layout = self.world.layout
        return self.world.config.robots.return_home or cell in layout.station_cells \
            or cell in layout.access_cells or cell in layout.chargers

    def serve(self, trip: Trip, tasks: list[Task]):
        """Process: one trip from assignment to hand-over (its *tasks* in order, :meth:`plan`) or to its put-away."""
        w = self.world
        log, env = w.log, w.env
        x, y = self.cell
        for task in tasks:
            log.add(env.now, "task_assigned", self.name, x, y, order=task.order, slot=w.storage.slots[task.slot].id,
                    qty=task.qty, sku=task.sku, kind=task.kind)
        if trip.kind == "pick":
            for task in tasks:
                yield from self.pick(task)
            cell = yield from self.visit_station(trip, w.config.stations.pick_service_s)
            for task in tasks:
                log.add(env.now, "handover", self.name, *cell, order=task.order, qty=task.qty, sku=task.sku)
        else:
            task = tasks[0]
            slot = w.storage.slots[task.slot]
            cell = yield from self.visit_station(trip, w.config.stations.dock_service_s)
            log.add(env.now, "receive", self.name, *cell, order=task.order, qty=task.qty, sku=task.sku)
            yield from self.travel(slot.access)
            yield env.timeout(w.config.robots.drop_s)
            w.storage.drop(task.slot, task.sku, task.qty)
            log.add(env.now, "drop", self.name, *slot.access, order=task.order, slot=slot.id,
                    qty=task.qty, sku=task.sku)
        x, y = self.cell
        for task in tasks:
            log.add(env.now, "task_done", self.name, x, y, order=task.order, kind=task.kind)
            w.task_done(task)

    def plan(self, trip: Trip) -> list[Task]:
        """The trip's tasks in the order it serves them: picks sequenced from here to the station."""
        if len(trip.tasks) == 1:
            return list(trip.tasks)
        w = self.world
        stops = [w.storage.slots[t.slot].access for t in trip.tasks]
        order = sequence(self.cell, stops, trip.station.cells[0], w.distances.distance)
        return [trip.tasks[i] for i in order]

    def route(self, trip: Trip, tasks: list[Task]) -> list[Cell]:
        """The cells *trip* drives through in turn from here (its *tasks* in order): loaded from the second on."""
        w = self.world
        slots = [w.storage.slots[t.slot].access for t in tasks]
        station = trip.station.cells[0]
        return [self.cell, *slots, station] if trip.kind == "pick" else [self.cell, station, *slots]

    def hand_back(self, trip: Trip) -> None:
        """Give *trip* back to the dispatcher unstarted (nothing logged): no longer heading to its station."""
        dispatcher = self.world.dispatcher
        dispatcher.station_served(trip)  # one fewer robot heads there
        dispatcher.submit(trip)

    def pick(self, task: Task):
        """Process: drive to the task's slot and take its units."""
        w = self.world
        slot = w.storage.slots[task.slot]
        yield from self.travel(slot.access)
        yield w.env.timeout(w.config.robots.pick_s)
        w.storage.pick(task.slot, task.sku, task.qty)
        w.log.add(w.env.now, "pick", self.name, *slot.access, order=task.order, slot=slot.id,
                  qty=task.qty, sku=task.sku)

    def visit_station(self, task: Trip, mean_s: float):
        """Process: queue for a cell of the task's station, drive there, be served."""
        w = self.world
        store = w.station_cells[task.station.id]
        get = store.get()
        if not get.triggered:
            x, y = self.cell
            w.log.add(w.env.now, "wait", self.name, x, y, order=task.order)
            queue = w.queue_cells[task.station.id]
            spot = yield queue.get()  # the dispatch cap keeps one free for every robot that waits
            yield from self.travel(spot, until=get)
            while self.cell == spot and not get.triggered:
                # standing in the queue, it makes way for anyone who waits for its cell
                # (a served robot leaving the station, say), then comes back
                nudge = w.traffic.park(self.name)
                yield get | nudge
                w.traffic.unpark(self.name)
                if not get.triggered:
                    yield from self.step_aside(until=get)
                    yield from self.travel(spot, until=get)
            queue.put(spot)
        cell = yield get
        yield from self.travel(cell)
        yield w.env.timeout(w.service_time(mean_s))
        self.release_on_leave = (store, cell)
        w.dispatcher.station_served(task)
        return cell

    def travel(self, goal: Cell, until: simpy.Event | None = None):
        """Process: go to *goal* as the run's router moves robots (:meth:`Router.travel`); stop early if *until* fires."""
        return self.world.router.travel(self, goal, until)

    def left_cell(self) -> None:
        """After the first move off a station cell, hand that cell back to its queue."""
        if self.release_on_leave is not None:
            store, cell = self.release_on_leave
            self.release_on_leave = None
            store.put(cell)

    def break_deadlock(self, wanted: Cell, until: simpy.Event | None) -> bool:
        """If waiting for *wanted* closes a wait-for cycle, log it once; True means back off."""
        w = self.world
        cycle = w.traffic.wait_cycle(self.name, wanted)
        if cycle is None:
            return False
        key = frozenset(cycle)
        now = w.env.now
        if now - w.deadlocks_seen.get(key, -1e18) < 2 * w.config.robots.patience_s:
            return False
        w.deadlocks_seen[key] = now
        x, y = self.cell
        w.log.add(now, "deadlock", self.name, x, y, other=",".join(cycle[1:]), value=float(len(cycle)))
        return True

    def step_aside(self, until: simpy.Event | None, avoid: Cell | None = None):
        """Process: move to a random free neighbour (not *avoid*), or wait a moment."""
        w = self.world
        free = [c for c in w.layout.neighbours(self.cell) if c not in w.traffic.holder and c != avoid]
        if free:
            nb = free[int(self.rng.integers(len(free)))]
            motion = Motion.of(w.config.robots)
            yield from face(self, nb, motion)
            moved = yield from w.traffic.enter(self.name, nb, w.config.robots.patience_s, until)
            if moved:
                self.left_cell()
                yield w.env.timeout(motion.cell_times(1)[0])  # a one-cell run
                return
            if until is not None and until.triggered:
                return
        yield w.env.timeout(w.config.robots.patience_s * float(self.rng.uniform(0.5, 1.5)))
