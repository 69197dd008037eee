"""Pick sequencing: the order in which a tote trip visits its picks.

A trip is an open path: from the robot's cell through the access cells of its
picks to the station, over the layout's true (BFS) distances. The order comes
from networkx's simulated-annealing TSP (``simulated_annealing_tsp``, started
from its greedy tour) on the complete graph of those cells, where the edge
from the start to the station weighs minus the sum of all distances: every
tour worth having uses that edge, and the tour less that edge is the open
path start..station. The annealing runs short (``MAX_ITERATIONS``,
``N_INNER``) with a fixed seed: the same trip always gets the same order. A
trip of two picks just compares its two orders.
``benchmarks/sequencing.py`` measures it against the optimum by brute force
(on 200 random trips of up to 8 picks on medium.yaml: about 3% longer on
average, about 1 ms a trip; networkx's defaults give about 2% at 25 ms).
"""
from __future__ import annotations

from itertools import permutations
from typing import Callable, Sequence

from .layout import Cell

Distance = Callable[[Cell, Cell], int]
SEED = 0
"""the annealing's seed: deterministic, no global random state"""
MAX_ITERATIONS = 2
"""the annealing stops after this many temperatures without improvement"""
N_INNER = 20
"""moves tried per temperature"""


def matrix(start: Cell, stops: Sequence[Cell], end: Cell, distance: Distance) -> list[list[int]]:
    """Distances between the nodes start, *stops*..., end (in that order).

    Grid distances are symmetric, so each pair is asked once, towards the
    later node: the start (the robot's cell, anywhere) is never a goal whose
    distance map would have to be computed.
    """
    nodes = [start, *stops, end]
    dist = [[0] * len(nodes) for _ in nodes]
    for j, b in enumerate(nodes):
        for i in range(j):
            dist[i][j] = dist[j][i] = distance(nodes[i], b)
    return dist


def path_length(order: Sequence[int], dist: list[list[int]]) -> int:
    """Length of the open path start -> the stops in *order* (indices into the stops) -> end."""
    nodes = [0, *(i + 1 for i in order), len(dist) - 1]
    return sum(dist[a][b] for a, b in zip(nodes, nodes[1:]))


def brute_force(dist: list[list[int]]) -> list[int]:
    """The optimal order of the stops (every permutation tried; first on ties)."""
    n = len(dist) - 2
    return list(min(permutations(range(n)), key=lambda p: path_length(p, dist)))


def anneal(dist: list[list[int]]) -> list[int]:
    """The order of the stops from networkx's simulated-annealing TSP, the start-end edge forced into the tour.

    Up to two stops there is nothing to search: both orders are compared.
    """
    n = len(dist) - 2
    if n <= 2:
        return brute_force(dist)
    import networkx as nx
    from networkx.algorithms.approximation import simulated_annealing_tsp
    end = n + 1
    g = nx.complete_graph(n + 2)
    for a, b in g.edges:
        g[a][b]["weight"] = dist[a][b]
    g[0][end]["weight"] = -1 - sum(map(sum, dist))
    cycle = simulated_annealing_tsp(g, "greedy", source=0, seed=SEED, max_iterations=MAX_ITERATIONS,
                                    N_inner=N_INNER)[:-1]
    if cycle[1] == end:  # start, end, stops...: walk it the other way
        cycle = [0, *cycle[:0:-1]]
    return [v - 1 for v in cycle[1:-1]]


def sequence(start: Cell, stops: Sequence[Cell], end: Cell, distance: Distance) -> list[int]:
    """The order (indices into *stops*) in which to visit them on the way from *start* to *end*."""
    return anneal(matrix(start, stops, end, distance))
