"""Training curves as a frame: one row per episode, with the paper's win rate and moving averages."""
from __future__ import annotations

import pandas as pd


def curves_frame(rows: list[dict], window: int, averaged: tuple[str, ...] = ()) -> pd.DataFrame:
    """The per-episode rows with ``win_rate`` (the paper's Rate(k): wins in episodes 1..k / k) and ``win_ma``
    after ``win``, and ``<name>_ma`` after each column of *averaged*: means over the last *window* episodes."""
    df = pd.DataFrame(rows)
    for name in averaged:
        df.insert(df.columns.get_loc(name) + 1, f"{name}_ma", df[name].rolling(window, min_periods=1).mean())
    win = df["win"].astype(float)
    df.insert(df.columns.get_loc("win") + 1, "win_rate", win.cumsum() / df["episode"])
    df.insert(df.columns.get_loc("win_rate") + 1, "win_ma", win.rolling(window, min_periods=1).mean())
    return df
