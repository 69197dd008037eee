"""Run report data: plain frames and arrays computed from the event log and KPIs."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from warehouse_ops.event_catalogue import HUMAN, ROBOT
from warehouse_ops.eventlog import role_mask
from warehouse_ops.kpi_catalogue import CATALOGUE
from warehouse_ops.kpis import cycle_times, robot_busy_s, sim_end

KINDS = ("outbound", "inbound")

NICE_BINS_S = (1, 2, 5, 10, 15, 20, 30, 60, 120, 300, 600, 900, 1800, 3600, 7200, 14400, 21600, 43200, 86400)


@dataclass
class RunReportData:
    """Everything the run report shows, as plain frames and arrays."""

    kpis: pd.DataFrame
    """one row per KPI: name, value, unit, description"""
    throughput: pd.DataFrame
    """per time bin and kind: bin_start_s, bin_end_s, kind, orders, per_hour"""
    cycle: pd.DataFrame
    """completed orders: order, kind, arrived, completed, cycle_s"""
    utilisation: pd.DataFrame
    """per robot: robot, busy_s, utilisation (share of the window)"""
    robot_hold: np.ndarray
    """HxW seconds robots held each cell within the window"""
    human_hold: np.ndarray
    """HxW seconds humans held each cell within the window"""
    free: np.ndarray
    """HxW bool, True = passable"""
    separations: pd.Series = field(default_factory=lambda: pd.Series(dtype=float))
    """robot-human separation (Chebyshev cells) at the start of each near miss in the window"""
    landmarks: dict[str, np.ndarray] = field(default_factory=dict)
    """legend name -> cells (n x 2) of the stations and homes the maps mark (``landmarks.landmarks``)"""
    availability: pd.DataFrame | None = None
    """with a battery: robots available (not charging, not stranded) over time (``energy.availability_frame``)"""
    charge: pd.DataFrame | None = None
    """with a battery: each robot's state of charge over time (``energy.charge_frame``)"""
    meta: dict = field(default_factory=dict)
    """scenario, seed, routing, slotting, version, sim_time_s, wall_time_s, ... """
    warmup_s: float = 0.0
    end_s: float = 0.0
    bin_s: float = 1.0


def kpi_table(kpis: dict) -> pd.DataFrame:
    """The KPIs as rows with unit and meaning, in catalogue order (any key it lacks last)."""
    names = [k for k in CATALOGUE if k in kpis] + [k for k in kpis if k not in CATALOGUE]
    entries = [CATALOGUE.get(k) for k in names]
    return pd.DataFrame({
        "name": names,
        "value": pd.Series([kpis[k] for k in names], dtype=object),
        "unit": [e.unit if e else "" for e in entries],
        "description": [e.meaning if e else "" for e in entries],
    })


def auto_bin_s(window_s: float, target: int = 60) -> float:
    """A round bin width giving 40-120 bins over the window (closest to *target*)."""
    fits = [b for b in NICE_BINS_S if 40 <= window_s / b <= 120]
    if fits:
        return float(min(fits, key=lambda b: abs(window_s / b - target)))
    return max(window_s / target, 1e-9)


def bin_edges(start: float, end: float, bin_s: float) -> np.ndarray:
    """Bin edges from *start* to *end*; a last bin shorter than half a bin joins the one before."""
    n = max(1, int(np.ceil((end - start) / bin_s - 1e-9)))
    edges = start + bin_s * np.arange(n + 1, dtype=float)
    edges[-1] = max(end, start + 1e-9)
    if n > 1 and edges[-1] - edges[-2] < 0.5 * bin_s:
        edges = np.delete(edges, -2)
    return edges


def throughput_frame(cycle: pd.DataFrame, edges: np.ndarray) -> pd.DataFrame:
    """Completed orders per bin and kind, also as orders per hour of the bin's width."""
    kinds = list(KINDS) + sorted(set(cycle["kind"].dropna().astype(str)) - set(KINDS))
    width = np.diff(edges)
    parts = []
    for kind in kinds:
        done = cycle.loc[cycle["kind"].astype(str) == kind, "completed"].to_numpy(float)
        counts, _ = np.histogram(done, bins=edges)
        parts.append(pd.DataFrame({
            "bin_start_s": edges[:-1], "bin_end_s": edges[1:], "kind": kind,
            "orders": counts.astype(int), "per_hour": counts / width * 3600.0,
        }))
    return pd.concat(parts, ignore_index=True)


def utilisation_frame(busy: pd.Series, window_s: float) -> pd.DataFrame:
    """Busy seconds and share of the window per robot, in robot-number order."""
    out = pd.DataFrame({"robot": busy.index.astype(str), "busy_s": busy.to_numpy(float)})
    num = pd.to_numeric(out["robot"].str.extract(r"(\d+)$")[0], errors="coerce")
    out = out.assign(_n=num).sort_values(["_n", "robot"]).drop(columns="_n")
    out["utilisation"] = out["busy_s"] / window_s if window_s > 0 else 0.0
    return out.reset_index(drop=True)


def cell_hold(events: pd.DataFrame, role: str, shape: tuple[int, int],
              start: float, end: float) -> np.ndarray:
    """Seconds the agents of *role* held each cell: from spawn/move to their next move, within [start, end]."""
    ev = events["event"]
    mask = ((ev == "move").to_numpy(bool) | (ev == "spawn").to_numpy(bool)) & role_mask(events, role)
    rows = events.loc[mask, ["t", "agent", "x", "y"]]
    h, w = shape
    if rows.empty:
        return np.zeros(shape, dtype=float)
    nxt = rows.groupby("agent", observed=True, sort=False)["t"].shift(-1).to_numpy(float, na_value=np.nan)
    t = rows["t"].to_numpy(float)
    nxt = np.where(np.isnan(nxt), end, np.minimum(nxt, end))
    dur = np.clip(nxt - np.maximum(t, start), 0.0, None)
    x = rows["x"].to_numpy("float", na_value=np.nan)
    y = rows["y"].to_numpy("float", na_value=np.nan)
    ok = ~np.isnan(x) & ~np.isnan(y)
    ok[ok] = (x[ok] >= 0) & (x[ok] < w) & (y[ok] >= 0) & (y[ok] < h)
    flat = y[ok].astype(np.int64) * w + x[ok].astype(np.int64)
    return np.bincount(flat, weights=dur[ok], minlength=h * w).reshape(shape)


def busy_rows(events: pd.DataFrame) -> pd.DataFrame:
    """The rows robot_busy_s reads (tasks, spawns, end, the last row), so it skips the bulk of moves."""
    mask = np.array(events["event"].isin(["task_assigned", "task_done", "spawn", "end"]), dtype=bool)
    if len(mask):
        mask[-1] = True
    return events[mask]


def report_meta(meta: dict, kpis: dict, end_s: float, warmup_s: float) -> dict:
    """The run's metadata with the keys the page shows filled in."""
    policies = meta.get("policies") or {}
    out = dict(meta)
    out["scenario"] = meta.get("scenario") or meta.get("name") or "run"
    out["routing"] = meta.get("routing") or policies.get("routing")
    out["slotting"] = meta.get("slotting") or policies.get("slotting")
    out.setdefault("seed", None)
    out.setdefault("version", None)
    out["sim_time_s"] = float(kpis.get("sim_time_s", end_s))
    out["wall_time_s"] = meta.get("wall_time_s", kpis.get("wall_time_s"))
    out["warmup_s"] = float(warmup_s)
    return out


def near_miss_separations(events: pd.DataFrame, warmup_s: float = 0.0) -> pd.Series:
    """The separation (``value``) of every near miss after the warm-up."""
    rows = events[(events["event"] == "near_miss") & (events["t"] >= warmup_s)]
    return rows["value"].astype(float).reset_index(drop=True)


def run_report_data(events: pd.DataFrame, kpis: dict, free: np.ndarray, meta: dict,
                    warmup_s: float = 0.0, bin_s: float | None = None,
                    landmarks: dict[str, np.ndarray] | None = None, battery=None) -> RunReportData:
    """Build the run report's data from the events DataFrame, its KPIs, the grid and metadata (and the
    scenario's ``robots.battery``, for the state of charge)."""
    free = np.asarray(free, dtype=bool)
    end = sim_end(events)
    window = max(end - warmup_s, 0.0)
    bin_s = float(bin_s) if bin_s else auto_bin_s(max(window, 1e-9))
    cycle = cycle_times(events, warmup_s)
    energy = {}
    if battery is not None:
        from .energy import availability_frame, charge_frame
        energy = {"availability": availability_frame(events), "charge": charge_frame(events, battery, end)}
    return RunReportData(
        kpis=kpi_table(kpis),
        throughput=throughput_frame(cycle, bin_edges(warmup_s, end, bin_s)),
        cycle=cycle,
        utilisation=utilisation_frame(robot_busy_s(busy_rows(events), warmup_s), window),
        robot_hold=cell_hold(events, ROBOT, free.shape, warmup_s, end),
        human_hold=cell_hold(events, HUMAN, free.shape, warmup_s, end),
        free=free,
        separations=near_miss_separations(events, warmup_s),
        landmarks=landmarks or {},
        **energy,
        meta=report_meta(meta, kpis, end, warmup_s),
        warmup_s=float(warmup_s),
        end_s=end,
        bin_s=bin_s,
    )
