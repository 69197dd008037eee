"""Pick sequencing: the annealed open path through a trip's picks against brute force, on a real layout."""
from __future__ import annotations

import numpy as np
import pytest
from helpers import SCENARIOS_DIR

from warehouse_ops.distances import DistanceMaps
from warehouse_ops.scenario import load_scenario
from warehouse_ops.sequencing import anneal, brute_force, matrix, path_length, sequence
from warehouse_ops.simulation import build_layout
from warehouse_ops.storage import Storage


@pytest.fixture(scope="module")
def grid():
    """small.yaml's floor: its layout, distance maps and slot access cells."""
    layout = build_layout(load_scenario(SCENARIOS_DIR / "small.yaml"))
    return layout, DistanceMaps(layout.free), sorted({s.access for s in Storage(layout).slots})


def random_trip(grid, rng, most):
    layout, maps, access = grid
    free = [(int(x), int(y)) for y, x in np.argwhere(layout.free)]
    stops = [access[i] for i in rng.choice(len(access), int(rng.integers(1, most + 1)), replace=False)]
    start = free[int(rng.integers(len(free)))]
    end = layout.stations[int(rng.integers(len(layout.stations)))].cells[0]
    return start, stops, end, maps.distance


def test_the_sequencer_equals_brute_force_on_tiny_trips(grid):
    rng = np.random.default_rng(7)
    for _ in range(60):
        start, stops, end, distance = random_trip(grid, rng, 4)
        dist = matrix(start, stops, end, distance)
        order = sequence(start, stops, end, distance)
        assert sorted(order) == list(range(len(stops)))
        assert path_length(order, dist) == path_length(brute_force(dist), dist)


def test_brute_force_and_the_sequencer_walk_a_corridor_in_order():
    """Stops on one line between the start (left) and the end (right): the only optimum is left to right."""
    xs = [7, 2, 9, 4, 5]
    stops = [(x, 0) for x in xs]
    dist = matrix((0, 0), stops, (12, 0), lambda a, b: abs(a[0] - b[0]) + abs(a[1] - b[1]))
    best = list(np.argsort(xs))
    assert brute_force(dist) == best and anneal(dist) == best
    assert path_length(best, dist) == 12 and path_length(list(range(5)), dist) > 12


def test_the_open_path_ends_at_the_station_not_back_at_the_start():
    """Start and end far apart with one stop beside each: the path goes start-side stop first."""
    stops = [(10, 0), (1, 0)]
    dist = matrix((0, 0), stops, (11, 0), lambda a, b: abs(a[0] - b[0]))
    assert anneal(dist) == [1, 0] and path_length([1, 0], dist) == 11


def test_a_trip_of_one_or_none_needs_no_search():
    dist = matrix((0, 0), [(3, 0)], (5, 0), lambda a, b: abs(a[0] - b[0]))
    assert anneal(dist) == [0] and brute_force(dist) == [0]
    assert anneal(matrix((0, 0), [], (5, 0), lambda a, b: 0)) == []
