"""Running a sweep's points: one run folder each, resumable, and ``results.parquet``.

The output folder holds ``points/<point id>/`` (a run folder as ``run
--no-report`` writes it, plus ``point.json``) and ``results.parquet``. A
point is written into a staging folder (``points/.staging-*``, locked by its
worker, see :mod:`.outputs`) and renamed into place in one step;
``point.json``, written last, records the point and the size and SHA-256 of
every other file. A point folder is complete only when it reads back
(:func:`read_point`): ``point.json`` names this point, every file matches its
size and hash, ``kpis.json`` holds every KPI as a number or null, and
``events.parquet`` opens with as many rows as its ``events`` KPI says.
Anything else is removed and run again, as are staging folders of dead
workers (never those of a sweep still running). Points whose folder is
complete are not run again: that is the resume. ``results.parquet`` is
rebuilt from the complete point folders of the grid (grid order, one row per
point), written atomically at most every :data:`WRITE_EVERY_S` seconds while
points finish, and at the end, also when interrupted.
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from . import __version__, limits
from .errors import InputError
from .kpi_catalogue import CATALOGUE
from .outputs import (
    STAGING,
    atomic,
    ensure_folder,
    remove_abandoned,
    staging,
    write_json,
)
from .parallel import run_jobs
from .rundir import write_run
from .scenario import load_scenario
from .simulation import build_layout
from .sweep import META_KEY, Point, Sweep

POINT_FILES = ("events.parquet", "kpis.json", "scenario.yaml", "run.json", "layout.map", "slots.csv", "point.json")
"""Every point folder has these (``point.json``, written last, lists the others with their sizes and hashes)."""
WRITE_EVERY_S = 2.0
"""Least seconds between two rewrites of ``results.parquet`` while points finish."""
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


def file_entry(path: Path) -> dict:
    """A file's size and SHA-256, as ``point.json`` records them."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return {"bytes": path.stat().st_size, "sha256": digest.hexdigest()}


@functools.cache
def kpi_keys() -> frozenset[str]:
    """The keys of every ``kpis.json`` the simulator writes: the KPI catalogue's."""
    return frozenset(CATALOGUE)


def _is_number(value) -> bool:
    return value is None or (isinstance(value, (int, float)) and not isinstance(value, bool))


def _small_json(path: Path):
    """The JSON in *path*; anything but a regular file within ``file_bytes`` is a ValueError (the point is redone)."""
    if not path.is_file() or path.stat().st_size > limits.value("file_bytes"):
        raise ValueError(f"{path}: not a regular file within the file_bytes limit")
    return json.loads(path.read_text())


def read_point(folder: Path, point: Point) -> dict | None:
    """The results row of *point*'s folder when it is complete (see the module docstring), else None."""
    try:
        meta = _small_json(folder / "point.json")
        files = meta.pop("files", None) if isinstance(meta, dict) else None
        if meta != json.loads(json.dumps(point.meta())) or not isinstance(files, dict) \
                or not set(POINT_FILES) - {"point.json"} <= set(files):
            return None
        for name, entry in files.items():
            if Path(name).name != name or name == "point.json" or not (folder / name).is_file() \
                    or file_entry(folder / name) != entry:
                return None
        kpis = _small_json(folder / "kpis.json")
        if not (isinstance(kpis, dict) and kpi_keys() <= set(kpis) and all(map(_is_number, kpis.values()))):
            return None
        if pq.read_metadata(folder / "events.parquet").num_rows != kpis["events"]:
            return None
    except (OSError, ValueError, RecursionError, pa.ArrowException):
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
    p, final = job.point, Path(job.folder)
    with staging(final.parent, prefix=f"{STAGING}{p.id}-") as stage:
        run = stage / "files"
        try:
            scenario = load_scenario(p.base, p.overrides)
            write_run(scenario, build_layout(scenario), run, report=job.report, progress=False)
        except InputError as err:
            raise InputError(f"point {p.id}: {err}") from None
        write_json(run / "point.json", {**p.meta(), "files": {f.name: file_entry(f) for f in sorted(run.iterdir())}})
        try:
            os.rename(run, final)
        except OSError:
            if read_point(final, p) is None:  # else a sweep beside this one finished the point first
                raise
    row = read_point(final, p)
    if row is None:
        raise RuntimeError(f"{final}: written but not complete")
    return row


def pending_points(sweep: Sweep, out: Path) -> tuple[dict[int, dict], list[Point]]:
    """Rows of the points already complete (by grid index), and the points still to run.

    Incomplete or damaged point folders, and staging folders of dead runs, are removed here.
    """
    points_dir = out / "points"
    ensure_folder(points_dir)
    remove_abandoned(points_dir)
    done, todo = {}, []
    for p in sweep.points:
        folder = point_folder(out, p)
        row = read_point(folder, p)
        if row is not None:
            done[p.index] = row
            continue
        if folder.is_dir() and not folder.is_symlink():
            shutil.rmtree(folder)
        elif os.path.lexists(folder):
            folder.unlink()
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
                       "points": len(sweep.points), "version": __version__,
                       "target": sweep.config.target.model_dump() if sweep.config.target else None}, path)


def write_parquet(df: pd.DataFrame, meta: dict, path: Path) -> None:
    """*df* as Parquet with *meta* (JSON) under :data:`META_KEY`, atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pa.Table.from_pandas(df, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), META_KEY: json.dumps(meta)})
    with atomic(path) as tmp:
        pq.write_table(table, tmp)


def execute(sweep: Sweep, out: Path, executor: str = "local", workers: int | None = None,
            progress: bool | None = None) -> Iterator[dict]:
    """Run the points not yet done; yield each new row as its point finishes.

    ``results.parquet`` holds every complete point so far; it is written
    when this generator ends, however it ends (closing it early is an
    interruption: finished points stay, the others run on the next call).
    """
    ensure_folder(out)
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
        from .report.sweep_html import (
            write_sweep_report,  # plotly: only when a report is drawn
        )
        html = write_sweep_report(results, out / "report.html")
    return SweepOutcome(len(sweep.points), len(sweep.points) - ran, ran, time.perf_counter() - started, results, html)
