"""Rule-based slotting baselines (RAWSim-O style)."""
from __future__ import annotations

import numpy as np

from ..layout import Cell
from .base import SlotContext, register


class _Rule:
    def __init__(self, context: SlotContext, policy_dir: str | None = None):
        self.ctx = context


@register("emptiest")
class Emptiest(_Rule):
    """The reachable slot with the most free space, nearest on ties (the paper's rule)."""

    def choose(self, sku: str, qty: int, origin: Cell) -> int | None:
        idx, dist = self.ctx.open_slots(qty, origin)
        if not len(idx):
            return None
        free = self.ctx.storage.free_space()[idx]
        return int(idx[np.lexsort((idx, dist, -free))[0]])


@register("closest-open")
class ClosestOpen(_Rule):
    """The nearest reachable slot with room."""

    def choose(self, sku: str, qty: int, origin: Cell) -> int | None:
        idx, dist = self.ctx.open_slots(qty, origin)
        if not len(idx):
            return None
        return int(idx[np.lexsort((idx, dist))[0]])


@register("random")
class RandomSlot(_Rule):
    """A uniformly random reachable slot with room."""

    def choose(self, sku: str, qty: int, origin: Cell) -> int | None:
        idx, _ = self.ctx.open_slots(qty, origin)
        return int(self.ctx.rng.choice(idx)) if len(idx) else None


@register("abc")
class ClassBased(_Rule):
    """Class-based storage: fast movers (class A) in the slots nearest the outbound stations.

    Slots are ranked by true distance to the nearest outbound station and cut
    into zones A, B, C holding 20%, 30% and 50% of the slots; SKUs are cut by
    popularity rank the same way. A put-away goes to the slot of its class
    zone nearest the stations; if that zone is full, to the nearest other
    zone with room.
    """
    SHARES = (0.2, 0.5)

    def __init__(self, context: SlotContext, policy_dir: str | None = None):
        super().__init__(context)
        storage = context.storage
        dist = np.full(len(storage.slots), np.iinfo(np.int64).max)
        for cell in context.outbound_cells:
            d = context.distance_from(cell).astype(np.int64)
            dist = np.where((d >= 0) & (d < dist), d, dist)
        self.station_dist = dist
        order = np.lexsort((np.arange(len(dist)), dist))
        rank = np.empty(len(dist), dtype=np.int64)
        rank[order] = np.arange(len(dist))
        cuts = [int(round(s * len(dist))) for s in self.SHARES]
        self.zone = np.searchsorted(cuts, rank, side="right")

    def sku_class(self, sku: str) -> int:
        """0, 1, 2 for A, B, C by popularity rank."""
        r = self.ctx.sku_rank(sku) / max(self.ctx.n_skus, 1)
        return int(np.searchsorted(self.SHARES, r, side="right"))

    def choose(self, sku: str, qty: int, origin: Cell) -> int | None:
        idx, _ = self.ctx.open_slots(qty, origin)
        if not len(idx):
            return None
        want = self.sku_class(sku)
        zone_gap = np.abs(self.zone[idx] - want)
        return int(idx[np.lexsort((idx, self.station_dist[idx], zone_gap))[0]])
