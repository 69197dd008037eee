"""Goal-conditioned DQN for routing (``train nav --arg mode=goal``), CleanRL style: Args, seeding, loop.

The learner drives random trips through a live training world
(:class:`~learning.goal_env.GoalNavEnv`: lifelong ``astar`` robots and walking
humans) and learns one Q-network for every start and goal. Beyond the paper's
Algorithm 1 it uses what makes DQN stable on a large, changing state space: a
big replay memory, a target network synchronised every ``target_sync_steps``,
Double DQN targets, a Huber loss, and epsilon decayed over the first part of
the step budget.

    from learning.goal_dqn import GoalArgs, train_goal
    model, curves, evals = train_goal(GoalArgs(seed=3), env)
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd
import torch
import torch.nn.functional as F

from warehouse_ops.routing.egocentric import ViewSpec
from warehouse_ops.routing.learned import DqnRouter
from warehouse_ops.routing.stepwise import Ask

from .dqn import QNetwork, ReplayMemory, curves_frame, linear_schedule, td_update
from .goal_env import GoalNavEnv, Rewards, sample_pairs

TRIP_COLUMNS = ("episode", "env", "reward", "loss", "win", "win_rate", "win_ma", "steps", "epsilon", "shortest",
                "blocked", "walls", "near_human")


@dataclass
class GoalArgs:
    seed: int = 1
    """root seed: numpy SeedSequence(seed) is spawned into the exploration, replay, torch, env and eval streams"""
    mode: Literal["paper", "goal"] = "goal"
    """goal: this goal-conditioned routing policy; paper: the paper's fixed-goal DQN (learning.dqn.Args)"""
    total_steps: int = 100_000
    """learner ticks to train, summed over the envs (the budget)"""
    num_envs: int = 8
    """training worlds stepped together, one learner each (one forward pass per round for all); world i of k
    holds robots * i / (k - 1) robots and humans * i / (k - 1) humans, rounded: from an empty floor to the busiest"""
    episodes: int = 1_000_000
    """most trips (episodes) to train; the step budget usually ends training first"""
    gamma: float = 0.95
    """discount factor per tick"""
    learning_rate: float = 2.5e-4
    """Adam learning rate (at the start, with anneal_lr)"""
    anneal_lr: bool = True
    """fall linearly from learning_rate to 0 over total_steps, so the policy settles rather than oscillates"""
    buffer_size: int = 50_000
    """replay memory capacity (FIFO)"""
    batch_size: int = 128
    """minibatch per update"""
    learning_starts: int = 1_000
    """ticks of experience gathered before the first update"""
    train_frequency: int = 1
    """rounds (one tick of every env) between updates"""
    start_e: float = 1.0
    """exploration probability at the first tick"""
    end_e: float = 0.05
    """exploration probability floor"""
    exploration_fraction: float = 0.4
    """share of total_steps over which epsilon falls linearly from start_e to end_e"""
    target_sync_steps: int = 1_000
    """ticks (summed over the envs) between copies of the online network into the target network"""
    double_dqn: bool = True
    """Double DQN: the online network picks argmax_a Q(s', a), the target network values it"""
    hidden: int = 256
    """units in each of the two hidden ReLU layers"""
    radius: int = 4
    """the observation window spans (2 radius + 1)^2 cells around the robot"""
    distance_field: bool = True
    """observe the goal's BFS distance field in the window (off: obstacles, agents and the goal offset only)"""
    robots: int = 8
    """other robots in the busiest training world (lifelong astar trips between rack faces; see num_envs)"""
    humans: int = 4
    """humans in the busiest training world (the scenario's humans.model, walking the whole floor)"""
    holdout: float = 0.2
    """share of (start, goal) pairs never drawn as a training trip (a fixed hash; tested after training)"""
    reward_goal: float = 0.0
    """reward for entering the goal (0: progress and step cost already make arriving by a shortest path worth 0,
    every other course negative, so the action gaps do not shrink with the distance to the goal)"""
    reward_progress: float = 0.25
    """reward per cell of BFS distance to the goal gained (the same negative per cell lost)"""
    cost_step: float = 0.25
    """cost of every tick (equal to reward_progress: a step along a shortest path nets 0, a wait -0.25)"""
    cost_wall: float = 0.25
    """cost of a move into a wall, a rack or off the map (the robot stays)"""
    cost_blocked: float = 0.25
    """cost of a move into a cell held by a robot or a human (refused; the robot stays)"""
    cost_human: float = 0.1
    """cost of ending a tick within the protective distance of a human"""
    eval_every: int = 20_000
    """ticks (summed over the envs) between greedy evaluations (and one at the end)"""
    eval_pairs: int = 200
    """training (start, goal) pairs of each evaluation, the policy rolled out alone as in route"""
    ma_window: int = 100
    """n of the moving average of wins in the curves"""


def rewards_of(args: GoalArgs) -> Rewards:
    """The env's reward terms from the Args."""
    return Rewards(goal=args.reward_goal, progress=args.reward_progress, step=args.cost_step,
                   wall=args.cost_wall, blocked=args.cost_blocked, human=args.cost_human)


def rollout_alone(router: DqnRouter, pairs: list[tuple]) -> list[list | None]:
    """``router.plan`` for every pair, rolled out together: one forward pass per tick for all trips still going.

    Each trip sees an empty floor, as in ``plan`` (no other agent in its
    window), so the paths are those ``plan`` returns.
    """
    paths: list[list | None] = [[s] for s, _ in pairs]
    budgets = [router.step_budget(s, g) for s, g in pairs]
    going = [i for i, (s, g) in enumerate(pairs) if s != g]
    saved, router.holder, router.humans = (router.holder, router.humans), {}, set()
    try:
        for tick in range(max(budgets, default=0)):
            going = [i for i in going if tick < budgets[i]]
            if not going:
                break
            cells = router.choose([Ask("robot-self", paths[i][-1], pairs[i][1]) for i in going])
            still = []
            for i, nxt in zip(going, cells):
                here = paths[i][-1]
                paths[i].append(nxt if nxt in router.layout.neighbours(here) else here)
                if paths[i][-1] != pairs[i][1]:
                    still.append(i)
            going = still
    finally:
        router.holder, router.humans = saved
    return [p if p[-1] == g else None for p, (_, g) in zip(paths, pairs)]


def evaluate(router: DqnRouter, pairs: list[tuple]) -> dict:
    """The greedy policy alone on each pair: success share and mean length / shortest of the successes."""
    paths = rollout_alone(router, pairs)
    ratios = [(len(p) - 1) / router.distances.distance(s, g) for p, (s, g) in zip(paths, pairs) if p is not None]
    return {"success": len(ratios) / len(pairs), "length_ratio": float(np.mean(ratios)) if ratios else float("nan")}


def make_envs(args: GoalArgs, scenario, layout) -> list[GoalNavEnv]:
    """``num_envs`` training worlds on *layout*, sharing one distance cache; traffic from none to the most.

    World i of k holds round(robots * i / (k - 1)) robots and as many humans
    likewise, so the policy meets every density, an empty floor included.
    """
    spec, k = ViewSpec(args.radius, args.distance_field), args.num_envs
    envs: list[GoalNavEnv] = []
    for i in range(k):
        share = i / (k - 1) if k > 1 else 1.0
        envs.append(GoalNavEnv(scenario, layout, spec, robots=round(args.robots * share),
                               humans=round(args.humans * share), rewards=rewards_of(args), holdout=args.holdout,
                               distances=envs[0].distances if envs else None))
    return envs


def train_goal(args: GoalArgs, envs: list[GoalNavEnv], progress: bool = False,
               init: QNetwork | None = None) -> tuple[QNetwork, pd.DataFrame, pd.DataFrame]:
    """Train on *envs*, stepped together (from *init*'s weights, if given): the network, trips, evaluations.

    Trip rows (in the order trips end): episode, env, reward, loss (mean
    update loss during the trip; NaN before learning starts), win, win_rate
    (wins so far / trips so far), win_ma, steps, epsilon, shortest (the trip's
    BFS length), blocked (moves refused into taken cells), walls, near_human
    (ticks within the protective distance of a human). Evaluation rows: step
    (ticks of all envs so far), episode, success, length_ratio.
    """
    torch.set_num_threads(1)
    explore_ss, replay_ss, torch_ss, env_ss, eval_ss = np.random.SeedSequence(args.seed).spawn(5)
    explore_rng = np.random.default_rng(explore_ss)
    torch.manual_seed(int(torch_ss.generate_state(1, np.uint64)[0] >> np.uint64(1)))
    env = envs[0]
    n_obs, n_actions, k = env.observation_space.shape[0], int(env.action_space.n), len(envs)
    q_net = QNetwork(n_obs, n_actions, args.hidden)
    if init is not None:
        q_net.load_state_dict(init.state_dict())
    target_net = QNetwork(n_obs, n_actions, args.hidden)
    target_net.load_state_dict(q_net.state_dict())
    optimizer = torch.optim.Adam(q_net.parameters(), lr=args.learning_rate)
    memory = ReplayMemory(args.buffer_size, n_obs, np.random.default_rng(replay_ss))
    router = DqnRouter(env.layout, env.distances, model=q_net, spec=env.view_spec)
    eval_pairs = sample_pairs(env.cells, env.holdout, args.eval_pairs, np.random.default_rng(eval_ss), held=False)
    decay = max(1, int(args.exploration_fraction * args.total_steps))

    bar = None
    if progress:
        from warehouse_ops.progress import bar as progress_bar
        bar = progress_bar(args.total_steps, "tick", "training dqn", mininterval=1.0)
    rows, evals = [], []
    seeds = env_ss.generate_state(k)
    obs, trips = np.zeros((k, n_obs), np.float32), []
    for i, e in enumerate(envs):
        obs[i], info = e.reset(seed=int(seeds[i]))
        trips.append(_new_trip(info))
    step, last_eval = 0, 0
    while step < args.total_steps and len(rows) < args.episodes:
        epsilon = linear_schedule(args.start_e, args.end_e, decay, step)
        with torch.no_grad():
            greedy = q_net(torch.from_numpy(obs)).argmax(dim=1).tolist()
        for i, e in enumerate(envs):
            action = int(explore_rng.integers(n_actions)) if explore_rng.random() < epsilon else greedy[i]
            next_obs, reward, terminated, truncated, info = e.step(action)
            memory.add(obs[i], action, reward, next_obs, float(terminated))
            trip = trips[i]
            trip["reward"] += reward
            trip["blocked"] += info["event"] == "blocked"
            trip["walls"] += info["event"] == "wall"
            trip["near_human"] += info["near_human"]
            if terminated or truncated:
                rows.append({"episode": len(rows) + 1, "env": i, "reward": trip["reward"],
                             "loss": float(np.mean(trip["losses"])) if trip["losses"] else float("nan"),
                             "win": terminated and info["event"] != "battery_empty", "steps": e.steps,
                             "epsilon": epsilon, "shortest": trip["shortest"], "blocked": trip["blocked"],
                             "walls": trip["walls"], "near_human": trip["near_human"]})
                next_obs, info = e.reset()
                trips[i] = _new_trip(info)
            obs[i] = next_obs
        step += k
        if args.anneal_lr:
            optimizer.param_groups[0]["lr"] = args.learning_rate * max(0.0, 1.0 - step / args.total_steps)
        if step > args.learning_starts and (step // k) % args.train_frequency == 0:
            loss = td_update(q_net, target_net, optimizer, memory.sample(args.batch_size), args.gamma,
                             args.double_dqn, F.smooth_l1_loss)
            for trip in trips:
                trip["losses"].append(loss)
        if (step // k) % max(1, args.target_sync_steps // k) == 0:
            target_net.load_state_dict(q_net.state_dict())
        if step - last_eval >= args.eval_every:
            last_eval = step
            evals.append({"step": step, "episode": len(rows), **evaluate(router, eval_pairs)})
        if bar is not None:
            bar.update(k)
    if bar is not None:
        bar.close()
    if not evals or evals[-1]["step"] != step:
        evals.append({"step": step, "episode": len(rows), **evaluate(router, eval_pairs)})
    curves = curves_frame(rows, args.ma_window) if rows else pd.DataFrame(columns=TRIP_COLUMNS)
    return q_net.eval(), curves, pd.DataFrame(evals)


def _new_trip(info: dict) -> dict:
    return {"reward": 0.0, "losses": [], "blocked": 0, "walls": 0, "near_human": 0, "shortest": info["shortest"]}
