"""How much work one input may ask for: one table of named limits, each with its value, unit and reason.

A breach is an :class:`~warehouse_ops.errors.InputError` (exit 2) naming the
file, key or line, the value and the limit. Every limit can be changed for a
run with the environment variable ``WAREHOUSE_OPS_LIMITS``, e.g.
``WAREHOUSE_OPS_LIMITS="grid_cells=4000000,robots=50000"``; an override that
names no limit or is not a positive number is itself an input error.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

from .errors import InputError

ENV = "WAREHOUSE_OPS_LIMITS"
MIB = 2**20


@dataclass(frozen=True)
class Limit:
    """A bound on one input: at most *value* (at least, for a ``floor``) *unit*, for the reason *why*."""
    name: str
    value: float
    unit: str
    why: str
    floor: bool = False


TABLE = (
    Limit("grid_cells", 2**20, "cells", "1024 x 1024, the largest MovingAI benchmark maps; such a grid validates in "
          "1-3 s, and each goal's distance map and tree of it take 8 MB"),
    Limit("file_bytes", 64 * MIB, "bytes", "any map, CSV or JSON file, checked before it is read"),
    Limit("lorr_output_bytes", 1024 * MIB, "bytes", "a LoRR output JSON (unzipped): 10,000 agents x 5,000 "
          "timesteps hold two paths of 100 MB each"),
    Limit("yaml_bytes", 4 * MIB, "bytes", "a scenario or sweep file (an inline 1024 x 1024 layout is about 1 MB)"),
    Limit("yaml_nodes", 100_000, "YAML nodes", "PyYAML builds 50,000 to 100,000 nodes a second"),
    Limit("yaml_expanded", 10_000_000, "nodes and characters",
          "an alias bomb ('billion laughs') is a few lines that expand to billions"),
    Limit("robots", 20_000, "robots", "twice the 10,000-robot fleets of the League of Robot Runners"),
    Limit("humans", 10_000, "humans", "each is a process walking the floor, like a robot"),
    Limit("zones", 100, "zones", "each zone's set-up walks the whole grid and its slots, and keeps its own "
          "distance maps"),
    Limit("skus", 100_000, "SKUs", "each order line draws over the whole catalogue (0.3 ms a line at 100,000)"),
    Limit("slot_units", 1_000_000, "units", "a slot's capacity or a delivery's mean size; stock is counted in int64"),
    Limit("duration_s", 30 * 86400, "simulated seconds", "30 days: the event log grows with simulated time"),
    Limit("orders", 1_000_000, "orders", "expected arrivals over the run (peak rate x duration, both streams); "
          "each open order is held in memory"),
    Limit("open_orders", 100_000, "open orders", "the backlog is submitted at once at t=0"),
    Limit("order_lines", 1_000, "lines per order", "one task per line; b2b orders have at most 50"),
    Limit("csv_rows", 500_000, "rows", "an order log or cells CSV: read at about 150,000 rows a second, held in "
          "memory at about 500 bytes a row"),
    Limit("queries", 100_000, "queries", "route answers each with a search and a BFS"),
    Limit("replications", 1_000, "replications", "a 95% interval shrinks as 1/sqrt(n): 1,000 is already tight"),
    Limit("sweep_points", 10_000, "points", "each point is a whole run, validated when the sweep is loaded"),
    Limit("plan_window", 10_000, "ticks", "astar-reserve reserves a plan's cells for its window"),
    Limit("plan_nodes", 1_000_000, "search states", "astar-reserve's budget per plan"),
    Limit("protective_distance", 100, "cells", "the field around each human covers (2r + 1)^2 cells"),
    Limit("time_step_s", 0.001, "s", "the shortest repeated step (a move, 1 / speed; a patience; a recheck): "
          "events per simulated second grow as its inverse", floor=True),
    Limit("npz_bytes", 256 * MIB, "bytes", "the arrays of a Q-table file, uncompressed (a 1024 x 1024 "
          "maxspace-q table is 32 MB)"),
    Limit("zip_ratio", 100, "to 1", "uncompressed to compressed size of an archive member; our own files are "
          "stored uncompressed (1 to 1), a zip bomb is about 1000 to 1"),
    Limit("model_bytes", 256 * MIB, "bytes", "a PyTorch checkpoint file, uncompressed"),
    Limit("model_params", 50_000_000, "parameters", "a policy.json network, built before its weights are read"),
)
LIMITS = {limit.name: limit for limit in TABLE}


def _overrides(text: str) -> dict[str, float]:
    """The ``name=value`` pairs of *text*, each a known limit and a positive number (else an InputError)."""
    out: dict[str, float] = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        name, sep, raw = (s.strip() for s in item.partition("="))
        if not sep or name not in LIMITS:
            raise InputError(f"{ENV}: {item[:80]!r}: expected NAME=VALUE with NAME one of {', '.join(LIMITS)}")
        try:
            value = float(raw.replace("_", "")) if LIMITS[name].floor else int(raw.replace("_", ""))
        except ValueError:
            raise InputError(f"{ENV}: {name}={raw[:40]}: expected a {'number' if LIMITS[name].floor else 'whole number'}") from None
        if not math.isfinite(value) or value <= 0:
            raise InputError(f"{ENV}: {name}={raw[:40]}: must be above 0")
        out[name] = value
    return out


def value(name: str) -> float:
    """The limit *name* in force: the table's value, or the ``WAREHOUSE_OPS_LIMITS`` override."""
    return _overrides(os.environ.get(ENV, "")).get(name, LIMITS[name].value)


def _number(n: float) -> str:
    """*n* for a message: whole numbers with thousands separators, others (and huge ones) short."""
    if isinstance(n, int):
        return f"{n:,}"
    return f"{int(n):,}" if math.isfinite(n) and n.is_integer() and abs(n) < 1e15 else f"{n:g}"


def breach(name: str, n: float) -> str | None:
    """What is wrong when *n* breaks the limit *name*; None when it keeps to it."""
    limit, bound = LIMITS[name], value(name)
    if (n >= bound) if limit.floor else (n <= bound):
        return None
    side = "below" if limit.floor else "above"
    shown = _number(bound)
    change = "lowers" if limit.floor else "raises"
    return (f"{_number(n)} is {side} the limit of {shown} {limit.unit} "
            f"({ENV}={name}=... {change} it)")


def check(name: str, n: float, where: str) -> None:
    """An InputError ``<where>: <breach>`` when *n* breaks the limit *name*."""
    problem = breach(name, n)
    if problem:
        raise InputError(f"{where}: {problem}")


def over(name: str) -> str:
    """``more than <limit> <unit>, the limit (...)``: for what is counted as it is read and stops at the limit."""
    return f"more than {_number(value(name))} {LIMITS[name].unit}, the limit ({ENV}={name}=... raises it)"


def exceeded(name: str, where: str) -> None:
    """Raise ``<where> more than <limit> <unit>, the limit (...)``."""
    raise InputError(f"{where} {over(name)}")


def bounded(name: str):
    """A pydantic after-validator: a value that breaks the limit *name* is a ValueError."""
    def validate(n):
        problem = breach(name, n)
        if problem:
            raise ValueError(problem)
        return n
    validate.limit = name  # the docs' scenario reference names it
    return validate
