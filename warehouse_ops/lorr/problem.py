"""A LoRR 2023 problem: the JSON naming its map, agent and task files, read into arrays.

Locations are linearised as in the competition: ``row * width + column``
(our cell ``(x, y)`` is ``(column, row)``). Only the ``roundrobin`` assignment
with one task revealed at a time (every 2023 main-round instance) is supported.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import limits
from ..errors import InputError, shown
from ..inputfiles import read_input, read_json_object
from ..layout import Cell, Layout, parse_movingai, parse_movingai_grid

KEYS = ("mapFile", "agentFile", "taskFile", "teamSize")
LORR_FREE = "ES"
"""Map symbols the competition adds to MovingAI's: emitter and service points, both free."""


@dataclass(frozen=True)
class Problem:
    """One problem: its grid, the agents' start locations and the task list, as linearised locations."""
    path: Path
    map_path: Path
    free: np.ndarray
    """(height, width) booleans: True where a robot may stand"""
    starts: np.ndarray
    """int64 start location of each agent (``teamSize`` of them)"""
    tasks: np.ndarray
    """int64 task locations in file order"""

    @property
    def width(self) -> int:
        return int(self.free.shape[1])

    @property
    def height(self) -> int:
        return int(self.free.shape[0])

    @property
    def team_size(self) -> int:
        return len(self.starts)

    def cell(self, location: int) -> Cell:
        """Our ``(x, y)`` cell of a linearised *location*."""
        return int(location) % self.width, int(location) // self.width

    def location(self, cell: Cell) -> int:
        """The linearised location of our cell ``(x, y)``."""
        return cell[1] * self.width + cell[0]

    def task(self, agent: int, k: int) -> int:
        """Location of *agent*'s *k*-th task under roundrobin: line ``k * teamSize + agent``, read cyclically."""
        return int(self.tasks[(k * self.team_size + agent) % len(self.tasks)])


def read_problem(path: str | Path) -> Problem:
    """Read and check a problem JSON and the files it names (paths relative to it)."""
    path = Path(path)
    data = read_json_object(path, "a LoRR problem JSON")
    missing = [k for k in KEYS if k not in data]
    if missing:
        raise InputError(f"{path}: missing key {', '.join(missing)} (a LoRR problem names {', '.join(KEYS)})")
    strategy = data.get("taskAssignmentStrategy", "roundrobin")
    if strategy != "roundrobin":
        raise InputError(f"{path}: key taskAssignmentStrategy: only 'roundrobin' is supported, got {shown(strategy)}")
    reveal = data.get("numTasksReveal", 1)
    if reveal != 1 or isinstance(reveal, bool):
        raise InputError(f"{path}: key numTasksReveal: only 1 is supported, got {shown(reveal)}")
    team = data["teamSize"]
    if not isinstance(team, int) or isinstance(team, bool) or team < 1:
        raise InputError(f"{path}: key teamSize: expected a positive whole number, got {shown(team)}")
    limits.check("robots", team, f"{path}: key teamSize")
    files = {}
    for key in ("mapFile", "agentFile", "taskFile"):
        if not isinstance(data[key], str) or not data[key]:
            raise InputError(f"{path}: key {key}: expected a file path, got {shown(data[key])}")
        files[key] = path.parent / data[key]
    free = read_map(files["mapFile"])
    starts = read_locations(files["agentFile"], free, "agent")
    if len(starts) < team:
        raise InputError(f"{files['agentFile']}: {len(starts)} start locations, fewer than teamSize {team} "
                         f"({path})")
    starts = starts[:team]
    _, first, counts = np.unique(starts, return_index=True, return_counts=True)
    if (counts > 1).any():
        i = int(np.sort(first[counts > 1])[0])
        raise InputError(f"{files['agentFile']}: two agents start at location {starts[i]}")
    tasks = read_locations(files["taskFile"], free, "task")
    if not len(tasks):
        raise InputError(f"{files['taskFile']}: no task")
    return Problem(path, files["mapFile"], free, starts, tasks)


def movingai_text(text: str) -> str:
    """A LoRR map's *text* as a plain MovingAI map: its ``E`` and ``S`` cells (free) as ``.``."""
    header, sep, body = text.partition("\nmap")
    return header + sep + body.translate({ord(c): "." for c in LORR_FREE})


def read_map(path: Path) -> np.ndarray:
    """The free cells of a LoRR map: MovingAI's format, with ``E`` and ``S`` free as ``.``."""
    rows, _ = parse_movingai_grid(movingai_text(read_input(path, "the map")), str(path))
    return np.array([[c == "." for c in row] for row in rows], dtype=bool)


def read_locations(path: Path, free: np.ndarray, what: str) -> np.ndarray:
    """The locations of an agents or tasks file (a count, then one location a line), each a free cell."""
    text = read_input(path, f"the {what} file")
    words = text.split()
    try:
        values = np.array([int(w) for w in words], dtype=np.int64)
    except ValueError:
        bad = next(w for w in words if not w.lstrip("-").isdigit())
        raise InputError(f"{path}: expected whole numbers (a count, then one location a line), got {shown(bad)}") from None
    if not len(values) or values[0] < 0 or values[0] > len(values) - 1:
        raise InputError(f"{path}: the first line must count the locations that follow ({len(values) - 1} do)")
    locations = values[1:1 + values[0]]
    flat = free.ravel()
    inside = (locations >= 0) & (locations < flat.size)
    ok = inside.copy()
    ok[inside] = flat[locations[inside]]
    if not ok.all():
        i = int(np.argmin(ok))
        where = "off the map" if not inside[i] else "a blocked cell"
        raise InputError(f"{path}: line {i + 2}: {what} location {locations[i]} is {where} "
                         f"({free.shape[1]} x {free.shape[0]} map)")
    return locations


def lorr_layout(problem: Problem) -> Layout:
    """The problem's grid as a simulator layout (slots and stations derived as for any MovingAI map).

    Every start and task must lie on the derived floor: free pockets cut off
    from the largest free region are walled off there, and robots cannot start in one.
    """
    rows = ["".join("." if f else "@" for f in row) for row in problem.free]
    text = f"type octile\nheight {problem.height}\nwidth {problem.width}\nmap\n" + "\n".join(rows) + "\n"
    layout = parse_movingai(text, str(problem.map_path), outbound_stations=1, inbound_stations=0)
    floor = layout.free.ravel()
    for what, locations in (("agent start", problem.starts), ("task", problem.tasks)):
        cut_off = ~floor[locations]
        if cut_off.any():
            i = int(np.argmax(cut_off))
            raise InputError(f"{problem.path}: {what} {i} at location {locations[i]} lies in a pocket cut off from "
                             f"the map's largest free region: the simulator cannot run it")
    return layout


def problem_layout(scenario) -> Layout:
    """The layout of a scenario in lorr mode: its problem's map, which ``layout.map`` must name."""
    problem = read_problem(scenario.path(scenario.orders.lorr.problem))
    given = scenario.layout.map
    same = given is not None and scenario.path(given).is_file() and scenario.path(given).samefile(problem.map_path)
    if not same:
        raise InputError(f"{scenario.where('layout')}: lorr mode runs on the problem's map: set layout.map to "
                         f"{problem.map_path}")
    return lorr_layout(problem)
