"""Running a sweep's points: one run folder each, resumable, and ``results.parquet``.

The output folder holds ``points/<point id>/`` (a run folder as ``run
--no-report`` writes it, plus ``point.json``) and ``results.parquet``. A
point is written into a staging folder beside the others and renamed into
place in one step, so a folder under ``points/`` is complete unless
something else wrote into it or damaged it; a folder that lacks any of
:data:`POINT_FILES` (or whose ``point.json`` does not match) is removed and
run again. Points whose folder is complete
are not run again: that is the resume. ``results.parquet`` is rebuilt from the
complete point folders of the grid (grid order, one row per point), written
atomically at most every :data:`WRITE_EVERY_S` seconds while points finish,
and at the end, also when interrupted.
"""
from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import pandas as pd

from . import __version__
from .errors import InputError
from .outputs import write_json
from .sweep import Point, Sweep

POINT_FILES = ("events.parquet", "kpis.json", "scenario.yaml", "run.json", "layout.map", "slots.csv", "point.json")
"""A point folder is complete when it has every one of these (``point.json`` last)."""
WRITE_EVERY_S = 2.0
"""Least seconds between two rewrites of ``results.parquet`` while points finish."""
META_KEY = b"warehouse_ops.sweep"
"""Key of the sweep's description in the Parquet file's metadata (read by the sweep report)."""
LEADING = ("id", "scenario", "routing", "slotting", "seed")


@dataclass
class PointJob:
    """What a worker needs to run one point (picklable)."""
    point: Point
    folder: str
    report: bool


def point_folder(out: Path, point: Point) -> Path:
    """Where *point*'s run folder goes in the sweep folder *out*."""
    return out / "points" / point.id


def read_point(folder: Path) -> dict | None:
    """The results row of a complete point folder (meta, parameters, KPIs), else None."""
    if not all((folder / name).is_file() for name in POINT_FILES):
        return None
    try:
        meta = json.loads((folder / "point.json").read_text())
        kpis = json.loads((folder / "kpis.json").read_text())
    except (OSError, ValueError):
        return None
    if not (isinstance(meta, dict) and isinstance(kpis, dict) and meta.get("id") == folder.name
            and all(k in meta for k in LEADING) and isinstance(meta.get("parameters"), dict)):
        return None
    row = {k: meta[k] for k in LEADING}
    row.update({k: _cell(v) for k, v in meta["parameters"].items()})
    row.update(kpis)
    return row


def _cell(value):
    """A parameter value as one Parquet cell: scalars as they are, lists and mappings as JSON text."""
    return json.dumps(value) if isinstance(value, (list, dict)) else value


def run_point(job: PointJob) -> dict:
    """Worker: simulate one point into a staging folder, rename it into place, return its results row."""
    from .commands import write_run
    from .scenario import load_scenario
    from .simulation import build_layout
    p, final = job.point, Path(job.folder)
    staging = Path(tempfile.mkdtemp(prefix=f".staging-{p.id}-", dir=final.parent))
    try:
        try:
            scenario = load_scenario(p.base, p.overrides)
            write_run(scenario, build_layout(scenario), staging, report=job.report, progress=False)
        except InputError as err:
            raise InputError(f"point {p.id}: {err}") from None
        write_json(staging / "point.json", p.meta())
        os.rename(staging, final)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    row = read_point(final)
    if row is None:
        raise RuntimeError(f"{final}: written but not complete")
    return row


def pending_points(sweep: Sweep, out: Path) -> tuple[dict[int, dict], list[Point]]:
    """Rows of the points already complete (by grid index), and the points still to run.

    Half-written point folders and leftover staging folders are removed here.
    """
    points_dir = out / "points"
    points_dir.mkdir(parents=True, exist_ok=True)
    for stale in points_dir.glob(".staging-*"):
        shutil.rmtree(stale, ignore_errors=True)
    done, todo = {}, []
    for p in sweep.points:
        folder = point_folder(out, p)
        row = read_point(folder)
        if row is not None:
            done[p.index] = row
            continue
        if folder.exists():
            shutil.rmtree(folder)
        todo.append(p)
    return done, todo


def results_frame(rows: dict[int, dict], sweep: Sweep) -> pd.DataFrame:
    """One row per finished point in grid order: id, scenario, routing, slotting, seed, parameters, KPIs."""
    df = pd.DataFrame([rows[i] for i in sorted(rows)])
    fixed = list(LEADING) + sweep.parameters
    for column in df.columns.difference(fixed):
        df[column] = pd.to_numeric(df[column])  # all-null KPIs (NaN in every point) become float, not object
    return df


def write_results(rows: dict[int, dict], sweep: Sweep, path: Path) -> None:
    """``results.parquet`` of the finished *rows*, with the sweep's description in the file metadata."""
    df = results_frame(rows, sweep)
    kpis = [c for c in df.columns if c not in set(LEADING) | set(sweep.parameters)]
    write_parquet(df, {"name": sweep.name, "description": sweep.config.description, "sweep_file": str(sweep.source),
                       "sets": sweep.sets, "parameters": sweep.parameters, "kpis": kpis,
                       "points": len(sweep.points), "version": __version__}, path)


def write_parquet(df: pd.DataFrame, meta: dict, path: Path) -> None:
    """*df* as Parquet with *meta* (JSON) under :data:`META_KEY`, atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pa.Table.from_pandas(df, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), META_KEY: json.dumps(meta)})
    fd, tmp = tempfile.mkstemp(prefix=".results.", suffix=".parquet", dir=path.parent)
    os.close(fd)
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def execute(sweep: Sweep, out: Path, executor: str = "local", workers: int | None = None,
            progress: bool | None = None) -> Iterator[dict]:
    """Run the points not yet done; yield each new row as its point finishes.

    ``results.parquet`` holds every complete point so far; it is written
    when this generator ends, however it ends (closing it early is an
    interruption: finished points stay, the others run on the next call).
    """
    from .parallel import run_jobs
    out.mkdir(parents=True, exist_ok=True)
    results = out / "results.parquet"
    rows, todo = pending_points(sweep, out)
    jobs = [PointJob(p, str(point_folder(out, p).absolute()), sweep.config.point_reports) for p in todo]
    last = time.monotonic()
    try:
        for i, row in run_jobs(run_point, jobs, executor, workers, progress, label="points"):
            rows[todo[i].index] = row
            if time.monotonic() - last >= WRITE_EVERY_S:
                write_results(rows, sweep, results)
                last = time.monotonic()
            yield row
    finally:
        if rows:
            write_results(rows, sweep, results)


@dataclass
class SweepOutcome:
    """What a whole sweep call did."""
    points: int
    resumed: int
    ran: int
    wall_s: float
    results: Path
    report: Path | None


def run_sweep(sweep: Sweep, out: Path, executor: str = "local", workers: int | None = None,
              progress: bool | None = None, report: bool = True) -> SweepOutcome:
    """Every point of *sweep* (resuming after earlier calls), ``results.parquet`` and ``report.html``."""
    started = time.perf_counter()
    ran = sum(1 for _ in execute(sweep, out, executor, workers, progress))
    results = out / "results.parquet"
    html = None
    if report:
        from .report.sweep_html import write_sweep_report
        html = write_sweep_report(results, out / "report.html")
    return SweepOutcome(len(sweep.points), len(sweep.points) - ran, ran, time.perf_counter() - started, results, html)
