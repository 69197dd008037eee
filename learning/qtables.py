"""Multi-agent Q-learning with one Q-table per robot (the paper's Algorithm 3), CleanRL style: Args, seeding, loop.

Each episode, every robot in turn (in name order) looks at its state, picks
an action epsilon-greedily from its own table, acts, observes its reward and
next state, and updates its own table:

    Q(s, a) += alpha * (target - Q(s, a)),  target = r on arriving at a goal, else r + gamma * max_a' Q(s', a')

then the humans walk one tick. Paper values: the update factor alpha starts
at 0.03 and falls by 0.002 per episode down to 0.001, i.e.
``alpha(k) = max(0.001, 0.03 - 0.002 * (k - 1))`` in episode k = 1, 2, ...;
100 episodes. The state is the robot's local view
(:mod:`warehouse_ops.routing.local_view`); a table
(:class:`~warehouse_ops.routing.qtable_file.QTable`) holds only the states
visited (a sparse table).

    from learning.qtables import Args, train
    tables, curves = train(Args(seed=3), MultiRobotEnv(scenario))
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd

from warehouse_ops.routing import local_view
from warehouse_ops.routing.qtable_file import QTable
from warehouse_ops.routing.qtables import GreedyTables

from .multi_env import MultiRobotEnv, Rewards


@dataclass
class Args:
    seed: int = 1
    """root seed: numpy SeedSequence(seed) is spawned into the env (tasks, humans), exploration and test streams"""
    episodes: int = 100
    """episodes to train (the paper: 100)"""
    gamma: float = 0.90
    """discount factor (the paper gives none for Algorithm 3; 0.90 as in its Algorithm 1)"""
    alpha_start: float = 0.03
    """Q-value update factor in the first episode (the paper: 0.03)"""
    alpha_decay: float = 0.002
    """alpha falls by this much per episode (the paper: 0.002 x episode)"""
    alpha_min: float = 0.001
    """alpha's floor (the paper: 0.001, reached in episode 16)"""
    start_e: float = 1.0
    """each robot's exploration probability at its first decision"""
    end_e: float = 0.0
    """exploration floor (0: training ends greedy, so the paper's win rate can reach 1)"""
    epsilon_decay: float = 0.99
    """each robot's epsilon is multiplied by this after each of its decisions (the paper decays it per step and
    gives no rate; 0.99 leaves about 5% after 300 decisions, a handful of episodes on the paper's map)"""
    tasks: Literal["auto", "fixed", "random"] = "auto"
    """fixed: robot i from its home to outbound station i (the paper); random: random starts, and a new random goal
    on each arrival (lifelong trips); auto: fixed when every robot can have its own outbound station, else random"""
    max_steps: int = 0
    """ticks per episode at most (0: the simulator's step budget for the longest first trip, 3 x shortest + 20)"""
    reward_goal: float = Rewards.goal
    """reward for entering the goal"""
    reward_collision: float = Rewards.collision
    """reward for a move into a wall, rack, robot or human (refused)"""
    reward_step: float = Rewards.step
    """reward of every tick (time costs)"""
    reward_progress: float = Rewards.progress
    """reward per cell gained towards the goal (negative when a move leads away)"""
    reward_near_miss: float = Rewards.near_miss
    """reward for a move that brings the robot within one cell of a human"""
    evaluate_episodes: int = 5
    """greedy test episodes after training (epsilon 0, no updates), at seeds of their own"""
    ma_window: int = 10
    """n of the moving average MA(k, n) in the curves: the mean over episodes k-n+1..k (fewer at the start)"""

    def rewards(self) -> Rewards:
        return Rewards(self.reward_goal, self.reward_collision, self.reward_step, self.reward_progress,
                       self.reward_near_miss)


def alpha_at(args: Args, episode: int) -> float:
    """The update factor in *episode* (1-based): linear from alpha_start by alpha_decay per episode, floored."""
    return max(args.alpha_min, args.alpha_start - args.alpha_decay * (episode - 1))


def q_update(row: np.ndarray, action: int, reward: float, next_row: np.ndarray | None, alpha: float,
             gamma: float) -> float:
    """Algorithm 3's update of ``row[action]`` in place (*next_row* None at a terminal state); the TD error."""
    target = reward if next_row is None else reward + gamma * float(np.max(next_row))
    td = target - row[action]
    row[action] += alpha * td
    return float(td)


def greedy(row: np.ndarray | None, rng: np.random.Generator) -> int:
    """Training's greedy action: the highest value, untried actions at 0 (the table starts at zero); ties at random."""
    if row is None:
        return int(rng.integers(local_view.N_ACTIONS))
    best = np.flatnonzero(row == row.max())
    return int(best[rng.integers(len(best))]) if len(best) > 1 else int(best[0])


def make_env(args: Args, scenario, layout) -> MultiRobotEnv:
    """The training env of *scenario* with the Args' tasks, step limit and rewards."""
    return MultiRobotEnv(scenario, layout, tasks=args.tasks, max_steps=args.max_steps or None,
                         rewards=args.rewards())


def run_episode(env: MultiRobotEnv, tables: list[QTable], seed: int | None = None,
                learn: tuple[Args, float, list[float], np.random.Generator] | None = None,
                trace: dict | None = None) -> dict:
    """One episode, every robot in turn; with *learn* = (args, alpha, epsilons, rng) it explores and updates.

    *trace*, if given, receives per robot its ``cells`` (one per tick it drove) and ``goals`` (in turn).
    Returns the episode's row: per robot reward and win (reached its (first)
    goal within the step limit; collisions only cost reward, as in the
    paper), and in total goals reached, steps, moves, the moves and shortest
    length of the completed trips, collisions, near misses, the mean squared
    TD error.
    """
    env.reset(seed=seed)
    agents = list(env.possible_agents)
    reward = dict.fromkeys(agents, 0.0)
    moves = 0
    tds: list[float] = []
    policy = GreedyTables(tables) if learn is None else None
    if trace is not None:
        trace.update({a: {"cells": [env.start[a]], "goals": [env.goal[a]]} for a in agents})
    while env.agents:
        finished = set()
        for agent in list(env.agents):
            i = agents.index(agent) % len(tables)
            table = tables[i]
            state = int(env.observe(agent))
            if learn is None:
                action = policy.action(agent, state)
            else:
                args, alpha, epsilons, rng = learn
                if rng.random() < epsilons[i]:
                    action = int(rng.integers(local_view.N_ACTIONS))
                else:
                    action = greedy(table.q.get(state), rng)
                epsilons[i] = max(args.end_e, epsilons[i] * args.epsilon_decay)
            r, terminated, info = env.act(agent, action)
            arrived = info["event"] == "goal"
            if learn is not None:
                row = table.add(state)
                final = arrived or info["event"] == "battery_empty"  # the end of a trip: the target is r alone
                next_row = None if final else table.q.get(int(env.observe(agent)), np.zeros(local_view.N_ACTIONS))
                tds.append(q_update(row, action, r, next_row, alpha, args.gamma))
                table.count(state, action, alpha)
            reward[agent] += r
            moves += info["event"] in ("move", "goal")
            if trace is not None:
                trace[agent]["cells"].append(info["cell"])
                if arrived and not terminated:
                    trace[agent]["goals"].append(info["goal"])
            if terminated:
                finished.add(agent)
        env.advance(finished)
    won = {a: env.goals_reached[a] > 0 for a in agents}
    return {"reward": sum(reward.values()), "loss": float(np.mean(np.square(tds))) if tds else float("nan"),
            "win": all(won.values()), "wins": sum(won.values()), "goals": sum(env.goals_reached.values()),
            "steps": env.tick, "shortest": max(env.shortest.values()), "moves": moves,
            "trip_moves": sum(env.trip_moves.values()), "trip_shortest": sum(env.trip_shortest.values()),
            "collisions": sum(env.collisions.values()), "near_misses": sum(env.near_misses.values()),
            **{f"win_{a}": won[a] for a in agents}, **{f"reward_{a}": reward[a] for a in agents}}


def streams(args: Args) -> tuple[int, np.random.SeedSequence, int]:
    """From SeedSequence(seed): the env's seed (tasks, humans), the exploration stream, the first test seed."""
    env_ss, explore_ss, test_ss = np.random.SeedSequence(args.seed).spawn(3)
    return int(env_ss.generate_state(1)[0]), explore_ss, int(test_ss.generate_state(1)[0])


def train(args: Args, env: MultiRobotEnv, progress: bool = False) -> tuple[list[QTable], pd.DataFrame]:
    """Train one table per robot on *env*; returns the tables and one row per episode."""
    env_seed, explore_ss, _ = streams(args)
    rng = np.random.default_rng(explore_ss)
    n = len(env.possible_agents)
    tables = [QTable() for _ in range(n)]
    epsilons = [args.start_e] * n
    rows = []
    bar = None
    if progress:
        from warehouse_ops.progress import bar as progress_bar
        bar = progress_bar(args.episodes, "episode", "training multi")
    for episode in range(1, args.episodes + 1):
        alpha = alpha_at(args, episode)
        row = run_episode(env, tables, env_seed if episode == 1 else None, (args, alpha, epsilons, rng))
        rows.append({"episode": episode, **row, "epsilon": float(np.mean(epsilons)), "alpha": alpha,
                     "states": sum(len(t.q) for t in tables)})
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return tables, curves_frame(rows, list(env.possible_agents), args.ma_window)


def evaluate(tables: list[QTable], env: MultiRobotEnv, episodes: int, seed: int) -> tuple[pd.DataFrame, dict]:
    """Greedy test episodes (the deployed policy, no updates) at seeds seed, seed + 1, ...; the first one's paths."""
    paths: dict = {}
    rows = [{"episode": k + 1, **run_episode(env, tables, seed + k, trace=paths if k == 0 else None)}
            for k in range(episodes)]
    return pd.DataFrame(rows), paths


def curves_frame(rows: list[dict], agents: list[str], window: int) -> pd.DataFrame:
    """The per-episode rows with the paper's win rate Rate(k) per robot and in total, and moving averages."""
    df = pd.DataFrame(rows)
    k = df["episode"]
    for name in ["win"] + [f"win_{a}" for a in agents]:
        df[name.replace("win", "win_rate", 1)] = df[name].astype(float).cumsum() / k
    df["win_ma"] = df["win"].astype(float).rolling(window, min_periods=1).mean()
    df["steps_ma"] = df["steps"].astype(float).rolling(window, min_periods=1).mean()
    return df
