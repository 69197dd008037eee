"""Generated rack-and-aisle layouts: sizes, slots, stations, homes, errors.

Parameter sets for the bundled scenarios (other GenerateConfig fields at their
defaults: rack_length=10, rack_depth=2, aisle_width=1, cross_aisle_width=1,
border_width=1, station_side=left, dock_side=right):

* medium, 161 x 63 (the MovingAI warehouse-10-20-10-2-1 geometry):
  ``rack_rows=20, rack_blocks=10, front_width=25`` -> 4,000 slots
* large, 321 x 123 (the MovingAI warehouse-20-40-10-2-1 geometry):
  ``rack_rows=40, rack_blocks=20, front_width=50`` -> 16,000 slots
"""
from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from warehouse_ops.distances import components
from warehouse_ops.errors import InputError
from warehouse_ops.generate import generate_layout_text, layout_size
from warehouse_ops.layout import NEIGHBOURS, parse_layout_text
from warehouse_ops.scenario import GenerateConfig

SMALL = dict(rack_rows=4, rack_blocks=3, rack_length=6, front_width=4, homes=4)
MEDIUM = dict(rack_rows=20, rack_blocks=10, front_width=25)
LARGE = dict(rack_rows=40, rack_blocks=20, front_width=50)
SIDES = ("left", "right", "top", "bottom")


def generate(**kw):
    """Config, text and parsed layout for keyword parameters."""
    config = GenerateConfig(**kw)
    text = generate_layout_text(config)
    return config, text, parse_layout_text(text)


def wall_line(layout, side: str) -> set:
    """Cells of the first free row/column inside the *side* wall."""
    w, h = layout.width, layout.height
    if side == "left":
        return {(1, y) for y in range(h)}
    if side == "right":
        return {(w - 2, y) for y in range(h)}
    if side == "top":
        return {(x, 1) for x in range(w)}
    return {(x, h - 2) for x in range(w)}


def check_layout(config: GenerateConfig, layout) -> None:
    """The invariants every generated layout keeps."""
    c = config
    assert (layout.width, layout.height) == layout_size(c)
    assert len(layout.slots) == c.rack_rows * c.rack_blocks * c.rack_length * c.rack_depth
    assert len(layout.stations_of("outbound")) == c.outbound_stations
    assert len(layout.stations_of("inbound")) == c.inbound_stations
    assert all(s.capacity == c.station_cells for s in layout.stations)
    for s in layout.stations_of("outbound"):
        assert set(s.cells) <= wall_line(layout, c.station_side)
    for s in layout.stations_of("inbound"):
        assert set(s.cells) <= wall_line(layout, c.dock_side)
    assert len(layout.homes) == c.homes
    # no station cell is a slot's access cell
    assert not layout.station_cells & layout.access_cells
    # parked robots block nothing: no home touches a station or is an access
    # cell, and without the homes every station and access cell stays connected
    homes = set(layout.homes)
    assert not homes & layout.access_cells
    for x, y in homes:
        assert not {(x + dx, y + dy) for dx, dy in NEIGHBOURS} & layout.station_cells
    free = layout.free.copy()
    for x, y in homes:
        free[y, x] = False
    label = components(free)
    needed = list(layout.station_cells) + list(layout.access_cells)
    assert len({label[y, x] for x, y in needed}) == 1
    assert 0 not in {label[y, x] for x, y in needed}


def test_small_layout():
    config, text, layout = generate(**SMALL)
    assert layout_size(config) == (30, 15)
    assert text.splitlines()[0] == "#" * 30
    check_layout(config, layout)
    assert [len(s.cells) for s in layout.stations] == [2, 2, 2]
    assert text == generate_layout_text(config)  # deterministic


@pytest.mark.parametrize("kw, size", [(MEDIUM, (161, 63)), (LARGE, (321, 123))])
def test_benchmark_sizes(kw, size):
    config, _, layout = generate(**kw)
    assert layout_size(config) == size
    check_layout(config, layout)


def test_medium_matches_movingai_rack_pattern():
    """Same free/blocked pattern as warehouse-10-20-10-2-1 in the rack area's rows."""
    _, text, _ = generate(**MEDIUM)
    rows = text.splitlines()
    assert rows[2] == "#" + "." * 25 + ".".join(["R" * 10] * 10) + "." * 25 + "#"
    assert rows[4] == "#" + "." * 159 + "#"


@pytest.mark.parametrize("station_side, dock_side", list(itertools.product(SIDES, SIDES)))
def test_every_side_combination(station_side, dock_side):
    config, _, layout = generate(rack_rows=5, rack_blocks=2, rack_length=5, front_width=4,
                                 outbound_stations=2, inbound_stations=2, homes=3,
                                 station_side=station_side, dock_side=dock_side)
    check_layout(config, layout)


@pytest.mark.parametrize("side", SIDES)
def test_same_side_interleaves_and_separates(side):
    config, _, layout = generate(rack_rows=6, rack_blocks=3, rack_length=6, front_width=4,
                                 outbound_stations=3, inbound_stations=2, station_cells=2,
                                 station_side=side, dock_side=side)
    check_layout(config, layout)
    vertical = side in ("left", "right")
    runs = sorted((min(c[1] if vertical else c[0] for c in s.cells), s.kind) for s in layout.stations)
    assert [kind[0] for _, kind in runs] == ["o", "i", "o", "i", "o"]
    starts = [start for start, _ in runs]
    assert all(b - a >= 2 + 1 for a, b in zip(starts, starts[1:]))  # 2 cells + a free one


def test_depth_one_and_wide_aisles():
    config, _, layout = generate(rack_rows=3, rack_blocks=2, rack_length=4, rack_depth=1,
                                 aisle_width=2, cross_aisle_width=3, border_width=2,
                                 front_width=6, homes=6, station_side="bottom", dock_side="left")
    check_layout(config, layout)


def test_no_homes_and_one_kind_only():
    config, text, layout = generate(rack_rows=2, rack_blocks=2, rack_length=4,
                                    inbound_stations=0, homes=0)
    check_layout(config, layout)
    assert "H" not in text and "D" not in text


@pytest.mark.parametrize("kw, key", [
    (dict(rack_rows=1, outbound_stations=5), "layout.generate.outbound_stations"),
    (dict(rack_rows=1, outbound_stations=1, inbound_stations=4), "layout.generate.inbound_stations"),
    (dict(rack_rows=2, station_side="right", outbound_stations=2, inbound_stations=2),
     "layout.generate.outbound_stations"),
    (dict(outbound_stations=0, inbound_stations=0), "layout.generate.outbound_stations"),
    (dict(front_width=3, homes=1), "layout.generate.homes"),
    (dict(front_width=4, homes=500), "layout.generate.homes"),
    (dict(front_width=1, station_side="top"), "layout.generate.front_width"),
])
def test_infeasible_parameters_name_the_key(kw, key):
    with pytest.raises(InputError, match=key.replace(".", r"\.")):
        generate_layout_text(GenerateConfig(**kw))


def test_homes_error_says_how_many_fit():
    with pytest.raises(InputError, match=r"500 homes do not fit in the front area \(room for 6: "):
        generate_layout_text(GenerateConfig(front_width=4, homes=500))


configs = st.builds(
    GenerateConfig,
    rack_rows=st.integers(1, 6), rack_blocks=st.integers(1, 3), rack_length=st.integers(1, 6),
    rack_depth=st.sampled_from([1, 2]), aisle_width=st.integers(1, 3),
    cross_aisle_width=st.integers(1, 3), border_width=st.integers(1, 3),
    station_side=st.sampled_from(SIDES), dock_side=st.sampled_from(SIDES),
    front_width=st.integers(1, 7), outbound_stations=st.integers(0, 3),
    inbound_stations=st.integers(0, 2), station_cells=st.integers(1, 3),
    homes=st.sampled_from([0, 0, 1, 2, 5, 12]))


@settings(max_examples=300, deadline=None)
@given(configs)
def test_random_configs_are_valid_or_rejected(config):
    try:
        text = generate_layout_text(config)
    except InputError as err:
        assert str(err).startswith("layout.generate.")
        return
    layout = parse_layout_text(text)
    check_layout(config, layout)
    assert np.array_equal(layout.free[0], np.zeros(layout.width, bool))  # outer wall
