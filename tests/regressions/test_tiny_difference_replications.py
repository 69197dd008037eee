"""A paired difference tiny against its spread (two near-identical slotting policies) asked for astronomically
many replications, and scipy's t quantile failed on that many (TypeError from compare)."""
from warehouse_ops import stats


def test_a_tiny_difference_needs_more_than_the_cap():
    assert stats.replications_needed(1e-3, 1e-20) is None
    assert stats.replications_needed(0.0125, 3e-18, start=3) is None
