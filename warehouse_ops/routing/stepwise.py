"""Learned routers that choose one move at a time, in batches.

A learned policy (``dqn``, ``qtables``) does not plan a path: at each tick a
robot asks for its next cell. Robots move on a common grid of ticks, so the
asks of one instant come together; they are answered in one call to
:meth:`StepwiseRouter.choose` (one batched forward pass for a network),
scheduled after every event already due at that instant. The answer is a
neighbour or the robot's own cell (wait); the simulator's safety layer still
refuses a move into a taken cell (logged ``blocked``).

A policy that has not arrived within its step budget (``budget_factor`` times
the shortest distance plus ``budget_slack`` ticks) hands the rest of the trip
to ``astar`` (logged ``policy_fallback``), so no run hangs on a looping policy
and the fallbacks are counted.

The policies are heading-blind: with ``robots.turn_s`` a robot turns before
a move in a new direction, which lengthens that tick, but no policy sees its
heading (docs/simulation.md measures what that costs).
"""
from __future__ import annotations

from typing import NamedTuple

import simpy

from ..distances import DistanceMaps
from ..layout import Cell, Layout
from ..motion import HEADINGS, Motion, face
from .astar import AStarRouter
from .base import Router
from .paths import drive


class Ask(NamedTuple):
    """One robot's question: where next, from *cell*, on the way to *goal*?"""
    agent: str
    cell: Cell
    goal: Cell


class StepwiseRouter(Router):
    """Base of learned routers that choose one move at a time; subclasses implement :meth:`choose`."""

    budget_factor = 3
    budget_slack = 20

    def __init__(self, layout: Layout, distances: DistanceMaps, policy_dir: str | None = None, settings=None):
        super().__init__(layout, distances, policy_dir, settings)
        self.fallback = AStarRouter(layout, distances)
        self.holder: dict[Cell, str] = {}
        self.humans: set[str] = set()
        self.batches = 0
        self.decisions = 0
        self._env: simpy.Environment | None = None
        self._asks: list[tuple[Ask, simpy.Event]] = []

    def choose(self, asks: list[Ask]) -> list[Cell]:
        """The next cell for every ask (a free neighbour or the cell itself)."""
        raise NotImplementedError

    def attach(self, world) -> None:
        """See the simulator's clock and who holds which cell (humans by name)."""
        self.fallback.attach(world)
        self._env = world.env
        self.holder = world.traffic.holder
        self.humans = world.traffic.humans

    def decide(self, agent: str, cell: Cell, goal: Cell) -> simpy.Event:
        """An event whose value is *agent*'s next cell, answered with the other asks of this instant."""
        event = self._env.event()
        if not self._asks:
            self._env.timeout(0).callbacks.append(self._answer)
        self._asks.append((Ask(agent, cell, goal), event))
        return event

    def _answer(self, _event) -> None:
        pending, self._asks = self._asks, []
        cells = self.choose([ask for ask, _ in pending])
        self.batches += 1
        self.decisions += len(pending)
        for (_, event), cell in zip(pending, cells):
            event.succeed(cell)

    def step_budget(self, start: Cell, goal: Cell) -> int:
        """Ticks a trip may take before ``astar`` takes over."""
        d = int(self.distances.to(goal)[start[1], start[0]])
        return self.budget_factor * max(d, 0) + self.budget_slack

    def plan(self, start: Cell, goal: Cell, avoid: frozenset[Cell] = frozenset()) -> list[Cell] | None:
        """The roll-out of the policy alone on the map (*avoid* cells seen as robots; waits repeat a cell); None if it fails."""
        if self.distances.to(goal)[start[1], start[0]] < 0:
            return None
        saved = self.holder, self.humans
        self.holder, self.humans = {c: "robot-avoid" for c in avoid}, set()
        try:
            path, cell = [start], start
            for _ in range(self.step_budget(start, goal)):
                if cell == goal:
                    return path
                self.holder[cell] = "robot-self"
                nxt = self.choose([Ask("robot-self", cell, goal)])[0]
                if nxt in self.layout.neighbours(cell) and nxt not in avoid:
                    del self.holder[cell]
                    cell = nxt
                path.append(cell)
            return path if cell == goal else None
        finally:
            self.holder, self.humans = saved

    def travel(self, robot, goal: Cell, until=None):
        """Process: one move per tick as :meth:`choose` says; ``astar`` takes over past the step budget.

        The safety layer refuses a chosen move into a taken cell (the robot
        stays a tick, logged ``blocked``); so is a choice that is not a free
        neighbour. With ``robots.turn_s`` a move in a new direction turns
        first; with ``robots.accel`` a move that does not continue the last
        tick's move (a run from rest) first takes ``speed / accel`` seconds, a
        run's extra time in the trapezoid, then the robot moves a cell a tick. A tick the robot stands, by choice or refused, is logged
        ``wait`` (once per run of standing ticks), so ``wait_s`` counts it as
        it counts the planners' waits.
        """
        w = robot.world
        env, clock, traffic, name = w.env, w.clock, w.traffic, robot.name
        step_s = clock.step_s
        motion = Motion.of(w.config.robots)
        restart_s = motion.restart_s
        waiting, moving = False, None  # moving: the heading of the last tick's move (None: it stood)
        for _ in range(self.step_budget(robot.cell, goal)):
            if robot.cell == goal or (until is not None and until.triggered):
                return
            _, delay = clock.next_tick()
            if delay > 0:
                yield env.timeout(delay)
            nxt = yield self.decide(name, robot.cell, goal)
            cell = robot.cell
            x, y = cell
            step = HEADINGS.get((nxt[0] - x, nxt[1] - y)) if nxt in self.layout.neighbours(cell) else None
            if step is not None:
                if motion.turn_s:  # turn first, then try the move
                    yield from face(robot, nxt, motion)
                if restart_s and step != moving:  # a run from rest: the speed-up first, as astar charges it
                    yield env.timeout(restart_s)
            if step is not None and traffic.step(name, nxt):
                robot.left_cell()
                waiting, moving = False, step
            else:
                moving = None
                other = None if nxt == cell else traffic.holder.get(nxt)  # who refused it, if anyone
                if nxt != cell:
                    w.log.add(env.now, "blocked", name, x, y, other=other)
                    waiting = False
                if not waiting:
                    w.log.add(env.now, "wait", name, x, y, other=other)
                    waiting = True
            yield env.timeout(step_s)
        if robot.cell != goal and (until is None or not until.triggered):
            x, y = robot.cell
            w.log.add(env.now, "policy_fallback", name, x, y)
            yield from drive(robot, goal, self.fallback.planner(robot), until)
