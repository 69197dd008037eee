"""Routing ``dqn``: the egocentric view, the training world, goal-mode training, checkpoints, run and route."""
import json
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from helpers import bad_input, run_cli

from learning.checkpoints import META, MODEL, load_routing_policy, save_routing_policy
from learning.dqn import QNetwork
from learning.goal_dqn import GoalArgs, evaluate, make_envs, rollout_alone, train_goal
from learning.goal_env import (
    GOAL_ENV_ID,
    LEARNER,
    GoalNavEnv,
    held_out,
    main_region,
    sample_pairs,
)
from warehouse_ops.distances import DistanceMaps
from warehouse_ops.energy_check import energy_problems
from warehouse_ops.errors import InputError
from warehouse_ops.eventlog import to_frame
from warehouse_ops.invariants import check_log
from warehouse_ops.layout import parse_layout_text
from warehouse_ops.routing.egocentric import ACTIONS, EgocentricView, ViewSpec
from warehouse_ops.routing.learned import DqnRouter
from warehouse_ops.routing.stepwise import Ask, StepwiseRouter
from warehouse_ops.scenario import load_scenario
from warehouse_ops.sections import BatteryConfig
from warehouse_ops.simulation import build_layout, simulate

N, S, W, E, WAIT = range(5)
SMOKE = GoalArgs(total_steps=2000, num_envs=4, hidden=64, radius=2, robots=1, humans=1, learning_starts=200,
                 eval_every=10 ** 9, eval_pairs=50, buffer_size=5000, batch_size=64, exploration_fraction=0.5,
                 target_sync_steps=200)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory, tiny_text):
    path = tmp_path_factory.mktemp("tiny") / "tiny.yaml"
    path.write_text(tiny_text())
    scenario = load_scenario(path)
    return path, scenario, build_layout(scenario)


@pytest.fixture(scope="module")
def smoke(tiny):
    """A seconds-long goal-mode training on the tiny layout, shared by the tests that need a policy."""
    _, scenario, layout = tiny
    envs = make_envs(SMOKE, scenario, layout)
    model, curves, evals = train_goal(SMOKE, envs)
    return envs, model, curves, evals


@pytest.fixture(scope="module")
def policy_dir(tmp_path_factory, tiny, smoke):
    folder = tmp_path_factory.mktemp("policy")
    envs, model, _, _ = smoke
    save_routing_policy(folder, model, SMOKE, envs[0].view_spec, tiny[2])
    return folder


# what the policy sees

ROOM = "#######\n#.....#\n#.#.#.#\n#P....#\n#######\n"


def test_the_view_marks_walls_agents_distances_and_the_goal():
    layout = parse_layout_text(ROOM)
    view = EgocentricView(layout.free, DistanceMaps(layout.free), ViewSpec(radius=1))
    holder = {(1, 1): "robot-1", (2, 1): "robot-0", (3, 1): "human-0"}
    obs = view.observe([Ask("robot-1", (1, 1), (5, 3))], holder, {"human-0"})[0]
    k = 9
    blocked, robots, humans, dist = (obs[i * k:(i + 1) * k].reshape(3, 3) for i in range(4))
    assert blocked.tolist() == [[1, 1, 1], [1, 0, 0], [1, 0, 1]]
    assert robots.tolist() == [[0, 0, 0], [0, 0, 1], [0, 0, 0]]  # robot-0 east; not the robot itself
    assert humans.sum() == 0  # human-0 at (3, 1) is outside the 3x3 window
    # d to (5, 3): (1, 1) is 6 away; east (2, 1) and south (1, 2) are 5: (5 - 6) / radius = -1
    assert dist.tolist() == [[1, 1, 1], [1, 0, -1], [1, -1, 1]]
    nearer = obs[4 * k:4 * k + 4]
    assert nearer.tolist() == [1, -1, 1, -1]  # north, south, west, east
    goal = obs[-5:]
    assert np.allclose(goal, [1.0, 1.0, 4 / 6, 2 / 6, 6 / 64])  # dx = 4, dy = 2, clipped at radius + 1 = 2


def test_without_the_distance_field_the_view_is_smaller_and_batches_agree():
    layout = parse_layout_text(ROOM)
    d = DistanceMaps(layout.free)
    spec = ViewSpec(radius=2, distance_field=False)
    assert spec.size == 3 * 25 + 5 and spec.channels == ("blocked", "robots", "humans")
    view = EgocentricView(layout.free, d, spec)
    asks = [Ask("robot-0", (1, 1), (5, 3)), Ask("robot-1", (5, 1), (1, 3)), Ask("robot-2", (3, 3), (3, 1))]
    holder = {a.cell: a.agent for a in asks}
    batch = view.observe(asks, holder, set())
    one_by_one = np.stack([view.observe([a], holder, set())[0] for a in asks])
    assert batch.shape == (3, spec.size) and np.array_equal(batch, one_by_one)


def test_view_spec_round_trips_and_rejects_what_it_cannot_build():
    spec = ViewSpec(radius=3, distance_field=False)
    assert ViewSpec.from_json(spec.to_json(), "p.json") == spec
    bad = spec.to_json() | {"channels": ["blocked", "robots"]}
    with pytest.raises(InputError, match="p.json: key observation.channels"):
        ViewSpec.from_json(bad, "p.json")
    with pytest.raises(InputError, match="key observation.radius"):
        ViewSpec.from_json(spec.to_json() | {"radius": 0}, "p.json")
    with pytest.raises(InputError, match="key observation.shape"):
        ViewSpec.from_json(spec.to_json() | {"shape": [12]}, "p.json")


# the training world

def test_goal_env_passes_the_checker(tiny, recwarn):
    _, scenario, layout = tiny
    for mode in (None, "ansi", "rgb_array"):
        env = gym.make(GOAL_ENV_ID, scenario=scenario, layout=layout, robots=1, humans=1, render_mode=mode)
        check_env(env.unwrapped)
    assert [str(w.message) for w in recwarn] == []
    assert env.unwrapped.action_space.n == len(ACTIONS) == 5


def test_reward_table_timeline(tiny):
    _, scenario, layout = tiny
    env = GoalNavEnv(scenario, layout, robots=0, humans=0)
    env.reset(seed=1, options={"start": (1, 3), "goal": (4, 3)})
    env.world.traffic.place("human-9", (2, 4), human=True)  # stands still: no process walks it
    log = []
    for a in (WAIT, N, S, E, S, E, N, E):
        _, reward, terminated, truncated, info = env.step(a)
        log.append((ACTIONS[a], round(reward, 3), terminated, info["cell"], info["event"], info["near_human"]))
        assert "soc" not in info  # no battery: nothing drains
    assert log == [
        ("wait", -0.35, False, (1, 3), "wait", True),      # step cost; human-9 is within 1 cell
        ("north", -0.5, False, (1, 2), "move", False),     # one cell farther: -0.25 progress, -0.25 step
        ("south", -0.1, False, (1, 3), "move", True),      # back: +0.25 - 0.25, near the human again
        ("east", -0.1, False, (2, 3), "move", True),
        ("south", -0.6, False, (2, 3), "blocked", True),   # human-9 holds (2, 4): refused
        ("east", -0.1, False, (3, 3), "move", True),
        ("north", -0.6, False, (3, 3), "wall", True),      # (3, 2) is a rack
        ("east", 0.0, True, (4, 3), "move", False),        # the goal ends the trip (reward_goal = 0)
    ]
    assert env.shortest == 3 and env.budget == 3 * 3 + 20


def test_a_turn_costs_the_learner_its_ticks_as_in_the_simulator(tiny):
    _, scenario, layout = tiny
    turning = scenario.model_copy(update={"robots": scenario.robots.model_copy(update={"turn_s": 1.5})})
    env = GoalNavEnv(turning, layout, robots=0, humans=0)
    env.reset(seed=1, options={"start": (1, 3), "goal": (4, 3)})
    log = []
    for a in (WAIT, N, S, E, E):
        _, reward, _, _, info = env.step(a)
        log.append((ACTIONS[a], round(reward, 3), info["cell"], env.world.env.now))
    assert log == [
        ("wait", -0.25, (1, 3), 1.0),
        ("north", -0.5, (1, 2), 2.0),    # faces north when placed: no turn, one tick
        ("south", -0.75, (1, 3), 6.0),   # a U-turn (2 x 1.5 s), the move, up to the next tick: 4 ticks
        ("east", -0.5, (2, 3), 9.0),     # a quarter turn (1.5 s) and the move: 3 ticks
        ("east", 0.0, (3, 3), 10.0),     # straight on: one tick
    ]


def with_battery(scenario, **robots):
    """*scenario* with a battery and *robots* settings (on a layout without chargers the env drains it only)."""
    battery = {"capacity": 100, "per_cell": 2, "idle_per_s": 0.5, "charge_per_s": 1, **robots.pop("battery", {})}
    return scenario.model_copy(update={"robots": scenario.robots.model_copy(
        update={"battery": BatteryConfig(**battery), **robots})})


def test_goal_env_with_a_battery_passes_the_checker(tiny, recwarn):
    _, scenario, layout = tiny
    env = gym.make(GOAL_ENV_ID, scenario=with_battery(scenario, battery={"capacity": 20}), layout=layout, robots=1,
                   humans=1)
    check_env(env.unwrapped)
    assert [str(w.message) for w in recwarn] == []


def test_the_learners_charge_is_the_simulators_formula_turns_and_waits_drain_by_the_second(tiny):
    _, scenario, layout = tiny
    env = GoalNavEnv(with_battery(scenario, turn_s=1.5), layout, robots=0, humans=0)
    _, info = env.reset(seed=1, options={"start": (1, 3), "goal": (4, 3)})
    assert info["soc"] == 1.0
    log, moves = [], 0
    for a in (WAIT, N, S, E, W):
        _, _, _, _, info = env.step(a)
        moves += info["event"] == "move"
        formula = (100 - 2 * moves - 0.5 * env.world.env.now) / 100  # capacity - per_cell x cells - idle x seconds
        log.append((info["event"], env.world.env.now, round(info["soc"], 9)))
        assert info["soc"] == pytest.approx(formula, abs=1e-12)
    assert log == [("wait", 1.0, 0.995), ("move", 2.0, 0.97), ("move", 6.0, 0.93), ("move", 9.0, 0.895),
                   ("move", 13.0, 0.855)]
    env.reset()  # the next trip keeps the charge, in the same world
    assert env._info()["soc"] == pytest.approx(0.855) and env.world.env.now == 13.0


def test_the_learner_drains_to_low_drives_to_the_charger_charges_to_high_and_resumes_its_trip(tiny):
    _, scenario, _ = tiny
    text = scenario.layout.text.replace("#........#\n#..RR", "#.......C#\n#..RR")  # a charger at (8, 3)
    layout = parse_layout_text(text)
    battery = {"capacity": 20, "per_cell": 1, "idle_per_s": 0.1, "charge_per_s": 2, "low": 0.6, "high": 0.9}
    env = GoalNavEnv(with_battery(scenario, battery=battery), layout, robots=0, humans=0, keep_log=True)
    env.reset(seed=1, options={"start": (1, 3), "goal": (8, 5)})
    log = []
    for a in (S, S, E, E, E, E, E, E, E, N, N, S, S):
        _, reward, terminated, _, info = env.step(a)
        log.append((info["event"], info["cell"], info["goal"], info["charge"], round(info["soc"], 3), reward,
                    env.world.env.now))
    assert log == [
        ("move", (1, 4), (8, 5), "work", 0.945, 0.0, 1.0),  # capacity - per_cell x cells - idle x seconds
        ("move", (1, 5), (8, 5), "work", 0.89, 0.0, 2.0),
        ("move", (2, 5), (8, 5), "work", 0.835, 0.0, 3.0),
        ("move", (3, 5), (8, 5), "work", 0.78, 0.0, 4.0),
        ("move", (4, 5), (8, 5), "work", 0.725, 0.0, 5.0),
        ("move", (5, 5), (8, 5), "work", 0.67, 0.0, 6.0),
        ("move", (6, 5), (8, 5), "work", 0.615, 0.0, 7.0),
        ("move", (7, 5), (8, 3), "to_charger", 0.56, 0.0, 8.0),  # at low: the charger is the goal now
        ("move", (8, 5), (8, 3), "to_charger", 0.505, 0.0, 9.0),  # over the trip's goal: not the end of it
        ("move", (8, 4), (8, 3), "to_charger", 0.45, 0.0, 10.0),
        # on the charger: (0.9 - 0.395) x 20 / 2 = 5.05 s of charging, idle up to the next tick; no step cost for it
        ("charge", (8, 3), (8, 5), "work", 0.895, 0.0, 17.0),
        ("move", (8, 4), (8, 5), "work", 0.84, 0.0, 18.0),
        ("move", (8, 5), (8, 5), "work", 0.785, 0.0, 19.0),  # the trip's goal: the end
    ]
    assert terminated and env.budget == 11 + 3 * 2 + 20  # a fresh budget for the leg from the charger
    df = to_frame(env.world.log.table())
    rows = df[df["event"].astype(str).str.startswith("charge_")]
    assert list(zip(rows["t"], rows["event"], rows["value"].round(6))) == [(11.0, "charge_start", 0.395),
                                                                          (16.05, "charge_end", 0.9)]
    assert energy_problems(df[df["agent"] == LEARNER], env.battery.config) == []


@pytest.mark.parametrize("battery, actions, cell", [
    ({"capacity": 6, "idle_per_s": 0.0}, (N, S, E), (2, 3)),  # the third move empties it where it enters
    ({"capacity": 2.5, "per_cell": 0, "idle_per_s": 1.0}, (WAIT, WAIT, WAIT), (1, 3)),  # standing, in the third tick
])
def test_a_flat_battery_strands_the_learner_where_it_stands_and_ends_its_world(tiny, battery, actions, cell):
    _, scenario, layout = tiny
    env = GoalNavEnv(with_battery(scenario, battery=battery), layout, robots=0, humans=0)
    env.reset(seed=1, options={"start": (1, 3), "goal": (4, 3)})
    for a in actions:
        _, reward, terminated, truncated, info = env.step(a)
    assert (info["event"], terminated, truncated, info["cell"]) == ("battery_empty", True, False, cell)
    assert info["soc"] <= 0 and env.world.traffic.holder[cell] == LEARNER
    progress = env.rewards.progress if actions[-1] == E else 0.0
    assert reward == pytest.approx(progress - env.rewards.step - env.rewards.battery_empty)
    world = env.world
    _, info = env.reset()  # no seed: a fresh world all the same, the learner on a new cell, full
    assert env.world is not world and info["soc"] == 1.0 and env.world.env.now == 0.0


def test_held_out_pairs_are_a_fixed_share_never_drawn_in_training(tiny):
    _, scenario, layout = tiny
    cells = main_region(layout)
    pairs = [(s, g) for s in cells for g in cells if s != g]
    share = np.mean([held_out(s, g, 0.2) for s, g in pairs])
    assert 0.15 < share < 0.25
    assert [held_out(s, g, 0.2) for s, g in pairs[:50]] == [held_out(s, g, 0.2) for s, g in pairs[:50]]
    assert not any(held_out(s, g, 0.0) for s, g in pairs)
    env = GoalNavEnv(scenario, layout, robots=1, humans=0)
    env.reset(seed=4)
    for _ in range(300):
        start = env.cell
        env.reset()
        assert not held_out(start, env.goal, env.holdout)
    held = sample_pairs(cells, 0.2, 40, np.random.default_rng(0), held=True)
    assert len(held) == 40 and all(held_out(s, g, 0.2) for s, g in held)


# training

class RandomMoves(StepwiseRouter):
    """A uniformly random policy over the five actions (seeded)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.rng = np.random.default_rng(0)

    def choose(self, asks):
        moves = ((0, -1), (0, 1), (-1, 0), (1, 0), (0, 0))
        return [(a.cell[0] + moves[k][0], a.cell[1] + moves[k][1])
                for a, k in zip(asks, self.rng.integers(5, size=len(asks)))]


def test_smoke_training_beats_a_random_policy_on_held_out_pairs(tiny, smoke):
    _, _, layout = tiny
    envs, model, curves, evals = smoke
    pairs = sample_pairs(envs[0].cells, SMOKE.holdout, 100, np.random.default_rng(7), held=True)
    trained = evaluate(DqnRouter(layout, envs[0].distances, model=model, spec=envs[0].view_spec), pairs)
    baseline = np.mean([RandomMoves(layout, envs[0].distances).plan(s, g) is not None for s, g in pairs])
    assert baseline < 0.5
    assert trained["success"] > baseline + 0.4, (trained, baseline)
    assert trained["length_ratio"] < 1.2
    late, early = curves["win"].iloc[-40:].mean(), curves["win"].iloc[:40].mean()
    assert late > early
    assert list(curves.columns) == ["episode", "env", "reward", "loss", "win", "win_rate", "win_ma", "steps",
                                    "epsilon", "shortest", "blocked", "walls", "near_human"]
    assert list(evals.columns) == ["step", "episode", "success", "length_ratio"] and evals["step"].iloc[-1] == 2000


def test_training_worlds_span_the_traffic(tiny):
    _, scenario, layout = tiny
    envs = make_envs(replace(SMOKE, num_envs=3, robots=2, humans=1), scenario, layout)
    assert [(e.robots, e.humans) for e in envs] == [(0, 0), (1, 0), (2, 1)]  # round(1 * 0.5) = 0 (to even)
    assert all(e.distances is envs[0].distances for e in envs)


def test_same_seed_same_training_other_seed_other_training(tiny):
    _, scenario, layout = tiny
    args = replace(SMOKE, total_steps=600, learning_starts=100, eval_every=300)
    runs = [train_goal(replace(args, seed=seed), make_envs(args, scenario, layout)) for seed in (3, 3, 4)]
    (m1, c1, e1), (m2, c2, e2), (_, c3, _) = runs
    pd.testing.assert_frame_equal(c1, c2)
    pd.testing.assert_frame_equal(e1, e2)
    assert all(torch.equal(a, b) for a, b in zip(m1.state_dict().values(), m2.state_dict().values()))
    assert not c1.equals(c3)


def test_batched_roll_outs_are_the_plans(tiny, smoke):
    _, _, layout = tiny
    envs, model, _, _ = smoke
    router = DqnRouter(layout, envs[0].distances, model=model, spec=envs[0].view_spec)
    pairs = sample_pairs(envs[0].cells, 0.2, 30, np.random.default_rng(1), held=True)
    assert rollout_alone(router, pairs) == [router.plan(s, g) for s, g in pairs]


# checkpoints

def test_routing_checkpoint_round_trip(policy_dir, smoke):
    envs, model, _, _ = smoke
    meta = json.loads((policy_dir / META).read_text())
    assert (meta["decision"], meta["policy"], meta["observation"]["mode"]) == ("routing", "dqn", "goal")
    assert meta["observation"]["shape"] == [envs[0].view_spec.size] and meta["args"]["mode"] == "goal"
    loaded, spec = load_routing_policy(policy_dir)
    assert spec == envs[0].view_spec
    x = torch.randn(5, spec.size)
    with torch.no_grad():
        assert torch.equal(loaded(x), model(x))


@pytest.fixture
def broken(tmp_path, policy_dir):
    """A copy of the trained policy folder to break."""
    for name in (MODEL, META):
        (tmp_path / name).write_bytes((policy_dir / name).read_bytes())
    return tmp_path


def edit_meta(folder, change):
    meta = json.loads((folder / META).read_text())
    change(meta)
    (folder / META).write_text(json.dumps(meta))


@pytest.mark.parametrize("breaking, match", [
    (lambda f: (f / META).unlink(), "policy.json: missing"),
    (lambda f: (f / MODEL).unlink(), "model.pt: missing"),
    (lambda f: (f / MODEL).write_bytes(b"PK\x03\x04junk"), "not a readable PyTorch checkpoint"),
    (lambda f: (f / META).write_text("{oops"), "not valid JSON"),
    (lambda f: edit_meta(f, lambda m: m["observation"].update(radius=3)), "key observation.shape"),
    (lambda f: edit_meta(f, lambda m: m["observation"].update(channels=["blocked"])), "key observation.channels"),
    (lambda f: edit_meta(f, lambda m: m["observation"].pop("goal_features")), "key observation: missing"),
    (lambda f: edit_meta(f, lambda m: m["observation"].update(mode="paper")), "key observation: missing"),
    (lambda f: torch.save(QNetwork(ViewSpec(2).size, 5, 8).state_dict(), f / MODEL), "do not fit the network"),
])
def test_bad_routing_checkpoints_exit_2(capsys, tmp_path, tiny, broken, breaking, match):
    path, _, layout = tiny
    breaking(broken)
    grid = tmp_path / "tiny.map"
    grid.write_text(layout.to_movingai())
    pairs = tmp_path / "pairs.csv"
    pairs.write_text("sx,sy,gx,gy\n1,1,8,5\n")
    err = bad_input(capsys, "route", "--map", grid, "--pairs", pairs, "--routing", "dqn", "--policy", broken,
                    "--out", tmp_path / "r.csv")
    assert match in err and str(broken) in err
    assert not (tmp_path / "r.csv").exists()
    err = bad_input(capsys, "run", path, "--routing", "dqn", "--policy", broken, "--out", tmp_path / "run")
    assert str(broken) in err  # run reads the decision first: a broken policy.json may fail there
    assert not (tmp_path / "run").exists() or not any((tmp_path / "run").iterdir())


def test_paper_policies_and_a_missing_policy_are_refused_for_routing(capsys, tmp_path, tiny):
    path, _, _ = tiny
    paper = tmp_path / "paper"
    assert run_cli(capsys, "train", "nav", "--scenario", path, "--episodes", 2, "--out", paper)[0] == 0
    err = bad_input(capsys, "run", path, "--routing", "dqn", "--policy", paper, "--out", tmp_path / "r")
    assert "key observation.mode: 'paper' policies drive to the one goal" in err and "mode=goal" in err
    err = bad_input(capsys, "run", path, "--routing", "dqn", "--out", tmp_path / "r")
    assert "routing dqn needs --policy DIR" in err


# the command line and the simulator

def test_train_nav_goal_mode_writes_every_file(capsys, tmp_path, tiny):
    path, _, _ = tiny
    out = tmp_path / "goal"
    code, stdout, err = run_cli(capsys, "train", "nav", "--scenario", path, "--out", out, "--arg", "mode=goal",
                                "--arg", "total_steps=400", "--arg", "learning_starts=100", "--arg", "num_envs=2",
                                "--arg", "hidden=32", "--arg", "radius=2", "--arg", "eval_every=200")
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["curves.csv", "evals.csv", "model.pt", "policy.json",
                                                     "report.html"]
    assert "tiny: goal-conditioned routing policy, 400 ticks" in stdout and "held-out pairs" in stdout
    assert len(pd.read_csv(out / "evals.csv")) == 2
    html = (out / "report.html").read_text()
    assert html.count("Plotly.newPlot") == 3 and "held-out" in html
    load_routing_policy(out)


@pytest.mark.parametrize("arg, match", [
    ("radius=0", "--arg radius: must be at least 1"), ("holdout=1.0", "--arg holdout"),
    ("num_envs=0", "--arg num_envs"), ("distance_field=maybe", "expected bool"), ("mode=other", "expected 'paper'"),
])
def test_bad_goal_mode_args_exit_2(capsys, tmp_path, tiny, arg, match):
    path, _, _ = tiny
    err = bad_input(capsys, "train", "nav", "--scenario", path, "--out", tmp_path / "x", "--arg", "mode=goal",
                    "--arg", arg)
    assert match in err
    assert not (tmp_path / "x").exists() or not any((tmp_path / "x").iterdir())


def test_run_with_dqn_completes_tasks_with_sound_invariants(tiny, policy_dir):
    path, _, _ = tiny
    scenario = load_scenario(path, ["policies.routing=dqn", "duration_s=600"])
    result = simulate(scenario, policy_dirs={"routing": str(policy_dir)})
    k = result.kpis
    assert check_log(result.frame, result.layout.free) == []
    assert k["orders_completed"] > 0 and k["travel_cells"] > 0
    router = result.world.router
    assert isinstance(router, DqnRouter) and router.decisions > router.batches > 0
    moves = result.frame[result.frame["event"] == "move"]
    assert len(moves) > 0


def test_run_and_route_commands_with_dqn(capsys, tmp_path, tiny, policy_dir):
    path, _, layout = tiny
    code, _, err = run_cli(capsys, "run", path, "--routing", "dqn", "--policy", policy_dir, "--duration", 300,
                           "--out", tmp_path / "run", "--no-report")
    assert code == 0, err
    assert json.loads((tmp_path / "run" / "run.json").read_text())["policy_dirs"] == {"routing": str(policy_dir)}
    grid = tmp_path / "tiny.map"
    grid.write_text(layout.to_movingai())
    pairs = tmp_path / "pairs.csv"
    pairs.write_text("sx,sy,gx,gy\n1,1,8,5\n8,1,1,5\n4,3,5,3\n")
    code, _, err = run_cli(capsys, "route", "--map", grid, "--pairs", pairs, "--routing", "dqn", "--policy",
                           policy_dir, "--out", tmp_path / "r.csv", "--paths", tmp_path / "r.jsonl")
    assert code == 0, err
    rows = pd.read_csv(tmp_path / "r.csv")
    assert len(rows) == 3 and rows["success"].all()
    assert (rows["length"] >= rows["optimal"]).all()
