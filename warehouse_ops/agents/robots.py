"""The robot process: take a task, travel, pick or put, hand over, go home."""
from __future__ import annotations

import numpy as np
import simpy

from ..layout import Cell
from ..routing.reserve import tick_of
from ..tasks import Task


class Robot:
    """One robot: its name, home cell, inbox of tasks and own random stream."""

    def __init__(self, world, index: int, home: Cell, rng: np.random.Generator):
        self.world = world
        self.name = f"robot-{index}"
        self.home = home
        self.rng = rng
        self.inbox = simpy.Store(world.env)
        self.release_on_leave: tuple[simpy.Store, Cell] | None = None

    @property
    def cell(self) -> Cell:
        return self.world.traffic.position[self.name]

    def run(self):
        """Process: serve tasks forever."""
        w = self.world
        while True:
            w.dispatcher.robot_idle(self)
            get = self.inbox.get()
            while not get.triggered:
                if self.needs_to_park():
                    yield from self.travel(self.home, until=get)
                    continue
                nudge = w.traffic.park(self.name)
                yield get | nudge
                w.traffic.unpark(self.name)
                if not get.triggered:
                    yield from self.step_aside(until=get)
            task = yield get
            yield from self.serve(task)

    def needs_to_park(self) -> bool:
        """Idle robots go home (always when they stand on a station or slot access cell)."""
        cell = self.cell
        if cell == self.home:
            return False
        return self.world.config.robots.return_home or cell in self.world.layout.station_cells \
            or cell in self.world.layout.access_cells

    def serve(self, task: Task):
        """Process: one task from assignment to hand-over."""
        w = self.world
        log, env = w.log, w.env
        slot = w.storage.slots[task.slot]
        x, y = self.cell
        log.add(env.now, "task_assigned", self.name, x, y, order=task.order, slot=slot.id,
                qty=task.qty, sku=task.sku, kind=task.kind)
        if task.kind == "pick":
            yield from self.travel(slot.access)
            yield env.timeout(w.config.robots.pick_s)
            w.storage.pick(task.slot, task.sku, task.qty)
            log.add(env.now, "pick", self.name, *slot.access, order=task.order, slot=slot.id,
                    qty=task.qty, sku=task.sku)
            cell = yield from self.visit_station(task, w.config.stations.pick_service_s)
            log.add(env.now, "handover", self.name, *cell, order=task.order, qty=task.qty, sku=task.sku)
        else:
            cell = yield from self.visit_station(task, w.config.stations.dock_service_s)
            log.add(env.now, "receive", self.name, *cell, order=task.order, qty=task.qty, sku=task.sku)
            yield from self.travel(slot.access)
            yield env.timeout(w.config.robots.drop_s)
            w.storage.drop(task.slot, task.sku, task.qty)
            log.add(env.now, "drop", self.name, *slot.access, order=task.order, slot=slot.id,
                    qty=task.qty, sku=task.sku)
        x, y = self.cell
        log.add(env.now, "task_done", self.name, x, y, order=task.order, kind=task.kind)
        w.task_done(task)

    def visit_station(self, task: Task, mean_s: float):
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
        """Process: go to *goal* by the run's routing policy; stop early if *until* fires.

        Returns the driving process itself rather than delegating to it, so
        each move resumes one generator fewer.
        """
        router = self.world.router
        if getattr(router, "timed", False):
            return self.follow_plans(goal, until)
        if getattr(router, "stepwise", False):
            return self.follow_policy(goal, until)
        return self.drive(goal, router.plan, until)

    def drive(self, goal: Cell, plan, until: simpy.Event | None = None):
        """Process: drive to *goal* cell by cell with paths from *plan*, re-planning when blocked."""
        w = self.world
        traffic, name = w.traffic, self.name
        position, timeout = traffic.position, w.env.timeout  # the hot loop: one pass per move
        patience, step_s = w.config.robots.patience_s, 1.0 / w.config.robots.speed
        path = plan(self.cell, goal)
        i = 1
        while position[name] != goal:
            if until is not None and until.triggered:
                return
            if path is None or i >= len(path):
                yield from self.step_aside(until)
                path, i = plan(self.cell, goal), 1
                continue
            nxt = path[i]
            moved = traffic.step(name, nxt) or (yield from traffic.enter(name, nxt, patience, until))
            if moved:
                i += 1
                if self.release_on_leave is not None:
                    self.left_cell()
                yield timeout(step_s)
            elif until is not None and until.triggered:
                return
            elif self.break_deadlock(nxt, until):
                yield from self.step_aside(until, avoid=nxt)
                path, i = plan(self.cell, goal), 1
            elif nxt != goal:
                x, y = self.cell
                w.log.add(w.env.now, "replan", self.name, x, y, other=traffic.holder.get(nxt))
                path, i = plan(self.cell, goal, frozenset([nxt])), 1

    def follow_plans(self, goal: Cell, until: simpy.Event | None = None):
        """Process: follow reserved (cell, tick) plans; plan again at a plan's end or when pushed off it.

        A robot whose plans keep it standing for its patience (robots resting in
        its way, as in a head-on meeting in a one-wide aisle) drops its
        reservations and drives the rest of the way like ``astar`` (wait,
        re-plan, break wait-for cycles), then rests at the goal again.
        """
        w = self.world
        env, router = w.env, w.router
        step_s = 1.0 / w.config.robots.speed
        stuck_after = max(3, round(w.config.robots.patience_s / step_s))
        stays = 0
        while self.cell != goal:
            if until is not None and until.triggered:
                router.hold(self.name, self.cell, tick_of(env.now, step_s))
                return
            tick = tick_of(env.now, step_s)
            if tick * step_s > env.now:
                yield env.timeout(tick * step_s - env.now)
            plan = router.plan(self.cell, goal, agent=self.name, tick=tick)
            if plan is None or stays >= stuck_after:
                router.release(self.name)
                yield from self.drive(goal, router.fallback.plan, until)
                router.hold(self.name, self.cell, tick_of(env.now, step_s))
                return
            if len(plan) == 1:
                stays += 1
                yield env.timeout(step_s)
                continue
            stays = 0
            if plan[-1] != goal:
                plan = plan[:router.window // 2 + 1]  # rolling horizon: plan again half way
            for k, nxt in enumerate(plan[1:], 1):
                if until is not None and until.triggered:
                    break
                if nxt != self.cell:
                    moved = yield from w.traffic.enter(self.name, nxt, step_s / 2, until)
                    if not moved:
                        x, y = self.cell
                        w.log.add(env.now, "replan", self.name, x, y, other=w.traffic.holder.get(nxt))
                        break
                    self.left_cell()
                late = env.now - (tick + k - 1) * step_s > 1e-9
                yield env.timeout(step_s)
                if late:
                    break  # off the reserved schedule: plan again from here

    def follow_policy(self, goal: Cell, until: simpy.Event | None = None):
        """Process: one move per tick as a learned policy chooses; ``astar`` takes over past its step budget.

        The safety layer refuses a chosen move into a taken cell (the robot
        stays a tick, logged ``blocked``); so is a choice that is not a free
        neighbour. A tick the robot stands, by choice or refused, is logged
        ``wait`` (once per run of standing ticks), so ``wait_s`` counts it as
        it counts the planners' waits.
        """
        w = self.world
        env, router, traffic = w.env, w.router, w.traffic
        step_s = 1.0 / w.config.robots.speed
        waiting = False
        for _ in range(router.step_budget(self.cell, goal)):
            if self.cell == goal or (until is not None and until.triggered):
                return
            tick = tick_of(env.now, step_s)
            if tick * step_s > env.now:
                yield env.timeout(tick * step_s - env.now)
            nxt = yield router.decide(self.name, self.cell, goal)
            x, y = self.cell
            if nxt != self.cell and nxt in w.layout.neighbours(self.cell) and traffic.step(self.name, nxt):
                self.left_cell()
                waiting = False
            else:
                other = None if nxt == self.cell else traffic.holder.get(nxt)  # who refused it, if anyone
                if nxt != self.cell:
                    w.log.add(env.now, "blocked", self.name, x, y, other=other)
                    waiting = False
                if not waiting:
                    w.log.add(env.now, "wait", self.name, x, y, other=other)
                    waiting = True
            yield env.timeout(step_s)
        if self.cell != goal and (until is None or not until.triggered):
            x, y = self.cell
            w.log.add(env.now, "policy_fallback", self.name, x, y)
            yield from self.drive(goal, router.fallback.plan, until)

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
            moved = yield from w.traffic.enter(self.name, nb, w.config.robots.patience_s, until)
            if moved:
                self.left_cell()
                yield w.env.timeout(1.0 / w.config.robots.speed)
                return
            if until is not None and until.triggered:
                return
        yield w.env.timeout(w.config.robots.patience_s * float(self.rng.uniform(0.5, 1.5)))
