"""Check any team's LoRR output against its problem: replay every action and recount the tasks.

The output's ``start`` must be the problem's starts, ``actualPaths`` one
string of actions per agent, all of one length. Every timestep is checked
as the start kit checks it (:mod:`.rules`); an invalid timestep is replayed
as the start kit runs it (every robot waits) so that the recount goes on.
The output is valid when no timestep is invalid and its ``numTaskFinished``
(when given) equals the recount.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, shown
from .output import parse_paths, read_output
from .problem import Problem, read_problem
from .rules import LETTERS, Replay, replay


@dataclass
class Verdict:
    """The outcome of validating one output."""
    replay: Replay
    agents: int
    steps: int
    claimed: int | None
    """the output's own numTaskFinished"""

    @property
    def valid(self) -> bool:
        return not self.replay.errors and self.claimed in (None, self.replay.finished)

    def summary(self) -> str:
        """One line: valid or the first problem, and the tasks finished on replay."""
        r = self.replay
        counted = f"{r.finished} tasks finished in {self.steps} timesteps ({self.agents} agents)"
        if r.errors:
            a, b, t, message = r.errors[0]
            other = f" with agent {b}" if b >= 0 else ""
            return (f"invalid: agent {a} at timestep {t}: {message}{other} ({len(r.errors)} invalid timesteps); "
                    f"{counted} when every robot waits at an invalid timestep")
        if not self.valid:
            return f"invalid: numTaskFinished says {self.claimed}, the replay counts {r.finished}; {counted}"
        return f"valid: {counted}"


def start_orientations(path: Path, data: dict, problem: Problem) -> np.ndarray:
    """The agents' start orientations of an output, its start locations checked against the problem's."""
    start = data.get("start")
    n, width = problem.team_size, problem.width
    if not isinstance(start, list) or len(start) != n:
        raise InputError(f"{path}: key start: expected {n} entries [row, column, orientation], got "
                         f"{shown(start) if not isinstance(start, list) else len(start)}")
    orientations = np.zeros(n, dtype=np.int64)
    for i, (s, loc) in enumerate(zip(start, problem.starts.tolist())):
        ok = isinstance(s, list) and len(s) >= 3 and s[2] in LETTERS
        if not ok or s[:2] != [loc // width, loc % width]:
            raise InputError(f"{path}: key start, agent {i}: expected [{loc // width}, {loc % width}, E|S|W|N] "
                             f"(the problem's start), got {shown(s)}")
        orientations[i] = LETTERS.index(s[2])
    return orientations


def validate(output: str | Path, problem_path: str | Path) -> Verdict:
    """Replay the output file *output* on the problem *problem_path*."""
    output = Path(output)
    problem = read_problem(problem_path)
    data = read_output(output)
    team = data.get("teamSize")
    if team != problem.team_size:
        raise InputError(f"{output}: key teamSize: {shown(team)}, the problem {problem_path} has "
                         f"{problem.team_size}")
    orientations = start_orientations(output, data, problem)
    actions = parse_paths(output, data.get("actualPaths"), problem.team_size)
    claimed = data.get("numTaskFinished")
    if claimed is not None and (not isinstance(claimed, int) or isinstance(claimed, bool)):
        raise InputError(f"{output}: key numTaskFinished: expected a whole number, got {shown(claimed)}")
    return Verdict(replay(problem, actions, orientations), problem.team_size, actions.shape[1], claimed)
