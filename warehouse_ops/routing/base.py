"""The routing protocol and its registry: policies are looked up by name."""
from __future__ import annotations

from typing import Protocol

from ..distances import DistanceMaps
from ..layout import Cell, Layout
from ..registry import Registry


class Router(Protocol):
    """Answers: which cells take an agent from *start* to *goal*?"""
    name: str

    def plan(self, start: Cell, goal: Cell, avoid: frozenset[Cell] = frozenset()) -> list[Cell] | None:
        """Cells start..goal (both included) avoiding *avoid*, or None."""


ROUTERS = Registry("routing", planned={})
register = ROUTERS.register


def load_routers() -> Registry:
    """The registry with every built-in router imported."""
    from . import astar, learned, qtables, reserve  # noqa: F401  (registers)
    return ROUTERS


def make_router(name: str, layout: Layout, distances: DistanceMaps, policy_dir: str | None = None,
                **settings) -> Router:
    """The router called *name*, built with its *settings*; unknown names are input errors."""
    return load_routers().get(name)(layout, distances, policy_dir=policy_dir, **settings)
