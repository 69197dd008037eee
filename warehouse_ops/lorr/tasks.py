"""The world's side of a LoRR run: every robot follows its roundrobin task list, and each tick is timed.

A robot starts on its agent's start location facing east and drives to its
tasks one after another (robot i: tasks i, i + teamSize, ... of the task
file, read cyclically), logging ``goal_reached`` the tick it stands on one.
A task at the robot's own cell is finished one tick later, as in the start
kit (which checks tasks after each timestep's actions). A robot that passes
over its task's cell on the way (a planner may route it through and back)
finishes the task there, as LoRR counts it: at the end of each tick the
travel of every robot standing on its task's cell is ended (its ``until``).
"""
from __future__ import annotations

import time

import simpy

from ..errors import InputError
from ..layout import Layout
from .problem import Problem, read_problem
from .rules import START_ORIENTATION, heading_of

MARK_S = 1e-6
"""A tick's time mark comes this long before the next tick, after all of the tick's events."""


def check_scenario(scenario, problem: Problem) -> None:
    """The scenario keys a LoRR run fixes: the fleet, a tick of one action, no humans, no batteries."""
    robots, where = scenario.robots, scenario.where
    wanted = [("robots.count", robots.count, problem.team_size), ("robots.speed", robots.speed, 1.0),
              ("robots.turn_s", robots.turn_s, 1.0), ("robots.accel", robots.accel, None),
              ("robots.battery", robots.battery, None), ("humans.count", scenario.humans.count, 0)]
    for key, value, want in wanted:
        if value != want:
            raise InputError(f"{where(key)}: a LoRR run needs {key} {want} (one MAPF_T action a 1 s tick, "
                             f"teamSize {problem.team_size} robots, no humans), got {value}")


class LorrTasks:
    """The roundrobin task lists of one run, the robots' start cells, and the wall time of each tick."""

    def __init__(self, scenario, layout: Layout):
        self.problem = read_problem(scenario.path(scenario.orders.lorr.problem))
        check_scenario(scenario, self.problem)
        if layout.free.shape != self.problem.free.shape:
            raise InputError(f"{scenario.where('layout.map')}: lorr mode runs on the problem's map "
                             f"{self.problem.map_path}, not on this layout")
        self.homes = [self.problem.cell(s) for s in self.problem.starts]
        self.travelling: dict[str, tuple] = {}
        """robot name -> (robot, task cell, the event that ends its travel there)"""
        self.tick_s: list[float] = []
        """wall seconds the simulator spent on each tick (planning and moving every robot)"""
        self.tick_cpu_s: list[float] = []
        """CPU seconds of this process on each tick (what a busy machine does not inflate)"""

    def place(self, robot) -> None:
        """A robot starts facing east, as the start kit's robots do."""
        robot.heading = heading_of(START_ORIENTATION)

    def follow(self, robot, index: int):
        """Process: drive robot *index* to each task in turn, logging ``goal_reached`` the tick it stands on it."""
        w, problem = robot.world, self.problem
        k = 0
        while True:
            goal = problem.cell(problem.task(index, k))
            if goal == robot.cell:
                yield w.env.timeout(w.clock.step_s)  # finished after the next timestep's actions
            while robot.cell != goal:
                there = w.env.event()
                self.travelling[robot.name] = (robot, goal, there)
                yield from robot.travel(goal, until=there)
            self.travelling.pop(robot.name, None)
            w.log.add(w.env.now, "goal_reached", robot.name, *robot.cell)
            k += 1

    def start(self, env: simpy.Environment) -> None:
        """Start timing ticks (before any robot process, so that tick 0 is timed whole)."""
        env.process(self._mark(env))

    def _mark(self, env: simpy.Environment):
        """Process: at the end of each tick, stop robots on their task's cell and take the tick's wall time."""
        last, last_cpu = time.perf_counter(), time.process_time()
        while True:
            yield env.timeout(len(self.tick_s) + 1 - MARK_S - env.now)
            for robot, goal, there in self.travelling.values():
                if robot.cell == goal and not there.triggered:
                    there.succeed()
            now, cpu = time.perf_counter(), time.process_time()
            self.tick_s.append(now - last)
            self.tick_cpu_s.append(cpu - last_cpu)
            last, last_cpu = now, cpu
