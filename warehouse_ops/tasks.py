"""Robot tasks made from orders: one pick per outbound line, one put-away per delivery; trips carry them."""
from __future__ import annotations

import math
from dataclasses import dataclass

from .layout import Station


@dataclass
class Task:
    """A robot's errand: fetch units from *source*, bring them to *target*."""
    order: str
    kind: str      # "pick" (slot -> outbound station) | "putaway" (dock -> slot)
    sku: str
    qty: int
    slot: int      # index into Storage
    station: Station
    due: float | None = None  # its order's due time (absolute, s); None: none


@dataclass
class Trip:
    """What one robot does between two idle spells: one put-away, or picks (up to its tote) and one hand-over.

    All its tasks share a kind and a station. Dispatch sees a trip through its
    first task (its first stop and order) and its earliest due time.
    """
    tasks: list[Task]

    @property
    def kind(self) -> str:
        return self.tasks[0].kind

    @property
    def station(self) -> Station:
        return self.tasks[0].station

    @property
    def slot(self) -> int:
        return self.tasks[0].slot

    @property
    def order(self) -> str:
        return self.tasks[0].order

    @property
    def due(self) -> float | None:
        """The earliest due time of its tasks (None when none has one)."""
        due = min((t.due for t in self.tasks if t.due is not None), default=math.inf)
        return None if due == math.inf else due
