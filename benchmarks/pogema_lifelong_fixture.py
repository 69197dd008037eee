"""Record pogema's lifelong starts and goal sequences on wfi_warehouse; print them as JSON.

Runs inside pogema's own venv (``.venv-pogema``, as ``pogema_worker.py``); it
imports nothing from this project. The environment is the POGEMA benchmark's
``03-warehouse`` one (``on_target: restart``, ``collision_system: soft``,
``max_episode_steps: 256``, observation_type ``POMAPF``, default obs_radius)
on the map of ``data/lifelong/wfi_warehouse.yaml``. For each seed and agent
count it records the starts, then steps pogema's own ``BatchAStarAgent`` for
the whole episode and records every goal each agent was given on the way (the
first goal and each new one on arrival), and pogema's ``avg_throughput``.
Coordinates are pogema's (row, column), without its artificial border.

    .venv-pogema/bin/python benchmarks/pogema_lifelong_fixture.py MAP.yaml --seeds 0,1,2 --agents 32,192
"""
from __future__ import annotations

import argparse
import json
from importlib.metadata import version


def map_text(path: str) -> str:
    """The map of a one-entry ``name: |- rows`` yaml, read without a yaml library."""
    with open(path) as f:
        lines = f.read().splitlines()
    return "\n".join(line.strip() for line in lines[1:] if line.strip())


def record(grid_map: str, agents: int, seed: int) -> dict:
    """Starts, the goals each agent was given during one episode, and pogema's throughput."""
    from pogema import GridConfig, pogema_v0
    from pogema.a_star_policy import BatchAStarAgent

    env = pogema_v0(grid_config=GridConfig(
        map=grid_map, num_agents=agents, seed=seed, max_episode_steps=256, on_target="restart",
        collision_system="soft", observation_type="POMAPF"))
    obs, _ = env.reset(seed=seed)
    grid = env.unwrapped.grid
    r = env.unwrapped.grid_config.obs_radius
    unborder = lambda xy: [int(xy[0]) - r, int(xy[1]) - r]  # noqa: E731
    starts = [unborder(xy) for xy in grid.positions_xy]
    goals = [[unborder(xy)] for xy in grid.finishes_xy]
    policy = BatchAStarAgent()
    throughput = None
    while throughput is None:
        obs, rewards, _, truncated, infos = env.step(policy.act(obs))
        for i, xy in enumerate(grid.finishes_xy):
            if rewards[i]:  # reached its goal this step: it was given a new one (possibly the same cell)
                goals[i].append(unborder(xy))
        throughput = infos[0].get("metrics", {}).get("avg_throughput") if all(truncated) else None
    return {"seed": seed, "agents": agents, "starts": starts, "goals": goals, "avg_throughput": throughput}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("map", help="data/lifelong/wfi_warehouse.yaml")
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--agents", default="32,192")
    args = ap.parse_args(argv)
    grid_map = map_text(args.map)
    runs = [record(grid_map, int(n), int(s)) for s in args.seeds.split(",") for n in args.agents.split(",")]
    print(json.dumps({"source": "recorded from pogema (github.com/AIRI-Institute/pogema, Apache-2.0) by "
                      "benchmarks/pogema_lifelong_fixture.py", "pogema": version("pogema"), "numpy": version("numpy"),
                      "coordinates": "pogema (row, column), no border", "runs": runs}))


if __name__ == "__main__":
    main()
