"""Compare report data, part 2: the replications' extracts and the summary gathered per policy.

Means over replications, pooled cycle times (shown as distributions only;
every interval comes from ``summary.csv``), throughput over time with a
suggested warm-up, robot-state shares, mean heatmaps, the bottom line, the
verdict table and the compute cost (apart from the verdicts).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from warehouse_ops import kpi_catalogue
from warehouse_ops.states import STATES
from warehouse_ops.stats import suggest_warmup

from .bottom_line import BottomLine, bottom_line
from .compare_data import Replay
from .landmarks import landmarks
from .policy_style import Style, policy_styles


@dataclass
class VerdictCell:
    """One policy's entry for one KPI in the verdict table."""
    mean: float
    half_width: float
    diff: float
    diff_low: float
    diff_high: float
    verdict: str
    too_wide: bool
    needed: int | None


@dataclass
class VerdictRow:
    """One KPI of the verdict table: its unit, meaning, good direction and a cell per policy."""
    kpi: str
    unit: str
    description: str
    direction: str
    cells: dict[str, VerdictCell]
    note: str = ""
    """a plain explanation: the catalogue's note, or what a value the same in every replication means"""


@dataclass
class CostRow:
    """One policy's compute cost: wall time per run, against the baseline's, and how fast it simulates."""
    policy: str
    wall_s: float
    half_width: float
    ratio: float
    """mean wall time over the baseline's"""
    per_sim_hour_s: float
    """wall seconds per simulated hour"""
    events_per_s: float
    """events logged per wall second"""


@dataclass
class CompareView:
    """Everything the compare report shows, per policy (label), in the order of the grid."""
    labels: list[str]
    styles: dict[str, Style]
    """label -> how its charts draw it (``policy_style``)"""
    verdicts: list[VerdictRow]
    bottom: BottomLine
    costs: list[CostRow]
    kpis: pd.DataFrame
    """kpis.csv"""
    summary: pd.DataFrame
    """summary.csv"""
    bar_kpis: list[str]
    cycle: dict[str, dict[str, np.ndarray]]
    """label -> order kind -> pooled cycle times of all replications"""
    edges: np.ndarray
    """throughput bin edges over the whole run"""
    throughput: dict[str, np.ndarray]
    """label -> mean orders per hour per bin over replications"""
    warmup_s: float
    warmup_suggestions: dict[str, float]
    """label -> the suggested warm-up (s; NaN: no steady state in the first half), see ``stats.suggest_warmup``"""
    states: pd.DataFrame
    """one row per label: mean share of robot time in each state"""
    congestion: dict[str, np.ndarray]
    near_misses: dict[str, np.ndarray]
    free: np.ndarray
    landmarks: dict[str, np.ndarray]
    """legend name -> cells of the stations and homes every map marks"""
    paths: dict[str, dict[str, np.ndarray]]
    replay: Replay | None
    replay_label: str
    curves: dict[str, pd.DataFrame]
    meta: dict = field(default_factory=dict)

    @property
    def baseline(self) -> str:
        return self.labels[0]

    @property
    def suggested_warmup_s(self) -> float:
        """The largest of the policies' Welch suggestions (NaN if any never settles)."""
        values = list(self.warmup_suggestions.values())
        return math.nan if not values or any(math.isnan(v) for v in values) else max(values)


def verdict_rows(summary: pd.DataFrame, labels: list[str]) -> list[VerdictRow]:
    """The verdict table: the headline KPIs the runs measured, a cell per policy."""
    rows = []
    for kpi in kpi_catalogue.headline():
        part = summary[summary["kpi"] == kpi].set_index("policy")
        if part.empty or part["mean"].isna().all() or (part["mean"].eq(0) & part["std"].fillna(0).eq(0)).all():
            continue  # not measured, or zero in every run (e.g. goals_reached outside lifelong mode)
        cells = {}
        for label in labels:
            r = part.loc[label]
            needed = r["replications_needed"]
            cells[label] = VerdictCell(float(r["mean"]), float(r["half_width"]), float(r["diff"]),
                                       float(r["diff_low"]), float(r["diff_high"]), str(r["verdict"]),
                                       bool(r["too_wide"]), None if pd.isna(needed) else int(needed))
        k = kpi_catalogue.CATALOGUE[kpi]
        rows.append(VerdictRow(kpi, k.unit, k.meaning, k.direction, cells, note_of(k, part)))
    return rows


def note_of(k: kpi_catalogue.KPI, part: pd.DataFrame) -> str:
    """The KPI's note; when every replication of every policy has the same value, what that means."""
    measured = part.dropna(subset=["mean"])
    same = len(measured) and measured["n"].min() >= 2 and measured["std"].eq(0).all() \
        and measured["mean"].nunique() == 1
    if same:
        return k.pinned or "The same in every replication of every policy."
    return k.note


def _means(summary: pd.DataFrame, kpi: str) -> pd.DataFrame:
    return summary[summary["kpi"] == kpi].set_index("policy")


def cost_rows(summary: pd.DataFrame, labels: list[str]) -> list[CostRow]:
    """The compute-cost section: the catalogue's compute-cost KPIs (wall time), per policy."""
    wall, sim, events = (_means(summary, k) for k in ("wall_time_s", "sim_time_s", "events"))
    if wall.empty or wall["mean"].isna().all():
        return []
    base = float(wall.loc[labels[0], "mean"])
    rows = []
    for label in labels:
        w = float(wall.loc[label, "mean"])
        rows.append(CostRow(label, w, float(wall.loc[label, "half_width"]), w / base if base else math.nan,
                            w / float(sim.loc[label, "mean"]) * 3600.0 if not sim.empty else math.nan,
                            float(events.loc[label, "mean"]) / w if not events.empty and w else math.nan))
    return rows


def glance(verdicts: list[VerdictRow], label: str) -> dict[str, list[str]]:
    """*label*'s verdict-table KPIs by verdict (better, worse, higher, lower, ...), in table order."""
    out: dict[str, list[str]] = {}
    for row in verdicts:
        out.setdefault(row.cells[label].verdict, []).append(row.kpi)
    return out


def _mean_of(arrays: list[np.ndarray]) -> np.ndarray:
    return np.mean(np.stack(arrays), axis=0)


def compare_view(result, layout, curves: dict[str, pd.DataFrame]) -> CompareView:
    """Gather a ``compare.Comparison`` into the report's view."""
    labels = [c.label for c in result.combos]
    by_combo: dict[int, list] = {}
    for e in sorted(result.extracts, key=lambda e: e.replication):
        by_combo.setdefault(e.combo, []).append(e)
    edges = result.edges
    width_h = np.diff(edges) / 3600.0
    throughput, warmups, cycle, states, congestion, near, paths = {}, {}, {}, [], {}, {}, {}
    replay, replay_label = None, labels[0]
    for c, label in enumerate(labels):
        runs = by_combo[c]
        rates = np.stack([e.completions / width_h for e in runs])
        throughput[label] = rates.mean(axis=0)
        warmups[label] = suggest_warmup(rates, edges[:-1])
        kinds = sorted({k for e in runs for k in e.cycle_s})
        cycle[label] = {k: np.concatenate([e.cycle_s.get(k, np.empty(0, np.float32)) for e in runs]) for k in kinds}
        total = np.array([sum(e.states.values()) for e in runs], float)
        shares = {s: float(np.mean(np.array([e.states[s] for e in runs]) / np.maximum(total, 1e-9)))
                  for s in STATES}
        states.append({"policy": label, **shares})
        congestion[label] = _mean_of([e.congestion for e in runs])
        near[label] = _mean_of([e.near_misses for e in runs])
        paths[label] = runs[0].paths
        if runs[0].replay is not None and replay is None:
            replay, replay_label = runs[0].replay, label
    bar_kpis = [k for k in kpi_catalogue.shown_in("bars") if k in result.kpis and result.kpis[k].notna().any()]
    return CompareView(
        labels=labels, styles=policy_styles({c.label: (c.routing, f"{c.slotting} {c.variant}".strip())
                                           for c in result.combos}),
        verdicts=verdict_rows(result.summary, labels), bottom=bottom_line(result.summary),
        costs=cost_rows(result.summary, labels), kpis=result.kpis, summary=result.summary,
        bar_kpis=bar_kpis, cycle=cycle, edges=edges, throughput=throughput, warmup_s=result.meta["warmup_s"],
        warmup_suggestions=warmups, states=pd.DataFrame(states), congestion=congestion, near_misses=near,
        free=np.asarray(layout.free, bool), landmarks=landmarks(layout), paths=paths, replay=replay,
        replay_label=replay_label, curves=curves, meta=result.meta)
