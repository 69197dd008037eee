"""Small scenario builders shared by the tests."""
from __future__ import annotations

from pathlib import Path

from warehouse_ops.cli import main
from warehouse_ops.scenario import scenario_from_dict

SCENARIOS_DIR = Path(__file__).resolve().parents[1] / "scenarios"
CONTRACT_KPIS = ("orders_arrived", "orders_completed", "throughput_per_hour", "cycle_time_mean_s",
                 "cycle_time_p95_s", "robot_utilization", "travel_cells", "wait_s", "blocked_moves",
                 "near_misses", "deadlocks", "storage_utilization", "sim_time_s", "wall_time_s", "events")
"""The keys CONTRACT promises in kpis.json (written here once, as CONTRACT lists them)."""
CONTRACT_COLUMNS = ("t", "event", "agent", "x", "y", "order", "slot", "qty", "sku")
"""The columns CONTRACT promises in events.parquet."""


def bundled_scenarios() -> list[Path]:
    """Every scenario file under ``scenarios/`` (sweep files, under ``scenarios/sweeps/``, are not scenarios)."""
    return sorted(p for p in SCENARIOS_DIR.rglob("*.yaml") if "sweeps" not in p.relative_to(SCENARIOS_DIR).parts)


def inline_scenario(layout: str, **sections):
    """A scenario on an inline layout; keyword arguments are top-level sections."""
    data = {"name": "t", "seed": 1, "duration_s": 600, "layout": {"text": layout, "slot_capacity": 10}}
    data.update(sections)
    return scenario_from_dict(data)


def run_generated(cfg, **sections):
    """Simulate 400 s on the layout *cfg* generates (``slot_capacity`` 8): the result, or None when the
    generator's parameters are infeasible or the floor has no room for the agents (input errors tested elsewhere).

    *sections* are the scenario's other top-level sections (``robots`` and ``humans`` with their counts).
    """
    from warehouse_ops.generate import generate_layout_text
    from warehouse_ops.simulation import simulate
    try:
        text = generate_layout_text(cfg)
    except Exception:  # infeasible generator parameters: not the caller's subject
        return None
    data = {"name": "prop", "duration_s": 400, "layout": {"text": text, "slot_capacity": 8}, **sections}
    agents = data["robots"]["count"] + data.get("humans", {}).get("count", 0)
    budget = 60 * (agents + 1) * 400  # kernel events: far above any real run, so a hang fails
    try:
        return simulate(scenario_from_dict(data), max_events=budget)
    except Exception as err:
        if "room for" in str(err) or "no room" in str(err):
            return None
        raise


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    """main(argv) in-process: (exit code, stdout, stderr)."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def bad_input(capsys, *argv) -> str:
    """Run a command that must fail with exit code 2 and one clear message; that message."""
    code, out, err = run_cli(capsys, *argv)
    assert code == 2, (out, err)
    assert "Traceback" not in err and err.startswith("warehouse-ops: error: "), err
    return err
