"""A Gymnasium view of a running warehouse for goal-conditioned routing: one learner among robots and humans.

:class:`GoalNavEnv` is not a second simulator: it runs the project's own
:class:`~warehouse_ops.world.World` (SimPy) in lifelong mode, with ``robots``
robots driving ``astar`` between random rack faces and ``humans`` people
walking the scenario's walking model (``humans.model``), and adds one learner
robot that holds cells in the same :class:`~warehouse_ops.traffic.Traffic`.
Each ``step`` is one tick of the learner (``1 / robots.speed`` seconds): its
move is applied as the simulator's safety layer would (a taken cell is
refused), then the world runs to the next tick. With ``robots.turn_s`` the
learner turns on the spot first, as the simulator's robots do: a move in a new
direction waits ``turn_s`` per 90 degrees, then the world runs to the next
tick after the move, so that step lasts (and is charged) more ticks. With
``robots.accel`` a move that does not continue the last step's move (a run
from rest) first waits ``speed / accel`` more, as the simulator's stepwise
robots do. The observation has no heading: the policy is heading-blind (docs/simulation.md
measures what that costs).

With ``robots.battery`` the learner drains a battery, the simulator's own
:class:`~warehouse_ops.energy.Battery`: ``per_cell`` for every cell it enters
and ``idle_per_s`` for every second of the world's clock off a charger,
moving or not (it serves no order and carries nothing: in the simulator's
terms it has no task, as a lifelong robot has none). It starts full in a
fresh world and keeps its charge from trip to trip. On a layout with chargers
it charges as the simulator's robots do (:mod:`learning.charging`): when its
charge is at ``low`` after a step (or at a trip's start), its goal becomes the
nearest charger and the policy drives there, a leg like any other (the
simulator's ``dqn`` robots drive their charger trips too); the step that
brings it there runs the charge, ``charge_per_s`` up to ``high`` (the world
goes on meanwhile; those seconds cost no step reward), and the trip's goal
comes back, with a fresh step budget for each leg. A learner that reaches 0
is stranded as in the simulator: it holds its cell, the trip ends
(terminated, ``Rewards.battery_empty``) and the next ``reset`` starts a fresh
world. The training world's other robots (lifelong, where the simulator has
no batteries) run without one. Its event log is discarded unless
``keep_log`` (then :mod:`warehouse_ops.energy_check` reads the learner's
rows).

An episode is one trip: the learner starts where the previous trip ended (a
fresh world, from ``reset(seed=...)``, puts it on a random free cell) and gets
a random goal; pairs (start, goal) in the held-out share (:func:`held_out`)
are never drawn, so a policy can be tested on trips it never made.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from warehouse_ops.distances import DistanceMaps, components
from warehouse_ops.energy import Battery, Stranded
from warehouse_ops.errors import InputError
from warehouse_ops.eventlog import EventLog
from warehouse_ops.layout import Cell, Layout
from warehouse_ops.motion import HEADINGS, START_HEADING, Motion
from warehouse_ops.routing.egocentric import ACTIONS, MOVES, EgocentricView, ViewSpec
from warehouse_ops.routing.stepwise import Ask, StepwiseRouter
from warehouse_ops.routing.turning import quarter_of, quarters
from warehouse_ops.scenario import Scenario, scenario_from_dict
from warehouse_ops.world import World

from .charging import WORK, EnvCharging

LEARNER = "robot-learner"
WAIT = ACTIONS.index("wait")
HORIZON_S = 1e12  # the training world never ends by itself


@dataclass(frozen=True)
class Rewards:
    """Reward terms of one tick (documented in docs/learning/routing-dqn.md)."""
    goal: float = 0.0
    """entering the goal (the episode ends)"""
    progress: float = 0.25
    """per cell of BFS distance to the goal gained (lost: the same, negative)"""
    step: float = 0.25
    """cost of every tick, moving or not"""
    wall: float = 0.25
    """a move into a wall, a rack or off the map (the robot stays)"""
    blocked: float = 0.25
    """a move into a cell another robot or a human holds (refused; the robot stays)"""
    human: float = 0.1
    """ending the tick within the protective distance of a human"""
    battery_empty: float = 25.0
    """running flat (``robots.battery``): stranded, the trip ends; the step costs of a 100-tick trip"""


class DiscardLog(EventLog):
    """An event log that keeps nothing: a training world needs no record."""

    def add(self, *args, **kwargs) -> None:
        """Drop the event."""

    def move(self, *args, **kwargs) -> None:
        """Drop the move."""


def held_out(start: Cell, goal: Cell, share: float) -> bool:
    """True if the pair (start, goal) is in the held-out *share* (a fixed hash of the four coordinates)."""
    key = (((start[0] * 65536 + start[1]) * 65536 + goal[0]) * 65536 + goal[1]) & 0xFFFFFFFFFFFFFFFF
    z = (key + 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF  # splitmix64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    z ^= z >> 31
    return z / 2.0 ** 64 < share


def main_region(layout: Layout) -> list[Cell]:
    """Free cells of the largest 4-connected region, row-major (trips stay inside it)."""
    label = components(layout.free)
    biggest = int(np.bincount(label.ravel())[1:].argmax()) + 1
    return [c for c in layout.free_cells if label[c[1], c[0]] == biggest]


def sample_pairs(cells: list[Cell], holdout: float, n: int, rng: np.random.Generator, held: bool) -> list[tuple]:
    """Up to *n* distinct (start, goal) pairs of *cells*, held out or not (rejection sampling)."""
    pairs: dict[tuple, None] = {}
    for _ in range(100 * n):
        if len(pairs) == n:
            break
        s, g = cells[int(rng.integers(len(cells)))], cells[int(rng.integers(len(cells)))]
        if s != g and held_out(s, g, holdout) == held:
            pairs[(s, g)] = None
    return list(pairs)


def training_scenario(scenario: Scenario, robots: int, humans: int, seed: int) -> Scenario:
    """The scenario as a training world: lifelong astar robots (batteries off), *humans* on the floor, no orders."""
    data = scenario.model_dump(mode="json", exclude_none=True)
    data.update(seed=seed, warmup_s=0.0)
    data["robots"]["count"] = robots
    data["robots"].pop("battery", None)  # lifelong traffic: the learner's battery is the env's
    data["humans"].update(count=humans, zones=[])
    data["policies"]["routing"] = "astar"
    orders = data["orders"]
    if robots:
        orders["mode"] = "lifelong"
    else:
        orders.update(mode="stream", outbound={**orders["outbound"], "rate_per_hour": 0.0, "profile": []},
                      inbound={**orders["inbound"], "rate_per_hour": 0.0})
    world = scenario_from_dict(data, f"{scenario.source} (training world)", scenario.base_dir)
    return world.model_copy(update={"duration_s": HORIZON_S})  # unvalidated: beyond the users' limit, on purpose


class GoalNavEnv(gym.Env):
    """The learner drives to random goals through a live warehouse; see the module docstring.

    * observation: :class:`~warehouse_ops.routing.egocentric.EgocentricView` of the learner;
    * actions: ``Discrete(5)``, north, south, west, east, wait (``ACTIONS``);
    * reward per tick: see :class:`Rewards`;
    * termination: the trip's goal is reached, or (``robots.battery``) the
      battery runs flat; truncation: after the simulator's step budget for
      the leg (3 x the shortest distance + 20 ticks), when a policy in
      ``run`` would hand over to ``astar``.

    ``info``: ``cell``, ``goal`` (the charger while it drives to charge),
    ``shortest`` (the leg's BFS length), with a battery ``soc`` (its state
    of charge, 0..1), with chargers ``charge`` (``work`` or ``to_charger``;
    one learner never queues) and, after a step, ``event`` (``"move"``,
    ``"wait"``, ``"wall"``, ``"blocked"``, ``"charge"`` (it reached its
    charger and charged) or ``"battery_empty"``: it ran flat in the step,
    while turning, at its move or standing) and ``near_human`` (within the
    protective distance).
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}
    CELL_PX = 12

    def __init__(self, scenario: Scenario, layout: Layout, spec: ViewSpec = ViewSpec(), *, robots: int = 8,
                 humans: int = 4, rewards: Rewards = Rewards(), holdout: float = 0.2,
                 render_mode: str | None = None, distances: DistanceMaps | None = None, keep_log: bool = False):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.scenario, self.layout, self.view_spec = scenario, layout, spec
        self.robots, self.humans, self.rewards, self.holdout = robots, humans, rewards, holdout
        self.render_mode = render_mode
        self.distances = distances or DistanceMaps(layout.free)
        self.view = EgocentricView(layout.free, self.distances, spec)
        self.cells = main_region(layout)
        if len(self.cells) < 2:
            raise InputError(f"{layout.source}: goal-conditioned navigation needs at least two connected free cells")
        self.step_s = 1.0 / scenario.robots.speed
        self.turn_s = scenario.robots.turn_s
        self.restart_s = Motion.of(scenario.robots).restart_s
        """with ``robots.accel``, a move from rest first takes this long, as in the simulator's stepwise robots"""
        self.heading = quarter_of(START_HEADING)
        self.moving: int | None = None
        """the heading of the last step's move (None: it stood)"""
        self.battery: Battery | None = None
        """the learner's, this world (``robots.battery``)"""
        self.charging: EnvCharging | None = None
        """the learner's way through a charge (``robots.battery`` on a layout with chargers)"""
        self.keep_log = keep_log
        self.stranded = False
        self.observation_space = spaces.Box(-1.0, 1.0, shape=(spec.size,), dtype=np.float32)
        self.action_space = spaces.Discrete(len(ACTIONS))
        self.world: World | None = None
        self.goal: Cell = self.cells[0]
        self.steps = self.budget = self.shortest = 0

    @property
    def cell(self) -> Cell:
        return self.world.traffic.position[LEARNER]

    def _new_world(self, start: Cell | None = None) -> None:
        """A fresh lifelong world seeded from the env's generator, the learner on *start* or a random free cell."""
        seed = int(self.np_random.integers(2 ** 31))
        try:
            world = World(training_scenario(self.scenario, self.robots, self.humans, seed), self.layout,
                          EventLog() if self.keep_log else DiscardLog(), None)
            world.start()
        except ValueError as err:
            raise InputError(f"{self.layout.source}: training world: {err}") from None
        spots = [c for c in self.cells if c not in world.traffic.holder]
        if start is None:
            start = spots[int(self.np_random.integers(len(spots)))]
        elif start not in spots:
            raise ValueError(f"start {start} must be a free cell of the main region that no agent holds")
        world.traffic.place(LEARNER, start)
        self.world = world
        self.heading, self.moving = quarter_of(START_HEADING), None
        battery = self.scenario.robots.battery
        if battery is not None:
            self.battery = Battery(battery, world.env)
            if self.layout.chargers:
                self.charging = EnvCharging(world.chargers, world.log, {LEARNER: self.battery})

    def draw_goal(self, start: Cell) -> Cell:
        """A random goal in the main region, not *start*, the pair not held out."""
        while True:
            goal = self.cells[int(self.np_random.integers(len(self.cells)))]
            if goal != start and not held_out(start, goal, self.holdout):
                return goal

    def observation(self) -> np.ndarray:
        t = self.world.traffic
        return self.view.observe([Ask(LEARNER, self.cell, self.goal)], t.holder, t.humans)[0]

    def _info(self) -> dict:
        info = {"cell": self.cell, "goal": self.goal, "shortest": self.shortest}
        if self.battery is not None:
            info["soc"] = self.battery.soc()
        if self.charging is not None:
            info["charge"] = self.charging.state(LEARNER)
        return info

    def _flat(self) -> bool:
        """Whether the learner's battery is empty now."""
        return self.battery is not None and self.battery.level() <= 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start a trip from the learner's cell; with *seed*, or after running flat, in a fresh world (a full battery).

        ``options["goal"]`` sets the goal; ``options["start"]`` the learner's
        cell, in a fresh world only (with *seed*, or at the first reset).
        """
        super().reset(seed=seed)
        options = options or {}
        fresh = seed is not None or self.world is None or self.stranded
        if "start" in options and not fresh:
            raise ValueError("options['start'] needs a fresh world: reset with a seed")
        if fresh:
            self._new_world(tuple(options["start"]) if "start" in options else None)
            self.stranded = False
        goal = options.get("goal")
        if goal is not None:
            goal = tuple(goal)
            if goal not in self.cells or goal == self.cell:
                raise ValueError(f"goal {goal} must be a free cell of the main region other than {self.cell}")
        self.steps = 0
        goal = goal or self.draw_goal(self.cell)
        self._leg(goal if self.charging is None else self.charging.new_trip(LEARNER, goal))
        if self.charging is not None:
            self._charge_step("wait")  # at low already: the charger first
        return self.observation(), self._info()

    def _leg(self, goal: Cell) -> None:
        """Drive to *goal* from here: its shortest length, and a step budget for it from this step on."""
        self.goal = goal
        self.shortest = self.distances.distance(self.cell, goal)
        self.budget = self.steps + StepwiseRouter.budget_factor * self.shortest + StepwiseRouter.budget_slack

    def _charge_step(self, event: str) -> str:
        """The learner on through a charge (due: the charger is its goal; on it: the charge runs now); the event."""
        step, goal = self.charging.update(LEARNER, self.cell, self.goal)
        if step == "charge_start":
            env = self.world.env
            start = env.now
            env.run(until=self.charging.ends(LEARNER))
            end = start + math.ceil((env.now - start) / self.step_s - 1e-9) * self.step_s
            if end > env.now:
                env.run(until=end)  # on to the next tick
            step, goal = self.charging.update(LEARNER, self.cell, goal)
            event = "charge"
        if goal != self.goal:
            self._leg(goal)
        return event

    def step(self, action):
        """One tick: the learner's move (refused into a taken cell), then the world runs to the next tick."""
        if not self.action_space.contains(action):
            raise ValueError(f"action must be 0..{self.action_space.n - 1}, got {action!r}")
        w, rw = self.world, self.rewards
        dmap = self.distances.to(self.goal)
        cell = self.cell
        before = int(dmap[cell[1], cell[0]])
        event = "wait"
        start = w.env.now
        if int(action) != WAIT:
            dx, dy = MOVES[int(action)]
            nxt = (cell[0] + dx, cell[1] + dy)
            event = "wall" if not self.layout.is_free(nxt) else self._drive(nxt, HEADINGS[(dx, dy)] // 90)
        self.moving = self.heading if event == "move" else None
        ticks = math.ceil((w.env.now - start + self.step_s) / self.step_s - 1e-9)  # the turn, then the move's tick
        w.env.run(until=start + ticks * self.step_s)
        if self._flat():
            event = "battery_empty"
        self.steps += 1
        x, y = self.cell
        near = w.traffic.nearest_human((x, y)) is not None
        reward = rw.progress * (before - int(dmap[y, x])) - rw.step * ticks - rw.wall * (event == "wall") \
            - rw.blocked * (event == "blocked") - rw.human * near - rw.battery_empty * (event == "battery_empty")
        self.stranded = event == "battery_empty"
        if self.stranded:
            w.log.add(w.env.now, "battery_empty", LEARNER, x, y, value=self.battery.soc())
        working = self.charging is None or self.charging.state(LEARNER) == WORK
        reached = (x, y) == self.goal and not self.stranded and working
        terminated = reached or self.stranded
        reward += rw.goal * reached
        if self.charging is not None and not terminated:
            event = self._charge_step(event)
        truncated = not terminated and self.steps >= self.budget
        info = self._info() | {"event": event, "near_human": near}
        return self.observation(), float(reward), terminated, truncated, info

    def _drive(self, nxt: Cell, heading: int) -> str:
        """Turn to *heading* (and speed up from rest), then move into the free neighbour *nxt* (metered): the event."""
        self._turn(heading)
        if self.restart_s and heading != self.moving:  # a run from rest: its speed-up first
            self.world.env.run(until=self.world.env.now + self.restart_s)
        if self._flat():
            return "battery_empty"  # ran flat while turning: it stays
        if not self.world.traffic.step(LEARNER, nxt):
            return "blocked"
        if self.battery is not None:
            try:
                self.battery.moved()
            except Stranded:
                return "battery_empty"
        return "move"

    def _turn(self, heading: int) -> None:
        """Turn the learner on the spot to *heading* (0..3), the world running ``turn_s`` per 90 degrees."""
        q = quarters(self.heading, heading)
        self.heading = heading
        if q and self.turn_s:
            self.world.env.run(until=self.world.env.now + q * self.turn_s)

    def render(self):
        """``ansi``: ``#`` blocked, ``.`` free, ``r`` robot, ``h`` human, ``G`` goal, ``A`` learner;
        ``rgb_array``: the same in colour."""
        if self.render_mode is None or self.world is None:
            return None
        t = self.world.traffic
        rows = [["." if f else "#" for f in row] for row in self.layout.free]
        for (x, y), agent in t.holder.items():
            rows[y][x] = "h" if agent in t.humans else "r"
        rows[self.goal[1]][self.goal[0]] = "G"
        rows[self.cell[1]][self.cell[0]] = "A"
        if self.render_mode == "ansi":
            return "\n".join("".join(r) for r in rows) + "\n"
        colours = {"#": (0, 0, 0), ".": (255, 255, 255), "r": (150, 150, 150), "h": (214, 39, 40),
                   "G": (46, 160, 67), "A": (31, 119, 180)}
        img = np.array([[colours[c] for c in row] for row in rows], dtype=np.uint8)
        return img.repeat(self.CELL_PX, axis=0).repeat(self.CELL_PX, axis=1)


GOAL_ENV_ID = "warehouse_ops/GoalNav-v0"
"""Gymnasium id: ``gymnasium.make(GOAL_ENV_ID, scenario=scenario, layout=layout)``."""
if GOAL_ENV_ID not in gym.registry:
    gym.register(id=GOAL_ENV_ID, entry_point=GoalNavEnv)
