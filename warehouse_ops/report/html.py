"""Render report data and figures to one self-contained HTML file."""
from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd
from markupsafe import Markup

from ..outputs import write_text
from . import figures
from .data import run_report_data

TEMPLATES = Path(__file__).with_name("templates")
PLOT_CONFIG = {"displaylogo": False, "responsive": True}


def fmt_value(value, unit: str = "") -> str:
    """A KPI value for a table cell: shares as percent, counts with separators, NaN as a dash."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if unit == "share" and isinstance(value, (int, float, np.number)):
        return f"{float(value) * 100:.1f}%"
    if isinstance(value, (int, np.integer)):
        return f"{int(value):,}"
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return f"{v:,.0f}" if abs(v) >= 1000 else f"{v:.3g}" if abs(v) < 1 else f"{v:,.1f}"
    return str(value)


@lru_cache(maxsize=1)
def _env():
    """The Jinja2 environment over ``report/templates`` (autoescaped, strict)."""
    import jinja2
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES),
                             autoescape=jinja2.select_autoescape(["html"]),
                             undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    env.filters["fmt"] = fmt_value
    env.filters["show"] = lambda v: "–" if v is None else str(v)
    return env


@lru_cache(maxsize=1)
def plotly_js() -> str:
    """The plotly.js bundle, to inline once per page."""
    from plotly.offline import get_plotlyjs
    return get_plotlyjs()


def figure_html(fig) -> Markup:
    """A figure as an HTML fragment (a div and its script) without plotly.js; animations wait for play."""
    return Markup(fig.to_html(full_html=False, include_plotlyjs=False, config=PLOT_CONFIG, auto_play=False))


def render_html(template_name: str, **context) -> str:
    """Render a template; figures passed as fragments, plotly.js inlined once as ``plotly_js``."""
    context.setdefault("plotly_js", Markup(plotly_js()))
    return _env().get_template(template_name).render(**context)


def run_figures(data) -> dict[str, Markup]:
    """The run report's figures as HTML fragments, by name."""
    out = {
        "throughput": figure_html(figures.throughput_figure(data)),
        "cycle_time": figure_html(figures.cycle_time_figure(data)),
        "utilisation": figure_html(figures.utilisation_figure(data)),
        "occupancy": figure_html(figures.occupancy_figure(data)),
    }
    if float(np.sum(data.human_hold)) > 0:
        out["human_occupancy"] = figure_html(figures.occupancy_figure(data, who="humans"))
    if len(data.separations):
        out["separation"] = figure_html(figures.separation_figure(data))
    if data.charge is not None:
        out["availability"] = figure_html(figures.availability_figure(data))
        out["charge"] = figure_html(figures.charge_figure(data))
    return out


def write_run_report(path: str | Path, events: pd.DataFrame, kpis: dict, free: np.ndarray,
                     meta: dict, warmup_s: float = 0.0, landmarks: dict | None = None, battery=None) -> Path:
    """Build the run report's data and figures, render ``run.html`` and write it atomically.

    *landmarks* (``landmarks.landmarks`` of the layout) are marked on the heatmaps; *battery* (the
    scenario's ``robots.battery``) adds fleet availability and the robots' state of charge.
    """
    data = run_report_data(events, kpis, free, meta, warmup_s, landmarks=landmarks, battery=battery)
    text = render_html("run.html", data=data, meta=data.meta, figures=run_figures(data),
                       kpi_rows=data.kpis.to_dict("records"))
    return write_text(path, text)
