"""A PettingZoo view of robots among walking humans: a thin adapter over the simulator's own World.

:class:`MultiRobotEnv` builds a :class:`warehouse_ops.world.World` per episode
(the scenario's layout, its humans and their walking model as SimPy
processes, the same :class:`~warehouse_ops.traffic.Traffic` cell holding)
and lets the agents steer the robots one tick (one robot step,
``1 / robots.speed`` s) at a time, in place of the robots' own processes.

With ``robots.battery`` each robot drains a battery, the simulator's own
:class:`~warehouse_ops.energy.Battery`: ``per_cell`` for every cell it enters
and ``idle_per_s`` for every second off a charger, moving or not (the robots
serve no order and carry nothing: in the simulator's terms they have no
task). On a layout with chargers it charges as the simulator's robots do
(:mod:`learning.charging`): at ``low`` its goal becomes the nearest free
charger (all taken: it queues where it stands) and the policy drives it
there; it charges to ``high`` and resumes its trip. A robot that reaches 0 is
stranded as in the simulator (``battery_empty`` in the log at the instant,
its cell held for the rest of the episode). The event log (``world.log``)
passes :func:`warehouse_ops.energy_check.energy_problems`.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Literal

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from warehouse_ops.clock import tick_at
from warehouse_ops.energy import Battery, Chargers, Stranded
from warehouse_ops.eventlog import EventLog
from warehouse_ops.layout import Cell, Layout
from warehouse_ops.lifelong import lifelong_cells
from warehouse_ops.motion import HEADINGS, START_HEADING, Motion
from warehouse_ops.routing import local_view
from warehouse_ops.routing.stepwise import StepwiseRouter
from warehouse_ops.routing.turning import quarter_of, quarters
from warehouse_ops.scenario import Scenario
from warehouse_ops.simulation import build_layout
from warehouse_ops.world import World

from .charging import QUEUE, TO_CHARGER, EnvCharging

COLLISIONS = ("obstacle", "robot", "human")
Tasks = Literal["auto", "fixed", "random"]


@dataclass(frozen=True)
class Rewards:
    """The reward of one robot for one tick (the paper gives none for its multi-agent model)."""
    goal: float = 1.0
    """entering the goal cell (the end of a trip)"""
    collision: float = -1.0
    """a move into an obstacle, a robot or a human: refused, the robot stays (the paper: collisions cost reward)"""
    step: float = -0.04
    """every tick, moving or waiting (time costs)"""
    progress: float = 0.1
    """times the cells gained towards the goal by a move (+1 nearer, -1 farther): shaping towards the goal"""
    near_miss: float = 0.0
    """a move that brings the robot within one cell of a human"""
    battery_empty: float = -10.0
    """running flat (``robots.battery``): stranded where it stands, its episode ends"""


class MultiRobotEnv(ParallelEnv):
    """The scenario's robots (the agents ``robot-0`` ...) drive to goals among its walking humans.

    * Tasks: ``fixed`` = the paper's set-up: robot i starts on its home and
      drives to outbound station i (one destination per robot), where its
      episode ends (terminated; it stays there, an obstacle to the others);
      ``random`` = lifelong trips, as robots serve orders: distinct random
      starts (homes, slot access and station cells; lifelong mode: its start
      cells), and on reaching a goal at once a new random one (slot access
      and station cells; lifelong mode: its goal cells; never another
      robot's goal), until the step limit; ``auto`` = fixed when every robot
      can have its own outbound station, else random.
    * Observation: the robot's canonical :mod:`local view
      <warehouse_ops.routing.local_view>`, ``Discrete(6561)``; actions:
      ``Discrete(5)``, relative to the view's orientation (4 moves, wait).
    * One tick: the robots act in turn, in name order (each sees the moves
      made before it); a move into a wall, rack, robot or human is a
      collision (refused, penalised); then the humans walk until the next
      tick, by their SimPy processes (they never enter a taken cell).
    * Turns (``robots.turn_s`` > 0) and acceleration (``robots.accel``): a
      move in a new direction first turns the robot on the spot, and a move
      that does not continue the last tick's move first speeds up, for
      ⌈(q · turn_s + speed / accel) / tick⌉ ticks (q quarter turns; the
      speed-up only from rest; event ``turn``, the step cost each tick, its
      actions meanwhile ignored), then the move is tried, as a stepwise
      robot in the simulator spends them; the view has no heading.
    * Batteries (``robots.battery``): a robot whose charge reaches 0 in a tick
      (at its move, or standing until the next tick) is stranded: event
      ``battery_empty``, terminated, the step cost, its move's progress and
      ``Rewards.battery_empty`` (a goal it entered then does not count); it
      holds its cell, and no random goal is drawn on it. The world's clock
      then stands at each tick (without a battery, as before, at the last
      human event), so idle drain and the log run on tick time.
    * Charging (a battery and layout chargers, :mod:`learning.charging`): at
      the end of the tick its charge reaches ``low``, a robot's goal becomes
      the nearest free charger (``info["goal"]``, the view's distances), or
      all taken, it queues (held where it stands, event ``queue``, its
      actions ignored, no reward) until one comes free; entering its charger
      is event ``charge_start`` (the step cost and progress; no goal reward,
      no trip), then it is held there (event ``charging``, no reward) until
      ``high`` and resumes its trip's goal (its trip counted from there).
    * Every robot still driving is truncated after ``max_steps`` ticks
      (default: the simulator's step budget for the longest first trip, 3 x
      its shortest distance + 20).
    * Trips: ``goals_reached``, and for the trips completed their moves
      (``trip_moves``) and shortest lengths (``trip_shortest``), per robot.

    :meth:`observe`, :meth:`act` and :meth:`advance` are the pieces of
    :meth:`step`, for learners that act in turn (Algorithm 3).
    ``info``: ``cell``, ``goal``, ``distance`` (to the goal), with a battery
    ``soc`` (its state of charge, 0..1) and with chargers ``charge`` (its
    state: ``work``, ``queue``, ``to_charger``, ``charging``), and after a
    move ``event`` (``move``, ``wait``, ``turn``, ``goal`` (the end of a
    trip), ``battery_empty``, ``queue``, ``charge_start``, ``charging`` or a
    collision: ``obstacle``, ``robot``, ``human``) and ``near_miss``.
    """

    metadata = {"name": "warehouse_ops_multi_robot_v0", "render_modes": ["ansi"], "is_parallelizable": True}

    def __init__(self, scenario: Scenario, layout: Layout | None = None, *, tasks: Tasks = "auto",
                 max_steps: int | None = None, rewards: Rewards | None = None, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        if scenario.robots.count < 1:
            raise ValueError(f"{scenario.source}: key robots.count: the multi-robot env needs at least one robot")
        self.battery = scenario.robots.battery
        """``robots.battery``: the env's robots drain it and charge (the World runs without: the env meters them)"""
        self.scenario = scenario.model_copy(update={
            "policies": scenario.policies.model_copy(update={"routing": "astar", "slotting": "emptiest"}),
            "safety": scenario.safety.model_copy(update={"stop": False}),
            "robots": scenario.robots.model_copy(update={"battery": None})})
        self.layout = layout or build_layout(scenario)
        self.rewards = rewards or Rewards()
        self.render_mode = render_mode
        self.possible_agents = [f"robot-{i}" for i in range(scenario.robots.count)]
        outbound = [s.cells[0] for s in self.layout.stations_of("outbound")]
        if tasks == "auto":
            tasks = "fixed" if len(self.possible_agents) <= len(outbound) and \
                scenario.orders.mode != "lifelong" else "random"
        if tasks == "fixed" and len(self.possible_agents) > len(outbound):
            raise ValueError(f"{scenario.source}: fixed tasks need an outbound station per robot "
                             f"({len(outbound)} for {len(self.possible_agents)} robots)")
        self.tasks = tasks
        self.max_steps_setting = max_steps
        self._destinations = outbound
        self._pools: tuple[list[Cell], list[Cell]] | None = None
        self._rng = np.random.default_rng(np.random.SeedSequence(scenario.seed))  # until reset(seed=...)
        self.agents: list[str] = []
        self.world: World | None = None

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> spaces.Space:
        return spaces.Discrete(local_view.N_STATES)

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> spaces.Space:
        return spaces.Discrete(local_view.N_ACTIONS)

    def _task_pools(self, world: World) -> tuple[list[Cell], list[Cell]]:
        """Cells random tasks start on and drive to."""
        if self._pools is None:
            layout = self.layout
            if self.scenario.orders.mode == "lifelong":
                cells = lifelong_cells(self.scenario, layout, lambda: world.homes)
                starts, goals = sorted(set(cells["start"])), sorted(set(cells["goal"]))
            else:
                work = set(layout.access_cells) | set(layout.station_cells)
                starts, goals = sorted(work | set(world.homes)), sorted(work)
            if len(starts) < len(self.possible_agents) or len(goals) < len(self.possible_agents):
                raise ValueError(f"{layout.source}: room for {min(len(starts), len(goals))} random tasks, "
                                 f"not {len(self.possible_agents)}")
            self._pools = starts, goals
        return self._pools

    def _draw_goal(self, world: World, start: Cell, taken) -> Cell:
        """A random reachable goal cell other than *start* and the *taken* ones."""
        goals_pool = self._task_pools(world)[1]
        while True:
            goal = goals_pool[int(self._rng.integers(len(goals_pool)))]
            if goal != start and goal not in taken and world.distances.distance(start, goal) > 0:
                return goal

    def _draw_tasks(self, world: World) -> tuple[list[Cell], list[Cell]]:
        """Start and first goal cells of this episode's robots."""
        n = len(self.possible_agents)
        if self.tasks == "fixed":
            return list(world.homes[:n]), self._destinations[:n]
        starts_pool = self._task_pools(world)[0]
        starts = [starts_pool[i] for i in self._rng.choice(len(starts_pool), n, replace=False)]
        goals: list[Cell] = []
        for start in starts:
            goals.append(self._draw_goal(world, start, goals))
        return starts, goals

    def reset(self, seed: int | None = None, options: dict | None = None):
        """A new World (its humans seeded from the env's stream), robots on their starts."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        world_seed = int(self._rng.integers(2**31))
        world = World(self.scenario.model_copy(update={"seed": world_seed}), self.layout, EventLog())
        starts, goals = self._draw_tasks(world)
        for agent, start in zip(self.possible_agents, starts):
            world.traffic.place(agent, start)
        world.start_humans(set(starts))
        self.world = world
        self.agents = list(self.possible_agents)
        self.goal = dict(zip(self.possible_agents, goals))
        self.start = dict(zip(self.possible_agents, starts))
        self.shortest = {a: world.distances.distance(self.start[a], self.goal[a]) for a in self.agents}
        self.max_steps = self.max_steps_setting or (
            StepwiseRouter.budget_factor * max(self.shortest.values()) + StepwiseRouter.budget_slack)
        self.goals_reached = dict.fromkeys(self.agents, 0)
        self.trip_moves = dict.fromkeys(self.agents, 0)
        self.trip_shortest = dict.fromkeys(self.agents, 0)
        self._moves = dict.fromkeys(self.agents, 0)
        self._trip_length = dict(self.shortest)
        self.tick = 0
        self.step_s = 1.0 / self.scenario.robots.speed
        self.heading = dict.fromkeys(self.agents, quarter_of(START_HEADING))
        self._moving: dict[str, int | None] = dict.fromkeys(self.agents)
        """each robot's heading of its last tick's move (None: it stood)"""
        self._turning: dict[str, tuple[int, Cell]] = {}
        self.batteries = {a: Battery(self.battery, world.env) for a in self.agents} if self.battery else {}
        self.stranded: set[str] = set()
        self.charging = EnvCharging(Chargers(world), world.log, self.batteries) \
            if self.batteries and self.layout.chargers else None
        self._settle(0.0)
        self._frames: dict[str, int] = {}
        self._was_near = {a: self._is_near(a) for a in self.agents}
        self.collisions = dict.fromkeys(self.agents, 0)
        self.near_misses = dict.fromkeys(self.agents, 0)
        return {a: self.observe(a) for a in self.agents}, {a: self._info(a) for a in self.agents}

    def _settle(self, until: float) -> None:
        """Run the humans' processes through every event due at or before *until*."""
        env = self.world.env
        while env.peek() <= until:
            env.step()
        if self.batteries and env.now < until:
            env.run(until=until)  # the clock at the tick: idle drain and the log run on tick time
        self._near = local_view.near_cells(self.world.traffic.holder, self.world.traffic.humans)

    def _is_near(self, agent: str) -> bool:
        return self.world.traffic.position[agent] in self._near

    def _info(self, agent: str, **extra) -> dict:
        cell, goal = self.world.traffic.position[agent], self.goal[agent]
        info = {"cell": cell, "goal": goal, "distance": self.world.distances.distance(cell, goal), **extra}
        if self.batteries:
            info["soc"] = self.batteries[agent].soc()
        if self.charging is not None:
            info["charge"] = self.charging.state(agent)
        return info

    def observe(self, agent: str) -> np.int64:
        """*agent*'s local view now (the orientation is kept to read its next action in)."""
        traffic = self.world.traffic
        state, frame = local_view.encode(self.layout.free, self.world.distances.to(self.goal[agent]),
                                         traffic.holder, traffic.humans, self._near, traffic.position[agent])
        self._frames[agent] = frame
        return np.int64(state)

    def act(self, agent: str, action) -> tuple[float, bool, dict]:
        """*agent* moves now by *action* (in the orientation of its last observation): reward, terminated, info."""
        if not self.action_space(agent).contains(action):
            raise ValueError(f"action must be 0..{local_view.N_ACTIONS - 1}, got {action!r}")
        if self.charging is not None and self.charging.held(agent):
            return self._held(agent)
        traffic, r = self.world.traffic, self.rewards
        cell, goal = traffic.position[agent], self.goal[agent]
        dist = self.world.distances.to(goal)
        nxt = self._turned(agent, cell, local_view.target(cell, int(action), self._frames[agent]))
        reward, near_miss = r.step, False
        if nxt is None:
            event = "turn"
        elif nxt == cell:
            event = "wait"
        elif not self.layout.is_free(nxt):
            event = "obstacle"
        elif nxt in traffic.holder:
            event = "human" if traffic.holder[nxt] in traffic.humans else "robot"
        else:
            traffic.step(agent, nxt)
            event = "goal" if nxt == goal else "move"
            reward += r.progress * float(dist[cell[1], cell[0]] - dist[nxt[1], nxt[0]])
            near_miss = self._is_near(agent) and not self._was_near[agent]
        if event in COLLISIONS:
            reward += r.collision
            self.collisions[agent] += 1
        if near_miss:
            reward += r.near_miss
            self.near_misses[agent] += 1
        self._was_near[agent] = self._is_near(agent)
        self._moves[agent] += event in ("move", "goal")
        self._moving[agent] = self.heading[agent] if event in ("move", "goal") else None
        if self.batteries and self._runs_flat(agent, event in ("move", "goal")):
            event = "battery_empty"
            reward += r.battery_empty
        elif event == "goal" and self.charging is not None and self.charging.state(agent) == TO_CHARGER:
            event = self.charging.update(agent, nxt, goal)[0]  # charge_start: not a trip
        if event == "goal":
            reward += r.goal
            self._trip_done(agent)
        info = self._info(agent, event=event, near_miss=near_miss)
        return reward, event == "battery_empty" or (event == "goal" and self.tasks == "fixed"), info

    def _held(self, agent: str) -> tuple[float, bool, dict]:
        """*agent* queues for a charger or charges this tick: it stands, its action ignored, no reward."""
        event = self.charging.state(agent)
        stranded = event == QUEUE and self._runs_flat(agent, False)  # the idle drain goes on while it queues
        reward = self.rewards.battery_empty if stranded else 0.0
        return reward, stranded, self._info(agent, event="battery_empty" if stranded else event, near_miss=False)

    def _charge_step(self, agent: str) -> None:
        """At the end of a tick: *agent* on through a charge (due, granted, done); a new goal comes with it."""
        cell = self.world.traffic.position[agent]
        step, self.goal[agent] = self.charging.update(agent, cell, self.goal[agent])
        if step == "resume":  # its trip counts from the charger
            self._moves[agent] = 0
            self._trip_length[agent] = self.world.distances.distance(cell, self.goal[agent])

    def _runs_flat(self, agent: str, moved: bool) -> bool:
        """Meter *agent*'s move (if it *moved*); True if its battery reaches 0 by the next tick (stranded).

        ``battery_empty`` is logged at the instant: now, at the move, or by
        the battery's alarm while it stands.
        """
        battery = self.batteries[agent]
        if moved:
            try:
                battery.moved()
            except Stranded:
                self._strand(agent)
                return True
        if battery.level() > self.battery.idle_per_s * self.step_s:  # it lasts the tick standing (the hot path)
            return False
        battery.alarm(0.0).callbacks.append(lambda _event: self._strand(agent))
        self.stranded.add(agent)
        return True

    def _strand(self, agent: str) -> None:
        """*agent* ran flat: log ``battery_empty`` where it stands (it holds the cell)."""
        x, y = self.world.traffic.position[agent]
        self.world.log.add(self.world.env.now, "battery_empty", agent, x, y, value=self.batteries[agent].soc())
        self.stranded.add(agent)
        if self.charging is not None:
            self.charging.drop(agent)

    def _turned(self, agent: str, cell: Cell, nxt: Cell) -> Cell | None:
        """The cell *agent* tries to move into this tick (its own: a wait), or None while it turns (or speeds up).

        A move into a free neighbour in a new direction starts a turn, and
        with ``robots.accel`` a move that does not continue the last tick's
        move first speeds up for ``speed / accel``; the move comes at the end
        of those ticks, whatever the agent asks meanwhile.
        """
        if agent in self._turning:
            ticks, target = self._turning.pop(agent)
            if ticks > 1:
                self._turning[agent] = (ticks - 1, target)
                return None
            return target
        robots = self.scenario.robots
        if (not robots.turn_s and robots.accel is None) or nxt == cell or not self.layout.is_free(nxt):
            return nxt
        heading = HEADINGS[(nxt[0] - cell[0], nxt[1] - cell[1])] // 90
        q = quarters(self.heading[agent], heading)
        self.heading[agent] = heading
        hold = q * robots.turn_s  # turn first, then (from rest) speed up, as the simulator's stepwise robots
        if robots.accel is not None and heading != self._moving[agent]:
            hold += Motion.of(robots).restart_s
        if not hold:
            return nxt
        self._turning[agent] = (tick_at(hold, self.step_s), nxt)
        return None

    def _trip_done(self, agent: str) -> None:
        """Count the trip; with random tasks, the next goal at once."""
        self.goals_reached[agent] += 1
        self.trip_moves[agent] += self._moves[agent]
        self.trip_shortest[agent] += self._trip_length[agent]
        if self.tasks == "random":
            cell = self.world.traffic.position[agent]
            others = {g for a, g in self.goal.items() if a != agent}
            others |= {self.world.traffic.position[a] for a in self.stranded}
            self.goal[agent] = self._draw_goal(self.world, cell, others)
            self._moves[agent] = 0
            self._trip_length[agent] = self.world.distances.distance(cell, self.goal[agent])

    def advance(self, finished: set[str]) -> dict[str, bool]:
        """End the tick: the humans walk to the next one; drop *finished* agents; truncations of the others."""
        self.tick += 1
        self._settle(self.tick * self.step_s)
        if self.charging is not None:
            for agent in self.agents:
                if agent not in finished and agent not in self.stranded:
                    self._charge_step(agent)
        for agent in self.agents:
            near = self._is_near(agent)
            if near and not self._was_near[agent] and agent not in finished:
                self.near_misses[agent] += 1
            self._was_near[agent] = near
        out_of_time = self.tick >= self.max_steps
        truncations = {a: out_of_time and a not in finished for a in self.agents}
        self.agents = [a for a in self.agents if a not in finished and not out_of_time]
        return truncations

    def step(self, actions: dict):
        """Every live robot acts in turn (a missing action = wait), then the humans walk one tick."""
        live = list(self.agents)
        rewards, terminations, infos = {}, {}, {}
        for agent in live:
            rewards[agent], terminations[agent], infos[agent] = self.act(agent, actions.get(agent, local_view.WAIT))
        truncations = self.advance({a for a in live if terminations[a]})
        observations = {a: self.observe(a) for a in live}
        return observations, rewards, terminations, truncations, infos

    def render(self):
        """``ansi``: the grid (``#`` blocked, ``.`` free, ``h`` human, robot digits, goals as letters)."""
        if self.render_mode != "ansi" or self.world is None:
            return None
        rows = [["." if f else "#" for f in row] for row in self.layout.free]
        for i, agent in enumerate(self.possible_agents):
            gx, gy = self.goal[agent]
            rows[gy][gx] = chr(ord("A") + i % 26)
        for cell, who in self.world.traffic.holder.items():
            rows[cell[1]][cell[0]] = "h" if who in self.world.traffic.humans else who.rpartition("-")[2][-1]
        return "\n".join("".join(r) for r in rows) + "\n"
