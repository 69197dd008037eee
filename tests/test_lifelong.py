"""Lifelong capacity mode: robots chase random goals; start/goal cells CSV; the wfi_warehouse benchmark."""
from __future__ import annotations

import csv
import importlib.util
import json
from itertools import islice
from pathlib import Path

import pytest
from helpers import inline_scenario

from warehouse_ops.errors import InputError
from warehouse_ops.invariants import check_log
import warehouse_ops.lifelong as lifelong_mod
from warehouse_ops.catalogue import ROUTING
from warehouse_ops.lifelong import PogemaTask, rack_faces
from warehouse_ops.simulation import build_layout, simulate

LAYOUT = """\
###########
#P........#
#..RRR.RR.#
#.........#
#..RRR.RR.#
#.........#
###########
"""
ROUTINGS_HERE = ["astar", "astar-reserve"] + (["pibt"] if "pibt" in ROUTING else [])
# the events of the order machinery: none may appear in lifelong mode
ORDER_EVENTS = {"order_arrived", "order_completed", "task_assigned", "pick", "drop", "receive", "handover",
                "task_done", "stockout", "putaway_rejected"}


def lifelong(robots: int = 4, cells: Path | None = None, duration: float = 150, seed: int = 1, routing: str = "astar"):
    orders = {"mode": "lifelong"}
    if cells is not None:
        orders["lifelong"] = {"cells": str(cells)}
    return inline_scenario(LAYOUT, robots={"count": robots}, orders=orders, duration_s=duration, seed=seed,
                           policies={"routing": routing})


def robot_rows(df, event: str):
    rows = df[(df["event"] == event) & (df["role"] == "robot")]
    return [(str(a), int(x), int(y), float(t)) for a, x, y, t in zip(rows["agent"], rows["x"], rows["y"], rows["t"])]


def positions_at_goals(df) -> list[tuple[str, tuple[int, int], tuple[int, int]]]:
    """(robot, goal_reached cell, where its spawn/move rows put it at that row of the log)."""
    where, out = {}, []
    for agent, event, x, y in zip(df["agent"].astype(str), df["event"].astype(str), df["x"], df["y"]):
        if event in ("spawn", "move"):
            where[agent] = (int(x), int(y))
        elif event == "goal_reached":
            out.append((agent, (int(x), int(y)), where.get(agent)))
    return out


@pytest.mark.parametrize("routing", ["astar", "astar-reserve"])
def test_robots_chase_goals_beside_racks(routing):
    sc = lifelong(routing=routing)
    result = simulate(sc, progress=False)
    df = result.events()
    layout = result.layout
    goals = set(rack_faces(layout))
    assert goals and all(layout.is_free(c) for c in goals)

    spawns = robot_rows(df, "spawn")
    assert len(spawns) == 4
    assert len({(x, y) for _, x, y, _ in spawns}) == 4, "robots start on distinct cells"
    assert all(t == 0 for *_, t in spawns)

    reached = robot_rows(df, "goal_reached")
    assert {a for a, *_ in reached} == {f"robot-{i}" for i in range(4)}, "every robot reaches goals"
    assert all((x, y) in goals for _, x, y, _ in reached)
    at = positions_at_goals(df)
    assert len(at) == len(reached) and all(cell == pos for _, cell, pos in at), "logged where the robot stands"
    for i in range(4):  # a new goal is never the cell the robot stands on
        mine = [(x, y) for a, x, y, _ in reached if a == f"robot-{i}"]
        assert all(p != q for p, q in zip(mine, mine[1:]))

    assert not set(df["event"].astype(str)) & ORDER_EVENTS
    assert check_log(df, layout.free) == []
    assert result.kpis["goals_reached"] == len(reached) == int((df["event"] == "goal_reached").sum())


def test_same_seed_same_run():
    a = simulate(lifelong(seed=5), progress=False).events()
    b = simulate(lifelong(seed=5), progress=False).events()
    assert robot_rows(a, "goal_reached") == robot_rows(b, "goal_reached")


def write_cells(path: Path, rows: list[str], header: str = "kind,x,y") -> Path:
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


def test_cells_csv_gives_starts_and_goals(tmp_path):
    starts = [(1, 3), (3, 3), (5, 3), (7, 3), (9, 5), (2, 5)]
    goal_cells = [(4, 1), (8, 3), (4, 5), (9, 1)]
    p = write_cells(tmp_path / "cells.csv", [f"start,{x},{y}" for x, y in starts]
                    + [f" goal , {x}, {y}" for x, y in goal_cells])
    result = simulate(lifelong(robots=3, cells=p, duration=200), progress=False)
    df = result.events()
    spawned = [(x, y) for _, x, y, _ in robot_rows(df, "spawn")]
    assert len(spawned) == 3 and len(set(spawned)) == 3 and set(spawned) <= set(starts)
    reached = robot_rows(df, "goal_reached")
    assert reached and {(x, y) for _, x, y, _ in reached} <= set(goal_cells)
    assert check_log(df, result.layout.free) == []
    assert result.kpis["goals_reached"] == len(reached)


def test_all_start_cells_used_when_robots_fill_them(tmp_path):
    starts = [(1, 3), (3, 3), (5, 3)]
    p = write_cells(tmp_path / "cells.csv", [f"start,{x},{y}" for x, y in starts] + ["goal,9,5", "goal,4,1"])
    df = simulate(lifelong(robots=3, cells=p, duration=20), progress=False).events()
    assert sorted((x, y) for _, x, y, _ in robot_rows(df, "spawn")) == starts


@pytest.mark.parametrize("header,rows,where,what", [
    ("kind,col,row", ["start,1,3", "goal,4,1"], "line 1", "header"),
    ("kind,x,y", ["start,1,3", "home,3,3", "goal,4,1"], "line 3", "kind"),
    ("kind,x,y", ["start,1,3", "goal,3,2"], "line 3", "not a free cell"),     # a rack
    ("kind,x,y", ["start,0,0", "goal,4,1"], "line 2", "not a free cell"),     # the wall
    ("kind,x,y", ["start,1,3", "goal,40,1"], "line 3", "not a free cell"),    # off the map
    ("kind,x,y", ["start,1,3", "goal,four,1"], "line 3", "integer"),
    ("kind,x,y", ["start,1,3", "start,3,3"], "", "no goal cells"),
    ("kind,x,y", ["goal,4,1"], "", "no start cells"),
])
def test_bad_cells_csv(tmp_path, header, rows, where, what):
    p = write_cells(tmp_path / "cells.csv", rows, header)
    with pytest.raises(InputError) as err:
        simulate(lifelong(robots=1, cells=p), progress=False)
    msg = str(err.value)
    assert str(p) in msg and where in msg and what in msg, msg


@pytest.mark.parametrize("rows,what", [
    (["start,1,3", "start,1,3", "goal,4,1", "goal,6,1"], "a start cell is listed twice"),
    (["start,1,3", "goal,4,1", "goal,4,1"], "at least two distinct goal cells"),
])
def test_cells_csv_needs_distinct_starts_and_two_goals(tmp_path, rows, what):
    p = write_cells(tmp_path / "cells.csv", rows)
    with pytest.raises(InputError, match=what):
        simulate(lifelong(robots=1, cells=p), progress=False)


def test_missing_cells_file(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        simulate(lifelong(robots=1, cells=tmp_path / "nope.csv"), progress=False)


def test_more_robots_than_start_cells(tmp_path):
    p = write_cells(tmp_path / "cells.csv", ["start,1,3", "start,3,3", "goal,4,1", "goal,6,1"])
    with pytest.raises(InputError, match="no room for 3 robots on 2 start cells"):
        simulate(lifelong(robots=3, cells=p), progress=False)


# --- the benchmark (benchmarks/lifelong.py) ---------------------------------------------------

@pytest.fixture(scope="module")
def bench():
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "lifelong.py"
    spec = importlib.util.spec_from_file_location("bench_lifelong", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_published_means_from_records(bench, tmp_path):
    recs = [{"algorithm": "Zed", "env_grid_search": {"seed": s, "num_agents": n},
             "metrics": {"avg_throughput": tp, "runtime": rt}}
            for s, n, tp, rt in [(0, 32, 1.0, 2.0), (1, 32, 2.0, 4.0), (0, 64, 3.0, 1.0)]]
    (tmp_path / "Zed.json").write_text(json.dumps(recs))
    (tmp_path / "RHCR.json").write_text(json.dumps([{**recs[0], "algorithm": "RHCR"}]))
    means = bench.published_means(tmp_path)
    assert means["Zed"][32] == {"throughput": 1.5, "runtime": 3.0, "seeds": 2,
                                "half_width": pytest.approx(12.706205 * 0.5)}  # t(0.975, 1) * std / sqrt(2)
    assert means["Zed"][64]["throughput"] == 3.0 and means["RHCR"][32]["seeds"] == 1
    table = bench.render_table({}, means, [32, 64])
    lines = table.splitlines()
    assert lines[0].startswith("| algorithm | who plans, what it knows |") and "runtime s/episode at 64" in lines[0]
    names = [ln.split("|")[1].strip() for ln in lines[2:]]
    assert names == ["RHCR", "Zed", "pogema BatchAStarAgent"]
    assert "future goals" in lines[2].split("|")[2] and "MARL" in lines[3].split("|")[2]
    assert lines[3].split("|")[5:8] == [" 1.50 ± 6.35 ", " 3.00 ", " 1.0 "]  # one record: no interval
    assert lines[2].split("|")[6].strip() == ""  # RHCR has no 64-agent record: blank, not zero
    (tmp_path / "bad.json").write_text(json.dumps([{"algorithm": "X", "metrics": {}}]))
    with pytest.raises(ValueError, match="bad.json: record 0"):
        bench.published_means(tmp_path)


def test_published_means_match_readme(bench, lifelong_dir):
    means = bench.published_means(lifelong_dir / "published")
    # the table of docs/benchmarks.md (rounded to 2 decimals) is made of these means
    assert round(means["Follower"][32]["throughput"], 2) == 1.13
    assert round(means["RHCR"][192]["throughput"], 2) == 1.57
    assert round(means["RHCR"][192]["runtime"], 1) == 337.5
    assert means["IQL"][128]["seeds"] == 128


def test_wfi_warehouse_32_agents(bench, lifelong_dir):
    """The real layout, 32 agents, 64 steps, astar: starts on '@', goals on '$', a sound log, throughput.

    Measured on seeds 0-11: 0.58-0.86 goals/step (seed 0: 0.73); pogema's decentralised
    BatchAStarAgent gets 0.42 over 256 steps. The run is deterministic for a seed.
    """
    with (lifelong_dir / "wfi_warehouse_cells.csv").open() as f:
        rows = list(csv.DictReader(f))
    starts = {(int(r["x"]), int(r["y"])) for r in rows if r["kind"] == "start"}
    goals = {(int(r["x"]), int(r["y"])) for r in rows if r["kind"] == "goal"}
    assert (len(starts), len(goals)) == (192, 480)
    sc = bench.scenario(32, "astar", 0, lifelong_dir, steps=64)
    layout = build_layout(sc)
    result = simulate(sc, progress=False, layout=layout)
    df = result.events()
    spawned = {(x, y) for _, x, y, _ in robot_rows(df, "spawn")}
    assert len(spawned) == 32 and spawned <= starts
    reached = robot_rows(df, "goal_reached")
    assert {(x, y) for _, x, y, _ in reached} <= goals
    assert all(cell == pos for _, cell, pos in positions_at_goals(df))
    assert check_log(df, layout.free) == []
    throughput = result.kpis["goals_reached"] / 64
    assert throughput > 0.5, throughput


# --- POGEMA's generator and goal counting -------------------------------------------------------

POGEMA_FIXTURE = Path(__file__).resolve().parent / "data" / "pogema_lifelong.json"
CORRIDOR = """\
#########
#.......#
#P#######
"""


def wfi_cells(lifelong_dir) -> dict[str, list[tuple[int, int]]]:
    with (lifelong_dir / "wfi_warehouse_cells.csv").open() as f:
        rows = list(csv.DictReader(f))
    return {k: [(int(r["x"]), int(r["y"])) for r in rows if r["kind"] == k] for k in ("start", "goal")}


def test_pogema_generator_reproduces_pogemas_starts_and_goals(lifelong_dir):
    """Starts and every goal pogema 1.4.0 gave its agents in 256-step episodes (tests/data/pogema_lifelong.json,
    recorded by benchmarks/pogema_lifelong_fixture.py from pogema's own environment: Apache-2.0)."""
    fixture = json.loads(POGEMA_FIXTURE.read_text())
    cells = wfi_cells(lifelong_dir)
    assert len(fixture["runs"]) == 8
    for run in fixture["runs"]:
        task = PogemaTask(cells["start"], cells["goal"], run["agents"], run["seed"])
        assert task.starts == [(c, r) for r, c in run["starts"]], run["seed"]
        for i, goals in enumerate(run["goals"]):
            assert list(islice(task.goals(i), len(goals))) == [(c, r) for r, c in goals], (run["seed"], i)


def test_pogema_generator_keeps_pogemas_offset_check(tmp_path):
    """pogema redraws a goal equal to the agent's cell shifted by its border (5, 5), not the cell itself:
    with goals (0, 0) and (5, 5), a robot at (0, 0) is sent to (0, 0) again, for ever."""
    seqs = [list(islice(PogemaTask([(0, 0)], [(0, 0), (5, 5)], 1, seed).goals(0), 30)) for seed in range(10)]
    assert all(b == (0, 0) for seq in seqs for a, b in zip(seq, seq[1:]) if a == (0, 0))
    assert sum((0, 0) in seq for seq in seqs) == 10 and sum(seq[0] == (5, 5) for seq in seqs) > 0
    p = write_cells(tmp_path / "cells.csv", ["start,1,1", "goal,4,1", "goal,6,1"])
    with pytest.raises(InputError, match="a start and a goal cell per robot: 1 start and 2 goal cells for 2"):
        simulate(inline_scenario(CORRIDOR, robots={"count": 2}, orders={"mode": "lifelong", "lifelong": {
            "cells": str(p), "generator": "pogema"}}, duration_s=5), progress=False)


@pytest.mark.parametrize("routing", ["astar", "astar-reserve"])
def test_the_run_follows_pogemas_task(routing, lifelong_dir):
    """generator: pogema puts robot i on agent i's start and sends it to agent i's goals, in order."""
    fixture = json.loads(POGEMA_FIXTURE.read_text())
    run = next(r for r in fixture["runs"] if r["agents"] == 32 and r["seed"] == 1)
    sc = inline_scenario_from_map(lifelong_dir, routing, seed=1)
    df = simulate(sc, progress=False).events()
    spawn = {a: (x, y) for a, x, y, _ in robot_rows(df, "spawn")}
    assert [spawn[f"robot-{i}"] for i in range(32)] == [(c, r) for r, c in run["starts"]]
    task = PogemaTask(*wfi_cells(lifelong_dir).values(), 32, 1)
    reached: dict[str, list] = {}
    for a, x, y, _ in robot_rows(df, "goal_reached"):
        reached.setdefault(a, []).append((x, y))
    assert sum(map(len, reached.values())) > 20
    for a, cells in reached.items():
        assert cells == list(islice(task.goals(int(a.split("-")[1])), len(cells))), a


def inline_scenario_from_map(lifelong_dir, routing: str, seed: int, robots: int = 32, duration: float = 40):
    from warehouse_ops.scenario import scenario_from_dict
    return scenario_from_dict({
        "name": "pogema-task", "seed": seed, "duration_s": duration,
        "orders": {"mode": "lifelong", "lifelong": {"cells": str(lifelong_dir / "wfi_warehouse_cells.csv"),
                                                    "generator": "pogema"}},
        "robots": {"count": robots, "speed": 1.0, "patience_s": 1.0}, "policies": {"routing": routing},
        "layout": {"map": str(lifelong_dir / "wfi_warehouse.map")}})


@pytest.mark.parametrize("routing", ROUTINGS_HERE)
def test_a_goal_counts_on_the_step_it_is_entered_and_the_next_starts_at_once(routing, monkeypatch, tmp_path):
    """POGEMA's count: a goal on the way counts as the robot passes it (no stop), on the step it enters it;
    a goal equal to the robot's cell counts after one step's wait, as a POGEMA agent that stays."""
    monkeypatch.setattr(lifelong_mod, "random_goals", lambda robot, goals: iter([(3, 1), (6, 1), (6, 1), (1, 1)]))
    p = write_cells(tmp_path / "cells.csv", ["start,1,1", "goal,4,1", "goal,6,1"])
    sc = inline_scenario(CORRIDOR, robots={"count": 1, "speed": 1.0}, orders={"mode": "lifelong", "lifelong": {
        "cells": str(p)}}, duration_s=30, policies={"routing": routing})
    df = simulate(sc, progress=False).events()
    assert [(x, y, t) for _, x, y, t in robot_rows(df, "goal_reached")] == [
        (3, 1, 2.0), (6, 1, 5.0), (6, 1, 6.0), (1, 1, 11.0)]


def test_the_benchmark_counts_goals_of_steps_1_to_256(bench):
    import pandas as pd
    df = pd.DataFrame({"event": ["goal_reached", "move", "goal_reached", "goal_reached"], "t": [1.0, 2.0, 256.0, 256.5]})
    assert bench.goals_counted(df) == 2
    sc = bench.scenario(32, "astar", 3)
    assert sc.orders.lifelong.generator == "pogema" and sc.duration_s > bench.STEPS


def test_the_benchmark_takes_pibt_once_it_is_registered(monkeypatch):
    monkeypatch.setitem(ROUTING.classes, "pibt", object)
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "lifelong.py"
    spec = importlib.util.spec_from_file_location("bench_lifelong_pibt", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.ROUTINGS[-1] == "pibt" and "pibt" in mod.LABELS
