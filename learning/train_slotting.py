"""``warehouse-ops train slotting``: train the max-space Q-table on a scenario's layout and write its files.

Into the folder: ``qtable.npz`` and ``policy.json`` (the table and its state
encoding, read by ``run --slotting maxspace-q --policy DIR``), ``curves.csv``
(one row per episode) and ``report.html`` (the training report).
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from warehouse_ops import __version__
from warehouse_ops.distances import DistanceMaps
from warehouse_ops.errors import InputError
from warehouse_ops.layout import Cell, Layout
from warehouse_ops.slotting.qfile import save_qtable, state_spec

from .arguments import parse_overrides
from .qslot import Args, auto_space_reward, check_args, greedy_route, is_best, train
from .slotting_env import SlottingEnv


@dataclass
class SlotTraining:
    """What a training leaves behind."""
    args: Args
    space_reward: float
    curves: pd.DataFrame
    route: list[Cell]
    slot: int | None
    best: bool
    shortest: int
    wall_time_s: float

    @property
    def first_greedy_win(self) -> int | None:
        """The first episode after which the greedy route from the dock stored in a best slot."""
        hit = self.curves[self.curves["greedy_win"]]
        return int(hit["episode"].iloc[0]) if len(hit) else None


def initial_free(scenario, layout: Layout) -> np.ndarray:
    """Each slot's free space at the start of a run: capacity minus the initial stock (as World stocks it)."""
    capacity = np.array([s.capacity for s in layout.slots], dtype=np.int64)
    return capacity - (capacity * scenario.storage.initial_fill).astype(np.int64)


def shortest_to_best(env: SlottingEnv) -> int:
    """Moves from the dock to the nearest access cell of a slot with the most free space (-1: none)."""
    best = env.best_free(env.starts[0], env.initial_free)
    dist = DistanceMaps(env.layout.free).to(env.starts[0])
    trips = [int(dist[s.access[1], s.access[0]]) for i, s in enumerate(env.layout.slots)
             if env.initial_free[i] == best]
    trips = [t for t in trips if t >= 0]
    return min(trips) if trips else -1


def train_slotting(scenario, layout: Layout, folder: Path, episodes: int | None = None,
                   overrides: list[str] | None = None, progress: bool = False) -> SlotTraining:
    """Train on *layout* at the scenario's seed and write every output into *folder*."""
    args = parse_overrides(overrides or [], Args(seed=scenario.seed))
    if episodes is not None:
        args = replace(args, episodes=episodes)
    if args.episodes < 1:
        raise InputError(f"--episodes: must be at least 1, got {args.episodes}")
    try:
        check_args(args)
    except ValueError as err:
        raise InputError(f"--arg {err}") from None
    free = initial_free(scenario, layout)
    try:
        env = SlottingEnv(layout, free)
    except ValueError as err:
        raise InputError(str(err)) from None
    space_reward = args.space_reward or auto_space_reward(env)
    env = SlottingEnv(layout, free, space_reward=space_reward)
    started = time.perf_counter()
    q, curves = train(args, env, progress=progress)
    wall = time.perf_counter() - started
    route, slot = greedy_route(q, env)
    result = SlotTraining(args, space_reward, curves, route, slot, is_best(env, slot), shortest_to_best(env), wall)

    save_qtable(folder, q, free, asdict(args), state_spec(env.grid, space_reward, env.starts))
    curves.to_csv(folder / "curves.csv", index=False)
    write_report(folder / "report.html", scenario, env, result)
    return result


def write_report(path: Path, scenario, env: SlottingEnv, result: SlotTraining) -> None:
    """The training report: curves, the learned route on the map with each slot's free space."""
    from warehouse_ops.report.training import write_slotting_report
    slots, last = env.layout.slots, result.curves.iloc[-1]
    goal = slots[result.slot].rack if result.slot is not None else result.route[-1]
    meta = {"policy": "maxspace-q (Q-table)", "scenario": scenario.name, "seed": result.args.seed,
            "episodes": len(result.curves), "steps": int(result.curves["steps"].sum()),
            "space_reward": result.space_reward, "wall_time_s": result.wall_time_s, "version": __version__,
            "win_rate": float(last["win_rate"]), "win_ma": float(last["win_ma"]),
            "stored": result.slot is not None, "best": result.best, "route_moves": len(result.route) - 1,
            "slot": slots[result.slot].id if result.slot is not None else None,
            "slot_free": int(env.initial_free[result.slot]) if result.slot is not None else None,
            "best_free": env.best_free(env.starts[0], env.initial_free), "shortest": result.shortest,
            "first_greedy_win": result.first_greedy_win}
    labels = {s.rack: str(int(f)) for s, f in zip(slots, env.initial_free)}
    write_slotting_report(path, result.curves, env.layout.free, result.route, env.starts[0], goal, labels, meta,
                          asdict(result.args))


def summary(name: str, result: SlotTraining) -> str:
    """One line for the terminal."""
    last = result.curves.iloc[-1]
    if result.slot is None:
        where = "does not store the object"
    else:
        best = "a slot with the most space" if result.best else "NOT a slot with the most space"
        where = (f"stores in {best} in {len(result.route) - 1} moves (shortest {result.shortest})")
    return (f"{name}: {len(result.curves)} episodes, win rate {last['win_rate']:.2f} "
            f"(last {result.args.ma_window}: {last['win_ma']:.2f}); the greedy route from the dock {where}; "
            f"{result.wall_time_s:.1f} s wall")
