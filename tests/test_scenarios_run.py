"""Every bundled scenario (``scenarios/**/*.yaml`` but the sweeps) loads and runs briefly, and its log is sound;
the library's scenarios show what their headers promise."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import bundled_scenarios

from warehouse_ops.invariants import check_log
from warehouse_ops.layout import read_layout_file
from warehouse_ops.orders import profile_factor
from warehouse_ops.scenario import load_scenario
from warehouse_ops.simulation import build_layout, simulate

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = bundled_scenarios()


def brief(path: Path, *sets: str):
    """The scenario cut short: 300 simulated seconds (30 in lifelong mode, where every step is busy)."""
    mode = load_scenario(path).orders.mode
    return load_scenario(path, [f"duration_s={30 if mode == 'lifelong' else 300}", "warmup_s=0", *sets])


def test_the_library_is_found():
    names = {p.relative_to(ROOT / "scenarios").as_posix() for p in SCENARIOS}
    assert {"demo.yaml", "small.yaml", "medium.yaml", "large.yaml", "paper/nav_8x8.yaml", "peak_day.yaml",
            "human_heavy.yaml", "inbound_heavy.yaml", "narrow_aisle.yaml", "lifelong_wfi.yaml",
            "movingai.yaml", "peak_fleet.yaml", "batching_b2b.yaml"} <= names


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.relative_to(ROOT / "scenarios").as_posix() for p in SCENARIOS])
def test_bundled_scenario_runs(path):
    assert path.read_text().startswith("#"), "each scenario opens with a comment saying what question it answers"
    sc = brief(path)
    result = simulate(sc, progress=False)
    df = result.events()
    assert check_log(df, result.layout.free) == []
    k = result.kpis
    assert k["robots"] == sc.robots.count
    if sc.robots.count:
        assert k["travel_cells"] > 0
    if sc.orders.mode == "lifelong":
        assert k["goals_reached"] > 0
    else:
        assert k["orders_arrived"] > 0


def test_peak_day_rate_peaks_in_the_evening():
    out = load_scenario(ROOT / "scenarios/peak_day.yaml").orders.outbound
    factor = profile_factor(out.profile, out.period_s)
    hours = np.arange(0, 16.01, 0.25)
    peak = hours[int(np.argmax([factor(h * 3600) for h in hours]))]
    assert peak == 13 and factor(13 * 3600) == 2.5 and factor(0) == 0.5  # 19:00, t = 0 is 06:00


def test_peak_fleet_deliveries_bring_the_units_its_orders_take():
    """Stock keeps up, so the fleet and chargers limit on-time shipping (b2c: 1.5 lines of 1.2 units an order)."""
    sc = load_scenario(ROOT / "scenarios/peak_fleet.yaml")
    out, inb = sc.orders.outbound, sc.orders.inbound
    factor = profile_factor(out.profile, out.period_s)
    mean_factor = np.mean([factor(t) for t in np.linspace(0, sc.duration_s, 961)])
    demand = out.rate_per_hour * mean_factor * 1.5 * 1.2
    assert 1.0 <= inb.rate_per_hour * inb.qty_mean / demand < 1.2
    assert sc.robots.battery is not None and sc.layout.generate.chargers > 0 and out.due_s


def test_human_heavy_robots_stop_for_pickers():
    k = simulate(brief(ROOT / "scenarios/human_heavy.yaml"), progress=False).kpis
    assert k["safety_stops"] > 0 and k["near_misses"] > 0


def test_inbound_heavy_receives_more_than_it_ships():
    k = simulate(brief(ROOT / "scenarios/inbound_heavy.yaml"), progress=False).kpis
    assert k["inbound_completed"] > k["outbound_completed"] > 0


def test_narrow_aisles_deadlock_with_astar_and_much_less_with_reservations():
    path = ROOT / "scenarios/narrow_aisle.yaml"
    astar = simulate(brief(path), progress=False).kpis
    reserve = simulate(brief(path, "policies.routing=astar-reserve"), progress=False).kpis
    assert astar["deadlocks"] >= 10 and reserve["deadlocks"] * 5 <= astar["deadlocks"]


def test_lifelong_layout_is_the_wfi_warehouse_inside_a_wall(lifelong_dir):
    wfi = lifelong_dir / "wfi_warehouse.map"
    ours = build_layout(load_scenario(ROOT / "scenarios/lifelong_wfi.yaml")).free
    theirs = read_layout_file(wfi).free
    assert ours.shape == (theirs.shape[0] + 2, theirs.shape[1] + 2)
    assert not ours[0].any() and not ours[-1].any() and not ours[:, 0].any() and not ours[:, -1].any()
    assert np.array_equal(ours[1:-1, 1:-1], theirs)


def test_movingai_scenario_takes_a_map_from_the_command_line(map_path):
    sc = brief(ROOT / "scenarios/movingai.yaml", f"layout.map={map_path('warehouse-10-20-10-2-1')}")
    result = simulate(sc, progress=False)
    assert result.layout.free.shape == (63, 161)
    assert len(result.layout.stations_of("outbound")) == sc.layout.outbound_stations
    assert result.kpis["orders_arrived"] > 0 and check_log(result.events(), result.layout.free) == []
