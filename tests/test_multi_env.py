"""The multi-robot PettingZoo env and the local view it observes: API, symmetries, a tick as a timeline, batteries."""
from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from learning.multi_env import MultiRobotEnv
from tests.helpers import inline_scenario
from warehouse_ops.energy_check import charge_levels, energy_problems
from warehouse_ops.eventlog import to_frame
from warehouse_ops.invariants import check_log
from warehouse_ops.layout import NEIGHBOURS
from warehouse_ops.routing import local_view
from warehouse_ops.scenario import load_scenario
from warehouse_ops.sections import BatteryConfig

PAPER = "scenarios/paper/multi_agent.yaml"


def test_parallel_api_on_the_paper_set_up_and_on_random_tasks():
    parallel_api_test(MultiRobotEnv(load_scenario(PAPER)), num_cycles=300)
    small = load_scenario("scenarios/demo.yaml", ["robots.count=4", "humans.count=2"])
    env = MultiRobotEnv(small)
    assert env.tasks == "random"
    parallel_api_test(env, num_cycles=300)


def test_the_eight_frames_are_the_symmetries_of_the_square():
    assert len(local_view.FRAMES) == 8 and len(set(local_view.FRAMES)) == 8
    opposite = {0: 1, 1: 0, 2: 3, 3: 2}
    for p in local_view.FRAMES:  # a turn or mirror keeps opposite directions opposite
        assert all(p[opposite[j]] == opposite[p[j]] for j in range(4))


def test_a_turned_or_mirrored_view_is_the_same_state_and_its_action_turns_with_it():
    free = np.ones((3, 3), bool)
    free[0, 1] = False  # north of the centre is blocked
    dist = np.array([[2, -1, 2], [3, 2, 1], [4, 3, 2]])  # the goal lies east: only east descends
    cell, holder, humans = (1, 1), {(1, 2): "human-0"}, {"human-0"}
    state, frame = local_view.encode(free, dist, holder, humans, local_view.near_cells(holder, humans), cell)
    assert local_view.neighbour_codes(free, dist, holder, humans, set(), cell) == (0, 7, 1, 2)
    # the same situation turned a quarter: blocked east, goal south, human west
    free2 = np.ones((3, 3), bool)
    free2[1, 2] = False
    dist2 = np.array([[4, 3, 2], [3, 2, -1], [2, 1, 2]])
    holder2 = {(0, 1): "human-0"}
    state2, frame2 = local_view.encode(free2, dist2, holder2, humans, local_view.near_cells(holder2, humans), cell)
    assert state2 == state
    near1, near2 = local_view.near_cells(holder, humans), local_view.near_cells(holder2, humans)
    codes1 = dict(zip(NEIGHBOURS, local_view.neighbour_codes(free, dist, holder, humans, near1, cell)))
    codes2 = dict(zip(NEIGHBOURS, local_view.neighbour_codes(free2, dist2, holder2, humans, near2, cell)))
    for action in range(4):  # canonical action j leads to the neighbour the canonical view lists j-th, in both
        a, b = local_view.target(cell, action, frame), local_view.target(cell, action, frame2)
        code = local_view.decode(state)[action]
        assert codes1[(a[0] - 1, a[1] - 1)] == code == codes2[(b[0] - 1, b[1] - 1)]
    assert local_view.target(cell, local_view.WAIT, frame) == cell


CORRIDOR = "H.....P\n#######\n"


def action_to(env: MultiRobotEnv, agent: str, cell) -> int:
    """The canonical action that moves *agent* into the neighbouring *cell* (in its last observation's frame)."""
    here = env.world.traffic.position[agent]
    return next(a for a in range(4) if local_view.target(here, a, env._frames[agent]) == cell)


def test_one_robot_as_a_timeline_wall_then_moves_then_the_goal():
    sc = inline_scenario(CORRIDOR, robots={"count": 1}, humans={"count": 0})
    env = MultiRobotEnv(sc, max_steps=20)
    _, info = env.reset(seed=0)
    assert env.tasks == "fixed" and info["robot-0"] == {"cell": (0, 0), "goal": (6, 0), "distance": 6}
    log = []
    for target in [(0, 1)] + [(x, 0) for x in range(1, 7)]:  # first into the wall below, then east
        _, rew, term, trunc, info = env.step({"robot-0": action_to(env, "robot-0", target)})
        log.append((info["robot-0"]["event"], info["robot-0"]["cell"], round(rew["robot-0"], 6)))
    r = env.rewards
    assert log == [("obstacle", (0, 0), round(r.step + r.collision, 6))] + \
        [("move", (x, 0), round(r.step + r.progress, 6)) for x in range(1, 6)] + \
        [("goal", (6, 0), round(r.step + r.progress + r.goal, 6))]
    assert term == {"robot-0": True} and trunc == {"robot-0": False} and env.agents == []
    assert env.collisions == {"robot-0": 1} and env.tick == 7


def test_a_turn_takes_its_ticks_before_the_move_as_in_the_simulator():
    sc = inline_scenario(CORRIDOR, robots={"count": 1, "turn_s": 1.5}, humans={"count": 0})
    env = MultiRobotEnv(sc, max_steps=20)
    env.reset(seed=0)
    east = action_to(env, "robot-0", (1, 0))
    log = []
    for _ in range(3):  # it faces north: 1.5 s of turning is 2 ticks, whatever it asks meanwhile, then the move
        _, rew, _, _, info = env.step({"robot-0": east if not log else local_view.WAIT})
        log.append((info["robot-0"]["event"], info["robot-0"]["cell"], round(rew["robot-0"], 6)))
    _, _, _, _, info = env.step({"robot-0": action_to(env, "robot-0", (2, 0))})
    r = env.rewards
    assert log == [("turn", (0, 0), r.step), ("turn", (0, 0), r.step),
                   ("move", (1, 0), round(r.step + r.progress, 6))]
    assert info["robot-0"]["event"] == "move" and env.tick == 4  # straight on: no turn


def test_robots_act_in_turn_and_a_move_into_a_human_is_a_refused_collision():
    sc = inline_scenario("H...H\n.....\n..P..\n.P...\n", robots={"count": 2}, humans={"count": 0})
    env = MultiRobotEnv(sc, tasks="fixed")
    env.reset(seed=0)
    pos = env.world.traffic.position
    # both want (2, 0): robot-0 acts first and takes it, robot-1 collides with it and stays
    env.step({"robot-0": action_to(env, "robot-0", (1, 0)), "robot-1": action_to(env, "robot-1", (3, 0))})
    _, _, _, _, info = env.step({"robot-0": action_to(env, "robot-0", (2, 0)),
                                 "robot-1": action_to(env, "robot-1", (2, 0))})
    assert pos["robot-0"] == (2, 0) and pos["robot-1"] == (3, 0)
    assert (info["robot-0"]["event"], info["robot-1"]["event"]) == ("move", "robot")
    env.world.traffic.place("human-9", (1, 0), human=True)
    env._settle(env.tick * env.step_s)
    env.observe("robot-0")
    _, rew, _, _, info = env.step({"robot-0": action_to(env, "robot-0", (1, 0))})
    assert info["robot-0"]["event"] == "human" and pos["robot-0"] == (2, 0)
    assert env.collisions == {"robot-0": 1, "robot-1": 1}


def test_fixed_tasks_need_a_station_per_robot():
    sc = inline_scenario(CORRIDOR.replace("H.", "HH"), robots={"count": 2})
    with pytest.raises(ValueError, match="outbound station per robot"):
        MultiRobotEnv(sc, tasks="fixed")



# batteries (robots.battery): drained as in the simulator, charged on layouts with chargers

def battery(**extra) -> dict:
    return {"capacity": 10, "per_cell": 1, "idle_per_s": 0.5, "charge_per_s": 1, **extra}


def test_a_battery_drains_per_cell_and_per_second_as_the_simulator_and_its_checker_count():
    sc = inline_scenario(CORRIDOR, robots={"count": 1, "battery": battery()}, humans={"count": 0})
    env = MultiRobotEnv(sc, max_steps=20)
    _, info = env.reset(seed=0)
    assert info["robot-0"]["soc"] == 1.0
    socs, moves = [], 0
    for target in [(1, 0), None, (2, 0), (3, 0)]:  # a move, a wait, two moves
        now = env.world.env.now  # the tick's start: the robot acts then
        action = local_view.WAIT if target is None else action_to(env, "robot-0", target)
        _, _, _, _, info = env.step({"robot-0": action})
        moves += info["robot-0"]["event"] == "move"
        socs.append((info["robot-0"]["event"], info["robot-0"]["soc"], (10 - 1 * moves - 0.5 * now) / 10))
    assert [(e, round(s, 9)) for e, s, _ in socs] == [("move", 0.9), ("wait", 0.85), ("move", 0.7), ("move", 0.55)]
    assert all(abs(s - formula) < 1e-12 for _, s, formula in socs)  # capacity - per_cell x moves - idle x seconds
    df = to_frame(env.world.log.table())
    assert list(df["t"]) == [0.0, 0.0, 2.0, 3.0]  # spawn, then the moves at their ticks: the clock runs on tick time
    levels = charge_levels(df, env.battery)
    assert levels["energy"].iloc[-1] == pytest.approx(10 * socs[-1][1])  # the energy checker agrees
    assert check_log(df, env.layout.free, env.battery) == []


@pytest.mark.parametrize("cap, idle, acts, when, cell", [
    (3, 0.0, "move", 2.0, (3, 0)),   # the third move empties it: stranded where it entered
    (2.5, 1.0, "wait", 2.5, (0, 0)),  # standing: the idle drain reaches 0 at 2.5 s, within the third tick
])
def test_a_flat_battery_strands_the_robot_it_holds_its_cell_and_its_episode_ends(cap, idle, acts, when, cell):
    sc = inline_scenario(CORRIDOR, robots={"count": 1, "battery": battery(capacity=cap, idle_per_s=idle)},
                         humans={"count": 0})
    env = MultiRobotEnv(sc, max_steps=20)
    env.reset(seed=0)
    events = []
    for x in range(1, 7):
        action = action_to(env, "robot-0", (x, 0)) if acts == "move" else local_view.WAIT
        _, rew, term, trunc, info = env.step({"robot-0": action})
        events.append(info["robot-0"]["event"])
        if not env.agents:
            break
    r = env.rewards
    assert events == [acts] * 2 + ["battery_empty"] and term == {"robot-0": True} and trunc == {"robot-0": False}
    assert rew["robot-0"] == pytest.approx(r.step + r.battery_empty + (r.progress if acts == "move" else 0))
    assert env.world.traffic.holder[cell] == "robot-0" and env.stranded == {"robot-0"}
    df = to_frame(env.world.log.table())
    empty = df[df["event"] == "battery_empty"]
    assert list(zip(empty["t"], empty["x"], empty["y"])) == [(when, *cell)]
    assert empty["value"].iloc[0] == pytest.approx(0.0, abs=1e-12)
    assert check_log(df, env.layout.free, env.battery) == []


def test_random_tasks_with_batteries_pass_the_api_test_and_their_logs_conserve_energy():
    small = load_scenario("scenarios/demo.yaml", ["robots.count=4", "humans.count=2"])
    flat = small.model_copy(update={"robots": small.robots.model_copy(update={
        "battery": BatteryConfig(capacity=20, per_cell=1, idle_per_s=0.2, charge_per_s=1)})})
    env = MultiRobotEnv(flat, max_steps=60)
    parallel_api_test(env, num_cycles=300)
    rng = np.random.default_rng(5)
    env.reset(seed=5)
    while env.agents:
        env.step({a: int(rng.integers(local_view.N_ACTIONS)) for a in env.agents})
    df = to_frame(env.world.log.table())
    stranded = df.loc[df["event"] == "battery_empty", "agent"].astype(str)
    assert len(stranded) >= 1 and set(stranded) == env.stranded
    assert check_log(df, env.layout.free, env.battery) == []
    assert energy_problems(df, env.battery) == []


def greedy(env: MultiRobotEnv, agent: str) -> int:
    """The action into the free neighbour nearest *agent*'s goal (wait if none is nearer)."""
    here = env.world.traffic.position[agent]
    dist = env.world.distances.to(env.goal[agent])
    best, action = dist[here[1], here[0]], local_view.WAIT
    for a in range(4):
        x, y = local_view.target(here, a, env._frames[agent])
        if env.layout.is_free((x, y)) and (x, y) not in env.world.traffic.holder and 0 <= dist[y, x] < best:
            best, action = dist[y, x], a
    return action


def test_robots_drain_to_low_drive_to_the_charger_queue_when_it_is_taken_charge_to_high_and_resume():
    sc = inline_scenario("HH.....P\nC.......\n.......P\n", humans={"count": 0}, robots={"count": 2, "battery": battery(
        capacity=20, idle_per_s=0.1, charge_per_s=2, low=0.7, high=0.9)})
    env = MultiRobotEnv(sc, max_steps=31, tasks="fixed")
    _, info = env.reset(seed=0)
    states = {a: [(0, i["charge"], i["goal"])] for a, i in info.items()}
    while env.agents:
        _, rew, _, _, info = env.step({a: greedy(env, a) for a in env.agents})
        for a, i in info.items():
            if (i["charge"], i["goal"]) != states[a][-1][1:]:
                states[a].append((env.tick, i["charge"], i["goal"]))
            if i["event"] in ("queue", "charging"):
                assert rew[a] == 0.0  # held by the env: no reward
    assert states == {
        "robot-1": [(0, "work", (7, 2)),
                    (7, "to_charger", (0, 1)),  # 0.675 after 6 moves: at low, the charger is its goal
                    (12, "charging", (0, 1)),
                    (18, "work", (7, 2)),  # at high: back on its trip
                    (22, "queue", (7, 2)),  # low again, the charger taken
                    (31, "to_charger", (0, 1))],  # robot-0 left it
        "robot-0": [(0, "work", (7, 0)),
                    (8, "queue", (7, 0)),  # low one tick later: robot-1 has the charger
                    (18, "to_charger", (0, 1)),  # the charger came free
                    (24, "charging", (0, 1)),
                    (31, "work", (7, 0))],
    }
    df = to_frame(env.world.log.table())
    assert timeline(df) == [(11.0, "charge_start", "robot-1", 0.345), (16.55, "charge_end", "robot-1", 0.9),
                            (23.0, "charge_start", "robot-0", 0.235), (29.65, "charge_end", "robot-0", 0.9)]
    assert check_log(df, env.layout.free, env.battery) == []
    assert energy_problems(df, env.battery) == []  # every charge recomputed from the log, never below 0


def timeline(df) -> list[tuple]:
    rows = df[df["event"].astype(str).str.startswith("charge_") | (df["event"] == "battery_empty")]
    return [(round(r.t, 6), r.event, r.agent, round(r.value, 6)) for r in rows.itertuples()]


def test_without_a_battery_nothing_drains_and_the_clock_stays_as_before():
    sc = inline_scenario(CORRIDOR, robots={"count": 1}, humans={"count": 0})
    env = MultiRobotEnv(sc, max_steps=20)
    _, info = env.reset(seed=0)
    _, _, _, _, info = env.step({"robot-0": action_to(env, "robot-0", (1, 0))})
    assert "soc" not in info["robot-0"] and env.batteries == {}
    assert env.world.env.now == 0.0  # the clock stands at the last human event (none here), as before


def test_the_training_envs_speed_up_a_run_from_rest_as_the_simulator_does():
    from learning.goal_env import MOVES, WAIT, GoalNavEnv
    from warehouse_ops.simulation import build_layout
    sc = load_scenario("scenarios/demo.yaml", ["robots.accel=0.5", "robots.turn_s=0", "robots.count=1",
                                               "humans.count=0"])
    multi = MultiRobotEnv(sc, tasks="random")
    multi.reset(seed=3)
    agent = multi.agents[0]
    cell = multi.world.traffic.position[agent]
    action = next(a for a in range(local_view.N_ACTIONS)
                  if (t := local_view.target(cell, a, multi._frames[agent])) != cell and multi.layout.is_free(t))
    events = [multi.step({agent: action})[4][agent]["event"] for _ in range(3)]
    assert events[:2] == ["turn", "turn"] and events[2] in ("move", "goal"), events  # 2 s = 2 ticks from rest
    env = GoalNavEnv(sc, build_layout(sc), robots=0, humans=0)
    env.reset(seed=1)
    free = [a for a in range(len(MOVES)) if a != WAIT
            and env.layout.is_free((env.cell[0] + MOVES[a][0], env.cell[1] + MOVES[a][1]))]
    times = []
    for _ in range(2):
        start = env.world.env.now
        info = env.step(free[0])[4]
        times.append(env.world.env.now - start)
        if info["event"] != "move":
            break
    assert times[0] == pytest.approx(3.0)  # the 2 s speed-up, then the move's tick
    if len(times) == 2:
        assert times[1] == pytest.approx(1.0), "in motion: a cell a tick"
