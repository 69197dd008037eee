"""The LoRR output JSON, as the 2023 start kit writes it (and PlanViz reads it), and reading one back.

Keys, in the start kit's order: ``actionModel`` ("MAPF_T"), ``AllValid``
("Yes"/"No"), ``teamSize``, ``start`` ([row, column, "E"|"S"|"W"|"N"] per
agent), ``numTaskFinished``, ``sumOfCost`` and ``makespan`` (every agent
always has a task under roundrobin: agents x timesteps, and timesteps),
``actualPaths`` and ``plannerPaths`` (per agent, its actions joined by
commas), ``plannerTimes`` (seconds per timestep), ``errors`` ([agent, agent
or -1, timestep, message]), ``events`` (per agent, [task id, timestep,
"assigned"|"finished"]) and ``tasks`` ([task id, row, column]).
"""
from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from .. import limits
from ..errors import InputError, shown
from ..inputfiles import check_size
from .problem import Problem
from .rules import LETTERS, SYMBOLS, UNKNOWN, Replay

PATH_SYMBOLS = SYMBOLS + "T"
"""Action letters of a path string; ``T`` (planner late or silent) is an implicit wait."""
LOOKUP = np.full(256, UNKNOWN, dtype=np.uint8)
for _code, _letter in enumerate(PATH_SYMBOLS):
    LOOKUP[ord(_letter)] = min(_code, SYMBOLS.index("W"))
LATE = len(PATH_SYMBOLS) - 1
"""Planner code of a late timestep (written ``T``)."""


def path_strings(actions: np.ndarray) -> list[str]:
    """Each agent's action codes as the start kit's comma-separated string."""
    letters = np.frombuffer(PATH_SYMBOLS.encode(), dtype=np.uint8)[actions]
    out = np.full((actions.shape[0], max(2 * actions.shape[1] - 1, 0)), ord(","), dtype=np.uint8)
    out[:, 0::2] = letters
    return [row.tobytes().decode() for row in out]


def document(problem: Problem, actual: np.ndarray, planned: np.ndarray, times: list[float],
             replay: Replay) -> dict:
    """The output JSON of a run: *actual* and *planned* action codes (planned may hold :data:`LATE`)."""
    n, steps = actual.shape
    width = problem.width
    return {
        "actionModel": "MAPF_T",
        "AllValid": "No" if replay.errors else "Yes",
        "teamSize": n,
        "start": [[int(s) // width, int(s) % width, LETTERS[0]] for s in problem.starts],
        "numTaskFinished": replay.finished,
        "sumOfCost": n * steps,
        "makespan": steps if n else 0,
        "actualPaths": path_strings(actual),
        "plannerPaths": path_strings(planned),
        "plannerTimes": [float(s) for s in times],
        "errors": replay.errors,
        "events": replay.events,
        "tasks": replay.tasks,
    }


def write_output(path: Path, doc: dict) -> None:
    """The output JSON, compact (PlanViz and the start kit read any JSON layout)."""
    Path(path).write_text(json.dumps(doc, separators=(",", ":")) + "\n")


def read_output(path: str | Path) -> dict:
    """A LoRR output JSON, or a zip holding one (as the Benchmark-Archive ships its best solutions)."""
    path = Path(path)
    check_size(path, "lorr_output_bytes")
    try:
        if zipfile.is_zipfile(path):
            with zipfile.ZipFile(path) as z:
                names = [i for i in z.infolist() if i.filename.endswith(".json")]
                if len(names) != 1:
                    raise InputError(f"{path}: a zipped output holds one .json file, this one {len(names)}")
                info = names[0]
                limits.check("lorr_output_bytes", info.file_size, f"{path}: {info.filename} unzipped")
                limits.check("zip_ratio", info.file_size / max(info.compress_size, 1), f"{path}: {info.filename}")
                raw = z.read(info)
        else:
            raw = path.read_bytes()
        data = json.loads(raw)
    except (OSError, zipfile.BadZipFile) as err:
        raise InputError(f"{path}: cannot read: {getattr(err, 'strerror', None) or err}") from None
    except (ValueError, RecursionError):
        raise InputError(f"{path}: not valid JSON (a corrupt or foreign file)") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a JSON object (a LoRR output)")
    return data


def parse_paths(path: Path, paths, n: int) -> np.ndarray:
    """(agents, timesteps) action codes of an ``actualPaths`` list; unknown letters become :data:`UNKNOWN`."""
    if not isinstance(paths, list) or len(paths) != n or not all(isinstance(p, str) for p in paths):
        raise InputError(f"{path}: key actualPaths: expected {n} strings (one per agent of teamSize), got "
                         f"{shown(paths) if not isinstance(paths, list) else f'{len(paths)} entries'}")
    lengths = {len(p) for p in paths}
    if len(lengths) > 1:
        i = next(i for i, p in enumerate(paths) if len(p) != len(paths[0]))
        raise InputError(f"{path}: key actualPaths: agent {i} has {(len(paths[i]) + 1) // 2} actions, agent 0 "
                         f"{(len(paths[0]) + 1) // 2}: every agent acts every timestep")
    size = lengths.pop() if lengths else 0
    steps = (size + 1) // 2
    raw = np.frombuffer("".join(paths).encode("ascii", "replace"), dtype=np.uint8)  # one byte a letter
    grid = raw.reshape(n, size)
    commas = grid[:, 1::2] != ord(",")
    if commas.any():
        a, k = np.argwhere(commas)[0]
        raise InputError(f"{path}: key actualPaths: agent {a}: expected ',' between actions, at character "
                         f"{2 * k + 2}")
    return LOOKUP[grid[:, 0::2]]
