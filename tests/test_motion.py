"""Motion: turns on the spot and the speed profile of straight runs, on SimPy timelines."""
from __future__ import annotations

import math

import pytest
from helpers import SCENARIOS_DIR, bad_input, inline_scenario
from test_simulation import CORRIDOR, replay, timeline
from test_stepwise import Descend

from warehouse_ops.catalogue import ROUTING
from warehouse_ops.errors import InputError
from warehouse_ops.invariants import check_log
from warehouse_ops.simulation import simulate

# the robot drives east 3 cells from its home (2, 1) to the corner (5, 1), then south 3 cells to (5, 4)
LOOP = "#########\n#P.....H#\n#.#####.#\n#R.....H#\n#.......#\n#P..R..H#\n#########\n"
ELL = "#######\n#PH...#\n#####.#\n#####.#\n####R.#\n#######\n"


def one_pick(tmp_path, layout, **robots):
    """The event log of one robot serving one order (arriving at t = 10) on *layout*."""
    sc = inline_scenario(
        layout, duration_s=80, storage={"initial_fill": 1.0, "skus": 1},
        stations={"pick_service_s": 8, "service_cv": 0}, robots={"count": 1, "pick_s": 4, **robots},
        orders={"mode": "replay", "replay": {"file": replay(tmp_path, ["10,o1,sku-0000,2,outbound"])}})
    df = simulate(sc).events()
    assert check_log(df) == []
    return df


def moves_and_turns(df):
    """(t, event, cell, heading) of the robot's moves and turns."""
    rows = df[df["event"].isin(["move", "turn", "pick"])]
    return [(pytest.approx(float(r.t)), r.event, (int(r.x), int(r.y)),
             None if math.isnan(r.value) else int(r.value)) for r in rows.itertuples()]


def test_turns_delay_the_next_move_by_turn_s_each_and_a_u_turn_is_two(tmp_path):
    got = moves_and_turns(one_pick(tmp_path, CORRIDOR, turn_s=1.5))
    assert got[:9] == [
        (10.0, "turn", (2, 1), 90),  # it faces north when placed: a quarter turn east first
        (11.5, "move", (3, 1), None), (12.5, "move", (4, 1), None),
        (17.5, "pick", (4, 1), None),
        (17.5, "turn", (4, 1), 180), (19.0, "turn", (4, 1), 270),  # back west: two turns, turn_s apart
        (20.5, "move", (3, 1), None), (21.5, "move", (2, 1), None), (22.5, "move", (1, 1), None),
    ]


def test_turn_s_zero_logs_no_turn_and_keeps_todays_timeline(tmp_path):
    df = one_pick(tmp_path, CORRIDOR, turn_s=0)
    assert "turn" not in set(df["event"].astype(str))
    assert timeline(df)[3:6] == [(10.0, "move", "robot-0", (3, 1)), (11.0, "move", "robot-0", (4, 1)),
                                 (16.0, "pick", "robot-0", (4, 1))]


def trapezoid(d, n, v, a):
    """Closed form: seconds from rest to covering *d* of *n* cells, at most *v*, speeding up and braking at *a*."""
    reach = v * v / (2 * a)
    if n < 2 * reach:  # triangle
        total = 2 * math.sqrt(n / a)
        return math.sqrt(2 * d / a) if d <= n / 2 else total - math.sqrt(2 * (n - d) / a)
    total = n / v + v / a
    if d <= reach:
        return math.sqrt(2 * d / a)
    return v / a + (d - reach) / v if d <= n - reach else total - math.sqrt(2 * (n - d) / a)


def test_a_straight_run_enters_each_cell_at_the_trapezoids_time_and_brakes_before_the_goal(tmp_path):
    layout = "############\n#PH.......R#\n############\n"  # 7 cells east to the slot's access cell (9, 1)
    got = moves_and_turns(one_pick(tmp_path, layout, speed=2, accel=1))
    out = [t for t, e, _, _ in got[:8] if e == "move"]
    assert out == [10 + trapezoid(k, 7, 2, 1) for k in range(7)]  # the k+1-th cell is taken when k are covered
    assert got[7] == (10 + 5.5 + 4, "pick", (9, 1), None)  # at rest on the goal at 10 + 7/2 + 2/1, then picks
    back = [t for t, e, _, _ in got[8:16] if e == "move"]
    assert back == [19.5 + trapezoid(k, 8, 2, 1) for k in range(8)]  # 8 cells west to the station


def test_a_run_brakes_before_a_turn_and_starts_again_from_rest(tmp_path):
    got = moves_and_turns(one_pick(tmp_path, ELL, speed=2, accel=1, turn_s=1))
    tri = [trapezoid(k, 3, 2, 1) for k in range(4)]  # 3 cells never reach 2 cells/s: a triangle
    corner = 11 + tri[3]
    assert got[:9] == [
        (10.0, "turn", (2, 1), 90),
        *[(11 + tri[k], "move", (2 + k + 1, 1), None) for k in range(3)],
        (corner, "turn", (5, 1), 180),  # at rest at the corner: turn, then the next run from rest
        *[(corner + 1 + tri[k], "move", (5, 1 + k + 1), None) for k in range(3)],
        (corner + 1 + tri[3] + 4, "pick", (5, 4), None),
    ]


@pytest.mark.parametrize("routing, robots", [
    ("astar", {"turn_s": 1, "accel": 0.5}),
    ("astar", {"turn_s": 2}),
    ("astar-reserve", {"turn_s": 1}),
    ("astar-reserve", {"turn_s": 1, "accel": 0.5}),
])
def test_invariants_hold_with_motion_on(routing, robots):
    sc = inline_scenario(LOOP, duration_s=600, robots={"count": 3, "patience_s": 2.0, **robots},
                         policies={"routing": routing},
                         orders={"outbound": {"rate_per_hour": 300}, "inbound": {"rate_per_hour": 100}})
    df = simulate(sc).events()
    assert check_log(df) == []
    turns = df[df["event"] == "turn"]
    assert len(turns) > 0 and set(turns["value"]) <= {0.0, 90.0, 180.0, 270.0}
    assert (df["event"] == "order_completed").sum() > 0


def test_turns_cost_throughput():
    def done(turn_s):
        sc = inline_scenario(LOOP, duration_s=900, robots={"count": 2, "turn_s": turn_s},
                             orders={"outbound": {"rate_per_hour": 600}})
        return (simulate(sc).events()["event"] == "order_completed").sum()
    assert done(2) < done(0)


@pytest.mark.parametrize("key, value, words", [
    ("robots.turn_s", "-1", "greater than or equal to 0"),
    ("robots.accel", "0", "greater than 0"),
    ("robots.accel", "-2", "greater than 0"),
])
def test_bad_motion_keys_exit_2_naming_the_key(capsys, tmp_path, key, value, words):
    err = bad_input(capsys, "run", SCENARIOS_DIR / "small.yaml", "--set", f"{key}={value}",
                    "--out", tmp_path / "o", "--no-report")
    assert key in err and words in err


def test_stepwise_routers_turn_and_accelerate(monkeypatch):
    monkeypatch.setitem(ROUTING.classes, "test-policy", Descend)
    def run(**robots):
        sc = inline_scenario(LOOP, duration_s=600, policies={"routing": "test-policy"},
                             robots={"count": 3, **robots}, orders={"outbound": {"rate_per_hour": 300}})
        return simulate(sc).events()
    df = run(turn_s=1)
    assert check_log(df) == [] and (df["event"] == "turn").sum() > 0
    plain, slow = run(), run(accel=0.5)  # a run from rest takes speed / accel = 2 s more
    assert check_log(slow) == []
    def first_run(d):  # the first task of the run (the same in both) and its robot's first move
        task = d[d["event"] == "task_assigned"].iloc[0]
        moves = d[(d["event"] == "move") & (d["agent"] == task["agent"]) & (d["t"] >= task["t"])]
        return task["agent"], float(task["t"]), float(moves["t"].iloc[0])
    (a0, t0, m0), (a1, t1, m1) = first_run(plain), first_run(slow)
    assert (a0, t0) == (a1, t1) and m1 == pytest.approx(m0 + 2.0)
    assert (slow["event"] == "order_completed").sum() <= (plain["event"] == "order_completed").sum()
