"""Totes and batching: trips of several picks in the planned order, order and wave batching, and their invariants."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from helpers import bad_input, run_generated
from test_invariants import layouts

from warehouse_ops.batching import seed_groups
from warehouse_ops.invariants import check_log
from warehouse_ops.kpis import compute_kpis
from warehouse_ops.scenario import load_scenario
from warehouse_ops.sequencing import sequence
from warehouse_ops.simulation import simulate


def run(path, *overrides):
    """Simulate the scenario file with ``--set`` overrides: the result."""
    return simulate(load_scenario(path, list(overrides)), progress=False)


B2B = ("duration_s=1200", "orders.outbound.lines=b2b", "orders.inbound.rate_per_hour=10", "humans.count=0")


def trips(df: pd.DataFrame) -> list[pd.DataFrame]:
    """The task_assigned rows of each trip (a robot's lines assigned at one instant), in log order."""
    assigned = df[df["event"] == "task_assigned"]
    return [g for _, g in assigned.groupby([assigned["agent"].astype(str), assigned["t"]], sort=False)]


def on_board(df: pd.DataFrame) -> pd.Series:
    """Per robot, the most lines it carried at once (a pick loads one, a hand-over unloads one)."""
    ev = df[df["event"].isin(["pick", "handover"])]
    load = np.where(ev["event"] == "pick", 1, -1)
    return pd.Series(load, index=ev.index).groupby(ev["agent"].astype(str)).cumsum().groupby(
        ev["agent"].astype(str)).max()


def picked_once(df: pd.DataFrame) -> list[str]:
    """Every assigned pick line is picked at most once, by its robot, and handed over only after that pick."""
    def counts(rows: pd.DataFrame) -> pd.Series:
        return rows[["agent", "order", "sku"]].astype(str).value_counts()
    assigned = counts(df[(df["event"] == "task_assigned") & (df["kind"] == "pick")])
    picks, handovers = counts(df[df["event"] == "pick"]), counts(df[df["event"] == "handover"])
    problems = [f"{k}: picked {picks.get(k, 0)} times for {n} lines" for k, n in assigned.items()
                if picks.get(k, 0) > n]
    problems += [f"{k}: handed over unpicked" for k, n in handovers.items() if n > picks.get(k, 0)]
    problems += [f"{k}: picked unassigned" for k in picks.index if k not in assigned.index]
    done = set(df.loc[df["event"] == "order_completed", "order"].astype(str))
    for k, n in assigned.items():
        if k[1] in done and picks.get(k, 0) != n:
            problems.append(f"{k}: its order completed with {picks.get(k, 0)} of {n} picks")
    return problems


def test_a_tote_trip_visits_its_picks_in_the_planned_order(tiny_scenario):
    result = run(tiny_scenario, *B2B, "orders.batching=order", "robots.tote_capacity=4")
    df, world = result.events(), result.world
    robot_rows = df[df["agent"].astype(str).str.startswith("robot")]
    checked = 0
    for trip in trips(df):
        if len(trip) < 3 or (trip["kind"] != "pick").any():
            continue
        agent, t = str(trip["agent"].iloc[0]), float(trip["t"].iloc[0])
        after = robot_rows[(robot_rows["agent"].astype(str) == agent) & (robot_rows["t"] >= t)]
        picks = after[after["event"] == "pick"].head(len(trip))
        handover = after[after["event"] == "handover"].iloc[0]
        assert picks.index.max() < handover.name  # all picks before the station
        assert picks["sku"].tolist() == trip["sku"].tolist()  # in the order announced at assignment
        station = next(s for s in world.layout.stations if (handover["x"], handover["y"]) in s.cells)
        start = (int(trip["x"].iloc[0]), int(trip["y"].iloc[0]))
        stops = [(int(x), int(y)) for x, y in zip(picks["x"], picks["y"])]
        assert sequence(start, stops, station.cells[0], world.distances.distance) == list(range(len(stops)))
        for pick_row, stop in zip(picks.index, stops):  # the robot stands at each pick's cell when it picks
            moved = after[(after["event"] == "move") & (after.index < pick_row)]
            assert (tuple(moved[["x", "y"]].iloc[-1]) if len(moved) else start) == stop
        checked += 1
    assert checked >= 3


def test_order_batching_splits_an_order_at_the_tote(tiny_scenario):
    df = run(tiny_scenario, *B2B, "orders.batching=order", "robots.tote_capacity=2").events()
    lines = df[(df["event"] == "task_assigned") & (df["kind"] == "pick")].groupby("order", observed=True).size()
    picks = [t for t in trips(df) if (t["kind"] == "pick").all()]
    assert max(len(t) for t in picks) == 2
    assert all(t["order"].nunique() == 1 for t in picks)  # one order per trip
    per_order = pd.Series([str(t["order"].iloc[0]) for t in picks]).value_counts()
    big = lines[lines > 2]
    assert len(big) >= 3
    for order, n in big.items():
        assert per_order[str(order)] == math.ceil(n / 2)


def test_wave_batching_releases_open_lines_at_wave_times_across_orders(tiny_scenario):
    df = run(tiny_scenario, *B2B, "orders.outbound.lines=b2c", "orders.outbound.rate_per_hour=200",
             "orders.batching=wave", "orders.wave_s=150", "robots.tote_capacity=3").events()
    arrived = df[df["event"] == "order_arrived"].set_index(df[df["event"] == "order_arrived"]["order"].astype(str))["t"]
    picks = [t for t in trips(df) if (t["kind"] == "pick").all()]
    for trip in picks:
        release = max(math.floor(arrived[str(o)] / 150) + 1 for o in trip["order"].astype(str)) * 150
        assert float(trip["t"].iloc[0]) >= release  # none leaves before the wave after its arrival
    assert max(len(t) for t in picks) == 3
    assert any(t["order"].nunique() > 1 for t in picks)  # a wave mixes orders
    starts = {float(t["t"].iloc[0]) for t in picks}
    assert {150.0, 300.0} <= starts  # idle robots take trips at the wave instants


def test_put_aways_stay_one_per_trip(tiny_scenario):
    df = run(tiny_scenario, *B2B, "orders.inbound.rate_per_hour=60", "orders.batching=order",
             "robots.tote_capacity=4").events()
    putaways = [t for t in trips(df) if (t["kind"] == "putaway").any()]
    assert putaways and all(len(t) == 1 for t in putaways)


def test_line_batching_ignores_the_tote(tiny_scenario):
    """``line`` is today's behaviour whatever the tote holds: the same log, row for row."""
    one = run(tiny_scenario, *B2B).events()
    four = run(tiny_scenario, *B2B, "robots.tote_capacity=4").events()
    pd.testing.assert_frame_equal(one, four)
    assert compute_kpis(one)["lines_per_trip"] == 1.0


def test_batching_kpis(tiny_scenario):
    line = compute_kpis(run(tiny_scenario, *B2B).events())
    order = compute_kpis(run(tiny_scenario, *B2B, "orders.batching=order", "robots.tote_capacity=4").events())
    assert 1.0 < order["lines_per_trip"] <= 4.0
    assert order["travel_per_line"] < line["travel_per_line"]
    for k in (line, order):
        assert k["travel_per_line"] == pytest.approx(k["travel_cells"] / k["lines_delivered"])


class Line:
    """A stand-in task for seed_groups: a pick cell and a station."""

    def __init__(self, x: int, station: int = 0):
        self.cell, self.station = (x, 0), type("S", (), {"id": station})()


def corridor(goal):
    """Distances along a 1 x 20 corridor to *goal*, shaped as a distance map (height 1)."""
    return np.abs(np.arange(20) - goal[0]).reshape(1, 20)


def test_seed_batching_seeds_with_the_oldest_and_adds_the_nearest():
    lines = [Line(10), Line(0), Line(12), Line(1), Line(19), Line(9, station=1)]
    groups = seed_groups(lines, 3, lambda t: t.cell, corridor)
    cells = [[t.cell[0] for t in g] for g in groups]
    assert cells == [[10, 12, 19], [0, 1], [9]]  # 10 seeds, takes 12 then 19; 0 seeds the rest; station 1 apart
    assert [len(g) for g in seed_groups(lines[:5], 2, lambda t: t.cell, corridor)] == [2, 2, 1]


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=layouts, robots=st.integers(1, 8), humans=st.integers(0, 2), seed=st.integers(0, 2**31),
       batching=st.sampled_from(["line", "order", "wave"]), tote=st.integers(1, 5),
       wave_s=st.sampled_from([20.0, 60.0, 150.0]), lines=st.sampled_from(["b2c", "b2b"]),
       routing=st.sampled_from(["astar", "astar-reserve"]), dispatch=st.sampled_from(["nearest", "fifo", "edd"]))
def test_every_batched_run_keeps_the_tote_and_picks_each_line_once(cfg, robots, humans, seed, batching, tote,
                                                                    wave_s, lines, routing, dispatch):
    result = run_generated(cfg, seed=seed, humans={"count": humans}, storage={"initial_fill": 0.6, "skus": 12},
                           robots={"count": robots, "patience_s": 1.5, "tote_capacity": tote, "dispatch": dispatch},
                           orders={"outbound": {"rate_per_hour": 300, "lines": lines, "due_s": 120},
                                   "inbound": {"rate_per_hour": 100}, "batching": batching, "wave_s": wave_s},
                           policies={"routing": routing})
    if result is None:
        return
    df = result.events()
    assert check_log(df, result.layout.free) == []  # stock conservation included
    assert (on_board(df) <= tote).all()
    assert picked_once(df) == []
    assert all(len(t) <= (1 if batching == "line" else tote) for t in trips(df))


def test_the_checks_catch_a_broken_log(tiny_scenario):
    df = run(tiny_scenario, *B2B, "orders.batching=order", "robots.tote_capacity=3").events()
    assert on_board(df).max() == 3 and picked_once(df) == []
    pick = df[df["event"] == "pick"].iloc[[0]]
    twice = pd.concat([df, pick]).sort_index(kind="stable").reset_index(drop=True)
    assert picked_once(twice) and on_board(twice).max() >= on_board(df).max()


def test_bad_batching_input_exits_2_naming_the_key(capsys, tiny_scenario, tmp_path):
    err = bad_input(capsys, "run", tiny_scenario, "--set", "robots.tote_capacity=0", "--out", tmp_path / "a")
    assert "robots.tote_capacity" in err
    err = bad_input(capsys, "run", tiny_scenario, "--set", "orders.batching=wave", "--out", tmp_path / "b")
    assert "orders.wave_s" in err and "wave" in err
    err = bad_input(capsys, "run", tiny_scenario, "--set", "orders.batching=trolley", "--out", tmp_path / "c")
    assert "orders.batching" in err
    err = bad_input(capsys, "run", tiny_scenario, "--set", "orders.batching=wave", "--set", "orders.wave_s=0",
                    "--out", tmp_path / "d")
    assert "orders.wave_s" in err
    err = bad_input(capsys, "run", tiny_scenario, "--set", "orders.wave_rule=random", "--out", tmp_path / "e")
    assert "orders.wave_rule" in err
    assert not any((tmp_path / d / "events.parquet").exists() for d in "abcde")
