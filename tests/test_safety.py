"""Safety: the protective-distance formula, safety stops, safety KPIs, near misses once per encounter."""
from __future__ import annotations

import math
from itertools import groupby

import pandas as pd
import pytest
from conftest import TINY_LAYOUT
from helpers import inline_scenario
from test_traffic import after, rows

from warehouse_ops.eventlog import EventLog, to_frame
from warehouse_ops.invariants import check_log
from warehouse_ops.kpis import compute_kpis
from warehouse_ops.simulation import simulate
from warehouse_ops.traffic import Traffic


def stopping(env, log, radius=1):
    return Traffic(env, log, protective_distance=radius, safety_stop=True, recheck_s=0.5)


# --------------------------------------------------------------------------- the formula

@pytest.mark.parametrize("safety,speed,expected", [
    ({}, 1.0, 1),                                                    # default unchanged
    ({"response_s": 0.5, "brake_decel": 1.0}, 1.0, 1),               # 0.5 + 0.5 = 1
    ({"response_s": 0.5, "brake_decel": 0.5}, 1.5, 3),               # 0.75 + 2.25 = 3
    ({"response_s": 0.5, "brake_decel": 1.0, "margin_cells": 0.2}, 1.0, 2),  # 1.2 -> 2
    ({"response_s": 0.0, "brake_decel": 100.0}, 1.0, 1),             # 0.005 -> 1
    ({"protective_distance": 0, "response_s": 2, "brake_decel": 1}, 1.0, 0),  # explicit wins
    ({"protective_distance": 4}, 1.0, 4),
])
def test_protective_distance_from_the_formula_unless_given(safety, speed, expected):
    sc = inline_scenario(TINY_LAYOUT, robots={"speed": speed}, safety=safety)
    assert sc.safety.protective_distance == expected
    assert sc.safety.stop is False and sc.safety.recheck_s == 0.5


@pytest.mark.parametrize("safety,robots,expected", [
    ({"response_s": 0.5}, {"speed": 1.5, "accel": 0.5}, 3),                       # 0.75 + 2.25 = 3: brakes at accel
    ({"response_s": 0.5, "margin_cells": 0.2}, {"speed": 1.0, "accel": 1.0}, 2),   # 0.5 + 0.5 + 0.2 -> 2
    ({"response_s": 0.5, "brake_decel": 1.0}, {"speed": 1.5, "accel": 0.5}, 2),   # 0.75 + 1.125 -> 2: brake_decel wins
    ({}, {"accel": 0.1}, 1),                                                        # no formula: default 1
])
def test_without_brake_decel_the_formula_brakes_at_robots_accel(safety, robots, expected):
    assert inline_scenario(TINY_LAYOUT, robots=robots, safety=safety).safety.protective_distance == expected


@pytest.mark.parametrize("safety", [{"response_s": 1.0}, {"brake_decel": 1.0}, {"margin_cells": 1.0}])
def test_the_formula_needs_response_and_braking(safety):
    with pytest.raises(Exception, match="key safety: the protective-distance formula needs both"):
        inline_scenario(TINY_LAYOUT, safety=safety)


# --------------------------------------------------------------------------- safety stops (timelines)

def test_a_robot_stops_before_a_cell_near_a_human_until_it_clears(env, log):
    traffic = stopping(env, log)
    traffic.place("robot-0", (1, 0))
    traffic.place("human-0", (3, 0), human=True)
    moved = env.process(traffic.enter("robot-0", (2, 0), patience=5))
    env.process(after(env, 1.2, traffic.enter("human-0", (4, 0), patience=1)))
    env.run()
    assert moved.value is True
    assert rows(log) == [
        (0.0, "spawn", "robot-0", (1, 0), None),
        (0.0, "spawn", "human-0", (3, 0), None),
        (0.0, "safety_stop", "robot-0", (1, 0), "human-0"),  # (2, 0) is 1 from the human: stop where it is
        (1.2, "move", "human-0", (4, 0), None),
        (1.5, "move", "robot-0", (2, 0), None),              # next recheck: 2 from the human, clear
    ]


def test_after_its_patience_the_robot_moves_on_as_usual(env, log):
    traffic = stopping(env, log)
    traffic.place("robot-0", (1, 0))
    traffic.place("human-0", (3, 0), human=True)
    moved = env.process(traffic.enter("robot-0", (2, 0), patience=2))
    env.run()
    assert moved.value is True
    assert rows(log)[2:] == [
        (0.0, "safety_stop", "robot-0", (1, 0), "human-0"),
        (2.0, "move", "robot-0", (2, 0), None),
        (2.0, "near_miss", "robot-0", (2, 0), "human-0"),
    ]


def test_after_its_patience_a_taken_cell_is_waited_for_as_usual(env, log):
    traffic = stopping(env, log)
    traffic.place("robot-0", (1, 0))
    traffic.place("human-0", (2, 0), human=True)  # on the wanted cell itself
    moved = env.process(traffic.enter("robot-0", (2, 0), patience=2))
    env.process(after(env, 3, traffic.enter("human-0", (3, 0), patience=1)))
    env.run()
    assert moved.value is True
    assert rows(log)[2:] == [
        (0.0, "near_miss", "robot-0", (1, 0), "human-0"),
        (0.0, "safety_stop", "robot-0", (1, 0), "human-0"),
        (2.0, "wait", "robot-0", (1, 0), "human-0"),
        (3.0, "move", "human-0", (3, 0), None),
        (3.0, "move", "robot-0", (2, 0), None),
    ]


def test_until_ends_a_safety_stop_without_a_move(env, log):
    traffic = stopping(env, log)
    traffic.place("robot-0", (1, 0))
    traffic.place("human-0", (3, 0), human=True)
    ended = []

    def robot():
        moved = yield from traffic.enter("robot-0", (2, 0), patience=5, until=env.timeout(0.7))
        ended.append((moved, env.now))

    env.process(robot())
    env.run()
    assert ended == [(False, 0.7)]
    assert rows(log)[2:] == [(0.0, "safety_stop", "robot-0", (1, 0), "human-0")]
    assert traffic.position["robot-0"] == (1, 0)


def test_the_nearest_human_is_named_and_humans_never_stop(env, log):
    traffic = stopping(env, log, radius=2)
    traffic.place("robot-0", (0, 0))
    traffic.place("human-1", (3, 0), human=True)
    traffic.place("human-0", (4, 0), human=True)
    env.process(traffic.enter("robot-0", (1, 0), patience=1))
    env.process(traffic.enter("human-0", (5, 0), patience=1))  # a human walks on near a robot
    env.run()
    assert rows(log, {"safety_stop", "move"}) == [
        (0.0, "safety_stop", "robot-0", (0, 0), "human-1"),
        (0.0, "move", "human-0", (5, 0), None),
        (1.0, "move", "robot-0", (1, 0), None),
    ]


def test_no_safety_stops_when_off_or_with_distance_zero(env, log):
    for traffic in (Traffic(env, log), Traffic(env, log, protective_distance=0, safety_stop=True)):
        traffic.place("robot-0", (1, 0))
        traffic.place("human-0", (3, 0), human=True)
        env.process(traffic.enter("robot-0", (2, 0), patience=5))
        env.run()
        assert traffic.position["robot-0"] == (2, 0)
    assert rows(log, {"safety_stop"}) == []


def test_near_miss_separation_counts_a_cell_just_granted(env, log):
    # regression: a human granted a cell it has not entered yet holds two cells; the separation
    # of a near miss logged at that instant was measured from the old one (2 > the distance 1)
    traffic = Traffic(env, log)
    traffic.place("human-0", (0, 0), human=True)
    traffic.place("human-1", (1, 0), human=True)
    traffic.place("robot-0", (3, 1))
    env.process(traffic.enter("human-0", (1, 0), patience=5))            # waits for human-1
    env.process(after(env, 1, traffic.enter("human-1", (1, -1), patience=1)))
    env.process(after(env, 1, traffic.enter("robot-0", (2, 1), patience=1)))
    env.run()
    near = [(r["t"], r["agent"], r["other"], r["value"]) for r in log.table().to_pylist() if r["event"] == "near_miss"]
    assert near == [(1.0, "robot-0", "human-0", 1.0)]
    assert traffic.position["human-0"] == (1, 0)


def test_a_human_following_a_robot_in_one_instant_is_one_encounter(env, log):
    # regression: the robot's move was handled first, so the pair came apart and together again
    # within one instant and a second near miss was logged for the same encounter
    traffic = Traffic(env, log)
    traffic.place("robot-0", (1, 0))
    traffic.place("human-0", (0, 0), human=True)
    env.process(after(env, 1, traffic.enter("robot-0", (2, 0), patience=1)))
    env.process(after(env, 1, traffic.enter("human-0", (1, 0), patience=1)))
    env.process(after(env, 2, traffic.enter("robot-0", (3, 0), patience=1)))
    env.process(after(env, 3, traffic.enter("human-0", (2, 0), patience=1)))  # apart at t=2, back at t=3
    env.run()
    assert rows(log, {"near_miss"}) == [
        (0.0, "near_miss", "robot-0", (1, 0), "human-0"),
        (3.0, "near_miss", "robot-0", (3, 0), "human-0"),
    ]


# --------------------------------------------------------------------------- whole runs

def stop_runs():
    """Tiny-layout runs with safety stops: (result, protective distance, robot patience)."""
    out = []
    for seed, radius, model in ((1, 1, "random"), (2, 2, "picker"), (3, 1, "picker")):
        sc = inline_scenario(TINY_LAYOUT, seed=seed, duration_s=400,
                             robots={"count": 3, "patience_s": 2.0},
                             humans={"count": 2, "model": model, "speed": 1.0, "pick_s": [2, 6]},
                             safety={"protective_distance": radius, "stop": True, "recheck_s": 0.5},
                             orders={"outbound": {"rate_per_hour": 240}, "inbound": {"rate_per_hour": 60}})
        out.append((simulate(sc), radius, 2.0))
    return out


@pytest.fixture(scope="module")
def runs():
    return stop_runs()


def replay_positions(df):
    """Yield (row, positions before the row) over the log; positions = agent -> cell."""
    pos = {}
    for r in df.itertuples():
        yield r, pos
        if r.event in ("spawn", "move"):
            pos[str(r.agent)] = (int(r.x), int(r.y))


def roles(df) -> dict[str, str]:
    """Each agent's role, from its spawn."""
    spawns = df[df["event"] == "spawn"]
    return dict(zip(spawns["agent"].astype(str), spawns["role"].astype(str)))


def cheb(a, b) -> int:
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]))


def test_a_stopped_robot_does_not_enter_while_a_human_is_within_the_distance(runs):
    stops_seen = 0
    for result, radius, patience in runs:
        df = result.events()
        assert check_log(df, result.layout.free) == []
        stopped = {}  # robot -> time of its open safety stop
        role = roles(df)
        for r, pos in replay_positions(df):
            agent = None if pd.isna(r.agent) else str(r.agent)
            if role.get(agent) != "robot" or r.event == "near_miss":
                continue
            start = stopped.pop(agent, None)
            if start is not None:
                assert r.t - start <= patience + 1e-9  # a stop lasts at most the patience
            if r.event == "safety_stop":
                near_robot = [h for h, c in pos.items() if role[h] == "human" and cheb(c, pos[agent]) <= radius + 1]
                assert str(r.other) in near_robot  # the named human is near the robot's next cell
                stopped[agent] = r.t
                stops_seen += 1
            elif start is not None and r.event == "move" and r.t - start < patience - 1e-9:  # cleared
                humans = [c for h, c in pos.items() if role[h] == "human"]
                assert all(cheb(c, (r.x, r.y)) > radius for c in humans), (agent, r.t, r.x, r.y, humans)
    assert stops_seen >= 10


def test_near_misses_once_per_encounter_with_safety_stops(runs):
    for result, radius, _ in runs:
        assert encounter_violations(result.events(), radius) == []


def encounter_violations(df, radius) -> list[str]:
    """Near misses vs. robot-human proximity replayed from the moves, compared at the end of each instant.

    Each pair that comes within *radius* (apart at the end of one instant, near at the end of the
    next) has a near miss at that instant, and no pair has two near misses without being apart
    in between. (Within one instant an agent granted a cell it has not entered yet holds two.)
    """
    pos, near, apart_since, role = {}, set(), {}, roles(df)
    out = []
    for t, group in groupby(df.itertuples(), key=lambda r: r.t):
        logged = set()
        for r in group:
            if r.event in ("spawn", "move"):
                pos[str(r.agent)] = (int(r.x), int(r.y))
            elif r.event == "near_miss":
                pair = (str(r.agent), str(r.other))
                if not apart_since.get(pair, True):
                    out.append(f"{pair} logged again at {t} without separating")
                apart_since[pair] = False
                logged.add(pair)
        robots = [a for a in pos if role[a] == "robot"]
        humans = [a for a in pos if role[a] == "human"]
        now = {(a, h) for a in robots for h in humans if cheb(pos[a], pos[h]) <= radius}
        out += [f"{p} came within {radius} at {t} without a near miss" for p in now - near - logged]
        for pair in set(apart_since) - now:
            apart_since[pair] = True
        near = now
    return out


def test_the_encounter_check_catches_a_double_count():
    log = EventLog()
    log.add(0.0, "spawn", "robot-0", 0, 0, role="robot")
    log.add(0.0, "spawn", "human-0", 1, 0, role="human")
    log.add(0.0, "near_miss", "robot-0", 0, 0, other="human-0", value=1.0)
    log.add(1.0, "move", "robot-0", 0, 1)
    log.add(1.0, "near_miss", "robot-0", 0, 1, other="human-0", value=1.0)
    log.add(2.0, "move", "human-0", 3, 0)
    log.add(3.0, "move", "human-0", 1, 1)
    assert len(encounter_violations(to_frame(log.table()), 1)) == 2  # logged again; a missed encounter


def test_safety_stops_are_off_by_default_and_cut_near_misses_when_on():
    base = dict(seed=4, duration_s=600, robots={"count": 3},
                humans={"count": 3, "model": "picker", "speed": 1.0},
                orders={"outbound": {"rate_per_hour": 240}, "inbound": {"rate_per_hour": 60}})
    off = simulate(inline_scenario(TINY_LAYOUT, **base)).kpis
    on = simulate(inline_scenario(TINY_LAYOUT, safety={"stop": True}, **base)).kpis
    assert off["safety_stops"] == 0 and off["safety_stop_s"] == 0.0
    assert on["safety_stops"] > 0 and on["safety_stop_s"] > 0
    assert on["near_misses"] < off["near_misses"]


# --------------------------------------------------------------------------- safety KPIs

def hand_log():
    """Two robots and two humans (distance 2); near misses at 1, 2 and 1 cells; three safety stops."""
    log = EventLog()
    log.add(0.0, "spawn", "robot-0", 0, 0, role="robot")
    log.add(0.0, "spawn", "robot-1", 9, 9, role="robot")
    log.add(0.0, "spawn", "human-0", 5, 0, role="human")
    log.add(0.0, "spawn", "human-1", 9, 5, role="human")
    log.add(5.0, "safety_stop", "robot-0", 0, 0, other="human-0")       # 5 .. 8 (warm-up cuts 5 .. 6)
    log.move(8.0, "robot-0", 1, 0)
    log.add(8.0, "near_miss", "robot-0", 1, 0, other="human-0", value=2.0)
    log.add(10.0, "safety_stop", "robot-1", 9, 9, other="human-1")      # 10 .. 13.5
    log.add(11.0, "near_miss", "robot-1", 9, 9, other="human-1", value=1.0)  # passive: does not end the stop
    log.add(13.5, "wait", "robot-1", 9, 9, other="human-1")             # 13.5 .. 15 is a wait
    log.move(15.0, "robot-1", 9, 8)
    log.add(20.0, "safety_stop", "robot-0", 1, 0, other="human-0")      # 20 .. end (30)
    log.add(25.0, "near_miss", "robot-0", 1, 0, other="human-0", value=1.0)
    log.move(26.0, "human-0", 2, 0)
    log.add(30.0, "end")
    return to_frame(log.table())


def test_safety_kpis_from_a_hand_made_log():
    k = compute_kpis(hand_log())
    assert k["safety_stops"] == 3
    assert k["safety_stop_s"] == pytest.approx(3.0 + 3.5 + 10.0)
    assert k["near_misses"] == 3
    assert k["near_miss_min_cells"] == 1.0
    assert k["near_miss_mean_cells"] == pytest.approx(4.0 / 3)
    assert k["wait_s"] == pytest.approx(1.5)


def test_safety_kpis_after_a_warm_up():
    k = compute_kpis(hand_log(), warmup_s=6.0)
    assert k["safety_stops"] == 2
    assert k["safety_stop_s"] == pytest.approx(2.0 + 3.5 + 10.0)
    assert k["near_misses"] == 3 and k["near_miss_mean_cells"] == pytest.approx(4.0 / 3)
    k = compute_kpis(hand_log(), warmup_s=9.0)
    assert k["near_miss_min_cells"] == 1.0 and k["near_miss_mean_cells"] == 1.0


def test_safety_kpis_without_near_misses_or_stops():
    log = EventLog()
    log.add(0.0, "spawn", "robot-0", 0, 0, role="robot")
    log.move(1.0, "robot-0", 1, 0)
    log.add(2.0, "end")
    k = compute_kpis(to_frame(log.table()))
    assert math.isnan(k["near_miss_min_cells"]) and math.isnan(k["near_miss_mean_cells"])
    assert k["safety_stops"] == 0 and k["safety_stop_s"] == 0.0


def test_a_near_miss_during_a_wait_does_not_cut_the_wait_short():
    # regression: wait_s ran from a wait to the robot's next row, and a near miss logged under the
    # robot (a human stepping close) is such a row, though the robot keeps waiting
    log = EventLog()
    log.add(0.0, "spawn", "robot-0", 0, 0, role="robot")
    log.add(1.0, "wait", "robot-0", 0, 0, other="robot-1")
    log.add(2.0, "near_miss", "robot-0", 0, 0, other="human-0", value=1.0)
    log.move(4.0, "robot-0", 1, 0)
    log.add(5.0, "end")
    assert compute_kpis(to_frame(log.table()))["wait_s"] == pytest.approx(3.0)
