"""``astar``: networkx A* over the grid graph with a cached exact-distance heuristic.

The heuristic is the goal's BFS distance map (computed once per goal and
kept). With no cells to avoid that heuristic is exact, and A* then expands
only cells of a shortest path: we return that path directly by descending the
map, which is what A* would find. With cells to avoid (a robot re-planning
around a blocker), a first step beside the blocked line whose own tree path
avoids them is taken when it is provably optimal; otherwise networkx
``astar_path`` runs on the grid graph with those cells cut out, still guided
by the same admissible heuristic, scaled by 1 + eps to break ties.

On a grid most cells between start and goal lie on some shortest path, so
they tie on f = g + h, and networkx takes ties first in, first out: A*
then expands the whole band of shortest paths. With h scaled by
1 + eps, ties go to the cell nearer the goal. The path it returns costs at
most (1 + eps) times the optimum C* (weighted A*); eps < 1 / (2 * cells)
makes eps * C* < 1, and costs are whole steps, so the path is still a
shortest one. On medium.yaml's map that cut replans with a blocked cell from
2.6 to 0.36 ms, same lengths.

When turning or acceleration costs time (``robots.turn_s`` > 0 or
``robots.accel``), robots plan with :mod:`.turning` instead: A* over
(cell, heading) states from the robot's heading, least travel time rather
than fewest cells.
"""
from __future__ import annotations

import networkx as nx

from ..distances import DistanceMaps
from ..layout import Cell, Layout
from ..motion import Motion
from .paths import PathRouter
from .turning import TurnCosts, plan_turning


def grid_graph(layout: Layout) -> nx.Graph:
    """The 4-connected graph of free cells, nodes (x, y)."""
    g = nx.Graph()
    g.add_nodes_from(layout.free_cells)
    for x, y in layout.free_cells:
        for nb in ((x + 1, y), (x, y + 1)):
            if layout.is_free(nb):
                g.add_edge((x, y), nb)
    return g


class AStarRouter(PathRouter):
    """Shortest paths; waits and re-plans around blockers (the weak baseline).

    ## Needs
    Nothing but the map.

    ## Settings
    None.

    ## Events
    ``move``; ``turn`` (with ``robots.turn_s``); ``wait`` and ``blocked`` at a taken cell; ``replan`` (around
    it), ``deadlock`` (a wait-for cycle, backed off by a step aside).

    ## KPIs
    ``travel_cells``, ``wait_s``, ``blocked_moves``, ``deadlocks``.
    """

    def __init__(self, layout: Layout, distances: DistanceMaps, policy_dir: str | None = None, settings=None):
        super().__init__(layout, distances, policy_dir, settings)
        self._graph: nx.Graph | None = None
        self.costs: TurnCosts | None = None

    def attach(self, world) -> None:
        """Plan over (cell, heading) states when the scenario's motion makes turns cost time."""
        motion = Motion.of(world.config.robots)
        self.costs = None if motion.plain else TurnCosts.of(motion)

    def planner(self, robot):
        """:meth:`plan` from *robot*'s heading at the time of asking, when turns cost time."""
        if self.costs is None:
            return self.plan
        return lambda start, goal, avoid=frozenset(): self.plan(start, goal, avoid, heading=robot.heading)

    @property
    def graph(self) -> nx.Graph:
        if self._graph is None:
            self._graph = grid_graph(self.layout)
        return self._graph

    def plan(self, start: Cell, goal: Cell, avoid: frozenset[Cell] = frozenset(),
             heading: int | None = None) -> list[Cell] | None:
        """A shortest path from *start* to *goal* not entering *avoid* (quickest from *heading* when turns cost time)."""
        if self.costs is not None:
            if goal in avoid:
                return None
            return plan_turning(self.layout.free, self.distances.to(goal), start, goal, heading, self.costs, avoid)
        if not avoid:
            return self.distances.path(start, goal)
        dmap = self.distances.to(goal)
        if dmap[start[1], start[0]] < 0 or goal in avoid:
            return None
        detour = self._first_step_detour(start, goal, avoid, dmap)
        if detour is not None:
            return detour

        def weight(u, v, _):
            return None if v in avoid else 1

        tie_break = 1.0 + 1.0 / (2 * (self.layout.free.size + 1))

        def heuristic(u, _):
            return int(dmap[u[1], u[0]]) * tie_break

        try:
            return nx.astar_path(self.graph, start, goal, heuristic=heuristic, weight=weight)
        except nx.NetworkXNoPath:
            return None

    def _first_step_detour(self, start, goal, avoid, dmap) -> list[Cell] | None:
        """A shortest path avoiding *avoid*, if one starts with a step off the blocked line.

        Every path avoiding *avoid* is at least 1 + d(n) long for its first
        cell n (d = unconstrained distance). So if the nearest allowed first
        step n has a shortest path (up its BFS tree) that avoids *avoid*, that
        path is optimal; otherwise this returns None and A* searches.
        """
        firsts = [n for n in self.layout.neighbours(start) if n not in avoid and dmap[n[1], n[0]] >= 0]
        if not firsts:
            return None
        best = min(int(dmap[n[1], n[0]]) for n in firsts)
        for n in sorted(firsts, key=lambda c: (int(dmap[c[1], c[0]]), c[1], c[0])):
            if int(dmap[n[1], n[0]]) > best:
                break
            rest = self.distances.path(n, goal)
            if not avoid.intersection(rest):
                return [start] + rest
        return None
