"""Statistics over independent replications: t intervals, paired differences, Bonferroni, warm-up (Welch, MSER).

Pure functions of numbers. Every interval is over replication means (one
value per replication), never over pooled per-order samples, which are not
independent. NaN values (a KPI a replication could not measure) are dropped;
a paired difference keeps only the replications where both sides are known.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats as sps

MAX_REPLICATIONS = 100_000
"""replications_needed gives up (returns None) beyond this many."""


@dataclass(frozen=True)
class Interval:
    """A mean with the half-width of its confidence interval (NaN below two values)."""
    mean: float
    half_width: float
    n: int
    std: float
    confidence: float

    @property
    def low(self) -> float:
        return self.mean - self.half_width

    @property
    def high(self) -> float:
        return self.mean + self.half_width

    def excludes_zero(self) -> bool:
        """True when the whole interval lies on one side of 0 (a separable difference)."""
        return bool(self.n >= 2 and (self.low > 0 or self.high < 0))


def _clean(values) -> np.ndarray:
    a = np.asarray(values, dtype=float).ravel()
    return a[~np.isnan(a)]


def t_quantile(confidence: float, dof: int) -> float:
    """The two-sided Student t quantile t_{dof, 1 - (1 - confidence) / 2}."""
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    return float(sps.t.ppf(1 - (1 - confidence) / 2, dof))


def t_interval(values, confidence: float = 0.95) -> Interval:
    """Mean and t confidence interval: mean +/- t_{n-1} s / sqrt(n), s the sample standard deviation."""
    a = _clean(values)
    n = len(a)
    if n == 0:
        return Interval(math.nan, math.nan, 0, math.nan, confidence)
    mean = float(a.mean())
    if n == 1:
        return Interval(mean, math.nan, 1, math.nan, confidence)
    std = float(a.std(ddof=1))
    return Interval(mean, t_quantile(confidence, n - 1) * std / math.sqrt(n), n, std, confidence)


def paired_difference(baseline, other, confidence: float = 0.95) -> Interval:
    """The t interval of ``other - baseline`` taken replication by replication (common random numbers)."""
    a = np.asarray(baseline, dtype=float).ravel()
    b = np.asarray(other, dtype=float).ravel()
    if a.shape != b.shape:
        raise ValueError(f"paired samples need equal lengths, got {a.size} and {b.size}")
    return t_interval(b - a, confidence)


def welch_difference(baseline, other, confidence: float = 0.95) -> Interval:
    """The unpaired (Welch) t interval of ``mean(other) - mean(baseline)``, Welch-Satterthwaite degrees of freedom."""
    a, b = _clean(baseline), _clean(other)
    if len(a) < 2 or len(b) < 2:
        mean = float(b.mean() - a.mean()) if len(a) and len(b) else math.nan
        return Interval(mean, math.nan, min(len(a), len(b)), math.nan, confidence)
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    se = math.sqrt(va + vb)
    mean = float(b.mean() - a.mean())
    if se == 0:
        return Interval(mean, 0.0, min(len(a), len(b)), 0.0, confidence)
    dof = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    return Interval(mean, t_quantile(confidence, dof) * se, min(len(a), len(b)), se, confidence)


def bonferroni(confidence: float, comparisons: int) -> float:
    """The per-comparison confidence that keeps the family-wise level: 1 - (1 - confidence) / m."""
    if comparisons < 1:
        raise ValueError(f"comparisons must be at least 1, got {comparisons}")
    return 1 - (1 - confidence) / comparisons


def replications_needed(std: float, half_width: float, confidence: float = 0.95, start: int = 2) -> int | None:
    """The fewest replications n >= *start* with t_{n-1} std / sqrt(n) below *half_width* (Law & Kelton's n*).

    To separate a difference d from 0, ask for ``half_width = |d|``. None when
    no number up to ``MAX_REPLICATIONS`` does it (or the target is 0).
    """
    if not (std >= 0 and half_width > 0):  # also NaN
        return None
    if std == 0:
        return max(start, 2)
    def enough(n: int) -> bool:
        return t_quantile(confidence, n - 1) * std / math.sqrt(n) < half_width

    z = t_quantile(confidence, 10 ** 9)
    low = max(start, 2, math.ceil((z * std / half_width) ** 2) - 1)  # t > z: no n below this suffices
    if low > MAX_REPLICATIONS:  # a difference tiny against its spread (t's ppf fails on huge integers)
        return None
    high = low
    while not enough(high):  # the half-width falls with n: double, then bisect
        if high > MAX_REPLICATIONS:
            return None
        low, high = high + 1, high * 2
    while low < high:
        mid = (low + high) // 2
        low, high = (low, mid) if enough(mid) else (mid + 1, high)
    return high if high <= MAX_REPLICATIONS else None


def welch_moving_average(means, window: int) -> np.ndarray:
    """Welch's moving average of a series of bin means (averaged over replications).

    For bin i (0-based) < window it averages bins 0..2i (a centred window that
    grows), otherwise bins i-window..i+window; the last *window* bins have no
    full window and are left out, so the result has ``len(means) - window`` values.
    """
    y = np.asarray(means, dtype=float)
    m = len(y)
    if window < 1 or m <= window:
        raise ValueError(f"window must be in 1..{m - 1}, got {window}")
    csum = np.concatenate([[0.0], np.cumsum(y)])
    out = np.empty(m - window)
    for i in range(m - window):
        lo, hi = (0, 2 * i + 1) if i < window else (i - window, i + window + 1)
        out[i] = (csum[hi] - csum[lo]) / (hi - lo)
    return out


def mser(means) -> np.ndarray:
    """The MSER statistic (White 1997) of each truncation d = 0..n//2: the variance of the kept bins over their count.

    ``sum((y[d:] - mean(y[d:]))**2) / (n - d)**2``: deleting biased early bins
    lowers it, deleting good ones raises it through the shorter remainder.
    """
    y = np.asarray(means, dtype=float)
    n = len(y)
    out = np.empty(n // 2 + 1)
    for d in range(n // 2 + 1):
        tail = y[d:]
        out[d] = float(((tail - tail.mean()) ** 2).sum()) / len(tail) ** 2
    return out


def suggest_warmup(series, starts) -> float:
    """The warm-up to delete (a time in *starts*) from per-replication series of bin values (Welch, then MSER).

    *series* is replications x bins (e.g. orders completed per hour in each
    bin), *starts* the bins' start times. As in Welch's method the bins are
    averaged over replications (``welch_moving_average`` smooths them for the
    eye); the cut is the truncation with the smallest ``mser`` of the averaged
    bins, an automatic rule that does not chase noise. NaN when that minimum
    is at the search limit (half the run: no steady state yet) or with fewer than 4 bins.
    """
    y = np.atleast_2d(np.asarray(series, dtype=float))
    means = np.nanmean(y, axis=0)
    if len(means) < 4:
        return math.nan
    stat = mser(means)
    d = int(np.argmin(stat))
    return math.nan if d == len(stat) - 1 and d > 0 else float(np.asarray(starts, dtype=float)[d])
