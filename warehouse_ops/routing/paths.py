"""Whole-path planners: a robot drives a planned path cell by cell and re-plans when it is blocked.

The loop of :func:`drive` is the simulator's hot path (one pass per move):
it keeps what it reads in locals and takes the traffic layer's fast
:meth:`~warehouse_ops.traffic.Traffic.step` first. It is also how the other
bases fall back to ``astar`` (a robot stuck on its reservations, a learned
policy past its step budget). With turns or acceleration on
(:mod:`warehouse_ops.motion`) the robot drives by :func:`drive_in_motion`
instead, chosen once per trip, so the plain loop stays as fast as it was.
"""
from __future__ import annotations

from ..layout import Cell
from ..motion import HEADINGS, Motion, face, straight_run
from .base import Router


def drive(robot, goal: Cell, plan, until=None):
    """Process: drive *robot* to *goal* cell by cell with paths from *plan*, re-planning when blocked.

    A taken cell is waited for (the robot's patience); then the robot backs
    off a wait-for cycle (logged ``deadlock``), or re-plans around the cell
    (logged ``replan``), or steps aside when it has no path.
    """
    motion = Motion.of(robot.world.config.robots)
    if motion.plain:
        return drive_plainly(robot, goal, plan, until)
    return drive_in_motion(robot, goal, plan, until, motion)


def drive_plainly(robot, goal: Cell, plan, until=None):
    """Process: :func:`drive` with free turns and instant speed (a move every ``1 / robots.speed`` s)."""
    w = robot.world
    traffic, name = w.traffic, robot.name
    position, timeout = traffic.position, w.env.timeout  # the hot loop: one pass per move
    patience, step_s = w.config.robots.patience_s, 1.0 / w.config.robots.speed
    path = plan(position[name], goal)
    i = 1
    while position[name] != goal:
        if until is not None and until.triggered:
            return
        if path is None or i >= len(path):
            yield from robot.step_aside(until)
            path, i = plan(position[name], goal), 1
            continue
        nxt = path[i]
        moved = traffic.step(name, nxt) or (yield from traffic.enter(name, nxt, patience, until))
        if moved:
            i += 1
            if robot.release_on_leave is not None:
                robot.left_cell()
            yield timeout(step_s)
        else:
            path, i = yield from refused(robot, goal, plan, until, path, i)
            if path is False:
                return


def drive_in_motion(robot, goal: Cell, plan, until, motion: Motion):
    """Process: :func:`drive` turning on the spot and along the speed profile of each straight run.

    A run starts from rest at the robot's cell and ends at rest before the
    path's next turn or the goal; a robot that has to wait for a cell (or
    re-plan) stands, and starts its next run from rest.
    """
    w = robot.world
    traffic, name = w.traffic, robot.name
    position, timeout = traffic.position, w.env.timeout
    patience = w.config.robots.patience_s
    path = plan(position[name], goal)
    i, run = 1, []  # run: the seconds on each cell left of the current straight run, last cell first
    while position[name] != goal:
        if until is not None and until.triggered:
            return
        if path is None or i >= len(path):
            yield from robot.step_aside(until)
            path, i, run = plan(position[name], goal), 1, []
            continue
        nxt = path[i]
        if not run:  # at rest: face the next cell, then plan the run's speed profile
            cell = position[name]
            if HEADINGS[nxt[0] - cell[0], nxt[1] - cell[1]] != robot.heading:  # face()'s own test, without a generator
                yield from face(robot, nxt, motion)
                if until is not None and until.triggered:
                    return
            run = run_from_rest(motion, path, i)
        if traffic.step(name, nxt):
            moved = True
        else:
            moved = yield from traffic.enter(name, nxt, patience, until)
            if moved:  # it stood, waiting: this run starts again from rest
                run = run_from_rest(motion, path, i)
        if moved:
            i += 1
            if robot.release_on_leave is not None:
                robot.left_cell()
            yield timeout(run.pop())
        else:
            run = []
            path, i = yield from refused(robot, goal, plan, until, path, i)
            if path is False:
                return


def run_from_rest(motion: Motion, path: list[Cell], i: int) -> list[float]:
    """The seconds on each cell of the straight run starting at ``path[i]`` from rest, last cell first (to pop)."""
    return list(reversed(motion.cell_times(straight_run(path, i))))


def refused(robot, goal: Cell, plan, until, path, i: int):
    """Process after a refused move into ``path[i]``: the path to go on with and its index (False: stop).

    The robot backs off a wait-for cycle, or re-plans around the cell, or
    (the goal itself is taken) keeps its path to wait again.
    """
    if until is not None and until.triggered:
        return False, i
    w = robot.world
    nxt, cell = path[i], robot.cell
    if robot.break_deadlock(nxt, until):
        yield from robot.step_aside(until, avoid=nxt)
        return plan(robot.cell, goal), 1
    if nxt != goal:
        x, y = cell
        w.log.add(w.env.now, "replan", robot.name, x, y, other=w.traffic.holder.get(nxt))
        return plan(cell, goal, frozenset([nxt])), 1
    return path, i


class PathRouter(Router):
    """Base of whole-path planners: subclasses implement :meth:`plan`; robots drive its paths (:func:`drive`)."""

    def planner(self, robot):
        """The ``plan(start, goal, avoid)`` that *robot* drives by (default :meth:`plan`; a router may bind the robot)."""
        return self.plan

    def travel(self, robot, goal: Cell, until=None):
        """The driving process itself (not a generator around it: each move resumes one generator fewer)."""
        return drive(robot, goal, self.planner(robot), until)
