"""Statistics on hand-computed cases: t intervals, paired and Welch differences, Bonferroni, n*, Welch's warm-up."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from warehouse_ops import stats

T4 = 2.7764451051977987   # t_{4, 0.975}
T3 = 3.1824463052842638   # t_{3, 0.975}


def test_t_interval_of_one_to_five():
    iv = stats.t_interval([1, 2, 3, 4, 5])
    # s = sqrt(2.5), half = t4 * s / sqrt(5) = t4 * sqrt(0.5)
    assert iv.mean == 3.0 and iv.n == 5
    assert iv.std == pytest.approx(math.sqrt(2.5))
    assert iv.half_width == pytest.approx(T4 * math.sqrt(0.5))
    assert (iv.low, iv.high) == pytest.approx((3 - 1.963243, 3 + 1.963243), abs=1e-6)


def test_t_interval_drops_nan_and_needs_two_values():
    assert stats.t_interval([2.0, np.nan, 4.0]).mean == 3.0
    assert stats.t_interval([2.0, np.nan, 4.0]).n == 2
    one = stats.t_interval([7.0])
    assert one.mean == 7.0 and math.isnan(one.half_width) and not one.excludes_zero()
    assert stats.t_interval([]).n == 0


def test_paired_difference_by_hand():
    d = stats.paired_difference([10, 12, 11, 13], [11, 13, 13, 14])
    # differences 1, 1, 2, 1: mean 1.25, s = 0.5, half = t3 * 0.5 / 2
    assert d.mean == pytest.approx(1.25)
    assert d.half_width == pytest.approx(T3 * 0.25)
    assert d.excludes_zero()


def test_paired_is_narrower_than_unpaired_when_replications_are_correlated():
    base = np.array([10.0, 20.0, 30.0, 40.0])
    other = base + np.array([1.0, 1.2, 0.8, 1.0])
    paired = stats.paired_difference(base, other)
    unpaired = stats.welch_difference(base, other)
    assert paired.mean == pytest.approx(unpaired.mean) == pytest.approx(1.0)
    assert paired.excludes_zero() and not unpaired.excludes_zero()
    assert paired.half_width < unpaired.half_width / 20


def test_welch_difference_uses_welch_satterthwaite_dof():
    d = stats.welch_difference([1, 2, 3], [4, 6, 8])
    # variances of the means 1/3 and 4/3: se = sqrt(5/3); dof = (5/3)^2 / ((1/3)^2/2 + (4/3)^2/2) = 50/17
    from scipy.stats import t
    assert d.mean == 4.0
    assert d.half_width == pytest.approx(t.ppf(0.975, 50 / 17) * math.sqrt(5 / 3))


def test_paired_needs_equal_lengths():
    with pytest.raises(ValueError):
        stats.paired_difference([1, 2], [1, 2, 3])


def test_bonferroni():
    assert stats.bonferroni(0.95, 1) == 0.95
    assert stats.bonferroni(0.95, 3) == pytest.approx(1 - 0.05 / 3)
    with pytest.raises(ValueError):
        stats.bonferroni(0.95, 0)


def test_replications_needed_by_hand():
    # std 1, target half-width 1: t_{n-1}/sqrt(n) = 8.98, 2.48, 1.59, 1.24, 1.0495, 0.925 for n = 2..7
    assert stats.replications_needed(1.0, 1.0) == 7
    assert stats.replications_needed(1.0, 1.0, start=9) == 9
    assert stats.replications_needed(0.0, 1.0) == 2
    assert stats.replications_needed(1.0, 0.0) is None
    assert stats.replications_needed(float("nan"), 1.0) is None
    assert stats.replications_needed(1.0, 1e-4) is None  # beyond MAX_REPLICATIONS


@settings(max_examples=40, deadline=None)
@given(std=st.floats(0.01, 100), half=st.floats(0.01, 100))
def test_replications_needed_is_the_smallest_that_suffices(std, half):
    n = stats.replications_needed(std, half)
    if n is None:
        return
    assert stats.t_quantile(0.95, n - 1) * std / math.sqrt(n) < half
    if n > 2:
        assert stats.t_quantile(0.95, n - 2) * std / math.sqrt(n - 1) >= half


def test_welch_moving_average_by_hand():
    assert stats.welch_moving_average([1, 2, 3, 4, 5, 6, 7], 2) == pytest.approx([1, 2, 3, 4, 5])
    assert stats.welch_moving_average([0, 10, 10, 10, 10, 10], 1) == pytest.approx([0, 20 / 3, 10, 10, 10])
    with pytest.raises(ValueError):
        stats.welch_moving_average([1, 2, 3], 3)


def test_mser_by_hand():
    # d = 0: tail 0, 6, 6, 6 (mean 4.5): squares 20.25 + 3 * 2.25 = 27, over 16; d = 1: tail 6, 6, 6: 0; d = 2: 0
    assert stats.mser([0, 6, 6, 6]) == pytest.approx([27 / 16, 0.0, 0.0])


def test_suggest_warmup_finds_the_end_of_a_ramp():
    ramp = [0, 20, 40, 60, 80] + [100] * 35
    starts = 60.0 * np.arange(40)
    assert stats.suggest_warmup(np.array([ramp, ramp], float), starts) == 300.0
    noisy = np.array(ramp) + np.random.default_rng(1).normal(0, 10, 40)
    assert 180.0 <= stats.suggest_warmup([noisy], starts) <= 360.0
    assert stats.suggest_warmup(np.full((3, 40), 50.0), starts) == 0.0


def test_suggest_warmup_leaves_stationary_noise_alone():
    flat = 100 + np.random.default_rng(2).normal(0, 10, (5, 40))
    assert stats.suggest_warmup(flat, 60.0 * np.arange(40)) <= 120.0


def test_suggest_warmup_refuses_a_trend_and_short_series():
    starts = np.arange(40.0)
    assert math.isnan(stats.suggest_warmup([np.arange(40.0)], starts))
    assert math.isnan(stats.suggest_warmup([[1.0, 2.0, 3.0]], starts[:3]))
