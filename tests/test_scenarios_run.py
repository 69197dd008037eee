"""Every bundled scenario loads and runs (briefly), and its log is sound."""
from __future__ import annotations

from pathlib import Path

import pytest

from warehouse_ops.invariants import check_log
from warehouse_ops.scenario import load_scenario
from warehouse_ops.simulation import simulate

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").rglob("*.yaml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_bundled_scenario_runs(path):
    sc = load_scenario(path, ["duration_s=300", "warmup_s=0"])
    result = simulate(sc)
    df = result.events()
    assert check_log(df, result.layout.free) == []
    k = result.kpis
    assert k["robots"] == sc.robots.count
    if sc.robots.count:
        assert k["travel_cells"] > 0
    assert k["orders_arrived"] > 0
