"""Slot stock bookkeeping: fill, reservations, contents, the holding index, pick choice."""
from __future__ import annotations

import numpy as np
import pytest

from warehouse_ops.distances import DistanceMaps
from warehouse_ops.layout import parse_layout_text
from warehouse_ops.storage import Storage

# Three slots below a corridor; access cells (2,1), (4,1), (6,1).
ROW = "########\n#P.....#\n##R#R#R#\n########\n"
RIGHT_END = (6, 1)  # distances to the access cells: 4, 2, 0


@pytest.fixture
def layout():
    return parse_layout_text(ROW, slot_capacity=10)


@pytest.fixture
def storage(layout):
    return Storage(layout)


@pytest.fixture
def dmap(layout):
    return DistanceMaps(layout.free).to(RIGHT_END)


def test_layout_is_what_the_tests_assume(layout, dmap, storage):
    assert [s.access for s in layout.slots] == [(2, 1), (4, 1), (6, 1)]
    assert storage.distances_from(dmap).tolist() == [4, 2, 0]


def test_a_new_storage_is_empty(storage):
    assert storage.capacity.tolist() == [10, 10, 10]
    assert storage.fill.tolist() == [0, 0, 0]
    assert storage.reserved_in.tolist() == [0, 0, 0]
    assert storage.free_space().tolist() == [10, 10, 10]
    assert storage.contents == [{}, {}, {}]
    assert dict(storage.holding) == {}


def test_stock_fills_a_slot_and_indexes_the_sku(storage):
    storage.stock(1, "a", 3)
    storage.stock(1, "b", 2)
    storage.stock(1, "a", 1)
    storage.stock(2, "a", 4)
    assert storage.fill.tolist() == [0, 6, 4]
    assert storage.contents == [{}, {"a": 4, "b": 2}, {"a": 4}]
    assert storage.holding["a"] == {1, 2} and storage.holding["b"] == {1}
    assert storage.free_space().tolist() == [10, 4, 6]
    assert storage.available(1, "a") == 4 and storage.available(0, "a") == 0


def test_stock_beyond_capacity_is_refused_and_changes_nothing(storage):
    storage.stock(0, "a", 8)
    with pytest.raises(ValueError, match="overflow"):
        storage.stock(0, "b", 3)
    assert storage.fill.tolist() == [8, 0, 0]
    assert storage.contents[0] == {"a": 8}
    assert "b" not in storage.holding or storage.holding["b"] == set()


def test_reserve_put_holds_space_and_drop_stores_it(storage):
    storage.stock(0, "a", 2)
    storage.reserve_put(0, 5)
    assert storage.reserved_in.tolist() == [5, 0, 0]
    assert storage.fill.tolist() == [2, 0, 0]
    assert storage.free_space().tolist() == [3, 10, 10]
    assert storage.contents[0] == {"a": 2}
    storage.drop(0, "c", 5)
    assert storage.reserved_in.tolist() == [0, 0, 0]
    assert storage.fill.tolist() == [7, 0, 0]
    assert storage.free_space().tolist() == [3, 10, 10]
    assert storage.contents[0] == {"a": 2, "c": 5}
    assert storage.holding["c"] == {0}


def test_reserve_put_up_to_exactly_the_free_space(storage):
    storage.stock(2, "a", 4)
    storage.reserve_put(2, 6)
    assert storage.free_space()[2] == 0


def test_over_reserving_space_is_a_value_error(storage):
    storage.stock(1, "a", 4)
    storage.reserve_put(1, 5)
    with pytest.raises(ValueError, match="no room"):
        storage.reserve_put(1, 2)  # 4 stored + 5 reserved + 2 > 10
    assert storage.reserved_in.tolist() == [0, 5, 0]
    with pytest.raises(ValueError):
        storage.reserve_put(0, 11)
    assert storage.reserved_in.tolist() == [0, 5, 0]


def test_reserve_pick_and_pick(storage):
    storage.stock(0, "a", 5)
    storage.reserve_pick(0, "a", 3)
    assert storage.available(0, "a") == 2
    assert storage.fill[0] == 5 and storage.contents[0] == {"a": 5}
    storage.pick(0, "a", 3)
    assert storage.fill.tolist() == [2, 0, 0]
    assert storage.contents[0] == {"a": 2}
    assert storage.available(0, "a") == 2
    assert storage.holding["a"] == {0}
    assert storage.free_space().tolist() == [8, 10, 10]


def test_picking_the_last_unit_drops_the_sku_from_the_slot_and_index(storage):
    storage.stock(0, "a", 2)
    storage.stock(0, "b", 1)
    storage.stock(1, "a", 1)
    storage.reserve_pick(0, "a", 2)
    storage.pick(0, "a", 2)
    assert storage.contents[0] == {"b": 1}
    assert storage.holding["a"] == {1}
    assert storage.holding["b"] == {0}
    assert storage.fill.tolist() == [1, 1, 0]


def test_over_promising_units_is_a_value_error(storage):
    storage.stock(0, "a", 4)
    storage.reserve_pick(0, "a", 3)
    with pytest.raises(ValueError, match="to promise"):
        storage.reserve_pick(0, "a", 2)  # only 1 left unpromised
    assert storage.available(0, "a") == 1
    with pytest.raises(ValueError):
        storage.reserve_pick(1, "a", 1)  # slot 1 holds none
    with pytest.raises(ValueError):
        storage.reserve_pick(0, "zzz", 1)  # sku not stored anywhere


def test_choose_pick_takes_the_nearest_slot_with_enough(storage, dmap):
    storage.stock(0, "a", 5)  # distance 4
    storage.stock(1, "a", 2)  # distance 2
    storage.stock(2, "a", 3)  # distance 0
    assert storage.choose_pick("a", 3, dmap) == (2, 3)
    assert storage.choose_pick("a", 2, dmap) == (2, 2)
    assert storage.choose_pick("a", 4, dmap) == (0, 4)  # only slot 0 has 4


def test_choose_pick_uses_the_distance_map_not_the_slot_order(layout, storage):
    storage.stock(0, "a", 5)
    storage.stock(1, "a", 5)
    storage.stock(2, "a", 5)
    maps = DistanceMaps(layout.free)
    assert storage.choose_pick("a", 1, maps.to((6, 1))) == (2, 1)
    assert storage.choose_pick("a", 1, maps.to((1, 1))) == (0, 1)
    assert storage.choose_pick("a", 1, maps.to((4, 1))) == (1, 1)


def test_choose_pick_breaks_distance_ties_by_lowest_index(layout, storage):
    storage.stock(0, "a", 5)
    storage.stock(1, "a", 5)
    storage.stock(2, "a", 5)
    middle = DistanceMaps(layout.free).to((3, 1))  # slots 0 and 1 both at distance 1
    assert storage.choose_pick("a", 2, middle) == (0, 2)


def test_choose_pick_falls_back_to_the_fullest(storage, dmap):
    storage.stock(0, "a", 5)
    storage.stock(1, "a", 2)
    storage.stock(2, "a", 3)
    assert storage.choose_pick("a", 6, dmap) == (0, 5)


def test_choose_pick_fullest_fallback_breaks_ties_by_lowest_index(storage, dmap):
    storage.stock(0, "a", 2)
    storage.stock(1, "a", 4)
    storage.stock(2, "a", 4)
    assert storage.choose_pick("a", 9, dmap) == (1, 4)


def test_choose_pick_ignores_promised_units(storage, dmap):
    storage.stock(0, "a", 5)
    storage.stock(1, "a", 2)
    storage.stock(2, "a", 3)
    storage.reserve_pick(2, "a", 2)  # nearest slot: 1 unit left unpromised
    assert storage.choose_pick("a", 2, dmap) == (1, 2)
    storage.reserve_pick(0, "a", 3)  # slot 0: 2 left
    # none has 4 unpromised: the fullest by available units, not by contents
    assert storage.choose_pick("a", 4, dmap) == (0, 2)
    storage.reserve_pick(0, "a", 2)
    storage.reserve_pick(1, "a", 2)
    assert storage.choose_pick("a", 4, dmap) == (2, 1)
    storage.reserve_pick(2, "a", 1)
    assert storage.choose_pick("a", 1, dmap) is None


def test_choose_pick_without_stock_is_none(storage, dmap):
    assert storage.choose_pick("a", 1, dmap) is None
    storage.stock(0, "b", 3)
    assert storage.choose_pick("a", 1, dmap) is None


def test_choose_pick_puts_unreachable_slots_last(storage, layout):
    storage.stock(0, "a", 5)
    storage.stock(1, "a", 5)
    storage.stock(2, "a", 5)
    dmap = np.full(layout.free.shape, 7, dtype=np.int32)
    dmap[1, 2] = -1  # slot 0 unreachable
    dmap[1, 4] = 3
    assert storage.choose_pick("a", 1, dmap) == (1, 1)
    dmap[1, 4] = -1
    assert storage.choose_pick("a", 1, dmap) == (2, 1)
