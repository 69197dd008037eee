"""``maxspace-q``: the paper's max-space Q-table as the simulator's slotting policy, learning on as stock moves.

A put-away asks the table where to go: the greedy route from the dock's cell
(the state the object starts in) ends by storing it in a slot, and that slot
is the answer. :attr:`MaxSpaceQ.route` keeps that route; the robot itself
drives by the run's routing policy (with ``astar`` a shortest path too).

**Online learning.** The reward of storing in a slot is its current free
space times the table's ``space_reward``, and a slot without room for the
delivery is an obstacle (``WALL``), so the rewards change with every
put-away, pick and delivery size. Before each decision the table takes
Q-updates for what changed since the last one (:func:`qgrid.settle`: the
paper's update with alpha = 1 over the known, deterministic grid, from the
changed slots outwards, until no value moves), so it decides on a table that
is exact for the stock of that moment. A slot that lost reward first has the
states whose greedy route led into it reset to a lower bound
(:func:`qgrid.basin`), so their values rise again to the truth instead of
crawling down from a stale one. The trained table is the starting point; if
it is far off (trained on other stock), the updates start again from the
lower bound, which always converges.

It never chooses a full or unreachable slot: the route is a chain of real
moves from the dock, it can only end in a slot through that slot's access
cell, and a slot without room is checked once more before it is returned.
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..layout import Cell
from .base import SlotContext, register
from .qfile import load_qtable
from .qgrid import SlotGrid, basin, lower_bound, settle, slot_rewards


@register("maxspace-q")
class MaxSpaceQ:
    """The reachable slot with room that the Q-table's greedy route from the dock stores in."""

    def __init__(self, context: SlotContext, policy_dir: str | None = None):
        if policy_dir is None:
            raise InputError("slotting maxspace-q needs --policy DIR: a folder written by "
                             "'warehouse-ops train slotting --scenario ...' on this layout")
        self.ctx = context
        self.grid = SlotGrid(context.distances.free, context.storage.slots)
        table = load_qtable(policy_dir, self.grid)
        self.space_reward = table.space_reward
        self.q = table.q
        self.reward = slot_rewards(table.free, 1, self.space_reward)
        self.low = lower_bound(self.grid)
        self.restarts = 0
        self.rounds = 0
        self.route: list[Cell] = []
        self._settle(self.grid.free_states)

    def _settle(self, states: np.ndarray) -> None:
        """Q-updates from *states* until consistent; from the lower bound if that does not converge in time.

        ``rounds`` counts the rounds of the last update, ``restarts`` the starts from the lower bound.
        """
        self.rounds = settle(self.grid, self.q, self.reward, states, max_rounds=len(self.grid.free_states))
        if self.rounds is None:
            self.restarts += 1
            self.q[:] = self.low
            self.rounds = settle(self.grid, self.q, self.reward, self.grid.free_states)

    def learn(self, reward: np.ndarray) -> None:
        """Take the Q-updates that make the table consistent with the slots' new rewards."""
        changed = np.nonzero(reward != self.reward)[0]
        self.rounds = 0
        if not changed.size:
            return
        states = [self.grid.access[changed]]
        lower = changed[reward[changed] < self.reward[changed]]
        if lower.size:
            stale = basin(self.grid, self.q, lower)
            self.q[stale] = self.low
            states += [stale, self.grid.predecessors(stale)]
        self.reward = reward
        self._settle(np.concatenate(states))

    def choose(self, sku: str, qty: int, origin: Cell) -> int | None:
        free = self.ctx.storage.free_space()
        self.learn(slot_rewards(free, qty, self.space_reward))
        path, slot = self.grid.rollout(self.q, self.grid.state(origin))
        if slot is None or free[slot] < qty:
            self.route = []
            return None
        self.route = [self.grid.cell(s) for s in path]
        return slot
