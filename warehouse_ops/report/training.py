"""The training report: curves and the greedy path -> pure plotly figures -> ``templates/training.html``.

It takes plain data (the curves DataFrame, the free grid, a path of cells), so
it needs no torch and knows nothing about how the policy was trained.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from markupsafe import Markup

from .figures import BLOCKED, _layout
from .html import figure_html, render_html, write_html_atomic

Cell = tuple[int, int]


def loss_figure(curves: pd.DataFrame, window: int) -> go.Figure:
    """Mean step loss per epoch, with its moving average over *window* epochs (log scale when positive)."""
    loss = curves["loss"].astype(float)
    fig = go.Figure([
        go.Scatter(x=curves["episode"], y=loss, mode="lines", name="loss", line=dict(color="#9ecae1", width=1)),
        go.Scatter(x=curves["episode"], y=loss.rolling(window, min_periods=1).mean(), mode="lines",
                   name=f"moving average ({window} epochs)", line=dict(color="#1f77b4", width=2.5)),
    ])
    log = bool((loss.dropna() > 0).all() and len(loss.dropna()))
    return _layout(fig, xaxis_title="epoch", yaxis_title="loss (mean squared TD error)",
                   yaxis_type="log" if log else "linear")


def win_rate_figure(curves: pd.DataFrame, window: int, evals: pd.DataFrame | None = None) -> go.Figure:
    """The paper's cumulative win rate, its moving average, and the greedy policy's share of optimal cells
    (or, for a routing policy, its evaluations' success share by episode)."""
    fig = go.Figure([
        go.Scatter(x=curves["episode"], y=curves["win_rate"], mode="lines", name="win rate Rate(k)",
                   line=dict(color="#2ca02c", width=2.5)),
        go.Scatter(x=curves["episode"], y=curves["win_ma"], mode="lines", name=f"MA of wins ({window} epochs)",
                   line=dict(color="#98df8a", width=1.5)),
    ])
    if "optimal_cells" in curves:
        fig.add_trace(go.Scatter(x=curves["episode"], y=curves["optimal_cells"], mode="lines",
                                 name="greedy: share of cells on a shortest path",
                                 line=dict(color="#ff7f0e", width=1.5, dash="dot")))
    if evals is not None and len(evals):
        fig.add_trace(go.Scatter(x=evals["episode"], y=evals["success"], mode="lines+markers",
                                 name="greedy alone: share of training pairs reached",
                                 line=dict(color="#ff7f0e", width=1.5, dash="dot")))
    return _layout(fig, xaxis_title="epoch", yaxis_title="share", yaxis_range=[0, 1.02])


def path_figure(free: np.ndarray, path: list[Cell], start: Cell, goal: Cell) -> go.Figure:
    """The map (blocked cells grey, (0, 0) top-left) with the greedy path from start towards the goal."""
    h, w = free.shape
    fig = go.Figure(go.Heatmap(z=np.where(free, 1.0, 0.0), colorscale=[[0, BLOCKED], [1, "#ffffff"]], zmin=0,
                               zmax=1, showscale=False, hoverinfo="skip", xgap=1, ygap=1))
    xs, ys = [c[0] for c in path], [c[1] for c in path]
    fig.add_trace(go.Scatter(x=xs, y=ys, mode="lines+markers", name=f"greedy path ({len(path) - 1} moves)",
                             line=dict(color="#1f77b4", width=3), marker=dict(size=7),
                             hovertemplate="x=%{x}, y=%{y}<extra>step %{pointNumber}</extra>"))
    for cell, name, colour, symbol in ((start, "start", "#1f77b4", "circle"), (goal, "goal", "#2ca02c", "star")):
        fig.add_trace(go.Scatter(x=[cell[0]], y=[cell[1]], mode="markers", name=name,
                                 marker=dict(size=18, color=colour, symbol=symbol, line=dict(color="#222", width=1))))
    height = int(min(800, max(320, 80 + 560 * h / max(w, 1))))
    fig = _layout(fig, height=height)
    fig.update_xaxes(title="x", range=[-0.5, w - 0.5], constrain="domain", showgrid=False, zeroline=False, dtick=1)
    fig.update_yaxes(title="y", range=[h - 0.5, -0.5], scaleanchor="x", scaleratio=1, constrain="domain",
                     showgrid=False, zeroline=False, dtick=1)
    return fig


def training_figures(curves: pd.DataFrame, free: np.ndarray, path: list[Cell], start: Cell, goal: Cell,
                     window: int, evals: pd.DataFrame | None = None) -> dict[str, Markup]:
    """The report's figures as HTML fragments, by name."""
    return {"loss": figure_html(loss_figure(curves, window)),
            "win_rate": figure_html(win_rate_figure(curves, window, evals)),
            "path": figure_html(path_figure(free, path, start, goal))}


def write_training_report(path: str | Path, curves: pd.DataFrame, free: np.ndarray, greedy: list[Cell],
                          start: Cell, goal: Cell, meta: dict, args: dict, evals: pd.DataFrame | None = None) -> Path:
    """Render ``training.html`` (meta facts, the Args table, three figures) and write it atomically.

    *evals* (a routing policy's evaluations: episode, success) adds a line to the win-rate figure.
    """
    window = int(args.get("ma_window", 20))
    text = render_html("training.html", meta=meta, args=args,
                       figures=training_figures(curves, free, greedy, start, goal, window, evals), window=window)
    return write_html_atomic(path, text)
