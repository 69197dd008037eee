"""The routing protocol and its registry: policies are looked up by name."""
from __future__ import annotations

from typing import Callable, Protocol

from ..distances import DistanceMaps
from ..errors import InputError
from ..layout import Cell, Layout


class Router(Protocol):
    """Answers: which cells take an agent from *start* to *goal*?"""
    name: str

    def plan(self, start: Cell, goal: Cell, avoid: frozenset[Cell] = frozenset()) -> list[Cell] | None:
        """Cells start..goal (both included) avoiding *avoid*, or None."""


ROUTERS: dict[str, Callable[..., Router]] = {}
PLANNED = {"astar-reserve": "issue 3", "dqn": "issue 4", "qtables": "issue 6"}


def register(name: str):
    """Class decorator: make a router available under *name*."""
    def deco(cls):
        ROUTERS[name] = cls
        cls.name = name
        return cls
    return deco


def make_router(name: str, layout: Layout, distances: DistanceMaps, policy_dir: str | None = None) -> Router:
    """The router called *name*; unknown names are input errors."""
    from . import astar  # noqa: F401  (registers)
    if name in ROUTERS:
        return ROUTERS[name](layout, distances, policy_dir=policy_dir)
    if name in PLANNED:
        raise InputError(f"routing {name!r} is not in this version yet ({PLANNED[name]}); "
                         f"available: {', '.join(sorted(ROUTERS))}")
    raise InputError(f"unknown routing policy {name!r}; available: {', '.join(sorted(ROUTERS))}")
