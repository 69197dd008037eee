"""Gymnasium view of the paper's maximum-available-space model over a warehouse layout (a thin adapter).

:class:`SlottingEnv` carries one object from a dock cell to a storage slot of
a :class:`warehouse_ops.layout.Layout`, with the transitions and rewards of
:mod:`warehouse_ops.slotting.qgrid`, the same ones the simulator's
``maxspace-q`` policy learns on.
"""
from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from warehouse_ops.distances import components
from warehouse_ops.layout import Cell, Layout
from warehouse_ops.slotting.qgrid import MOVE, STEP, STORE, WALL, SlotGrid, slot_rewards

MODES = ("paper",)


def dock_cells(layout: Layout) -> list[Cell]:
    """The cells put-aways start from: the first cell of each inbound dock (as the simulator does)."""
    return [s.cells[0] for s in layout.stations_of("inbound")]


class SlottingEnv(gym.Env):
    """One object to store: from a dock to the slot with the most free space (the paper's Algorithm 2).

    ``mode="paper"`` is the set-up of Table III:

    * start: the first inbound dock's cell (the object, value 1);
      ``reset(options={"start": (x, y)})`` starts elsewhere, ``"free"`` sets
      the slots' free spaces (default: *free_space*, else their capacities);
    * actions: ``Discrete(4)``, north, south, west, east;
    * observation: ``Discrete(height * width)``, the object's cell as
      ``y * width + x``: the Q-table's state;
    * rewards: an open cell -1 and the episode goes on; a wall, obstacle,
      full slot or the grid's edge -100 and it ends (the object stays); storing
      in a slot, from the slot's access cell into its rack cell, gives
      *space_reward* x the slot's free space (1 x 100 for the paper's
      hundred-place cell) and ends it; that slot's free space then drops by one;
    * truncation: after ``max_steps`` moves (default: the number of cells).

    ``info`` holds ``cell``, and after a step ``event`` (``"move"``,
    ``"wall"``, ``"full"`` or ``"store"``); after a store also ``slot`` and
    ``win``: the slot had the most free space of the slots reachable from
    the start (the paper's goal).
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}
    CELL_PX = 16
    """pixels per cell in ``rgb_array`` frames"""

    def __init__(self, layout: Layout, free_space: np.ndarray | None = None, *, space_reward: float = 1.0,
                 mode: str = "paper", max_steps: int | None = None, render_mode: str | None = None):
        if mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.starts = dock_cells(layout)
        if not self.starts:
            raise ValueError(f"{layout.source}: the layout has no inbound dock 'D' for the object to start from")
        if not layout.slots:
            raise ValueError(f"{layout.source}: the layout has no storage slot 'R'")
        if space_reward <= 0:
            raise ValueError(f"space_reward must be positive, got {space_reward}")
        capacity = np.array([s.capacity for s in layout.slots], dtype=np.int64)
        self.initial_free = capacity if free_space is None else np.asarray(free_space, dtype=np.int64).copy()
        if self.initial_free.shape != capacity.shape:
            raise ValueError(f"free_space needs {len(capacity)} entries, got {self.initial_free.shape}")
        self.layout, self.mode = layout, mode
        self.grid = SlotGrid(layout.free, layout.slots)
        self.space_reward = float(space_reward)
        self.max_steps = max_steps or layout.width * layout.height
        self.render_mode = render_mode
        self._label = components(layout.free)
        self.observation_space = spaces.Discrete(self.grid.n_states)
        self.action_space = spaces.Discrete(4)
        self.free = self.initial_free.copy()
        self.start = self.starts[0]
        self.state = self.grid.state(self.start)
        self.steps, self.best = 0, None

    def reachable(self, start: Cell) -> np.ndarray:
        """Mask of the slots whose access cell can be reached from *start*."""
        label = self._label[start[1], start[0]]
        return np.array([self._label[s.access[1], s.access[0]] == label for s in self.layout.slots])

    def best_free(self, start: Cell, free: np.ndarray) -> int | None:
        """The most free space of a slot reachable from *start* with room for the object (None: none has)."""
        room = free[self.reachable(start) & (free >= 1)]
        return int(room.max()) if room.size else None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Put the object on the start cell (or ``options["start"]``), restore (or set) the free spaces."""
        super().reset(seed=seed)
        options = options or {}
        start = tuple(options.get("start", self.starts[0]))
        if not self.layout.is_free(start):
            raise ValueError(f"start {start} must be a free cell")
        free = np.asarray(options.get("free", self.initial_free), dtype=np.int64)
        if free.shape != self.initial_free.shape or (free < 0).any():
            raise ValueError(f"free must be {len(self.initial_free)} numbers >= 0")
        self.start, self.state, self.steps = start, self.grid.state(start), 0
        self.free = free.copy()
        self.best = self.best_free(start, self.free)
        return self.state, {"cell": start}

    def step(self, action):
        """Move, store or bump; see the class docstring for rewards and endings."""
        if not self.action_space.contains(action):
            raise ValueError(f"action must be 0..{self.action_space.n - 1}, got {action!r}")
        s, a = self.state, int(action)
        kind = self.grid.kind[s, a]
        self.steps += 1
        info: dict[str, Any] = {}
        if kind == MOVE:
            self.state = int(self.grid.next[s, a])
            reward, terminated, info["event"] = STEP, False, "move"
        elif kind == STORE and self.free[self.grid.slot[s, a]] >= 1:
            slot = int(self.grid.slot[s, a])
            reward = float(slot_rewards(self.free[slot], 1, self.space_reward))
            info.update(event="store", slot=slot, win=bool(self.free[slot] == self.best))
            self.free[slot] -= 1
            terminated = True
        else:
            reward, terminated, info["event"] = WALL, True, "full" if kind == STORE else "wall"
        info["cell"] = self.grid.cell(self.state)
        truncated = not terminated and self.steps >= self.max_steps
        return self.state, reward, terminated, truncated, info

    def render(self):
        """``ansi``: the grid as text (``#`` blocked, ``.`` free, ``S`` slot with room, ``X`` full slot,
        ``A`` the object); ``rgb_array``: an image (white free, black blocked, slots green by free space)."""
        cells = [(s.rack, self.free[i]) for i, s in enumerate(self.layout.slots)]
        x, y = self.grid.cell(self.state)
        if self.render_mode == "ansi":
            rows = [["." if f else "#" for f in row] for row in self.layout.free]
            for (rx, ry), free in cells:
                rows[ry][rx] = "S" if free > 0 else "X"
            rows[y][x] = "A"
            return "\n".join("".join(r) for r in rows) + "\n"
        if self.render_mode == "rgb_array":
            img = np.where(self.layout.free[..., None], 255, 0).astype(np.uint8).repeat(3, axis=2)
            top = max(int(self.free.max()), 1)
            for (rx, ry), free in cells:
                img[ry, rx] = (0, 80 + int(175 * free / top), 0)
            img[y, x] = (31, 119, 180)
            return img.repeat(self.CELL_PX, axis=0).repeat(self.CELL_PX, axis=1)
        return None


ENV_ID = "warehouse_ops/MaxSpace-v0"
"""Gymnasium id: ``gymnasium.make(ENV_ID, layout=layout)``."""
if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point=SlottingEnv)
