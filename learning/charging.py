"""Charging in the training environments: the simulator's chargers and rules for the battery robots an env steers.

The simulator's robots charge by :func:`warehouse_ops.energy.recharge`, a
SimPy process; an env's robots move by the policy's actions instead, so
:class:`EnvCharging` walks each robot through the same steps one tick at a
time, with the simulator's own pieces: :meth:`Battery.due
<warehouse_ops.energy.Battery.due>` (at or below ``low``), the layout's
:class:`~warehouse_ops.energy.Chargers` (the nearest free one, else the first
of all to come free; one robot each), :func:`~warehouse_ops.energy.start_charge`
and :func:`~warehouse_ops.energy.end_charge` (``charge_per_s`` up to ``high``,
logged as the simulator logs them). An env's robots have no task (they drain
``idle_per_s`` all the time off a charger), so they are due as an idle robot
in the simulator is: the moment the charge reaches ``low``.

A robot's state: ``work`` (on its trip), ``queue`` (all chargers taken: it
waits where it stands for the first to come free), ``to_charger`` (the
policy drives it to its charger: that is its goal now), ``charging`` (on the
charger until ``high``); then it resumes its trip's goal.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from warehouse_ops.energy import Battery, Chargers, end_charge, start_charge
from warehouse_ops.layout import Cell

WORK, QUEUE, TO_CHARGER, CHARGING = "work", "queue", "to_charger", "charging"
HELD = (QUEUE, CHARGING)
"""States in which the env holds the robot where it stands (the policy's action is ignored)."""


@dataclass
class Plug:
    """One robot's way through a charge."""
    state: str = WORK
    trip_goal: Cell | None = None
    """the goal it resumes after charging"""
    order: list[int] = field(default_factory=list)
    requests: list = field(default_factory=list)
    """its requests: while it queues, one per charger (:meth:`Chargers.request`); then the granted one"""
    charger: int | None = None
    end: object = None
    """the world's event at which its charge ends"""
    done: bool = False
    """set when the charge has ended (by the world's clock); :meth:`EnvCharging.update` then resumes the trip"""


class EnvCharging:
    """The chargers of an env's world and the charging state of each battery robot it steers."""

    def __init__(self, chargers: Chargers, log, batteries: dict[str, Battery]):
        self.chargers = chargers
        self.log = log
        self.batteries = batteries
        self.plugs = {agent: Plug() for agent in batteries}

    def state(self, agent: str) -> str:
        return self.plugs[agent].state

    def ends(self, agent: str):
        """The world's event at which *agent*'s charge ends (charging)."""
        return self.plugs[agent].end

    def held(self, agent: str) -> bool:
        """Whether the env holds *agent* where it stands this tick (queueing for, or on, a charger)."""
        return self.plugs[agent].state in HELD

    def new_trip(self, agent: str, goal: Cell) -> Cell:
        """*agent* starts a trip to *goal*: the goal to drive to now (on its way to a charger, still the charger)."""
        plug = self.plugs[agent]
        if plug.state == WORK:
            return goal
        plug.trip_goal = goal
        return self.chargers.cells[plug.charger] if plug.state == TO_CHARGER else goal

    def update(self, agent: str, cell: Cell, goal: Cell) -> tuple[str | None, Cell]:
        """Take *agent* (on *cell*, driving to *goal*) one step on through a charge: (the step taken, its goal now).

        Steps: ``queue`` (it became due and every charger is taken),
        ``to_charger`` (it became due, or a charger came free: the goal is
        that charger), ``charge_start`` (it stands on its charger: charging
        to ``high``, by the world's clock), ``resume`` (the charge has ended:
        the goal is its trip's again); None: nothing changed.
        """
        plug = self.plugs[agent]
        became_due = plug.state == WORK and self.batteries[agent].due()
        if became_due:
            plug.order, plug.requests = self.chargers.request(cell)
            if not plug.requests:
                return None, goal  # no charger it can reach: it drains on
            plug.trip_goal, plug.state = goal, QUEUE
        if plug.state == QUEUE:
            got = self.chargers.granted(plug.order, plug.requests)
            if got is None:
                return (QUEUE if became_due else None), goal
            plug.charger, request = got
            plug.requests, plug.state = [request], TO_CHARGER
            return TO_CHARGER, self.chargers.cells[plug.charger]
        if plug.state == TO_CHARGER and cell == self.chargers.cells[plug.charger]:
            plug.state = CHARGING
            battery = self.batteries[agent]
            seconds = start_charge(battery, self.log, agent, cell)
            plug.end = battery.env.timeout(seconds)
            plug.end.callbacks.append(lambda _event: self._end(agent, cell))
            return "charge_start", goal
        if plug.state == CHARGING and plug.done:
            self.plugs[agent] = Plug()
            return "resume", plug.trip_goal
        return None, goal

    def _end(self, agent: str, cell: Cell) -> None:
        """The charge is at ``high``: ``charge_end``, and the charger goes to the next in line."""
        plug = self.plugs[agent]
        end_charge(self.batteries[agent], self.log, agent, cell)
        self.chargers.slots[plug.charger].release(plug.requests.pop())
        plug.done = True

    def drop(self, agent: str) -> None:
        """*agent* ran flat: its requests (queueing, or for its charger on the way there) are withdrawn."""
        plug = self.plugs[agent]
        if plug.requests:
            self.chargers.withdraw(plug.order if plug.state == QUEUE else [plug.charger], plug.requests, None)
        plug.requests = []
