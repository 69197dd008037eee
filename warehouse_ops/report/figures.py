"""Pure plotly figure builders over RunReportData: no I/O."""
from __future__ import annotations

import numpy as np
import plotly.graph_objects as go

from warehouse_ops.kpi_catalogue import unit

from .data import RunReportData

COLOURS = {"outbound": "#1f77b4", "inbound": "#ff7f0e"}
BLOCKED = "#9e9e9e"
MARKS = (("square-open", "#2962ff"), ("diamond-open", "#d500f9"), ("circle-open", "#212121"),
         ("triangle-up-open", "#ff6d00"), ("hexagon-open", "#00b8d4"))
"""(symbol, colour) of the landmarks in order: saturated open shapes, seen on the floor and on the heatmaps"""


def _time_unit(span_s: float) -> tuple[float, str]:
    """A divisor and label for a time axis spanning *span_s* seconds."""
    if span_s > 3 * 3600:
        return 3600.0, "h"
    if span_s > 180:
        return 60.0, "min"
    return 1.0, "s"


def kpi_unit(kpi: str) -> str:
    """The unit a chart shows *kpi* in (shares in %)."""
    return "%" if unit(kpi) == "share" else unit(kpi)


def kpi_title(kpi: str) -> str:
    """``kpi [unit]`` for an axis or panel title (shares in %)."""
    shown = kpi_unit(kpi)
    return f"{kpi} [{shown}]" if shown else kpi


def kpi_scale(kpi: str) -> float:
    """What a KPI's values are multiplied by on a chart: 100 for shares (shown in %), else 1."""
    return 100.0 if unit(kpi) == "share" else 1.0


def hide_empty_panels(fig: go.Figure, used: int, rows: int, cols: int) -> go.Figure:
    """Hide the axes of the subplot grid's panels after the first *used* (row by row)."""
    for i in range(used, rows * cols):
        fig.update_xaxes(visible=False, row=i // cols + 1, col=i % cols + 1)
        fig.update_yaxes(visible=False, row=i // cols + 1, col=i % cols + 1)
    return fig


def _layout(fig: go.Figure, height: int = 360, **kw) -> go.Figure:
    """The common look: white template, small margins, legend on top."""
    fig.update_layout(template="plotly_white", height=height, margin=dict(l=60, r=20, t=30, b=50),
                      legend=dict(orientation="h", y=1.02, yanchor="bottom", x=0), **kw)
    return fig


def landmark_traces(marks: dict[str, np.ndarray]) -> list[go.Scatter]:
    """One marker trace per landmark kind (stations, docks, homes: see ``landmarks``), each with its legend entry."""
    traces = []
    for k, (name, cells) in enumerate(marks.items()):
        symbol, colour = MARKS[k % len(MARKS)]
        traces.append(go.Scatter(x=cells[:, 0], y=cells[:, 1], mode="markers", name=name, legendgroup=name,
                                 marker=dict(symbol=symbol, size=11, color=colour, line=dict(width=2.5, color=colour)),
                                 meta={"landmark": name}, hovertemplate=name + " at x=%{x}, y=%{y}<extra></extra>"))
    return traces


def map_axes(fig: go.Figure, shape: tuple[int, int], height: int) -> go.Figure:
    """A grid map: (0, 0) top-left, square cells, blocked cells grey, the landmark legend on top."""
    h, w = shape
    fig = _layout(fig, height=height, plot_bgcolor=BLOCKED, xaxis_title="x [cell]", yaxis_title="y [cell]")
    fig.update_xaxes(range=[-0.5, w - 0.5], constrain="domain", showgrid=False, zeroline=False)
    fig.update_yaxes(range=[h - 0.5, -0.5], scaleanchor="x", scaleratio=1, constrain="domain",
                     showgrid=False, zeroline=False)
    return fig


def throughput_figure(data: RunReportData) -> go.Figure:
    """Completed orders per hour over simulated time, one line per order kind."""
    df = data.throughput
    div, unit = _time_unit(data.end_s)
    fig = go.Figure()
    for kind, g in df.groupby("kind", sort=False):
        mid = (g["bin_start_s"] + g["bin_end_s"]) / 2 / div
        fig.add_trace(go.Scatter(
            x=mid, y=g["per_hour"], mode="lines", name=str(kind), line_shape="hvh",
            line=dict(color=COLOURS.get(str(kind))), customdata=g["orders"],
            hovertemplate="t=%{x:.1f} " + unit + "<br>%{y:.1f} orders/h (%{customdata} done)<extra>%{fullData.name}</extra>",
        ))
    return _layout(fig, xaxis_title=f"simulated time [{unit}]", yaxis_title="throughput [orders/h]",
                   yaxis_rangemode="tozero")


def cycle_time_figure(data: RunReportData) -> go.Figure:
    """Histogram of cycle times, outbound and inbound overlaid."""
    ct = data.cycle
    fig = go.Figure()
    for kind in ("outbound", "inbound"):
        values = ct.loc[ct["kind"].astype(str) == kind, "cycle_s"].to_numpy(float)
        fig.add_trace(go.Histogram(x=values, name=kind, opacity=0.6, nbinsx=50,
                                   marker_color=COLOURS[kind]))
    return _layout(fig, barmode="overlay", xaxis_title="cycle time [s]", yaxis_title="orders completed [orders]")


def separation_figure(data: RunReportData) -> go.Figure:
    """Near misses by robot-human separation (cells) at their start."""
    counts = data.separations.value_counts().sort_index()
    x = counts.index.to_numpy(float)
    fig = go.Figure(go.Bar(x=x, y=counts.to_numpy(int), name="near misses", width=0.6,
                           marker_color="#d62728"))
    return _layout(fig, height=300, xaxis_title="separation [cells, Chebyshev]", yaxis_title="near misses [encounters]",
                   xaxis=dict(dtick=1, range=[-0.5, float(x.max()) + 0.5]))


def utilisation_figure(data: RunReportData) -> go.Figure:
    """Busy share per robot as bars, with the fleet mean as a dashed line."""
    u = data.utilisation
    fig = go.Figure(go.Bar(x=u["robot"], y=u["utilisation"] * 100, name="busy",
                           marker_color="#2ca02c", customdata=u["busy_s"],
                           hovertemplate="%{x}: %{y:.1f}% (%{customdata:.0f} s)<extra></extra>"))
    if len(u):
        mean = float(u["utilisation"].mean() * 100)
        fig.add_hline(y=mean, line_dash="dash", line_color="#333",
                      annotation_text=f"mean {mean:.1f}%", annotation_position="top right")
    return _layout(fig, xaxis_title="robot [id]", yaxis_title="busy share of the window [%]",
                   yaxis_range=[0, 100], showlegend=False)


def occupancy_figure(data: RunReportData, who: str = "robots") -> go.Figure:
    """Heatmap of seconds *who* (robots or humans) held each cell; blocked cells grey, (0,0) top-left."""
    hold = data.robot_hold if who == "robots" else data.human_hold
    z = np.where(data.free, hold, np.nan)
    positive = z[np.isfinite(z) & (z > 0)]
    zmax = float(np.percentile(positive, 99)) if positive.size else 1.0
    h, w = z.shape
    fig = go.Figure([go.Heatmap(
        z=z, colorscale="Viridis", zmin=0, zmax=max(zmax, 1e-9), hoverongaps=False,
        colorbar=dict(title="s"), hovertemplate="x=%{x}, y=%{y}<br>%{z:.1f} s<extra></extra>",
    ), *landmark_traces(data.landmarks)])
    return map_axes(fig, z.shape, int(min(900, max(300, 90 + 700 * h / max(w, 1)))))


def availability_figure(data: RunReportData) -> go.Figure:
    """Robots available (not charging, not stranded) over simulated time, with those charging and stranded."""
    df = data.availability
    div, unit = _time_unit(data.end_s)
    t = np.append(df["t"].to_numpy(float), data.end_s) / div
    fig = go.Figure()
    for column, colour in (("available", "#2ca02c"), ("charging", "#ff7f0e"), ("stranded", "#d62728")):
        y = np.append(df[column].to_numpy(), df[column].iloc[-1])
        fig.add_trace(go.Scatter(x=t, y=y, mode="lines", name=column, line_shape="hv", line=dict(color=colour),
                                 hovertemplate="t=%{x:.1f} " + unit + "<br>%{y} robots<extra>%{fullData.name}</extra>"))
    return _layout(fig, xaxis_title=f"simulated time [{unit}]", yaxis_title="robots [robots]",
                   yaxis_rangemode="tozero")


def charge_figure(data: RunReportData) -> go.Figure:
    """Each robot's state of charge over simulated time, one line per robot."""
    df = data.charge
    div, unit = _time_unit(data.end_s)
    fig = go.Figure()
    for robot, g in df.groupby("robot", sort=False):
        fig.add_trace(go.Scatter(x=g["t"] / div, y=g["soc"] * 100, mode="lines", name=str(robot),
                                 hovertemplate="t=%{x:.1f} " + unit + "<br>%{y:.1f}%<extra>%{fullData.name}</extra>"))
    return _layout(fig, xaxis_title=f"simulated time [{unit}]", yaxis_title="state of charge [%]",
                   yaxis_range=[0, 100])
