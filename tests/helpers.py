"""Small scenario builders shared by the tests."""
from __future__ import annotations

from warehouse_ops.scenario import scenario_from_dict


def inline_scenario(layout: str, **sections):
    """A scenario on an inline layout; keyword arguments are top-level sections."""
    data = {"name": "t", "seed": 1, "duration_s": 600, "layout": {"text": layout, "slot_capacity": 10}}
    data.update(sections)
    return scenario_from_dict(data)
