"""Step pogema with random agents on a map file; print one JSON line of figures.

Runs inside pogema's own venv (``.venv-pogema``, made by ``make bench``), never
in the project's: pogema 1.4 pins old gymnasium and numpy releases. Started by
``benchmarks/pogema_speed.py``; it imports nothing from this project.

The map file has one row per line, ``.`` free and ``#`` blocked. The
environment is ``pogema_v0`` with ``on_target='restart'`` (lifelong: an agent
that reaches its target gets a new one), so agents keep moving for the whole
run. Every step gives each agent a uniformly random action out of pogema's
five (wait, up, down, left, right), drawn from a seeded numpy Generator.

Timing: only the ``env.step`` calls are timed (``step_s``; ``step_cpu_s`` their
CPU time, steadier on a machine busy with other work); drawing the actions
and reading positions for the move count (``env.grid.get_agents_xy()``, which
deep-copies them) happen outside the timed region. ``wall_s`` is the whole
stepping loop, bookkeeping included; ``reset_s`` the environment creation and
reset, not counted anywhere else.

Figures: ``agent_steps`` = agents x steps (pogema counts a wait, or a move
blocked by an obstacle or another agent, as a step); ``moves`` = agent-steps
after which the agent's position changed.

    python pogema_worker.py MAP [--agents 100] [--steps 2000] [--seed 0]
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from importlib.metadata import version


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("map", help="map file: rows of '.' (free) and '#' (blocked)")
    ap.add_argument("--agents", type=int, default=100)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--obs-radius", type=int, default=5)
    args = ap.parse_args(argv)

    import numpy as np
    from pogema import GridConfig, pogema_v0

    with open(args.map) as f:
        rows = [line.strip() for line in f if line.strip()]
    clock = time.perf_counter
    t0 = clock()
    env = pogema_v0(grid_config=GridConfig(
        map="\n".join(rows), num_agents=args.agents, seed=args.seed,
        max_episode_steps=args.steps + 1000, on_target="restart", obs_radius=args.obs_radius))
    env.reset(seed=args.seed)
    grid = env.unwrapped.grid
    reset_s = clock() - t0

    rng = np.random.default_rng(args.seed)
    n = args.agents
    step_s = step_cpu_s = 0.0
    moves = 0
    truncated_at = None
    before = grid.get_agents_xy()
    t_loop = clock()
    for i in range(args.steps):
        actions = rng.integers(0, 5, size=n).tolist()
        t0, c0 = clock(), time.process_time()
        _, _, terminated, truncated, _ = env.step(actions)
        step_s += clock() - t0
        step_cpu_s += time.process_time() - c0
        grid = env.unwrapped.grid  # the same object unless the env reset itself
        after = grid.get_agents_xy()
        moves += sum(a != b for a, b in zip(after, before))
        before = after
        if truncated_at is None and (all(truncated) or all(terminated)):
            truncated_at = i + 1  # should not happen: max_episode_steps > steps
    wall_s = clock() - t_loop

    agent_steps = n * args.steps
    out = {
        "pogema_version": version("pogema"), "numpy_version": np.__version__,
        "gymnasium_version": version("gymnasium"), "python": sys.version.split()[0],
        "agents": n, "steps": args.steps, "seed": args.seed,
        "map_rows": len(rows), "map_cols": max(len(r) for r in rows),
        "free_cells": sum(r.count(".") for r in rows),
        "agent_steps": agent_steps, "moves": moves,
        "step_s": step_s, "step_cpu_s": step_cpu_s, "wall_s": wall_s, "reset_s": reset_s,
        "steps_per_s": agent_steps / step_s, "moves_per_s": moves / step_s,
        "steps_per_cpu_s": agent_steps / step_cpu_s,
        "env_steps_per_s": args.steps / step_s, "episode_ended_at": truncated_at,
    }
    print(json.dumps(out), flush=True)
    return out


if __name__ == "__main__":
    main()
