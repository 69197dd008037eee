"""Gymnasium views of the warehouse model for learning: a thin adapter, not a second simulator.

:class:`NavEnv` is one robot navigating a :class:`warehouse_ops.layout.Layout`
(the same grid the discrete-event simulation runs on), with the layout's own
free cells and its move order :data:`warehouse_ops.layout.NEIGHBOURS`.
"""
from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from warehouse_ops.distances import components
from warehouse_ops.layout import NEIGHBOURS, Cell, Layout

ACTIONS = ("north", "south", "west", "east")  # the order of layout.NEIGHBOURS
MODES = ("paper",)


class NavEnv(gym.Env):
    """One robot drives from a start cell to a goal cell on a warehouse layout.

    ``mode="paper"`` is the set-up of the paper's Algorithm 1 (Table I):

    * start: the upper-left free cell (the first in row-major order); goal: the
      lower-right free cell (the last); ``reset(options={"start": (x, y)})``
      starts an episode elsewhere (exploring starts);
    * actions: ``Discrete(4)``, north, south, west, east (``ACTIONS``);
    * rewards: a move into a wall, rack or off the grid: -1, and the episode
      ends (the robot stays where it was); a free move: 0; entering the goal:
      +1, and the episode ends;
    * observation: the qmaze-style flattened grid, float32 of shape
      ``(height * width,)`` in row-major order: 1.0 a free cell, 0.0 a blocked
      one, ``AGENT`` (0.5) the robot's cell. The goal is fixed, so it is not
      marked;
    * truncation: after ``max_steps`` moves (default: the number of grid
      cells, 64 on the 8x8 map; a walk longer than that must loop).

    ``info`` holds ``cell`` (the robot's cell) and, after a step, ``event``:
    ``"move"``, ``"wall"`` or ``"goal"``.
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}
    AGENT = 0.5
    """observation value of the robot's cell"""
    CELL_PX = 16
    """pixels per cell in ``rgb_array`` frames"""

    def __init__(self, layout: Layout, mode: str = "paper", *, max_steps: int | None = None,
                 render_mode: str | None = None):
        if mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        cells = layout.free_cells
        if len(cells) < 2:
            raise ValueError(f"{layout.source}: navigation needs at least two free cells")
        start, goal = cells[0], cells[-1]
        label = components(layout.free)
        if label[start[1], start[0]] != label[goal[1], goal[0]]:
            raise ValueError(f"{layout.source}: the goal {goal} cannot be reached from the start {start}")
        self.layout = layout
        self.mode = mode
        self.start, self.goal = start, goal
        self.max_steps = max_steps or layout.width * layout.height
        self.render_mode = render_mode
        self._grid = layout.free.astype(np.float32).ravel()
        self.observation_space = spaces.Box(0.0, 1.0, shape=self._grid.shape, dtype=np.float32)
        self.action_space = spaces.Discrete(len(NEIGHBOURS))
        self.cell: Cell = self.start
        self.steps = 0

    def observation(self, cell: Cell) -> np.ndarray:
        """The observation with the robot at *cell* (a new array)."""
        obs = self._grid.copy()
        obs[cell[1] * self.layout.width + cell[0]] = self.AGENT
        return obs

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Put the robot on the start cell, or on ``options["start"]``."""
        super().reset(seed=seed)
        start = tuple((options or {}).get("start", self.start))
        if not self.layout.is_free(start) or start == self.goal:
            raise ValueError(f"start {start} must be a free cell other than the goal {self.goal}")
        self.cell, self.steps = start, 0
        return self.observation(self.cell), {"cell": self.cell}

    def step(self, action):
        """Move one cell; see the class docstring for rewards and endings."""
        if not self.action_space.contains(action):
            raise ValueError(f"action must be 0..{self.action_space.n - 1}, got {action!r}")
        dx, dy = NEIGHBOURS[int(action)]
        nxt = (self.cell[0] + dx, self.cell[1] + dy)
        self.steps += 1
        if not self.layout.is_free(nxt):
            reward, terminated, event = -1.0, True, "wall"
        else:
            self.cell = nxt
            reached = nxt == self.goal
            reward, terminated, event = (1.0, True, "goal") if reached else (0.0, False, "move")
        truncated = not terminated and self.steps >= self.max_steps
        return self.observation(self.cell), reward, terminated, truncated, {"cell": self.cell, "event": event}

    def render(self):
        """``ansi``: the grid as text (``#`` blocked, ``.`` free, ``G`` goal, ``A`` robot);
        ``rgb_array``: an image (white free, black blocked, green goal, blue robot)."""
        if self.render_mode == "ansi":
            rows = [["." if f else "#" for f in row] for row in self.layout.free]
            rows[self.goal[1]][self.goal[0]] = "G"
            rows[self.cell[1]][self.cell[0]] = "A"
            return "\n".join("".join(r) for r in rows) + "\n"
        if self.render_mode == "rgb_array":
            img = np.where(self.layout.free[..., None], 255, 0).astype(np.uint8).repeat(3, axis=2)
            img[self.goal[1], self.goal[0]] = (46, 160, 67)
            img[self.cell[1], self.cell[0]] = (31, 119, 180)
            return img.repeat(self.CELL_PX, axis=0).repeat(self.CELL_PX, axis=1)
        return None


ENV_ID = "warehouse_ops/Nav-v0"
"""Gymnasium id: ``gymnasium.make(ENV_ID, layout=layout)``."""
if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point=NavEnv)
