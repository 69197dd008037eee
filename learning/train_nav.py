"""``warehouse-ops train nav``: train the navigation DQN on a scenario's grid and write its files.

``--arg mode=paper`` (the default) trains the paper's fixed-goal DQN
(:mod:`learning.dqn`); ``--arg mode=goal`` a goal-conditioned routing policy
(:mod:`learning.goal_dqn`) for ``--routing dqn``. Into the folder: ``model.pt``
and ``policy.json`` (the checkpoint), ``curves.csv`` (one row per epoch, or
per trip in goal mode), ``evals.csv`` (goal mode: the greedy evaluations) and
``report.html`` (the training report).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, fields, replace
from pathlib import Path

import pandas as pd

from warehouse_ops import __version__
from warehouse_ops.distances import DistanceMaps
from warehouse_ops.errors import InputError
from warehouse_ops.layout import Layout

from .arguments import parse_overrides
from .checkpoints import load_checkpoint, save_checkpoint
from .dqn import Args, greedy_path, train
from .envs import NavEnv


@dataclass
class NavTraining:
    """What a training leaves behind."""
    args: Args
    curves: pd.DataFrame
    path: list
    shortest: int
    wall_time_s: float

    @property
    def solved_epoch(self) -> int | None:
        """The epoch whose end met ``args.solved`` (None if none did, or with solved="none")."""
        column = {"start": "greedy_win", "every-cell": "optimal_cells"}.get(self.args.solved)
        if column is None:
            return None
        hit = self.curves[self.curves[column] >= 1] if column == "optimal_cells" else self.curves[self.curves[column]]
        return int(hit["episode"].iloc[0]) if len(hit) else None


def parse_args(overrides: list[str], base: Args | None = None) -> Args:
    """Args with ``KEY=VALUE`` overrides (YAML values), each checked against the field's type."""
    return parse_overrides(overrides, base or Args())


def train_nav(scenario, layout: Layout, folder: Path, episodes: int | None = None,
              overrides: list[str] | None = None, progress: bool = False, init: str | None = None) -> NavTraining:
    """Train on *layout* at the scenario's seed and write every output into *folder*.

    *init*: a checkpoint folder to start from (its map must be *layout*'s).
    """
    if mode_of(overrides or []) == "goal":
        from .train_routing import train_routing
        return train_routing(scenario, layout, folder, episodes, overrides, progress, init)
    args = parse_args(overrides or [], Args(seed=scenario.seed))
    if episodes is not None:
        args = replace(args, episodes=episodes)
    if args.episodes < 1:
        raise InputError(f"--episodes: must be at least 1, got {args.episodes}")
    if args.double_dqn and not args.target_network:
        raise InputError("--arg double_dqn=true needs --arg target_network=true")
    try:
        env = NavEnv(layout)
    except ValueError as err:
        raise InputError(str(err)) from None
    start_model = None
    if init is not None:
        start_model, meta = load_checkpoint(init, env)
        args = replace(args, hidden=meta["network"]["hidden"])
    started = time.perf_counter()
    model, curves = train(args, env, progress=progress, init=start_model)
    wall = time.perf_counter() - started
    path = greedy_path(model, env)
    result = NavTraining(args, curves, path, DistanceMaps(layout.free).distance(env.start, env.goal), wall)

    save_checkpoint(folder, model, args, env)
    curves.to_csv(folder / "curves.csv", index=False)
    from warehouse_ops.report.training import write_training_report
    last = curves.iloc[-1]
    meta = {"mode": "paper", "policy": "dqn (navigation)", "scenario": scenario.name, "seed": args.seed,
            "epochs": len(curves), "steps": int(curves["steps"].sum()), "wall_time_s": wall, "version": __version__,
            "solved_rule": args.solved, "solved_epoch": result.solved_epoch, "reached": path[-1] == env.goal,
            "path_moves": len(path) - 1, "shortest": result.shortest,
            "optimal_cells": float(last["optimal_cells"])}
    write_training_report(folder / "report.html", curves, layout.free, path, env.start, env.goal, meta,
                          {f.name: getattr(args, f.name) for f in fields(args)})
    return result


def mode_of(overrides: list[str]) -> str:
    """The ``mode`` the ``--arg`` overrides ask for (the last one wins; default paper)."""
    mode = "paper"
    for item in overrides:
        key, sep, value = item.partition("=")
        if sep and key.strip() == "mode":
            mode = value.strip()
    return mode


def summary(name: str, result) -> str:
    """One line for the terminal."""
    if not isinstance(result, NavTraining):
        return result.summary(name)
    solved = (f"solved ({result.args.solved}) at epoch {result.solved_epoch}" if result.solved_epoch
              else f"not solved ({result.args.solved}) in {len(result.curves)} epochs")
    goal = "reaches the goal" if result.curves["greedy_win"].iloc[-1] else "does not reach the goal"
    return (f"{name}: {solved}; greedy policy {goal} from the start ({len(result.path) - 1} moves, shortest "
            f"{result.shortest}), shortest path from {result.curves['optimal_cells'].iloc[-1]:.0%} of cells; "
            f"{result.wall_time_s:.1f} s wall")
