"""Timeline, determinism and golden-KPI tests of whole runs."""
from __future__ import annotations

import math

import pandas as pd
import pytest
from helpers import inline_scenario

from warehouse_ops.invariants import check_log
from warehouse_ops.kpis import compute_kpis
from warehouse_ops.scenario import load_scenario
from warehouse_ops.simulation import kpis_from_log, simulate

CORRIDOR = "#######\n#PH..R#\n#######\n"


def replay(tmp_path, rows):
    path = tmp_path / "orders.csv"
    path.write_text("t,order,sku,qty,kind\n" + "".join(f"{r}\n" for r in rows))
    return str(path)


def timeline(df):
    keep = df[~df["event"].isin(["slot", "stock", "end"])]
    return [(float(r.t), r.event, None if pd.isna(r.agent) else str(r.agent),
             None if pd.isna(r.x) else (int(r.x), int(r.y))) for r in keep.itertuples()]


def test_one_pick_timeline(tmp_path):
    sc = inline_scenario(
        CORRIDOR, duration_s=60,
        storage={"initial_fill": 1.0, "skus": 1},
        stations={"pick_service_s": 8, "service_cv": 0},
        robots={"count": 1, "pick_s": 4},
        orders={"mode": "replay", "replay": {"file": replay(tmp_path, ["10,o1,sku-0000,2,outbound"])}})
    df = simulate(sc).events()
    assert timeline(df) == [
        (0.0, "spawn", "robot-0", (2, 1)),
        (10.0, "order_arrived", None, None),
        (10.0, "task_assigned", "robot-0", (2, 1)),
        (10.0, "move", "robot-0", (3, 1)),
        (11.0, "move", "robot-0", (4, 1)),
        (16.0, "pick", "robot-0", (4, 1)),
        (16.0, "move", "robot-0", (3, 1)),
        (17.0, "move", "robot-0", (2, 1)),
        (18.0, "move", "robot-0", (1, 1)),
        (27.0, "handover", "robot-0", (1, 1)),
        (27.0, "task_done", "robot-0", (1, 1)),
        (27.0, "order_completed", None, None),
        (27.0, "move", "robot-0", (2, 1)),
    ]
    assert check_log(df) == []


def test_putaway_timeline_and_slot_fill(tmp_path):
    sc = inline_scenario(
        "#######\n#DH..R#\n#######\n", duration_s=60,
        storage={"initial_fill": 0.0, "skus": 3},
        stations={"dock_service_s": 5, "service_cv": 0},
        robots={"count": 1, "drop_s": 2},
        orders={"mode": "replay", "replay": {"file": replay(tmp_path, ["0,d1,sku-0002,3,inbound"])}})
    result = simulate(sc)
    df = result.events()
    got = [(t, e) for t, e, _, _ in timeline(df) if e not in ("move", "spawn")]
    assert got == [(0.0, "order_arrived"), (0.0, "task_assigned"), (6.0, "receive"),
                   (11.0, "drop"), (11.0, "task_done"), (11.0, "order_completed")]
    assert result.world.storage.fill.tolist() == [3]
    assert result.kpis["units_stored"] == 3 and result.kpis["storage_utilization"] == pytest.approx(0.3)


def test_robot_waits_for_a_taken_cell_then_replans():
    layout = "#########\n#P.....H#\n#.#####.#\n#R.....H#\n#########\n"
    sc = inline_scenario(layout, duration_s=200, robots={"count": 2, "patience_s": 2.0},
                         orders={"outbound": {"rate_per_hour": 200}, "inbound": {"rate_per_hour": 100}})
    df = simulate(sc).events()
    assert check_log(df) == []


def test_same_seed_same_log_other_seed_other_log():
    sc = load_scenario("scenarios/demo.yaml", ["duration_s=900"])
    a = simulate(sc).events()
    b = simulate(sc).events()
    pd.testing.assert_frame_equal(a, b)
    c = simulate(load_scenario("scenarios/demo.yaml", ["duration_s=900", "seed=8"])).events()
    assert not a.equals(c)


def test_kpis_json_agrees_with_the_log(tmp_path):
    sc = load_scenario("scenarios/demo.yaml", ["duration_s=900", "warmup_s=120"])
    result = simulate(sc, tmp_path / "events.parquet")
    again = kpis_from_log(tmp_path / "events.parquet", 120)
    for k, v in result.kpis.items():
        if k == "wall_time_s":
            assert again[k] == pytest.approx(v, rel=1e-6)
        elif isinstance(v, float) and math.isnan(v):
            assert math.isnan(again[k])
        else:
            assert again[k] == v, k
    df = result.events()
    assert result.kpis["travel_cells"] == int(((df.event == "move") & (df.role == "robot") & (df.t >= 120)).sum())
    assert result.kpis["orders_completed"] == compute_kpis(df, 120)["orders_completed"]


# Golden KPIs of the demo scenario at its pinned seed, 15 simulated minutes (its 300 s warm-up included).
# A change here means the simulation's behaviour changed: check why, then re-pin (last: demo.yaml's 1 s turns).
GOLDEN_DEMO_900 = {
    "orders_arrived": 43, "orders_completed": 23, "travel_cells": 1964, "blocked_moves": 239,
    "near_misses": 88, "deadlocks": 87,
}


def test_golden_kpis_demo():
    k = simulate(load_scenario("scenarios/demo.yaml", ["duration_s=900"])).kpis
    got = {key: k[key] for key in GOLDEN_DEMO_900}
    assert got == GOLDEN_DEMO_900
    assert k["cycle_time_mean_s"] == pytest.approx(237.538715, abs=1e-6)
