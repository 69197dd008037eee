"""Sweep report data: curves with confidence intervals, the knee and heatmaps, from ``results.parquet`` alone.

A *series* is one line of a curve: a policy combination (with the scenario
when a sweep has several), and, on a curve over one parameter, the values of
the other parameters. Its points are means over the seeds at each value,
with a 95% Student-t confidence interval (none with one seed).

The knee (rule): on the curve of throughput over ``robots.count`` (mean over
seeds), the knee is the smallest robot count from which no larger count in
the grid raises throughput by :data:`KNEE_GAIN` (5%) or more. When only the
largest count qualifies, throughput still rises at the end of the grid and
there is no knee. Throughput is ``throughput_per_hour``, or
``goals_reached`` in a lifelong sweep (no order arrived in any point).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from warehouse_ops.kpi_catalogue import shown_in
from warehouse_ops.stats import t_interval
from warehouse_ops.sweep import META_KEY, SweepTarget

SERIES_KEYS = ("scenario", "routing", "slotting")
KNEE_PARAMETER = "robots.count"
KNEE_GAIN = 0.05
LEVEL = 0.95


def read_results(path: str | Path) -> tuple[pd.DataFrame, dict]:
    """The results frame and the sweep's description from the file's metadata."""
    import pyarrow.parquet as pq
    table = pq.read_table(path)
    raw = (table.schema.metadata or {}).get(META_KEY)
    return table.to_pandas(), json.loads(raw) if raw else {}


def mean_ci(values) -> tuple[int, float, float, float]:
    """(n, mean, low, high) over the seeds: the Student t interval at LEVEL (NaN bounds for n < 2)."""
    iv = t_interval(pd.to_numeric(pd.Series(values), errors="coerce"), LEVEL)
    return iv.n, iv.mean, iv.low, iv.high


def throughput_kpi(df: pd.DataFrame) -> str:
    """``throughput_per_hour``, or ``goals_reached`` when no point had orders (lifelong)."""
    lifelong = "goals_reached" in df and df["orders_arrived"].fillna(0).eq(0).all()
    return "goals_reached" if lifelong else "throughput_per_hour"


def series_labels(df: pd.DataFrame, extra: list[str] = ()) -> pd.Series:
    """One label per row: the varying ones of scenario, routing, slotting (both policies if none vary), then *extra*."""
    varying = [k for k in SERIES_KEYS if df[k].nunique() > 1] or ["routing", "slotting"]
    policy = [k for k in varying if k != "scenario"]
    def label(row) -> str:
        text = " / ".join(str(row[k]) for k in policy)
        if "scenario" in varying:
            text = f"{row['scenario']}: {text}" if text else str(row["scenario"])
        return ", ".join([text] + [f"{k}={row[k]}" for k in extra])
    return df.apply(label, axis=1) if len(df) else pd.Series([], dtype=str)


def _ordered(values: pd.Series) -> list:
    """The distinct values of a parameter: sorted when numeric, else in grid order."""
    distinct = list(dict.fromkeys(values.tolist()))
    return sorted(distinct) if pd.api.types.is_numeric_dtype(values) else distinct


def curves(df: pd.DataFrame, parameters: list[str], kpis: list[str]) -> pd.DataFrame:
    """Per parameter, series, value and KPI: n, mean, low, high (columns parameter, series, x, kpi, ...).

    Series keep the grid's order; within one series and KPI, rows run along the parameter's values.
    """
    rows = []
    for p in parameters:
        labels = series_labels(df, [q for q in parameters if q != p])
        order = {v: i for i, v in enumerate(_ordered(df[p]))}
        for (series, x), g in df.groupby([labels, df[p]], sort=False):
            for kpi in kpis:
                n, mean, lo, hi = mean_ci(g[kpi])
                rows.append({"parameter": p, "series": series, "x": x, "order": order[x], "kpi": kpi,
                             "n": n, "mean": mean, "low": lo, "high": hi})
    out = pd.DataFrame(rows, columns=["parameter", "series", "x", "order", "kpi", "n", "mean", "low", "high"])
    return out.sort_values(["order"], kind="stable").reset_index(drop=True)


def knee(counts: list[float], means: list[float], gain: float = KNEE_GAIN) -> float | None:
    """The smallest count from which no larger count gains *gain* or more; None if throughput still rises."""
    for i in range(len(counts) - 1):
        if means[i] > 0 and max(means[i + 1:]) < means[i] * (1 + gain):
            return counts[i]
    return None


def knees(curve: pd.DataFrame, kpi: str) -> pd.DataFrame:
    """Per series of the throughput-over-robots curve: knee (NaN: none), and its mean throughput."""
    c = curve[(curve["parameter"] == KNEE_PARAMETER) & (curve["kpi"] == kpi)]
    rows = []
    for series, g in c.groupby("series", sort=False):
        g = g.sort_values("order")
        k = knee(g["x"].tolist(), g["mean"].tolist())
        at = g.loc[g["x"] == k, "mean"]
        rows.append({"series": series, "knee": np.nan if k is None else k,
                     "throughput": float(at.iloc[0]) if len(at) else np.nan,
                     "largest": g["x"].iloc[-1]})
    return pd.DataFrame(rows, columns=["series", "knee", "throughput", "largest"])


def heatmaps(df: pd.DataFrame, parameters: list[str], kpi: str) -> dict[str, pd.DataFrame]:
    """Two-parameter grids: per policy series, the mean *kpi* (rows: 2nd parameter, columns: 1st)."""
    if len(parameters) != 2:
        return {}
    px, py = parameters
    labels = series_labels(df)
    out = {}
    for series, g in df.groupby(labels, sort=False):
        table = g.groupby([py, px])[kpi].mean().unstack(px)
        out[series] = table.reindex(index=_ordered(g[py]), columns=_ordered(g[px]))
    return out


def summary(df: pd.DataFrame, parameters: list[str], kpis: list[str]) -> pd.DataFrame:
    """Per series and parameter values: seeds, then mean, low and high of each KPI."""
    labels = series_labels(df).rename("series")
    keys = [labels] + [df[p] for p in parameters]
    rows = []
    for key, g in df.groupby(keys, sort=False):
        key = key if isinstance(key, tuple) else (key,)
        row = {"series": key[0], **dict(zip(parameters, key[1:])), "seeds": len(g)}
        for kpi in kpis:
            _, row[kpi], row[f"{kpi}_low"], row[f"{kpi}_high"] = mean_ci(g[kpi])
        rows.append(row)
    return pd.DataFrame(rows)


def sizing(df: pd.DataFrame, parameters: list[str], target: SweepTarget) -> pd.DataFrame:
    """Per series: the smallest point whose mean target KPI meets *target* (``met`` False: the best point instead).

    Points are ordered by their parameter values, the first parameter first (numbers ascending, other values
    in grid order), so on robots x chargers the smallest fleet comes first, then the fewest chargers.
    """
    columns = ["series", *parameters, "met", "seeds", "mean", "low", "high"]
    if target.kpi not in df:
        return pd.DataFrame(columns=columns)
    table = summary(df, parameters, [target.kpi])
    rank = {p: {v: i for i, v in enumerate(_ordered(df[p]))} for p in parameters}
    table["_rank"] = [tuple(rank[p][row[p]] for p in parameters) for _, row in table.iterrows()]
    better = -1.0 if target.at_least is not None else 1.0
    rows = []
    for series, g in table.groupby("series", sort=False):
        g = g.sort_values("_rank", kind="stable")
        ok = g[[target.met(float(v)) for v in g[target.kpi]]]
        met = len(ok) > 0
        pick = ok.iloc[0] if met else g.loc[(better * g[target.kpi]).fillna(np.inf).idxmin()]
        rows.append({"series": series, **{p: pick[p] for p in parameters}, "met": met, "seeds": int(pick["seeds"]),
                     "mean": pick[target.kpi], "low": pick[f"{target.kpi}_low"], "high": pick[f"{target.kpi}_high"]})
    return pd.DataFrame(rows, columns=columns)


@dataclass
class SweepReportData:
    """Everything the sweep report shows."""
    meta: dict
    """name, description, points, seeds, the parameters"""
    parameters: list[str]
    throughput: str
    """the KPI the knee and heatmaps use"""
    kpis: list[str]
    """KPIs on the curves: the throughput, then those of the catalogue's ``sweep`` view that vary over the grid"""
    curves: pd.DataFrame
    knees: pd.DataFrame
    heatmaps: dict[str, pd.DataFrame]
    summary: pd.DataFrame
    table_kpis: list[str]
    target: SweepTarget | None = None
    """the sweep file's service level, if it gives one"""
    sizing: pd.DataFrame | None = None
    """per series, the smallest point that meets the target (see :func:`sizing`)"""


def _varies(df: pd.DataFrame, kpi: str, parameters: list[str]) -> bool:
    """Whether the mean of *kpi* over the seeds differs between the grid's cells (else a curve says nothing)."""
    keys = [series_labels(df)] + [df[p] for p in parameters]
    means = pd.to_numeric(df[kpi], errors="coerce").groupby(keys).mean().dropna()
    return means.round(9).nunique() > 1


def sweep_report_data(df: pd.DataFrame, meta: dict) -> SweepReportData:
    """The report's data from the results frame and its metadata."""
    parameters = [p for p in meta.get("parameters", []) if p in df]
    tp = throughput_kpi(df)
    rest = {"throughput_per_hour", "goals_reached"}
    kpis = [tp] + [k for k in shown_in("sweep") if k in df and k not in rest and _varies(df, k, parameters)]
    table_kpis = [tp] + [k for k in shown_in("sweep_table") if k in df and k not in rest and df[k].notna().any()]
    target = SweepTarget(**meta["target"]) if meta.get("target") else None
    if target and target.kpi in df and target.kpi not in table_kpis:
        table_kpis.append(target.kpi)
    curve = curves(df, parameters, kpis)
    info = {"name": meta.get("name", "sweep"), "description": meta.get("description", ""),
            "points": len(df), "grid_points": meta.get("points", len(df)),
            "seeds": sorted(df["seed"].unique().tolist()), "scenarios": sorted(df["scenario"].unique().tolist()),
            "routing": sorted(df["routing"].unique().tolist()), "slotting": sorted(df["slotting"].unique().tolist()),
            "sets": meta.get("sets", []), "version": meta.get("version", ""),
            "wall_time_s": float(df["wall_time_s"].sum()) if "wall_time_s" in df else float("nan")}
    return SweepReportData(info, parameters, tp, kpis, curve, knees(curve, tp), heatmaps(df, parameters, tp),
                           summary(df, parameters, table_kpis), table_kpis, target,
                           sizing(df, parameters, target) if target else None)
