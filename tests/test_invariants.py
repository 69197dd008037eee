"""Property tests: every run's log obeys the CONTRACT invariants; the checks catch broken logs."""
from __future__ import annotations

import pandas as pd
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from helpers import run_generated

from warehouse_ops.eventlog import EventLog, to_frame
from warehouse_ops.invariants import (
    check_log,
    no_swaps,
    one_agent_per_cell,
    slot_bounds,
    stock_conserved,
)
from warehouse_ops.scenario import GenerateConfig

layouts = st.builds(
    GenerateConfig,
    rack_rows=st.integers(1, 3), rack_blocks=st.integers(1, 3), rack_length=st.integers(2, 5),
    rack_depth=st.sampled_from([1, 2]), aisle_width=st.integers(1, 2), cross_aisle_width=st.integers(1, 2),
    front_width=st.integers(2, 4), outbound_stations=st.integers(1, 2), inbound_stations=st.integers(1, 2),
    station_cells=st.integers(1, 2), station_side=st.sampled_from(["left", "bottom"]),
    dock_side=st.sampled_from(["right", "top", "left"]),
)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=layouts, robots=st.integers(1, 10), humans=st.integers(0, 4), seed=st.integers(0, 2**31),
       slotting=st.sampled_from(["emptiest", "closest-open", "random", "abc"]),
       routing=st.sampled_from(["astar", "astar-reserve"]),
       fill=st.sampled_from([0.0, 0.5, 0.95]))
def test_every_run_obeys_the_invariants(cfg, robots, humans, seed, slotting, routing, fill):
    result = run_generated(cfg, seed=seed, humans={"count": humans}, storage={"initial_fill": fill, "skus": 20},
                           robots={"count": robots, "patience_s": 1.5},
                           orders={"outbound": {"rate_per_hour": 300}, "inbound": {"rate_per_hour": 150}},
                           policies={"slotting": slotting, "routing": routing})
    if result is None:
        return
    df = result.events()
    assert check_log(df, result.layout.free) == []
    fill_now = result.world.storage.fill
    assert ((fill_now >= 0) & (fill_now <= result.world.storage.capacity)).all()


def _log(rows):
    log = EventLog()
    for r in rows:
        log.add(*r[:5], **(r[5] if len(r) > 5 else {}))
    return to_frame(log.table())


def test_checks_catch_two_agents_in_one_cell():
    df = _log([(0.0, "spawn", "robot-0", 1, 1), (0.0, "spawn", "robot-1", 3, 1),
               (1.0, "move", "robot-1", 2, 1), (2.0, "move", "robot-0", 2, 1), (5.0, "end")])
    assert one_agent_per_cell(df)


def test_checks_allow_following_but_not_swapping():
    follow = _log([(0.0, "spawn", "robot-0", 1, 1), (0.0, "spawn", "robot-1", 2, 1),
                   (1.0, "move", "robot-1", 3, 1), (1.0, "move", "robot-0", 2, 1), (5.0, "end")])
    assert one_agent_per_cell(follow) == [] and no_swaps(follow) == []
    swap = _log([(0.0, "spawn", "robot-0", 1, 1), (0.0, "spawn", "robot-1", 2, 1),
                 (1.0, "move", "robot-0", 2, 1), (1.0, "move", "robot-1", 1, 1), (5.0, "end")])
    assert no_swaps(swap)


def test_checks_catch_overfull_slots_and_lost_stock():
    over = _log([(0.0, "slot", None, 1, 1, {"slot": "s", "qty": 5}),
                 (0.0, "stock", None, 1, 1, {"slot": "s", "qty": 4, "sku": "a"}),
                 (1.0, "drop", "robot-0", 1, 1, {"slot": "s", "qty": 2, "sku": "a"})])
    assert slot_bounds(over)
    lost = _log([(0.0, "slot", None, 1, 1, {"slot": "s", "qty": 5}),
                 (0.0, "stock", None, 1, 1, {"slot": "s", "qty": 4, "sku": "a"}),
                 (1.0, "pick", "robot-0", 1, 1, {"slot": "s", "qty": 2, "sku": "a"})])
    assert stock_conserved(lost) == []  # still on the robot
    gone = pd.concat([lost, _log([(2.0, "drop", "robot-0", 1, 1, {"slot": "s", "qty": 3, "sku": "a"})])],
                     ignore_index=True)
    assert stock_conserved(gone)
