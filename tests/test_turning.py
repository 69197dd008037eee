"""Routers plan with turning costs: (cell, heading) A* for ``astar``, turn ticks reserved by ``astar-reserve``."""
from __future__ import annotations

import pytest
from helpers import inline_scenario
from test_motion import ELL, one_pick
from test_simulation import replay

from warehouse_ops.distances import DistanceMaps
from warehouse_ops.invariants import check_log
from warehouse_ops.layout import parse_layout_text
from warehouse_ops.motion import Motion
from warehouse_ops.routing.astar import AStarRouter
from warehouse_ops.routing.reserve import ReservationRouter
from warehouse_ops.routing.turning import TurnCosts, path_cost, turns_left
from warehouse_ops.simulation import simulate

# from (1, 1) to (5, 4): the shortest way zigzags down the steps (7 cells, 4 direction changes);
# the corridor round the east is 2 cells longer with only 2
STEPS = "########\n#P.....#\n##.###.#\n##..##.#\n###....#\n########\n"


def router(text: str, turn_s: float, accel: float | None = None) -> AStarRouter:
    layout = parse_layout_text(text, "t")
    r = AStarRouter(layout, DistanceMaps(layout.free))
    r.costs = TurnCosts.of(Motion(turn_s, accel, 1.0)) if turn_s or accel else None
    return r


def direction_changes(path) -> int:
    steps = [(b[0] - a[0], b[1] - a[1]) for a, b in zip(path, path[1:])]
    return sum(s != t for s, t in zip(steps, steps[1:]))


def test_with_equal_lengths_the_path_with_fewest_turns_wins():
    room = "#######\n#P....#\n#.....#\n#.....#\n#.....#\n#######\n"
    path = router(room, 1.0).plan((1, 1), (5, 4), heading=90)
    assert len(path) == 8 and direction_changes(path) == 1
    assert path[1] == (2, 1)  # facing east: east first, one turn south
    assert router(room, 1.0).plan((1, 1), (5, 4), heading=180)[1] == (1, 2)  # facing south: south first


def test_a_slightly_longer_path_with_fewer_turns_wins_when_turns_cost_time():
    shortest = router(STEPS, 0).plan((1, 1), (5, 4))
    assert len(shortest) - 1 == 7 and direction_changes(shortest) == 4
    turning = router(STEPS, 2.0).plan((1, 1), (5, 4), heading=90)
    assert len(turning) - 1 == 9 and direction_changes(turning) == 2
    costs = TurnCosts(1.0, 2.0, 0.0)
    assert path_cost(turning, 90, costs) == 13 < path_cost(shortest, 90, costs) == 15


@pytest.mark.parametrize("heading", [0, 90, 180, 270, None])
def test_the_turn_aware_path_is_never_dearer_than_any_shortest_one(heading):
    r = router(STEPS, 2.0)
    costs = r.costs
    free = [c for c in r.layout.free_cells]
    for s in free:
        for g in free:
            got = r.plan(s, g, heading=heading)
            assert got[0] == s and got[-1] == g
            assert path_cost(got, heading, costs) <= path_cost(r.distances.path(s, g), heading, costs) + 1e-9


def test_turns_left_is_a_lower_bound():
    assert turns_left(0, 0, -3) == 0 and turns_left(2, 0, -3) == 2 and turns_left(1, 0, -3) == 1
    assert turns_left(0, 2, -3) == 1 and turns_left(2, 2, 3) == 1 and turns_left(3, 2, 3) == 2
    assert turns_left(-1, 2, 3) == 1 and turns_left(-1, 0, 4) == 0


@pytest.mark.parametrize("robots", [{"turn_s": 1.5}, {"turn_s": 1.0, "accel": 1.0}, {"turn_s": 0.5, "speed": 2}])
def test_the_planned_cost_is_the_simulated_travel_time(tmp_path, robots):
    """One robot from its home (2, 1), facing north, to the slot's access cell (5, 4); then it picks for 4 s."""
    df = one_pick(tmp_path, ELL, **robots)
    pick = float(df[df["event"] == "pick"]["t"].iloc[0])
    speed = robots.get("speed", 1.0)
    r = router(ELL, 0)
    r.costs = TurnCosts.of(Motion(robots["turn_s"], robots.get("accel"), speed))
    path = r.plan((2, 1), (5, 4), heading=0)
    assert pick - 4 - 10 == pytest.approx(path_cost(path, 0, r.costs))


def reserve_trip(tmp_path, monkeypatch, turn_s, accel=None):
    """One robot on ELL under astar-reserve: (the first plan's tick and cells, its moves and turns)."""
    plans = []
    original = ReservationRouter.plan

    def spy(self, start, goal, avoid=frozenset(), **kw):
        got = original(self, start, goal, avoid, **kw)
        plans.append((kw["tick"], got))
        return got
    monkeypatch.setattr(ReservationRouter, "plan", spy)
    sc = inline_scenario(
        ELL, duration_s=60, storage={"initial_fill": 1.0, "skus": 1},
        stations={"pick_service_s": 8, "service_cv": 0},
        robots={"count": 1, "pick_s": 4, "turn_s": turn_s, "accel": accel}, policies={"routing": "astar-reserve"},
        orders={"mode": "replay", "replay": {"file": replay(tmp_path, ["10,o1,sku-0000,2,outbound"])}})
    df = simulate(sc).events()
    assert check_log(df) == [] and "replan" not in set(df["event"].astype(str))
    return plans, df


@pytest.mark.parametrize("turn_s, ticks", [(1.0, 1), (1.5, 2), (0.4, 1)])
def test_reserve_holds_the_cell_for_the_turn_ticks_and_the_robot_keeps_to_the_plan(tmp_path, monkeypatch,
                                                                                     turn_s, ticks):
    plans, df = reserve_trip(tmp_path, monkeypatch, turn_s)
    tick, cells = next((t, p) for t, p in plans if len(p) > 1)
    assert cells[-1] == (5, 4)
    assert cells[:ticks + 2] == [(2, 1)] * (ticks + 1) + [(3, 1)]  # faces north: holds its cell, turns east, moves
    corner = cells.index((5, 1))
    assert cells[corner:corner + ticks + 2] == [(5, 1)] * (ticks + 1) + [(5, 2)]
    expected_moves = [((tick + k - 1) * 1.0, c) for k, c in enumerate(cells) if k and c != cells[k - 1]]
    expected_turns = [(tick * 1.0, (2, 1)), ((tick + corner) * 1.0, (5, 1))]
    trip = df[(df["t"] >= tick) & (df["t"] <= tick + len(cells))]
    moves = [(pytest.approx(float(r.t)), (int(r.x), int(r.y))) for r in trip[trip["event"] == "move"].itertuples()]
    turns = [(pytest.approx(float(r.t)), (int(r.x), int(r.y))) for r in trip[trip["event"] == "turn"].itertuples()]
    assert moves[:len(expected_moves)] == expected_moves
    assert turns[:2] == expected_turns


@pytest.mark.parametrize("turn_s, accel, turn, restart", [(1.0, 1.0, 1, 1), (0.0, 1.0, 0, 1), (1.0, 0.4, 1, 3)])
def test_reserve_holds_a_run_from_rest_for_its_restart_ticks(tmp_path, monkeypatch, turn_s, accel, turn, restart):
    plans, df = reserve_trip(tmp_path, monkeypatch, turn_s, accel)
    tick, cells = next((t, p) for t, p in plans if len(p) > 1)
    hold = turn + restart  # turn first (if any), then the run from rest stands its restart ticks
    assert cells[:hold + 2] == [(2, 1)] * (hold + 1) + [(3, 1)]
    corner = cells.index((5, 1))
    assert cells[hold + 1:corner + 1] == [(3, 1), (4, 1), (5, 1)], "in motion: a cell a tick"
    assert cells[corner:corner + hold + 2] == [(5, 1)] * (hold + 1) + [(5, 2)]
    expected_moves = [((tick + k - 1) * 1.0, c) for k, c in enumerate(cells) if k and c != cells[k - 1]]
    trip = df[(df["t"] >= tick) & (df["t"] <= tick + len(cells))]
    moves = [(pytest.approx(float(r.t)), (int(r.x), int(r.y))) for r in trip[trip["event"] == "move"].itertuples()]
    assert moves[:len(expected_moves)] == expected_moves
    assert (len(trip[trip["event"] == "turn"]) > 0) == (turn > 0)


def test_numba_loads_only_when_turns_cost_time():
    import subprocess
    import sys
    code = ("import sys; from warehouse_ops.routing import astar, reserve, timed; "
            "assert 'numba' not in sys.modules, 'a run with free turns must not pay numba import'")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True).returncode == 0
