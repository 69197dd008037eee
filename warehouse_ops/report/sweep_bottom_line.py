"""The sweep report's bottom line, in words computed from its data: the best point, the sizing, the knees.

The best point is the grid cell (series and parameter values) with the
highest mean throughput over the seeds (the first in the grid on ties). The
knee sentence of a series on the throughput-over-robots curve sets the gain
past the knee (from the knee to the largest fleet) against the largest gain
of one step before it, e.g.
"throughput stops growing past 100 robots: +2% from 100 to 120 against +30%
from 40 to 60"; a curve without a knee says it still rises at the end.
When the sweep file gives a ``target`` (say on_time_rate at least 0.95), a
sentence per series names the smallest point whose mean meets it
(:func:`~warehouse_ops.report.sweep_data.sizing`), or the best one if none does.
"""
from __future__ import annotations

import math

import pandas as pd

from warehouse_ops.kpi_catalogue import unit

from .bottom_line import Number, Sentence, Term, pct
from .sweep_data import KNEE_PARAMETER, SweepReportData, knee


def _gain(a: float, b: float) -> float:
    """Percent from *a* to *b* (NaN from 0)."""
    return 100.0 * (b / a - 1) if a else math.nan


def _count(x) -> str:
    return f"{x:g}" if isinstance(x, (int, float)) else str(x)


def _step(series: str, kpi: str, xs: list, means: list[float], i: int, j: int) -> Sentence:
    """'+30% from 40 to 60' from point *i* to point *j*."""
    gain = _gain(means[i], means[j])
    return [Number(pct(gain), kpi, series, f"gain_{_count(xs[i])}_{_count(xs[j])}", gain),
            f" from {_count(xs[i])} to {_count(xs[j])}"]


def knee_sentence(series: str, kpi: str, xs: list, means: list[float]) -> Sentence:
    """Where *series*' throughput stops growing with more robots, or that it still grows."""
    head: Sentence = ["For ", Term(series, "policy"), ", ", Term("throughput", "kpi", kpi)]
    k = knee(xs, means)
    if k is None:
        if len(xs) < 2 or not any(means):
            return []
        return head + [" still grows at the largest fleet: ", *_step(series, kpi, xs, means, len(xs) - 2, len(xs) - 1),
                       " robots; try larger fleets."]
    i = xs.index(k)
    out = head + [f" stops growing past {_count(k)} robots: ", *_step(series, kpi, xs, means, i, len(xs) - 1)]
    if i == 0:
        return out + [", already flat from the smallest fleet in the grid."]
    j = max(range(i), key=lambda a: _gain(means[a], means[a + 1]) if means[a] else -math.inf)
    return out + [" against ", *_step(series, kpi, xs, means, j, j + 1), "."]


def best_point(data: SweepReportData) -> Sentence:
    """'The highest mean throughput is `s`'s 123 orders/h at robots.count=100 (95% CI 110 to 130, 3 seeds).'"""
    tp, table = data.throughput, data.summary
    if table.empty or table[tp].isna().all():
        return []
    row = table.loc[table[tp].idxmax()]
    at = ", ".join(f"{p}={_count(row[p])}" for p in data.parameters)
    value = float(row[tp])
    out: Sentence = ["The highest mean ", Term(tp, "kpi"), " is ", Term(str(row["series"]), "policy"), "'s ",
                     Number(f"{value:.3g}", tp, str(row["series"]), "mean", value), f" {unit(tp)}".rstrip()]
    if at:
        out.append(f" at {at}")
    return out + _ci(row[f"{tp}_low"], row[f"{tp}_high"], int(row["seeds"])) + ["."]


def _ci(low: float, high: float, seeds: int) -> Sentence:
    """' (95% CI 0.94 to 0.98, 3 seeds)', or nothing with one seed."""
    if pd.isna(low):
        return []
    return [" (", Term("95% CI", "abbr", "95% Student t interval of the mean over the seeds"),
            f" {low:.3g} to {high:.3g}, {seeds} seeds)"]


def sizing_sentence(data: SweepReportData, row) -> Sentence:
    """'For `s`, the smallest point that keeps `on_time_rate` at or above 0.95 is robots.count=30: 0.962 (...).'"""
    target, series = data.target, str(row["series"])
    at = ", ".join(f"{p}={_count(row[p])}" for p in data.parameters) or "the only point"
    value = float(row["mean"])
    head: Sentence = ["For ", Term(series, "policy"), ", "]
    number = Number(f"{value:.3g}", target.kpi, series, "target_mean", value)
    if row["met"]:
        unsure = pd.notna(row["low"]) and not (target.met(float(row["low"])) and target.met(float(row["high"])))
        return head + ["the smallest point that keeps ", Term(target.kpi, "kpi"), f" {target.words()} is {at}: ",
                       number, *_ci(row["low"], row["high"], int(row["seeds"])),
                       "; its interval crosses the target, so more seeds would tell." if unsure else "."]
    return head + ["no point in the grid keeps ", Term(target.kpi, "kpi"), f" {target.words()}; the best is ",
                   number, *_ci(row["low"], row["high"], int(row["seeds"])), f" at {at}: try a larger grid."]


def sweep_bottom_line(data: SweepReportData) -> list[Sentence]:
    """The best point, the smallest point meeting the sweep's target (if any), then a knee sentence per series."""
    out = [best_point(data)]
    if data.sizing is not None:
        out += [sizing_sentence(data, row) for _, row in data.sizing.iterrows()]
    c = data.curves[(data.curves["parameter"] == KNEE_PARAMETER) & (data.curves["kpi"] == data.throughput)]
    for series, g in c.groupby("series", sort=False):
        g = g.sort_values("order")
        out.append(knee_sentence(str(series), data.throughput, g["x"].tolist(), g["mean"].tolist()))
    return [s for s in out if s]
