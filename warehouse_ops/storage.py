"""Slot stock: units per SKU in each slot, within its capacity, with reservations.

A slot is a Container-like store of units (mixed SKUs allowed). Space for an
incoming put-away is reserved when its slot is chosen and units for a pick
when its task is made, so concurrent tasks never over-fill or over-pick.
"""
from __future__ import annotations

from collections import defaultdict

import numpy as np

from .layout import Cell, Layout


class Storage:
    """Stock and free space of every slot of a layout."""

    def __init__(self, layout: Layout):
        self.slots = layout.slots
        self.index = {s.id: i for i, s in enumerate(self.slots)}
        n = len(self.slots)
        self.capacity = np.array([s.capacity for s in self.slots], dtype=np.int64)
        self.fill = np.zeros(n, dtype=np.int64)
        self.reserved_in = np.zeros(n, dtype=np.int64)
        self.access_x = np.array([s.access[0] for s in self.slots], dtype=np.int64)
        self.access_y = np.array([s.access[1] for s in self.slots], dtype=np.int64)
        self.contents: list[dict[str, int]] = [dict() for _ in range(n)]
        self.reserved_out: list[dict[str, int]] = [defaultdict(int) for _ in range(n)]
        self.holding: dict[str, set[int]] = defaultdict(set)

    def free_space(self) -> np.ndarray:
        """Units each slot can still take (capacity - fill - reserved)."""
        return self.capacity - self.fill - self.reserved_in

    def distances_from(self, dmap: np.ndarray) -> np.ndarray:
        """Distance of each slot's access cell, read off a distance map."""
        return dmap[self.access_y, self.access_x]

    def stock(self, i: int, sku: str, qty: int) -> None:
        """Place initial stock (no reservation)."""
        self._add(i, sku, qty)

    def reserve_put(self, i: int, qty: int) -> None:
        """Hold space for a put-away on its way."""
        if qty > self.free_space()[i]:
            raise ValueError(f"slot {self.slots[i].id} has no room for {qty}")
        self.reserved_in[i] += qty

    def drop(self, i: int, sku: str, qty: int) -> None:
        """Store a reserved put-away."""
        self.reserved_in[i] -= qty
        self._add(i, sku, qty)

    def available(self, i: int, sku: str) -> int:
        """Units of *sku* in slot *i* not yet promised to a pick."""
        return self.contents[i].get(sku, 0) - self.reserved_out[i][sku]

    def choose_pick(self, sku: str, qty: int, dmap: np.ndarray) -> tuple[int, int] | None:
        """Slot to pick *sku* from and how many: the nearest (by *dmap*) that has *qty*, else the fullest."""
        contents, reserved = self.contents, self.reserved_out
        held = sorted(self.holding.get(sku, ()))
        left = [(i, contents[i].get(sku, 0) - reserved[i].get(sku, 0)) for i in held]
        left = [(i, n) for i, n in left if n > 0]
        if not left:
            return None
        idx = np.array([i for i, _ in left])
        avail = np.array([n for _, n in left])
        dist = dmap[self.access_y[idx], self.access_x[idx]].astype(np.int64)  # int32 maps: the int64 sentinel below must not wrap
        enough = avail >= qty
        if enough.any():
            order = np.lexsort((idx, np.where(dist < 0, np.iinfo(np.int64).max, dist), ~enough))
            best = int(order[0])
        else:
            best = int(np.lexsort((idx, -avail))[0])
        return int(idx[best]), int(min(qty, avail[best]))

    def reserve_pick(self, i: int, sku: str, qty: int) -> None:
        """Promise *qty* units of *sku* in slot *i* to a pick."""
        if qty > self.available(i, sku):
            raise ValueError(f"slot {self.slots[i].id} has no {qty} of {sku} to promise")
        self.reserved_out[i][sku] += qty

    def pick(self, i: int, sku: str, qty: int) -> None:
        """Take reserved units out of slot *i*."""
        self.reserved_out[i][sku] -= qty
        left = self.contents[i][sku] - qty
        if left:
            self.contents[i][sku] = left
        else:
            del self.contents[i][sku]
            self.holding[sku].discard(i)
        self.fill[i] -= qty

    def _add(self, i: int, sku: str, qty: int) -> None:
        if self.fill[i] + qty > self.capacity[i]:
            raise ValueError(f"slot {self.slots[i].id} would overflow")
        self.contents[i][sku] = self.contents[i].get(sku, 0) + qty
        self.fill[i] += qty
        self.holding[sku].add(i)

    def access(self, i: int) -> Cell:
        return self.slots[i].access
