"""``compare``: a grid of routing x slotting policies (x scenario variants), N replications each, with common random numbers.

Replication i of every policy combination runs with the same seed,
``SeedSequence(root).spawn(N)[i]`` turned into an integer, so all of them
see the same orders, human random streams and initial stock. The runs go
through ``parallel.run_jobs`` (local processes or Ray). Each worker reduces
its event log to a ``RunExtract``; this module writes ``kpis.csv`` (one row
per combination x replication), ``summary.csv`` (``summary.summarise``),
the report, the resolved scenario and ``compare.json`` (run metadata).

``--vary KEY=V1,V2,...`` adds variants of the scenario to the grid (say
``orders.batching=line,order,wave``): each is the scenario with that one
override, run with the same seeds, so the report's paired differences
set a variant against the first one as they set policies against the
baseline. Every variant must keep the floor: a layout key is a sweep's job.
"""
from __future__ import annotations

import platform
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from . import __version__, limits
from .errors import InputError, cut, shown
from .layout import Layout
from .outputs import write_json
from .overrides import Flagged
from .parallel import run_jobs
from .policy_cache import ensure_trained, is_learned
from .report.compare_data import RunExtract, extract_run
from .report.data import NICE_BINS_S, bin_edges
from .scenario import Scenario, dump_scenario, load_scenario
from .summary import ID_COLUMNS, summarise


@dataclass(frozen=True)
class Combination:
    """One routing x slotting pair (and scenario variant, ``KEY=VALUE`` or ""), with the label the outputs use."""
    routing: str
    slotting: str
    label: str
    variant: str = ""


def combinations(routing: list[str], slotting: list[str], variants: list[str] = ("",)) -> list[Combination]:
    """The grid, routing outer, slotting, then variants inner; labels name only what varies (routing if nothing)."""
    def label(r: str, s: str, v: str) -> str:
        parts = [p for p, n in ((r, len(routing)), (s, len(slotting)), (v, len(variants))) if n > 1]
        return " + ".join(parts) or r
    return [Combination(r, s, label(r, s, v), v) for r in routing for s in slotting for v in variants]


def parse_vary(text: str) -> tuple[str, list[str]]:
    """``--vary KEY=V1,V2,...``: the key and its values (at least two, none repeated)."""
    key, eq, values = text.partition("=")
    items = [v.strip() for v in values.split(",")]
    if not eq or not key.strip() or not all(items):
        raise InputError(f"--vary {shown(text)}: give KEY=V1,V2,... (e.g. --vary orders.batching=line,order,wave)")
    if len(items) < 2:
        raise InputError(f"--vary {shown(text)}: give at least two values to compare")
    repeated = sorted(v for v, count in Counter(items).items() if count > 1)
    if repeated:
        raise InputError(f"--vary {shown(text)}: {cut(', '.join(repeated))} given more than once")
    return key.strip(), items


def parse_names(text: str, flag: str, registry) -> list[str]:
    """A comma-separated list of policy names, each known to *registry*; empty or repeated names are errors."""
    names = [n.strip() for n in text.split(",")]
    if not all(names):
        raise InputError(f"{flag} {shown(text)}: an empty policy name (expected e.g. {flag} astar,astar-reserve)")
    repeated = sorted(n for n, count in Counter(names).items() if count > 1)
    if repeated:
        raise InputError(f"{flag} {shown(text)}: {cut(', '.join(repeated))} given more than once")
    for name in names:
        registry.get(name, f"{flag}: ")
    return names


def learned_dirs(names: list[str], given: dict[str, str], scenario: Scenario, layout: Layout,
                 root: Path, say=print) -> dict[str, str]:
    """A trained folder for every learned policy in *names*: the ``--policy`` one, else trained and cached."""
    unused = sorted(set(given) - set(names))
    if unused:
        raise InputError(f"--policy {given[unused[0]]}: policy {shown(unused[0])} is not among --routing or --slotting")
    dirs = dict(given)
    for name in names:
        if is_learned(name) and name not in dirs:
            folder, trained = ensure_trained(name, scenario, layout, root, say=say)
            say(f"{name}: {'trained' if trained else 'cached'} policy {folder}")
            dirs[name] = str(folder)
    return dirs


def check_replications(n: int) -> None:
    """``--replications``: at least 2 (for a confidence interval), at most the ``replications`` limit."""
    if n < 2:
        raise InputError(f"--replications: at least 2 are needed for a confidence interval, got {n}")
    limits.check("replications", n, f"--replications {n}")


def replication_seeds(root: int, n: int) -> list[int]:
    """The seed of each replication: an integer drawn from ``SeedSequence(root).spawn(n)[i]``.

    Child i does not depend on *n*, so adding replications keeps the earlier ones.
    """
    return [int(child.generate_state(1)[0]) for child in np.random.SeedSequence(root).spawn(n)]


@dataclass
class Job:
    """One simulation of a comparison, as sent to a worker."""
    scenario: Scenario
    layout: Layout
    combo: int
    replication: int
    policy_dirs: dict[str, str]
    edges: np.ndarray
    detail: bool
    replay: bool


def run_job(job: Job) -> RunExtract:
    """Worker: simulate one replication and reduce its log (module level, so it pickles)."""
    from .simulation import simulate
    sc = job.scenario
    result = simulate(sc, None, job.policy_dirs, progress=False, layout=job.layout)
    return extract_run(result.events(), result.kpis, job.layout, combo=job.combo,
                       replication=job.replication, seed=sc.seed, warmup_s=sc.warmup_s,
                       step_s=1.0 / sc.robots.speed, edges=job.edges, detail=job.detail, replay=job.replay)


def variant(scenario: Scenario, combo: Combination, seed: int) -> Scenario:
    """The scenario (of *combo*'s variant) with *combo*'s policies and *seed*."""
    out = scenario.model_copy(deep=True)
    out.policies.routing = combo.routing
    out.policies.slotting = combo.slotting
    out.seed = seed
    return out


THROUGHPUT_BINS = 30
"""about this many bins of throughput over time: enough orders per bin to see a level"""


def throughput_edges(scenario: Scenario) -> np.ndarray:
    """Round-width bin edges over the whole run (warm-up included) for throughput over time and Welch's method."""
    width = min(NICE_BINS_S, key=lambda b: abs(scenario.duration_s / b - THROUGHPUT_BINS))
    return bin_edges(0.0, scenario.duration_s, float(width))


def make_jobs(scenarios: dict[str, Scenario], layout: Layout, combos: list[Combination], seeds: list[int],
              dirs: dict[str, str], edges: np.ndarray) -> list[Job]:
    """Every (combination, replication) job; replication 1 of each is drawn in detail, of the first replayed.

    *scenarios* maps each variant (``""`` if none) to its scenario.
    """
    jobs = []
    for c, combo in enumerate(combos):
        policy_dirs = {d: dirs[n] for d, n in (("routing", combo.routing), ("slotting", combo.slotting)) if n in dirs}
        for i, seed in enumerate(seeds):
            jobs.append(Job(variant(scenarios[combo.variant], combo, seed), layout, c, i + 1, policy_dirs, edges,
                            detail=i == 0, replay=i == 0 and c == 0))
    return jobs


def kpis_frame(extracts: list[RunExtract], combos: list[Combination]) -> pd.DataFrame:
    """kpis.csv: one row per combination x replication, identifiers first, then every KPI."""
    rows = []
    for e in sorted(extracts, key=lambda e: (e.combo, e.replication)):
        c = combos[e.combo]
        rows.append({"routing": c.routing, "slotting": c.slotting, "policy": c.label,
                     "replication": e.replication, "seed": e.seed, **({"variant": c.variant} if c.variant else {}),
                     **e.kpis})
    frame = pd.DataFrame(rows)
    return frame[list(ID_COLUMNS) + [k for k in frame.columns if k not in ID_COLUMNS]]


@dataclass
class Comparison:
    """What a comparison leaves behind (besides its files)."""
    combos: list[Combination]
    seeds: list[int]
    kpis: pd.DataFrame
    summary: pd.DataFrame
    extracts: list[RunExtract]
    edges: np.ndarray
    """throughput bin edges (s) of every extract's ``completions``"""
    wall_time_s: float
    meta: dict = field(default_factory=dict)


def run_comparison(scenario: Scenario, layout: Layout, routing: list[str], slotting: list[str],
                   replications: int, dirs: dict[str, str] | None = None, executor: str = "local",
                   workers: int | None = None, progress: bool | None = None,
                   variants: dict[str, Scenario] | None = None) -> Comparison:
    """Run the grid; *dirs* maps learned policy names to their trained folders, *variants* ``KEY=VALUE`` texts to
    the scenario with that override (:func:`scenario_variants`; none: *scenario* alone)."""
    check_replications(replications)
    dirs = dirs or {}
    variants = variants or {"": scenario}
    combos = combinations(routing, slotting, list(variants))
    seeds = replication_seeds(scenario.seed, replications)
    edges = throughput_edges(scenario)
    jobs = make_jobs(variants, layout, combos, seeds, dirs, edges)
    started = time.perf_counter()
    extracts = [r for _, r in run_jobs(run_job, jobs, executor, workers, progress, label="runs")]
    wall = time.perf_counter() - started
    kpis = kpis_frame(extracts, combos)
    summary = summarise(kpis, [c.label for c in combos])
    meta = {"version": __version__, "scenario": scenario.name, "description": scenario.description,
            "root_seed": scenario.seed, "seeds": seeds, "replications": replications,
            "routing": routing, "slotting": slotting, "policies": [c.label for c in combos],
            "baseline": combos[0].label, "variants": [v for v in variants if v], "policy_dirs": dirs,
            "executor": executor,
            "duration_s": scenario.duration_s, "warmup_s": scenario.warmup_s,
            "robots": scenario.robots.count, "humans": scenario.humans.count,
            "wall_time_s": wall, "run_wall_time_s": float(kpis["wall_time_s"].sum()),
            "python": platform.python_version(), "command": " ".join(sys.argv)}
    return Comparison(combos, seeds, kpis, summary, extracts, edges, wall, meta)


def scenario_variants(path: Path, sets: list, vary: str | None, layout: Layout) -> dict[str, Scenario]:
    """``--vary``'s variants: ``KEY=VALUE`` -> the scenario with that override; each must keep *layout*'s floor."""
    from .simulation import build_layout  # as run_job imports simulate: when it is needed
    if vary is None:
        return {}
    key, values = parse_vary(vary)
    out = {}
    for value in values:
        text = f"{key}={value}"
        scenario = load_scenario(path, [*sets, Flagged(text, f"--vary {cut(vary)}")])
        if build_layout(scenario).to_text() != layout.to_text():
            raise InputError(f"--vary {shown(text)}: changes the floor, and a comparison runs every policy on one "
                             f"floor: vary layout keys with a sweep (docs/sweeps.md)")
        out[text] = scenario
    return out


def write_comparison(result: Comparison, scenario: Scenario, layout: Layout, folder: Path,
                     curves: dict[str, pd.DataFrame] | None = None) -> None:
    """Write kpis.csv, summary.csv, scenario.yaml, compare.json and report.html into *folder*."""
    from .report.compare_html import write_compare_report
    result.kpis.to_csv(folder / "kpis.csv", index=False)
    result.summary.to_csv(folder / "summary.csv", index=False)
    (folder / "scenario.yaml").write_text(dump_scenario(scenario))
    write_json(folder / "compare.json", result.meta)
    write_compare_report(folder / "report.html", result, layout, curves or {})
