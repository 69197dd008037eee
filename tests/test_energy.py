"""The energy model: a robot drains, queues for a charger, charges and returns to work; a flat battery strands it;
the log conserves energy; bad battery and charger input is exit 2 naming the key."""
from __future__ import annotations

import pandas as pd
import pytest
import yaml
from helpers import run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_conformance import case_for

from warehouse_ops.catalogue import ROUTING
from warehouse_ops.conformance import case_scenario
from warehouse_ops.energy_check import energy_problems
from warehouse_ops.errors import InputError
from warehouse_ops.generate import generate_layout_text
from warehouse_ops.invariants import check_log
from warehouse_ops.layout import parse_layout_text
from warehouse_ops.scenario import GenerateConfig, scenario_from_dict
from warehouse_ops.simulation import build_layout, simulate

LAYOUT = """\
##########
#P......C#
#........#
#..RRRR..#
#........#
#H.H.....#
##########
"""
ENERGY = ("charge_request", "charge_assigned", "charge_start", "charge_end", "battery_empty")


def scenario(battery: dict | None = None, **robots) -> dict:
    """Two robots on a one-charger floor, a backlog of two open orders, fixed service times."""
    battery = {"capacity": 40, "per_cell": 1, "charge_per_s": 2, "low": 0.6, "high": 0.9, **(battery or {})}
    return {"name": "energy", "seed": 3, "duration_s": 200, "warmup_s": 0,
            "layout": {"text": LAYOUT, "slot_capacity": 50},
            "storage": {"skus": 1, "initial_fill": 1.0},
            "stations": {"service_cv": 0, "pick_service_s": 2},
            "robots": {"count": 2, "pick_s": 1, "battery": battery, **robots},
            "orders": {"mode": "backlog", "backlog": {"open_orders": 2, "inbound_share": 0}}}


def run(sc: dict):
    s = scenario_from_dict(sc)
    result = simulate(s, progress=False, max_events=1_000_000)
    return s, result


def timeline(df: pd.DataFrame, events=ENERGY, until: float = 55.0) -> list[tuple]:
    rows = df[df["event"].astype(str).isin(events) & (df["t"] <= until)]
    return [(r.t, r.event, r.agent, round(r.value, 6) if pd.notna(r.value) else None) for r in rows.itertuples()]


def charging_intervals(df: pd.DataFrame) -> dict[str, list[tuple[float, float]]]:
    """Per robot: (charge_request t, charge_end t) of each charge."""
    out: dict[str, list] = {}
    ev = df[df["event"].astype(str).isin(["charge_request", "charge_end"])]
    for agent, g in ev.groupby(ev["agent"].astype(str)):
        t = g["t"].tolist()
        out[agent] = list(zip(t[::2], t[1::2] + [float("inf")] * (len(t) % 2)))
    return out


def assigned_while_charging(df: pd.DataFrame) -> list[tuple]:
    """task_assigned rows of a robot between its charge_request and charge_end."""
    spans = charging_intervals(df)
    tasks = df[df["event"] == "task_assigned"]
    return [(r.agent, r.t) for r in tasks.itertuples()
            if any(a < r.t < b for a, b in spans.get(str(r.agent), []))]


def test_a_robot_drains_to_low_queues_for_the_taken_charger_charges_to_high_and_returns_to_work():
    sc, result = run(scenario())
    df = result.frame
    assert timeline(df, ENERGY + ("task_assigned",)) == [
        (0.0, "task_assigned", "robot-0", None),
        (0.0, "task_assigned", "robot-1", None),
        (11.0, "task_assigned", "robot-0", None),
        (16.0, "task_assigned", "robot-1", None),
        (22.0, "charge_request", "robot-0", 0.6),  # at low after its second task: 16 of 40 used
        (22.0, "charge_assigned", "robot-0", 0.6),  # the charger is free
        (27.0, "task_assigned", "robot-1", None),
        (29.0, "charge_start", "robot-0", 0.425),  # 7 cells to the charger
        (36.0, "charge_request", "robot-1", 0.5),  # the charger is taken: robot-1 queues
        (38.5, "charge_end", "robot-0", 0.9),  # (0.9 - 0.425) * 40 / 2 = 9.5 s of charging, up to high
        (38.5, "task_assigned", "robot-0", None),  # back to work at once
        (39.0, "charge_assigned", "robot-1", 0.425),  # the charger came free (it stood by, off the station)
        (55.0, "charge_start", "robot-1", 0.175),
    ]
    assert assigned_while_charging(df) == []
    assert check_log(df, result.layout.free, sc.robots.battery) == []
    k = result.kpis
    assert k["battery_empty"] == 0 and k["charger_wait_s"] > 0 and 0 < k["charger_utilization"] < 1
    assert k["charging_s"] == pytest.approx(float(sum(b - a for a, b in zip(
        df.loc[df["event"] == "charge_start", "t"], df.loc[df["event"] == "charge_end", "t"]))), abs=60)


def test_a_battery_that_never_runs_low_changes_nothing():
    """Idle robots wake for their tasks as without a battery, even after making way (regression: they slept on)."""
    sc = scenario({"capacity": 1e6, "idle_per_s": 1.0}, count=4)
    sc.update(duration_s=600, humans={"count": 3},
              orders={"outbound": {"rate_per_hour": 200}, "inbound": {"rate_per_hour": 60}})
    plain = {**sc, "robots": {k: v for k, v in sc["robots"].items() if k != "battery"}}
    with_battery, without = run(sc)[1].frame, run(plain)[1].frame
    assert (with_battery["event"] == "task_assigned").sum() > 20
    pd.testing.assert_frame_equal(with_battery, without)


def test_a_battery_too_small_strands_robots_where_they_stand():
    sc, result = run(scenario({"capacity": 20, "low": 0.5, "task_margin": 0}))  # no pre-task check: both run flat
    df = result.frame
    empty = df[df["event"] == "battery_empty"]
    assert len(empty) == 2 and result.kpis["battery_empty"] == 2
    for r in empty.itertuples():
        rows = df[df["agent"] == r.agent]
        assert rows.index[-1] == r.Index  # nothing after it: out of the run
        last_move = rows[rows["event"] == "move"].iloc[-1]
        assert (last_move.x, last_move.y) == (r.x, r.y)  # it holds its cell
    assert check_log(df, result.layout.free, sc.robots.battery) == []  # flat, but logged as such


def test_a_robot_charges_before_a_task_its_charge_does_not_cover_instead_of_running_flat_mid_task():
    def run_one(margin: float) -> list[tuple]:
        sc = scenario({"capacity": 30, "low": 0.05, "task_margin": margin}, count=1)
        sc["duration_s"] = 60
        df = run(sc)[1].frame
        assert check_log(df, parse_layout_text(LAYOUT).free, scenario_from_dict(sc).robots.battery) == []
        return timeline(df, ENERGY + ("task_assigned", "task_done"), until=60)
    # without the check (task_margin 0) it starts its fifth task at 0.1, above low, and runs flat on it
    assert run_one(0)[-3:] == [(38.0, "task_done", "robot-0", None), (38.0, "task_assigned", "robot-0", None),
                               (42.0, "battery_empty", "robot-0", 0.0)]
    assert run_one(1.25)[3:9] == [
        (20.0, "task_done", "robot-0", None),
        # 16 of 30 left, far above low, but the next task's 6 cells and the 7 on to the charger, x 1.25, need 16.25:
        # the task goes back (nothing logged) and the robot charges first
        (20.0, "charge_request", "robot-0", 0.533333),
        (20.0, "charge_assigned", "robot-0", 0.533333),
        (27.0, "charge_start", "robot-0", 0.3),
        (36.0, "charge_end", "robot-0", 0.9),
        (36.0, "task_assigned", "robot-0", None),  # then serves it
    ]


def test_a_robot_that_runs_flat_while_queueing_gives_up_its_place_at_the_charger():
    """Regression: one that ran flat on its way out of the way kept its request and held the charger for good."""
    sc = scenario({"capacity": 40, "idle_per_s": 0.5}, count=4)
    sc["duration_s"] = 120
    df = run(sc)[1].frame
    assert timeline(df, until=60)[6:10] == [
        (52.0, "battery_empty", "robot-2", -0.025),  # both queued behind robot-0
        (53.0, "battery_empty", "robot-3", -0.025),
        (54.25, "charge_end", "robot-0", 0.9),
        (55.0, "charge_assigned", "robot-1", 0.2),  # the next one alive gets the charger
    ]
    assert (df["event"] == "charge_start").sum() == 2  # and robot-0 charges again (at 82.25 s)


def test_the_run_report_shows_availability_and_state_of_charge(tmp_path, capsys):
    from warehouse_ops.report.energy import availability_frame, charge_frame
    sc, result = run(scenario())
    avail = availability_frame(result.frame)
    assert avail["available"].min() == 0 and avail["available"].max() == 2  # both away charging at one point
    assert (avail["available"] + avail["charging"] + avail["stranded"] == 2).all()
    soc = charge_frame(result.frame, sc.robots.battery, 200.0)
    assert soc["soc"].between(0, 1).all() and soc["soc"].min() < sc.robots.battery.low
    code, _, _ = run_cli(capsys, "run", write(tmp_path, scenario()), "--out", tmp_path / "out")
    page = (tmp_path / "out" / "report.html").read_text()
    assert code == 0 and "Fleet availability" in page and "State of charge" in page
    kpis = yaml.safe_load((tmp_path / "out" / "kpis.json").read_text())
    assert kpis["battery_empty"] == 0 and kpis["charging_s"] > 0


def test_the_checker_finds_energy_that_appears_or_vanishes():
    sc, result = run(scenario())
    df = result.frame.copy()
    battery = sc.robots.battery
    assert energy_problems(df, battery) == []
    lied = df.copy()
    lied.loc[lied.index[lied["event"] == "charge_end"][0], "value"] = 1.0
    assert any("logs a state of charge" in p for p in energy_problems(lied, battery))
    no_charge = df[~df["event"].isin(["charge_start", "charge_end"])]
    assert any("below 0" in p for p in energy_problems(no_charge, battery.model_copy(update={"per_cell": 3})))


def test_opportunistic_charging_tops_up_an_idle_robot_near_a_free_charger():
    sc = scenario({"capacity": 100, "low": 0.2, "high": 0.95, "near_cells": 20}, charging="opportunistic")
    sc["orders"] = {"outbound": {"rate_per_hour": 30}, "inbound": {"rate_per_hour": 0}}
    s, result = run(sc)
    df = result.frame
    requests = df[df["event"] == "charge_request"]
    assert len(requests) and (requests["value"] > s.robots.battery.low).all()  # above low: a top-up
    assert check_log(df, result.layout.free, s.robots.battery) == []
    sc["robots"]["charging"] = "threshold"
    _, plain = run(sc)
    assert (plain.frame["event"] == "charge_request").sum() == 0


def test_idle_drain_sends_a_parked_robot_to_charge():
    sc = scenario({"capacity": 40, "idle_per_s": 0.1})
    sc["orders"] = {"outbound": {"rate_per_hour": 0}, "inbound": {"rate_per_hour": 0}}
    sc["duration_s"] = 400
    s, result = run(sc)
    df = result.frame
    first = df[df["event"] == "charge_request"].iloc[0]
    assert first.t == pytest.approx(0.4 * 40 / 0.1) and first.value == pytest.approx(0.6)  # no task: idling only
    assert (df["event"] == "charge_end").sum() >= 2
    assert result.kpis["battery_empty"] == 0
    assert check_log(df, result.layout.free, s.robots.battery) == []


@pytest.mark.parametrize("name", ROUTING.names())
def test_every_router_drives_the_charger_trips(name, tmp_path_factory):
    case = case_for("routing", name, tmp_path_factory.mktemp("policies"))
    capacity = 24 if name == "qtables" else 60  # its scenario (the paper's multi-agent floor) has short trips
    sets = ("layout.chargers=2", f"robots.battery.capacity={capacity}", "robots.battery.per_cell=1",
            "robots.battery.charge_per_s=5", "robots.battery.low=0.7")
    sc = case_scenario(case, "routing", name, sets)
    dirs = {"routing": str(case.policy_dir)} if case.policy_dir else {}
    result = simulate(sc, policy_dirs=dirs, progress=False, max_events=2_000_000)
    df = result.frame
    assert (df["event"] == "charge_end").sum() >= 1
    assert check_log(df, result.layout.free, sc.robots.battery) == []
    assert assigned_while_charging(df) == []


layouts = st.builds(
    GenerateConfig,
    rack_rows=st.integers(1, 3), rack_blocks=st.integers(1, 3), rack_length=st.integers(2, 5),
    rack_depth=st.sampled_from([1, 2]), aisle_width=st.integers(1, 2), front_width=st.integers(2, 4),
    outbound_stations=st.integers(1, 2), inbound_stations=st.integers(1, 2),
    station_side=st.sampled_from(["left", "bottom"]), dock_side=st.sampled_from(["right", "top"]),
    chargers=st.integers(1, 3),
)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=layouts, robots=st.integers(1, 8), seed=st.integers(0, 2**31),
       routing=st.sampled_from(["astar", "astar-reserve"]),
       charging=st.sampled_from(["threshold", "opportunistic"]), idle=st.sampled_from([0.0, 0.05]))
def test_energy_is_conserved_and_a_sane_battery_never_runs_flat(cfg, robots, seed, routing, charging, idle):
    try:
        text = generate_layout_text(cfg)
    except InputError:  # infeasible generator parameters: not this test's subject
        return
    rows = text.splitlines()
    reserve = 8 * (len(rows) + len(rows[0]))  # at low: the longest trip and the way to a charger, loaded, twice over
    sc = scenario_from_dict({
        "name": "prop", "seed": seed, "duration_s": 400,
        "layout": {"text": text, "slot_capacity": 8}, "storage": {"skus": 20},
        "robots": {"count": robots, "patience_s": 1.5, "charging": charging,
                   "battery": {"capacity": reserve / 0.4, "per_cell": 1, "per_cell_loaded": 1.5, "idle_per_s": idle,
                               "charge_per_s": 3, "low": 0.4, "high": 0.9}},
        "orders": {"outbound": {"rate_per_hour": 300}, "inbound": {"rate_per_hour": 150}},
        "policies": {"routing": routing},
    })
    try:
        result = simulate(sc, progress=False, max_events=60 * (robots + 1) * 400)
    except InputError as err:
        if "room for" in str(err):
            return  # more robots than the floor holds: tested elsewhere
        raise
    df = result.frame
    assert check_log(df, result.layout.free, sc.robots.battery) == []
    assert result.kpis["battery_empty"] == 0
    assert assigned_while_charging(df) == []


def test_generated_and_derived_chargers_are_floor_cells_clear_of_stations():
    text = generate_layout_text(GenerateConfig(rack_rows=2, rack_blocks=2, rack_length=4, chargers=3))
    layout = parse_layout_text(text)
    assert len(layout.chargers) == 3 and all(layout.is_free(c) for c in layout.chargers)
    assert not set(layout.chargers) & (layout.station_cells | layout.access_cells)
    sc = scenario_from_dict({"name": "m", "seed": 1, "duration_s": 10,
                             "layout": {"map": "data/maps/room-32-32-4.map", "chargers": 4}})
    first, again = build_layout(sc), build_layout(sc)
    assert len(first.chargers) == 4 and first.chargers == again.chargers  # deterministic
    assert not set(first.chargers) & (first.station_cells | first.access_cells)


def write(tmp_path, sc: dict):
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(sc))
    return path


@pytest.mark.parametrize("change, key", [
    (lambda sc: sc["robots"]["battery"].update(low=-0.1), "robots.battery.low"),
    (lambda sc: sc["robots"]["battery"].update(low=0.9, high=0.5), "robots.battery.low"),
    (lambda sc: sc["robots"]["battery"].update(high=1.5), "robots.battery.high"),
    (lambda sc: sc["robots"]["battery"].update(charge_per_s=0), "robots.battery.charge_per_s"),
    (lambda sc: sc["layout"].update(text=LAYOUT.replace("C", ".")), "robots.battery"),
    (lambda sc: sc["layout"].update(chargers=1), "layout.chargers"),
    (lambda sc: sc["robots"].update(charging="sometimes"), "robots.charging"),
])
def test_bad_battery_input_is_exit_2_naming_the_key(tmp_path, capsys, change, key):
    sc = scenario()
    change(sc)
    code, _, err = run_cli(capsys, "run", write(tmp_path, sc), "--out", tmp_path / "out")
    assert code == 2 and key in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("layout, what", [
    (LAYOUT.replace("..C#", ".#C#").replace("#........#\n#..R", "#.......##\n#..R"), "walled in"),
    (LAYOUT.replace("#P......C#", "#P.....#C#").replace("#........#\n#..R", "#......#.#\n#..R")
     .replace("#..RRRR..#", "#..RRRR.##"), "cannot be reached"),
])
def test_a_charger_no_robot_can_reach_is_exit_2_naming_the_cell(tmp_path, capsys, layout, what):
    sc = scenario()
    sc["layout"]["text"] = layout
    code, _, err = run_cli(capsys, "run", write(tmp_path, sc), "--out", tmp_path / "out")
    assert code == 2 and "charger 'C'" in err and what in err and "cell x=8, y=1" in err, err


def test_too_many_generated_chargers_is_exit_2_naming_the_key(tmp_path, capsys):
    sc = scenario()
    sc["layout"] = {"generate": {"rack_rows": 2, "rack_blocks": 1, "rack_length": 2, "chargers": 40}}
    code, _, err = run_cli(capsys, "run", write(tmp_path, sc), "--out", tmp_path / "out")
    assert code == 2 and "layout.generate.chargers" in err
